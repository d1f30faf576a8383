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


def movement_distance(collider: Collider, qs: np.ndarray, obstacles: Sequence[Obstacle] = (), *,
                      self_collision: bool = True) -> float:
    """The smallest signed distance (m) of the geometry to itself and to the obstacles over the configurations.

    Every (sample, pair) gets a lower bound from the bounding spheres; in the order of those bounds
    until the next exceeds the smallest distance found, a tighter bound from the convex hulls (fast
    GJK), and the exact distance only where that bound is below the smallest found: the result is
    the exact minimum at the cost of the few nearest pairs.

    What is in contact at the first configuration (the movement's start, the caller's) is left out:
    no movement can undo it at its first sample, and the fields push it apart (MoveIt instead refuses
    to plan from a start in collision).
    """
    qs = np.asarray(qs, dtype=float)
    touching = set(collider.colliding(qs[0]).tolist()) if self_collision else set()
    shapes = []
    for o in obstacles:
        shape, placement = obstacle_shape(o)
        objects = _guarded_objects(collider, o)
        collider.place(qs[0])
        inside = [g for g in objects.tolist() if collider.object_distance(g, shape, placement) < 0]
        shapes.append(((shape, placement), np.setdiff1d(objects, inside)))
    entries = []  # (bound, sample, obstacle or -1, pair or object)
    for n, q in enumerate(qs):
        if self_collision and len(collider.pairs):
            bound = collider.bounds(q)
            entries += [(b, n, -1, k) for k, b in enumerate(bound.tolist()) if k not in touching]
        centres = collider.place(q)
        for o, ((shape, placement), objects) in enumerate(shapes):
            bound = _bounding(shape, placement, centres[objects], collider.radii[objects])
            entries += [(b, n, o, int(g)) for b, g in zip(bound.tolist(), objects.tolist(), strict=True)]
    best, placed = np.inf, -1
    for bound, n, o, k in sorted(entries):
        if bound >= best:
            break
        if n != placed:
            collider.place(qs[n])
            placed = n
        if o < 0 and collider.hull_distance(k) >= best:
            continue
        d = collider.pair_distance(k) if o < 0 else collider.object_distance(k, *shapes[o][0])
        best = min(best, d)
    return float(best)


def _bounding(shape: object, placement: pin.SE3, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Lower bounds of the objects' distances to the shape, from their bounding spheres and the shape's."""
    shape.computeLocalAABB()
    middle = placement.act(np.asarray(shape.aabb_center, dtype=float))
    return np.linalg.norm(centres - middle, axis=1) - radii - float(shape.aabb_radius)


def deepest_contact(collider: Collider, q: np.ndarray, obstacles: dict[str, Obstacle], *,
                    self_collision: bool = True) -> tuple[float, str]:
    """The deepest contact at q: its signed distance (m) and what touches what ("r_forearm into the table")."""
    best, what = np.inf, ""
    if self_collision:
        contacts = collider.contacts(q)
        if contacts:
            best, what = -contacts[0].depth, f"{contacts[0].links[0]} into {contacts[0].links[1]}"
    centres = collider.place(q)
    for name, obstacle in obstacles.items():
        shape, placement = obstacle_shape(obstacle)
        objects = _guarded_objects(collider, obstacle)
        bound = _bounding(shape, placement, centres[objects], collider.radii[objects])
        for g in objects[bound < min(best, 0.0)].tolist():
            d = collider.object_distance(g, shape, placement)
            if d < best:
                best, what = d, f"{collider.names[g]} into {name}"
    return float(best), what
