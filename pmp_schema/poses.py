"""Pose goals: what a reach accepts for an effector (a point or a full pose) and the goals it makes of it.

A full pose is a ``pin.SE3``, a ``(position, rotation)`` pair or a 4 x 4 homogeneous matrix; it
becomes a point attractor on the effector's position and a wrist goal (:class:`Orientation`) on its
rotation, whose three angular rows weigh a radian as :data:`POSE_LENGTH` metres, so that the
effector's work unit carries a force and a moment through its 6-row Jacobian link.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from pmp_schema.errors import InvalidTargetError
from pmp_schema.network.contributions import Contribution, Orientation, PointAttractor
from pmp_schema.network.contributions.goals import as_point
from pmp_schema.network.contributions.orientation import ORTHONORMAL, as_rotation
from pmp_schema.network.rotations import ROTATION

#: Weight of a pose goal's rotation error (m/rad): a radian of it pulls as hard as this many metres.
POSE_LENGTH = 0.1


def parts(effector: str, value: object) -> tuple[np.ndarray, object | None]:
    """(position (m), rotation or None) of one goal: a 3-vector, a ``pin.SE3``, a (position, rotation) pair or a 4x4.

    The position is checked here, the rotation as given: the wrist goal of :func:`goals_of` checks it
    (once per reach).

    Raises:
        InvalidTargetError: anything else, a value that is not finite.

    """
    if type(value) is np.ndarray and value.ndim == 1:  # the common case: a point, checked at once
        return as_point(value, what="target of", of=effector), None
    what = f"target of {effector!r}"
    if isinstance(value, pin.SE3):
        return as_point(value.translation, what=what), value.rotation
    if isinstance(value, tuple | list) and len(value) == 2 and np.ndim(value[1]) == 2:
        return as_point(value[0], what=what), value[1]
    if np.ndim(value) == 2:
        m = _homogeneous(np.asarray(value, dtype=float)[None], what)[0]
        return as_point(m[:3, 3], what=what), m[:3, :3]
    return as_point(value, what=what), None


def goals(effector: str, value: object) -> list[Contribution]:
    """The goals of one effector's target: a point attractor, and a wrist goal for a full pose.

    The wrist goal checks the rotation (once, not twice per reach).
    """
    return goals_of(effector, *parts(effector, value))


def goals_of(effector: str, position: np.ndarray, rotation: object | None) -> list[Contribution]:
    """The goals of one target as :func:`parts` returns it: a point attractor, and a wrist goal for a pose."""
    if rotation is None:
        return [PointAttractor(effector, position)]
    return [PointAttractor(effector, position), pose_orientation(effector, rotation)]


def pose_orientation(effector: str, rotation: object) -> Orientation:
    """A pose's wrist goal: the target rotation (checked), weighted by :data:`POSE_LENGTH`, the settings' tolerance."""
    return Orientation(effector, rotation=rotation, length=POSE_LENGTH, tolerance=None)


def arrays(effector: str, value: object) -> tuple[np.ndarray, np.ndarray | None]:
    """(positions (N, 3), rotations (N, 3, 3) or None) of N goals of one effector.

    Accepts an (N, 3) array of points, an (N, 4, 4) array of homogeneous poses, or a sequence of
    ``pin.SE3``.

    Raises:
        InvalidTargetError: another shape, values that are not real numbers (complex, text) or not
            finite, a rotation that is not one.

    """
    if isinstance(value, Sequence) and value and all(isinstance(v, pin.SE3) for v in value):
        value = np.array([v.homogeneous for v in value])
    try:
        given = np.asarray(value)
        if given.dtype.kind not in "biuf":  # complex parts would be dropped, text parsed as numbers
            raise TypeError(f"of dtype {given.dtype}")
        arr = np.asarray(given, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidTargetError(f"targets of {effector!r} must be an (N, 3) array of points, an (N, 4, 4) array "
                                 f"of poses or a list of pin.SE3, of real numbers, got {value!r}") from exc
    if arr.ndim == 3 and arr.shape[1:] == (4, 4) and arr.shape[0] > 0:
        arr = _homogeneous(arr, f"targets of {effector!r}")
        positions, rotations = np.ascontiguousarray(arr[:, :3, 3]), np.ascontiguousarray(arr[:, :3, :3])
        _rotations(rotations, f"targets of {effector!r}")
        return positions, rotations
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] == 0:
        raise InvalidTargetError(f"targets of {effector!r} must have shape (N, 3) or (N, 4, 4) with N >= 1, "
                                 f"got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        row = int(np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0])
        raise InvalidTargetError(f"targets of {effector!r} must be finite; row {row} is {arr[row]}")
    return arr, None


def _homogeneous(arr: np.ndarray, what: str) -> np.ndarray:
    """(N, 4, 4) finite homogeneous matrices (last row 0 0 0 1), or InvalidTargetError naming the first bad one."""
    if arr.shape[1:] != (4, 4):
        raise InvalidTargetError(f"{what} must be a 4x4 homogeneous matrix, got shape {arr.shape[1:]}")
    bad = ~np.all(np.isfinite(arr.reshape(len(arr), -1)), axis=1)
    bad |= np.any(arr[:, 3] != np.array([0.0, 0.0, 0.0, 1.0]), axis=1)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise InvalidTargetError(f"{what} must be finite homogeneous matrices (last row 0 0 0 1); row {row} is "
                                 f"{arr[row].tolist()}")
    return arr


def _rotations(rotations: np.ndarray, what: str) -> None:
    """Every (3, 3) row a rotation (orthonormal, det +1), or InvalidTargetError naming the first that is not."""
    gap = np.max(np.abs(np.einsum("nji,njk->nik", rotations, rotations) - np.eye(3)), axis=(1, 2))
    bad = (gap > ORTHONORMAL) | (np.linalg.det(rotations) < 0)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        as_rotation(rotations[row], what=f"{what}, row {row}")


def turned_goals(tasks: Sequence[Any], wrist_goals: int,
                 goals: Sequence[Contribution]) -> list[np.ndarray | None] | None:
    """Per task of a turnable plan (``tasks``), the target or wrist goal ``goals`` give it (None: a field's own).

    The plan holds the position tasks in the network's order of effectors, then the wrist tasks in
    the order of the goals and fields. None unless the goals are a point goal per effector and target
    rotations like those the attempt was bound with (the same effectors, weights and tolerances, in
    the same order; ``wrist_goals`` of them): then only the plan's targets and rotations differ.
    """
    points = {g.effector: g.target for g in goals if type(g) is PointAttractor}
    wrists = [g for g in goals if type(g) is not PointAttractor]
    if len(wrists) != wrist_goals or len(points) + len(wrists) != len(goals):
        return None
    out: list[np.ndarray | None] = []
    for t in tasks:
        if not t.angular:
            out.append(points.get(t.effector))
            continue
        if len(out) - len(points) >= len(wrists):  # the fields' wrist tasks keep their goals
            out.append(None)
            continue
        g = wrists[len(out) - len(points)]
        if not (type(g) is Orientation and g.rotation is not None and g.effector == t.effector
                and t.goal_kind == ROTATION and t.weight == g.length and t.tolerance == g.tolerance):
            return None
        out.append(g.rotation)
    return out if all([p is not None for p, t in zip(out, tasks, strict=True) if not t.angular]) else None
