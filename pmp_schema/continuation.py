"""A reach with a self-collision field that stopped short, continued from where it stopped.

A relaxation held by the self-collision field stops where the field balances the goal: against a
pair of links that its spheres measure closer than they are, or in a posture from which the straight
way on leads into the body. From the start, every attempt of such a reach may meet the same pair.
From where the closest collision-free attempt stopped the links are already past it: a second
movement from there, its field's margin 0 (the reach is judged on contact alone), is relaxed with
the reach's first attempt, and where it reaches, the reach's movement is the two, one after the
other (:func:`joined`: each movement's duration, every sample checked exactly by its verdict).
A continuation that misses is continued in turn, up to :data:`CONTINUATIONS` times, while each gets
closer than the one before (:data:`PROGRESS`). Measured on 100 bimanual iCub targets from
collision-free configurations (``benchmarks/bench_collisions.py``): of the 8 that the rounds of
:mod:`pmp_schema.recalibration` missed, 3 reached (92 -> 95 %), 1 of them after two continuations;
the xarm's one miss of 100 too.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pmp_schema.network.contributions import Contribution, SelfCollision
from pmp_schema.network.rollout import Rollout

#: How many times a reach may be continued, each from where the one before stopped.
CONTINUATIONS = 3
#: A continuation that misses is continued again only if it ended closer than this fraction of the miss it continued.
PROGRESS = 0.9
#: m: and the reach is continued only when its closest collision-free attempt ended this near its targets.
WITHIN = 0.1
#: Retries of a continuation: its first attempt alone (with its recalibrated rounds). The whole ladder
#: again had cost a panda's reachability map with self-collision (1859 points) 64 % more and reached
#: nothing more on it; its first attempt, 4 % more.
RETRIES = 0
#: What a continued reach changes (the rollout's ``changed``, before the second movement's own changes).
CONTINUED = ("continued from where the closest collision-free attempt stopped (a second movement, its "
             "self-collision fields' margin 0)")


def continues(fields: Sequence[Contribution], best: Rollout, continued_from: float) -> bool:
    """Whether a missed reach is continued: a self-collision field among its fields, its closest collision-free.

    A continuation (of a miss ``continued_from`` m short; infinite for the reach itself) only if it
    got closer by :data:`PROGRESS`.
    """
    return (any([type(f) is SelfCollision for f in fields]) and not best.reached and best.collision_free is True
            and best.residual < min(WITHIN, PROGRESS * continued_from))


def _samples(first: np.ndarray, then: np.ndarray) -> np.ndarray:
    return np.concatenate([first, then[1:]])  # the second starts where the first ended: its first sample is that


def _each(first: dict[str, np.ndarray], then: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {k: _samples(first[k], then[k]) for k in first if k in then}


def joined(first: Rollout, then: Rollout) -> Rollout:
    """One movement: ``first``'s samples, then those of ``then`` (which starts at ``first``'s last posture).

    ``then``'s times follow ``first``'s duration; its verdict, errors and final posture are the
    movement's; it is collision free when both are, and its least distance the lesser of theirs.
    """
    if not np.array_equal(first.q_final, then.q[0]):
        raise ValueError("the second movement does not start where the first ended")
    gate = (_samples(first.gate, then.gate) if len(first.gate) == len(first.t) and len(then.gate) == len(then.t)
            else np.zeros(0))
    distances = [d for d in (first.min_distance, then.min_distance) if d is not None]
    return Rollout(
        t=_samples(first.t, first.t[-1] + then.t), q=_samples(first.q, then.q), x=_each(first.x, then.x),
        tau=_samples(first.tau, then.tau), tau_intrinsic=_samples(first.tau_intrinsic, then.tau_intrinsic),
        force=_each(first.force, then.force), target=_each(first.target, then.target), error=dict(then.error),
        reached=then.reached, q_final=then.q_final, joint_names=then.joint_names,
        attempts=first.attempts + then.attempts, tolerance=then.tolerance, angle_tolerance=then.angle_tolerance,
        angle_error=dict(then.angle_error), moment=_each(first.moment, then.moment), gate=gate,
        changed=(*first.changed, CONTINUED, *then.changed),
        collision_free=None if first.collision_free is None or then.collision_free is None
        else first.collision_free and then.collision_free,
        min_distance=min(distances) if len(distances) == 2 else None)
