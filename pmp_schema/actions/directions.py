"""The direction map: 8 neurons with preferred pushing directions 45 degrees apart, coding any direction."""

from __future__ import annotations

import math

import numpy as np

from pmp_schema.errors import InvalidTargetError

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
