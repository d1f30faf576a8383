"""The samples of a relaxation, and the rollout built from them (the four trajectories and a verdict)."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from pmp_schema.network.contributions.base import linear_torque
from pmp_schema.network.engine.bound import BoundNetwork, Pose
from pmp_schema.network.engine.forces import elastic_forces
from pmp_schema.network.rollout import Rollout, reached
from pmp_schema.network.settings import RelaxationSettings
from pmp_schema.network.tbg import Gate

_GATE_VALUES: dict[tuple[Gate, bytes], np.ndarray] = {}


@dataclass
class Samples:
    """The displacement and force nodes recorded at each sample of a relaxation.

    ``tau_extra[n]`` is the torque of the fields that are not linear in q (N m); ``err[n]`` is the
    task error e that the step of interval n - 1 solved for (m): the force node at the end of that
    interval, K (e - J dq), is what moved the joints, and is computed from it (and from the
    well-determined motion dq rather than the solve's multipliers) when the rollout is built; the
    first and last samples get K (x_T - x).
    """

    t: list[float]
    q: list[np.ndarray]
    pose: list[Pose]
    err: list[np.ndarray | None]
    tau_extra: list[np.ndarray]

    def append(self, t: float, q: np.ndarray, pose: Pose, err: np.ndarray, tau_extra: np.ndarray) -> None:
        """One more sample."""
        self.t.append(t)
        self.q.append(q)
        self.pose.append(pose)
        self.err.append(err)
        self.tau_extra.append(tau_extra)

    def arrays(self, plan: BoundNetwork) -> SampleArrays:
        """The samples stacked into arrays."""
        mid = np.array(self.err[1:-1]).reshape(-1, plan.rows)
        errs = np.concatenate([np.zeros((1, plan.rows)), mid, np.zeros((1, plan.rows))])
        return SampleArrays(np.array(self.t), np.array(self.q), np.array([p.x for p in self.pose]),
                            np.array([p.jac for p in self.pose]), errs,
                            np.array(self.tau_extra) if plan.torques else None, self.pose[0], self.pose[-1])


class SampleArrays(NamedTuple):
    """The samples of a relaxation as arrays, one row per sample (see :class:`Samples`).

    ``err`` rows 0 and -1 are not read: the first and last samples' forces are K (x_T - x) at their
    own poses ``first`` and ``last``. ``tau_extra`` is None when no field is nonlinear.
    """

    t: np.ndarray
    q: np.ndarray
    x: np.ndarray
    jac: np.ndarray
    err: np.ndarray
    tau_extra: np.ndarray | None
    first: Pose
    last: Pose


def build_rollout(plan: BoundNetwork, solver: object, s: SampleArrays, st: RelaxationSettings, *,
                  lazy: bool = True) -> Rollout:
    """The rollout of the samples; the work units' nodes hold its final values afterwards.

    The verdict, the final errors and the joint trajectory are built at once; with ``lazy`` the
    other trajectories (effector positions, forces, torques, attractors, the gate) when first read.
    """
    error, angle, ok = verdict(plan, plan.true_error(float(s.t[-1]), s.last), st)
    eager = {"t": s.t, "q": s.q, "error": error, "reached": ok, "q_final": s.q[-1].copy(),
             "joint_names": plan.network.joint_names, "tolerance": st.position_tolerance,
             "angle_tolerance": st.angle_tolerance, "angle_error": angle}
    parts = functools.partial(trajectories, plan, solver, s, st)
    rollout = Rollout.lazy(parts, eager) if lazy else Rollout(**eager, **parts())
    plan.network.hold(rollout)
    return rollout


def verdict(plan: BoundNetwork, err: np.ndarray, st: RelaxationSettings) -> tuple[dict[str, float], dict[str, float],
                                                                                  bool]:
    """The final distances and angles of the tasks from the final task error ``err``, and whether all are reached.

    Args:
        plan: the relaxation's plan.
        err: the stacked error towards the attractors themselves at the end (m; weighted rad).
        st: the relaxation's settings: its position and angle tolerances, for tasks without their own.

    Returns:
        effector -> distance (m), effector -> angle (rad), and the verdict.

    """
    error, angle, values, tolerances = {}, {}, [], []
    for task, value, tol in plan.residuals(err, st.position_tolerance, st.angle_tolerance):
        (angle if task.angular else error)[task.effector] = value
        values.append(value)
        tolerances.append(tol)
    return error, angle, bool(reached(values, tolerances))


def trajectories(plan: BoundNetwork, solver: object, s: SampleArrays, st: RelaxationSettings) -> dict[str, object]:
    """The rollout's trajectories besides q: effector positions, force nodes, torques, attractors and the gate."""
    times, qs, xs, jacs = s.t, s.q, s.x, s.jac
    n_s = len(times)
    taus_i = linear_torque(plan.lin_b, plan.lin_k, qs)
    if s.tau_extra is not None:
        taus_i += s.tau_extra
    errs = s.err.copy()
    errs[0], errs[-1] = plan.error(0.0, s.first), plan.error(float(times[-1]), s.last)
    stiff = st.stiffness
    forces = elastic_forces(jacs, plan.a, errs, qs, stiff.k, stiff.mu, stiff.normalised)
    taus = solver.torques(plan, jacs, forces, taus_i)
    x, force, target, moment = {}, {}, {}, {}
    for i, task in enumerate(plan.tasks):
        rows = slice(3 * i, 3 * i + 3)
        if task.angular:
            moment[task.effector] = forces[:, rows] * task.weight
            continue
        x[task.effector] = xs[:, rows]
        force[task.effector] = forces[:, rows]
        if task.target is None:
            target[task.effector] = np.array([plan.attractor(task, t, p) for t, p in zip(times.tolist(), xs[:, rows],
                                                                                        strict=True)])
        else:
            target[task.effector] = np.empty((n_s, 3))
            target[task.effector][:] = task.target
    return {"x": x, "tau": taus, "tau_intrinsic": taus_i, "force": force, "target": target, "moment": moment,
            "gate": _gate_values(st.gate(float(times[-1])), times)}


def _gate_values(gate: Gate, times: np.ndarray) -> np.ndarray:
    """Gamma at the sample times (1/s): most relaxations of a gate sample it on the same grid."""
    key = (gate, times.tobytes())
    values = _GATE_VALUES.get(key)
    if values is None:
        if len(_GATE_VALUES) > 256:
            _GATE_VALUES.clear()
        values = _GATE_VALUES[key] = gate.values(times)
    return values.copy()


__all__ = ["SampleArrays", "Samples", "build_rollout", "trajectories", "verdict"]
