"""Work units: a displacement node and a force node for one motor space."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any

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

    The nodes' values are zero until a relaxation ends; then they are its final values
    (:meth:`hold`), read from its rollout when first asked for.

    """

    name: str
    kind: UnitKind
    indices: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    frame_id: int = -1
    _nodes: tuple[np.ndarray, np.ndarray] | None = field(default=None, init=False, repr=False)
    _source: Any = field(default=None, init=False, repr=False)

    @property
    def dim(self) -> int:
        """Dimension of the motor space (3 for an effector, the number of joints otherwise)."""
        return 3 if self.kind is UnitKind.EFFECTOR else len(self.indices)

    def hold(self, rollout: Any) -> None:
        """The nodes take the rollout's final values (views of it), read from it when first asked for."""
        self._nodes, self._source = None, rollout

    def _values(self) -> tuple[np.ndarray, np.ndarray]:
        if self._nodes is None:
            r, self._source = self._source, None
            if r is None:
                self._nodes = (np.zeros(self.dim), np.zeros(self.dim))
            elif self.kind is UnitKind.EFFECTOR:
                self._nodes = (r.x[self.name][-1], r.force[self.name][-1])
            else:
                self._nodes = (r.q_final[self.indices], r.tau[-1][self.indices])
        return self._nodes

    @property
    def displacement(self) -> np.ndarray:
        """The displacement node's current value (m for an effector, rad for joints)."""
        return self._values()[0]

    @property
    def force(self) -> np.ndarray:
        """The force node's current value (N for an effector, N m for joints)."""
        return self._values()[1]

    def describe(self) -> str:
        """One line for ``print(network)``."""
        if self.kind is UnitKind.EFFECTOR:
            return f"work unit {self.name!r} (effector space, 3-D position, force in N)"
        return f"work unit {self.name!r} (joint space, {self.dim} joints, torque in N m)"
