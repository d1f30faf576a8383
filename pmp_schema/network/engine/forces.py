"""Compiled kernels of a rollout's force nodes: the elastic forces at the effectors, the joint torques.

They run once per relaxation, over all its samples, when the rollout is built
(:func:`pmp_schema.network.engine.sampling.build_rollout`).
"""

from __future__ import annotations

import numpy as np

from pmp_schema.jit import kernel
from pmp_schema.network.engine.kernels import cholesky_solve, compliance


@kernel
def elastic_forces(jacs: np.ndarray, a: np.ndarray, errs: np.ndarray, qs: np.ndarray, k: float, mu: float,
                   normalised: bool) -> np.ndarray:  # pragma: no cover
    """The force nodes of every sample of a rollout (N; weighted for angular rows).

    The first and last samples get F = K (x_T - x) from their own rows ``jacs[n]`` and errors
    ``errs[n]``; sample n in between gets the force at the end of the interval that led to it,
    K (e - J dq), with J the rows at its start, e = ``errs[n]`` the error that interval's step solved
    for and dq = q_n - q_{n-1}. K is the effector units' stiffness: F solves K^-1 F = e with the
    :func:`~pmp_schema.network.engine.kernels.compliance` K^-1 = (c J A J^T + d I) / k.
    """
    n_s, rows = errs.shape
    nq = qs.shape[1]
    c, d = compliance(mu, normalised)
    out = np.empty((n_s, rows))
    m = np.empty((rows, rows))
    e, f, y, low = np.empty(rows), np.empty(rows), np.empty(rows), np.zeros((rows, rows))
    for n in range(n_s):
        at = 0 if n == 0 else (n if n == n_s - 1 else n - 1)
        jac = jacs[at]
        for i in range(rows):
            v = errs[n, i]
            if at != n:  # K (e - J dq) at the end of the interval that led to sample n
                for col in range(nq):
                    v -= jac[i, col] * (qs[n, col] - qs[n - 1, col])
            e[i] = v
        if c == 0.0:  # K = k I / d: no solve
            for i in range(rows):
                out[n, i] = k * e[i] / d
            continue
        for i in range(rows):
            for j in range(i + 1):
                v = 0.0
                for col in range(nq):
                    v += jac[i, col] * a[col] * jac[j, col]
                m[i, j] = c * v + (d if i == j else 0.0)
                m[j, i] = m[i, j]
        if not cholesky_solve(m, e, low, y, f):
            f[:] = e  # singular (mu = 0 at a singularity): the error itself
        for i in range(rows):
            out[n, i] = k * f[i]
    return out


@kernel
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
