"""The direction map: 8 neurons with preferred pushing directions 45 degrees apart, coding any direction."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from pmp_schema.errors import InvalidTargetError

if TYPE_CHECKING:
    from pmp_schema.concepts import Percept

#: Number of direction neurons and their preferred directions in the table plane (rad, root frame).
N_DIRECTIONS = 8
PREFERRED = np.arange(N_DIRECTIONS) * (2.0 * math.pi / N_DIRECTIONS)
_UNITS = np.stack([np.cos(PREFERRED), np.sin(PREFERRED)], axis=1)


def unit(angle: float) -> np.ndarray:
    """The unit vector (3,) in the table plane at ``angle`` (rad) from the root frame's +x axis."""
    return np.array([math.cos(angle), math.sin(angle), 0.0])


def heading(vector: np.ndarray) -> float:
    """The angle (rad) of a vector's projection on the table plane.

    Raises:
        InvalidTargetError: the vector has no horizontal component.

    """
    v = np.asarray(vector, dtype=float)
    if not np.all(np.isfinite(v[:2])) or math.hypot(v[0], v[1]) < 1e-12:
        raise InvalidTargetError(f"a pushing direction needs a horizontal component, got {v.tolist()}")
    return math.atan2(v[1], v[0])


def activity(angle: float) -> np.ndarray:
    """Distributed activity of the 8 direction neurons for a direction (rad), each in [0, 1].

    Each neuron is tuned as a half-wave rectified cosine of the angle to its preferred direction, so two
    to four neurons are active for any direction (Fig. 9, top). A rectified cosine has no odd harmonics
    beyond the first, so the population vector of 8 such neurons points exactly at the coded direction.
    """
    return np.maximum(0.0, np.cos(angle - PREFERRED))


def decode(a: np.ndarray) -> float:
    """The direction (rad) that a population activity codes: the angle of its population vector."""
    v = np.asarray(a, dtype=float) @ _UNITS
    return math.atan2(v[1], v[0])


def leg(
    a: np.ndarray,
    remaining: np.ndarray,
    *,
    tolerance: float,
    keep: int | None = None,
    allowed: Sequence[int] | None = None,
) -> tuple[int, float]:
    """The next leg of a push along preferred directions only: its direction neuron and length (m).

    The rest of the way is split between the two ``allowed`` preferred directions that bracket it. A leg
    under way (``keep``) goes on to the end of its share, so that the path does not zig-zag; a new leg
    takes the most active allowed neuron's direction first, unless its share is under ``tolerance``
    (m), and then its neighbour's.
    """
    r = np.asarray(remaining, dtype=float)[:2]
    usable = list(range(N_DIRECTIONS)) if allowed is None else list(allowed)
    if keep is not None and keep in usable:
        share = _shares(keep, _neighbour(keep, r, usable), r)
        if share[0] > 1e-9 and share[1] >= -1e-9:
            return keep, float(share[0])
    i = max(usable, key=lambda k: a[k])
    j = _neighbour(i, r, usable)
    share = _shares(i, j, r)
    if share[0] > tolerance or share[1] <= 0:
        return i, float(max(share[0], 0.0))
    return j, float(share[1])


def _neighbour(i: int, r: np.ndarray, usable: Sequence[int]) -> int:
    """The usable direction neuron nearest to i on r's side of it."""
    side = 1 if _UNITS[i, 0] * r[1] - _UNITS[i, 1] * r[0] >= 0 else -1
    return min((k for k in usable if k != i), key=lambda k: (side * (k - i)) % N_DIRECTIONS)


def _shares(i: int, j: int, r: np.ndarray) -> np.ndarray:
    """Lengths (m) of ``r`` along preferred directions i and j."""
    return np.linalg.solve(np.stack([_UNITS[i], _UNITS[j]], axis=1), r)


def faces(percept: Percept) -> list[int] | None:
    """Direction neurons normal to a flat-sided object's faces (at its seen heading); None: any direction.

    A point contact pushing a box obliquely or on a corner slides off it, so a box is pushed along these.
    """
    if percept.shape in ("sphere", "cylinder"):
        return None
    off = (PREFERRED - (percept.yaw or 0.0)) % (np.pi / 2)
    normal = [k for k in range(N_DIRECTIONS) if min(off[k], np.pi / 2 - off[k]) < np.radians(1)]
    return normal if len(normal) >= 3 else None
