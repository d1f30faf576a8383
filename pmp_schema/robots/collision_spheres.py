"""Spheres fitted to each link's collision geometry (cuRobo's idea): the body's volume for fast fields.

Each geometry object's inside (a grid in the convex hull of its surface points: a mesh's vertices and
points on its faces; points on a box's or cylinder's surface) is split into clusters by k-means; each
surface point goes to its nearest cluster centre, and each centre gets the sphere that holds its surface
points, so the spheres cover every surface point (to round-off). Centres inside the object sit deep in
it: a sphere reaches out of its object by its radius less its centre's depth. More clusters make the spheres
smaller: their number grows until no sphere is wider than :data:`SLACK` times the object's half
width (its second principal half extent), or reaches :data:`MOST`. A sphere or capsule is its
own sphere or chain of spheres. The field uses the spheres; the verdict checks the exact geometry.

A plate (a hand, a foot) gets a second, finer set, its spheres no wider than :data:`SLACK` times
its half thickness (its smallest principal half extent): the obstacles' fields keep those out of
their shapes. Spheres as wide as a plate make it a ball (the iCub's 24 mm thick hand was two
40 mm spheres), whose clearance no turn of the wrist changes; a top is cleared by turning the
plate flat, and the finer spheres give the field the moment that turns it. Self-collision keeps
the coarser set, whose pairs grow with the square of the count.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.cluster.vq import kmeans2
from scipy.spatial import ConvexHull, QhullError, cKDTree

from pmp_schema.network.contributions.volume import Volume
from pmp_schema.robots.collisions import link_name

MOST = 16  # spheres per geometry object at most
SPACING = 0.015  # m: faces are sampled this finely before the spheres are fitted
#: The measured pad is scaled by this (other samples reach < 1.3 mm further than the measured ones).
PAD_SCALE = 1.5
#: And this is added to it (m).
PAD_SLACK = 0.002
SLACK = 1.3  # the widest sphere's radius, in half thicknesses of its object
_CLUSTERED = 3000  # points the clustering sees (all of them are covered)
_INSIDE = 4000  # points of the grid inside an object's hull


def surface_points(shape: object) -> np.ndarray | None:
    """Points on a shape's surface in its own frame (m), or None for a sphere or capsule (fitted exactly)."""
    import coal

    if isinstance(shape, coal.BVHModelBase):
        vertices = np.asarray(shape.vertices(), dtype=float)
        return np.vstack([vertices, face_points(vertices, _faces(shape), SPACING)])
    if isinstance(shape, coal.Box):
        h = np.asarray(shape.halfSide, dtype=float)
        g = np.linspace(-1.0, 1.0, 7)
        grid = np.array(np.meshgrid(g, g, g)).reshape(3, -1).T
        return grid[np.max(np.abs(grid), axis=1) == 1.0] * h
    if isinstance(shape, coal.Cylinder):
        a = np.linspace(0.0, 2 * np.pi, 24, endpoint=False)
        rim = np.stack([shape.radius * np.cos(a), shape.radius * np.sin(a)], axis=1)
        zs = np.linspace(-shape.halfLength, shape.halfLength, 9)
        return np.array([[x, y, z] for z in zs for x, y in rim] + [[0.0, 0.0, z] for z in zs[[0, -1]]])
    if isinstance(shape, coal.ConvexBase):
        return np.asarray(shape.points(), dtype=float)
    if isinstance(shape, (coal.Sphere, coal.Capsule)):
        return None
    shape.computeLocalAABB()
    lo, hi = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def _faces(shape: object) -> np.ndarray:
    tris = [shape.tri_indices(k) for k in range(shape.num_tris)]
    return np.array([[t[0], t[1], t[2]] for t in tris], dtype=np.int64).reshape(-1, 3)


def face_points(vertices: np.ndarray, faces: np.ndarray, spacing: float) -> np.ndarray:
    """Points on the triangles wider than ``spacing`` (m), on a barycentric grid of about that spacing (m).

    The spheres must hold the faces, not only their corners: a long triangle of a coarse mesh
    (the panda's links have 10 cm ones) bulges far out of spheres fitted to its vertices alone.
    """
    if not len(faces):
        return np.zeros((0, 3))
    tri = vertices[faces]
    longest = np.max(np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2), axis=1)
    out = []
    for k in np.flatnonzero(longest > spacing).tolist():
        m = int(np.ceil(longest[k] / spacing))
        i, j = np.meshgrid(np.arange(m + 1), np.arange(m + 1), indexing="ij")
        keep = i + j <= m
        w = np.stack([i[keep], j[keep], m - i[keep] - j[keep]], axis=1) / m
        out.append(w @ tri[k])
    return np.vstack(out) if out else np.zeros((0, 3))


def random_surface(shape: object, rng: np.random.Generator, per_face: int = 8) -> np.ndarray | None:
    """Random points on a shape's surface in its own frame (m): every face of a mesh, a box's faces, a cylinder's.

    None for a sphere or capsule (fitted exactly); a convex or other shape gives its own points.
    """
    import coal

    if isinstance(shape, coal.BVHModelBase):
        vertices, faces = np.asarray(shape.vertices(), dtype=float), _faces(shape)
        w = rng.dirichlet([1.0, 1.0, 1.0], size=(len(faces), per_face))
        return np.vstack([vertices, np.einsum("tkj,tjd->tkd", w, vertices[faces]).reshape(-1, 3)])
    if isinstance(shape, coal.Box):
        h = np.asarray(shape.halfSide, dtype=float)
        p = rng.uniform(-1.0, 1.0, size=(4000, 3))
        axis = rng.integers(0, 3, size=len(p))
        p[np.arange(len(p)), axis] = np.sign(p[np.arange(len(p)), axis])
        return p * h
    if isinstance(shape, coal.Cylinder):
        a = rng.uniform(0.0, 2 * np.pi, 4000)
        z = rng.uniform(-shape.halfLength, shape.halfLength, 4000)
        rim = np.stack([shape.radius * np.cos(a), shape.radius * np.sin(a), z], axis=1)
        r = shape.radius * np.sqrt(rng.uniform(0.0, 1.0, 2000))
        caps = np.stack([r * np.cos(a[:2000]), r * np.sin(a[:2000]),
                         np.where(rng.random(2000) < 0.5, -1.0, 1.0) * shape.halfLength], axis=1)
        return np.vstack([rim, caps])
    return surface_points(shape)


def cover_pad(shape: object, centres: np.ndarray, radii: np.ndarray, *, seed: int = 0) -> float:
    """How far (m) the shape's surface reaches out of its spheres, measured on random points of its surface.

    The exact verdict adds it to the spheres' lower bound of a distance (0 for shapes fitted exactly),
    with the slack of :data:`~pmp_schema.robots.collision_spheres.PAD_SCALE` and
    :data:`~pmp_schema.robots.collision_spheres.PAD_SLACK` for what the samples miss.
    """
    points = random_surface(shape, np.random.default_rng(seed))
    if points is None:
        return 0.0
    outside = -np.inf
    for chunk in np.array_split(points, max(1, len(points) // 4096)):
        outside = max(outside, float(np.max(np.min(np.linalg.norm(chunk[:, None] - centres[None], axis=2)
                                                   - radii[None], axis=1))))
    return PAD_SCALE * max(outside, 0.0) + PAD_SLACK  # sampled, not proven: what the samples missed is covered


def spans(points: np.ndarray) -> np.ndarray:
    """The points' extents (m) along their principal axes, widest first."""
    centred = points - points.mean(axis=0)
    axes = np.linalg.svd(centred[:: max(1, len(points) // _CLUSTERED)], full_matrices=False)[2]
    return np.ptp(centred @ axes.T, axis=0)


def interior(points: np.ndarray) -> np.ndarray:
    """Points of a grid inside the points' convex hull (m); the points themselves when the hull is flat."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    try:
        faces = ConvexHull(points).equations  # outward normals n and offsets b: inside where n.p + b <= 0
    except QhullError:  # a flat or degenerate object: its surface is all there is
        return points
    step = max(float(np.prod(hi - lo)) / _INSIDE, 1e-12) ** (1.0 / 3.0)
    axes = [np.arange(a + 0.5 * step, b, step) if b - a > step else np.array([0.5 * (a + b)])
            for a, b in zip(lo, hi, strict=True)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    inside = grid[np.all(grid @ faces[:, :3].T + faces[:, 3] <= 0.0, axis=1)]
    return inside if len(inside) >= 8 else points


def fit(points: np.ndarray, *, seed: int = 0, across: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Spheres (centres (k, 3), radii (k,), m) that hold every point, as few as :data:`SLACK` allows.

    The centres are k-means clusters of the points' inside (:func:`interior`), each point held by the
    sphere of its nearest centre. Clusters of the surface points themselves, centred on the surface,
    had reached out of the iCub's arms, chest and head and the kinova's links by 30-80 mm (their
    whole radius): 31 of 40 of the kinova's collision-free configurations had a pair of spheres
    closer than the field's 10 mm margin (1 of 40 with centres inside), and 91 % of the targets
    taken from them were reached with SelfCollision (100 %).

    Args:
        points: (n, 3) the points (m).
        seed: the clustering's seed.
        across: the principal extent (1: the width, 2: the thickness) whose half, times
            :data:`SLACK`, no sphere's radius may exceed (unless :data:`MOST` spheres are reached).
    """
    limit = SLACK * max(0.5 * spans(points)[across], 1e-3)
    rng = np.random.default_rng(seed)
    inside = interior(points)
    sample = inside[rng.choice(len(inside), _CLUSTERED, replace=False)] if len(inside) > _CLUSTERED else inside
    best = None
    for k in range(1, min(MOST, len(sample)) + 1):
        seeds = kmeans2(sample, k, seed=rng, minit="++", iter=20)[0] if k > 1 else sample.mean(axis=0)[None]
        label = cKDTree(seeds).query(points)[1]
        kept = np.unique(label)
        centres = seeds[kept]
        radii = np.array([np.linalg.norm(points[label == c] - seeds[c], axis=1).max() for c in kept])
        best = (centres, radii)
        if radii.max() <= limit:
            break
    assert best is not None
    return best


def _exact(shape: object) -> tuple[np.ndarray, np.ndarray]:
    """A sphere, or a capsule as overlapping spheres along its axis (their union is the capsule to < 3 % of r)."""
    import coal

    if isinstance(shape, coal.Sphere):
        return np.zeros((1, 3)), np.array([shape.radius])
    n = max(2, int(np.ceil(2 * shape.halfLength / (0.5 * shape.radius))) + 1)
    zs = np.linspace(-shape.halfLength, shape.halfLength, n)
    return np.stack([np.zeros(n), np.zeros(n), zs], axis=1), np.full(n, shape.radius * 1.03)


#: An object thinner than this fraction of its width is a plate, and gets the finer spheres.
PLATE = 0.5


def object_spheres(obj: pin.GeometryObject, g: int) -> tuple[tuple, tuple]:
    """An object's spheres, coarse and fine (the same but for a plate): centres in its joint's frame, radii, pad."""
    points = surface_points(obj.geometry)
    out = []
    for across in (1, 2):
        if across == 2 and (points is None or spans(points)[2] >= PLATE * spans(points)[1]):
            return out[0], out[0]
        c, r = _exact(obj.geometry) if points is None else fit(points, seed=g, across=across)
        out.append((np.array([obj.placement.act(p) for p in c]), r, cover_pad(obj.geometry, c, r, seed=g)))
    return out[0], out[1]


def _volume(model: pin.Model, geom: pin.GeometryModel, spheres: list[tuple], active: np.ndarray,
            check=None, fine: Volume | None = None) -> Volume:
    """The volume of the objects' spheres (centres, radii, pad per object), the sphere pairs of the active pairs."""
    names = [link_name(model, o) for o in geom.geometryObjects]
    links = tuple(dict.fromkeys(names))
    owner = np.concatenate([np.full(len(r), g, dtype=int) for g, (_, r, _) in enumerate(spheres)])
    joint = np.array([geom.geometryObjects[g].parentJoint for g in owner.tolist()], dtype=int)
    link = np.array([links.index(names[g]) for g in owner.tolist()], dtype=int)
    by_object = [np.flatnonzero(owner == g) for g in range(geom.ngeoms)]
    pairs = [(a, b) for i, j in np.asarray(active, dtype=int).reshape(-1, 2).tolist()
             for a in by_object[i] for b in by_object[j]]
    return Volume(joint, np.vstack([c for c, _, _ in spheres]), np.concatenate([r for _, r, _ in spheres]), link,
                  links, np.array(pairs, dtype=int).reshape(-1, 2), check, owner,
                  np.array([p for _, _, p in spheres]), fine)


def volume(model: pin.Model, geom: pin.GeometryModel, active: np.ndarray, check=None) -> Volume:
    """The spheres of every geometry object in its joint's frame, the sphere pairs of the active pairs, the finer."""
    both = [object_spheres(obj, g) for g, obj in enumerate(geom.geometryObjects)]
    fine = _volume(model, geom, [f for _, f in both], np.zeros((0, 2), dtype=int))
    return _volume(model, geom, [c for c, _ in both], active, check, fine)
