"""The exact verdict on a movement: the body's geometry against itself and the obstacles' shapes, per sample.

The fields keep fitted spheres apart (fast, conservative); this checks what they protect, the
URDF's collision geometry, with coal. A movement is collision free when every sample's signed
distance is >= 0: a contact that just touches is not a collision.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from pmp_schema.jit import DirectCall, kernel
from pmp_schema.network.contributions import Obstacle
from pmp_schema.network.contributions.volume import Volume
from pmp_schema.network.engine.volume_kernels import centres_into, centres_over
from pmp_schema.network.kinematics import program_for
from pmp_schema.robots.collisions import Collider
from pmp_schema.robots.hull_support import separation, supports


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


@kernel
def pair_bounds_into(c: np.ndarray, pairs: np.ndarray, reach: np.ndarray, starts: np.ndarray, ids: np.ndarray,
                     out: np.ndarray, nearest: np.ndarray) -> None:  # pragma: no cover
    """Per configuration n and pair k of the collider, the least gap of its sphere pairs into ``out[n, ids[k]]`` (m).

    ``c`` (N, S, 3) the spheres' centres, ``pairs`` (P, 2) the sphere pairs sorted by the collider's
    pair, ``starts`` the first of each, ``reach`` (P,) the radii and pads each pair's distance loses;
    ``nearest[n, k]`` the sphere pair with that gap (-1: none).
    """
    for n in range(c.shape[0]):
        for k in range(starts.shape[0]):
            end = starts[k + 1] if k + 1 < starts.shape[0] else pairs.shape[0]
            best, which = np.inf, -1
            for p in range(starts[k], end):
                a, b = pairs[p, 0], pairs[p, 1]
                d0, d1, d2 = c[n, a, 0] - c[n, b, 0], c[n, a, 1] - c[n, b, 1], c[n, a, 2] - c[n, b, 2]
                bound = d0 * d0 + d1 * d1 + d2 * d2
                limit = best + reach[p]
                if limit <= 0.0 or bound >= limit * limit:  # no nearer than the best so far: no root taken
                    continue
                gap = np.sqrt(bound) - reach[p]
                if gap < best:
                    best, which = gap, p
            out[n, ids[k]] = best
            nearest[n, k] = which


@kernel
def movement_bounds(kin: tuple, joint: np.ndarray, centre: np.ndarray, places: np.ndarray, qs: np.ndarray,
                    pairs: np.ndarray, reach: np.ndarray, starts: np.ndarray, ids: np.ndarray, n_pairs: int,
                    objects: np.ndarray, supports: tuple, within: float) -> tuple:  # pragma: no cover
    """(N, n_pairs) the bounds of :func:`pair_bounds_into` at the configurations ``qs`` (N, nq), and their least (m).

    A bound below ``within`` (m) is raised to the pair's objects' separation along the axis of its
    nearest spheres (:func:`~pmp_schema.robots.hull_support.separation`) where that is higher:
    ``objects`` (n_pairs, 4) each pair's two objects and the joints that carry them;
    ``supports`` their :class:`~pmp_schema.robots.hull_support.Supports`. The spheres placed and
    bounded in one call: a movement's verdict enters compiled code once.
    """
    n_j, points, point_starts, pads = kin[0].shape[0], supports[0], supports[1], supports[2]
    jr, jt, c = np.zeros((n_j, 3, 3)), np.zeros((n_j, 3)), np.empty((1, joint.shape[0], 3))
    out, nearest = np.full((qs.shape[0], n_pairs), np.inf), np.full((1, starts.shape[0]), -1, dtype=np.int64)
    lowest = np.inf
    for n in range(qs.shape[0]):
        centres_into(kin, joint, centre, places, qs[n], jr, jt, c[0])
        pair_bounds_into(c, pairs, reach, starts, ids, out[n:n + 1], nearest)
        for k in range(starts.shape[0]):
            i, p = ids[k], nearest[0, k]
            if out[n, i] < within and p >= 0:
                a, b = pairs[p, 0], pairs[p, 1]
                v0, v1, v2 = c[0, a, 0] - c[0, b, 0], c[0, a, 1] - c[0, b, 1], c[0, a, 2] - c[0, b, 2]
                d = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
                if d > 1e-9:
                    out[n, i] = max(out[n, i], separation(jr, jt, points, point_starts, pads, objects[i, 0],
                                                          objects[i, 2], objects[i, 1], objects[i, 3],
                                                          v0 / d, v1 / d, v2 / d))
            lowest = min(lowest, out[n, i])
    return out, lowest


class SphereBounds:
    """Lower bounds of the geometry's distances at many configurations, from the fitted spheres (compiled).

    The spheres hold every object's surface to within its ``pad`` (measured when they were fitted),
    so the gap between two objects' spheres, less their pads, never exceeds the objects' distance.
    A movement's bounds below what its check measures are raised to the objects' hulls' separation
    along their nearest spheres' axis (:mod:`~pmp_schema.robots.hull_support`), also a lower bound.

    Args:
        model: the body's Pinocchio model (its compiled kinematics place the spheres).
        volume: its :class:`~pmp_schema.network.contributions.volume.Volume` (with ``owner`` and ``pad``).
        collider: the exact collider whose pairs the bounds are of.

    """

    def __init__(self, model: pin.Model, volume: Volume, collider: Collider) -> None:
        program = program_for(model)
        self.kin, self.volume = program.arrays, volume
        self.joint, self.centre = volume.joint.astype(np.int64), np.ascontiguousarray(volume.centre, dtype=float)
        places: set[int] = set()
        for j in np.unique(self.joint).tolist():
            while j > 0 and j not in places:
                places.add(j)
                j = int(program.parents[j])
        self.places = np.array(sorted(places), dtype=np.int64)
        index = {(int(i), int(j)): k for k, (i, j) in enumerate(collider.pairs.tolist())}
        owners = volume.owner[volume.pairs]
        ks = np.array([index[(int(a), int(b))] for a, b in owners.tolist()], dtype=int)
        order = np.argsort(ks, kind="stable")
        self.pairs, ks = volume.pairs[order], ks[order]
        self.pair_starts = np.flatnonzero(np.r_[True, ks[1:] != ks[:-1]]) if len(ks) else np.zeros(0, dtype=int)
        self.pair_ids, self.n_pairs = ks[self.pair_starts], len(collider.pairs)
        self.pad = volume.pad
        a, b = self.pairs[:, 0], self.pairs[:, 1]  # per sphere pair: its radii and its objects' pads (m)
        self.reach = volume.radius[a] + volume.radius[b] + self.pad[volume.owner[a]] + self.pad[volume.owner[b]]
        self._args = (self.kin, self.joint, self.centre, self.places)
        objects = collider.pairs.astype(np.int64)
        carriers = np.array([o.parentJoint for o in collider.geom.geometryObjects], dtype=np.int64)
        hulls = supports(collider.hulls, [o.placement for o in collider.geom.geometryObjects])
        self._pair_args = (self.pairs.astype(np.int64), self.reach, self.pair_starts.astype(np.int64),
                           self.pair_ids.astype(np.int64), int(self.n_pairs),
                           np.ascontiguousarray(np.hstack([objects, carriers[objects]])), tuple(hulls))
        self._movement = DirectCall(movement_bounds)  # the same kinds on every call: its arrays, contiguous qs

    def centres(self, qs: np.ndarray) -> np.ndarray:
        """(N, S, 3) sphere centres (m) at the configurations."""
        return centres_over(self.kin, self.joint, self.centre, self.places, np.ascontiguousarray(qs, dtype=float))

    def self_bounds(self, c: np.ndarray) -> np.ndarray:
        """(N, pairs) lower bounds (m) of the collider's pairs' distances at each configuration."""
        out = np.full((len(c), self.n_pairs), np.inf)
        if len(self.pairs):
            nearest = np.empty((len(c), len(self.pair_starts)), dtype=np.int64)
            pair_bounds_into(c, self.pairs, self.reach, self.pair_starts, self.pair_ids, out, nearest)
        return out

    def movement(self, qs: np.ndarray, *, within: float = -np.inf) -> tuple[np.ndarray, float]:
        """(N, pairs) lower bounds (m) of the collider's pairs' distances at configurations (N, nq), and their least.

        Those of :meth:`self_bounds`, each below ``within`` (m) raised to its objects' separation
        along the axis of their nearest spheres where that is higher.
        """
        if not len(self.pairs):
            return np.full((len(qs), self.n_pairs), np.inf), np.inf
        return self._movement(*self._args, np.ascontiguousarray(qs, dtype=float), *self._pair_args, float(within))

    def object_bounds(self, c: np.ndarray, obstacle: Obstacle, objects: np.ndarray) -> np.ndarray:
        """(N, objects) lower bounds (m) of the objects' distances to the obstacle's shape (not its margin)."""
        v = self.volume
        spheres = np.flatnonzero(np.isin(v.owner, objects))
        d, _ = obstacle.clearances(c[:, spheres].reshape(-1, 3), np.tile(v.radius[spheres], len(c)))
        d = d.reshape(len(c), -1) + obstacle.margin - self.pad[v.owner[spheres]]
        out = np.full((len(c), len(objects)), np.inf)
        column = np.searchsorted(objects, v.owner[spheres])
        for k in range(len(objects)):
            mine = column == k
            if mine.any():
                out[:, k] = d[:, mine].min(axis=1)
        return out


def movement_distance(collider: Collider, qs: np.ndarray, obstacles: Sequence[Obstacle] = (), *,
                      self_collision: bool = True, bounds: SphereBounds, within: float = 0.0) -> float:
    """The smallest signed distance (m) of the geometry to itself and to the obstacles over the configurations.

    Exact (coal) when below ``within`` (m), else a lower bound of it that is >= ``within``: every
    (sample, pair) gets a lower bound from the fitted spheres, raised below ``within`` to the
    objects' hulls' separation along their nearest spheres' axis (one compiled pass over the
    samples); only those still below ``within`` are measured, in the order of their bounds until the
    next exceeds the smallest distance found, through the convex hulls (fast GJK) first and the
    exact geometry where the hulls' distance is below ``within`` and the smallest found. With
    ``within`` <= 0 (the verdict's) a pair's geometry is asked only whether it collides (its depth if
    so, else the lower bound 0): the iCub's adjacent links' hulls overlap where their meshes do not,
    and the distance of two meshes that do not collide, a second query, had cost half its verdict.
    ``collision_free`` (>= 0) is exact.

    What is in contact at the first configuration (the movement's start, the caller's) is left out:
    no movement can undo it at its first sample, and the fields push it apart (MoveIt instead refuses
    to plan from a start in collision).
    """
    qs = np.asarray(qs, dtype=float)
    entries, lowest, shapes = [], np.inf, []  # entries: (bound, sample, obstacle or -1, pair or object)
    if self_collision and len(collider.pairs):
        b, least = bounds.movement(qs, within=within)
        if least > max(within, 0.0) and not obstacles:  # nothing touches at the start, nothing to measure
            return float(least)
        close = np.flatnonzero(b[0] <= 0.0)
        if len(close):  # what touches at the start stays out
            collider.pose(qs[0])
            b[:, [k for k in close.tolist() if pin.computeCollision(collider.geom, collider.gdata, k)]] = np.inf
        lowest = min(lowest, _unmeasured(b, within))
        entries += [(float(b[n, k]), int(n), -1, int(k)) for n, k in np.argwhere(b < within).tolist()]
    c = bounds.centres(qs) if obstacles else None
    for o, obstacle in enumerate(obstacles):
        shape, placement = obstacle_shape(obstacle)
        objects = _guarded_objects(collider, obstacle)
        b = bounds.object_bounds(c, obstacle, objects)
        close = np.flatnonzero(b[0] < 0.0)
        if len(close):  # inside at the start: left out
            collider.pose(qs[0])
            inside = [k for k in close.tolist() if collider.object_distance(int(objects[k]), shape, placement) < 0]
            b[:, inside] = np.inf
        lowest = min(lowest, _unmeasured(b, within))
        entries += [(float(b[n, k]), int(n), o, int(objects[k])) for n, k in np.argwhere(b < within).tolist()]
        shapes.append((shape, placement))
    best, placed = np.inf, -1
    for bound, n, o, k in sorted(entries):
        if bound >= best:
            break
        if n != placed:
            collider.pose(qs[n])
            placed = n
        if o < 0:
            hull = collider.hull_distance(k)
            if hull >= within:  # the hulls' distance bounds the meshes' from below: no exact value needed
                lowest = min(lowest, hull)
                continue
            if hull >= best:
                continue
        if o < 0:  # only whether it collides, below 0 (the verdict's): the collision query alone
            d = collider.pair_depth(k) if within <= 0.0 else collider.pair_distance(k)
        else:
            d = collider.object_distance(k, *shapes[o])
        best = min(best, d)
    return float(best) if best < within else float(min(best, lowest))


def _unmeasured(bounds: np.ndarray, within: float) -> float:
    """The lowest of the bounds that coal will not measure (those >= within, m): what the result may not exceed."""
    far = bounds[bounds >= within]
    return float(far.min()) if far.size else np.inf


def _bounding(shape: object, placement: pin.SE3, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Lower bounds of the objects' distances to the shape, from their bounding spheres and the shape's."""
    shape.computeLocalAABB()
    middle = placement.act(np.asarray(shape.aabb_center, dtype=float))
    return np.linalg.norm(centres - middle, axis=1) - radii - float(shape.aabb_radius)


def deepest_contact(collider: Collider, q: np.ndarray, obstacles: dict[str, Obstacle], *,
                    self_collision: bool = True, besides: frozenset = frozenset()) -> tuple[float, str]:
    """The deepest contact at q: its signed distance (m) and what touches what ("r_forearm into the table").

    ``besides``: link pairs (name tuples, as a contact's ``links``) whose contact is left out, those
    in contact at a movement's start (as the verdict leaves them out).
    """
    best, what = np.inf, ""
    if self_collision:
        contacts = [c for c in collider.contacts(q) if c.links not in besides]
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
