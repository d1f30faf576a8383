"""The relaxation engine: the TBG-gated elastic flow of the network, integrated as the stiff ODE it is.

The flow of the paper's Eq. 3, for all effectors at once, with intrinsic torques tau_int:

    q_dot = A (Gamma(t) J^T F + tau_int),    F = K (x_T - x).

Every goal, field and constraint is a contribution (:mod:`pmp_schema.network.contributions`); the
engine alone owns the step (:mod:`~pmp_schema.network.engine.step`), the step control, the joint
range stops, the terminal hold, the sampling and the rollout. Each TBG interval is one linearly
implicit Euler step; an interval whose outcome misses its own linear prediction by more than
``nonlinearity`` is halved; at t = T the terminal attractor holds on with Gauss-Newton steps.

A plan made of compiled parts only (fixed targets and wrist goals, moving attractors along points,
linear fields, the stops and speed bounds, the volume fields, on joints the compiled kinematics cover) runs this loop
whole in compiled code (:mod:`~pmp_schema.network.engine.compiled`); the others run it here in
Python, with the same step kernel. The tests run both on the same plans.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence

import numpy as np

from pmp_schema.errors import InvalidParameterError
from pmp_schema.network.assembly import Network
from pmp_schema.network.contributions.base import Contribution
from pmp_schema.network.engine import compiled, kernels
from pmp_schema.network.engine.bound import BoundNetwork, Pose, pull_point
from pmp_schema.network.engine.collision_verdicts import collision_verdict
from pmp_schema.network.engine.reference import GraphSolver
from pmp_schema.network.engine.sampling import Samples, build_rollout, trajectories, verdict
from pmp_schema.network.engine.step import GN_DAMPING, KernelSolver, Solver, coefficients, step
from pmp_schema.network.engine.toward import relax_toward
from pmp_schema.network.engine.volume_kernels import CONTACT_TOLERANCE, SHORTENINGS, shorten_into, through_contact
from pmp_schema.network.rollout import Rollout
from pmp_schema.network.rotations import goal_error
from pmp_schema.network.settings import RelaxationSettings

_COMPILED = KernelSolver()
ENGINES = ("default", "reference")


def relax(
    network: Network,
    goals: Sequence[Contribution],
    q0: np.ndarray,
    *,
    duration: float = 1.0,
    fields: Sequence[Contribution] = (),
    settings: RelaxationSettings | None = None,
    engine: str = "default",
) -> Rollout:
    """Relax the network from q0 under the goals and fields; return the four trajectories.

    Args:
        network: the assembled network; the goals must pull each of its effectors once.
        goals: goals (point attractors, moving attractors, orientations).
        q0: start configuration (rad), inside the model's joint limits.
        duration: movement time T (s).
        fields: fields and constraints superposed on the goals.
        settings: integration settings.
        engine: "default" (compiled arrays) or "reference" (the step walked through the graph, node
            by node; slow on purpose, the check of the default).

    Returns:
        The rollout; ``reached`` is False (not an error) when a target stays out of reach.

    Raises:
        InvalidTargetError: the position goals do not pull each of the network's effectors once.

    """
    st = settings or RelaxationSettings()
    contributions = [*goals, *fields]
    plan, cp = prepare(network, contributions, q0, st, engine=engine)
    if cp is not None:  # no Python part in the loop: it runs whole in compiled code
        return relax_compiled(plan, cp, q0, duration, st)
    q = np.array(q0, dtype=float)
    solver = _COMPILED if engine == "default" else GraphSolver(network)
    r = build_rollout(plan, solver, _integrate(plan, solver, q, float(duration), st).arrays(plan), st)
    return collision_verdict(network, contributions, r)


def prepare(network: Network, contributions: Sequence[Contribution], q0: np.ndarray, settings: RelaxationSettings,
            *, engine: str = "default") -> tuple[BoundNetwork, compiled.LoopArrays | None]:
    """The plan of a relaxation from q0, and its compiled arrays when every part of it is compiled (else None).

    A plan of fixed position targets and its arrays serve every relaxation that differs only in
    where the targets are (:meth:`BoundNetwork.retargeted`, :func:`relax_compiled`).
    """
    if engine not in ENGINES:
        raise InvalidParameterError(f"engine must be one of {ENGINES}, got {engine!r}")
    plan = BoundNetwork(network, contributions, np.array(q0, dtype=float))
    if engine != "default":
        return plan, None
    return plan, compiled.loop_arrays(plan, settings.position_tolerance, settings.angle_tolerance)


def relax_compiled(plan: BoundNetwork, cp: compiled.LoopArrays, q0: np.ndarray, duration: float,
                   settings: RelaxationSettings) -> Rollout:
    """The relaxation of a plan made of compiled parts only, its whole loop in one compiled call."""
    if plan.retargetable:
        return relax_toward(plan, cp, [t.target for t in plan.tasks], q0, duration, settings)  # its verdict with it
    samples = compiled.integrate(plan, cp, np.ascontiguousarray(q0, dtype=float), float(duration), settings)
    r = build_rollout(plan, _COMPILED, samples, settings)
    return collision_verdict(plan.network, plan.contributions, r) if plan.contacts else r


def relax_turned(plan: BoundNetwork, cp: compiled.LoopArrays, goals: Sequence[np.ndarray | None], q0: np.ndarray,
                 duration: float, settings: RelaxationSettings, replan: Callable[[], BoundNetwork]) -> Rollout:
    """The compiled relaxation of a plan of fixed targets and wrist goals towards other ones (pose goals elsewhere).

    Args:
        plan: the bound plan, every task a fixed position target or a fixed wrist goal.
        cp: its compiled arrays.
        goals: per task of ``plan``, in order: a position task's target (m), a wrist task's (3, 3)
            goal of the same kind, or None to keep the plan's own.
        q0: the start (rad or m).
        duration: movement time (s).
        settings: the relaxation's settings.
        replan: builds the plan of these goals (the one :func:`relax` would bind): called only when
            the rollout's lazy fields are first read.

    Returns:
        The rollout of :func:`relax_compiled` on ``replan()``, at the cost of the compiled call and
        the verdict (the final errors the short way round, as :meth:`BoundNetwork.true_error`).
    """
    grid, float_settings, int_settings = compiled.settings_arrays(settings, duration, plan.stops,
                                                                  plan.speed is not None)
    wrists, target, true = cp.goals[1].copy(), cp.target.copy(), np.zeros(plan.rows)
    for i, (task, goal) in enumerate(zip(plan.tasks, goals, strict=True)):
        if task.angular:
            wrists[i] = task.goal if goal is None else goal
        else:
            true[3 * i : 3 * i + 3] = task.target if goal is None else goal
            target[3 * i : 3 * i + 3] = pull_point(true[3 * i : 3 * i + 3])
    out = compiled.relax_arrays(cp.kin, cp.support, cp.frames, plan.joints, (cp.goals[0], wrists, *cp.goals[2:]),
                                target, cp.limits, np.ascontiguousarray(q0, dtype=float), grid, float_settings,
                                int_settings, cp.volume)
    n, ts, qs, xs, rs = out[0], out[1], out[2], out[3], out[6]
    err = true - xs[n - 1]
    for i, task in enumerate(plan.tasks):
        if task.angular:
            err[3 * i : 3 * i + 3] = task.weight * goal_error(task.goal_kind, wrists[i], rs[n - 1, i])
    error, angle, ok = verdict(plan, err, settings)
    rollout = Rollout.lazy(functools.partial(_turned_trajectories, replan, out, settings), {
        "t": ts[:n], "q": qs[:n], "error": error, "reached": ok, "q_final": qs[n - 1].copy(),
        "joint_names": plan.network.joint_names, "tolerance": settings.position_tolerance,
        "angle_tolerance": settings.angle_tolerance, "angle_error": angle})
    plan.network.hold(rollout)
    return collision_verdict(plan.network, plan.contributions, rollout) if plan.contacts else rollout


def _turned_trajectories(replan: Callable[[], BoundNetwork], out: tuple, settings: RelaxationSettings) -> dict:
    plan = replan()
    return trajectories(plan, _COMPILED, compiled.sample_arrays(plan, *out, long_way=settings.long_way), settings)


def _integrate(plan: BoundNetwork, solver: Solver, q: np.ndarray, duration: float, st: RelaxationSettings) -> Samples:
    """The movement from q over the planned grid, with step control; then the terminal hold."""
    gate, planned = st.gate(duration), st.grid(duration).tolist()
    pose = plan.pose(q)
    if st.long_way and pose.rotations is not None:
        plan.turn_long_way(pose)
    out = Samples([0.0], [q], [pose], [None], [plan.nonlinear(q, 0.0)])
    t, k, splits = 0.0, 1, 0
    t_next = planned[1]
    check, nl2 = st.nonlinearity > 0, st.nonlinearity**2
    restore = plan.reads_data or solver.reads_data
    depth = _depth(plan, q)  # how deep the guarded items are inside their floors at q (m; <= 0: none)
    while True:
        gain = gate.gain(t, t_next)
        splittable = splits < st.max_splits and t_next - t > 1e-4 * duration
        if st.max_gain and gain > st.max_gain and splittable:
            t_next = 0.5 * (t + t_next)  # the gate grows fast here: a shorter step follows the flow
            splits += 1
            continue
        scale, damping = coefficients(gain, st.stiffness)
        h = (t_next - t) * ((1.0 - gate.xi(t)) if st.fade_intrinsic else 1.0)
        err = plan.error(t_next, pose)
        if not np.isfinite(gain):  # the interval that ends at T: a Gauss-Newton step
            damping = kernels.gauss_newton_damping(err, st.levenberg)
        new = step(plan, solver, q, pose, err, h, out.tau_extra[-1], scale, damping, passes=st.limit_passes)
        if plan.speed is not None:  # the admittance drops for a step that is too fast
            ratio = float(np.max(np.abs(new - q) / (plan.speed * (t_next - t))))
            if ratio > 1.0:
                new = q + (new - q) / ratio
        pose_new = plan.pose(new)
        curved = splittable and check and _curved(plan, err, pose, pose_new, new - q, t_next, nl2)
        depth_new = -np.inf if curved else _depth(plan, new)  # (a curved step is halved whatever its depth)
        if curved or (splittable and through_contact(depth, depth_new)):
            t_next = 0.5 * (t + t_next)  # too curved for one step, or through a contact: half the interval
            splits += 1
            if restore:  # the fields read the data at q again
                plan.pose(q)
            continue
        if through_contact(depth, depth_new):  # the splits spent: a shorter step
            new, pose_new, depth_new = _shortened(plan, depth, q, new)
        if depth_new > CONTACT_TOLERANCE:  # no more halving, or no deeper: press the points back onto their surfaces
            new, pose_new = _onto_contacts(plan, solver, new, pose_new, st)
            depth_new = _depth(plan, new)
        q, pose, t, depth = new, pose_new, t_next, depth_new
        out.append(t, q, pose, err, plan.nonlinear(q, t) if plan.torques else plan.zero)
        if t >= duration:
            break
        while planned[k] <= t:
            k += 1
        t_next = planned[k]
    if plan.speed is None:
        _hold(plan, solver, out, duration, st)
    return out


def _shortened(plan: BoundNetwork, depth: float, q: np.ndarray, new: np.ndarray) -> tuple[np.ndarray, Pose, float]:
    """The step to ``new`` halved in length until it no longer goes through a contact: its end, pose and depth (m).

    At most :data:`~pmp_schema.network.engine.volume_kernels.SHORTENINGS` halvings; a step still through
    a contact after them is not taken (q), as the compiled loop's.
    """
    new = new.copy()
    for _ in range(SHORTENINGS):
        shorten_into(q, new)
        pose = plan.pose(new)  # (the depth reads the data at new)
        depth_new = _depth(plan, new)
        if not through_contact(depth, depth_new):
            return new, pose, depth_new
    pose = plan.pose(q)
    return q.copy(), pose, _depth(plan, q)


def _curved(plan: BoundNetwork, err: np.ndarray, pose: Pose, pose_new: Pose, dq: np.ndarray, t: float,
            nl2: float) -> bool:
    """The step's outcome misses its own linear prediction by more than the nonlinearity allows."""
    miss2, pred2 = kernels.misprediction(err, plan.error(t, pose_new), pose.jac, dq)
    return miss2 > nl2 * pred2 + 1e-8


def _depth(plan: BoundNetwork, q: np.ndarray) -> float:
    """How deep (m) the deepest guarded item is inside its floor at q, -inf when none is; the data hold q."""
    if not plan.contacts:
        return -np.inf
    rows = plan.hard_rows(q, plan.zero)
    return -np.inf if rows is None else float(np.max(rows[1]))


def _breaks_contact(plan: BoundNetwork, q: np.ndarray) -> bool:
    """A guarded point ended more than 1 um inside what it must keep out of (contacts are linear predictions)."""
    return _depth(plan, q) > CONTACT_TOLERANCE


def _onto_contacts(plan: BoundNetwork, solver: Solver, q: np.ndarray, pose: Pose,
                   st: RelaxationSettings) -> tuple[np.ndarray, Pose]:
    """Gauss-Newton steps whose contact rows move the guarded points back onto their surfaces.

    The task rows hold still meanwhile (zero error): a pull towards a target inside the obstacle
    would slide the points along the tangent of their contacts, and the curved surface lets them
    sink deeper with every such step.
    """
    still = np.zeros(plan.rows)
    for _ in range(3):
        hard = plan.hard_rows(q, plan.zero)
        if hard is None or float(np.max(hard[1])) <= CONTACT_TOLERANCE:
            break
        q = solver.step(plan, pose, q, still, 0.0, plan.zero, 1.0, GN_DAMPING, hard,
                        passes=st.limit_passes, stops=plan.stops)
        pose = plan.pose(q)
    return q, pose


def _hold(plan: BoundNetwork, solver: Solver, out: Samples, duration: float, st: RelaxationSettings) -> None:
    """The terminal attractor's hold at t = T, folded into the last sample.

    Gauss-Newton steps while the residual is above 0.9 of the tolerance (sub-millimetre motion),
    up to a step shorter than :data:`~pmp_schema.network.engine.kernels.STALL` of the error; with
    contacts, no step moves a joint further than :data:`~pmp_schema.network.engine.kernels.GN_STEP`:
    a longer one is shortened to it and taken only where it goes down the error, each checked against
    the contacts where it ends as the relaxation's own steps are (from inside a contact the hold ends
    instead, pressed back onto it), and the hold ends before a step that ends inside a contact that
    three Gauss-Newton steps cannot press it back out of (a random restart of an iCub arm had ended
    6 mm inside a sphere's clearance at t = T). A hold that ended at its first long step had left
    27 of 100 xarm reaches with SelfCollision 5-90 cm short at T, no pair near, for a retry (9
    after; 39 with the whole hold bounded by GN_STEP instead of each step).
    """
    q, pose = out.q[-1], out.pose[-1]
    moved, limits = False, plan.hold_limits(st.position_tolerance, st.angle_tolerance)
    for _ in range(st.terminal_iterations):
        err = plan.error(duration, pose)
        if kernels.settled(err, limits):
            break
        new = step(plan, solver, q, pose, err, 0.0, plan.zero, 1.0, kernels.gauss_newton_damping(err, st.levenberg),
                   passes=st.limit_passes)
        # a step beyond the bound is shortened to it; from inside a contact it is a leap along a contact
        # row, not a settling: the hold ends pressed back onto the contact
        shortened = bool(plan.contacts) and kernels.bounded_into(q, new, kernels.GN_STEP)
        if shortened and _breaks_contact(plan, q):
            q, pose = _onto_contacts(plan, solver, q, pose, st)
            moved = True
            break
        still = kernels.stalled(q, new, err)
        pressed, pressed_pose = new, plan.pose(new)
        if _breaks_contact(plan, pressed):
            pressed, pressed_pose = _onto_contacts(plan, solver, pressed, pressed_pose, st)
            if _breaks_contact(plan, pressed):  # not pressed back out: the step is not taken, the hold ends
                plan.pose(q)
                break
        if shortened and not kernels.descends(err, plan.error(duration, pressed_pose)):  # not Gauss-Newton's step
            plan.pose(q)  # taken only where it goes down the error
            break
        q, pose, moved = pressed, pressed_pose, True
        if still:  # the joints left no way down the error (kernels.STALL)
            break
    if moved:
        out.q[-1], out.pose[-1], out.tau_extra[-1] = q, pose, plan.nonlinear(q, duration)


__all__ = ["ENGINES", "prepare", "relax", "relax_compiled", "relax_turned"]
