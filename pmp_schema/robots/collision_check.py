"""The exact verdict on a movement: the body's geometry against itself and the obstacles' shapes, per sample.

The fields keep fitted spheres apart (fast, conservative); this checks what they protect, the
URDF's collision geometry, with coal. A movement is collision free when every sample's signed
distance is >= 0: a contact that just touches is not a collision.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from pmp_schema.network.contributions import Obstacle
from pmp_schema.robots.collisions import Collider


def obstacle_shape(obstacle: Obstacle) -> tuple[object, pin.SE3]:
    """The coal shape of an obstacle field's sphere, capsule or box, and its placement (m)."""
    import coal

    if obstacle.kind == "box":
        return coal.Box(*(2.0 * obstacle.half_extents)), pin.SE3(np.eye(3), obstacle.centre)
    if obstacle.kind == "sphere":
        return coal.Sphere(obstacle.radius), pin.SE3(np.eye(3), obstacle.centre)
    axis = obstacle.end - obstacle.centre
    length = float(np.linalg.norm(axis))
    z = axis / length
    x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    rotation = np.column_stack([x, np.cross(z, x), z])
    return coal.Capsule(obstacle.radius, length), pin.SE3(rotation, 0.5 * (obstacle.centre + obstacle.end))


def _guarded_objects(collider: Collider, obstacle: Obstacle) -> np.ndarray:
    """The geometry objects an obstacle guards, those on the fixed root left out (no motion moves them)."""
    moving = [o.parentJoint > 0 for o in collider.geom.geometryObjects]
    named = [obstacle.links == "all" or n in obstacle.links for n in collider.names]
    return np.flatnonzero(np.logical_and(moving, named))


def movement_distances(collider: Collider, qs: np.ndarray, obstacles: Sequence[Obstacle] = (), *,
                       self_collision: bool = True) -> np.ndarray:
    """Per configuration, the smallest signed distance (m) of the geometry to itself and to the obstacles."""
    shapes = [(obstacle_shape(o), _guarded_objects(collider, o)) for o in obstacles]
    out = np.full(len(qs), np.inf)
    for n, q in enumerate(np.asarray(qs, dtype=float)):
        best = collider.min_distance(q) if self_collision else np.inf
        centres = collider.place(q)
        for (shape, placement), objects in shapes:
            bound = _bounding(shape, placement, centres[objects], collider.radii[objects])
            for k in np.argsort(bound).tolist():
                if bound[k] >= best:
                    break
                best = min(best, collider.object_distance(int(objects[k]), shape, placement))
        out[n] = best
    return out


def _bounding(shape: object, placement: pin.SE3, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Lower bounds of the objects' distances to the shape, from their bounding spheres and the shape's."""
    shape.computeLocalAABB()
    middle = placement.act(np.asarray(shape.aabb_center, dtype=float))
    return np.linalg.norm(centres - middle, axis=1) - radii - float(shape.aabb_radius)
