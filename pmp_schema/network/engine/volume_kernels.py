"""Compiled kernels of the body's volume in the relaxation: sphere gaps, their repulsion and their contact rows.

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

The arrays (``volume``): ``joint`` (S,), ``centre`` (S, 3) and ``radius`` (S,) of the spheres;
``items`` (I, 4) int: sphere a, sphere b (-1 for a shape), shape, group; ``params`` (I, 5): margin
(m), stiffness (N), influence (m), floor (m) and lever (how far a step may bring the item closer per
unit of |dq|_1, m/rad); ``shapes`` (O, 8): kind, centre (m), end or half extents (m), radius (m);
``places``: the joints to place (those carrying the spheres, ascending); then the groups' broad
phase (:mod:`~pmp_schema.network.engine.volume_arrays`): a group whose bounding spheres are farther
apart than its items' influence is skipped whole (its items' gaps left at infinity), and one whose
items a step cannot bring inside (its levers times the step) gets no rows. Neither changes what the
kernels compute: only items that could contribute are evaluated.
"""

from __future__ import annotations

import numpy as np

from pmp_schema.jit import kernel
from pmp_schema.network.contributions.volume import BOX, CAPSULE
from pmp_schema.network.kinematics_kernels import FIXED, REVOLUTE, joint_forward_kinematics

#: m: a step that ends deeper inside an item's clearance (beyond its floor) than this is halved.
CONTACT_TOLERANCE = 1e-6


@kernel
def empty_volume() -> tuple:  # pragma: no cover
    """The volume of a plan without volume fields: no spheres, no items (one compiled signature for all)."""
    return (np.zeros(0, dtype=np.int64), np.zeros((0, 3)), np.zeros(0), np.zeros((0, 4), dtype=np.int64),
            np.zeros((0, 5)), np.zeros((0, 8)), np.zeros(0, dtype=np.int64), np.zeros((0, 3), dtype=np.int64),
            np.zeros((0, 12)), np.zeros((0, 0)))


@kernel
def volume_workspace(volume: tuple, njoints: int, nv: int) -> tuple:  # pragma: no cover
    """Scratch of the volume's kernels: joint placements, sphere centres, per item its gap, normal, points, row.

    Then per group: the best item and its depth of a step's rows, the bound of its gap (m) and
    what a step may close of it (m).
    """
    items = volume[3].shape[0]
    groups = 1 + (np.max(volume[3][:, 3]) if items else 0)
    return (np.zeros((njoints, 3, 3)), np.zeros((njoints, 3)), np.zeros((volume[0].shape[0], 3)), np.zeros(items),
            np.zeros((items, 3)), np.zeros((items, 3)), np.zeros((items, 3)), np.zeros((items, nv)),
            np.zeros(items), np.full(groups, -1, dtype=np.int64), np.zeros(groups), np.zeros(nv + 1),
            np.zeros(groups), np.zeros(groups))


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
def place(kin: tuple, volume: tuple, q: np.ndarray, vw: tuple) -> None:  # pragma: no cover
    """The joints carrying the spheres, and the spheres' centres (m), at q into the workspace."""
    joint, centre, jr, jt, c = volume[0], volume[1], vw[0], vw[1], vw[2]
    joint_forward_kinematics(kin[0], kin[1], kin[2], kin[3], kin[4], kin[5], volume[6], q, jr, jt)
    for s in range(joint.shape[0]):
        j = joint[s]
        for r in range(3):
            c[s, r] = jt[j, r] + jr[j, r, 0] * centre[s, 0] + jr[j, r, 1] * centre[s, 1] + jr[j, r, 2] * centre[s, 2]


@kernel(inline=True)
def _item_gap(volume: tuple, vw: tuple, i: int) -> None:  # pragma: no cover
    """Item i's gap to its clearance (m), its normal (from b, or out of the shape) and its witnesses, spheres placed."""
    radius, items, params, shapes = volume[2], volume[3], volume[4], volume[5]
    c, gap, normal, pa, pb = vw[2], vw[3], vw[4], vw[5], vw[6]
    a, b = items[i, 0], items[i, 1]
    n = normal[i]
    if b >= 0:
        v0, v1, v2 = c[a, 0] - c[b, 0], c[a, 1] - c[b, 1], c[a, 2] - c[b, 2]
        dist = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        if dist > 1e-12:
            n[0], n[1], n[2] = v0 / dist, v1 / dist, v2 / dist
        else:
            n[0], n[1], n[2] = 0.0, 0.0, 1.0
        gap[i] = dist - radius[a] - radius[b] - params[i, 0]
        for r in range(3):
            pb[i, r] = c[b, r] + radius[b] * n[r]
    else:
        gap[i] = _clearance(shapes[items[i, 2]], c[a], n) - params[i, 0] - radius[a]
    for r in range(3):
        pa[i, r] = c[a, r] - radius[a] * n[r]


@kernel(inline=True)
def _group_bounds(volume: tuple, vw: tuple) -> None:  # pragma: no cover
    """Per group (joints placed): a lower bound (m) of its items' gaps, from its sides' bounding spheres."""
    gint, gfloat, shapes, jr, jt, bound = volume[7], volume[8], volume[5], vw[0], vw[1], vw[12]
    ca, cb, n = np.empty(3), np.empty(3), np.empty(3)
    for g in range(gint.shape[0]):
        ja, jb = gint[g, 0], gint[g, 1]
        if ja < 0:  # no bounding sphere: always evaluated
            bound[g] = -np.inf
            continue
        for r in range(3):
            ca[r] = jt[ja, r] + jr[ja, r, 0] * gfloat[g, 0] + jr[ja, r, 1] * gfloat[g, 1] + jr[ja, r, 2] * gfloat[g, 2]
        if jb >= 0:
            for r in range(3):
                cb[r] = (jt[jb, r] + jr[jb, r, 0] * gfloat[g, 4] + jr[jb, r, 1] * gfloat[g, 5]
                         + jr[jb, r, 2] * gfloat[g, 6])
            d = np.sqrt((ca[0] - cb[0]) ** 2 + (ca[1] - cb[1]) ** 2 + (ca[2] - cb[2]) ** 2)
        else:
            d = _clearance(shapes[gint[g, 2]], ca, n)
        bound[g] = d - gfloat[g, 3] - gfloat[g, 7] - gfloat[g, 8]


@kernel(inline=True)
def gaps(volume: tuple, vw: tuple) -> None:  # pragma: no cover
    """Per item (spheres placed): its gap, normal and witnesses; infinity for the items of a group out of influence."""
    items, gfloat, gap, bound = volume[3], volume[8], vw[3], vw[12]
    _group_bounds(volume, vw)
    for i in range(items.shape[0]):
        k = items[i, 3]
        if bound[k] >= gfloat[k, 9] and bound[k] > gfloat[k, 10]:  # its items exert no force, none inside
            gap[i] = np.inf
        else:
            _item_gap(volume, vw, i)


@kernel(inline=True)
def _along(kin: tuple, vw: tuple, joint: int, p: np.ndarray, f: np.ndarray, sign: float,
           out: np.ndarray) -> None:  # pragma: no cover
    """Adds sign * J_p^T f to out: the joint torque (N m) of force f (N) at point p (m) carried by ``joint``.

    The same as n^T J_p for a unit f: a point's speed along f per joint speed (m/rad).
    """
    parents, types, axes, idx_v = kin[0], kin[1], kin[2], kin[6]
    jr, jt = vw[0], vw[1]
    j = joint
    while j > 0:
        t = types[j]
        if t != FIXED:
            w0 = jr[j, 0, 0] * axes[j, 0] + jr[j, 0, 1] * axes[j, 1] + jr[j, 0, 2] * axes[j, 2]
            w1 = jr[j, 1, 0] * axes[j, 0] + jr[j, 1, 1] * axes[j, 1] + jr[j, 1, 2] * axes[j, 2]
            w2 = jr[j, 2, 0] * axes[j, 0] + jr[j, 2, 1] * axes[j, 1] + jr[j, 2, 2] * axes[j, 2]
            if t == REVOLUTE:  # f . (w x (p - o))
                d0, d1, d2 = p[0] - jt[j, 0], p[1] - jt[j, 1], p[2] - jt[j, 2]
                v = f[0] * (w1 * d2 - w2 * d1) + f[1] * (w2 * d0 - w0 * d2) + f[2] * (w0 * d1 - w1 * d0)
            else:
                v = f[0] * w0 + f[1] * w1 + f[2] * w2
            out[idx_v[j]] += sign * v
        j = parents[j]


@kernel
def torque_into(kin: tuple, volume: tuple, q: np.ndarray, vw: tuple, tau: np.ndarray) -> None:  # pragma: no cover
    """The volume fields' repulsion at q as joint torque (N m) into tau (overwritten)."""
    items, params, joint = volume[3], volume[4], volume[0]
    tau[:] = 0.0
    if items.shape[0] == 0:
        return
    evaluate(kin, volume, q, vw)
    gap, normal, pa, pb = vw[3], vw[4], vw[5], vw[6]
    f = np.empty(3)
    for i in range(items.shape[0]):
        stiffness, influence = params[i, 1], params[i, 2]
        if stiffness > 0.0 and gap[i] < influence:
            size = stiffness * min(max((influence - gap[i]) / influence, 0.0), 1.0)
            for r in range(3):
                f[r] = size * normal[i, r]
            _along(kin, vw, joint[items[i, 0]], pa[i], f, 1.0, tau)
            if items[i, 1] >= 0:
                _along(kin, vw, joint[items[i, 1]], pb[i], f, -1.0, tau)


@kernel
def rows_into(kin: tuple, volume: tuple, q: np.ndarray, dq: np.ndarray, vw: tuple, jac: np.ndarray,
              rhs: np.ndarray, at: int) -> int:  # pragma: no cover
    """Hard rows of the items that the step dq from q would bring inside their clearance, from row ``at`` on.

    One row per group, its deepest predicted item, in the items' order: n^T (J_a - J_b) into
    ``jac[at + k]`` and the gap to the floor (m) into ``rhs[at + k]``. Returns the number of rows.
    """
    items, params, joint, glever, gfloat = volume[3], volume[4], volume[0], volume[9], volume[8]
    if items.shape[0] == 0:
        return 0
    evaluate(kin, volume, q, vw)
    gap, normal, pa, pb, row, predicted, best, deepest = vw[3], vw[4], vw[5], vw[6], vw[7], vw[8], vw[9], vw[10]
    bound, reach = vw[12], vw[13]
    step = 0.0
    for c in range(dq.shape[0]):
        step += abs(dq[c])
    for k in range(glever.shape[0]):  # how far the step may close each group's gaps (m), to first order
        s = 0.0
        for c in range(dq.shape[0]):
            s += glever[k, c] * abs(dq[c])
        reach[k] = min(s, gfloat[k, 11] * step)
    best[:] = -1
    for i in range(items.shape[0]):
        predicted[i] = np.inf
        k = items[i, 3]
        if not bound[k] - gfloat[k, 10] < reach[k] + 1e-9:  # the whole group too far for the step to close
            continue
        if gap[i] == np.inf:  # skipped by the broad phase: evaluated now
            _item_gap(volume, vw, i)
        g = gap[i] - params[i, 3]
        if not g < min(params[i, 4] * step, reach[k]) + 1e-9:  # too far for the step to close (the levers bound it)
            continue
        row[i, :] = 0.0
        _along(kin, vw, joint[items[i, 0]], pa[i], normal[i], 1.0, row[i])
        if items[i, 1] >= 0:
            _along(kin, vw, joint[items[i, 1]], pb[i], normal[i], -1.0, row[i])
        p = g
        for c in range(dq.shape[0]):
            p += row[i, c] * dq[c]
        predicted[i] = p
        if p < 0.0 and (best[k] < 0 or p < deepest[k]):
            best[k], deepest[k] = i, p
    n = 0
    for i in range(items.shape[0]):
        if predicted[i] < 0.0 and best[items[i, 3]] == i:
            jac[at + n, :] = row[i]
            rhs[at + n] = params[i, 3] - gap[i]
            n += 1
    return n


@kernel
def deepest_into(kin: tuple, volume: tuple, q: np.ndarray, vw: tuple) -> float:  # pragma: no cover
    """How far (m) the deepest item is inside its floor at q (<= 0 when none is)."""
    items, params = volume[3], volume[4]
    if items.shape[0] == 0:
        return -np.inf
    evaluate(kin, volume, q, vw)
    out = -np.inf
    for i in range(items.shape[0]):
        out = max(out, params[i, 3] - vw[3][i])
    return out


@kernel
def centres_over(kin: tuple, joint: np.ndarray, centre: np.ndarray, places: np.ndarray,
                 qs: np.ndarray) -> np.ndarray:  # pragma: no cover
    """(N, S, 3) the spheres' centres (m) at each of the configurations ``qs`` (N, nq): a movement's samples."""
    n_j = kin[0].shape[0]
    jr, jt = np.zeros((n_j, 3, 3)), np.zeros((n_j, 3))
    out = np.empty((qs.shape[0], joint.shape[0], 3))
    for n in range(qs.shape[0]):
        joint_forward_kinematics(kin[0], kin[1], kin[2], kin[3], kin[4], kin[5], places, qs[n], jr, jt)
        for s in range(joint.shape[0]):
            j = joint[s]
            for r in range(3):
                out[n, s, r] = (jt[j, r] + jr[j, r, 0] * centre[s, 0] + jr[j, r, 1] * centre[s, 1]
                                + jr[j, r, 2] * centre[s, 2])
    return out
