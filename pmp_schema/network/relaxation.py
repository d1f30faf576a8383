"""Relaxation of the network: the TBG-gated elastic flow, integrated as the stiff ODE it is.

The flow of the paper's Eq. 3, for all effectors at once, with intrinsic torques tau_int:

    q_dot = A (Gamma(t) J^T F + tau_int),    F = K (x_T - x).

Each interval of the TBG grid is one linearly implicit Euler step: the elastic force is taken at
the end of the step, F = K (e - J dq), which gives

    dq = A (G J^T F + h tau_int),    (K^-1 + G J A J^T) F = e - h J A tau_int,

with G the exact integral of Gamma over the interval (:meth:`TimeBaseGenerator.gains`) and h the
interval. It is a damped least-squares step whose damping shrinks as the movement proceeds and a
Gauss-Newton step at the last interval (G infinite), so the terminal attractor's singularity does no
harm and few steps suffice. A joint that would leave its range is stopped at its limit and its
admittance set to zero for the rest of the step, so the other joints take over (JointRange).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from pmp_schema.errors import InvalidTargetError
from pmp_schema.network.assembly import Network
from pmp_schema.network.fields import FieldContext, Goal, JointVelocity, PointAttractor, TorqueField
from pmp_schema.network.implicit_step import limited_step, solve_spd, solve_step, step_coefficients
from pmp_schema.network.kernels import implicit_step
from pmp_schema.network.obstacles import Obstacle
from pmp_schema.network.orientation import Orientation
from pmp_schema.network.point_relaxation import relax_points
from pmp_schema.network.rollout import Rollout
from pmp_schema.network.settings import RelaxationSettings, schedule

_LWA = pin.LOCAL_WORLD_ALIGNED


def _linear_fields(network: Network, fields: Sequence[TorqueField], q0: np.ndarray) -> tuple | None:
    """(b, k) of tau = b - k q summed over the fields, or None if one of them is not linear in q."""
    ctx = FieldContext(np.asarray(q0, dtype=float), 0.0, network.model, network.data, network.lower,
                       network.upper, network.columns, network.effectors)
    b, k = np.zeros(network.model.nq), np.zeros(network.model.nq)
    for f in fields:
        if f.is_null:
            continue
        lin = f.linear(ctx)
        if lin is None:
            return None
        b, k = b + lin[0], k + lin[1]
    return b, k


def relax(
    network: Network,
    goals: Sequence[Goal],
    q0: np.ndarray,
    *,
    duration: float = 1.0,
    fields: Sequence[TorqueField] = (),
    settings: RelaxationSettings | None = None,
) -> Rollout:
    """Relax the network from q0 under the goals and torque fields; return the four trajectories.

    Args:
        network: the assembled network; every goal's effector must be one of its effector units.
        goals: one goal per effector of the network.
        q0: start configuration (rad), inside the model's joint limits.
        duration: movement time T (s).
        fields: torque fields superposed on the goals.
        settings: integration settings.

    Returns:
        The rollout; ``reached`` is False (not an error) when a target stays out of reach.

    Raises:
        InvalidTargetError: the position goals do not pull each of the network's effectors once.

    Point goals with intrinsic fields linear in q (the common case) take the lean, compiled path of
    :func:`~pmp_schema.network.point_relaxation.relax_points`, with step control; the same steps.

    """
    st = settings or RelaxationSettings()
    positions = [g.effector for g in goals if not isinstance(g, Orientation)]
    if sorted(positions) != sorted(network.effectors):
        raise InvalidTargetError(f"goals must pull every effector of the network once: {list(network.effectors)}, "
                                 f"got {positions}")
    times, gains, hfade = schedule(float(duration), st)
    if all(type(g) is PointAttractor for g in goals):
        lin = _linear_fields(network, fields, q0)
        if lin is not None:  # the common case: the lean relaxation
            target = np.concatenate([g.target for g in sorted(goals, key=lambda g: network.effectors.index(
                g.effector))])
            return relax_points(network, target, np.array(q0, dtype=float), times=times, lin=lin, st=st)
    model, data = network.model, network.data
    effs = network.effectors
    orients = [g for g in goals if isinstance(g, Orientation)]
    goal_of = {g.effector: g for g in goals if not isinstance(g, Orientation)}
    a = network.admittance_full
    fids = network.frame_ids.tolist()
    m, nq, n_s = len(effs), model.nq, len(times)
    lower, upper = network.lower, network.upper
    q = np.array(q0, dtype=float)
    qs = np.empty((n_s, nq))
    tau_ints = np.zeros((n_s, nq))
    xs = np.empty((n_s, 3 * m))
    fields = [f for f in fields if not f.is_null]
    obstacles = [f for f in fields if isinstance(f, Obstacle)]
    bounds = [f.bound(model.nq) for f in fields if isinstance(f, JointVelocity)]
    vmax = np.min(bounds, axis=0) if bounds else None
    fixed = all(isinstance(g, PointAttractor) for g in goal_of.values())
    if fixed:
        ts = np.broadcast_to(np.concatenate([goal_of[e].position(0.0) for e in effs]), (n_s, 3 * m))
    else:
        ts = np.array([np.concatenate([goal_of[e].position(t) for e in effs]) for t in times.tolist()])
    tol2 = (0.9 * st.tolerance) ** 2
    # Orientation goals add rows to the task: the angular Jacobian, weighted by their length.
    o_fids = [int(model.getFrameId(o.effector)) for o in orients]
    o_len = np.repeat([o.length for o in orients], 3)
    guarded = sorted({f for ob in obstacles for f in ob.guarded(effs)})
    g_fids = {f: int(model.getFrameId(f)) for f in guarded}
    rot_errs = np.zeros((n_s, 3 * len(orients)))
    rows = 3 * m + 3 * len(orients)

    def kinematics(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pin.computeJointJacobians(model, data, q)
        if m == 1 and not orients and not guarded:
            return (pin.updateFramePlacement(model, data, fids[0]).translation,
                    pin.getFrameJacobian(model, data, fids[0], _LWA)[:3])
        x = np.concatenate([pin.updateFramePlacement(model, data, f).translation for f in fids])
        jac = [pin.getFrameJacobian(model, data, f, _LWA)[:3] for f in fids]
        if orients:
            jac += [o.length * pin.getFrameJacobian(model, data, f, _LWA)[3:] for o, f in zip(orients, o_fids,
                                                                                          strict=True)]
        for f in g_fids.values():
            pin.updateFramePlacement(model, data, f)
        return x, np.vstack(jac)

    def rot_error(q: np.ndarray) -> np.ndarray:
        """Orientation rows of the task error: length x rotation error (m)."""
        return o_len * np.concatenate([o.error(data.oMf[f].rotation) for o, f in zip(orients, o_fids, strict=True)])

    def task_error(k: int, x: np.ndarray, q: np.ndarray) -> np.ndarray:
        if not orients:
            return ts[k] - x
        return np.concatenate([ts[k] - x, rot_error(q)])

    ctx = FieldContext(q, 0.0, model, data, lower, upper, network.columns, effs)
    # Fields linear in q (posture) are summed once: tau = b - k q; the others are called per sample.
    lin_b, lin_k = np.zeros(nq), np.zeros(nq)
    nonlinear = []
    for f in fields:
        lin = f.linear(ctx)
        if lin is None:
            nonlinear.append(f)
        else:
            lin_b, lin_k = lin_b + lin[0], lin_k + lin[1]

    def intrinsic(q: np.ndarray, t: float) -> np.ndarray:
        tau = lin_b - lin_k * q
        if nonlinear:
            ctx.q, ctx.t = q, t
            for f in nonlinear:
                tau = tau + f.torque(ctx)
        return tau

    def contacts(q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Constraint rows for guarded points that the step would bring inside an obstacle."""
        rows_c, rhs_c = [], []
        for ob in obstacles:
            for frame in ob.guarded(effs):
                fid = g_fids[frame]
                jp = pin.getFrameJacobian(model, data, fid, _LWA)[:3]
                p = data.oMf[fid].translation
                d, n = ob.clearance(p + jp @ dq)
                if d < 0:
                    d0, n0 = ob.clearance(p)
                    rows_c.append(n0 @ jp)
                    rhs_c.append(max(-d0, 0.0))  # stop on the clearance surface (or push back onto it)
        return (np.array(rows_c), np.array(rhs_c)) if rows_c else None

    def step(q: np.ndarray, jac: np.ndarray, err: np.ndarray, v: np.ndarray, gain: float) -> tuple:
        """Linearly implicit step; obstacle contacts become hard rows, joints stop at their limits."""
        hard = None
        if obstacles:
            dq, _ = solve_step(jac, err, a, v, None, gain, st.stiffness)
            hard = contacts(q, dq)
        if hard is None:  # the compiled step, as in the lean relaxation
            c1, c2 = step_coefficients(gain, st.stiffness)
            new, force_g, ok = implicit_step(jac, a, c1, c2, err, v, q, lower, upper, st.limit_passes)
            if ok:
                return new, force_g
        return limited_step(q, jac, err, v, gain, network, st.stiffness, passes=st.limit_passes, hard=hard)

    def elastic_force(jac: np.ndarray, err: np.ndarray) -> np.ndarray:
        """The force node at a sample, F = K (x_T - x) (N)."""
        if not st.stiffness.normalised:
            return st.stiffness.k * err
        jaj = (jac * a) @ jac.T
        jaj.reshape(-1)[:: len(jaj) + 1] += st.stiffness.mu
        return st.stiffness.k * solve_spd(jaj, err)

    # Per sample: the displacement nodes (q, x), the force nodes (F, and tau = J^T F + tau_int).
    # F at a sample after the first is the implicit step's force at the end of its interval,
    # the force that moved the joints; at the first and last samples it is K (x_T - x).
    forces = np.empty((n_s, rows))
    jacs = np.empty((n_s, rows, nq))
    x, jac = kinematics(q)
    force = elastic_force(jac, task_error(0, x, q))
    tlist = times.tolist()
    for n in range(n_s):
        qs[n], xs[n], forces[n], jacs[n] = q, x, force, jac
        if orients:
            rot_errs[n] = rot_error(q)
        tau_ints[n] = tau_int = intrinsic(q, tlist[n])
        if n == st.steps:
            break
        gain = gains[n]
        new, force_g = step(q, jac, task_error(n + 1, x, q), (hfade[n] * a) * tau_int, gain)
        if vmax is not None:  # JointVelocity: the admittance drops for a step that is too fast
            ratio = float(np.max(np.abs(new - q) / (vmax * (times[n + 1] - times[n]))))
            if ratio > 1.0:
                new = q + (new - q) / ratio
        q = new
        force = force_g / gain
        x, jac = kinematics(q)

    # The terminal attractor holds the effectors at t = T: a few more Gauss-Newton relaxations while
    # the residual is above 0.9 of the tolerance, folded into the last sample (sub-mm motion).
    zero = np.zeros(nq)
    o_tol2 = [(0.9 * o.tolerance) ** 2 for o in orients]

    def settled(err: np.ndarray) -> bool:
        if m == 1 and not orients:
            return bool(err @ err < tol2)
        pos = np.max(np.sum(err[: 3 * m].reshape(m, 3) ** 2, axis=1)) < tol2
        rot = (err[3 * m :] / o_len).reshape(-1, 3)
        return bool(pos and all(r @ r < t for r, t in zip(rot, o_tol2, strict=True)))

    err = task_error(n_s - 1, x, q)
    for _ in range(st.terminal_iterations if vmax is None else 0):
        if settled(err):
            break
        q, _ = step(q, jac, err, zero, np.inf)
        x, jac = kinematics(q)
        err = task_error(n_s - 1, x, q)
        qs[-1], xs[-1], jacs[-1] = q, x, jac
        if orients:
            rot_errs[-1] = rot_error(q)
        tau_ints[-1] = intrinsic(q, duration)
    forces[-1] = elastic_force(jac, err)
    taus = tau_ints + np.einsum("nij,ni->nj", jacs, forces) * network.moving

    final = np.sqrt(np.sum(err[: 3 * m].reshape(m, 3) ** 2, axis=1)).tolist()
    errors = dict(zip(effs, final, strict=True))
    sl = {e: slice(3 * i, 3 * i + 3) for i, e in enumerate(effs)}
    angle = {o.effector: float(np.linalg.norm(err[3 * m + 3 * i : 3 * m + 3 * i + 3]) / o.length)
             for i, o in enumerate(orients)}
    reached = all(v < st.tolerance for v in errors.values()) and all(
        angle[o.effector] < o.tolerance for o in orients)
    moment = {o.effector: forces[:, 3 * m + 3 * i : 3 * m + 3 * i + 3] * o.length for i, o in enumerate(orients)}
    return Rollout(
        t=times, q=qs, x={e: xs[:, s_] for e, s_ in sl.items()}, tau=taus, tau_intrinsic=tau_ints,
        force={e: forces[:, s_] for e, s_ in sl.items()}, target={e: ts[:, s_] for e, s_ in sl.items()},
        error=errors, reached=reached, q_final=q.copy(),
        joint_names=network.joint_names, tolerance=st.tolerance, angle_error=angle, moment=moment,
    )
