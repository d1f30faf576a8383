"""How deep two meshes in collision are: the shortest translation that separates them.

coal's contact between two meshes (BVH models) carries the penetration depth of the pair of
triangles it found, not of the two bodies: at the iCub's home posture it gives 22 mm for the chest
and right forearm, which a 6 mm shift of the forearm separates. The penetration depth proper is the
length of the shortest translation after which the shapes are apart; it is measured here by
bisection along evenly spread directions (a Fibonacci sphere) and is the smallest length found. It
is never below the true depth and exceeds it by at most a few per cent at 200 directions (the
spacing between neighbouring directions is about 0.25 rad).
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin

DIRECTIONS = 200
TOLERANCE = 1e-4  # m: where the bisection stops


def sphere_directions(n: int) -> np.ndarray:
    """``n`` unit vectors spread evenly over the sphere (Fibonacci lattice), (n, 3)."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = np.pi * (1.0 + np.sqrt(5.0)) * k
    r = np.sqrt(1.0 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def _collide(a: object, ta: coal.Transform3s, b: object, pb: pin.SE3, shift: np.ndarray) -> bool:
    tb = coal.Transform3s(pb.rotation, pb.translation + shift)
    return bool(coal.collide(a, ta, b, tb, coal.CollisionRequest(), coal.CollisionResult()))


def separation(a: object, pa: pin.SE3, b: object, pb: pin.SE3, *, directions: int = DIRECTIONS,
               reach: float | None = None) -> float:
    """The length (m) of the shortest translation of ``b`` that takes it out of collision with ``a``.

    Args:
        a: a coal shape (a mesh included), at ``pa``.
        pa: its placement.
        b: the shape moved, at ``pb``.
        pb: its placement.
        directions: directions tried.
        reach: the longest translation tried (m); by default the sum of the shapes' bounding radii,
            which separates any two shapes.

    Returns:
        0 for shapes apart; else the smallest separating length over the directions (to 0.1 mm).

    """
    ta = coal.Transform3s(pa.rotation, pa.translation)
    if not _collide(a, ta, b, pb, np.zeros(3)):
        return 0.0
    if reach is None:
        a.computeLocalAABB()
        b.computeLocalAABB()
        reach = 2.0 * (float(a.aabb_radius) + float(b.aabb_radius))
    best = reach
    for u in sphere_directions(directions):
        if _collide(a, ta, b, pb, best * u):  # not apart at the best length so far: no shorter here
            continue
        lo, hi = 0.0, best
        while hi - lo > TOLERANCE:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _collide(a, ta, b, pb, mid * u) else (lo, mid)
        best = hi
    return float(best)
