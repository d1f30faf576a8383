"""The lean relaxation for the common case: fixed point targets and intrinsic fields linear in q.

The same linearly implicit TBG steps as :func:`pmp_schema.network.relaxation.relax`, written with as
few array operations per step as the math allows, because a covert reach is what reasoning does
thousands of times. The step's small dense algebra is compiled (:mod:`pmp_schema.network.kernels`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from pmp_schema.network.assembly import Network
from pmp_schema.network.implicit_step import GN_DAMPING, limited_step, step_coefficients
from pmp_schema.network.kernels import elastic_force, implicit_point_step, implicit_step, joint_torques, misprediction
from pmp_schema.network.rollout import Rollout

if TYPE_CHECKING:
    from pmp_schema.network.settings import RelaxationSettings

_LWA = pin.LOCAL_WORLD_ALIGNED


def _xi(t: float, duration: float) -> float:
    s = min(max(t / duration, 0.0), 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


def relax_points(
    network: Network,
    target: np.ndarray,
    q0: np.ndarray,
    *,
    times: np.ndarray,
    lin: tuple[np.ndarray, np.ndarray],
    st: RelaxationSettings,
) -> Rollout:
    """Relax towards fixed targets (stacked, 3 per effector, m) with torque tau = b - k q.

    Step control: an interval whose outcome departs from the step's own linear prediction by more
    than ``st.nonlinearity`` of the predicted motion is halved (in time) and taken again, so a
    movement through a strongly curved part of the workspace gets more samples, an easy one none.
    The samples stay on the TBG's clock: the rollout still ends at the duration.

    Args:
        network: the assembled network.
        target: stacked target positions of the network's effectors (m).
        q0: start configuration (rad).
        times: the planned sample times (s), from 0 to the duration.
        lin: (b, k) of the summed linear torque fields.
        st: the relaxation settings.
    """
    model, data = network.model, network.data
    fids = network.frame_ids.tolist()
    m, nq = len(fids), model.nq
    a, moving = network.admittance_full, network.moving
    lower, upper = network.lower, network.upper
    lin_b, lin_k = lin
    stiff = st.stiffness
    duration, alpha = float(times[-1]), st.alpha
    planned = times.tolist()
    single = m == 1
    fid0 = fids[0]

    def kinematics(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pin.computeJointJacobians(model, data, q)
        if single:
            return pin.updateFramePlacement(model, data, fid0).translation, pin.getFrameJacobian(
                model, data, fid0, _LWA)[:3]
        x, jac = np.empty(3 * m), np.empty((3 * m, nq))
        for i, f in enumerate(fids):
            x[3 * i : 3 * i + 3] = pin.updateFramePlacement(model, data, f).translation
            jac[3 * i : 3 * i + 3] = pin.getFrameJacobian(model, data, f, _LWA)[:3]
        return x, jac

    q = np.array(q0, dtype=float)
    x, jac = kinematics(q)
    ts_, qs, xs, jacs, forces = [0.0], [q], [x], [jac], [None]
    t, k, splits = 0.0, 1, 0
    t_next = planned[1]
    xi0 = 0.0
    check = st.nonlinearity > 0
    nl2 = st.nonlinearity**2
    while True:
        xi1 = _xi(t_next, duration)
        gain = (xi1 - xi0) / (alpha - xi1) if alpha > xi1 else math.inf
        h = (t_next - t) * ((1.0 - xi0) if st.fade_intrinsic else 1.0)
        c1, c2 = step_coefficients(gain, stiff)
        new, force_g, ok = implicit_point_step(jac, a, c1, c2, target, x, lin_b, lin_k, h, q, lower, upper,
                                               st.limit_passes)
        if not ok:  # a singular step matrix: the general step's least squares
            v = (h * a) * (lin_b - lin_k * q)
            new, force_g = limited_step(q, jac, target - x, v, gain, network, stiff, passes=st.limit_passes)
        x_new, jac_new = kinematics(new)
        if check and splits < st.max_splits and t_next - t > 1e-4 * duration:
            miss2, pred2 = misprediction(x_new, x, jac, new - q)
            if miss2 > nl2 * pred2 + 1e-8:
                t_next = 0.5 * (t + t_next)  # too curved for one step: take half the interval
                splits += 1
                continue
        q, x, jac, t, xi0 = new, x_new, jac_new, t_next, xi1
        ts_.append(t)
        qs.append(q)
        xs.append(x)
        jacs.append(jac)
        forces.append(force_g / gain)
        if t >= duration:
            break
        while planned[k] <= t:
            k += 1
        t_next = planned[k]
    times = np.array(ts_)
    qs, xs, jacs = np.array(qs), np.array(xs), np.array(jacs)
    taus_i = lin_b - lin_k * qs
    forces = np.array([np.zeros(3 * m)] + forces[1:])
    n_s = len(times)

    # The terminal attractor's hold at t = T: Gauss-Newton steps (the gate is infinite) while the
    # residual is above 0.9 of the tolerance, folded into the last sample (sub-millimetre motion).
    err = target - x
    tol2 = (0.9 * st.tolerance) ** 2
    zero, moved = np.zeros(nq), False
    for _ in range(st.terminal_iterations):
        if _settled(err, m, tol2):
            break
        new, _, ok = implicit_step(jac, a, 1.0, GN_DAMPING, err, zero, q, lower, upper, st.limit_passes)
        if not ok:
            new, _ = limited_step(q, jac, err, zero, math.inf, network, stiff, passes=st.limit_passes)
        q, moved = new, True
        x, jac = kinematics(q)
        err = target - x
    if moved:
        qs[-1], xs[-1], jacs[-1] = q, x, jac
        taus_i[-1] = lin_b - lin_k * q

    # The force nodes of the first and last samples, F = K (x_T - x).
    for end in (0, n_s - 1):
        e_end = target - xs[end]
        forces[end] = elastic_force(jacs[end], a, e_end, stiff.k, stiff.mu) if stiff.normalised else stiff.k * e_end
    taus = joint_torques(jacs, forces, taus_i, moving)
    return _rollout(network, times, qs, xs, taus, taus_i, forces, target, st.tolerance)


def _settled(err: np.ndarray, m: int, tol2: float) -> bool:
    if m == 1:
        return bool(err @ err < tol2)
    return all(err[3 * i : 3 * i + 3] @ err[3 * i : 3 * i + 3] < tol2 for i in range(m))


def _rollout(network: Network, times: np.ndarray, qs: np.ndarray, xs: np.ndarray, taus: np.ndarray,
             taus_i: np.ndarray, forces: np.ndarray, target: np.ndarray, tolerance: float) -> Rollout:
    effs = network.effectors
    ts = np.empty_like(xs)
    ts[:] = target
    res = target - xs[-1]
    if len(effs) == 1:
        (e,) = effs
        err = math.sqrt(res @ res)
        return Rollout(times, qs, {e: xs}, taus, taus_i, {e: forces}, {e: ts}, {e: err}, err < tolerance,
                       qs[-1].copy(), network.joint_names, 1, tolerance)
    errors = {e: math.sqrt(res[3 * i : 3 * i + 3] @ res[3 * i : 3 * i + 3]) for i, e in enumerate(effs)}
    sl = {e: slice(3 * i, 3 * i + 3) for i, e in enumerate(effs)}
    return Rollout(
        times, qs, {e: xs[:, s] for e, s in sl.items()}, taus, taus_i, {e: forces[:, s] for e, s in sl.items()},
        {e: ts[:, s] for e, s in sl.items()}, errors, all(v < tolerance for v in errors.values()), qs[-1].copy(),
        network.joint_names, 1, tolerance,
    )
