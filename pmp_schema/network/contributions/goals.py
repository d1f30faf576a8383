"""Goals: the elastic pulls on effectors that a relaxation integrates (point and moving attractors).

A goal supplies task rows: an effector's position Jacobian and its distance to the attractor, which
the effector unit's stiffness turns into a force, timed by the Time Base Generator.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from pmp_schema.errors import InvalidParameterError, InvalidTargetError
from pmp_schema.network.contributions.base import BoundContribution, Contribution, FieldContext, Task
from pmp_schema.network.paths import point_at

_FLOAT = np.dtype(float)


def as_point(value: object, *, what: str, of: str | None = None) -> np.ndarray:
    """A finite 3-vector, or :class:`InvalidTargetError` naming ``what`` and the bad value.

    ``of``: a name whose repr follows ``what`` in the message (put together only for an error).
    """
    if is_point(value):
        return value
    if type(value) is np.ndarray and value.dtype is _FLOAT:  # np.asarray would return it
        arr = value
    else:
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidTargetError(f"{_named(what, of)} must be a 3-vector (m), got {value!r}") from exc
    if arr.shape != (3,):
        raise InvalidTargetError(f"{_named(what, of)} must be a 3-vector (m), got shape {arr.shape}: {value!r}")
    if not math.isfinite(math.hypot(*arr.tolist())):  # one test for the common case: finite, and so is its norm
        if not np.all(np.isfinite(arr)):
            raise InvalidTargetError(f"{_named(what, of)} must be finite, got {arr.tolist()}")
        _check_distance(arr.reshape(1, 3), what=_named(what, of))
    return arr


def is_point(value: object) -> bool:
    """Whether ``value`` is what :func:`as_point` returns unchanged: a float ndarray of shape (3,), finite in norm."""
    return (type(value) is np.ndarray and value.dtype is _FLOAT and value.shape == (3,)
            and math.isfinite(math.hypot(*value.tolist())))


def _named(what: str, of: str | None) -> str:
    return what if of is None else f"{what} {of!r}"


def _check_distance(points: np.ndarray, *, what: str) -> None:
    """Finite points whose distance from the root is finite too: else no residual could be."""
    for p in points.tolist():
        if not math.isfinite(math.hypot(*p)):
            raise InvalidTargetError(f"{what} is too far: its distance from the root overflows a float, "
                                     f"got {p}")


@dataclass(frozen=True)
class PointAttractor(Contribution):
    """A fixed target for one effector: the reaching goal.

    Attributes:
        effector: the effector frame.
        target: target position in the root frame (m).

    """

    effector: str
    target: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "target", as_point(self.target, what=f"target of {self.effector!r}"))

    def bind(self, ctx: FieldContext) -> BoundContribution:
        """Three position rows towards a fixed target."""
        return BoundContribution(tasks=(Task(self.effector, ctx.frame_id(self.effector), target=self.target),))


@dataclass(frozen=True)
class VirtualTrajectory(Contribution):
    """A moving attractor (an "attracting wave"): the effector is pulled along a path.

    Attributes:
        effector: the effector frame.
        path: an (N, 3) array of points (m) traversed at uniform speed over ``duration``, or a
            function of time t (s) returning a 3-vector (m).
        duration: time over which an array path is traversed (s).

    """

    effector: str
    path: np.ndarray | Callable[[float], object]
    duration: float = 1.0
    _points: np.ndarray = field(init=False, repr=False, default_factory=lambda: np.zeros((0, 3)))

    def __post_init__(self) -> None:
        if not np.isfinite(self.duration) or self.duration <= 0:
            raise InvalidParameterError(f"duration must be > 0 s, got {self.duration!r}")
        if callable(self.path):
            as_point(self.path(0.0), what=f"path of {self.effector!r} at t=0")
            return
        try:
            pts = np.asarray(self.path, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidTargetError(f"path of {self.effector!r} must be an (N, 3) array, got {self.path!r}") from exc
        if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2:
            raise InvalidTargetError(f"path of {self.effector!r} must be an (N >= 2, 3) array, got shape {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise InvalidTargetError(f"path of {self.effector!r} must be finite")
        _check_distance(pts, what=f"path of {self.effector!r}")
        object.__setattr__(self, "_points", pts)

    def position(self, t: float) -> np.ndarray:
        """The attractor's position at time t (m)."""
        if callable(self.path):
            return as_point(self.path(float(t)), what=f"path of {self.effector!r} at t={t:.4g}")
        return point_at(self._points, self.duration, float(t))

    def bind(self, ctx: FieldContext) -> BoundContribution:
        """Three position rows towards the attractor's position at each sample."""
        def error(t: float, position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
            return self.position(t) - position

        path = None if callable(self.path) else self._points  # an array path runs in the compiled loop too
        task = Task(self.effector, ctx.frame_id(self.effector), error=error, reference=self.position, path=path,
                    path_duration=self.duration)
        return BoundContribution(tasks=(task,))


Goal = PointAttractor | VirtualTrajectory
