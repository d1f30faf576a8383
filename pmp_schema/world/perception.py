"""What the robot sees of an object: its catalog description turned into a :class:`Percept` at its pose."""

from __future__ import annotations

import math

import numpy as np

from pmp_schema.concepts.percept import Percept, size_from_extents
from pmp_schema.world.catalog import ObjectSpec


def line_of_sight_angle(spec: ObjectSpec, rotation: np.ndarray, position: np.ndarray,
                        viewpoint: np.ndarray) -> float:
    """Angle between the object's largest extent and the line of sight from ``viewpoint`` (rad, [0, pi/2]).

    An object without a single largest extent (a ball, a cube, a square plate) has no orientation to
    see; its angle is 0 wherever it lies, so that moving it does not change its percept's size.

    Args:
        spec: the object's description (its extents along its own axes).
        rotation: (3, 3) rotation of the object's frame in the root frame.
        position: (3,) object centre (m).
        viewpoint: (3,) the observer's eye (m).

    """
    ext = np.asarray(spec.extents)
    order = np.argsort(ext)[::-1]
    if math.isclose(ext[order[0]], ext[order[1]], rel_tol=1e-9):
        return 0.0
    axis = rotation[:, order[0]]
    sight = position - viewpoint
    norm = np.linalg.norm(sight)
    if norm == 0.0:
        return 0.0
    cos = abs(float(axis @ sight)) / norm
    return float(math.acos(min(1.0, cos)))


def percept_of(spec: ObjectSpec, rotation: np.ndarray, position: np.ndarray, *,
               viewpoint: np.ndarray) -> Percept:
    """Perceive one object: colour, shape, size seen from ``viewpoint``, position, extents and heading.

    Args:
        spec: the object's description.
        rotation: (3, 3) rotation of the object's frame in the root frame.
        position: (3,) perceived centre (m, root frame).
        viewpoint: (3,) the observer's eye (m, root frame).

    """
    angle = line_of_sight_angle(spec, rotation, np.asarray(position), viewpoint)
    return Percept(
        color=spec.color,
        shape=spec.shape,
        size=size_from_extents(spec.extents, orientation=angle),
        position=tuple(float(v) for v in position),
        name=spec.name,
        extents=spec.extents,
        yaw=math.atan2(float(rotation[1, 0]), float(rotation[0, 0])),
    )
