"""A missed reach with a self-collision field, tried again with its spheres recalibrated where it stopped.

The field keeps the links' spheres apart, each pair's gap corrected by its slack, measured over
sampled configurations (:mod:`pmp_schema.robots.sphere_slack`): the least by which the spheres
measured a pair closer than its links are. Where a link's spheres reach far out of it (the iCub's
chest, head and thighs), that least is far from the truth at a given posture: the spheres of the
iCub's bimanual reaches still measured the arms and the hips 15 mm (median) and up to 60 mm closer
to the chest than coal did, and a reach stopped 15-75 mm short with its arms against a chest they
did not touch.

So a reach whose attempts all missed is relaxed again with the slack measured at the posture where
the closest of them stopped (exact distances, coal), the larger kept per pair, as TrajOpt
re-linearises its collision constraints at each iterate from exact signed distances: the spheres
still give the field its directions, the exact geometry gives their offsets where the reach is
held. Up to :data:`RECALIBRATIONS` times, each at where the closest so far stopped. Measured on 30
bimanual iCub targets from collision-free configurations (``benchmarks/bench_collisions.py``): 10
of the 12 that the calibrated spheres missed reached in one or two rounds. The verdict stays exact:
an offset that let a link into another, elsewhere on the path, is a colliding attempt.

A reach that the recalibrated rounds still miss is relaxed once more with its self-collision fields'
margin at 0 (:func:`without_margin`): the margin is the clearance the field aims at, while a reach is
judged only on contact (exact). Some of the iCub's link pairs are closer than 10 mm in most of
their configurations (its shoulder's first link and upper arm, in 76 % of the arm's), and a reach
whose target needs them closer stopped short, the pair held at the clearance it started with.
Measured on 100 bimanual iCub targets from collision-free configurations
(``benchmarks/bench_collisions.py``): see :data:`LOWERED`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from pmp_schema.network.contributions import Contribution, SelfCollision
from pmp_schema.network.contributions.volume import Volume

#: Rounds of recalibration after the attempts of a reach missed.
RECALIBRATIONS = 3
#: m: only a reach whose closest attempt ended this near its target is recalibrated: the misses it
#: resolves ended 15-75 mm short, while a target out of reach (most of a reachability map's grid)
#: is not brought within it by a truer clearance (the random restarts' distance, ``modes.RESTART_WITHIN``).
RECALIBRATE_WITHIN = 0.1
#: What a recalibrated attempt changes (the rollout's ``changed``).
WHAT = "its self-collision field's slack measured again (exact) at where the closest attempt stopped"


#: What the last round changes (the rollout's ``changed``): of the 12 of 100 bimanual iCub targets that the
#: recalibrated rounds missed, it reached 4 (88 -> 92 %), every sample collision-free by coal.
LOWERED = "its self-collision field's margin lowered to 0 (a reach is judged on contact alone, exact)"


def without_margin(fields: Sequence[Contribution]) -> list[Contribution]:
    """The fields with each self-collision field's margin 0 (m)."""
    return [dataclasses.replace(f, margin=0.0) if type(f) is SelfCollision else f for f in fields]


def lowers(fields: Sequence[Contribution]) -> bool:
    """Whether :func:`without_margin` changes the fields: a self-collision field among them with a margin."""
    return any([type(f) is SelfCollision and f.margin > 0 for f in fields])


def recalibrated(fields: Sequence[Contribution], postures: Sequence[np.ndarray]) -> list[Contribution]:
    """The fields with each self-collision field also calibrated at the postures (rad or m)."""
    more = tuple(tuple(np.asarray(q, dtype=float).tolist()) for q in postures)
    return [dataclasses.replace(f, calibrated_at=(*f.calibrated_at, *more)) if type(f) is SelfCollision else f
            for f in fields]


def changes(fields: Sequence[Contribution], postures: Sequence[np.ndarray], volume: Volume | None, nq: int) -> bool:
    """Whether calibrating the fields' self-collision fields at the postures changes any pair's slack.

    It does not where the pairs are not near, or where their spheres are no more conservative than
    the slack they have (then the relaxations would be the same), nor without a measurable volume.
    """
    if volume is None or volume.slack_at is None:
        return False
    return any([not np.array_equal(g.slack(volume, nq), f.slack(volume, nq))
                for f, g in zip(fields, recalibrated(fields, postures), strict=True) if type(f) is SelfCollision])
