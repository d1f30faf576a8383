"""The exact collision verdict of a movement under the collision fields: what a rollout says of its volume.

Every sample is checked on the body's exact geometry (the network's volume's ``check``): against
itself under :class:`~pmp_schema.fields.SelfCollision`, against the shapes of the obstacles that
guard links. Coal measures only where the fitted spheres (less their pads) may touch: the verdict's
``collision_free`` is exact, ``min_distance`` is the exact deepest penetration (negative) of a
movement that collides and a lower bound (>= 0, from the spheres and the hulls' vertices) of the
clearance of one that does not (exact clearances: ``body.distances(q)``), None where nothing is
left to measure (every guarded pair in contact at the start, which the check leaves out). The
fields hold the spheres apart by their margins, so coal is rarely called (measuring every pair
within the margins, a kinova's reach took 11 times its relaxation).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from pmp_schema.network.assembly import Network
from pmp_schema.network.contributions.base import Contribution
from pmp_schema.network.contributions.collision import SelfCollision
from pmp_schema.network.contributions.obstacle import Obstacle
from pmp_schema.network.rollout import Rollout


def collision_field(c: Contribution) -> bool:
    """Whether a contribution is a collision field: one whose movements the exact verdict checks."""
    return isinstance(c, SelfCollision) or (isinstance(c, Obstacle) and bool(c.links))


def collision_check(network: Network, contributions: Sequence[Contribution]) -> Callable[[np.ndarray], float] | None:
    """The smallest signed distance (m) of a movement's samples (N, nq) under the contributions' collision fields.

    None when no collision field is among the contributions, or the network's volume has no check.
    Bound once per plan: the relaxations of a prepared reach call it on each of their movements.
    """
    self_collision = any(isinstance(c, SelfCollision) for c in contributions)
    obstacles = tuple(c for c in contributions if isinstance(c, Obstacle) and collision_field(c))
    volume = network.volume() if network.volume is not None and (self_collision or obstacles) else None
    if volume is None or volume.check is None:
        return None
    check = volume.check

    def distance(qs: np.ndarray) -> float:
        return float(check(qs, obstacles, self_collision, 0.0))

    return distance


def collision_fields(distance: float, reached: bool) -> dict[str, Any]:
    """A rollout's verdict fields from its movement's smallest signed distance (m): not reached when it collides."""
    free = distance >= 0.0
    return {"collision_free": free, "min_distance": distance if np.isfinite(distance) else None,
            "reached": reached and free}


def collision_verdict(network: Network, contributions: Sequence[Contribution], r: Rollout) -> Rollout:
    """The rollout with its exact collision verdict when a collision field is among the contributions."""
    check = collision_check(network, contributions)
    return r if check is None else r.updated(**collision_fields(check(r.q), r.reached))
