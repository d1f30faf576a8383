"""Links between and inside work units: Jacobian (geometric causality), stiffness and admittance (elastic)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pmp_schema.errors import InvalidParameterError
from pmp_schema.network.work_unit import WorkUnit


@dataclass
class JacobianLink:
    """Geometric causality between an effector unit and a joint unit.

    Maps the joint unit's velocity to the effector's velocity (J) and the effector's force to the
    joint unit's torque (J^T). J is Pinocchio's frame Jacobian in the LOCAL_WORLD_ALIGNED frame,
    restricted to the joint unit's columns (and to the 3 linear rows for a position effector).
    """

    effector: WorkUnit
    joints: WorkUnit

    def jacobian(self, model: pin.Model, data: pin.Data, *, rows: slice = slice(0, 3)) -> np.ndarray:
        """J of the link at the configuration last computed into ``data`` (rows x unit joints).

        ``data`` must hold the joint Jacobians (``pin.computeJointJacobians``) and frame placements.
        """
        full = pin.getFrameJacobian(model, data, self.effector.frame_id, pin.LOCAL_WORLD_ALIGNED).reshape(6, -1)
        return full[rows][:, self.joints.indices]  # (Pinocchio gives a one-joint model's J as a flat 6-vector)

    def torque(self, jacobian: np.ndarray, force: np.ndarray) -> np.ndarray:
        """J^T F: the joint unit's share of the effector force (N m)."""
        return jacobian.T @ force

    def describe(self) -> str:
        """One line for ``print(network)``."""
        return f"Jacobian link {self.effector.name!r} <-> {self.joints.name!r} (J: velocity up, J^T: force down)"


@dataclass(frozen=True)
class Stiffness:
    """Elastic causality in an effector unit: K turns the displacement error into a force.

    Two kinds:
      * ``normalised=False``: K = k I (N/m), the constant isotropic spring of the paper's Eq. 3
        (``mode="paper"``); the path curves and the speed peaks early.
      * ``normalised=True`` (covert and overt reaches): K = k (J A J^T + mu I)^-1, a departure from
        the paper: the effector then moves along a straight line with the minimum-jerk, bell-shaped
        speed of the TBG whatever the posture, and the effectors are coupled through one inverse;
        near a singularity ``mu`` makes it a damped least-squares spring.

    The engine reads both kinds from one definition of the compliance K^-1
    (:func:`pmp_schema.network.engine.kernels.compliance`), in its step and in the force nodes.

    Attributes:
        k: gain (1/s-free for the normalised kind, N/m for the isotropic one), > 0.
        normalised: which kind.
        mu: regularisation of the normalised kind (m^2 per unit admittance), >= 0.

    """

    k: float = 1.0
    normalised: bool = True
    mu: float = 1e-6

    def __post_init__(self) -> None:
        if not np.isfinite(self.k) or self.k < 1e-9:
            raise InvalidParameterError(f"stiffness k must be >= 1e-9, got {self.k!r}")
        if not np.isfinite(self.mu) or self.mu < 0:
            raise InvalidParameterError(f"stiffness mu must be >= 0, got {self.mu!r}")


@dataclass(frozen=True)
class Admittance:
    """Elastic causality in a joint unit: A turns torque into joint velocity (rad/s per N m).

    Attributes:
        a: admittance of every joint of the unit, > 0. Ratios between units shape the synergy (a
            stiffer waist moves less than the arms).

    """

    a: float = 1.0

    def __post_init__(self) -> None:
        if not np.isfinite(self.a) or self.a <= 0:
            raise InvalidParameterError(f"admittance must be > 0, got {self.a!r}")
