"""The relaxation of a plan made of compiled parts only, run whole in one compiled call.

The covert reaches that reasoning, reachability maps and batches run by the thousand pull fixed
targets under the joint range and the posture pull: nothing in their loop needs Python. The task
rows then come from the compiled kinematics (:mod:`pmp_schema.network.kinematics`), the gains
from the TBG's kernel (:func:`pmp_schema.network.tbg.gate_gain`), the step from
:func:`~pmp_schema.network.engine.kernels.robust_step_into`, and :func:`relax_arrays` runs the engine's
loop (``pmp_schema.network.engine.relaxation._integrate``: the step control, the accuracy
control, the stops and the terminal hold, decision for decision) without returning to Python
between steps. Fixed wrist goals (a target rotation, an axis along a direction) are compiled too:
their rows are the frames' angular Jacobians, their error the kernel of
:mod:`pmp_schema.network.rotations` on the compiled frame rotations; so are moving attractors along
points (:mod:`pmp_schema.network.paths`). Plans with Python parts (torque fields, contacts, moving
attractors given as functions) or joints the compiled kinematics do
not cover run in the engine's Python loop, whose step is the same kernel; the tests run both loops
on the same plans and compare them.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np

from pmp_schema.jit import kernel
from pmp_schema.network.engine import carving, kernels
from pmp_schema.network.engine.bound import BoundNetwork, Pose
from pmp_schema.network.engine.contact_steps import hard_step_into, volume_step_into
from pmp_schema.network.engine.sampling import SampleArrays
from pmp_schema.network.engine.volume_arrays import compile_volume
from pmp_schema.network.engine.volume_forces import rows_into, torque_into
from pmp_schema.network.engine.volume_kernels import (
    CONTACT_TOLERANCE,
    SHORTENINGS,
    deepest_into,
    shorten_into,
    through_contact,
    volume_workspace,
)
from pmp_schema.network.kinematics import program_for
from pmp_schema.network.kinematics_kernels import kinematics
from pmp_schema.network.paths import point_at_into
from pmp_schema.network.rotations import AXIS, PATH, POSITION, ROTATION, goal_error_into, long_way_into
from pmp_schema.network.settings import RelaxationSettings
from pmp_schema.network.tbg import _profile, gate_gain

#: Indices of the float settings in ``float_settings``.
F_DURATION, F_ALPHA, F_RATE, F_K, F_MU, F_NONLINEARITY, F_MAX_GAIN, F_LEVENBERG = range(8)
#: Indices of the integer settings in ``int_settings``.
I_INTEGRAL, I_NORMALISED, I_FADE, I_PASSES, I_STOPS, I_MAX_SPLITS, I_TERMINAL, I_LONG_WAY, I_SPEED = range(9)


@kernel(inline=True)
def _pose(kin: tuple, support: np.ndarray, frames: np.ndarray, weights: np.ndarray, kinds: np.ndarray,
          q: np.ndarray, ws: tuple, x: np.ndarray, jac: np.ndarray, rot: np.ndarray) -> None:  # pragma: no cover
    """The task frames' positions, rotations and rows at q, into x (rows,), rot (tasks, 3, 3), jac (rows, nq).

    A position task's rows are its frame's position Jacobian, a wrist task's the angular one times
    its weight (m/rad), as :meth:`BoundNetwork.pose` stacks them.
    """
    jr, jt, fr, ft, fj = ws
    kinematics(kin[0], kin[1], kin[2], kin[3], kin[4], kin[5], kin[6], kin[7], kin[8], kin[9], support, frames, q,
               jr, jt, fr, ft, fj, True)
    for i in range(frames.shape[0]):
        angular, w = kinds[i] == ROTATION or kinds[i] == AXIS, weights[i]
        for r in range(3):
            x[3 * i + r] = ft[i, r]
            for c in range(3):
                rot[i, r, c] = fr[i, r, c]
            if angular:
                for c in range(q.shape[0]):
                    jac[3 * i + r, c] = w * fj[i, 3 + r, c]
            else:
                for c in range(q.shape[0]):
                    jac[3 * i + r, c] = fj[i, r, c]


@kernel(inline=True)
def _error(goals: tuple, rotations: np.ndarray, target: np.ndarray, t: float, x: np.ndarray, rot: np.ndarray,
           refs: np.ndarray, long_way: bool, e3: np.ndarray, err: np.ndarray) -> None:  # pragma: no cover
    """The task error at time t (s) into err (rows,), as :meth:`BoundNetwork.error`.

    target - x on fixed position rows, the path's point at t - x on a moving attractor's, weight
    times the rotation error on wrist rows; with ``long_way``, full target rotations turn the long
    way round from the start errors ``refs`` (:func:`~pmp_schema.network.rotations.long_way_into`).
    """
    kinds, weights, paths, lengths, durations = goals[0], goals[2], goals[3], goals[4], goals[5]
    for i in range(kinds.shape[0]):
        if kinds[i] == POSITION:
            for r in range(3):
                err[3 * i + r] = target[3 * i + r] - x[3 * i + r]
        elif kinds[i] == PATH:
            point_at_into(paths[i], lengths[i], durations[i], t, e3)
            for r in range(3):
                err[3 * i + r] = e3[r] - x[3 * i + r]
        else:
            goal_error_into(kinds[i], rotations[i], rot[i], e3)
            if long_way and kinds[i] == ROTATION:
                long_way_into(e3, refs[i])
            for r in range(3):
                err[3 * i + r] = weights[i] * e3[r]


@kernel(inline=True)
def capacity(grid: np.ndarray, int_settings: np.ndarray) -> int:  # pragma: no cover
    """The most samples a relaxation on this grid can take: the planned ones and every split allowed."""
    return grid.shape[0] + int_settings[I_MAX_SPLITS]


@kernel
def loop_workspace(kin: tuple, frames: np.ndarray, target: np.ndarray, q0: np.ndarray, grid: np.ndarray,
                   int_settings: np.ndarray, volume: tuple) -> tuple:  # pragma: no cover
    """The arrays :func:`relax_into` fills: its samples and its scratch, for relaxations of these shapes.

    A workspace serves one relaxation at a time: :func:`relax_many` passes one to each of its rows
    in turn. Its samples and scratch are views of one buffer (:mod:`~pmp_schema.network.engine.carving`;
    those read before they are written zeroed): some 40 arrays, whose allocation one by one cost
    2-3 us a row, a tenth of a covert pose's first relaxation.
    """
    nq, rows, nf, nj = q0.shape[0], target.shape[0], frames.shape[0], kin[0].shape[0]
    cap = capacity(grid, int_settings)
    items = volume[3].shape[0]
    vw = volume_workspace(volume, nj, nq)
    hard = vw[9].shape[0] if items else 0  # at most one hard row per group (a link pair, a link)
    wide = rows + hard
    buf = np.empty(cap * (1 + 2 * nq + 2 * rows + rows * nq + 9 * nf) + 12 * nj + nf * (12 + 6 * nq)
                   + 4 * nq + 3 + 3 * rows + rows * nq + 12 * nf + wide * (nq + 1))
    errs, at = carving.matrix(buf, 0, cap, rows)  # first the arrays read before written: zeroed
    taus, at = carving.matrix(buf, at, cap, nq)
    joint_rotations, at = carving.block(buf, at, nj, 3, 3)
    joint_positions, at = carving.matrix(buf, at, nj, 3)
    frame_rotations, at = carving.block(buf, at, nf, 3, 3)
    frame_positions, at = carving.matrix(buf, at, nf, 3)
    frame_jacobians, at = carving.block(buf, at, nf, 6, nq)
    tau, at = carving.vector(buf, at, nq)
    refs, at = carving.matrix(buf, at, nf, 3)
    buf[:at] = 0.0
    ts, at = carving.vector(buf, at, cap)
    qs, at = carving.matrix(buf, at, cap, nq)
    xs, at = carving.matrix(buf, at, cap, rows)
    jacs, at = carving.block(buf, at, cap, rows, nq)
    rs, at = carving.block4(buf, at, cap, nf, 3, 3)
    e3, at = carving.vector(buf, at, 3)
    x_new, at = carving.vector(buf, at, rows)
    jac_new, at = carving.matrix(buf, at, rows, nq)
    r_new, at = carving.block(buf, at, nf, 3, 3)
    err_new, at = carving.vector(buf, at, rows)
    err, at = carving.vector(buf, at, rows)
    new, at = carving.vector(buf, at, nq)
    dq, at = carving.vector(buf, at, nq)
    hjac, at = carving.matrix(buf, at, wide, nq)
    herr, at = carving.vector(buf, at, wide)
    q, at = carving.vector(buf, at, nq)
    samples = (ts, qs, xs, jacs, errs, rs, taus)
    ws = (joint_rotations, joint_positions, frame_rotations, frame_positions, frame_jacobians)
    scratch = (tau, e3, x_new, jac_new, r_new, err_new, err, new, dq, hjac, herr, refs, q)
    return samples, ws, vw, kernels.workspace(wide, nq), scratch


@kernel
def relax_arrays(
    kin: tuple, support: np.ndarray, frames: np.ndarray, joints: np.ndarray, goals: tuple, target: np.ndarray,
    limits: np.ndarray, q0: np.ndarray, grid: np.ndarray, float_settings: np.ndarray, int_settings: np.ndarray,
    volume: tuple,
) -> tuple:  # pragma: no cover
    """One relaxation towards fixed goals and paths; returns (n, t, q, x, jac, err, rotations, tau) of its samples.

    Args:
        kin: the kinematic program's arrays (:attr:`~pmp_schema.network.kinematics.KinematicProgram.arrays`).
        support: the joints carrying the task frames.
        frames: the task frames (Pinocchio ids), one per task.
        joints: (6, nq) the plan's admittance, linear torque b and k, lower and upper limits, and
            speed bounds (rad/s; read when ``int_settings[I_SPEED]``: a step faster than them is scaled down
            to them, and the terminal hold is off).
        goals: (kinds, rotations, weights, paths, lengths, durations) per task: its goal kind
            (:mod:`pmp_schema.network.rotations`), its (3, 3) wrist goal, its weight (m/rad; 1 for a
            position), and a moving attractor's points (m, padded), their count and duration (s).
        target: (rows,) the stacked targets of the fixed position tasks (m; the other rows unused).
        limits: per task, the residual below which the terminal hold stops (m, weighted rad:
            :meth:`BoundNetwork.hold_limits`).
        q0: the start (rad or m).
        grid: the planned sample times (s).
        float_settings: the float settings, indexed by the ``F_*`` constants.
        int_settings: the integer settings, indexed by the ``I_*`` constants.
        volume: the volume fields' spheres and items (:mod:`~pmp_schema.network.engine.volume_kernels`;
            :func:`~pmp_schema.network.engine.volume_kernels.empty_volume` for none): their
            repulsion and their hard rows, as the Python loop's torque fields and contacts.

    Returns:
        The number of samples n, then arrays whose first n rows hold the samples: times (s),
        configurations, task positions, task rows, the error each interval's step solved for (row 0
        unused), the task frames' rotations and the volume's torque (N m). The terminal hold is
        folded into the last sample.
    """
    work = loop_workspace(kin, frames, target, q0, grid, int_settings, volume)
    return relax_into(work, kin, support, frames, joints, goals, target, limits, q0, grid, float_settings,
                      int_settings, volume)


@kernel
def relax_into(
    work: tuple, kin: tuple, support: np.ndarray, frames: np.ndarray, joints: np.ndarray, goals: tuple,
    target: np.ndarray, limits: np.ndarray, q0: np.ndarray, grid: np.ndarray, float_settings: np.ndarray,
    int_settings: np.ndarray, volume: tuple,
) -> tuple:  # pragma: no cover
    """:func:`relax_arrays` into the arrays of ``work`` (:func:`loop_workspace`), which it returns its samples in.

    The samples' arrays are those of ``work``: the next relaxation in the same workspace overwrites them.
    """
    kinds, rotations, weights = goals[0], goals[1], goals[2]
    nq, rows, nf = q0.shape[0], target.shape[0], frames.shape[0]
    duration, alpha, rate = float_settings[F_DURATION], float_settings[F_ALPHA], float_settings[F_RATE]
    nl2, max_gain = float_settings[F_NONLINEARITY] ** 2, float_settings[F_MAX_GAIN]
    levenberg = float_settings[F_LEVENBERG]
    passes, stops, max_splits = int_settings[I_PASSES], int_settings[I_STOPS] != 0, int_settings[I_MAX_SPLITS]
    bounded = int_settings[I_SPEED] != 0
    (ts, qs, xs, jacs, errs, rs, taus), ws, vw, step_ws = work[0], work[1], work[2], work[3]
    tau, e3, x_new, jac_new, r_new, err_new, err, new, dq, hjac, herr, refs, q = work[4]
    items = volume[3].shape[0]
    q[:] = q0
    _pose(kin, support, frames, weights, kinds, q, ws, xs[0], jacs[0], rs[0])
    depth = -np.inf  # how deep the items are inside their floors at q (m)
    if items:  # (without volume fields their calls are skipped: passing their tuples costs more than a step)
        torque_into(kin, volume, q, vw, taus[0])
        depth = deepest_into(kin, volume, q, vw)
    long_way = int_settings[I_LONG_WAY] != 0
    if long_way:  # the rotation errors at the start: which way is the long one
        for i in range(nf):
            if kinds[i] == ROTATION:
                goal_error_into(ROTATION, rotations[i], rs[0, i], refs[i])
    ts[0], qs[0] = 0.0, q
    n, t, k, splits, t_next = 1, 0.0, 1, 0, grid[1]
    while True:
        gain = gate_gain(t, t_next, duration, alpha, rate, int_settings[I_INTEGRAL] != 0)
        splittable = splits < max_splits and t_next - t > 1e-4 * duration
        if max_gain > 0 and gain > max_gain and splittable:
            t_next, splits = 0.5 * (t + t_next), splits + 1
            continue
        scale, damping = kernels.coefficients(gain, float_settings[F_K], float_settings[F_MU],
                                              int_settings[I_NORMALISED] != 0)
        h = (t_next - t) * ((1.0 - _profile(min(max(t / duration, 0.0), 1.0))) if int_settings[I_FADE] != 0 else 1.0)
        _error(goals, rotations, target, t_next, xs[n - 1], rs[n - 1], refs, long_way, e3, err)
        if not np.isfinite(gain):  # the interval that ends at T: a Gauss-Newton step
            damping = kernels.gauss_newton_damping(err, levenberg)
        if items:
            volume_step_into(kin, volume, vw, jacs[n - 1], joints, scale, damping, err, h, taus[n - 1], q, passes,
                             stops, step_ws, hjac, herr, new)
        else:
            kernels.robust_step_into(jacs[n - 1], joints, scale, damping, rows, err, h, taus[n - 1], q, passes, stops,
                                     step_ws, new)
        if bounded:  # the admittance drops for a step that is too fast, as the Python loop's
            ratio = -np.inf
            for c in range(nq):
                ratio = max(ratio, abs(new[c] - q[c]) / (joints[5, c] * (t_next - t)))
            if ratio > 1.0:
                for c in range(nq):
                    new[c] = q[c] + (new[c] - q[c]) / ratio
        _pose(kin, support, frames, weights, kinds, new, ws, x_new, jac_new, r_new)
        if splittable and nl2 > 0:
            _error(goals, rotations, target, t_next, x_new, r_new, refs, long_way, e3, err_new)
            for c in range(nq):
                dq[c] = new[c] - q[c]
            miss2, pred2 = kernels.misprediction(err, err_new, jacs[n - 1], dq)
            if miss2 > nl2 * pred2 + 1e-8:  # too curved for one step: half the interval
                t_next, splits = 0.5 * (t + t_next), splits + 1
                continue
        if items:
            depth_new = deepest_into(kin, volume, new, vw)
            if through_contact(depth, depth_new):
                if splittable:  # through a contact: half the interval
                    t_next, splits = 0.5 * (t + t_next), splits + 1
                    continue
                depth_new = _shortened(kin, volume, vw, depth, q, new)  # the splits spent: a shorter step
                _pose(kin, support, frames, weights, kinds, new, ws, x_new, jac_new, r_new)
            if depth_new > CONTACT_TOLERANCE:
                _onto_contacts(kin, support, frames, weights, kinds, joints, volume, vw, passes, stops, step_ws, hjac,
                               herr, ws, new, x_new, jac_new, r_new)
                depth_new = deepest_into(kin, volume, new, vw)
            depth = depth_new
        t = t_next
        q[:] = new
        ts[n], qs[n], xs[n], jacs[n], errs[n], rs[n] = t, q, x_new, jac_new, err, r_new
        if items:
            torque_into(kin, volume, q, vw, taus[n])
        n += 1
        if t >= duration:
            break
        while grid[k] <= t:
            k += 1
        t_next = grid[k]
    moved = False
    for _ in range(0 if bounded else int_settings[I_TERMINAL]):  # the terminal hold (none under speed bounds)
        _error(goals, rotations, target, duration, xs[n - 1], rs[n - 1], refs, long_way, e3, err)
        if kernels.settled(err, limits):
            break
        damping = kernels.gauss_newton_damping(err, levenberg)
        shortened = False
        if items:
            volume_step_into(kin, volume, vw, jacs[n - 1], joints, 1.0, damping, err, 0.0, tau, q, passes, stops,
                             step_ws, hjac, herr, new)
            # as the Python loop's hold: a step beyond the bound is shortened to it; from inside a contact
            # it is a leap along a contact row, not a settling: the hold ends pressed back onto the contact
            shortened = kernels.bounded_into(q, new, kernels.GN_STEP)
            if shortened and deepest_into(kin, volume, q, vw) > CONTACT_TOLERANCE:
                _onto_contacts(kin, support, frames, weights, kinds, joints, volume, vw, passes, stops, step_ws,
                               hjac, herr, ws, q, xs[n - 1], jacs[n - 1], rs[n - 1])
                qs[n - 1], moved = q, True
                break
        else:
            kernels.robust_step_into(jacs[n - 1], joints, 1.0, damping, rows, err, 0.0, tau, q, passes, stops,
                                     step_ws, new)
        still = kernels.stalled(q, new, err)
        _pose(kin, support, frames, weights, kinds, new, ws, xs[n - 1], jacs[n - 1], rs[n - 1])
        if items and deepest_into(kin, volume, new, vw) > CONTACT_TOLERANCE:
            _onto_contacts(kin, support, frames, weights, kinds, joints, volume, vw, passes, stops, step_ws, hjac,
                           herr, ws, new, xs[n - 1], jacs[n - 1], rs[n - 1])
            if deepest_into(kin, volume, new, vw) > CONTACT_TOLERANCE:  # not pressed back out: not taken
                _pose(kin, support, frames, weights, kinds, q, ws, xs[n - 1], jacs[n - 1], rs[n - 1])
                break
        if shortened:  # no longer Gauss-Newton's step: taken only where it goes down the error
            _error(goals, rotations, target, duration, xs[n - 1], rs[n - 1], refs, long_way, e3, err_new)
            if not kernels.descends(err, err_new):
                _pose(kin, support, frames, weights, kinds, q, ws, xs[n - 1], jacs[n - 1], rs[n - 1])
                break
        q[:] = new
        qs[n - 1] = q
        moved = True
        if still:  # the joints left no way down the error (kernels.STALL)
            break
    if moved and items:
        torque_into(kin, volume, q, vw, taus[n - 1])
    return n, ts, qs, xs, jacs, errs, rs, taus


@kernel
def _shortened(kin: tuple, volume: tuple, vw: tuple, depth: float, q: np.ndarray,
               new: np.ndarray) -> float:  # pragma: no cover
    """The step to ``new`` halved in length until it no longer goes through a contact (in place), its depth (m).

    At most :data:`~pmp_schema.network.engine.volume_kernels.SHORTENINGS` halvings; a step still through
    a contact after them is not taken (``new`` = q), as the Python loop's ``_shortened``.
    """
    for _ in range(SHORTENINGS):
        shorten_into(q, new)
        depth_new = deepest_into(kin, volume, new, vw)
        if not through_contact(depth, depth_new):
            return depth_new
    new[:] = q
    return deepest_into(kin, volume, q, vw)


@kernel
def _onto_contacts(kin: tuple, support: np.ndarray, frames: np.ndarray, weights: np.ndarray, kinds: np.ndarray,
                   joints: np.ndarray, volume: tuple, vw: tuple, passes: int, stops: bool, step_ws: tuple,
                   hjac: np.ndarray, herr: np.ndarray, ws: tuple, q: np.ndarray, x: np.ndarray, jac: np.ndarray,
                   rot: np.ndarray) -> None:  # pragma: no cover
    """Gauss-Newton steps whose hard rows move the items back onto their clearance, q and its pose in place.

    The task rows hold still meanwhile (zero error), as the Python loop's ``_onto_contacts``.
    """
    rows, nq = jac.shape[0], q.shape[0]
    zero, new = np.zeros(nq), np.empty(nq)  # (zero: the task rows' error and the intrinsic torque)
    for _ in range(3):
        if not deepest_into(kin, volume, q, vw) > CONTACT_TOLERANCE:
            break
        for i in range(rows):
            herr[i] = 0.0
            for c in range(nq):
                hjac[i, c] = jac[i, c]
        hard = rows_into(kin, volume, q, zero, vw, hjac, herr, rows)
        hard_step_into(hjac, joints, 1.0, kernels.GN_DAMPING, rows, herr, rows + hard, 0.0, zero, q, passes, stops,
                       step_ws, new)
        q[:] = new
        _pose(kin, support, frames, weights, kinds, q, ws, x, jac, rot)


@kernel(inline=True)
def final_errors(goals: tuple, rotations: np.ndarray, targets: np.ndarray, t: float, x: np.ndarray, rot: np.ndarray,
                 refs: np.ndarray, e3: np.ndarray, err: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
    """Each task's final error into ``out`` (tasks,): m towards the attractor itself, rad to a wrist goal.

    As :meth:`BoundNetwork.residuals`: the distance of its three rows of the error at the last sample
    (time t, task positions x, frame rotations rot), divided by its weight; wrist goals the short
    way round. ``refs``, ``e3`` and ``err``: scratch of (tasks, 3), 3 and rows.
    """
    weights = goals[2]
    _error(goals, rotations, targets, t, x, rot, refs, False, e3, err)
    for k in range(out.shape[0]):
        out[k] = kernels.distance(err[3 * k], err[3 * k + 1], err[3 * k + 2]) / weights[k]


@kernel(inline=True)
def below(errors: np.ndarray, tolerances: np.ndarray) -> bool:  # pragma: no cover
    """The verdict of :func:`~pmp_schema.network.rollout.reached`: every error below its tolerance (NaN: not)."""
    for k in range(errors.shape[0]):
        if not errors[k] < tolerances[k]:
            return False
    return True


@kernel
def relax_measured(
    kin: tuple, support: np.ndarray, frames: np.ndarray, joints: np.ndarray, goals: tuple, limits: np.ndarray,
    tolerances: np.ndarray, grid: np.ndarray, float_settings: np.ndarray, int_settings: np.ndarray, volume: tuple,
    pulls: np.ndarray, targets: np.ndarray, q0: np.ndarray, out: np.ndarray,
) -> tuple:  # pragma: no cover
    """:func:`relax_arrays` towards ``pulls``, its final errors and verdict towards ``targets``, as :func:`relax_many`.

    The plan's arrays first (as :func:`relax_arrays`; ``tolerances`` per task, m or rad), then what
    changes from call to call: ``pulls`` are where the attractors pull from, ``targets`` the
    attractors themselves (they differ for targets beyond
    :data:`~pmp_schema.network.engine.bound.MAX_PULL`), q0 the start.

    ``out`` (tasks + nq + cap (1 + nq) items, ``cap`` the :func:`capacity`) receives the (tasks,)
    final errors (:func:`final_errors`), the last configuration (nq), the samples' times (s, cap)
    and configurations (cap x nq), of which the first n are the relaxation's. The caller's array,
    not one made here: handing an array made in compiled code to Python costs more than making it
    there, and this call is the covert reach's. Its other samples stay behind; the same call of
    :func:`relax_arrays` gives them again, bit for bit, when a rollout's trajectories are read.

    Returns:
        The number of samples n, and whether every error is below its tolerance (:func:`below`).
    """
    work = loop_workspace(kin, frames, pulls, q0, grid, int_settings, volume)
    n, ts, qs, xs, _, _, rs, _ = relax_into(work, kin, support, frames, joints, goals, pulls, limits, q0, grid,
                                            float_settings, int_settings, volume)
    nq, tasks, cap = q0.shape[0], limits.shape[0], ts.shape[0]
    if out.shape[0] != tasks + nq + cap * (1 + nq):
        raise ValueError("relax_measured: out must hold tasks + nq + capacity * (1 + nq) items")
    out[tasks : tasks + nq] = qs[n - 1]
    at = tasks + nq
    out[at : at + n] = ts[:n]
    at += cap
    for k in range(n):
        for c in range(nq):
            out[at + k * nq + c] = qs[k, c]
    scratch = work[4]  # its e3, err and refs (unread: not the long way) are free once the relaxation ended
    errors = out[:tasks]
    final_errors(goals, goals[1], targets, ts[n - 1], xs[n - 1], rs[n - 1], scratch[11], scratch[1], scratch[6],
                 errors)
    return n, below(errors, tolerances)


def measure(goals: tuple, targets: np.ndarray, out: tuple) -> np.ndarray:
    """The (tasks,) final errors of the samples ``out`` that :func:`relax_arrays` returned (:func:`final_errors`)."""
    n, ts, xs, rs = out[0], out[1], out[3], out[6]
    errors = np.empty(len(goals[0]))
    final_errors(goals, goals[1], targets, ts[n - 1], xs[n - 1], rs[n - 1], np.zeros((errors.shape[0], 3)),
                 np.empty(3), np.empty(targets.shape[0]), errors)
    return errors


def _long(kin: tuple, support: np.ndarray, frames: np.ndarray, joints: np.ndarray, goals: tuple, pulls: np.ndarray,
          *rest: object) -> bool:
    """A batch whose Python path takes longer than loading the compiled code (measured: 16 ms a reach, 4.5 s)."""
    return pulls.shape[0] >= 256


@kernel(waits=_long)
def relax_many(
    kin: tuple, support: np.ndarray, frames: np.ndarray, joints: np.ndarray, goals: tuple, pulls: np.ndarray,
    targets: np.ndarray, limits: np.ndarray, starts: np.ndarray, grid: np.ndarray, float_settings: np.ndarray,
    int_settings: np.ndarray, volume: tuple,
) -> tuple:  # pragma: no cover
    """:func:`relax_arrays` for each row of ``pulls`` (N, rows) from the start in the same row of ``starts``.

    ``pulls`` are where the attractors pull from, ``targets`` the attractors themselves (they differ
    for targets beyond :data:`~pmp_schema.network.engine.bound.MAX_PULL`). ``goals`` is as for
    :func:`relax_arrays`, but with rotations (N, tasks, 3, 3), one row per relaxation; ``volume`` as there.
    The rows share one :func:`loop_workspace` (without volume fields; with them each row has its own).

    Returns:
        (N, nq) final configurations, (N, tasks) final errors (m for a position, rad for a wrist
        goal), and (N, nq) each joint's lowest and highest value over the samples of the movement.
    """
    kinds, rotations = goals[0], goals[1]
    m, nq, tasks = pulls.shape[0], starts.shape[1], limits.shape[0]
    q_final, errors = np.empty((m, nq)), np.empty((m, tasks))
    q_min, q_max = np.empty((m, nq)), np.empty((m, nq))
    e3, err, refs = np.empty(3), np.empty(pulls.shape[1]), np.zeros((tasks, 3))
    if m == 0:
        return q_final, errors, q_min, q_max
    fresh = volume[3].shape[0] > 0  # the volume's scratch holds a relaxation's contacts: one workspace per row
    work = loop_workspace(kin, frames, pulls[0], starts[0], grid, int_settings, volume)
    for i in range(m):
        if fresh and i:
            work = loop_workspace(kin, frames, pulls[i], starts[i], grid, int_settings, volume)
        row = (kinds, rotations[i], goals[2], goals[3], goals[4], goals[5])
        n, ts, qs, xs, _, _, rs, _ = relax_into(work, kin, support, frames, joints, row, pulls[i], limits, starts[i],
                                                grid, float_settings, int_settings, volume)
        q_final[i] = qs[n - 1]
        final_errors(row, rotations[i], targets[i], ts[n - 1], xs[n - 1], rs[n - 1], refs, e3, err, errors[i])
        for c in range(nq):
            lo = hi = qs[0, c]
            for s in range(1, n):
                lo, hi = min(lo, qs[s, c]), max(hi, qs[s, c])
            q_min[i, c], q_max[i, c] = lo, hi
    return q_final, errors, q_min, q_max


#: (model id, task frames) -> (model, program arrays, support, frames, supported): once per model and task.
_PARTS: dict[tuple[int, tuple[int, ...]], tuple] = {}


class LoopArrays(NamedTuple):
    """What :func:`relax_arrays` takes of a plan besides its ``joints``."""

    kin: tuple[np.ndarray, ...]
    support: np.ndarray
    frames: np.ndarray
    goals: tuple[np.ndarray, ...]  # per task: goal kind, (3, 3) wrist goal, weight, path, its length and duration
    target: np.ndarray  # the stacked pulls of the position tasks (m)
    tolerances: np.ndarray  # per task, the error below which it counts as reached (m or rad)
    limits: np.ndarray  # per task, the residual below which the terminal hold stops (m, weighted rad)
    volume: tuple  # the volume fields' spheres and items (volume_kernels), empty without them


def loop_arrays(plan: BoundNetwork, tolerance: float, angle_tolerance: float = 1e-2) -> LoopArrays | None:
    """The plan's arrays for the compiled loop, or None if some part of it needs Python.

    Args:
        plan: the plan.
        tolerance: the relaxation's position tolerance (m), for position tasks without their own.
        angle_tolerance: its angle tolerance (rad), for wrist tasks without their own.

    """
    if plan.goals is None or plan.volume is None or plan.extra_frames or plan.model.nq != plan.model.nv:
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
    kinds, rotations, weights, target, paths, lengths, durations = plan.goals
    tolerances = np.array(plan.tolerances(tolerance, angle_tolerance))
    return LoopArrays(found[1], found[2], found[3], (kinds, rotations, weights, paths, lengths, durations), target,
                        tolerances, plan.hold_limits(tolerance, angle_tolerance),
                        compile_volume(plan.volume, found[1], plan.model.nv))


@functools.lru_cache(maxsize=256)
def settings_arrays(st: RelaxationSettings, duration: float, stops: bool,
                    bounded: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The planned grid and the ``float_settings`` and ``int_settings`` of :func:`relax_arrays` (read-only).

    ``stops``: joints stop at their limits; ``bounded``: the plan has speed bounds (``joints[5]``).
    """
    k = st.stiffness
    float_settings = np.array([duration, st.alpha, st.tracking_rate, k.k, k.mu, st.nonlinearity, st.max_gain,
                               st.levenberg])
    int_settings = np.array([st.gate_integral, k.normalised, st.fade_intrinsic, st.limit_passes, stops, st.max_splits,
                     st.terminal_iterations, st.long_way, bounded], dtype=np.int64)
    float_settings.setflags(write=False)
    int_settings.setflags(write=False)
    return st.grid(duration), float_settings, int_settings


def integrate(plan: BoundNetwork, cp: LoopArrays, q: np.ndarray, duration: float,
              st: RelaxationSettings) -> SampleArrays:
    """The relaxation's samples from the compiled loop (see :func:`relax_arrays`)."""
    grid, float_settings, int_settings = settings_arrays(st, duration, plan.stops, plan.speed is not None)
    return sample_arrays(plan, *relax_arrays(cp.kin, cp.support, cp.frames, plan.joints, cp.goals, cp.target,
                                             cp.limits, q, grid, float_settings, int_settings, cp.volume),
                        long_way=st.long_way)


def sample_arrays(plan: BoundNetwork, n: int, ts: np.ndarray, qs: np.ndarray, xs: np.ndarray, jacs: np.ndarray,
                  errs: np.ndarray, rs: np.ndarray, taus: np.ndarray, *, long_way: bool = False) -> SampleArrays:
    """The samples of what :func:`relax_arrays` returns for the plan (``long_way``: the settings' of that run)."""
    first = Pose(xs[0], jacs[0], None if plan.target is not None else tuple(rs[0]))
    if long_way and first.rotations is not None:  # the rollout's first and last forces, as the loop's
        plan.turn_long_way(first)
    last = Pose(xs[n - 1], jacs[n - 1], None if plan.target is not None else tuple(rs[n - 1]))
    return SampleArrays(ts[:n], qs[:n], xs[:n], jacs[:n], errs[:n], taus[:n] if plan.torques else None, first, last)
