"""Wrist pose: a virtual moment that turns an effector frame, through the angular rows of its Jacobian."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pmp_schema.errors import InvalidParameterError, InvalidTargetError, UnknownFrameError
from pmp_schema.network.contributions.base import BoundContribution, Contribution, FieldContext, Task
from pmp_schema.network.rotations import AXIS, ROTATION, goal_error


def as_rotation(value: object, *, what: str) -> np.ndarray:
    """A finite, orthonormal 3 x 3 rotation (det +1), or :class:`InvalidTargetError` naming ``what`` and the value."""
    try:
        r = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidTargetError(f"{what} must be a 3x3 rotation matrix, got {value!r}") from exc
    if r.shape != (3, 3):
        raise InvalidTargetError(f"{what} must be a 3x3 rotation matrix, got shape {r.shape}: {value!r}")
    gram = r.T @ r  # a reach checks its pose's rotation: numpy's few calls, not one per test, keep it cheap
    gram.flat[::4] -= 1.0
    gap = float(np.max(np.abs(gram)))  # NaN for a value that is not finite
    (a, b, c), (d, e, f), (g, h, i) = r.tolist()
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if not (gap <= ORTHONORMAL and det > 0):
        if not np.all(np.isfinite(r)):
            raise InvalidTargetError(f"{what} must be finite, got {r.tolist()}")
        raise InvalidTargetError(f"{what} is not a rotation matrix (R^T R - I up to {gap:.2g}, det "
                                 f"{det:.6g}): {r.tolist()}")
    return r


#: How far from orthonormal (largest entry of R^T R - I) a target rotation may be: float32 round-off.
ORTHONORMAL = 1e-6


@dataclass(frozen=True)
class Orientation(Contribution):
    """An orientation goal for one effector, superposed on its position goal.

    Either a full target rotation, or a single axis of the effector frame that must point along a
    direction in the root frame (e.g. the palm normal pointing down for pushing), leaving the
    rotation about that direction free.

    The goal adds three rows to the network's task: the angular Jacobian (LOCAL_WORLD_ALIGNED)
    scaled by ``length``, which makes a radian of error weigh as much as ``length`` metres of
    position error, and a virtual moment along the rotation error, timed by the same TBG.

    Attributes:
        effector: the effector frame.
        rotation: target rotation matrix (3 x 3) of the frame in the root frame, or None.
        axis: the frame's local axis (3-vector) to align, when ``rotation`` is None.
        direction: the root-frame direction (3-vector) the axis must point along.
        length: weight of the rotation error (m/rad), > 0.
        tolerance: final angle error (rad) below which the pose counts as reached; None for the
            relaxation's ``angle_tolerance``.

    """

    effector: str
    rotation: np.ndarray | None = None
    axis: np.ndarray | None = None
    direction: np.ndarray | None = None
    length: float = 0.1
    tolerance: float | None = np.deg2rad(3.0)

    def __post_init__(self) -> None:
        if self.rotation is not None:
            object.__setattr__(self, "rotation", as_rotation(self.rotation, what=f"rotation of {self.effector!r}"))
        else:
            if self.axis is None or self.direction is None:
                raise InvalidTargetError("an Orientation needs a rotation, or an axis and a direction")
            for name in ("axis", "direction"):
                v = np.asarray(getattr(self, name), dtype=float)
                if v.shape != (3,) or not np.all(np.isfinite(v)) or np.linalg.norm(v) < 1e-9:
                    raise InvalidTargetError(f"{name} of {self.effector!r} must be a non-zero 3-vector, got {v}")
                object.__setattr__(self, name, v / np.linalg.norm(v))
        if not np.isfinite(self.length) or self.length <= 0:
            raise InvalidParameterError(f"orientation length must be > 0 m/rad, got {self.length!r}")
        if self.tolerance is not None and (not np.isfinite(self.tolerance) or self.tolerance <= 0):
            raise InvalidParameterError(f"orientation tolerance must be > 0 rad, got {self.tolerance!r}")
        goal = self.rotation if self.rotation is not None else np.stack([self.axis, self.direction, np.zeros(3)])
        object.__setattr__(self, "_goal", goal)

    @property
    def kind(self) -> int:
        """ROTATION for a full target rotation, AXIS for an axis goal (:mod:`pmp_schema.network.rotations`)."""
        return ROTATION if self.rotation is not None else AXIS

    def bind(self, ctx: FieldContext) -> BoundContribution:
        """Three angular rows of the effector's Jacobian, weighted by ``length``."""
        if ctx.effectors and self.effector not in ctx.effectors:
            raise UnknownFrameError(self.effector, ctx.effectors)

        def error(t: float, position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
            return self.error(rotation)

        task = Task(self.effector, ctx.frame_id(self.effector), angular=True, weight=self.length, error=error,
                    tolerance=self.tolerance, goal_kind=self.kind, goal=self._goal)
        return BoundContribution(tasks=(task,))

    def error(self, rotation: np.ndarray) -> np.ndarray:
        """Rotation error (rad) in the root frame: the rotation vector that takes the frame to the goal."""
        return goal_error(self.kind, self._goal, np.asarray(rotation, dtype=float))
