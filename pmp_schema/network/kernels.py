"""Compiled kernels of the lean relaxation: one implicit step with its joint-range passes.

A covert reach is a handful of steps on 3 x n matrices, where numpy's per-call overhead, not the
arithmetic, sets the cost; compiling the step's small dense algebra (numba, cached on disk after the
first use) leaves Pinocchio's kinematics as the main cost of a step. The math is that of
:mod:`pmp_schema.network.implicit_step`; the tests check that both give the same rollouts.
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
def implicit_step(
    jac: np.ndarray, a: np.ndarray, c1: float, c2: float, err: np.ndarray, v: np.ndarray, q: np.ndarray,
    lower: np.ndarray, upper: np.ndarray, passes: int,
) -> tuple[np.ndarray, np.ndarray, bool]:  # pragma: no cover
    """Dq = A J^T (G F) + v with (c1 J A J^T + c2 I)(G F) = e - J v; joints stop at their limits.

    A joint that would leave its range is stopped at the limit with admittance 0 and the step is
    solved again for the others, up to ``passes`` times.

    Returns:
        The new configuration, G F, and False if a step matrix was not positive definite.
    """
    n, r = q.shape[0], jac.shape[0]
    av = a.copy()
    vv = v.copy()
    fixed = np.zeros(n)
    new = q.copy()
    force_g = np.zeros(r)
    for _ in range(passes + 1):
        ja = jac * av
        m = (ja @ jac.T) * c1
        for i in range(r):
            m[i, i] += c2
        shift = vv + fixed
        force_g, ok = _cholesky_solve(m, err - jac @ shift)
        if not ok:
            return q.copy(), np.zeros(r), False
        new = q + ja.T @ force_g + shift
        out = False
        for i in range(n):
            if av[i] > 0.0 and (new[i] < lower[i] or new[i] > upper[i]):
                out = True
                fixed[i] = min(max(new[i], lower[i]), upper[i]) - q[i]
                av[i] = 0.0
                vv[i] = 0.0
        if not out:
            return new, force_g, True
    for i in range(n):
        new[i] = min(max(new[i], lower[i]), upper[i])
    return new, force_g, True


@njit(cache=True)
def implicit_point_step(
    jac: np.ndarray, a: np.ndarray, c1: float, c2: float, target: np.ndarray, x: np.ndarray, lin_b: np.ndarray,
    lin_k: np.ndarray, h: float, q: np.ndarray, lower: np.ndarray, upper: np.ndarray, passes: int,
) -> tuple[np.ndarray, np.ndarray, bool]:  # pragma: no cover
    """:func:`implicit_step` towards fixed targets with the linear intrinsic torque tau = b - k q."""
    v = h * a * (lin_b - lin_k * q)
    return implicit_step(jac, a, c1, c2, target - x, v, q, lower, upper, passes)


@njit(cache=True)
def misprediction(x_new: np.ndarray, x: np.ndarray, jac: np.ndarray, dq: np.ndarray) -> tuple[float, float]:
    """Squared miss of the step's own linear prediction, and the squared predicted motion (m^2)."""  # noqa: D401
    predicted = jac @ dq  # pragma: no cover
    miss = x_new - x - predicted  # pragma: no cover
    return float(miss @ miss), float(predicted @ predicted)  # pragma: no cover


@njit(cache=True)
def elastic_force(jac: np.ndarray, a: np.ndarray, err: np.ndarray, k: float, mu: float) -> np.ndarray:
    """The force node F = K (x_T - x) of the normalised stiffness K = k (J A J^T + mu I)^-1 (N)."""
    m = (jac * a) @ jac.T  # pragma: no cover
    for i in range(m.shape[0]):  # pragma: no cover
        m[i, i] += mu
    f, _ = _cholesky_solve(m, err)  # pragma: no cover
    return k * f  # pragma: no cover


@njit(cache=True)
def joint_torques(jacs: np.ndarray, forces: np.ndarray, intrinsic: np.ndarray, moving: np.ndarray) -> np.ndarray:
    """The joint force nodes of every sample: tau = J^T F + tau_int on the moving joints (N m)."""
    out = intrinsic.copy()  # pragma: no cover
    for s in range(jacs.shape[0]):  # pragma: no cover
        tf = jacs[s].T @ forces[s]
        for i in range(out.shape[1]):
            if moving[i]:
                out[s, i] += tf[i]
    return out  # pragma: no cover
