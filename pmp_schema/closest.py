"""The closest of a reach's attempts: how far each ended from reaching, in tolerances, and which one is kept.

One definition for a single reach (:class:`~pmp_schema.attempts.PreparedReach`) and for the rows of
a batch (:mod:`pmp_schema.batch`).
"""

from __future__ import annotations

import numpy as np

from pmp_schema.network.rollout import Rollout


def shortfall(distance: float | np.ndarray, angle: float | np.ndarray, tolerance: float,
              angle_tolerance: float) -> float | np.ndarray:
    """How far an attempt ended from reaching, in tolerances (one or one per row): below 1 for a reach.

    The larger of its largest distance (m) over the position tolerance and its largest angle to a
    wrist goal (rad; 0 without one) over the angle tolerance: a pose missed by 1 mm and 1 rad is
    further than one missed by 2 mm and 1 mrad, whichever distance is smaller.
    """
    if type(distance) is float and type(angle) is float:  # one reach: numpy's maximum without its call
        far, turned = distance / tolerance, angle / angle_tolerance
        return far if far >= turned or far != far else turned  # (NaN if either is, as np.maximum)
    return np.maximum(distance / tolerance, angle / angle_tolerance)[()]


#: In tolerances, added to the shortfall of a movement that a collision verdict found colliding: a miss is
#: the closest collision-free attempt where one is (of 30 iCub bimanual reaches with SelfCollision, 4 had
#: returned a colliding attempt closer to the target than a collision-free one).
COLLIDING = 1e12


def rollout_shortfall(r: Rollout) -> float:
    """:func:`shortfall` of a rollout, plus :data:`COLLIDING` for one that a collision verdict found colliding.

    The shortfall: its residual and its largest angle error, over its tolerances.
    """
    far = float(shortfall(r.residual, max(r.angle_error.values(), default=0.0), r.tolerance, r.angle_tolerance))
    return far + COLLIDING if r.collision_free is False else far


def closer(candidate: float | np.ndarray, best: float | np.ndarray) -> bool | np.ndarray:
    """Whether an attempt replaces the best so far: only if its :func:`shortfall` (one or one per row) is smaller."""
    return candidate < best
