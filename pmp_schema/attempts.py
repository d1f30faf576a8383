"""The attempts of a reach: the relaxations it runs in turn, the closest kept, the first that reaches ending them.

One definition for a single reach (:meth:`BodySchema.reach`, :func:`relax_attempts`) and for the
rows of a batch (:mod:`pmp_schema.batch`): the same fields and settings in each attempt
(:func:`attempts`), the same choice of the closest (:func:`~pmp_schema.closest.closer`, by
:func:`~pmp_schema.closest.shortfall`: distance
and angle in tolerances) and the same verdict
(:func:`~pmp_schema.network.rollout.reached`).
"""

from __future__ import annotations

import functools
import threading
from collections.abc import Callable, Iterator, Sequence
from typing import NamedTuple

import numpy as np

from pmp_schema import continuation, poses, recalibration
from pmp_schema.closest import closer, rollout_shortfall
from pmp_schema.modes import DEFAULT_RANGE, PAPER_RANGE, POSE_RETRIES, Retry, reach_attempts, retries_for
from pmp_schema.network.assembly import Network
from pmp_schema.network.contributions import Contribution, PointAttractor, Posture
from pmp_schema.network.engine import relax
from pmp_schema.network.engine.bound import BoundNetwork
from pmp_schema.network.engine.collision_verdicts import collision_field
from pmp_schema.network.engine.compiled import LoopArrays
from pmp_schema.network.engine.relaxation import prepare, relax_turned
from pmp_schema.network.engine.toward import Toward
from pmp_schema.network.rollout import Rollout, reached  # noqa: F401  (the verdict of a row of a batch too)
from pmp_schema.network.settings import RelaxationSettings
from pmp_schema.recalibration import RECALIBRATE_WITHIN, RECALIBRATIONS, WHAT, changes, recalibrated


class Attempt(NamedTuple):
    """One relaxation of a reach: what it changes against the caller's, its fields and its settings."""

    changed: tuple[str, ...]
    fields: list[Contribution]
    settings: RelaxationSettings
    within: float | None = None  # m: run only when the closest attempt so far ended this near (None: always)


def mode_fields(fields: Sequence[Contribution], start: np.ndarray, mode: str,
                posture_stiffness: float) -> list[Contribution]:
    """The caller's fields, and the mode's defaults of the kinds not given (joint range, posture pull)."""
    if mode == "paper":
        defaults: list[Contribution] = [PAPER_RANGE]
    else:
        defaults = [DEFAULT_RANGE]
        if posture_stiffness > 0:
            defaults.append(Posture(start, stiffness=posture_stiffness))
    out = list(fields)
    return out + [d for d in defaults if not any(type(f) is type(d) for f in out)]


def attempts(start: np.ndarray, fields: Sequence[Contribution], settings: RelaxationSettings, *, retries: int,
             mode: str, posture_stiffness: float, limits: tuple[np.ndarray, np.ndarray],
             poses: bool = False) -> Iterator[Attempt]:
    """The relaxations a reach tries in turn until one reaches.

    With ``retries=0`` the caller's alone. Otherwise those of
    :func:`~pmp_schema.modes.reach_attempts` (``poses``: pose goals, else a full target rotation
    among the fields makes a pose reach): its first (the caller's, or
    :data:`~pmp_schema.modes.POSE_FIRST` for a covert pose reach), then the first ``retries`` of its
    retries, each changing only what it names. Lazy: a reach that the first relaxation settles builds
    no retry.
    """
    all_fields = mode_fields(fields, start, mode, posture_stiffness)
    first, table = reach_attempts(fields, mode=mode, poses=poses) if retries > 0 else (None, ())
    yield Attempt((), all_fields, settings) if first is None else _changed(first, all_fields, start, settings, limits)
    for retry in table[:retries]:
        yield _changed(retry, all_fields, start, settings, limits)


def _changed(retry: Retry, fields: list[Contribution], start: np.ndarray, settings: RelaxationSettings,
             limits: tuple[np.ndarray, np.ndarray]) -> Attempt:
    """The attempt of a retry: the fields with the retry's posture pull instead of theirs, the settings it changes."""
    posture = Posture(retry.reference(start, *limits), stiffness=retry.pull)
    return Attempt((retry.what,), [f for f in fields if type(f) is not Posture] + [posture], retry.settings(settings),
                   retry.within)


def worth(attempt: Attempt | Bound, residual: float | np.ndarray) -> bool | np.ndarray:
    """Whether an attempt runs after the closest so far ended ``residual`` (m; one or one per row) from its target."""
    if attempt.within is None:
        return True if type(residual) is float else np.full(np.shape(residual), True)[()]  # a bool, or one per row
    return residual < attempt.within


class Bound(NamedTuple):
    """One attempt bound to the network: its plan, and the plan's compiled arrays when it has no Python part."""

    changed: tuple[str, ...]
    fields: list[Contribution]
    settings: RelaxationSettings
    within: float | None
    plan: BoundNetwork
    compiled: LoopArrays | None
    toward: Toward | None  # compiled, of position tasks only: its relaxation towards point goals anywhere
    turnable: bool  # compiled, of fixed targets and wrist goals: pose goals elsewhere change only those
    wrist_goals: int  # the wrist goals among the goals it was bound with (the fields' wrist tasks follow theirs)


class PreparedReach:
    """The attempts of the reaches that share a network, a start, fields, settings and a duration, bound once.

    Each attempt's plan is bound when first needed and kept: a reach towards other fixed targets
    runs the compiled relaxation of that plan towards them
    (:class:`~pmp_schema.network.engine.toward.Toward`).
    Attempts with Python parts (torque fields, contacts, moving attractors, orientations) are bound
    again for every reach, as :func:`~pmp_schema.network.engine.relax` does.

    Args:
        network: the network of the reaches' effectors.
        start: the start configuration (rad or m).
        fields: the caller's fields (the mode's defaults are added to each attempt).
        settings: the caller's settings (each retry changes only what it names).
        duration: movement time (s).
        retries: how many retries follow the first relaxation (:func:`attempts`).
        mode: the reach's mode ("covert", "overt", "paper" or "follow").
        posture_stiffness: the schema's pull towards the start posture (N m/rad).
        engine: "default", or "reference" (nothing is compiled then).
        poses: the reaches' goals are poses (their retries are :data:`~pmp_schema.modes.POSE_RETRIES`).
        continuations: how many times a reach that misses may be continued from where it stopped
            (:mod:`pmp_schema.continuation`; each continuation one fewer; None: its ``CONTINUATIONS``,
            none with ``retries=0``).
        continued_from: the residual (m) of the miss these reaches continue (infinite: none).

    """

    def __init__(self, network: Network, start: np.ndarray, fields: Sequence[Contribution],
                 settings: RelaxationSettings, duration: float, *, retries: int, mode: str, posture_stiffness: float,
                 engine: str = "default", poses: bool = False,
                 continuations: int | None = None, continued_from: float = np.inf) -> None:
        self.network, self.start, self.duration, self.engine = network, start, float(duration), engine
        self._fields, self._settings = tuple(fields), settings
        #: the recalibrated rounds, the continuations: not with retries=0 (the caller's relaxation alone), but
        #: in a continuation (its own retries 0, its continuations given)
        self._fallbacks = retries > 0 or continuations is not None
        self._continuations = (continuation.CONTINUATIONS if self._fallbacks else 0) if continuations is None \
            else continuations
        self._continued_from = continued_from
        self._plain: PreparedReach | bool | None = None  # the reaches without collision fields (False: none given)
        self._options = {"retries": retries, "mode": mode, "posture_stiffness": posture_stiffness, "engine": engine,
                         "poses": poses}
        self._pending = attempts(start, fields, settings, retries=retries, mode=mode,
                                 posture_stiffness=posture_stiffness, limits=(network.lower, network.upper),
                                 poses=poses)
        self._bound: list[Bound] = []
        self._lock = threading.Lock()
        #: the first attempt's compiled relaxation towards fixed targets, once bound (None: not, or not compiled)
        self.first: Toward | None = None

    def bound(self, i: int, goals: Sequence[Contribution]) -> Bound | None:
        """The i-th attempt (bound with ``goals`` the first time), or None when there are fewer attempts."""
        if i < len(self._bound):
            return self._bound[i]
        with self._lock:  # the attempts are a generator: one thread at a time extends them
            while len(self._bound) <= i:
                attempt = next(self._pending, None)
                if attempt is None:
                    return None
                self._bound.append(self._bind(attempt, goals))
                if len(self._bound) == 1:
                    self.first = self._bound[0].toward
        return self._bound[i]

    def _bind(self, attempt: Attempt, goals: Sequence[Contribution]) -> Bound:
        """An attempt bound to the network with the goals: its plan, compiled arrays and compiled relaxation."""
        plan, cp = prepare(self.network, [*goals, *attempt.fields], self.start, attempt.settings, engine=self.engine)
        turnable = cp is not None and all([t.goal is not None if t.angular else t.target is not None
                                           for t in plan.tasks])
        kept = cp is not None and plan.retargetable  # (a volume field's verdict: Toward's)
        toward = Toward(plan, cp, attempt.settings, self.duration) if kept else None
        return Bound(*attempt, plan, cp, toward, turnable, sum([type(g) is not PointAttractor for g in goals]))

    def attempt(self, i: int, goals: Callable[[], Sequence[Contribution]]) -> Bound | None:
        """The i-th attempt as :meth:`bound`, the goals made (``goals()``) only when it is bound for the first time."""
        return self._bound[i] if i < len(self._bound) else self.bound(i, goals())

    def relax_one(self, b: Bound, goals: Sequence[Contribution]) -> Rollout:
        """One attempt's relaxation towards the goals."""
        if b.toward is None or not all([type(g) is PointAttractor for g in goals]):
            turned = poses.turned_goals(b.plan.tasks, b.wrist_goals, goals) if b.turnable else None
            if turned is not None:
                return relax_turned(b.plan, b.compiled, turned, self.start, self.duration, b.settings,
                                    functools.partial(BoundNetwork, self.network, [*goals, *b.fields], self.start))
            return relax(self.network, goals, self.start, duration=self.duration, fields=b.fields,
                         settings=b.settings, engine=self.engine)
        if len(goals) == 1:  # one effector: the plan's one task is its
            return b.toward([goals[0].target], self.start)
        points = {g.effector: g.target for g in goals}
        return b.toward([points[t.effector] for t in b.plan.tasks], self.start)

    def relax(self, goals: Sequence[Contribution] | None = None, *, points: Sequence[np.ndarray] | None = None,
              tried: Rollout | None = None) -> Rollout:
        """The attempts relaxed in turn: the first rollout that reaches, else the closest (by its shortfall).

        Args:
            goals: the goals of the reach.
            points: instead of ``goals``, fixed targets (m, checked finite 3-vectors), one per
                effector of the network in its order: the point attractors are made only for an
                attempt that needs them (one bound for the first time, or not compiled).
            tried: the rollout of ``first`` towards ``points``, run already (a miss): the attempts
                go on from the second.

        The network's nodes hold the returned rollout's final values, not the last one run.
        """
        best, far, count, bound, held = None, np.inf, 0, self._bound, {}
        if points is not None and bound and bound[0].toward is not None:  # the common case: one compiled call
            best, count = tried if tried is not None else bound[0].toward(points, self.start), 1
            if best.reached:
                return best
            far = rollout_shortfall(best)
        while True:
            if count < len(bound):
                b = bound[count]
            else:
                goals = goals if goals is not None else self._goals(points)
                if (b := self.bound(count, goals)) is None:
                    break
            if best is not None and not worth(b, best.residual) and not self._held(goals, points, held):
                break  # the attempts that remain are for near misses only, or for reaches their body holds
            count += 1
            if points is not None and b.toward is not None:  # the plan's tasks are the network's effectors
                r = b.toward(points, self.start)
            else:
                r = self.relax_one(b, goals if goals is not None else (goals := self._goals(points)))
            if r.reached:  # the first that reaches ends the attempts, before the next retry is even built
                best = r.updated(changed=b.changed) if b.changed else r
                break
            s = rollout_shortfall(r)
            if best is None or closer(s, far):
                best, far = (r.updated(changed=b.changed) if b.changed else r), s
        if not best.reached and self._fallbacks and (best.residual < RECALIBRATE_WITHIN
                                                     or self._held(goals, points, held)):
            best, far, count = self._recalibrated(best, far, count, goals, points, bool(held.get("held")))
        if count > 1:
            best = best.updated(attempts=count)
        if not best.reached and self._continuations > 0 and continuation.continues(
                self._fields, best, self._continued_from, held=lambda: self._held(goals, points, held)):
            best = self._continued(best, goals, points, self._held(goals, points, held))
        if best.attempts > 1:
            self.network.hold(best)
        return best

    def _held(self, goals: Sequence[Contribution] | None, points: Sequence[np.ndarray] | None, memo: dict) -> bool:
        """Whether the reach is held by its collision fields: without them, its attempts reach (asked once).

        The attempts for near misses (the random restarts, the recalibrated rounds, the continuation)
        are then worth running whatever the distance: the target is within the body's reach, and
        what stops the reach is its own volume or an obstacle on its links, not the workspace's edge.
        """
        if "held" not in memo:
            if self._plain is None:
                fields = [f for f in self._fields if not collision_field(f)]
                self._plain = False if len(fields) == len(self._fields) else PreparedReach(
                    self.network, self.start, fields, self._settings, self.duration, **self._options,
                    continuations=0)
            memo["held"] = bool(self._plain) and self._plain.relax(goals, points=points).reached
        return memo["held"]

    def _continued(self, best: Rollout, goals: Sequence[Contribution] | None, points: Sequence[np.ndarray] | None,
                   held: bool) -> Rollout:
        """The reach relaxed again from where its closest attempt stopped (or last was clear), joined if it reaches.

        With the continuation's first attempt alone (:data:`~pmp_schema.continuation.RETRIES`), or
        all of them for a reach its body holds (``held``, :meth:`_held`).
        """
        samples, distance = continuation.resumed(self.network, self._fields, best)
        if samples is not None and samples < 2:
            return best  # it collided at once: from its start again, the round with margin 0 was that
        start = best.q_final if samples is None else best.q[samples - 1]
        retries = self._options["retries"] if held else continuation.RETRIES
        second = PreparedReach(self.network, start.copy(), recalibration.without_margin(self._fields),
                               self._settings, self.duration, **{**self._options, "retries": retries},
                               continuations=self._continuations - 1,
                               continued_from=best.residual if samples is None else np.inf)
        r = second.relax(goals, points=points)
        if r.reached or (samples is not None and r.collision_free):  # a miss clear of collision beats one through it
            return continuation.joined(best, r, samples=samples, distance=distance)
        return best.updated(attempts=best.attempts + r.attempts)

    def _recalibrated(self, best: Rollout, far: float, count: int, goals: Sequence[Contribution] | None,
                      points: Sequence[np.ndarray] | None, held: bool) -> tuple[Rollout, float, int]:
        """The attempts again with their self-collision fields recalibrated where the closest stopped.

        Up to :data:`~pmp_schema.recalibration.RECALIBRATIONS` rounds (none without such a field),
        each adding the posture where the closest attempt so far stopped to the postures of the
        rounds before, then one round with the fields' margin 0 as well
        (:func:`~pmp_schema.recalibration.without_margin`): the first attempt that reaches ends
        them, else the closest of all is kept. ``held``: the reach is held by its collision fields
        (:meth:`_held`), and every attempt is worth running again.
        """
        postures: list[np.ndarray] = []
        volume = None if self.network.volume is None else self.network.volume()
        for _ in range(RECALIBRATIONS):
            postures.append(best.q[-1])
            if not changes(self._bound[0].fields, postures, volume, self.network.model.nq):
                postures.pop()  # nothing changes where the closest stopped: the relaxations would be the same
                break
            best, far, count = self._round(best, far, count, goals, points, WHAT,
                                           lambda fields: recalibrated(fields, postures), held)
            if best.reached:
                return best, far, count
        if recalibration.lowers(self._bound[0].fields):
            best, far, count = self._round(best, far, count, goals, points, recalibration.LOWERED,
                                           lambda fields: recalibration.without_margin(recalibrated(fields, postures)),
                                           held)
        return best, far, count

    def _round(self, best: Rollout, far: float, count: int, goals: Sequence[Contribution] | None,
               points: Sequence[np.ndarray] | None, what: str,
               changed: Callable[[list[Contribution]], list[Contribution]],
               held: bool) -> tuple[Rollout, float, int]:
        """The bound attempts worth running again, fields ``changed``: the first that reaches, else the closest."""
        for kept in list(self._bound):
            if not (held or worth(kept, best.residual)):
                continue
            goals = goals if goals is not None else self._goals(points)
            b = self._bind(Attempt((*kept.changed, what), changed(kept.fields), kept.settings), goals)
            compiled = points is not None and b.toward is not None
            r = b.toward(points, self.start) if compiled else self.relax_one(b, goals)
            count += 1
            if r.reached:
                return r.updated(changed=b.changed), far, count
            s = rollout_shortfall(r)
            if closer(s, far):
                best, far = r.updated(changed=b.changed), s
        return best, far, count

    def _goals(self, points: Sequence[np.ndarray]) -> list[Contribution]:
        return [PointAttractor(e, p) for e, p in zip(self.network.effectors, points, strict=True)]


def relax_attempts(network: Network, goals: Sequence[Contribution], start: np.ndarray, duration: float,
                   fields: Sequence[Contribution], settings: RelaxationSettings, *, retries: int, mode: str,
                   posture_stiffness: float, engine: str = "default") -> Rollout:
    """The attempts of one reach, relaxed in turn (:meth:`PreparedReach.relax`, bound for this reach only)."""
    return PreparedReach(network, start, fields, settings, duration, retries=retries, mode=mode,
                         posture_stiffness=posture_stiffness, engine=engine,
                         poses=retries_for(goals) is POSE_RETRIES).relax(goals)
