"""The shape of a reach: how close its speed is to the minimum-jerk bell and its path to the chord."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pmp_schema.errors import InvalidParameterError, UnknownFrameError
from pmp_schema.network.rollout import Rollout

#: A reach is bell-shaped when its normalised speed is within this rms of the minimum-jerk profile ...
SPEED_TOLERANCE = 0.1
#: ... and straight when no sample is farther than this fraction of the chord from it.
PATH_TOLERANCE = 0.05


@dataclass(frozen=True)
class MovementShape:
    """How one effector's movement compares with the straight minimum-jerk reach of its chord.

    Attributes:
        speed_rms: rms over the intervals of (speed / peak speed) - (minimum-jerk speed / its peak),
            both at the interval's normalised mid-time t / T (dimensionless; 0 for a perfect bell).
        path_deviation: largest distance of a sample from the start-goal chord, over the chord's
            length (dimensionless; 0 for a straight path).
        chord: the chord's length (m).
        bell_shaped: ``speed_rms <= SPEED_TOLERANCE``.
        straight: ``path_deviation <= PATH_TOLERANCE``.

    """

    speed_rms: float
    path_deviation: float
    chord: float
    bell_shaped: bool
    straight: bool

    @property
    def ok(self) -> bool:
        """Bell-shaped and straight."""
        return self.bell_shaped and self.straight


def minimum_jerk_speed(s: np.ndarray) -> np.ndarray:
    """The minimum-jerk speed profile 30 s^2 (1 - s)^2 at normalised times s in [0, 1], over its peak (1 at s = 0.5)."""
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    return 30.0 * s**2 * (1.0 - s) ** 2 / 1.875


def shape_of(t: np.ndarray, x: np.ndarray, goal: np.ndarray) -> MovementShape:
    """The shape of a sampled movement from x[0] towards ``goal``: is it bell-shaped and straight?

    Time is normalised by the duration T = t[-1] - t[0] and the speed by its peak, so that the
    criterion holds for any duration and distance; each interval's mean speed is compared with the
    normalised minimum-jerk speed 30 s^2 (1 - s)^2 / 1.875 at the interval's mid-time s. The path's
    deviation is the largest distance of a sample from the segment x[0] -> goal (an overshoot past
    the goal counts), over the segment's length.

    Args:
        t: (n,) increasing sample times (s), n >= 3.
        x: (n, 3) positions at those times (m).
        goal: (3,) where the movement goes (m): the target.

    Returns:
        The shape; a movement that never moves has speed_rms and path_deviation infinite.

    Raises:
        InvalidParameterError: arrays of the wrong shape, not finite, or times not increasing.

    """
    t, x, goal = (np.asarray(a, dtype=float) for a in (t, x, goal))
    if t.ndim != 1 or t.size < 3 or x.shape != (t.size, 3) or goal.shape != (3,):
        raise InvalidParameterError(f"shape_of needs t (n >= 3,), x (n, 3) and goal (3,); got {t.shape}, "
                                    f"{x.shape}, {goal.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x)) and np.all(np.isfinite(goal))):
        raise InvalidParameterError("shape_of needs finite times, positions and goal")
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise InvalidParameterError(f"sample times must increase; interval {int(np.argmin(dt))} is {dt.min()!r} s")
    speed = np.linalg.norm(np.diff(x, axis=0), axis=1) / dt
    chord = goal - x[0]
    length = float(np.linalg.norm(chord))
    peak = float(speed.max())
    if peak == 0.0 or length == 0.0:
        return MovementShape(np.inf, np.inf, length, False, False)
    mid = (0.5 * (t[1:] + t[:-1]) - t[0]) / (t[-1] - t[0])
    rms = float(np.sqrt(np.mean((speed / peak - minimum_jerk_speed(mid)) ** 2)))
    along = np.clip((x - x[0]) @ chord / length**2, 0.0, 1.0)
    deviation = float(np.max(np.linalg.norm(x - x[0] - np.outer(along, chord), axis=1)) / length)
    return MovementShape(rms, deviation, length, rms <= SPEED_TOLERANCE, deviation <= PATH_TOLERANCE)


def movement_shape(rollout: Rollout, effector: str | None = None) -> MovementShape:
    """:func:`shape_of` one effector's movement in a rollout, towards its final target.

    Args:
        rollout: a reach.
        effector: the effector (default: the rollout's only one).

    Raises:
        UnknownFrameError: an effector the rollout did not move (or none named when it moved several).

    """
    if effector is None:
        if len(rollout.effectors) != 1:
            raise UnknownFrameError("None", rollout.effectors)
        effector = rollout.effectors[0]
    if effector not in rollout.x:
        raise UnknownFrameError(effector, rollout.effectors)
    return shape_of(rollout.t, rollout.x[effector], rollout.target[effector][-1])
