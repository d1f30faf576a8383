"""The attempts of a reach: the relaxations it runs in turn, the closest kept, the first that reaches ending them.

One definition for a single reach (:meth:`BodySchema.reach`, :func:`relax_attempts`) and for the
rows of a batch (:mod:`pmp_schema.batch`): the same fields and settings in each attempt
(:func:`attempts`), the same choice of the closest (:func:`closer`) and the same verdict
(:func:`reached`).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from pmp_schema.modes import DEFAULT_RANGE, PAPER_RANGE, RETRIES
from pmp_schema.network.assembly import Network
from pmp_schema.network.contributions import Contribution, Posture
from pmp_schema.network.engine import relax
from pmp_schema.network.engine.sampling import record
from pmp_schema.network.rollout import Rollout
from pmp_schema.network.settings import RelaxationSettings


class Attempt(NamedTuple):
    """One relaxation of a reach: what it changes against the caller's, its fields and its settings."""

    changed: tuple[str, ...]
    fields: list[Contribution]
    settings: RelaxationSettings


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
             mode: str, posture_stiffness: float) -> Iterator[Attempt]:
    """The relaxations a reach tries in turn until one reaches.

    The first is the caller's; each of the first ``retries`` of :data:`~pmp_schema.modes.RETRIES`
    then changes only what it names. Lazy: a reach that the first relaxation settles builds no retry.
    """
    all_fields = mode_fields(fields, start, mode, posture_stiffness)
    yield Attempt((), all_fields, settings)
    for retry in RETRIES[:retries]:
        posture = Posture(None if retry.posture == "mid" else start, stiffness=retry.pull)
        yield Attempt((retry.what,), [f for f in all_fields if type(f) is not Posture] + [posture],
                      retry.settings(settings))


def closer(residual: float | np.ndarray, best: float | np.ndarray) -> bool | np.ndarray:
    """Whether an attempt's residual (m; one or one per row) replaces the best so far: only if strictly smaller."""
    return residual < best


def reached(errors: np.ndarray, tolerances: np.ndarray) -> bool | np.ndarray:
    """The verdict: every task's final error below its tolerance (the last axis runs over the tasks)."""
    return np.all(np.asarray(errors) < tolerances, axis=-1)


def relax_attempts(network: Network, goals: Sequence[Contribution], start: np.ndarray, duration: float,
                   fields: Sequence[Contribution], settings: RelaxationSettings, *, retries: int, mode: str,
                   posture_stiffness: float, engine: str = "default") -> Rollout:
    """The attempts of one reach, relaxed in turn: the first rollout that reaches, else the closest.

    The network's nodes hold the returned rollout's final values, not the last one run.
    """
    best, count = None, 0
    for changed, fl, st in attempts(start, fields, settings, retries=retries, mode=mode,
                                    posture_stiffness=posture_stiffness):
        count += 1
        r = relax(network, goals, start, duration=duration, fields=fl, settings=st, engine=engine)
        if best is None or closer(r.residual, best.residual):
            best = replace(r, changed=changed) if changed else r
        if best.reached:  # before the next retry is even built
            break
    if count > 1:
        best = replace(best, attempts=count)
        record(network, best)
    return best
