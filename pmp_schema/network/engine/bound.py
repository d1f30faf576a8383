"""A network compiled for one relaxation: the arrays and index maps that the engine steps.

The graph's parts become arrays: the joint units' columns and admittance links give the admittance
vector A (zero outside every unit: those joints are locked), the effector units and the goals' task
rows give the stacked task Jacobian (each effector's rows are its Jacobian links side by side; the
columns of joints outside its chain are zero by the kinematics), and the sum and assignment nodes
are what J^T F and J dq do to shared columns: J^T of the stacked rows adds every effector's torque
on a shared joint unit (sum node), and J dq gives every chain the shared unit's motion (assignment).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from pmp_schema.errors import InvalidParameterError, InvalidTargetError
from pmp_schema.network import rotations
from pmp_schema.network.assembly import Network
from pmp_schema.network.contributions.base import BoundContribution, Contribution, FieldContext, Task
from pmp_schema.network.engine import kernels
from pmp_schema.network.rotations import PATH, ROTATION
from pmp_schema.pinocchio_data import thread_data

_LWA = pin.LOCAL_WORLD_ALIGNED
#: Farthest point an attractor pulls from (m). A target farther from the root pulls from the point this
#: far in its direction: no body reaches a kilometre, so the pull's direction changes by less than
#: reach / MAX_PULL rad, while the step's squares and forces stay finite for any finite target. The
#: residual is still the distance to the target itself.
MAX_PULL = 1e3


#: Half the side of the cube that the ball of MAX_PULL holds (m): a point inside pulls from itself.
_NEAR = MAX_PULL / math.sqrt(3.0)


def pull_point(point: np.ndarray) -> np.ndarray:
    """Where an attractor at ``point`` (m) pulls from: itself, or MAX_PULL away from the root in its direction."""
    x, y, z = point.tolist()
    if -_NEAR <= x <= _NEAR and -_NEAR <= y <= _NEAR and -_NEAR <= z <= _NEAR:  # (NaN is not: it goes on)
        return point
    scale = max(abs(x), abs(y), abs(z))
    unit = point / scale  # scaled first: the norm of a huge point would overflow
    norm = math.hypot(*unit)
    return point if norm * scale <= MAX_PULL else unit * (MAX_PULL / norm)


def _moved(task: Task, target: np.ndarray) -> Task:
    """The task with another fixed target: every other field kept (dataclasses.replace, without its checks)."""
    out = object.__new__(Task)
    out.__dict__.update(task.__dict__)
    out.__dict__["target"] = target
    return out


def pull_points(points: np.ndarray) -> np.ndarray:
    """:func:`pull_point` of each row of ``points`` (N, 3) (m): the same array when none is far."""
    far = np.flatnonzero(np.max(np.abs(points), axis=1) > _NEAR)
    if far.size == 0:
        return points
    out = points.copy()
    for i in far.tolist():
        out[i] = pull_point(points[i])
    return out


class Pose(NamedTuple):
    """The displacement nodes of the task at one configuration: positions, stacked rows, rotations."""

    x: np.ndarray  # 3 per task: the task frame's position (m)
    jac: np.ndarray  # rows x nq: the weighted task rows
    rotations: tuple[np.ndarray, ...] | None  # per task, only when some task reads it


class BoundNetwork:
    """What the engine steps: the network's arrays and the contributions' folded supplies.

    Attributes:
        network: the network it was compiled from.
        tasks: position tasks in the network's effector order, then angular tasks.
        rows: number of task rows (3 per task).
        a: admittance of every body joint (rad/s per N m), 0 outside the network.
        moving: joints with a positive admittance.
        target: the stacked fixed targets (m) when every task has one, else None.
        goals: when every task is a fixed position, a fixed wrist goal or a path of points, the
            arrays of the compiled loop: (kinds, goals, weights, target, paths, lengths, durations)
            with per task its goal kind (:mod:`pmp_schema.network.rotations`), its (3, 3) wrist goal
            and its weight, the stacked pulls of the fixed position tasks (m; zero on the others'
            rows), and per task its path's points (padded), their count and its duration (s); else None.
        lin_b, lin_k: the summed linear intrinsic torque tau = b - k q (N m).
        joints: (6, nq) rows a, lin_b, lin_k, lower, upper and the speed bounds (rad/s; inf without),
            for the compiled step and loop.
        stops: joints stop at their limits.
        speed: joint speed bounds (rad/s) or None.
        volume: the volume fields' items (:class:`~pmp_schema.network.contributions.volume.Items`)
            when every torque field and contact is one of them, else None.
        ctx: the field context of this relaxation (its data holds the last evaluated sample).

    """

    def __init__(self, network: Network, contributions: Sequence[Contribution], q0: np.ndarray) -> None:
        model = network.model
        self.network, self.model = network, model
        self.contributions = tuple(contributions)  # what the exact verdict of the volume fields reads
        self.data = thread_data(model)
        self.a, self.moving = network.admittance_full, network.moving
        self.lower, self.upper = network.lower, network.upper
        self.ctx = FieldContext(q0, 0.0, model, self.data, self.lower, self.upper, network.columns,
                                network.effectors, network.volume)
        supplies = []
        for c in contributions:
            if not isinstance(c, Contribution):
                raise InvalidParameterError(f"goals and fields must be contributions (pmp.fields), got {c!r}")
            supplies.append(c.bind(self.ctx))
        self.tasks = self._order([t for s in supplies for t in s.tasks])
        self.rows = 3 * len(self.tasks)
        self._fold(supplies)

    def _order(self, tasks: list[Task]) -> tuple[Task, ...]:
        effs = self.network.effectors
        if len(tasks) == 1 and len(effs) == 1 and not tasks[0].angular and tasks[0].effector == effs[0]:
            return (tasks[0],)  # the common case: one effector, one position goal
        positions = [t for t in tasks if not t.angular]
        if sorted(t.effector for t in positions) != sorted(effs):
            raise InvalidTargetError(f"goals must pull every effector of the network once: {list(effs)}, "
                                     f"got {[t.effector for t in positions]}")
        angular = [t for t in tasks if t.angular]
        for t in angular:
            if t.effector not in effs:
                raise InvalidTargetError(f"an orientation goal of {t.effector!r} needs its position goal too")
        positions.sort(key=lambda t: effs.index(t.effector))
        return (*positions, *angular)

    def _fold(self, supplies: list[BoundContribution]) -> None:
        # one pass over the supplies: this runs once per relaxation, a covert one is a few steps
        nq = self.model.nq
        lin_b = lin_k = None
        torques, contacts, speeds, extra, volume = [], [], [], set(), []
        stops, python = False, False
        for s in supplies:
            if s.volume is not None:
                volume.append(s.volume)
            elif s.torque is not None or s.contacts is not None:
                python = True
            if s.linear is not None:  # summed in the supplies' order
                lin_b, lin_k = (s.linear[0], s.linear[1]) if lin_b is None else (lin_b + s.linear[0],
                                                                                    lin_k + s.linear[1])
            if s.torque is not None:
                torques.append(s.torque)
            if s.contacts is not None:
                contacts.append(s.contacts)
            if s.speed is not None:
                speeds.append(s.speed)
            if s.frames:
                extra.update(s.frames)
            stops = stops or s.stops
        self.lin_b = np.zeros(nq) if lin_b is None else lin_b
        self.lin_k = np.zeros(nq) if lin_k is None else lin_k
        self.torques, self.contacts, self.stops = tuple(torques), tuple(contacts), stops
        self.volume = None if python else tuple(volume)  # the torque fields and contacts as compiled items
        self.speed = np.min(speeds, axis=0) if speeds else None
        joints = self.joints = np.empty((6, nq))
        joints[0], joints[1], joints[2], joints[3], joints[4] = self.a, self.lin_b, self.lin_k, self.lower, self.upper
        joints[5] = np.inf if self.speed is None else self.speed
        self.extra_frames = tuple(sorted(extra - {t.frame for t in self.tasks})) if extra else ()
        self.spec = tuple((t.frame, t.angular, t.weight) for t in self.tasks)
        self._aim()
        #: fixed position targets only: :meth:`retargeted` can move them
        self.retargetable = self.target is not None and not any([t.angular for t in self.tasks])
        self.reads_data = bool(self.torques or self.contacts)
        self.zero = np.zeros(nq)
        self.flat = nq == 1  # Pinocchio returns a one-joint model's Jacobian as a flat 6-vector

    def _aim(self) -> None:
        """Where the tasks pull from: their fixed targets, or the points MAX_PULL away for far ones."""
        self.pulls = tuple([None if t.target is None else pull_point(t.target) for t in self.tasks])
        targets = [p for p in self.pulls if p is not None]
        fixed = len(targets) == len(self.tasks)
        self.target = (targets[0] if len(targets) == 1 else np.concatenate(targets)) if fixed else None
        self.single = len(self.tasks) == 1 and fixed and not self.extra_frames
        self.exact = fixed and all([p is t.target for p, t in zip(self.pulls, self.tasks, strict=True)])  # none far
        self.goals = self._goal_arrays()
        self.refs: list[np.ndarray | None] | None = None  # set by turn_long_way

    def _goal_arrays(self) -> tuple[np.ndarray, ...] | None:
        n = len(self.tasks)
        kinds, goals, weights = np.zeros(n, dtype=np.int64), np.zeros((n, 3, 3)), np.ones(n)
        target = np.zeros(self.rows)
        longest = max([2, *(len(t.path) for t in self.tasks if t.path is not None)])
        paths, lengths, durations = np.zeros((n, longest, 3)), np.full(n, 2, dtype=np.int64), np.ones(n)
        for i, task in enumerate(self.tasks):
            if task.angular and task.goal is not None:
                kinds[i], goals[i], weights[i] = task.goal_kind, task.goal, task.weight
            elif not task.angular and task.target is not None:
                target[3 * i : 3 * i + 3] = self.pulls[i]
            elif not task.angular and task.path is not None and float(np.max(np.abs(task.path))) < 0.25 * MAX_PULL:
                # (nearer than MAX_PULL / 4 no pull is far: the error's far-pull check never acts)
                kinds[i], lengths[i], durations[i] = PATH, len(task.path), task.path_duration
                paths[i, : len(task.path)] = task.path
            else:
                return None
        return kinds, goals, weights, target, paths, lengths, durations

    def turn_long_way(self, start: Pose) -> None:
        """Full target rotations turn the long way round from their errors at ``start`` (see :meth:`error`)."""
        self.refs = [rotations.goal_error(ROTATION, t.goal, r) if t.angular and t.goal_kind == ROTATION else None
                     for t, r in zip(self.tasks, start.rotations, strict=True)]

    def retargeted(self, targets: Sequence[np.ndarray]) -> BoundNetwork:
        """This plan with new fixed targets (m), one per task, in the order of ``tasks``; the rest is shared.

        Only for a plan whose tasks all pull towards fixed positions (``target`` is not None): the
        fields, the rows and the compiled arrays do not depend on where the targets are.
        """
        if not self.retargetable or len(targets) != len(self.tasks):
            raise InvalidTargetError(f"only a plan of fixed position targets can be retargeted, one target per task "
                                     f"({len(self.tasks)}), got {len(targets)}")
        out = object.__new__(BoundNetwork)  # a shallow copy, as copy.copy makes, at a third of its cost
        out.__dict__.update(self.__dict__)
        out.tasks = tuple([_moved(t, p) for t, p in zip(self.tasks, targets, strict=True)])
        out._aim()
        return out

    def pose(self, q: np.ndarray) -> Pose:
        """Kinematics at q: the task frames' positions and rows (and the placements fields read)."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        if self.single:
            f = self.spec[0][0]
            x = pin.updateFramePlacement(model, data, f).translation
            full = pin.getFrameJacobian(model, data, f, _LWA)
            return Pose(x, (full[:, None] if self.flat else full)[:3], None)
        x, jac = np.empty(self.rows), np.empty((self.rows, model.nq))
        rots = []
        for i, (f, angular, weight) in enumerate(self.spec):
            placement = pin.updateFramePlacement(model, data, f)
            full = pin.getFrameJacobian(model, data, f, _LWA)
            if self.flat:
                full = full[:, None]
            x[3 * i : 3 * i + 3] = placement.translation
            if angular:
                jac[3 * i : 3 * i + 3] = weight * full[3:]
            else:
                jac[3 * i : 3 * i + 3] = full[:3]
            rots.append(placement.rotation)
        for f in self.extra_frames:
            pin.updateFramePlacement(model, data, f)
        return Pose(x, jac, None if self.target is not None else tuple(rots))

    def error(self, t: float, pose: Pose) -> np.ndarray:
        """The task error towards the attractors at time t (m; weighted rad for angular rows)."""
        if self.target is not None:
            return self.target - pose.x
        err = np.empty(self.rows)
        for i, task in enumerate(self.tasks):
            s = slice(3 * i, 3 * i + 3)
            if task.target is not None:
                err[s] = self.pulls[i] - pose.x[s]
            elif self.refs is not None and self.refs[i] is not None:  # as the compiled loop's error
                err[s] = task.weight * rotations.long_way(task.error(t, pose.x[s], pose.rotations[i]), self.refs[i])
            else:
                err[s] = task.weight * np.asarray(task.error(t, pose.x[s], pose.rotations[i]), dtype=float)
                if not task.angular and float(np.max(np.abs(err[s]))) > 0.5 * MAX_PULL:  # a far moving attractor
                    err[s] = pull_point(pose.x[s] + err[s]) - pose.x[s]
        return err

    def true_error(self, t: float, pose: Pose) -> np.ndarray:
        """The task error towards the attractors themselves, not the points far ones pull from (m; weighted rad)."""
        if self.exact and self.refs is None:  # no attractor is that far, no rotation turns the long way round
            return self.error(t, pose)
        err = np.empty(self.rows)
        for i, task in enumerate(self.tasks):
            s = slice(3 * i, 3 * i + 3)
            if task.target is not None:
                err[s] = task.target - pose.x[s]
            else:
                err[s] = task.weight * np.asarray(task.error(t, pose.x[s], pose.rotations[i]), dtype=float)
        return err

    def attractor(self, task: Task, t: float, position: np.ndarray) -> np.ndarray:
        """Where a position task's attractor is at time t (m)."""
        if task.target is not None:
            return task.target
        if task.reference is not None:
            return np.asarray(task.reference(t), dtype=float)
        return position + np.asarray(task.error(t, position, np.eye(3)), dtype=float)

    def nonlinear(self, q: np.ndarray, t: float) -> np.ndarray:
        """The intrinsic torque of the fields that are not linear in q, at (q, t) (N m).

        The data must hold the kinematics at q. The linear fields' share, b - k q, is the plan's.
        """
        if not self.torques:
            return self.zero
        self.ctx.q, self.ctx.t = q, t
        tau = self.zero
        for torque in self.torques:
            tau = tau + torque(self.ctx)
        return tau

    def hard_rows(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Contact rows (C, d) for a step dq from q, or None; the data must hold the kinematics at q."""
        self.ctx.q = q
        found = [rows for contacts in self.contacts if (rows := contacts(self.ctx, dq)) is not None]
        if not found:
            return None
        return np.vstack([c for c, _ in found]), np.concatenate([d for _, d in found])

    def tolerances(self, position: float, angle: float) -> list[float]:
        """Per task, its own tolerance, else ``position`` (m) or ``angle`` (rad) for its kind."""
        return [t.tolerance or (angle if t.angular else position) for t in self.tasks]

    def residuals(self, err: np.ndarray, position: float, angle: float) -> list[tuple[Task, float, float]]:
        """Per task: its final error (m or rad) and its tolerance (see :meth:`tolerances`)."""
        out = []
        for i, (task, tol) in enumerate(zip(self.tasks, self.tolerances(position, angle), strict=True)):
            e = err[3 * i : 3 * i + 3]
            value = kernels.distance(float(e[0]), float(e[1]), float(e[2])) / task.weight  # as the compiled loops
            out.append((task, value, tol))
        return out

    def hold_limits(self, position: float, angle: float) -> np.ndarray:
        """Per task, the error below which the terminal hold stops: 0.9 of its tolerance (m; weighted rad)."""
        return np.array([0.9 * tol * t.weight for t, tol in zip(self.tasks, self.tolerances(position, angle),
                                                                strict=True)])
