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
    (:meth:`~pmp_schema.network.assembly.Network.hold`), read from its rollout when first asked for.

    """

    name: str
    kind: UnitKind
    indices: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    frame_id: int = -1
    _nodes: tuple[np.ndarray, np.ndarray] | None = field(default=None, init=False, repr=False)
    _read: Any = field(default=None, init=False, repr=False)  # the rollout ``_nodes`` were read from
    #: the rollout the nodes hold, in a cell that the units of one network share (:meth:`share`)
    _held: list[Any] = field(default_factory=lambda: [None], init=False, repr=False)

    @property
    def dim(self) -> int:
        """Dimension of the motor space (3 for an effector, the number of joints otherwise)."""
        return 3 if self.kind is UnitKind.EFFECTOR else len(self.indices)

    def share(self, held: list[Any]) -> None:
        """Hold what ``held[0]`` holds: one rollout for all the units of a network, set once for them all."""
        self._held = held

    def _values(self) -> tuple[np.ndarray, np.ndarray]:
        r = self._held[0]
        if self._nodes is None or self._read is not r:
            if r is None:
                self._nodes = (np.zeros(self.dim), np.zeros(self.dim))
            elif self.kind is UnitKind.EFFECTOR:
                self._nodes = (r.x[self.name][-1], r.force[self.name][-1])
            else:
                self._nodes = (r.q_final[self.indices], r.tau[-1][self.indices])
            self._read = r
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
