"""Compiled kernels of the volume fields' action on the joints: the repulsion's torque and the hard rows.

The items' gaps, normals and witness points come from :mod:`~pmp_schema.network.engine.volume_kernels`.
Both kernels here work per joint rather than per item, because an item's witness point moves as its
sphere's centre along the item's normal: a point p = c - r n of a sphere carried by a joint has
n^T J_p = n^T J_c (the rotation's part, w x (r n), is normal to n), and the torque of a force along
n at p is the torque of the same force at c. So

* the repulsion of every item is gathered as a force and a moment per joint that carries a sphere,
  summed down the tree once, and read as J^T F along each joint's axis;
* a step's predicted gap change n^T (J_a - J_b) dq of every item is n . (v_a - v_b), with each
  sphere's centre motion v = J_c dq from one pass over the joints (their twists under dq), and
  only the deepest predicted item of each group gets its row n^T (J_a - J_b) built.

A reach near many pairs of links (a self-collision field on the iCub, 67 pairs) had built a row
for every item that a long early step might close, the most of its relaxation's time.
"""

from __future__ import annotations

import numpy as np

from pmp_schema.jit import kernel
from pmp_schema.network.engine.volume_kernels import evaluate, far_group, pair_gap, shape_gap
from pmp_schema.network.kinematics_kernels import FIXED, REVOLUTE


@kernel(inline=True)
def _axis(jr: np.ndarray, axes: np.ndarray, j: int) -> tuple:  # pragma: no cover
    """Joint j's axis in the world frame (joints placed in ``jr``, the workspace's rotations).

    The hot loops here pass arrays and index them, never take rows or tuple items per iteration:
    each such view is a reference count, and they had cost a fifth of a reach's relaxation.
    """
    return (jr[j, 0, 0] * axes[j, 0] + jr[j, 0, 1] * axes[j, 1] + jr[j, 0, 2] * axes[j, 2],
            jr[j, 1, 0] * axes[j, 0] + jr[j, 1, 1] * axes[j, 1] + jr[j, 1, 2] * axes[j, 2],
            jr[j, 2, 0] * axes[j, 0] + jr[j, 2, 1] * axes[j, 1] + jr[j, 2, 2] * axes[j, 2])


@kernel(inline=True)
def along(kin: tuple, vw: tuple, joint: int, p: np.ndarray, f: np.ndarray, sign: float,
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
            w0, w1, w2 = _axis(jr, axes, j)
            if t == REVOLUTE:  # f . (w x (p - o))
                d0, d1, d2 = p[0] - jt[j, 0], p[1] - jt[j, 1], p[2] - jt[j, 2]
                v = f[0] * (w1 * d2 - w2 * d1) + f[1] * (w2 * d0 - w0 * d2) + f[2] * (w0 * d1 - w1 * d0)
            else:
                v = f[0] * w0 + f[1] * w1 + f[2] * w2
            out[idx_v[j]] += sign * v
        j = parents[j]


@kernel(inline=True)
def _sphere_motions(kin: tuple, volume: tuple, vw: tuple, dq: np.ndarray) -> None:  # pragma: no cover
    """Each sphere's centre motion J_c dq (m) to first order into the workspace, joints placed.

    Per joint, the motion field of the points it carries is v(p) = W x p + V, with W the sum of
    the revolute axes' w dq and V that of their o x (w dq) (and the prismatic axes' w dq) from the
    root down: one pass over the placed joints, parents first.
    """
    parents, types, axes, idx_v = kin[0], kin[1], kin[2], kin[6]
    places, joint, jr, jt, c, motion, twist = volume[6], volume[0], vw[0], vw[1], vw[2], vw[7], vw[14]
    for r in range(6):
        twist[0, r] = 0.0
    for k in range(places.shape[0]):
        j = places[k]
        for r in range(6):
            twist[j, r] = twist[parents[j], r]
        t = types[j]
        if t == FIXED:
            continue
        w0, w1, w2 = _axis(jr, axes, j)
        s = dq[idx_v[j]]
        w0, w1, w2 = w0 * s, w1 * s, w2 * s
        if t == REVOLUTE:
            o0, o1, o2 = jt[j, 0], jt[j, 1], jt[j, 2]
            twist[j, 0] += w0
            twist[j, 1] += w1
            twist[j, 2] += w2
            twist[j, 3] += o1 * w2 - o2 * w1
            twist[j, 4] += o2 * w0 - o0 * w2
            twist[j, 5] += o0 * w1 - o1 * w0
        else:
            twist[j, 3] += w0
            twist[j, 4] += w1
            twist[j, 5] += w2
    for s in range(joint.shape[0]):
        j = joint[s]
        motion[s, 0] = twist[j, 1] * c[s, 2] - twist[j, 2] * c[s, 1] + twist[j, 3]
        motion[s, 1] = twist[j, 2] * c[s, 0] - twist[j, 0] * c[s, 2] + twist[j, 4]
        motion[s, 2] = twist[j, 0] * c[s, 1] - twist[j, 1] * c[s, 0] + twist[j, 5]


@kernel(inline=True)
def _ball_speed(jr: np.ndarray, jt: np.ndarray, tw: np.ndarray, j: int, gfloat: np.ndarray, k: int,
                at: int) -> float:  # pragma: no cover
    """The fastest any point of a ball carried by joint j moves under the step (m): |v(centre)| + |W| radius.

    The ball is group k's in ``gfloat``: its centre in joint j's frame from column ``at``, then its radius.
    """
    x, y, z = gfloat[k, at], gfloat[k, at + 1], gfloat[k, at + 2]
    p0 = jt[j, 0] + jr[j, 0, 0] * x + jr[j, 0, 1] * y + jr[j, 0, 2] * z
    p1 = jt[j, 1] + jr[j, 1, 0] * x + jr[j, 1, 1] * y + jr[j, 1, 2] * z
    p2 = jt[j, 2] + jr[j, 2, 0] * x + jr[j, 2, 1] * y + jr[j, 2, 2] * z
    v0 = tw[j, 1] * p2 - tw[j, 2] * p1 + tw[j, 3]
    v1 = tw[j, 2] * p0 - tw[j, 0] * p2 + tw[j, 4]
    v2 = tw[j, 0] * p1 - tw[j, 1] * p0 + tw[j, 5]
    w = np.sqrt(tw[j, 0] ** 2 + tw[j, 1] ** 2 + tw[j, 2] ** 2)
    return np.sqrt(v0 * v0 + v1 * v1 + v2 * v2) + w * gfloat[k, at + 3]


@kernel
def torque_into(kin: tuple, volume: tuple, q: np.ndarray, vw: tuple, tau: np.ndarray) -> None:  # pragma: no cover
    """The volume fields' repulsion at q as joint torque (N m) into tau (overwritten).

    Each item's force acts at its spheres' centres (the same torque as at its witness points): the
    forces and their moments about the world origin are summed per joint, then down the tree, and
    each joint's torque is its axis' share of the wrench of the points it carries.
    """
    items, params, joint, parents, types, axes, idx_v = volume[3], volume[4], volume[0], kin[0], kin[1], kin[2], kin[6]
    tau[:] = 0.0
    if items.shape[0] == 0:
        return
    evaluate(kin, volume, q, vw)
    gap, normal, c, jr, jt, places, wrench = vw[3], vw[4], vw[2], vw[0], vw[1], volume[6], vw[14]
    first, bound, gfloat = vw[8], vw[12], volume[8]
    for k in range(places.shape[0]):
        for r in range(6):
            wrench[places[k], r] = 0.0
    for k in range(first.shape[0] - 1):
        if far_group(gfloat, bound, k):  # its items out of influence: no force
            continue
        for i in range(first[k], first[k + 1]):
            stiffness, influence = params[i, 1], params[i, 2]
            if stiffness > 0.0 and gap[i] < influence:
                size = stiffness * min(max((influence - gap[i]) / influence, 0.0), 1.0)
                for side in range(2):
                    s = items[i, side]
                    if s < 0:
                        break
                    sign = size if side == 0 else -size
                    f0, f1, f2 = sign * normal[i, 0], sign * normal[i, 1], sign * normal[i, 2]
                    p0, p1, p2, j = c[s, 0], c[s, 1], c[s, 2], joint[s]
                    wrench[j, 0] += f0
                    wrench[j, 1] += f1
                    wrench[j, 2] += f2
                    wrench[j, 3] += p1 * f2 - p2 * f1
                    wrench[j, 4] += p2 * f0 - p0 * f2
                    wrench[j, 5] += p0 * f1 - p1 * f0
    for k in range(places.shape[0] - 1, -1, -1):  # children first: each joint gets its subtree's wrench
        j = places[k]
        t = types[j]
        if t != FIXED:
            w0, w1, w2 = _axis(jr, axes, j)
            if t == REVOLUTE:  # w . (M - o x F): the moment about the joint's origin, along its axis
                o0, o1, o2 = jt[j, 0], jt[j, 1], jt[j, 2]
                m0 = wrench[j, 3] - (o1 * wrench[j, 2] - o2 * wrench[j, 1])
                m1 = wrench[j, 4] - (o2 * wrench[j, 0] - o0 * wrench[j, 2])
                m2 = wrench[j, 5] - (o0 * wrench[j, 1] - o1 * wrench[j, 0])
                tau[idx_v[j]] += w0 * m0 + w1 * m1 + w2 * m2
            else:
                tau[idx_v[j]] += w0 * wrench[j, 0] + w1 * wrench[j, 1] + w2 * wrench[j, 2]
        parent = parents[j]
        if parent > 0:
            for r in range(6):
                wrench[parent, r] += wrench[j, r]


@kernel(inline=True)
def _may_close(centres: np.ndarray, radius: np.ndarray, motion: np.ndarray, params: np.ndarray, i: int, a: int,
               b: int) -> bool:  # pragma: no cover
    """Whether the step may bring pair item i (spheres a and b) inside its floor, to first order.

    Its gap changes by n . (v_a - v_b), at most |v_a - v_b|: a pair farther apart than its clearance,
    floor and that is out of the step's reach, which the squared distances tell without a root
    (most items of a long step are, and their gaps and normals are not worth computing).
    """
    m0, m1, m2 = motion[a, 0] - motion[b, 0], motion[a, 1] - motion[b, 1], motion[a, 2] - motion[b, 2]
    limit = radius[a] + radius[b] + params[i, 0] + params[i, 3] + np.sqrt(m0 * m0 + m1 * m1 + m2 * m2) + 1e-9
    d0, d1, d2 = centres[a, 0] - centres[b, 0], centres[a, 1] - centres[b, 1], centres[a, 2] - centres[b, 2]
    return (limit > 0.0) & (d0 * d0 + d1 * d1 + d2 * d2 < limit * limit)  # (no branch: see pair_gap)


@kernel
def rows_into(kin: tuple, volume: tuple, q: np.ndarray, dq: np.ndarray, vw: tuple, jac: np.ndarray,
              rhs: np.ndarray, at: int) -> int:  # pragma: no cover
    """Hard rows of the items that the step dq from q would bring inside their clearance, from row ``at`` on.

    One row per group, its deepest predicted item, in the items' order: n^T (J_a - J_b) into
    ``jac[at + k]`` and the gap to the floor (m) into ``rhs[at + k]``. Returns the number of rows.
    """
    radius, items, params, shapes = volume[2], volume[3], volume[4], volume[5]
    joint, gint, glever, gfloat, jr, jt, twist = volume[0], volume[7], volume[9], volume[8], vw[0], vw[1], vw[14]
    if items.shape[0] == 0:
        return 0
    evaluate(kin, volume, q, vw)
    centres, gap, normal, pa, pb, motion = vw[2], vw[3], vw[4], vw[5], vw[6], vw[7]
    first, best, deepest, bound, reach = vw[8], vw[9], vw[10], vw[12], vw[13]
    step = 0.0
    for c in range(dq.shape[0]):
        step += abs(dq[c])
    _sphere_motions(kin, volume, vw, dq)
    for k in range(glever.shape[0]):  # how far the step may close each group's gaps (m), to first order
        s = 0.0
        for c in range(dq.shape[0]):
            s += glever[k, c] * abs(dq[c])
        ja, jb = gint[k, 0], gint[k, 1]  # its bounding balls' fastest points' motion bound it too
        closing = np.inf
        if ja >= 0:
            closing = _ball_speed(jr, jt, twist, ja, gfloat, k, 0)
            if jb >= 0:
                closing += _ball_speed(jr, jt, twist, jb, gfloat, k, 4)
        reach[k] = min(s, gfloat[k, 11] * step, closing)
    best[:] = -1
    for k in range(glever.shape[0]):
        if not bound[k] - gfloat[k, 10] < reach[k] + 1e-9:  # the whole group too far for the step to close
            continue
        for i in range(first[k], first[k + 1]):
            a, b = items[i, 0], items[i, 1]
            if b >= 0 and not _may_close(centres, radius, motion, params, i, a, b):
                continue
            if gap[i] == np.inf and b >= 0:  # skipped by the broad phase: evaluated now
                pair_gap(radius, params, centres, gap, normal, pa, pb, i, a, b)
            elif gap[i] == np.inf:
                shape_gap(radius, params, shapes, centres, gap, normal, pa, i, a, items[i, 2])
            g = gap[i] - params[i, 3]
            if not g < min(params[i, 4] * step, reach[k]) + 1e-9:  # too far for the step to close (the levers)
                continue
            n0, n1, n2 = normal[i, 0], normal[i, 1], normal[i, 2]
            p = g + n0 * motion[a, 0] + n1 * motion[a, 1] + n2 * motion[a, 2]
            if b >= 0:
                p -= n0 * motion[b, 0] + n1 * motion[b, 1] + n2 * motion[b, 2]
            if p < 0.0 and (best[k] < 0 or p < deepest[k]):
                best[k], deepest[k] = i, p
    n_rows = 0
    for k in range(glever.shape[0]):  # in the groups' order: the items' (they are in the order of their groups)
        i = best[k]
        if i >= 0:
            row = jac[at + n_rows]
            row[:] = 0.0
            along(kin, vw, joint[items[i, 0]], pa[i], normal[i], 1.0, row)
            if items[i, 1] >= 0:
                along(kin, vw, joint[items[i, 1]], pb[i], normal[i], -1.0, row)
            rhs[at + n_rows] = params[i, 3] - gap[i]
            n_rows += 1
    return n_rows
