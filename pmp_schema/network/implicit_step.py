"""One linearly implicit step of the network's flow, with joints that stop at their limits.

Shared by the general relaxation and the lean one for point targets. With task rows J (effector
positions, wrist angles), admittance A, the interval's gate G and the intrinsic share v = h A tau:

    dq = A J^T (G F) + v,    (J A J^T + K^-1 / G) (G F) = e - J v,

and, with hard rows C (obstacle contacts) that must move by exactly d, the same system extended by
C A C^T (G R) = d - C v.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lapack

from pmp_schema.network.assembly import Network
from pmp_schema.network.links import Stiffness

GN_DAMPING = 1e-8  # m^2 per unit admittance: keeps a Gauss-Newton step well posed at singularities
_posv = lapack.dposv


def step_matrix(jaj: np.ndarray, gain: float, st: Stiffness) -> np.ndarray:
    """M / G = J A J^T + K^-1 / G (SPD for every stiffness kind), in place of ``jaj``."""
    diag = jaj.reshape(-1)[:: len(jaj) + 1]
    if not math.isfinite(gain):  # the last TBG interval: a Gauss-Newton step
        diag += GN_DAMPING
    elif st.normalised:
        jaj *= 1.0 + 1.0 / (st.k * gain)
        diag += st.mu / (st.k * gain)
    else:
        diag += 1.0 / (st.k * gain)
    return jaj


def step_coefficients(gain: float, st: Stiffness) -> tuple[float, float]:
    """(c1, c2) of the step matrix c1 J A J^T + c2 I for the interval's gate G (see :func:`step_matrix`)."""
    if not math.isfinite(gain):
        return 1.0, GN_DAMPING
    kg = st.k * gain
    if st.normalised:
        return 1.0 + 1.0 / kg, st.mu / kg
    return 1.0, 1.0 / kg


def solve_spd(m: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve an SPD system by Cholesky; least squares if it is numerically singular."""
    _, sol, info = _posv(m, rhs)
    return sol if info == 0 else np.linalg.lstsq(m, rhs, rcond=None)[0]


def solve_step(
    jac: np.ndarray, err: np.ndarray, av: np.ndarray, v: np.ndarray, fixed: np.ndarray | None, gain: float,
    st: Stiffness, hard: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The step dq (rad) and G F for admittance ``av``; ``fixed`` is motion already imposed (rad)."""
    shift = v if fixed is None else v + fixed
    ja = jac * av
    if hard is None:
        force_g = solve_spd(step_matrix(ja @ jac.T, gain, st), err - jac @ shift)
        dq = ja.T @ force_g
    else:
        full = np.vstack([jac, hard[0]])
        jfa = full * av
        mat = jfa @ full.T
        step_matrix(mat[: len(jac), : len(jac)], gain, st)
        mat.reshape(-1)[len(jac) * (len(full) + 1) :: len(full) + 1] += GN_DAMPING
        sol = solve_spd(mat, np.concatenate([err, hard[1]]) - full @ shift)
        force_g, dq = sol[: len(jac)], jfa.T @ sol
    dq += shift
    return dq, force_g


def limited_step(
    q: np.ndarray, jac: np.ndarray, err: np.ndarray, v: np.ndarray, gain: float, network: Network, st: Stiffness,
    *, passes: int = 4, hard: tuple[np.ndarray, np.ndarray] | None = None,
    first: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """A step that never leaves the joint range (JointRange's hard part).

    A joint that would leave its range stops at the limit with admittance 0 for the rest of the
    step, and the step is solved again for the others, so they take over the motion instead of the
    joint being clipped dead.

    Args:
        q: configuration at the start of the step (rad).
        jac: task rows at q.
        err: task error the step aims to remove (m).
        v: the intrinsic fields' share of the motion, h A tau (rad).
        gain: the interval's gate G (infinite on the last TBG interval).
        network: the network (admittances, joint limits).
        st: the effectors' stiffness.
        passes: how often the step is solved again after stopping joints.
        hard: obstacle contact rows (C, d), if any.
        first: the unconstrained step (new configuration, G F), when the caller has it already.

    Returns:
        The new configuration and G F.
    """
    a, lower, upper = network.admittance_full, network.lower, network.upper
    if first is None:
        dq, force_g = solve_step(jac, err, a, v, None, gain, st, hard)
        new = dq + q
    else:
        new, force_g = first
    out = (new < lower) | (new > upper)
    if not out.any():
        return new, force_g
    blocked = out
    for _ in range(passes):
        # the joints out of range stop at their limits; the free ones are solved again
        clipped = np.clip(new, lower, upper)
        fixed = np.where(blocked, clipped - q, 0.0)
        free = network.moving & ~blocked
        if not free.any():
            new = q + fixed
            break
        dq, force_g = solve_step(jac, err, a * free, v * free, fixed, gain, st, hard)
        new = q + dq
        out = (new < lower) | (new > upper)
        if not out.any():
            return new, force_g
        blocked = blocked | out
    return np.clip(new, lower, upper), force_g  # rounding only: the passes keep every joint in range
