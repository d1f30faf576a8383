"""Work units: a displacement node and a force node for one motor space."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np


class UnitKind(Enum):
    """The two kinds of motor space of the paper's Fig. 5b."""

    EFFECTOR = "effector"  # extrinsic space: position of a frame (m), force (N)
    JOINT = "joint"  # intrinsic space: a group of joints (rad), torque (N m)


@dataclass
class WorkUnit:
    """One motor space: its displacement node and its force node.

    Attributes:
        name: the effector frame or the joint group.
        kind: effector (extrinsic) or joint (intrinsic) space.
        indices: for a joint unit, the indices of its joints in q; empty for an effector unit.
        frame_id: for an effector unit, the Pinocchio frame index; -1 for a joint unit.
        displacement: the displacement node's current value (m for an effector, rad for joints).
        force: the force node's current value (N for an effector, N m for joints).

    """

    name: str
    kind: UnitKind
    indices: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    frame_id: int = -1
    displacement: np.ndarray = field(default_factory=lambda: np.zeros(0))
    force: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        dim = 3 if self.kind is UnitKind.EFFECTOR else len(self.indices)
        if self.displacement.size == 0:
            self.displacement = np.zeros(dim)
        if self.force.size == 0:
            self.force = np.zeros(dim)

    @property
    def dim(self) -> int:
        """Dimension of the motor space (3 for an effector, the number of joints otherwise)."""
        return int(self.displacement.size)

    def describe(self) -> str:
        """One line for ``print(network)``."""
        if self.kind is UnitKind.EFFECTOR:
            return f"work unit {self.name!r} (effector space, 3-D position, force in N)"
        return f"work unit {self.name!r} (joint space, {self.dim} joints, torque in N m)"
