"""Exact self-collision checks of a body's collision geometry: coal, through Pinocchio's GeometryModel.

A :class:`Collider` holds the pairs of geometry objects that are checked and, per object, the
sphere that bounds it (centre and radius from coal's local bounding box). Two objects whose
bounding spheres are apart cannot touch, so a check computes coal's collision or distance only for
the pairs whose spheres overlap (or come within the distance asked for): the answer is coal's, exact
on the URDF's geometry, at the cost of the few pairs that are close.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class Contact:
    """Two links of the body in collision.

    Attributes:
        links: the two links' names.
        depth: penetration depth (m, >= 0) as coal reports it for the pair's deepest contact.
        point: a contact point (m, root frame).

    """

    links: tuple[str, str]
    depth: float
    point: np.ndarray


@dataclass(frozen=True)
class Clearance:
    """The distance between two links' geometry.

    Attributes:
        links: the two links' names.
        distance: signed distance (m): the gap, or minus the penetration depth of a pair in collision.
        points: the witness points on each (2 x 3, m, root frame).

    """

    links: tuple[str, str]
    distance: float
    points: np.ndarray


def link_name(model: pin.Model, obj: pin.GeometryObject) -> str:
    """The link (body frame) that carries a geometry object."""
    return str(model.frames[obj.parentFrame].name) if obj.parentFrame < model.nframes else str(obj.name)


def bounding_spheres(geom: pin.GeometryModel) -> tuple[np.ndarray, np.ndarray]:
    """Per geometry object, the centre (in its own frame, m) and radius (m) of a sphere bounding it."""
    centres, radii = np.zeros((geom.ngeoms, 3)), np.zeros(geom.ngeoms)
    for i, obj in enumerate(geom.geometryObjects):
        shape = obj.geometry
        shape.computeLocalAABB()
        centres[i] = np.asarray(shape.aabb_center, dtype=float)
        radii[i] = float(shape.aabb_radius)
    return centres, radii


class Collider:
    """Collision and distance queries on chosen pairs of a body's geometry objects.

    Args:
        model: the body's Pinocchio model.
        geom: its collision geometry (not modified: the collider works on a copy).
        pairs: (P, 2) indices of the geometry objects checked against each other.

    """

    def __init__(self, model: pin.Model, geom: pin.GeometryModel, pairs: np.ndarray) -> None:
        self.model = model
        self.geom = pin.GeometryModel(geom)
        self.geom.removeAllCollisionPairs()
        self.pairs = np.asarray(pairs, dtype=int).reshape(-1, 2)
        for i, j in self.pairs.tolist():
            self.geom.addCollisionPair(pin.CollisionPair(i, j))
        self.gdata = pin.GeometryData(self.geom)
        for request in self.gdata.collisionRequests:
            request.enable_contact = True
        self.data = model.createData()
        self.names = [link_name(model, o) for o in self.geom.geometryObjects]
        self.local_centres, self.radii = bounding_spheres(self.geom)
        self.hulls = [_hull(o.geometry) for o in self.geom.geometryObjects]

    def links(self, k: int) -> tuple[str, str]:
        """The link names of pair k."""
        i, j = self.pairs[k]
        return self.names[i], self.names[j]

    def place(self, q: np.ndarray) -> np.ndarray:
        """Places the geometry at q; returns the centres of the objects' bounding spheres (m, root frame)."""
        self.pose(q)
        placed = self.gdata.oMg
        return np.array([placed[i].act(c) for i, c in enumerate(self.local_centres)])

    def pose(self, q: np.ndarray) -> None:
        """Places the geometry at q for the pair and object queries (without the bounding spheres' centres)."""
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata)

    def bounds(self, q: np.ndarray) -> np.ndarray:
        """Places the geometry at q; returns a lower bound of every pair's distance (m) from the bounding spheres."""
        return self._place(q)

    def pair_distance(self, k: int) -> float:
        """Signed distance (m) of pair k, as last placed."""
        return self._clearance(k).distance

    def pair_depth(self, k: int) -> float:
        """Minus pair k's penetration depth (m) when it is in collision, as last placed, else 0.

        A lower bound of its signed distance from the collision query alone: for a verdict that only
        asks whether a pair collides, the mesh distance of a pair apart (a second, slower query of
        meshes whose hulls overlap) adds nothing.
        """
        if not pin.computeCollision(self.geom, self.gdata, k):
            return 0.0
        found = self.gdata.collisionResults[k].getContacts()  # coal's penetration depths are signed (<= 0)
        return min([0.0, *(float(c.penetration_depth) for c in found)])

    def hull_distance(self, k: int) -> float:
        """Signed distance (m) of pair k's convex hulls, as last placed: never more than the pair's own."""
        i, j = self.pairs[k].tolist()
        return signed_distance(self.hulls[i], self.gdata.oMg[i], self.hulls[j], self.gdata.oMg[j])

    def _place(self, q: np.ndarray) -> np.ndarray:
        centres = self.place(q)
        if not len(self.pairs):
            return np.zeros(0)
        a, b = self.pairs[:, 0], self.pairs[:, 1]
        return np.linalg.norm(centres[a] - centres[b], axis=1) - self.radii[a] - self.radii[b]

    def colliding(self, q: np.ndarray) -> np.ndarray:
        """Indices of the pairs in collision at q."""
        bound = self._place(q)
        hits = [k for k in np.flatnonzero(bound <= 0.0).tolist() if pin.computeCollision(self.geom, self.gdata, k)]
        return np.array(hits, dtype=int)

    def contacts(self, q: np.ndarray) -> list[Contact]:
        """The pairs in collision at q, deepest first."""
        out = []
        for k in self.colliding(q).tolist():
            found = self.gdata.collisionResults[k].getContacts()
            deepest = min(found, key=lambda c: c.penetration_depth) if found else None
            depth = max(0.0, -float(deepest.penetration_depth)) if deepest is not None else 0.0
            point = np.array(deepest.pos, dtype=float) if deepest is not None else np.full(3, np.nan)
            out.append(Contact(self.links(k), depth, point))
        return sorted(out, key=lambda c: -c.depth)

    def clearances(self, q: np.ndarray, *, within: float = np.inf) -> list[Clearance]:
        """Exact distances of the pairs whose bounding spheres come within ``within`` (m), nearest first."""
        bound = self._place(q)
        out = [self._clearance(k) for k in np.flatnonzero(bound <= within).tolist()]
        return sorted(out, key=lambda c: c.distance)

    def min_distance(self, q: np.ndarray) -> float:
        """The smallest signed distance over the pairs at q (m); inf without pairs.

        Pairs are measured in the order of their bounding spheres' gaps, until that gap exceeds the
        smallest distance found: the result is the exact minimum over every pair.
        """
        bound = self._place(q)
        best = np.inf
        for k in np.argsort(bound).tolist():
            if bound[k] >= best:
                break
            best = min(best, self._clearance(k).distance)
        return float(best)

    def _clearance(self, k: int) -> Clearance:
        depth = self.pair_depth(k)
        if self.gdata.collisionResults[k].isCollision():  # coal's distance of meshes in collision is 0
            found = self.gdata.collisionResults[k].getContacts()
            point = np.array(found[0].pos, dtype=float) if found else np.full(3, np.nan)
            return Clearance(self.links(k), depth, np.array([point, point]))
        result = pin.computeDistance(self.geom, self.gdata, k)
        points = np.array([result.getNearestPoint1(), result.getNearestPoint2()], dtype=float)
        return Clearance(self.links(k), float(result.min_distance), points)

    def object_distance(self, g: int, shape: object, placement: pin.SE3) -> float:
        """Signed distance (m) of geometry object g, as last placed, to a coal shape at ``placement``."""
        m = self.gdata.oMg[g]
        return signed_distance(self.geom.geometryObjects[g].geometry, m, shape, placement)


def _hull(shape: object) -> object:
    """A mesh's convex hull (GJK on it is fast, and its distance bounds the mesh's from below); else the shape.

    The hull itself (qhull), not the mesh's triangles taken as a convex shape (``buildConvexRepresentation``):
    GJK's support search climbs a convex shape's vertex neighbours, which on a concave mesh stops short of
    its extreme points, and the iCub's root link and chest "hulls" had measured 59 mm where their meshes
    were 2.5 mm into each other.
    """
    if isinstance(shape, coal.BVHModelBase):
        hull = shape.clone()
        try:
            hull.buildConvexHull(False, "Qt")
        except RuntimeError:  # coal keeps at most 255 neighbours a hull vertex ("Too many neighbors"):
            return shape  # the mesh itself, its own bound (measured exactly, without the fast first pass)
        return hull.convex
    return shape


def signed_distance(a: object, pa: pin.SE3, b: object, pb: pin.SE3) -> float:
    """Signed distance (m) of two coal shapes: the gap, or minus the deepest contact's penetration."""
    ta, tb = coal.Transform3s(pa.rotation, pa.translation), coal.Transform3s(pb.rotation, pb.translation)
    gap = float(coal.distance(a, ta, b, tb, coal.DistanceRequest(), coal.DistanceResult()))
    if gap > 0.0:  # apart (the common case where the spheres could not tell): no collision query
        return gap
    request, result = coal.CollisionRequest(), coal.CollisionResult()
    request.enable_contact = True
    if coal.collide(a, ta, b, tb, request, result):
        return min([float(c.penetration_depth) for c in result.getContacts()], default=0.0)
    return gap
