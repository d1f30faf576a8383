"""Configurations drawn inside the joint limits, free of self-collision where the drawn joints can change it.

A draw moves some joints (an arm, the waist) and leaves the others at home. A pair of links that
none of the drawn joints moves against the other (the chest and the resting arm while the other arm
is drawn, say) is in the same contact at every draw: checking it could only reject all of them. So a
collision-free draw checks the pairs that the drawn joints move against each other, and says how
many draws it took; a contact of the resting links is the home posture's, which ``pmp-schema check``
reports.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import pinocchio as pin

from pmp_schema.errors import InvalidConfigurationError

#: Most draws before a collision-free configuration is given up on.
MAX_DRAWS = 10_000


class Sampled(Protocol):
    """What a draw reads of a body (:class:`pmp_schema.robots.Body` has it)."""

    name: str
    model: pin.Model
    lower: np.ndarray
    upper: np.ndarray

    def neutral(self) -> np.ndarray:
        """The home posture."""


@dataclass(frozen=True)
class Draw:
    """A configuration drawn free of self-collision.

    Attributes:
        q: the configuration (rad or m per joint).
        draws: draws it took (1: the first was free).
        checked: pairs of the body's collider checked (those the drawn joints move).

    """

    q: np.ndarray
    draws: int
    checked: int


def moved_pairs(model: pin.Model, geom: pin.GeometryModel, pairs: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Indices into ``pairs`` (P x 2 geometry objects) of the pairs that the joints at q indices ``idx`` move.

    Two objects move against each other when a drawn joint carries one of them and not the other
    (it is in the support of exactly one of their parent joints).
    """
    drawn = {j for j in range(1, model.njoints) if model.joints[j].idx_q in set(np.asarray(idx).tolist())}
    parents = [o.parentJoint for o in geom.geometryObjects]
    supports = [set(model.supports[p]) & drawn for p in parents]
    return np.array([k for k, (i, j) in enumerate(np.asarray(pairs, dtype=int).reshape(-1, 2).tolist())
                     if supports[i] ^ supports[j]], dtype=int)


def collision_free(body: Sampled, collider: object, rng: np.random.Generator, idx: np.ndarray) -> Draw:
    """Draws q uniform inside the limits at q indices ``idx`` (home elsewhere) until the moved pairs are apart.

    Args:
        body: the body.
        collider: its :class:`~pmp_schema.robots.collisions.Collider` (exact checks, coal).
        rng: the random generator.
        idx: the q indices drawn.

    Raises:
        InvalidConfigurationError: no collision-free draw in :data:`MAX_DRAWS`.

    """
    moved = moved_pairs(body.model, collider.geom, collider.pairs, idx)
    for n in range(1, MAX_DRAWS + 1):
        q = body.neutral()
        q[idx] = rng.uniform(body.lower[idx], body.upper[idx])
        if not np.isin(collider.colliding(q), moved).any():
            return Draw(q, n, len(moved))
    raise InvalidConfigurationError(f"body {body.name!r}: no collision-free configuration in {MAX_DRAWS} draws "
                                    f"({len(moved)} pairs checked)")
