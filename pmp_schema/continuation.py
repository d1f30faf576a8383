"""A reach with a self-collision field that stopped short, continued from where it stopped.

A relaxation held by the self-collision field stops where the field balances the goal: against a
pair of links that its spheres measure closer than they are, or in a posture from which the straight
way on leads into the body. From the start, every attempt of such a reach may meet the same pair.
From where the closest attempt stopped the links are already past it: a second movement from
there, its field's margin 0 (the reach is judged on contact alone), is relaxed with the reach's
first attempt (all of them where its body holds it: :data:`RETRIES`), and where it reaches, the
reach's movement is the two, one after the other (:func:`joined`: each movement's duration, every
sample checked exactly by its verdict). A closest attempt that collided is continued from its last
sample clear of collision (:func:`clear_samples`), the samples after it left out: the field had let
it through a pair it measured apart; where that continuation misses but stays clear, the miss
returned is the two (one clear of collision rather than one through it). A continuation that
misses is continued in turn, up to :data:`CONTINUATIONS` times, while each gets closer than the one
before (:data:`PROGRESS`). A miss farther than :data:`WITHIN` is continued when its body holds it
(the reach without its collision fields gets there). Measured on 100 bimanual iCub targets from
collision-free configurations (``benchmarks/bench_collisions.py``): of the 8 that the rounds of
:mod:`pmp_schema.recalibration` missed, 6 reached (92 -> 98 %; 5 continued, 2 of them twice and 1
from the last clear sample of a reach through the chest, and 1 by the far miss's attempts); the
xarm's one miss of 100 too.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from pmp_schema.network.assembly import Network
from pmp_schema.network.contributions import Contribution, SelfCollision
from pmp_schema.network.engine.collision_verdicts import collision_check
from pmp_schema.network.rollout import Rollout
from pmp_schema.recalibration import RECALIBRATE_WITHIN

#: How many times a reach may be continued, each from where the one before stopped.
CONTINUATIONS = 3
#: A continuation that misses is continued again only if it ended closer than this fraction of the miss it continued.
PROGRESS = 0.9
#: m: and the reach is continued only when its closest attempt ended this near its targets (or its body
#: holds it): the near misses' distance, the recalibrated rounds' own.
WITHIN = RECALIBRATE_WITHIN
#: Retries of a continuation: its first attempt alone (with its recalibrated rounds), unless its body
#: holds the reach (the reach without its collision fields gets there): then all of them. The whole
#: ladder in every continuation had cost a panda's reachability map with self-collision (1859
#: points) 64 % more and reached nothing more on it; its first attempt alone, 4 % more; the ladder
#: for the reaches the body holds, 22 % more (with the far misses' attempts of the same reaches).
RETRIES = 0
#: What a continued reach changes (the rollout's ``changed``, before the second movement's own changes).
CONTINUED = ("continued from where the closest attempt stopped, or from its last sample clear of collision (a "
             "second movement, its self-collision fields' margin 0)")


def _guards_itself(fields: Sequence[Contribution]) -> bool:
    return any([type(f) is SelfCollision for f in fields])  # what a continuation is for


def movements(fields: Sequence[Contribution]) -> int:
    """The most relaxations one after the other that a reach with these fields returns (a continued one)."""
    return 1 + CONTINUATIONS if _guards_itself(fields) else 1


def continues(fields: Sequence[Contribution], best: Rollout, continued_from: float, *,
              held: Callable[[], bool] = lambda: False) -> bool:
    """Whether a missed reach is continued: a self-collision field among its fields, its closest checked.

    Its closest attempt ended within :data:`WITHIN` (m) of its targets, or farther from a target
    that the reach without its collision fields reaches (``held()``, asked last); a continuation (of
    a miss ``continued_from`` m short; infinite for the reach itself) only if it got closer by
    :data:`PROGRESS`.
    """
    return (_guards_itself(fields) and not best.reached and best.collision_free is not None
            and best.residual < PROGRESS * continued_from and (best.residual < WITHIN or held()))


def clear_samples(check: Callable[[np.ndarray], float], q: np.ndarray) -> tuple[int, float]:
    """How many of a movement's first samples (N, nq) are clear of collision, and their least distance (m).

    ``check`` is the movement's collision check (the smallest signed distance of samples, what is in
    contact at the first left out): the least distance of the first n samples falls with n, so the
    first collision is found by halving, each half one compiled check.
    """
    low, high, distance = 1, len(q), np.inf  # the first sample is clear (its contacts left out)
    while low < high:
        mid = (low + high + 1) // 2
        d = check(q[:mid])
        if d >= 0.0:
            low, distance = mid, d
        else:
            high = mid - 1
    return low, distance


def resumed(network: Network, fields: Sequence[Contribution], best: Rollout) -> tuple[int | None, float | None]:
    """Where a miss is continued from: its end if it is collision free (None, None), else its clear samples.

    For a movement that collides, the number of its first samples clear of collision and their least
    distance (m), as :func:`clear_samples` measures them with its verdict's check.
    """
    if best.collision_free:
        return None, None
    check = collision_check(network, fields)
    assert check is not None  # a verdict was given: the same fields check the movement
    return clear_samples(check, best.q)


def _samples(first: np.ndarray, then: np.ndarray) -> np.ndarray:
    return np.concatenate([first, then[1:]])  # the second starts where the first ended: its first sample is that


def _each(first: dict[str, np.ndarray], then: dict[str, np.ndarray], n: int) -> dict[str, np.ndarray]:
    return {k: _samples(first[k][:n], then[k]) for k in first if k in then}


def joined(first: Rollout, then: Rollout, *, samples: int | None = None, distance: float | None = None) -> Rollout:
    """One movement: ``first``'s samples (its first ``samples``), then those of ``then``, which starts at the last.

    ``then``'s times follow; its verdict, errors and final posture are the movement's; it is collision
    free when both parts are, and its least distance the lesser of theirs (``distance``, m: that of
    ``first``'s first ``samples``, clear of collision, as :func:`clear_samples` measured them).
    """
    n = len(first.t) if samples is None else samples
    if not np.array_equal(first.q[n - 1], then.q[0]):
        raise ValueError("the second movement does not start where the first ended")
    free, own = (first.collision_free, first.min_distance) if samples is None else (True, distance)
    parts = [d for d in (own, then.min_distance) if d is not None and np.isfinite(d)]
    gate = (_samples(first.gate[:n], then.gate) if len(first.gate) == len(first.t) and len(then.gate) == len(then.t)
            else np.zeros(0))
    return Rollout(
        t=_samples(first.t[:n], first.t[n - 1] + then.t), q=_samples(first.q[:n], then.q),
        x=_each(first.x, then.x, n), tau=_samples(first.tau[:n], then.tau),
        tau_intrinsic=_samples(first.tau_intrinsic[:n], then.tau_intrinsic), force=_each(first.force, then.force, n),
        target=_each(first.target, then.target, n), error=dict(then.error), reached=then.reached,
        q_final=then.q_final, joint_names=then.joint_names, attempts=first.attempts + then.attempts,
        tolerance=then.tolerance, angle_tolerance=then.angle_tolerance, angle_error=dict(then.angle_error),
        moment=_each(first.moment, then.moment, n), gate=gate, changed=(*first.changed, CONTINUED, *then.changed),
        collision_free=None if free is None or then.collision_free is None else free and then.collision_free,
        min_distance=min(parts) if parts else None)
