"""The force-limited effector: its servo parameters, how a path becomes servo targets, and a move's result."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from pmp_schema import checks
from pmp_schema.errors import InvalidParameterError, InvalidTargetError, LimitExceededError

#: Largest coordinate of a servo target (m): MuJoCo integrates a target at 1e11 m into NaN.
WORKSPACE = 10.0
#: Largest number of physics steps one call may run (1000 s at the default 2 ms step).
MAX_STEPS = 500_000
#: Largest physics step (s): the force-limited servo and the contacts are unstable above it.
MAX_TIMESTEP = 0.01


@dataclass(frozen=True)
class EffectorDrive:
    """How every effector body is driven: three slide joints, each with a compliant, force-limited servo.

    Each axis' servo force is ``stiffness * (target - x) + damping * (target_velocity - v)``, clamped to
    ``[-force_limit, force_limit]`` (N). The compliance is what makes heavy objects hard to push: against
    a resistance R the effector stops ``R / stiffness`` short of its target, so an attempted 5 cm push
    is a "unit force", as in the paper. An unlimited kinematic pusher would drag a 5 kg box as far
    as a 50 g cube.

    Attributes:
        force_limit: largest force each axis' servo exerts (N).
        stiffness: servo position gain (N/m).
        damping: servo velocity gain (N s/m); with the target's velocity fed forward it does not lag.
        mass: the effector body's mass (kg); gravity-compensated, so a free effector does not sag.

    """

    force_limit: float = 10.0
    stiffness: float = 220.0
    damping: float = 10.0
    mass: float = 0.1

    def __post_init__(self) -> None:
        units = {"force_limit": "N", "stiffness": "N/m", "damping": "N s/m", "mass": "kg"}
        for label, unit in units.items():  # a bool is no number here: True would pass as 1
            object.__setattr__(self, label, checks.real(getattr(self, label), f"effector {label}", low=0.0,
                                                        open_low=True, unit=unit))


@dataclass(frozen=True)
class MoveResult:
    """What one :meth:`Tabletop.move_effector` did.

    Attributes:
        final_position: the effector's position at the end (m, root frame).
        target: the last target of the servo (the path's end, m).
        max_tracking_error: largest distance between the effector and its moving target (m); large
            when the effector pushed something it could not move.
        max_contact_force: largest total normal force between the effector and anything (N).
        touched: names of the objects the effector touched, in the world's order.
        displacements: object name -> displacement of its centre over the move (m, (3,) each).

    """

    final_position: tuple[float, float, float]
    target: tuple[float, float, float]
    max_tracking_error: float
    max_contact_force: float
    touched: tuple[str, ...]
    displacements: dict[str, tuple[float, float, float]]

    def displacement(self, name: str) -> np.ndarray:
        """Displacement of one object over the move (m), as an array."""
        return np.asarray(self.displacements[name])


def as_path(path: Any, *, start: np.ndarray) -> np.ndarray:
    """Validate an effector path and return its waypoints as an (N, 3) array (m), N >= 2.

    Args:
        path: an (N, 3) sequence of waypoints (N >= 2), followed as given from the first; or a single
            point, shape (3,) or (1, 3), reached on a straight line from ``start``.
        start: the effector's current servo target (m), used for a single point.

    Raises:
        InvalidTargetError: the path is not numeric, not finite, or not of shape (3,) or (N, 3).

    """
    try:
        arr = np.array(path, dtype=float)
    except (TypeError, ValueError):
        raise InvalidTargetError(f"effector path must be an (N, 3) array of positions (m), got {path!r}") \
            from None
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 1:
        raise InvalidTargetError(f"effector path must have shape (N, 3) or (3,), got shape {np.shape(path)}")
    bad = ~np.all(np.isfinite(arr), axis=1)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise InvalidTargetError(f"effector path has a non-finite waypoint at index {i}: {arr[i].tolist()}")
    far = np.max(np.abs(arr), axis=1) > WORKSPACE
    if np.any(far):
        i = int(np.argmax(far))
        raise InvalidTargetError(f"effector path waypoint {i} {arr[i].tolist()} is beyond the world's "
                                 f"{WORKSPACE:g} m limit on every coordinate")
    if arr.shape[0] == 1:
        arr = np.vstack([start, arr])
    return arr


def check_steps(seconds: float, timestep: float, *, what: str = "duration") -> None:
    """Refuse a simulated time that would take more than :data:`MAX_STEPS` physics steps."""
    if seconds / timestep > MAX_STEPS:
        raise LimitExceededError(f"{what} of {seconds:g} s is {seconds / timestep:.3g} physics steps of "
                                 f"{timestep:g} s; the limit is {MAX_STEPS} steps ({MAX_STEPS * timestep:g} s)")


def check_timestep(timestep: Any) -> float:
    """A physics step (s) in (0, MAX_TIMESTEP]."""
    dt = check_duration(timestep, what="timestep")
    if dt > MAX_TIMESTEP:
        raise LimitExceededError(f"timestep must be <= {MAX_TIMESTEP:g} s (the servo and the contacts are "
                                 f"unstable above it), got {timestep!r}")
    return dt


def check_duration(duration: Any, *, what: str = "duration", allow_zero: bool = False,
                   unit: str = "seconds") -> float:
    """Return a duration (s) as a float, or raise an error naming it unless finite and > 0 (or >= 0)."""
    ok = isinstance(duration, int | float) and not isinstance(duration, bool) and math.isfinite(duration)
    if not ok or duration < 0 or (duration == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise InvalidParameterError(f"{what} must be a finite number of {unit} {bound}, got {duration!r}")
    return float(duration)


def effector_contacts(model: mujoco.MjModel, data: mujoco.MjData, geom: int,
                      geom_object: Mapping[int, str], touched: set[str]) -> float:
    """Return the total normal force on an effector's geom (N); add the objects it touches to ``touched``."""
    if data.ncon == 0:
        return 0.0
    pairs = data.contact.geom
    force, wrench = 0.0, np.zeros(6)
    for i in np.flatnonzero((pairs[:, 0] == geom) | (pairs[:, 1] == geom)):
        mujoco.mj_contactForce(model, data, int(i), wrench)
        force += abs(float(wrench[0]))
        other = int(pairs[i, 1] if pairs[i, 0] == geom else pairs[i, 0])
        if other in geom_object:
            touched.add(geom_object[other])
    return force


def sample_path(waypoints: np.ndarray, *, duration: float, timestep: float) -> tuple[np.ndarray, np.ndarray]:
    """Servo targets and target velocities at every physics step of a move.

    The waypoints are evenly spaced in time (waypoint k at ``k / (N - 1) * duration``) and joined by
    straight segments, which is how a rollout's effector path, sampled at a fixed rate, is meant.

    Args:
        waypoints: (N, 3) positions (m), N >= 2.
        duration: time to go from the first waypoint to the last (s).
        timestep: physics step (s).

    Returns:
        (targets, velocities): each (S, 3), S = the number of steps (at least 1); targets in m, m/s.

    """
    return sample_trajectory(np.linspace(0.0, duration, waypoints.shape[0]), waypoints, timestep=timestep)


def sample_trajectory(times: np.ndarray, values: np.ndarray, *, timestep: float) -> tuple[np.ndarray, np.ndarray]:
    """A trajectory's values and velocities at every physics step, joining its samples by straight segments.

    Args:
        times: (N,) increasing sample times (s), N >= 2, from 0.
        values: (N, D) samples (m, rad, ...).
        timestep: physics step (s).

    Returns:
        (targets, velocities): each (S, D) at the steps' ends ``k / S * times[-1]``, k = 1..S, where
        S = round(times[-1] / timestep) (at least 1); velocities are the segments' slopes.

    """
    times = np.asarray(times, dtype=float)
    steps = max(1, round(float(times[-1]) / timestep))
    n = times.shape[0]
    at = np.arange(1, steps + 1) / steps * times[-1]
    seg = np.clip(np.searchsorted(times, at, side="right") - 1, 0, n - 2)
    span = times[seg + 1] - times[seg]
    slope = (values[seg + 1] - values[seg]) / np.maximum(span, 1e-12)[:, None]
    targets = values[seg] + slope * (at - times[seg])[:, None]
    return targets, slope
