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

import math
from typing import Protocol

import numpy as np

from pmp_schema.network.engine import kernels
from pmp_schema.network.engine.plan import Plan, Pose
from pmp_schema.network.links import Stiffness

GN_DAMPING = 1e-6  # m^2 per unit admittance: keeps a Gauss-Newton step well posed at singularities
#: Damping of contact rows relative to the task rows' c2: a contact that duplicates a task direction
#: (an effector pulled into the plane it rests on) wins over the pull by this ratio, and the system
#: stays well posed (its Schur complement is of the order of c2).
CONTACT_DAMPING = 1e-6

Hard = tuple[np.ndarray, np.ndarray] | None


class Solver(Protocol):
    """Takes the implicit step: compiled on the plan's arrays, or walked through the graph."""

    reads_data: bool  # the step reads the kinematics at q from the plan's data

    def step(self, plan: Plan, pose: Pose, q: np.ndarray, err: np.ndarray, h: float, tau: np.ndarray, c1: float,
             c2: float, hard: Hard, *, passes: int, stops: bool) -> np.ndarray:
        """The new configuration (rad).

        The intrinsic share of the motion is v = h A (b - k q + tau), with the plan's linear fields
        (b, k) and ``tau`` the others' torque (N m) over the interval h (s).

        Joints that would leave their range stop at the limit with admittance 0 for the rest of the
        step (if ``stops``), and the step is solved again for the others, up to ``passes`` times, so
        they take over the motion instead of the joint being clipped dead.
        """
        ...

    def torques(self, plan: Plan, jacs: np.ndarray, forces: np.ndarray, intrinsic: np.ndarray) -> np.ndarray:
        """The joint force nodes of every sample: J^T F + tau_int on the moving joints (N m)."""
        ...


def coefficients(gain: float, stiffness: Stiffness) -> tuple[float, float]:
    """(c1, c2) of the step matrix c1 J A J^T + c2 I for the interval's gate integral G."""
    if not math.isfinite(gain):
        return 1.0, GN_DAMPING
    kg = max(stiffness.k * gain, 1e-200)  # a gate that has not opened yet: a step of (almost) no pull
    if stiffness.normalised:  # K^-1 = (J A J^T + mu I) / k
        return 1.0 + 1.0 / kg, stiffness.mu / kg
    return 1.0, 1.0 / kg  # K^-1 = I / k


class CompiledSolver:
    """The step on the plan's arrays, in compiled kernels."""

    reads_data = False

    def step(self, plan: Plan, pose: Pose, q: np.ndarray, err: np.ndarray, h: float, tau: np.ndarray, c1: float,
             c2: float, hard: Hard, *, passes: int, stops: bool) -> np.ndarray:
        """See :class:`Solver`."""
        jac, e = (pose.jac, err) if hard is None else (np.vstack([pose.jac, hard[0]]), np.concatenate([err, hard[1]]))
        damping = CONTACT_DAMPING * c2
        for _ in range(4):
            new, ok = kernels.limited_step(jac, plan.joints, c1, c2, plan.rows, e, h, tau, q, passes, stops, damping)
            if ok:
                return new
            # numerically singular: a more damped (shorter) step in the same direction
            c2, damping = max(c2, GN_DAMPING) * 1e3, damping * 1e3
        return q.copy()

    def torques(self, plan: Plan, jacs: np.ndarray, forces: np.ndarray, intrinsic: np.ndarray) -> np.ndarray:
        """See :class:`Solver`."""
        return kernels.joint_torques(jacs, forces, intrinsic, plan.moving)


def step(plan: Plan, solver: Solver, q: np.ndarray, pose: Pose, err: np.ndarray, h: float, tau: np.ndarray,
         c1: float, c2: float, *, passes: int) -> np.ndarray:
    """One step: contacts that the free step would break become hard rows, then the step with stops."""
    hard = None
    if plan.contacts:
        free = solver.step(plan, pose, q, err, h, tau, c1, c2, None, passes=0, stops=False)
        hard = plan.hard_rows(q, free - q)
    return solver.step(plan, pose, q, err, h, tau, c1, c2, hard, passes=passes, stops=plan.stops)
