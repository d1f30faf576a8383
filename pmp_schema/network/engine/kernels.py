"""Compiled kernels of the engine's step: the implicit step's linear solve with its joint stops, its control.

A covert reach is a handful of steps on 3 x n matrices, where numpy's per-call overhead, not the
arithmetic, sets the cost: the step's small dense algebra is compiled (numba, cached on disk after
the first use), and both loops of the engine call it (:mod:`~pmp_schema.network.engine.compiled`
and :mod:`~pmp_schema.network.engine.relaxation`). The reference interpreter
(:mod:`pmp_schema.network.engine.reference`) computes the same step by walking the network's graph;
the tests check that both give the same rollouts.
"""

from __future__ import annotations

import numpy as np

from pmp_schema.jit import kernel
from pmp_schema.network.engine.carving import matrix, vector


# The step's kernels are inlined into their callers (numba's IR inlining): passing the workspace's
# dozen arrays from call to call cost as much as the step's arithmetic.
@kernel(inline=True)
def cholesky_solve(m: np.ndarray, rhs: np.ndarray, low: np.ndarray, y: np.ndarray,
                    x: np.ndarray) -> bool:  # pragma: no cover
    """Solve m x = rhs for a symmetric positive definite m, into x; False if m is not (``low``, ``y``: scratch)."""
    n = m.shape[0]
    for i in range(n):
        for j in range(i + 1):
            s = m[i, j]
            for k in range(j):
                s -= low[i, k] * low[j, k]
            if i == j:
                if s <= 0.0:
                    return False
                low[i, i] = np.sqrt(s)
            else:
                low[i, j] = s / low[j, j]
    for i in range(n):
        s = rhs[i]
        for k in range(i):
            s -= low[i, k] * y[k]
        y[i] = s / low[i, i]
    for i in range(n - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, n):
            s -= low[k, i] * x[k]
        x[i] = s / low[i, i]
    return True


@kernel
def workspace(rows: int, n: int) -> tuple:  # pragma: no cover
    """The scratch arrays of a step with ``rows`` rows on n joints (allocated once per relaxation).

    ja (rows, n), the step matrix (rows, rows), its right-hand side, Cholesky factor and solution
    (rows), then dq, the admittance, the shift and the new configuration (n), the intrinsic share of
    the motion (n) and the error left to the joints that are still free (rows): views of one
    buffer (:mod:`~pmp_schema.network.engine.carving`), the Cholesky factor zeroed.
    """
    buf = np.empty(rows * n + 2 * rows * rows + 4 * rows + 5 * n)
    low, at = matrix(buf, 0, rows, rows)
    low[:] = 0.0
    ja, at = matrix(buf, at, rows, n)
    m, at = matrix(buf, at, rows, rows)
    rhs, at = vector(buf, at, rows)
    y, at = vector(buf, at, rows)
    force_g, at = vector(buf, at, rows)
    dq, at = vector(buf, at, n)
    av, at = vector(buf, at, n)
    shift, at = vector(buf, at, n)
    new, at = vector(buf, at, n)
    intrinsic, at = vector(buf, at, n)
    remaining, at = vector(buf, at, rows)
    return ja, m, rhs, low, y, force_g, dq, av, shift, new, intrinsic, remaining


@kernel(inline=True)
def solve_step(
    jac: np.ndarray, av: np.ndarray, scale: float, damping: float, tasks: int, err: np.ndarray, shift: np.ndarray,
    hard_damping: float, ws: tuple,
) -> bool:  # pragma: no cover
    """One linear solve of the implicit step: dq = A J^T (G F) + shift, into ``ws``'s dq.

    The first ``tasks`` rows of ``jac`` are task rows, whose block of the step matrix is
    scale J A J^T + damping I; the others are hard rows (contacts) with a tiny ``hard_damping``.

    Returns:
        False if the step matrix was not positive definite (dq is then the shift alone).
    """
    # explicit loops into scratch arrays: for a few rows the BLAS calls (and the copies of
    # Pinocchio's column-major Jacobians they need), and even allocating, cost more than the products
    ja, m, rhs, low, y, force_g, dq = ws[0], ws[1], ws[2], ws[3], ws[4], ws[5], ws[6]
    r, n = jac.shape
    for i in range(r):
        for c in range(n):
            ja[i, c] = jac[i, c] * av[c]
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
            m[i, j] *= scale
        m[i, i] += damping
    for i in range(tasks, r):
        m[i, i] += hard_damping
    for c in range(n):
        dq[c] = shift[c]
    if not cholesky_solve(m, rhs, low, y, force_g):
        return False
    for i in range(r):
        f = force_g[i]
        for c in range(n):
            dq[c] += ja[i, c] * f
    return True


@kernel(inline=True)
def limited_step(
    jac: np.ndarray, joints: np.ndarray, scale: float, damping: float, tasks: int, err: np.ndarray, h: float,
    tau: np.ndarray, q: np.ndarray, passes: int, stops: bool, hard_damping: float, ws: tuple,
) -> bool:  # pragma: no cover
    """The implicit step from q, with joints that stop at their limits (see ``step.py``), into ``ws``'s new q.

    ``joints`` stacks the per-joint rows A, b, k, lower and upper limits (one array: each argument
    of a compiled call costs as much to pass as a small product costs to compute). The intrinsic
    share of the motion is v = h A (b - k q + tau): the linear fields and the others.

    A joint that would leave its range stops at the limit with admittance 0 for the rest of the
    step, and the step is solved again for the others, up to ``passes`` times. The motion d that
    the pull gave a stopped joint is part of the interval's step, not added to it: the task rows ask
    the others for e - J shift - (scale - 1) J d, so that the effector moves as far along the TBG's
    profile as without the stop (else it overshoots by (1 - 1/scale) J d: a jump in its speed).

    Returns:
        False if a step matrix was not positive definite.
    """
    n = q.shape[0]
    dq, av, shift, new, intrinsic, remaining = ws[6], ws[7], ws[8], ws[9], ws[10], ws[11]
    for i in range(n):
        av[i] = joints[0, i]
        shift[i] = (h * joints[0, i]) * ((joints[1, i] - joints[2, i] * q[i]) + tau[i])
        intrinsic[i] = shift[i]
    if not solve_step(jac, av, scale, damping, tasks, err, shift, hard_damping, ws):
        return False
    for i in range(n):
        new[i] = q[i] + dq[i]
    if not stops:
        return True
    for _ in range(passes):
        out = False
        for i in range(n):
            if av[i] > 0.0 and (new[i] < joints[3, i] or new[i] > joints[4, i]):
                out = True
                shift[i] = min(max(new[i], joints[3, i]), joints[4, i]) - q[i]  # stopped at the limit
                av[i] = 0.0
        if not out:
            return True
        free = False
        for i in range(n):
            free = free or av[i] > 0.0
        if not free:
            for i in range(n):
                new[i] = q[i] + shift[i]
            return True
        for j in range(err.shape[0]):
            remaining[j] = err[j]
        for j in range(tasks):
            s = 0.0
            for i in range(n):
                if av[i] == 0.0 and joints[0, i] > 0.0:  # stopped in this step
                    s += jac[j, i] * (shift[i] - intrinsic[i])
            remaining[j] -= (scale - 1.0) * s
        if not solve_step(jac, av, scale, damping, tasks, remaining, shift, hard_damping, ws):
            return False
        for i in range(n):
            new[i] = q[i] + dq[i]
    for i in range(n):  # rounding only: the passes keep every joint in range
        new[i] = min(max(new[i], joints[3, i]), joints[4, i])
    return True


@kernel
def distance(e0: float, e1: float, e2: float) -> float:  # pragma: no cover
    """The length of the 3-vector (e0, e1, e2), scaled first so that no square overflows (as hypot)."""
    s = max(abs(e0), abs(e1), abs(e2))
    if s == 0.0 or not np.isfinite(s):
        return s
    a, b, c = e0 / s, e1 / s, e2 / s
    return s * np.sqrt(a * a + b * b + c * c)


@kernel
def settled(err: np.ndarray, limits: np.ndarray) -> bool:  # pragma: no cover
    """Every task's three rows of ``err`` shorter than its limit (m; the terminal hold stops there)."""
    for i in range(limits.shape[0]):
        if not distance(err[3 * i], err[3 * i + 1], err[3 * i + 2]) < limits[i]:
            return False
    return True


#: The terminal hold ends after a step that moves no joint by more than this times the largest task
#: error (rad or m per m; a wrist goal's error weighted to m): at a thousandth of the error per step the
#: hold's few dozen steps cannot close it. Such holds sit at a configuration where the joints pressed on
#: their limits leave no way down the error (measured on the 200 z1 and panda poses of
#: ``benchmarks/bench_pose.py``: 19 % of z1's relaxation steps, 8 % of panda's, all of them in holds
#: that missed; none of the holds that reached had a step this short before settling).
STALL = 1e-3


@kernel
def stalled(q: np.ndarray, new: np.ndarray, err: np.ndarray) -> bool:  # pragma: no cover
    """Whether the hold's step from q to ``new`` at the task error ``err`` is shorter than :data:`STALL` of it."""
    big, far = 0.0, 0.0
    for c in range(q.shape[0]):
        big = max(big, abs(new[c] - q[c]))
    for i in range(err.shape[0] // 3):
        far = max(far, distance(err[3 * i], err[3 * i + 1], err[3 * i + 2]))
    return big < STALL * far


#: m^2 per unit admittance: keeps a Gauss-Newton step (the interval that ends at T) well posed at singularities.
GN_DAMPING = 1e-6
#: rad (m for a prismatic joint): the most any joint moves in one step of the terminal hold of a plan with
#: contact rows; a longer step is shortened to it and taken only where it goes down the error
#: (:func:`descends`). Its damping is tiny, and a contact row nearly parallel to the task rows turns
#: a residual of centimetres into a step of radians (measured on the iCub: 2.6 rad of the torso and arm,
#: the hand flung 0.3 m, in the hold of a push stroke 77 mm behind its path).
GN_STEP = 0.2


@kernel
def descends(err: np.ndarray, err_new: np.ndarray) -> bool:  # pragma: no cover
    """Whether the task error ``err_new`` (m, weighted rad) is smaller than ``err`` (sum of squares)."""
    before, after = 0.0, 0.0
    for i in range(err.shape[0]):
        before += err[i] * err[i]
        after += err_new[i] * err_new[i]
    return after < before


@kernel
def bounded_into(q: np.ndarray, new: np.ndarray, limit: float) -> bool:  # pragma: no cover
    """``new`` moved back along the step from ``q`` so that no joint moves more than ``limit``; whether it was."""
    big = 0.0
    for c in range(q.shape[0]):
        big = max(big, abs(new[c] - q[c]))
    if not big > limit:
        return False
    s = limit / big
    for c in range(q.shape[0]):
        new[c] = q[c] + s * (new[c] - q[c])
    return True


#: Damping of contact rows relative to the task rows' damping: a contact that duplicates a task direction
#: (an effector pulled into the plane it rests on) wins over the pull by this ratio, and the system
#: stays well posed (its Schur complement is of the order of damping).
CONTACT_DAMPING = 1e-6


@kernel
def gauss_newton_damping(err: np.ndarray, levenberg: float) -> float:  # pragma: no cover
    """The damping of a Gauss-Newton step (the gate infinite) at the task error ``err``: the one definition.

    ``GN_DAMPING``, plus ``levenberg`` times the squared error (m^2) when that is positive
    (:attr:`~pmp_schema.network.settings.RelaxationSettings.levenberg`): both loops call it, so
    that they agree bit for bit.
    """
    if levenberg <= 0.0:
        return GN_DAMPING
    s = 0.0
    for i in range(err.shape[0]):
        s += err[i] * err[i]
    return GN_DAMPING + levenberg * s


@kernel(inline=True)
def compliance(mu: float, normalised: bool) -> tuple[float, float]:  # pragma: no cover
    """(a, b) of an effector unit's compliance K^-1 = (a J A J^T + b I) / k: the one definition of its stiffness K.

    The normalised stiffness (:class:`~pmp_schema.network.links.Stiffness`) K = k (J A J^T + mu I)^-1
    has (1, mu); the isotropic spring K = k I has (0, 1). The step's matrix (:func:`coefficients`)
    and the rollout's force nodes (:func:`~pmp_schema.network.engine.forces.elastic_forces`) read it.
    """
    if normalised:
        return 1.0, mu
    return 0.0, 1.0


@kernel
def coefficients(gain: float, k: float, mu: float, normalised: bool) -> tuple[float, float]:  # pragma: no cover
    """(scale, damping) of the step matrix scale J A J^T + damping I = J A J^T + K^-1 / G.

    G is the interval's gate integral (``gain``).

    K^-1 is the effector units' :func:`compliance`; the interval that ends at T (G infinite) is a
    Gauss-Newton step.
    """
    if not np.isfinite(gain):
        return 1.0, GN_DAMPING
    kg = max(k * gain, 1e-200)  # a gate that has not opened yet: a step of (almost) no pull
    a, b = compliance(mu, normalised)
    return 1.0 + a / kg, b / kg


@kernel
def robust_step_into(
    jac: np.ndarray, joints: np.ndarray, scale: float, damping: float, tasks: int, err: np.ndarray, h: float,
    tau: np.ndarray, q: np.ndarray, passes: int, stops: bool, ws: tuple, out: np.ndarray,
) -> None:  # pragma: no cover
    """:func:`limited_step` into ``out``, made more damped (a shorter step in the same direction) while singular.

    Hard rows beyond the first ``tasks`` get ``CONTACT_DAMPING`` times the task rows' damping; ``ws`` is
    a :func:`workspace` for ``jac``'s shape. A step that stays singular leaves q where it was.
    """
    contact_damping = CONTACT_DAMPING * damping
    for _ in range(4):
        if limited_step(jac, joints, scale, damping, tasks, err, h, tau, q, passes, stops, contact_damping, ws):
            new = ws[9]
            for i in range(q.shape[0]):
                out[i] = new[i]
            return
        damping, contact_damping = max(damping, GN_DAMPING) * 1e3, contact_damping * 1e3
    for i in range(q.shape[0]):
        out[i] = q[i]


@kernel
def robust_step(
    jac: np.ndarray, joints: np.ndarray, scale: float, damping: float, tasks: int, err: np.ndarray, h: float,
    tau: np.ndarray, q: np.ndarray, passes: int, stops: bool,
) -> np.ndarray:  # pragma: no cover
    """:func:`robust_step_into` a new array, with its own scratch: the step as the Python loop takes it."""
    out = np.empty(q.shape[0])
    robust_step_into(jac, joints, scale, damping, tasks, err, h, tau, q, passes, stops, workspace(jac.shape[0],
                                                                                                  q.shape[0]),
                     out)
    return out


@kernel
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
