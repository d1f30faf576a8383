"""Compiled kernels of the body's volume in the relaxation: the spheres placed, the items' gaps and normals.

The volume fields (:class:`~pmp_schema.fields.SelfCollision`, :class:`~pmp_schema.fields.Obstacle`)
compile into *items*: a pair of spheres that must stay ``margin`` apart, or a sphere that must stay
``margin`` out of a shape (a sphere, a capsule or a box); an effector point is a sphere of radius 0 at
its frame. A sphere is carried by a joint (its centre fixed in the joint's frame), so its centre
comes from the compiled kinematics' joint placements and the Jacobian of any point it carries from
the joints between it and the root. Per item, the gap to the clearance (m) and its normal give

* the repulsion: a force ``stiffness * clip((influence - gap) / influence, 0, 1)`` (N) along the
  normal at the witness points, as the torque J^T F (N m);
* a hard row n^T (J_a - J_b) when the free step dq (without hard rows) would bring the item inside
  its clearance (its gap minus its ``floor``, the start's depth of an item that starts inside,
  predicted to first order), one per ``group`` (a link pair, a link), the deepest predicted; its
  right-hand side is the gap to the floor, so that the step ends on the clearance, or on the
  start's depth.

Both are computed per joint in :mod:`~pmp_schema.network.engine.volume_forces`.

The arrays (``volume``): ``joint`` (S,), ``centre`` (S, 3) and ``radius`` (S,) of the spheres;
``items`` (I, 4) int, in the order of their groups: sphere a, sphere b (-1 for a shape), shape,
group; ``params`` (I, 5): margin (m), stiffness (N), influence (m), floor (m) and lever (how far a
step may bring the item closer per unit of |dq|_1, m/rad); ``shapes`` (O, 8): kind, centre (m), end
or half extents (m), radius (m); ``places``: the joints to place (those carrying the spheres and
their ancestors, ascending); then the groups' broad
phase (:mod:`~pmp_schema.network.engine.volume_arrays`): a group whose bounding spheres are farther
apart than its items' influence is skipped whole (its items' gaps left at infinity), and one whose
items a step cannot bring inside (its levers times the step) gets no rows. Neither changes what the
kernels compute: only items that could contribute are evaluated.
"""

from __future__ import annotations

import numpy as np

from pmp_schema.jit import kernel
from pmp_schema.network.contributions.volume import BOX, CAPSULE
from pmp_schema.network.kinematics_kernels import joint_forward_kinematics

#: m: a step that ends deeper inside an item's clearance (beyond its floor) than this is halved.
CONTACT_TOLERANCE = 1e-6


#: m: a step that ends deeper than this inside an item's floor (and deeper than it started) is halved; a
#: shallower one is pressed back onto the clearance. The hard rows are linear: a step of a radian ends
#: tens of micrometres inside to second order, and halving that down to 1 um spent every split of the
#: iCub's intervals with SelfCollision. Well under the fields' margins (5-10 mm).
SPLIT_DEPTH = 1e-3


@kernel
def through_contact(depth: float, depth_new: float) -> bool:  # pragma: no cover
    """Whether a step from a sample ``depth`` (m) inside the items' floors to ``depth_new`` is to be halved.

    It is when it ends more than :data:`SPLIT_DEPTH` deeper than it started (or than the surface): it
    went through a contact. Both loops decide here; a step that is not halved and ends more than
    :data:`CONTACT_TOLERANCE` inside is pressed back onto the clearance.
    """
    return depth_new > max(depth, 0.0) + SPLIT_DEPTH


#: Halvings of a step's length (not its interval) when it went through a contact and its interval can
#: no longer be halved (the relaxation's splits spent): 2^-8 of a step. With the splits spent, the
#: steps of the iCub's covert reaches with SelfCollision had leapt 1.9-2.8 rad, through the head and
#: chest, and the contact rows, linear, could not press the arms back out. A step still through a
#: contact after these is not taken: the sample holds the posture it started from.
SHORTENINGS = 8


@kernel
def shorten_into(q: np.ndarray, new: np.ndarray) -> None:  # pragma: no cover
    """``new`` moved back to the middle of the step from ``q``: the step's length halved, in place."""
    for c in range(q.shape[0]):
        new[c] = q[c] + 0.5 * (new[c] - q[c])


@kernel
def empty_volume() -> tuple:  # pragma: no cover
    """The volume of a plan without volume fields: no spheres, no items (one compiled signature for all)."""
    return (np.zeros(0, dtype=np.int64), np.zeros((0, 3)), np.zeros(0), np.zeros((0, 4), dtype=np.int64),
            np.zeros((0, 5)), np.zeros((0, 8)), np.zeros(0, dtype=np.int64), np.zeros((0, 3), dtype=np.int64),
            np.zeros((0, 12)), np.zeros((0, 0)))


@kernel
def volume_workspace(volume: tuple, njoints: int, nv: int) -> tuple:  # pragma: no cover
    """Scratch of the volume's kernels: joint placements, sphere centres, per item its gap, normal, points.

    Then the spheres' motions under a step (m), per group its first item (the items are in the order
    of their groups, :func:`~pmp_schema.network.engine.volume_arrays.compile_volume`; one more entry:
    the end), per group the best item and its depth of a step's rows, the configuration the workspace
    holds, per group the bound of its gap (m) and what a step may close of it (m), and six numbers
    per joint (a twist or a wrench).
    """
    items, spheres = volume[3].shape[0], volume[0].shape[0]
    groups = 1 + (np.max(volume[3][:, 3]) if items else 0)
    first = np.zeros(groups + 1, dtype=np.int64)
    for i in range(items):  # counted, then summed: each group's first item
        first[volume[3][i, 3] + 1] += 1
    for g in range(groups):
        first[g + 1] += first[g]
    return (np.zeros((njoints, 3, 3)), np.zeros((njoints, 3)), np.zeros((spheres, 3)), np.zeros(items),
            np.zeros((items, 3)), np.zeros((items, 3)), np.zeros((items, 3)), np.zeros((spheres, 3)),
            first, np.full(groups, -1, dtype=np.int64), np.zeros(groups), np.zeros(nv + 1),
            np.zeros(groups), np.zeros(groups), np.zeros((njoints, 6)))


@kernel
def evaluate(kin: tuple, volume: tuple, q: np.ndarray, vw: tuple) -> None:  # pragma: no cover
    """The spheres placed and the items' gaps at q into the workspace, unless it holds them already."""
    held = vw[11]
    same = held[0] == 1.0
    for c in range(q.shape[0]):
        same = same and held[1 + c] == q[c]
    if same:
        return
    place(kin, volume, q, vw)
    gaps(volume, vw)
    held[0] = 1.0
    for c in range(q.shape[0]):
        held[1 + c] = q[c]


@kernel(inline=True)
def _clearance(shape: np.ndarray, p: np.ndarray, n: np.ndarray) -> float:  # pragma: no cover
    """Signed distance (m) of point p from the shape's surface, and the outward normal into n (as Obstacle's)."""
    kind = int(shape[0])
    v0, v1, v2 = p[0] - shape[1], p[1] - shape[2], p[2] - shape[3]
    if kind == BOX:
        inside, face, deepest = True, 0, -np.inf
        w = np.empty(3)
        for r in range(3):
            d = p[r] - shape[1 + r]
            out = abs(d) - shape[4 + r]
            inside = inside and out <= 0.0
            if out > deepest:
                deepest, face = out, r
            w[r] = d - min(max(d, -shape[4 + r]), shape[4 + r])
        if inside:  # pushed out through the nearest face
            n[0] = n[1] = n[2] = 0.0
            s = np.sign(p[face] - shape[1 + face])
            n[face] = 1.0 if s == 0.0 else s
            return deepest
        dist = np.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
        for r in range(3):
            n[r] = w[r] / max(dist, 1e-300)
        return dist
    if kind == CAPSULE:
        a0, a1, a2 = shape[4] - shape[1], shape[5] - shape[2], shape[6] - shape[3]
        s = min(max((v0 * a0 + v1 * a1 + v2 * a2) / (a0 * a0 + a1 * a1 + a2 * a2), 0.0), 1.0)
        v0, v1, v2 = v0 - s * a0, v1 - s * a1, v2 - s * a2
    dist = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    if dist > 1e-12:
        n[0], n[1], n[2] = v0 / dist, v1 / dist, v2 / dist
    else:
        n[0], n[1], n[2] = 0.0, 0.0, 1.0
    return dist - shape[7]


@kernel(inline=True)
def centres_into(kin: tuple, joint: np.ndarray, centre: np.ndarray, places: np.ndarray, q: np.ndarray,
                 jr: np.ndarray, jt: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
    """The ``places`` joints' placements at q into ``jr``, ``jt``, and the spheres' centres (m) into ``out`` (S, 3)."""
    joint_forward_kinematics(kin[0], kin[1], kin[2], kin[3], kin[4], kin[5], places, q, jr, jt)
    for s in range(joint.shape[0]):
        j = joint[s]
        for r in range(3):
            out[s, r] = (jt[j, r] + jr[j, r, 0] * centre[s, 0] + jr[j, r, 1] * centre[s, 1]
                         + jr[j, r, 2] * centre[s, 2])


@kernel(inline=True)
def place(kin: tuple, volume: tuple, q: np.ndarray, vw: tuple) -> None:  # pragma: no cover
    """The joints carrying the spheres, and the spheres' centres (m), at q into the workspace."""
    centres_into(kin, volume[0], volume[1], volume[6], q, vw[0], vw[1], vw[2])


@kernel(inline=True)
def pair_gap(radius: np.ndarray, params: np.ndarray, c: np.ndarray, gap: np.ndarray, normal: np.ndarray,
             pa: np.ndarray, pb: np.ndarray, i: int, a: int, b: int) -> None:  # pragma: no cover
    """Pair item i's (spheres a, b placed) gap to its clearance (m), its normal from b to a, and its witnesses.

    The arrays are the volume's and the workspace's, passed one by one, and the body has no branch
    (coincident centres select the normal +z arithmetically): reading arrays out of tuples per item,
    or passing them to an inlined helper with branches, costs a reference count each, which had
    cost more than the item's arithmetic.
    """
    v0, v1, v2 = c[a, 0] - c[b, 0], c[a, 1] - c[b, 1], c[a, 2] - c[b, 2]
    dist = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    apart = (dist > 1e-12) * 1.0
    d = max(dist, 1e-12)
    n0, n1, n2 = v0 / d * apart, v1 / d * apart, v2 / d * apart + (1.0 - apart)
    normal[i, 0], normal[i, 1], normal[i, 2] = n0, n1, n2
    ra, rb = radius[a], radius[b]
    gap[i] = dist - ra - rb - params[i, 0]
    pa[i, 0], pa[i, 1], pa[i, 2] = c[a, 0] - ra * n0, c[a, 1] - ra * n1, c[a, 2] - ra * n2
    pb[i, 0], pb[i, 1], pb[i, 2] = c[b, 0] + rb * n0, c[b, 1] + rb * n1, c[b, 2] + rb * n2


@kernel(inline=True)
def shape_gap(radius: np.ndarray, params: np.ndarray, shapes: np.ndarray, c: np.ndarray, gap: np.ndarray,
              normal: np.ndarray, pa: np.ndarray, i: int, a: int, shape: int) -> None:  # pragma: no cover
    """Shape item i's (sphere a placed) gap to its clearance (m), its normal out of the shape, and its witness."""
    gap[i] = _clearance(shapes[shape], c[a], normal[i]) - params[i, 0] - radius[a]
    ra = radius[a]
    for r in range(3):
        pa[i, r] = c[a, r] - ra * normal[i, r]


@kernel(inline=True)
def _group_bounds(volume: tuple, vw: tuple) -> None:  # pragma: no cover
    """Per group (joints placed): a lower bound (m) of its items' gaps, from its sides' bounding spheres."""
    gint, gfloat, shapes, jr, jt, bound = volume[7], volume[8], volume[5], vw[0], vw[1], vw[12]
    for g in range(gint.shape[0]):
        ja, jb = gint[g, 0], gint[g, 1]
        if ja < 0:  # no bounding sphere: always evaluated
            bound[g] = -np.inf
            continue
        a0 = jt[ja, 0] + jr[ja, 0, 0] * gfloat[g, 0] + jr[ja, 0, 1] * gfloat[g, 1] + jr[ja, 0, 2] * gfloat[g, 2]
        a1 = jt[ja, 1] + jr[ja, 1, 0] * gfloat[g, 0] + jr[ja, 1, 1] * gfloat[g, 1] + jr[ja, 1, 2] * gfloat[g, 2]
        a2 = jt[ja, 2] + jr[ja, 2, 0] * gfloat[g, 0] + jr[ja, 2, 1] * gfloat[g, 1] + jr[ja, 2, 2] * gfloat[g, 2]
        if jb >= 0:  # (scalars, not arrays: three allocations a group had cost more than its arithmetic)
            b0 = jt[jb, 0] + jr[jb, 0, 0] * gfloat[g, 4] + jr[jb, 0, 1] * gfloat[g, 5] + jr[jb, 0, 2] * gfloat[g, 6]
            b1 = jt[jb, 1] + jr[jb, 1, 0] * gfloat[g, 4] + jr[jb, 1, 1] * gfloat[g, 5] + jr[jb, 1, 2] * gfloat[g, 6]
            b2 = jt[jb, 2] + jr[jb, 2, 0] * gfloat[g, 4] + jr[jb, 2, 1] * gfloat[g, 5] + jr[jb, 2, 2] * gfloat[g, 6]
            d = np.sqrt((a0 - b0) ** 2 + (a1 - b1) ** 2 + (a2 - b2) ** 2)
        else:
            ca, n = np.empty(3), np.empty(3)
            ca[0], ca[1], ca[2] = a0, a1, a2
            d = _clearance(shapes[gint[g, 2]], ca, n)
        bound[g] = d - gfloat[g, 3] - gfloat[g, 7] - gfloat[g, 8]


@kernel(inline=True)
def _out_of_influence(c: np.ndarray, radius: np.ndarray, params: np.ndarray, a: int, b: int,
                      i: int) -> bool:  # pragma: no cover
    """Pair item i (spheres a, b) at least its influence from its clearance: no force, not inside (no root taken)."""
    reach = radius[a] + radius[b] + params[i, 0] + params[i, 2]
    d0, d1, d2 = c[a, 0] - c[b, 0], c[a, 1] - c[b, 1], c[a, 2] - c[b, 2]
    return (d0 * d0 + d1 * d1 + d2 * d2 >= reach * reach) & (params[i, 2] > params[i, 3])  # (no branch)


@kernel(inline=True)
def far_group(gfloat: np.ndarray, bound: np.ndarray, k: int) -> bool:  # pragma: no cover
    """Whether group k's bound (m) puts all its items out of their influence and their floors: no force, none inside."""
    return (bound[k] >= gfloat[k, 9]) & (bound[k] > gfloat[k, 10])  # (no branch: see pair_gap)


@kernel(inline=True)
def gaps(volume: tuple, vw: tuple) -> None:  # pragma: no cover
    """Per item (spheres placed): its gap, normal and witnesses; infinity for the items out of influence.

    A group whose bounding balls are out of influence is skipped whole (its items in one run: they
    are in the order of their groups), and then each pair whose spheres are.
    """
    radius, items, params, shapes, gfloat = volume[2], volume[3], volume[4], volume[5], volume[8]
    c, gap, normal, pa, pb, first, bound = vw[2], vw[3], vw[4], vw[5], vw[6], vw[8], vw[12]
    _group_bounds(volume, vw)
    for k in range(first.shape[0] - 1):
        if far_group(gfloat, bound, k):
            for i in range(first[k], first[k + 1]):
                gap[i] = np.inf
            continue
        for i in range(first[k], first[k + 1]):
            a, b = items[i, 0], items[i, 1]
            if b < 0:
                shape_gap(radius, params, shapes, c, gap, normal, pa, i, a, items[i, 2])
            elif _out_of_influence(c, radius, params, a, b, i):
                gap[i] = np.inf
            else:
                pair_gap(radius, params, c, gap, normal, pa, pb, i, a, b)


@kernel
def deepest_into(kin: tuple, volume: tuple, q: np.ndarray, vw: tuple) -> float:  # pragma: no cover
    """How far (m) the deepest item is inside its floor at q (<= 0 when none is)."""
    items, params = volume[3], volume[4]
    if items.shape[0] == 0:
        return -np.inf
    evaluate(kin, volume, q, vw)
    gap, first, bound, gfloat = vw[3], vw[8], vw[12], volume[8]
    out = -np.inf
    for k in range(first.shape[0] - 1):
        if not far_group(gfloat, bound, k):  # (a far group's items are out of their floors)
            for i in range(first[k], first[k + 1]):
                out = max(out, params[i, 3] - gap[i])
    return out


@kernel
def centres_over(kin: tuple, joint: np.ndarray, centre: np.ndarray, places: np.ndarray,
                 qs: np.ndarray) -> np.ndarray:  # pragma: no cover
    """(N, S, 3) the spheres' centres (m) at each of the configurations ``qs`` (N, nq): a movement's samples."""
    n_j = kin[0].shape[0]
    jr, jt = np.zeros((n_j, 3, 3)), np.zeros((n_j, 3))
    out = np.empty((qs.shape[0], joint.shape[0], 3))
    for n in range(qs.shape[0]):
        centres_into(kin, joint, centre, places, qs[n], jr, jt, out[n])
    return out
