"""The attempts of a reach: the relaxations it runs in turn, the closest kept, the first that reaches ending them.

One definition for a single reach (:meth:`BodySchema.reach`, :func:`relax_attempts`) and for the
rows of a batch (:mod:`pmp_schema.batch`): the same fields and settings in each attempt
(:func:`attempts`), the same choice of the closest (:func:`closer`) and the same verdict
(:func:`~pmp_schema.network.rollout.reached`).
"""

from __future__ import annotations

import threading
from collections.abc import Iterator, Sequence
from typing import NamedTuple

import numpy as np

from pmp_schema.modes import DEFAULT_RANGE, PAPER_RANGE, POSE_RETRIES, retries_for
from pmp_schema.network.assembly import Network
from pmp_schema.network.contributions import Contribution, PointAttractor, Posture
from pmp_schema.network.engine import relax
from pmp_schema.network.engine.compiled import CompiledPlan
from pmp_schema.network.engine.engine import prepare, relax_toward
from pmp_schema.network.engine.plan import Plan
from pmp_schema.network.engine.sampling import record
from pmp_schema.network.rollout import Rollout, reached  # noqa: F401  (the verdict of a row of a batch too)
from pmp_schema.network.settings import RelaxationSettings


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

    The first is the caller's; each of the first ``retries`` of :data:`~pmp_schema.modes.RETRIES`
    (of :data:`~pmp_schema.modes.POSE_RETRIES` for pose goals, ``poses``, or a full target rotation
    among the fields) then changes only what it names. Lazy: a reach that the first relaxation
    settles builds no retry.
    """
    all_fields = mode_fields(fields, start, mode, posture_stiffness)
    yield Attempt((), all_fields, settings)
    for retry in (POSE_RETRIES if poses else retries_for(fields))[:retries]:
        posture = Posture(retry.reference(start, *limits), stiffness=retry.pull)
        yield Attempt((retry.what,), [f for f in all_fields if type(f) is not Posture] + [posture],
                      retry.settings(settings), retry.within)


def worth(attempt: Attempt | Bound, residual: float | np.ndarray) -> bool | np.ndarray:
    """Whether an attempt runs after the closest so far ended ``residual`` (m; one or one per row) from its target."""
    if attempt.within is None:
        return np.full(np.shape(residual), True)[()]  # a bool, or one per row
    return residual < attempt.within


def closer(residual: float | np.ndarray, best: float | np.ndarray) -> bool | np.ndarray:
    """Whether an attempt's residual (m; one or one per row) replaces the best so far: only if strictly smaller."""
    return residual < best


class Bound(NamedTuple):
    """One attempt bound to the network: its plan, and the plan's compiled arrays when it has no Python part."""

    changed: tuple[str, ...]
    fields: list[Contribution]
    settings: RelaxationSettings
    within: float | None
    plan: Plan
    compiled: CompiledPlan | None
    retarget: bool  # compiled, of position tasks only: point goals elsewhere move only its targets


class PreparedReach:
    """The attempts of the reaches that share a network, a start, fields, settings and a duration, bound once.

    Each attempt's plan is bound when first needed and kept: a reach towards other fixed targets
    runs the compiled relaxation of that plan towards them
    (:func:`~pmp_schema.network.engine.engine.relax_toward`).
    Attempts with Python parts (torque fields, contacts, moving attractors, orientations) are bound
    again for every reach, as :func:`~pmp_schema.network.engine.relax` does.

    Args:
        network: the network of the reaches' effectors.
        start: the start configuration (rad or m).
        fields: the caller's fields (the mode's defaults are added to each attempt).
        settings: the caller's settings (each retry changes only what it names).
        duration: movement time (s).
        retries: how many retries follow the first relaxation.
        mode: the reach's mode ("covert", "overt", "paper" or "follow").
        posture_stiffness: the schema's pull towards the start posture (N m/rad).
        engine: "default", or "reference" (nothing is compiled then).
        poses: the reaches' goals are poses (their retries are :data:`~pmp_schema.modes.POSE_RETRIES`).

    """

    def __init__(self, network: Network, start: np.ndarray, fields: Sequence[Contribution],
                 settings: RelaxationSettings, duration: float, *, retries: int, mode: str, posture_stiffness: float,
                 engine: str = "default", poses: bool = False) -> None:
        self.network, self.start, self.duration, self.engine = network, start, float(duration), engine
        self._pending = attempts(start, fields, settings, retries=retries, mode=mode,
                                 posture_stiffness=posture_stiffness, limits=(network.lower, network.upper),
                                 poses=poses)
        self._bound: list[Bound] = []
        self._lock = threading.Lock()

    def bound(self, i: int, goals: Sequence[Contribution]) -> Bound | None:
        """The i-th attempt (bound with ``goals`` the first time), or None when there are fewer attempts."""
        if i < len(self._bound):
            return self._bound[i]
        with self._lock:  # the attempts are a generator: one thread at a time extends them
            while len(self._bound) <= i:
                attempt = next(self._pending, None)
                if attempt is None:
                    return None
                plan, cp = prepare(self.network, [*goals, *attempt.fields], self.start, attempt.settings,
                                   engine=self.engine)
                self._bound.append(Bound(*attempt, plan, cp, cp is not None and plan.retargetable))
        return self._bound[i]

    def relax_one(self, b: Bound, goals: Sequence[Contribution]) -> Rollout:
        """One attempt's relaxation towards the goals."""
        if not (b.retarget and all([type(g) is PointAttractor for g in goals])):
            return relax(self.network, goals, self.start, duration=self.duration, fields=b.fields,
                         settings=b.settings, engine=self.engine)
        if len(goals) == 1:  # one effector: the plan's one task is its
            targets = [goals[0].target]
        else:
            points = {g.effector: g.target for g in goals}
            targets = [points[t.effector] for t in b.plan.tasks]
        return relax_toward(b.plan, b.compiled, targets, self.start, self.duration, b.settings)

    def relax(self, goals: Sequence[Contribution]) -> Rollout:
        """The attempts relaxed in turn: the first rollout that reaches, else the closest.

        The network's nodes hold the returned rollout's final values, not the last one run.
        """
        best, count, bound = None, 0, self._bound
        while (b := bound[count] if count < len(bound) else self.bound(count, goals)) is not None:
            if best is not None and not worth(b, best.residual):
                break  # the attempts that remain are for near misses only
            count += 1
            r = self.relax_one(b, goals)
            if best is None or closer(r.residual, best.residual):
                best = r.updated(changed=b.changed) if b.changed else r
            if best.reached:  # before the next retry is even built
                break
        if count > 1:
            best = best.updated(attempts=count)
            record(self.network, best)
        return best


def relax_attempts(network: Network, goals: Sequence[Contribution], start: np.ndarray, duration: float,
                   fields: Sequence[Contribution], settings: RelaxationSettings, *, retries: int, mode: str,
                   posture_stiffness: float, engine: str = "default") -> Rollout:
    """The attempts of one reach, relaxed in turn (:meth:`PreparedReach.relax`, bound for this reach only)."""
    return PreparedReach(network, start, fields, settings, duration, retries=retries, mode=mode,
                         posture_stiffness=posture_stiffness, engine=engine,
                         poses=retries_for(goals) is POSE_RETRIES).relax(goals)
