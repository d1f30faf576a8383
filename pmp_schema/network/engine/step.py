"""One linearly implicit step of the network's flow, with joints that stop and contacts that hold.

With task rows J (effector positions, wrist angles), admittance A, the interval's gate G, the
intrinsic share v = h A tau and the elastic force F = K (e - J dq) taken at the end of the step:

    dq = A J^T (G F) + v,    (J A J^T + K^-1 / G) (G F) = e - J v,

a damped least-squares step whose damping shrinks as the TBG proceeds, and a Gauss-Newton step on the
interval that ends at T (G infinite). Hard rows C (contacts) that must move by exactly d extend the
system by C A C^T (G R) = d - C v. The solve itself is a solver's: compiled on the arrays, or walked
through the graph by the reference interpreter.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from pmp_schema.network.engine import kernels
from pmp_schema.network.engine.bound import BoundNetwork, Pose
from pmp_schema.network.engine.contact_steps import hard_step
from pmp_schema.network.engine.forces import joint_torques
from pmp_schema.network.engine.kernels import CONTACT_DAMPING, GN_DAMPING
from pmp_schema.network.links import Stiffness

__all__ = ["CONTACT_DAMPING", "GN_DAMPING", "KernelSolver", "Solver", "coefficients", "step"]

Hard = tuple[np.ndarray, np.ndarray] | None


class Solver(Protocol):
    """Takes the implicit step: compiled on the plan's arrays, or walked through the graph."""

    reads_data: bool  # the step reads the kinematics at q from the plan's data

    def step(self, plan: BoundNetwork, pose: Pose, q: np.ndarray, err: np.ndarray, h: float, tau: np.ndarray,
             scale: float,
             damping: float, hard: Hard, *, passes: int, stops: bool) -> np.ndarray:
        """The new configuration (rad).

        The intrinsic share of the motion is v = h A (b - k q + tau), with the plan's linear fields
        (b, k) and ``tau`` the others' torque (N m) over the interval h (s).

        Joints that would leave their range stop at the limit with admittance 0 for the rest of the
        step (if ``stops``), and the step is solved again for the others, up to ``passes`` times, so
        they take over the motion instead of the joint being clipped dead.
        """
        ...

    def torques(self, plan: BoundNetwork, jacs: np.ndarray, forces: np.ndarray, intrinsic: np.ndarray) -> np.ndarray:
        """The joint force nodes of every sample: J^T F + tau_int on the moving joints (N m)."""
        ...


def coefficients(gain: float, stiffness: Stiffness) -> tuple[float, float]:
    """(scale, damping) of the step matrix scale J A J^T + damping I for the interval's gate integral G."""
    return kernels.coefficients(gain, stiffness.k, stiffness.mu, stiffness.normalised)


class KernelSolver:
    """The step on the plan's arrays, in compiled kernels."""

    reads_data = False

    def step(self, plan: BoundNetwork, pose: Pose, q: np.ndarray, err: np.ndarray, h: float, tau: np.ndarray,
             scale: float,
             damping: float, hard: Hard, *, passes: int, stops: bool) -> np.ndarray:
        """See :class:`Solver`."""
        if hard is None:
            return kernels.robust_step(pose.jac, plan.joints, scale, damping, plan.rows, err, h, tau, q, passes, stops)
        return hard_step(np.vstack([pose.jac, hard[0]]), plan.joints, scale, damping, plan.rows, np.concatenate([err,
                                                                                                                 hard[1]]),
                         h, tau, q, passes, stops)

    def torques(self, plan: BoundNetwork, jacs: np.ndarray, forces: np.ndarray, intrinsic: np.ndarray) -> np.ndarray:
        """See :class:`Solver`."""
        return joint_torques(jacs, forces, intrinsic, plan.moving)


def step(plan: BoundNetwork, solver: Solver, q: np.ndarray, pose: Pose, err: np.ndarray, h: float, tau: np.ndarray,
         scale: float, damping: float, *, passes: int) -> np.ndarray:
    """One step: contacts that the free step would break become hard rows, then the step with stops."""
    hard = None
    if plan.contacts:
        free = solver.step(plan, pose, q, err, h, tau, scale, damping, None, passes=0, stops=False)
        hard = plan.hard_rows(q, free - q)
    return solver.step(plan, pose, q, err, h, tau, scale, damping, hard, passes=passes, stops=plan.stops)
