"""Batched covert simulation: many reaches of one body schema, their verdicts gathered into arrays."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple, Protocol

import numpy as np

from pmp_schema import arguments, continuation, poses
from pmp_schema.attempts import PreparedReach, reached, worth
from pmp_schema.closest import closer, shortfall
from pmp_schema.errors import (
    InvalidConfigurationError,
    InvalidParameterError,
    InvalidTargetError,
    InvalidTypeError,
    LimitExceededError,
    UnknownFrameError,
)
from pmp_schema.modes import MODES, Retry, default_retries, reach_attempts
from pmp_schema.network.contributions import Contribution, PointAttractor, Task
from pmp_schema.network.engine import compiled
from pmp_schema.network.engine.bound import BoundNetwork, pull_points
from pmp_schema.network.rollout import Rollout
from pmp_schema.network.settings import RelaxationSettings
from pmp_schema.progress import progress_bar
from pmp_schema.robots.body import Body


class SchemaParts(Protocol):
    """What a batch reads of a :class:`pmp_schema.BodySchema` (this module is below it: the schema calls it)."""

    body: Body
    posture_stiffness: float

    @property
    def effectors(self) -> tuple[str, ...]:
        """The effectors goals may couple to."""
        ...

    def prepared(self, effectors: tuple[str, ...], start: np.ndarray, fields: Sequence[object],
                 settings: RelaxationSettings, duration: float, *, retries: int, mode: str,
                 poses: bool = False) -> PreparedReach:
        """The attempts of reaches by these effectors from ``start``, bound once."""
        ...


#: Most rows of one batch: each keeps its final configuration, extremes and errors (about 400 bytes for
#: the 17-joint iCub) and takes some 0.2 ms of compiled relaxation (iCub, one hand).
MAX_ROWS = 1_000_000
#: Most samples of the rollouts one batch keeps (``rollouts=True``): about 1 GB at the iCub's 480 bytes
#: a sample of one hand.
MAX_KEPT_SAMPLES = 2_000_000
#: Rows above which a batch shows a progress bar unless told not to: some seconds of compiled reaches
#: (0.2 ms a row), more one by one (rollouts kept, or fields computed in Python).
LONG_BATCH = 20_000
#: Rows per compiled call, so that a progress bar moves during a long batch.
CHUNK_ROWS = 4096


@dataclass(frozen=True)
class Batch:
    """The outcome of N reaches, one row per target.

    Attributes:
        effectors: the effectors that reached, in the order of ``targets``.
        targets: effector -> (N, 3) target positions in the root frame (m).
        reached: (N,) every effector ended within the tolerance of its target (and of its pose's
            rotation).
        error: effector -> (N,) final distance to its target (m).
        q_final: (N, nq) last joint configuration of each movement (rad or m).
        attempts: (N,) relaxations each reach needed (1 when the first one reached).
        limit_margin: (N,) smallest distance of a joint that moved to its nearer limit, over every
            sample of the movement, as a fraction of that joint's range: 0 at a limit, 0.5 at
            mid-range, negative if a sample left the limits; NaN when no joint moved.
        rollouts: the full rollouts, only when asked for.
        rotations: effector -> (N, 3, 3) target rotations, for the effectors given poses.
        angle_error: effector -> (N,) final angle to its target rotation (rad), for those effectors.
        collision_free: (N,) with a collision field, each movement's exact verdict (as
            :attr:`Rollout.collision_free`); None when no collision field was given.
        min_distance: (N,) with a collision field, each movement's smallest signed distance (m; NaN where
            nothing was left to measure, as :attr:`Rollout.min_distance` None); else None.

    """

    effectors: tuple[str, ...]
    targets: dict[str, np.ndarray]
    reached: np.ndarray
    error: dict[str, np.ndarray]
    q_final: np.ndarray
    attempts: np.ndarray
    limit_margin: np.ndarray
    rollouts: tuple[Rollout, ...] | None = None
    rotations: dict[str, np.ndarray] = field(default_factory=dict)
    angle_error: dict[str, np.ndarray] = field(default_factory=dict)
    collision_free: np.ndarray | None = None
    min_distance: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.reached.shape[0])

    @property
    def residual(self) -> np.ndarray:
        """(N,) the largest final error over the effectors (m)."""
        return np.max(np.stack([self.error[e] for e in self.effectors]), axis=0)

    def summary(self) -> str:
        """One line: how many reached, and the median residual (and angle error, for poses)."""
        angle = (f", median angle error {1000 * float(np.median(np.max(list(self.angle_error.values()), axis=0))):.3f}"
                 " mrad" if self.angle_error else "")
        return (f"{int(self.reached.sum())}/{len(self)} reached ({100 * self.reached.mean():.1f} %), "
                f"median residual {1000 * float(np.median(self.residual)):.3f} mm{angle}")


def checked_targets(schema: SchemaParts, targets: object) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Targets as effector -> finite (N, 3) positions of one N, and effector -> (N, 3, 3) rotations for poses.

    Each effector's targets are an (N, 3) array of points, an (N, 4, 4) array of poses or a list
    of ``pin.SE3`` (:func:`pmp_schema.poses.arrays`); a bare one for a schema of one effector, else
    a mapping effector -> such.

    Raises:
        InvalidTargetError: not real numbers (complex, text), wrong shape, not finite, not a rotation,
            empty, of unequal lengths, or a bare array for a schema with several effectors.
        UnknownFrameError: a key that is not an effector of the schema.

    """
    if isinstance(targets, Mapping):
        if not targets:
            raise InvalidTargetError("targets must name at least one effector, got an empty mapping")
        raw = dict(targets)
    else:
        if len(schema.effectors) != 1:
            raise InvalidTargetError(f"an (N, 3) array of targets needs a schema of one effector; this one has "
                                     f"{list(schema.effectors)}: pass a dict effector -> (N, 3) array")
        raw = {schema.effectors[0]: targets}
    out: dict[str, np.ndarray] = {}
    rotations: dict[str, np.ndarray] = {}
    for e, value in raw.items():
        if e not in schema.effectors:
            raise UnknownFrameError(str(e), schema.effectors)
        out[e], rot = poses.arrays(e, value)
        if rot is not None:
            rotations[e] = rot
    lengths = {e: a.shape[0] for e, a in out.items()}
    if len(set(lengths.values())) > 1:
        raise InvalidTargetError(f"every effector needs as many targets; got {lengths}")
    return out, rotations


def _starts(schema: SchemaParts, q0: object | None, n: int) -> np.ndarray:
    body = schema.body
    if q0 is None:
        return np.tile(body.neutral(), (n, 1))
    arr = np.asarray(q0, dtype=float)
    if arr.ndim == 1:
        return np.tile(body.check_configuration(arr), (n, 1))
    if arr.shape != (n, body.nq):
        raise InvalidConfigurationError(f"q0 must have shape ({body.nq},) or ({n}, {body.nq}), got {arr.shape}")
    return np.array([body.check_configuration(q) for q in arr])


def limit_margin(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """Smallest distance to the nearer limit over every sample, of the joints that moved (fraction of range).

    Args:
        q: (samples, nq) joint trajectory (rad or m).
        lower: (nq,) lower limits.
        upper: (nq,) upper limits.

    Returns:
        0 at a limit, 0.5 at mid-range, negative outside; NaN when no joint moved.

    """
    return float(_margins(q.min(axis=0)[None], q.max(axis=0)[None], lower, upper)[0])


def _margins(q_min: np.ndarray, q_max: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """:func:`limit_margin` of N movements from their joints' extremes over the samples, (N, nq) each.

    The nearer limit's distance is smallest at a sample where the joint is at its lowest or its
    highest, and rounding keeps that order, so the extremes give the same value as every sample.
    """
    moved = q_max != q_min
    span = upper - lower
    with np.errstate(divide="ignore", invalid="ignore"):
        near = np.minimum((q_min - lower) / span, (upper - q_max) / span)
    out = np.min(np.where(moved, near, np.inf), axis=1)
    out[~moved.any(axis=1)] = np.nan
    return out


def reach_many(
    schema: SchemaParts,
    targets: object,
    q0: object | None = None,
    duration: float = 1.0,
    fields: Sequence[object] = (),
    *,
    mode: str = "covert",
    rollouts: bool = False,
    progress: bool | Callable[[int], None] | None = None,
    settings: RelaxationSettings | None = None,
) -> Batch:
    """Reach N targets, each from its own start, as N independent reaches of ``schema``.

    Each row gets exactly the relaxations that :meth:`BodySchema.reach` would run (the same retries,
    the same verdict, the same final configuration). When every relaxation is made of compiled
    parts only (fixed targets and poses under the joint range, the posture pull, wrist goals and
    speed bounds: no torque fields or obstacles among ``fields``), the rows that share a start run
    in one compiled call per retry, without returning to Python between reaches; otherwise, or when
    the rollouts are asked for, the reaches run one by one.

    Args:
        schema: the body schema.
        targets: for a schema of one effector an (N, 3) array of points (m, root frame), an
            (N, 4, 4) array of poses or a list of N ``pin.SE3``; or effector -> such, the i-th rows
            reached together. A pose adds a wrist goal on the rotation (``angle_error``).
        q0: start configuration, one (nq,) for every reach or (N, nq), one per reach (default: home).
        duration: movement time of each reach (s).
        fields: torque fields superposed on every reach.
        mode: "covert", "overt" or "paper", as for :meth:`BodySchema.reach`.
        rollouts: keep every full rollout in the result.
        progress: show a progress bar (tqdm) of the reaches finished, or a function called with each
            count finished; None (the default): a bar above :data:`LONG_BATCH` rows.
        settings: integration settings, overriding the mode's (e.g. finer tolerances).

    Returns:
        The batch of verdicts, in the order of the targets.

    Raises:
        PmpError: as :meth:`BodySchema.reach`.
        InvalidTargetError: targets of the wrong shape.
        LimitExceededError: more than :data:`MAX_ROWS` rows, or rollouts kept of more than
            :data:`MAX_KEPT_SAMPLES` samples in all.

    """
    checked, rotations = checked_targets(schema, targets)
    n = next(iter(checked.values())).shape[0]
    if not isinstance(mode, str) or mode not in MODES:
        raise InvalidParameterError(f"mode must be one of {sorted(MODES)}, got {mode!r}")
    retries = default_retries(fields, mode=mode, poses=bool(rotations))  # reach()'s default for the goals and mode
    first, table = reach_attempts(fields, mode=mode, poses=bool(rotations))
    _check_size(n, settings or MODES[mode], ([first] if first and retries else []) + list(table[:retries]), rollouts,
                movements=continuation.movements(fields) if retries else 1)
    starts = _starts(schema, q0, n)
    arguments.relax_arguments(schema, q0=starts[0], duration_s=duration, fields=fields, settings_=settings,
                               retries=retries)
    run = _Run(schema, checked, rotations, starts, float(duration), fields, mode, retries,
               shared=q0 is None or np.ndim(q0) == 1, settings=settings or MODES[mode])
    step, close = progress_bar(progress, n, unit="reach", desc="reach_many", auto_above=LONG_BATCH)
    try:
        if not rollouts:
            batch = run.compiled(step)
            if batch is not None:
                return batch
        return run.one_by_one(keep=rollouts, step=step)
    finally:
        close()


def _check_size(n: int, first: RelaxationSettings, retries: Sequence[Retry], rollouts: object, *,
                movements: int = 1) -> None:
    """Refuse a batch beyond :data:`MAX_ROWS` rows, or kept rollouts beyond :data:`MAX_KEPT_SAMPLES` samples.

    ``movements``: the most relaxations one after the other that a row's rollout may hold
    (:func:`~pmp_schema.continuation.movements`).
    """
    if not isinstance(rollouts, bool):
        raise InvalidTypeError(f"rollouts must be True or False, got {rollouts!r}")
    if n > MAX_ROWS:
        raise LimitExceededError(f"reach_many of {n} rows exceeds the limit MAX_ROWS = {MAX_ROWS}: "
                                 "split the targets into batches")
    if rollouts:
        settings = [first, *(r.settings(first) for r in retries)]
        per_row = movements * max(st.steps + st.max_splits + 1 for st in settings)  # a rollout's most samples
        if n * per_row > MAX_KEPT_SAMPLES:  # Python integers: exact
            raise LimitExceededError(
                f"reach_many of {n} rows with rollouts=True would keep up to {n} x {per_row} = {n * per_row} "
                f"samples, over the limit MAX_KEPT_SAMPLES = {MAX_KEPT_SAMPLES}: keep the rollouts of fewer "
                f"rows (at most {MAX_KEPT_SAMPLES // per_row} with these settings), or none")


class _Run:
    """The reaches of one call to :func:`reach_many`, their arguments checked."""

    def __init__(self, schema: SchemaParts, targets: dict[str, np.ndarray], rotations: dict[str, np.ndarray],
                 starts: np.ndarray, duration: float, fields: Sequence[object], mode: str, retries: int, *,
                 shared: bool, settings: RelaxationSettings) -> None:
        self.schema, self.targets, self.starts, self.duration = schema, targets, starts, duration
        self.rotations = rotations
        self.fields, self.mode, self.retries, self.settings = fields, mode, retries, settings
        self.shared = shared  # every row starts from the same configuration
        self.effectors = tuple(targets)
        self.n, nq = starts.shape[0], schema.body.nq
        self.reached = np.zeros(self.n, dtype=bool)
        self.error = {e: np.full(self.n, np.inf) for e in self.effectors}
        self.angle_error = {e: np.full(self.n, np.inf) for e in rotations}
        self.residual = np.full(self.n, np.inf)  # m: the best attempt's, for the retries tried only near misses
        self.shortfall = np.full(self.n, np.inf)  # the best attempt's, in tolerances (closest.shortfall)
        self.q_final, self.q_min, self.q_max = np.zeros((self.n, nq)), np.zeros((self.n, nq)), np.zeros((self.n, nq))
        self.attempts = np.zeros(self.n, dtype=np.int64)
        self.collision_free, self.min_distance = np.ones(self.n, dtype=bool), np.full(self.n, np.nan)
        self.checked = False  # a collision field was given: its verdicts fill the two arrays
        self._layouts: dict[tuple[tuple[str, bool], ...], _Layout] = {}

    def _goals(self, i: int) -> list[Contribution]:
        out: list[Contribution] = [PointAttractor(e, self.targets[e][i]) for e in self.effectors]
        return out + [poses.pose_orientation(e, r[i]) for e, r in self.rotations.items()]

    def result(self, kept: list[Rollout] | None = None) -> Batch:
        margin = _margins(self.q_min, self.q_max, self.schema.body.lower, self.schema.body.upper)
        return Batch(self.effectors, self.targets, self.reached, {e: v.copy() for e, v in self.error.items()},
                     self.q_final, self.attempts, margin, tuple(kept) if kept is not None else None,
                     rotations=self.rotations, angle_error={e: v.copy() for e, v in self.angle_error.items()},
                     collision_free=self.collision_free if self.checked else None,
                     min_distance=self.min_distance if self.checked else None)

    def one_by_one(self, *, keep: bool, step: Callable[[int], None]) -> Batch:
        """Each reach as :meth:`BodySchema.reach` runs it."""
        kept: list[Rollout] = []
        for i in range(self.n):
            r = self._prepared(self.starts[i]).relax(self._goals(i))
            self.reached[i], self.q_final[i], self.attempts[i] = r.reached, r.q_final, r.attempts
            self.q_min[i], self.q_max[i] = r.q.min(axis=0), r.q.max(axis=0)
            if r.collision_free is not None:
                self.checked, self.collision_free[i], self.min_distance[i] = True, r.collision_free, r.min_distance
            for e in self.effectors:
                self.error[e][i] = r.error[e]
            for e in self.rotations:
                self.angle_error[e][i] = r.angle_error[e]
            if keep:
                kept.append(r)
            step(1)
        return self.result(kept if keep else None)

    def compiled(self, step: Callable[[int], None]) -> Batch | None:
        """The reaches in compiled calls, one per start and relaxation; None if some part needs Python."""
        if self.shared:
            groups = [(self.starts[0], np.arange(self.n))]
        else:
            unique, group = np.unique(self.starts, axis=0, return_inverse=True)
            groups = [(start, np.flatnonzero(group.ravel() == g)) for g, start in enumerate(unique)]
        for start, rows in groups:
            if not self._group(start, rows, step):
                return None
        return self.result()

    def _group(self, start: np.ndarray, rows: np.ndarray, step: Callable[[int], None]) -> bool:
        """The relaxations of the rows that start at ``start``, each retry on the rows not reached yet."""
        pending = rows
        prepared = self._prepared(start)
        starts = np.tile(start, (min(rows.size, CHUNK_ROWS), 1))  # writable: one compiled signature
        i = 0
        while (b := prepared.attempt(i, functools.partial(self._goals, int(pending[0])))) is not None:
            i += 1
            plan, cp = b.plan, b.compiled
            if cp is None or plan.torques or plan.contacts:  # the volume fields' verdicts read every sample
                return False
            if b.within is not None:  # the attempts that remain are for near misses only
                kept = worth(b, self.residual[pending])
                step(int(pending.size - kept.sum()))  # rows no attempt is left for are finished
                pending = pending[kept]
                if pending.size == 0:
                    break
            layout = self._layout(plan.tasks)
            settings = compiled.settings_arrays(b.settings, self.duration, plan.stops, plan.speed is not None)
            chunks = math.ceil(pending.size / CHUNK_ROWS)  # (array_split alone costs 5-10 us an attempt)
            for part in [pending] if chunks == 1 else np.array_split(pending, chunks):
                out = self._relax_part(cp, plan, layout, starts[:part.size], part, settings)
                self._keep(part, layout, cp.tolerances, *out)
                step(int(self.reached[part].sum()))  # the rows this attempt reached are finished
            pending = pending[~self.reached[pending]]
            if pending.size == 0:  # before the next retry is even built
                break
        step(pending.size)  # the misses, after their last attempt
        return True

    def _prepared(self, start: np.ndarray) -> PreparedReach:
        return self.schema.prepared(self.effectors, start, self.fields, self.settings, self.duration,
                                    retries=self.retries, mode=self.mode, poses=bool(self.rotations))

    def _layout(self, tasks: Sequence[Task]) -> _Layout:
        """The rows' arrays for plans of these tasks, made once per call for every attempt that has them."""
        key = tuple([(t.effector, t.angular) for t in tasks])
        found = self._layouts.get(key)
        if found is None:
            zero = np.zeros((self.n, 3))
            targets = [zero if t.angular else self.targets[t.effector] for t in tasks]
            pulls = [zero if t.angular else pull_points(self.targets[t.effector]) for t in tasks]
            poses: dict[int, str] = {}  # each pose effector's first wrist task (goals precede fields)
            for k, t in enumerate(tasks):
                if t.angular and t.effector in self.rotations and t.effector not in poses.values():
                    poses[k] = t.effector
            last = {t.effector: k for k, t in enumerate(tasks) if t.angular}  # Rollout.angle_error: one per effector
            found = self._layouts[key] = _Layout(
                np.concatenate(targets, axis=1), np.concatenate(pulls, axis=1), poses,
                [k for k, t in enumerate(tasks) if not t.angular], list(last.values()),
                [(k, t.effector) for k, t in enumerate(tasks) if not t.angular])
        return found

    def _relax_part(self, cp: compiled.LoopArrays, plan: BoundNetwork, layout: _Layout, starts: np.ndarray,
                    part: np.ndarray, settings: tuple[np.ndarray, np.ndarray, np.ndarray]) -> tuple[np.ndarray, ...]:
        """One compiled call for the rows ``part``: their final configurations, errors and joint extremes."""
        rotations = np.empty((part.size, *cp.goals[1].shape))
        rotations[:] = cp.goals[1]  # the fields' wrist goals, the same in every row
        for k, e in layout.poses.items():
            rotations[:, k] = self.rotations[e][part]
        return compiled.relax_many(
            cp.kin, cp.support, cp.frames, plan.joints, (cp.goals[0], rotations, *cp.goals[2:]), layout.pulls[part],
            layout.targets[part], cp.limits, starts, *settings, cp.volume)

    def _keep(self, rows: np.ndarray, layout: _Layout, tolerances: np.ndarray, q_final: np.ndarray,
              errors: np.ndarray, q_min: np.ndarray, q_max: np.ndarray) -> None:
        """Each row's relaxation replaces its best so far if it ends closer (as a reach does)."""
        self.attempts[rows] += 1
        residual = errors[:, layout.positions].max(axis=1)  # Rollout.residual: the distances
        angle = errors[:, layout.angles].max(axis=1) if layout.angles else 0.0
        ok = reached(errors, tolerances)
        far = shortfall(residual, angle, self.settings.position_tolerance, self.settings.angle_tolerance)
        # a reach always replaces a miss, and a row's first attempt is its best so far (as PreparedReach.relax)
        better = ok | closer(far, self.shortfall[rows]) | (self.attempts[rows] == 1)
        if not better.all():
            rows, new = rows[better], better.nonzero()[0]
            residual, far, ok, errors = residual[new], far[new], ok[new], errors[new]
            q_final, q_min, q_max = q_final[new], q_min[new], q_max[new]
        self.residual[rows], self.shortfall[rows] = residual, far
        self.q_final[rows], self.q_min[rows], self.q_max[rows] = q_final, q_min, q_max
        self.reached[rows] = ok
        for k, e in layout.distances:
            self.error[e][rows] = errors[:, k]
        for k, e in layout.poses.items():
            self.angle_error[e][rows] = errors[:, k]


class _Layout(NamedTuple):
    """A batch's arrays for the plans of one list of tasks (a position or a wrist task per effector)."""

    targets: np.ndarray  # (N, rows) every row's stacked targets (m; zero on wrist rows)
    pulls: np.ndarray  # (N, rows) where their attractors pull from (bound.pull_points)
    poses: dict[int, str]  # task index -> effector of the poses' wrist tasks
    positions: list[int]  # the position tasks
    angles: list[int]  # each effector's last wrist task (Rollout.angle_error)
    distances: list[tuple[int, str]]  # (task index, effector) of the position tasks
