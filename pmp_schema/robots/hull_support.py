"""Separating axes of two collision objects: a lower bound of their distance from their hulls' vertices.

For convex sets A and B and any unit axis n, ``min(n . a) - max(n . b)`` (a in A, b in B) never
exceeds their distance: the gap between the two projections on a line is at most the gap between
the sets. A mesh's distance is at least its hull's, so the vertices of each object's hull, carried
by its joint, bound every pair's distance along any axis, at the cost of one dot product a vertex.

The verdict's sphere bounds (:class:`~pmp_schema.robots.collision_check.SphereBounds`) are loose
where a link's few wide spheres overlap those of a link centimetres away: the xarm's reaches with
SelfCollision asked coal for 24 hull distances a reach (16-58 mm apart, 30 us each), all of them
pairs whose spheres overlapped. On the axis between the pair's two nearest spheres, the projection
of the hulls' vertices was above 0 for 97 % of those 2411 queries (measured on 100 reaches).
"""

from __future__ import annotations

from typing import NamedTuple

import coal
import numpy as np
import pinocchio as pin

from pmp_schema.jit import kernel

#: Sides of the polygon that stands for a cylinder's or a cone's circle: circumscribed (it contains
#: the circle, so the bound stays below the distance), 2 % wider than the circle at 16 sides.
SIDES = 16


class Supports(NamedTuple):
    """Each collision object's support points in its joint's frame.

    Attributes:
        points: (V, 3) every object's points (m), in its parent joint's frame, one run an object.
        starts: (G + 1,) the first point of each object (and the end): an object without points
            (a shape with no polytope around it here) has an empty run and no bound.
        pads: (G,) how far (m) each object reaches beyond its points' hull (a sphere's or a
            capsule's radius; 0 for a polytope).

    """

    points: np.ndarray
    starts: np.ndarray
    pads: np.ndarray


def _circle(radius: float, z: float) -> np.ndarray:
    """The circumscribed polygon of a circle of the radius (m) at height z, in the circle's plane."""
    angle = np.linspace(0.0, 2.0 * np.pi, SIDES, endpoint=False)
    wide = radius / np.cos(np.pi / SIDES)
    return np.stack([wide * np.cos(angle), wide * np.sin(angle), np.full(SIDES, z)], axis=1)


def shape_points(shape: object) -> tuple[np.ndarray, float]:
    """A coal shape's points in its own frame and the pad beyond their hull (m); no points when unknown.

    Convex hulls and meshes give their vertices, a box its corners, a cylinder and a cone the
    circumscribed polygons of their circles, a sphere and a capsule their centre or axis' ends and
    their radius as the pad.
    """
    if isinstance(shape, coal.ConvexBase):
        return np.asarray(shape.points(), dtype=float).reshape(-1, 3), 0.0
    if isinstance(shape, coal.BVHModelBase):
        return np.asarray(shape.vertices(), dtype=float).reshape(-1, 3), 0.0
    if isinstance(shape, coal.Box):
        h = np.asarray(shape.halfSide, dtype=float)
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
        return corners * h, 0.0
    if isinstance(shape, coal.Sphere):
        return np.zeros((1, 3)), float(shape.radius)
    if isinstance(shape, coal.Capsule):
        return np.array([[0.0, 0.0, -shape.halfLength], [0.0, 0.0, shape.halfLength]]), float(shape.radius)
    if isinstance(shape, coal.Cylinder):
        return np.vstack([_circle(shape.radius, -shape.halfLength), _circle(shape.radius, shape.halfLength)]), 0.0
    if isinstance(shape, coal.Cone):
        return np.vstack([_circle(shape.radius, -shape.halfLength), [[0.0, 0.0, shape.halfLength]]]), 0.0
    return np.zeros((0, 3)), 0.0


def supports(hulls: list[object], placements: list[pin.SE3]) -> Supports:
    """The objects' support points carried into their joints' frames by the objects' placements in them."""
    runs = [shape_points(h) for h in hulls]
    points = [p @ m.rotation.T + m.translation for (p, _), m in zip(runs, placements, strict=True)]
    starts = np.concatenate([[0], np.cumsum([len(p) for p in points])]).astype(np.int64)
    stacked = np.vstack(points) if points else np.zeros((0, 3))
    return Supports(np.ascontiguousarray(stacked), starts, np.array([pad for _, pad in runs], dtype=float))


@kernel(inline=True)
def _extent(jr: np.ndarray, jt: np.ndarray, points: np.ndarray, starts: np.ndarray, g: int, j: int,
            n0: float, n1: float, n2: float, sign: float) -> float:  # pragma: no cover
    """The largest of ``sign * n . p`` (m) over object g's points p, carried by joint j as placed."""
    l0 = sign * (jr[j, 0, 0] * n0 + jr[j, 1, 0] * n1 + jr[j, 2, 0] * n2)  # the axis in the joint's frame
    l1 = sign * (jr[j, 0, 1] * n0 + jr[j, 1, 1] * n1 + jr[j, 2, 1] * n2)
    l2 = sign * (jr[j, 0, 2] * n0 + jr[j, 1, 2] * n1 + jr[j, 2, 2] * n2)
    most = -np.inf
    for v in range(starts[g], starts[g + 1]):
        most = max(most, l0 * points[v, 0] + l1 * points[v, 1] + l2 * points[v, 2])
    return most + sign * (jt[j, 0] * n0 + jt[j, 1] * n1 + jt[j, 2] * n2)


@kernel(inline=True)
def separation(jr: np.ndarray, jt: np.ndarray, points: np.ndarray, starts: np.ndarray, pads: np.ndarray,
               a: int, ja: int, b: int, jb: int, n0: float, n1: float, n2: float) -> float:  # pragma: no cover
    """A lower bound (m) of objects a's and b's distance: their gap along the unit axis n (from b towards a).

    ``jr``, ``jt`` are the joints' placements (rotations, origins in the root frame), ``ja``, ``jb``
    the joints that carry the objects. -inf for an object without points.
    """
    if starts[a] == starts[a + 1] or starts[b] == starts[b + 1]:
        return -np.inf
    low_a = -_extent(jr, jt, points, starts, a, ja, n0, n1, n2, -1.0)
    high_b = _extent(jr, jt, points, starts, b, jb, n0, n1, n2, 1.0)
    return low_a - high_b - pads[a] - pads[b]
