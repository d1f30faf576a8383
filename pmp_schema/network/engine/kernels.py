"""Compiled kernels of the engine: the implicit step's linear solve, forces and torques of a rollout.

A covert reach is a handful of steps on 3 x n matrices, where numpy's per-call overhead, not the
arithmetic, sets the cost; compiling the step's small dense algebra (numba, cached on disk after the
first use) leaves Pinocchio's kinematics as the main cost of a step. The reference interpreter
(:mod:`pmp_schema.network.engine.reference`) computes the same step by walking the network's graph;
the tests check that both give the same rollouts.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _cholesky_solve(m: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, bool]:  # pragma: no cover
    n = m.shape[0]
    low = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1):
            s = m[i, j]
            for k in range(j):
                s -= low[i, k] * low[j, k]
            if i == j:
                if s <= 0.0:
                    return rhs, False
                low[i, i] = np.sqrt(s)
            else:
                low[i, j] = s / low[j, j]
    y = np.empty(n)
    for i in range(n):
        s = rhs[i]
        for k in range(i):
            s -= low[i, k] * y[k]
        y[i] = s / low[i, i]
    x = np.empty(n)
    for i in range(n - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, n):
            s -= low[k, i] * x[k]
        x[i] = s / low[i, i]
    return x, True


@njit(cache=True)
def solve_step(
    jac: np.ndarray, av: np.ndarray, c1: float, c2: float, tasks: int, err: np.ndarray, shift: np.ndarray,
    hard_damping: float,
) -> tuple[np.ndarray, np.ndarray, bool]:  # pragma: no cover
    """One linear solve of the implicit step: dq = A J^T (G F) + shift.

    The first ``tasks`` rows of ``jac`` are task rows, whose block of the step matrix is
    c1 J A J^T + c2 I; the others are hard rows (contacts) with a tiny ``hard_damping``.

    Returns:
        dq, G F (one value per row), and False if the step matrix was not positive definite.
    """
    # explicit loops: for a few rows the BLAS calls (and the copies of Pinocchio's column-major
    # Jacobians they need) cost more than the products
    r, n = jac.shape
    ja = np.empty((r, n))
    for i in range(r):
        for c in range(n):
            ja[i, c] = jac[i, c] * av[c]
    m = np.empty((r, r))
    rhs = np.empty(r)
    for i in range(r):
        for j in range(i + 1):
            s = 0.0
            for c in range(n):
                s += ja[i, c] * jac[j, c]
            m[i, j] = s
            m[j, i] = s
        s = err[i]
        for c in range(n):
            s -= jac[i, c] * shift[c]
        rhs[i] = s
    for i in range(tasks):
        for j in range(tasks):
            m[i, j] *= c1
        m[i, i] += c2
    for i in range(tasks, r):
        m[i, i] += hard_damping
    force_g, ok = _cholesky_solve(m, rhs)
    if not ok:
        return shift.copy(), np.zeros(r), False
    dq = shift.copy()
    for i in range(r):
        f = force_g[i]
        for c in range(n):
            dq[c] += ja[i, c] * f
    return dq, force_g, True


@njit(cache=True)
def limited_step(
    jac: np.ndarray, joints: np.ndarray, c1: float, c2: float, tasks: int, err: np.ndarray, h: float,
    tau: np.ndarray, q: np.ndarray, passes: int, stops: bool, hard_damping: float,
) -> tuple[np.ndarray, bool]:  # pragma: no cover
    """The implicit step from q, with joints that stop at their limits (see ``step.py``).

    ``joints`` stacks the per-joint rows A, b, k, lower and upper limits (one array: each argument
    of a compiled call costs as much to pass as a small product costs to compute). The intrinsic
    share of the motion is v = h A (b - k q + tau): the linear fields and the others.

    A joint that would leave its range stops at the limit with admittance 0 for the rest of the
    step, and the step is solved again for the others, up to ``passes`` times.

    Returns:
        The new configuration, and False if a step matrix was not positive definite.
    """
    n = q.shape[0]
    a, lower, upper = joints[0], joints[3], joints[4]
    av = a.copy()
    shift = h * a * (joints[1] - joints[2] * q + tau)
    dq, _, ok = solve_step(jac, av, c1, c2, tasks, err, shift, hard_damping)
    if not ok:
        return q.copy(), False
    new = q + dq
    if not stops:
        return new, True
    for _ in range(passes):
        out = False
        for i in range(n):
            if av[i] > 0.0 and (new[i] < lower[i] or new[i] > upper[i]):
                out = True
                shift[i] = min(max(new[i], lower[i]), upper[i]) - q[i]  # stopped at the limit
                av[i] = 0.0
        if not out:
            return new, True
        free = False
        for i in range(n):
            free = free or av[i] > 0.0
        if not free:
            return q + shift, True
        dq, _, ok = solve_step(jac, av, c1, c2, tasks, err, shift, hard_damping)
        if not ok:
            return q.copy(), False
        new = q + dq
    for i in range(n):  # rounding only: the passes keep every joint in range
        new[i] = min(max(new[i], lower[i]), upper[i])
    return new, True


#: m^2 per unit admittance: keeps a Gauss-Newton step (the interval that ends at T) well posed at singularities.
GN_DAMPING = 1e-6
#: Damping of contact rows relative to the task rows' c2: a contact that duplicates a task direction
#: (an effector pulled into the plane it rests on) wins over the pull by this ratio, and the system
#: stays well posed (its Schur complement is of the order of c2).
CONTACT_DAMPING = 1e-6


@njit(cache=True)
def coefficients(gain: float, k: float, mu: float, normalised: bool) -> tuple[float, float]:  # pragma: no cover
    """(c1, c2) of the step matrix c1 J A J^T + c2 I for the interval's gate integral G (``gain``).

    K^-1 = (J A J^T + mu I) / k for the normalised stiffness, I / k for the isotropic one; the
    interval that ends at T (G infinite) is a Gauss-Newton step.
    """
    if not np.isfinite(gain):
        return 1.0, GN_DAMPING
    kg = max(k * gain, 1e-200)  # a gate that has not opened yet: a step of (almost) no pull
    if normalised:
        return 1.0 + 1.0 / kg, mu / kg
    return 1.0, 1.0 / kg


@njit(cache=True)
def robust_step(
    jac: np.ndarray, joints: np.ndarray, c1: float, c2: float, tasks: int, err: np.ndarray, h: float,
    tau: np.ndarray, q: np.ndarray, passes: int, stops: bool,
) -> np.ndarray:  # pragma: no cover
    """:func:`limited_step`, made more damped (a shorter step in the same direction) while singular.

    Hard rows beyond the first ``tasks`` get ``CONTACT_DAMPING`` times the task rows' c2.
    """
    damping = CONTACT_DAMPING * c2
    for _ in range(4):
        new, ok = limited_step(jac, joints, c1, c2, tasks, err, h, tau, q, passes, stops, damping)
        if ok:
            return new
        c2, damping = max(c2, GN_DAMPING) * 1e3, damping * 1e3
    return q.copy()


@njit(cache=True)
def misprediction(err0: np.ndarray, err1: np.ndarray, jac: np.ndarray, dq: np.ndarray) -> tuple[float, float]:
    """Squared miss of a step's own linear prediction, and the squared predicted motion (m^2).

    ``err0`` and ``err1`` are the task errors towards the same attractor before and after the step:
    the step predicted that the error would fall by J dq.
    """
    miss2 = pred2 = 0.0  # pragma: no cover
    for i in range(jac.shape[0]):  # pragma: no cover
        p = 0.0
        for c in range(jac.shape[1]):
            p += jac[i, c] * dq[c]
        d = err0[i] - err1[i] - p
        miss2 += d * d
        pred2 += p * p
    return miss2, pred2  # pragma: no cover


@njit(cache=True)
def elastic_forces(jacs: np.ndarray, a: np.ndarray, errs: np.ndarray, qs: np.ndarray, k: float,
                   mu: float) -> np.ndarray:  # pragma: no cover
    """The force nodes of every sample of a rollout (N; weighted for angular rows).

    The first and last samples get F = K (x_T - x) from their own rows ``jacs[n]`` and errors
    ``errs[n]``; sample n in between gets the force at the end of the interval that led to it,
    K (e - J dq), with J the rows at its start, e = ``errs[n]`` the error that interval's step solved
    for and dq = q_n - q_{n-1}. K is the normalised k (J A J^T + mu I)^-1, or k I when ``mu`` < 0.
    """
    n_s, rows = errs.shape
    nq = qs.shape[1]
    out = np.empty((n_s, rows))
    m = np.empty((rows, rows))
    e = np.empty(rows)
    for n in range(n_s):
        at = 0 if n == 0 else (n if n == n_s - 1 else n - 1)
        jac = jacs[at]
        for i in range(rows):
            v = errs[n, i]
            if at != n:  # K (e - J dq) at the end of the interval that led to sample n
                for c in range(nq):
                    v -= jac[i, c] * (qs[n, c] - qs[n - 1, c])
            e[i] = v
        if mu < 0.0:
            for i in range(rows):
                out[n, i] = k * e[i]
            continue
        for i in range(rows):
            for j in range(i + 1):
                v = 0.0
                for c in range(nq):
                    v += jac[i, c] * a[c] * jac[j, c]
                m[i, j] = v + (mu if i == j else 0.0)
                m[j, i] = m[i, j]
        f, _ = _cholesky_solve(m, e)
        for i in range(rows):
            out[n, i] = k * f[i]
    return out


@njit(cache=True)
def joint_torques(jacs: np.ndarray, forces: np.ndarray, intrinsic: np.ndarray, moving: np.ndarray) -> np.ndarray:
    """The joint force nodes of every sample: tau = J^T F + tau_int on the moving joints (N m)."""
    out = intrinsic.copy()  # pragma: no cover
    rows, nq = jacs.shape[1], jacs.shape[2]  # pragma: no cover
    for s in range(jacs.shape[0]):  # pragma: no cover
        for c in range(nq):
            if moving[c]:
                v = 0.0
                for i in range(rows):
                    v += jacs[s, i, c] * forces[s, i]
                out[s, c] += v
    return out  # pragma: no cover
