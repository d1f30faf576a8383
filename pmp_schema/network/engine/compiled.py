"""The relaxation of a plan made of compiled parts only, run whole in one compiled call.

The covert reaches that reasoning, reachability maps and batches run by the thousand pull fixed
targets under the joint range and the posture pull: nothing in their loop needs Python. The task
rows then come from the compiled kinematics (:mod:`pmp_schema.network.kinematics`), the gains
from the TBG's kernel (:func:`pmp_schema.network.tbg.gate_gain`), the step from
:func:`~pmp_schema.network.engine.kernels.robust_step_into`, and :func:`relax_arrays` runs the engine's
loop (:func:`pmp_schema.network.engine.engine._integrate`: the step control, the accuracy
control, the stops and the terminal hold, decision for decision) without returning to Python
between steps. Plans with Python parts (torque fields, contacts, moving attractors, wrist poses,
speed bounds) or joints the compiled kinematics do not cover run in the engine's Python loop,
whose step is the same kernel; the tests run both loops on the same plans and compare them.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np

from pmp_schema.jit import kernel
from pmp_schema.network.engine import kernels
from pmp_schema.network.engine.plan import Plan, Pose
from pmp_schema.network.engine.sampling import SampleArrays
from pmp_schema.network.kinematics import program_for
from pmp_schema.network.kinematics_kernels import kinematics
from pmp_schema.network.settings import RelaxationSettings
from pmp_schema.network.tbg import _profile, gate_gain

#: Indices of the float settings in ``fpar``.
F_DURATION, F_ALPHA, F_RATE, F_K, F_MU, F_NONLINEARITY, F_MAX_GAIN = range(7)
#: Indices of the integer settings in ``ipar``.
I_INTEGRAL, I_NORMALISED, I_FADE, I_PASSES, I_STOPS, I_MAX_SPLITS, I_TERMINAL = range(7)


@kernel(inline=True)
def _pose(kin: tuple, support: np.ndarray, frames: np.ndarray, q: np.ndarray, ws: tuple, x: np.ndarray,
          jac: np.ndarray) -> None:  # pragma: no cover
    """The task frames' positions and position rows at q, into x (rows,) and jac (rows, nq)."""
    jr, jt, fr, ft, fj = ws
    kinematics(kin[0], kin[1], kin[2], kin[3], kin[4], kin[5], kin[6], kin[7], kin[8], kin[9], support, frames, q,
               jr, jt, fr, ft, fj, True)
    for i in range(frames.shape[0]):
        for r in range(3):
            x[3 * i + r] = ft[i, r]
            for c in range(q.shape[0]):
                jac[3 * i + r, c] = fj[i, r, c]


@kernel
def relax_arrays(
    kin: tuple, support: np.ndarray, frames: np.ndarray, joints: np.ndarray, target: np.ndarray,
    limits: np.ndarray, q0: np.ndarray, grid: np.ndarray, fpar: np.ndarray, ipar: np.ndarray,
) -> tuple:  # pragma: no cover
    """One relaxation towards fixed targets; returns (samples, t, q, x, jac, err) of its samples.

    Args:
        kin: the kinematic program's arrays (:attr:`KinematicProgram.arrays`).
        support: the joints carrying the task frames.
        frames: the task frames (Pinocchio ids).
        joints: (5, nq) the plan's admittance, linear torque b and k, lower and upper limits.
        target: (rows,) the stacked targets (m).
        limits: per task, the residual below which the terminal hold stops (m: :meth:`Plan.hold_limits`).
        q0: the start (rad or m).
        grid: the planned sample times (s).
        fpar: the float settings, indexed by the ``F_*`` constants.
        ipar: the integer settings, indexed by the ``I_*`` constants.

    Returns:
        The number of samples n, then arrays whose first n rows hold the samples: times (s),
        configurations, task positions, task rows, and the error each interval's step solved for
        (row 0 unused). The terminal hold is folded into the last sample.
    """
    nq, rows = q0.shape[0], target.shape[0]
    duration, alpha, rate = fpar[F_DURATION], fpar[F_ALPHA], fpar[F_RATE]
    nl2, max_gain = fpar[F_NONLINEARITY] ** 2, fpar[F_MAX_GAIN]
    passes, stops, max_splits = ipar[I_PASSES], ipar[I_STOPS] != 0, ipar[I_MAX_SPLITS]
    cap = grid.shape[0] + max_splits
    ts, qs, xs = np.empty(cap), np.empty((cap, nq)), np.empty((cap, rows))
    jacs, errs = np.empty((cap, rows, nq)), np.zeros((cap, rows))
    nj, nf = kin[0].shape[0], frames.shape[0]
    ws = (np.zeros((nj, 3, 3)), np.zeros((nj, 3)), np.zeros((nf, 3, 3)), np.zeros((nf, 3)), np.zeros((nf, 6, nq)))
    tau = np.zeros(nq)
    x_new, jac_new, err_new, err = np.empty(rows), np.empty((rows, nq)), np.empty(rows), np.empty(rows)
    new, dq, step_ws = np.empty(nq), np.empty(nq), kernels.workspace(rows, nq)
    q = q0.copy()
    _pose(kin, support, frames, q, ws, xs[0], jacs[0])
    ts[0], qs[0] = 0.0, q
    n, t, k, splits, t_next = 1, 0.0, 1, 0, grid[1]
    while True:
        gain = gate_gain(t, t_next, duration, alpha, rate, ipar[I_INTEGRAL] != 0)
        splittable = splits < max_splits and t_next - t > 1e-4 * duration
        if max_gain > 0 and gain > max_gain and splittable:
            t_next, splits = 0.5 * (t + t_next), splits + 1
            continue
        c1, c2 = kernels.coefficients(gain, fpar[F_K], fpar[F_MU], ipar[I_NORMALISED] != 0)
        h = (t_next - t) * ((1.0 - _profile(min(max(t / duration, 0.0), 1.0))) if ipar[I_FADE] != 0 else 1.0)
        for i in range(rows):
            err[i] = target[i] - xs[n - 1, i]
        kernels.robust_step_into(jacs[n - 1], joints, c1, c2, rows, err, h, tau, q, passes, stops, step_ws, new)
        _pose(kin, support, frames, new, ws, x_new, jac_new)
        if splittable and nl2 > 0:
            for i in range(rows):
                err_new[i] = target[i] - x_new[i]
            for c in range(nq):
                dq[c] = new[c] - q[c]
            miss2, pred2 = kernels.misprediction(err, err_new, jacs[n - 1], dq)
            if miss2 > nl2 * pred2 + 1e-8:  # too curved for one step: half the interval
                t_next, splits = 0.5 * (t + t_next), splits + 1
                continue
        t = t_next
        q[:] = new
        ts[n], qs[n], xs[n], jacs[n], errs[n] = t, q, x_new, jac_new, err
        n += 1
        if t >= duration:
            break
        while grid[k] <= t:
            k += 1
        t_next = grid[k]
    for _ in range(ipar[I_TERMINAL]):  # the terminal attractor's hold, folded into the last sample
        for i in range(rows):
            err[i] = target[i] - xs[n - 1, i]
        if kernels.settled(err, limits):
            break
        kernels.robust_step_into(jacs[n - 1], joints, 1.0, kernels.GN_DAMPING, rows, err, 0.0, tau, q, passes, stops,
                                 step_ws, new)
        q[:] = new
        qs[n - 1] = q
        _pose(kin, support, frames, q, ws, xs[n - 1], jacs[n - 1])
    return n, ts, qs, xs, jacs, errs


def _long(kin: tuple, support: np.ndarray, frames: np.ndarray, joints: np.ndarray, pulls: np.ndarray,
          *rest: object) -> bool:
    """A batch whose Python path takes longer than loading the compiled code (measured: 16 ms a reach, 4.5 s)."""
    return pulls.shape[0] >= 256


@kernel(waits=_long)
def relax_many(
    kin: tuple, support: np.ndarray, frames: np.ndarray, joints: np.ndarray, pulls: np.ndarray, targets: np.ndarray,
    limits: np.ndarray, starts: np.ndarray, grid: np.ndarray, fpar: np.ndarray, ipar: np.ndarray,
) -> tuple:  # pragma: no cover
    """:func:`relax_arrays` for each row of ``pulls`` (N, rows) from the start in the same row of ``starts``.

    ``pulls`` are where the attractors pull from, ``targets`` the attractors themselves (they differ
    for targets beyond :data:`~pmp_schema.network.engine.plan.MAX_PULL`).

    Returns:
        (N, nq) final configurations, (N, tasks) final distances to the targets (m), and (N, nq)
        each joint's lowest and highest value over the samples of the movement.
    """
    m, nq, tasks = pulls.shape[0], starts.shape[1], limits.shape[0]
    q_final, errors = np.empty((m, nq)), np.empty((m, tasks))
    q_min, q_max = np.empty((m, nq)), np.empty((m, nq))
    for i in range(m):
        n, _, qs, xs, _, _ = relax_arrays(kin, support, frames, joints, pulls[i], limits, starts[i], grid, fpar,
                                          ipar)
        q_final[i] = qs[n - 1]
        for k in range(tasks):
            r = 3 * k
            errors[i, k] = kernels.distance(targets[i, r] - xs[n - 1, r], targets[i, r + 1] - xs[n - 1, r + 1],
                                            targets[i, r + 2] - xs[n - 1, r + 2])
        for c in range(nq):
            lo = hi = qs[0, c]
            for s in range(1, n):
                lo, hi = min(lo, qs[s, c]), max(hi, qs[s, c])
            q_min[i, c], q_max[i, c] = lo, hi
    return q_final, errors, q_min, q_max


#: (model id, task frames) -> (model, program arrays, support, frames, supported): once per model and task.
_PARTS: dict[tuple[int, tuple[int, ...]], tuple] = {}


class CompiledPlan(NamedTuple):
    """What :func:`relax_arrays` takes of a plan besides its ``joints`` and ``target``."""

    kin: tuple[np.ndarray, ...]
    support: np.ndarray
    frames: np.ndarray
    tolerances: np.ndarray  # per task, the residual below which it counts as reached (m)
    limits: np.ndarray  # per task, the residual below which the terminal hold stops (m)


def compile_plan(plan: Plan, tolerance: float) -> CompiledPlan | None:
    """The plan's arrays for the compiled loop, or None if some part of it needs Python.

    Args:
        plan: the plan.
        tolerance: the relaxation's tolerance (m), for tasks without their own.

    """
    if (plan.target is None or plan.torques or plan.contacts or plan.speed is not None or plan.extra_frames
            or plan.model.nq != plan.model.nv):
        return None
    key = (id(plan.model), tuple([t.frame for t in plan.tasks]))
    found = _PARTS.get(key)
    if found is None or found[0] is not plan.model:
        program = program_for(plan.model)
        frames = np.array(key[1], dtype=np.int64)
        if len(_PARTS) >= 1024:
            _PARTS.clear()
        found = _PARTS[key] = (plan.model, program.arrays, program.support(frames), frames, program.supported)
    if not found[4]:
        return None
    tolerances = np.array([t.tolerance or tolerance for t in plan.tasks])
    return CompiledPlan(found[1], found[2], found[3], tolerances, plan.hold_limits(tolerance))


@functools.lru_cache(maxsize=256)
def settings_arrays(st: RelaxationSettings, duration: float, stops: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The planned grid and the ``fpar`` and ``ipar`` of :func:`relax_arrays` for the settings (read-only)."""
    k = st.stiffness
    fpar = np.array([duration, st.alpha, st.tracking_rate, k.k, k.mu, st.nonlinearity, st.max_gain])
    ipar = np.array([st.gate_integral, k.normalised, st.fade_intrinsic, st.limit_passes, stops, st.max_splits,
                     st.terminal_iterations], dtype=np.int64)
    fpar.setflags(write=False)
    ipar.setflags(write=False)
    return st.grid(duration), fpar, ipar


def integrate(plan: Plan, cp: CompiledPlan, q: np.ndarray, duration: float, st: RelaxationSettings) -> SampleArrays:
    """The relaxation's samples from the compiled loop (see :func:`relax_arrays`)."""
    grid, fpar, ipar = settings_arrays(st, duration, plan.stops)
    n, ts, qs, xs, jacs, errs = relax_arrays(cp.kin, cp.support, cp.frames, plan.joints, plan.target, cp.limits,
                                             q, grid, fpar, ipar)
    first, last = Pose(xs[0], jacs[0], None), Pose(xs[n - 1], jacs[n - 1], None)
    return SampleArrays(ts[:n], qs[:n], xs[:n], jacs[:n], errs[:n], None, first, last)
