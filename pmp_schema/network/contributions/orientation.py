"""Wrist pose: a virtual moment that turns an effector frame, through the angular rows of its Jacobian."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pmp_schema.errors import InvalidParameterError, InvalidTargetError, UnknownFrameError
from pmp_schema.network.contributions.base import Contribution, FieldContext, Supply, Task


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
        tolerance: final angle error (rad) below which the pose counts as reached.

    """

    effector: str
    rotation: np.ndarray | None = None
    axis: np.ndarray | None = None
    direction: np.ndarray | None = None
    length: float = 0.1
    tolerance: float = np.deg2rad(3.0)

    def __post_init__(self) -> None:
        if self.rotation is not None:
            r = np.asarray(self.rotation, dtype=float)
            if r.shape != (3, 3) or not np.all(np.isfinite(r)):
                raise InvalidTargetError(f"rotation of {self.effector!r} must be a finite 3x3 matrix, got {r.shape}")
            if not np.allclose(r.T @ r, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
                raise InvalidTargetError(f"rotation of {self.effector!r} is not a rotation matrix")
            object.__setattr__(self, "rotation", r)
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
        if not np.isfinite(self.tolerance) or self.tolerance <= 0:
            raise InvalidParameterError(f"orientation tolerance must be > 0 rad, got {self.tolerance!r}")

    def bind(self, ctx: FieldContext) -> Supply:
        """Three angular rows of the effector's Jacobian, weighted by ``length``."""
        if ctx.effectors and self.effector not in ctx.effectors:
            raise UnknownFrameError(self.effector, ctx.effectors)

        def error(t: float, position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
            return self.error(rotation)

        task = Task(self.effector, ctx.frame_id(self.effector), angular=True, weight=self.length, error=error,
                    tolerance=self.tolerance)
        return Supply(tasks=(task,))

    def error(self, rotation: np.ndarray) -> np.ndarray:
        """Rotation error (rad) in the root frame: the rotation vector that takes the frame to the goal."""
        if self.rotation is not None:
            return pin.log3(self.rotation @ rotation.T)
        current = rotation @ self.axis
        cross = np.cross(current, self.direction)
        s, c = np.linalg.norm(cross), float(current @ self.direction)
        if s < 1e-12:
            if c > 0:
                return np.zeros(3)
            # opposite: any axis perpendicular to the current one
            perp = np.cross(current, [1.0, 0.0, 0.0] if abs(current[0]) < 0.9 else [0.0, 1.0, 0.0])
            return np.pi * perp / np.linalg.norm(perp)
        return cross / s * np.arctan2(s, c)
