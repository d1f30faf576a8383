"""The volume fields' items as the compiled loop's arrays, with the broad phase of their groups.

A volume field's items come in groups (a link pair, a link against a shape): a step needs the items
of a group only when the group is near. Per group, the arrays hold

* a bounding sphere per side (the spheres of a link, all carried by one joint): the gap of the two
  bounding spheres (or of one and the shape), less the group's largest margin, bounds every item's
  gap from below, so a group farther than its items' influence is skipped whole;
* its lever per joint speed (m/rad): how far a step dq may bring any of its items closer, to first
  order, is at most ``lever . |dq|``. A joint that carries both spheres of a pair moves them rigidly
  and leaves their gap as it is (its lever is 0); one that carries a single side moves its points
  at most their distance from its axis, bounded by the lengths of the links between them.

:func:`compile_volume` lays them out for :mod:`~pmp_schema.network.engine.volume_kernels`.
"""

from __future__ import annotations

import numpy as np

from pmp_schema.network.contributions.volume import Items
from pmp_schema.network.engine.volume_kernels import empty_volume
from pmp_schema.network.kinematics_kernels import PRISMATIC

_EMPTY: tuple | None = None


def _levers(kin: tuple, nv: int, joint: np.ndarray, centre: np.ndarray,
            radius: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per sphere and joint speed: whether the joint carries it, and how far from its axis it may be (m/rad).

    The distance of a point of the sphere from the origin of a joint that carries it is at most the
    sphere's reach in its own joint's frame plus the lengths of the joint offsets between them; a
    prismatic joint moves it by its speed (a lever of 1), and the offsets below one are unbounded.
    """
    parents, types, translation, idx_v = kin[0], kin[1], kin[4], kin[6]
    carries, lever = np.zeros((len(joint), nv), dtype=bool), np.zeros((len(joint), nv))
    offset = np.linalg.norm(translation, axis=1)
    for s, j in enumerate(joint.tolist()):
        reach = float(np.linalg.norm(centre[s]) + radius[s])
        while j > 0:
            c = int(idx_v[j])
            carries[s, c] = True
            lever[s, c] = 1.0 if types[j] == PRISMATIC else reach
            reach = np.inf if types[j] == PRISMATIC else reach + offset[j]
            j = int(parents[j])
    return carries, lever


def _bounding(joint: np.ndarray, centre: np.ndarray, radius: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per joint index: a sphere (centre in the joint's frame, radius, m) around the spheres it carries."""
    top = int(joint.max()) + 1 if len(joint) else 1
    count = np.bincount(joint, minlength=top).astype(float)
    mid = np.stack([np.bincount(joint, centre[:, r], minlength=top) for r in range(3)], axis=1)
    mid /= np.maximum(count, 1.0)[:, None]
    reach = np.zeros(top)
    np.maximum.at(reach, joint, np.linalg.norm(centre - mid[joint], axis=1) + radius)
    return mid, reach


def _groups(part: Items, kin: tuple, nv: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A part's group arrays: (G, 3) sides' joints and shape, (G, 12) bounding spheres and limits, (G, nv) levers."""
    items, params, joint = part.items.astype(np.int64), part.params, part.joint.astype(np.int64)
    groups = int(items[:, 3].max()) + 1 if len(items) else 0
    a, b, k = items[:, 0], items[:, 1], items[:, 3]
    carries, lever = _levers(kin, nv, joint, part.centre, part.radius)
    pair = b >= 0
    bb = np.where(pair, b, a)
    both = carries[a] & carries[bb] & pair[:, None]  # carried rigidly together: no change of the gap
    item_lever = np.where(both, 0.0, np.where(carries[a], lever[a], 0.0)
                          + np.where(carries[bb] & pair[:, None], lever[bb], 0.0))
    group_lever = np.zeros((groups, item_lever.shape[1]))
    np.maximum.at(group_lever, k, item_lever)
    mid, reach = _bounding(joint, part.centre, part.radius)
    ja, jb = joint[a], np.where(pair, joint[bb], -1)
    low_a, high_a = np.full(groups, np.iinfo(np.int64).max), np.full(groups, -2)
    np.minimum.at(low_a, k, ja)
    np.maximum.at(high_a, k, ja)
    low_b, high_b = low_a.copy(), high_a.copy()
    low_b[:], high_b[:] = np.iinfo(np.int64).max, -2
    np.minimum.at(low_b, k, jb)
    np.maximum.at(high_b, k, jb)
    shape = np.full(groups, -1)
    shape[k[~pair]] = items[~pair, 2]
    one_joint = (low_a == high_a) & (low_b == high_b)  # each side on one link: one bounding sphere each
    gint = np.stack([np.where(one_joint, low_a, -1), np.where(one_joint, low_b, -1), shape], axis=1)
    gfloat = np.zeros((groups, 12))
    side_a, side_b = np.maximum(gint[:, 0], 0), np.maximum(gint[:, 1], 0)
    gfloat[:, 0:3], gfloat[:, 3] = mid[side_a], reach[side_a]
    gfloat[:, 4:7], gfloat[:, 7] = mid[side_b], np.where(gint[:, 1] >= 0, reach[side_b], 0.0)
    margin, far, floor, most = np.zeros(groups), np.zeros(groups), np.full(groups, -np.inf), np.zeros(groups)
    np.maximum.at(margin, k, params[:, 0])
    np.maximum.at(far, k, np.where(params[:, 1] > 0, params[:, 2], 0.0))
    np.maximum.at(floor, k, params[:, 3])
    np.maximum.at(most, k, params[:, 4])
    gfloat[:, 8], gfloat[:, 9], gfloat[:, 10], gfloat[:, 11] = margin, far, floor, most
    return gint, gfloat, group_lever


def compile_volume(parts: tuple[Items, ...], kin: tuple, nv: int) -> tuple:
    """The fields' items as one volume for the kernels: spheres, shapes and groups renumbered, the joints to place.

    Args:
        parts: each volume field's :class:`~pmp_schema.network.contributions.volume.Items`, in the plan's order.
        kin: the kinematic program's arrays (their parents, joint types, offsets and speed indices).
        nv: the model's number of joint speeds.

    Returns:
        The layout of :mod:`~pmp_schema.network.engine.volume_kernels`: ``joint``, ``centre``,
        ``radius``, ``items`` and ``params`` (in the order of the items' groups, each field's in its
        own order within a group), ``shapes``, ``places``, then per group its sides' joints
        and shape (G, 3; a joint -1: no bounding sphere), bounding spheres (centre m, radius m, for
        each side), largest margin, influence, floor and item lever (G, 12), and levers (G, nv).
    """
    global _EMPTY
    if not parts:
        if _EMPTY is None:
            _EMPTY = empty_volume()
        return _EMPTY
    items, gint, gfloat, glever, spheres, shapes, groups = [], [], [], [], 0, 0, 0
    for p in parts:
        own = p.items.astype(np.int64)  # a copy: the part's own arrays stay as the field made them
        own[:, 0] += spheres
        own[:, 1] = np.where(own[:, 1] >= 0, own[:, 1] + spheres, -1)
        own[:, 2] = np.where(own[:, 2] >= 0, own[:, 2] + shapes, -1)
        own[:, 3] += groups
        items.append(own)
        if len(p.items):
            g_int, g_float, g_lever = _groups(p, kin, nv)
            g_int[:, 2] = np.where(g_int[:, 2] >= 0, g_int[:, 2] + shapes, -1)
            gint.append(g_int)
            gfloat.append(g_float)
            glever.append(g_lever)
        spheres, shapes = spheres + len(p.radius), shapes + len(p.shapes)
        groups += int(p.items[:, 3].max()) + 1 if len(p.items) else 0
    joint = np.concatenate([p.joint for p in parts]).astype(np.int64)
    places: set[int] = set()
    for j in np.unique(joint).tolist():
        while j > 0 and j not in places:
            places.add(j)
            j = int(kin[0][j])
    items = np.vstack(items)
    order = np.argsort(items[:, 3], kind="stable")  # each group's items in one run: a far group is skipped whole
    return (joint, np.ascontiguousarray(np.vstack([p.centre for p in parts]), dtype=float),
            np.concatenate([p.radius for p in parts]).astype(float), np.ascontiguousarray(items[order]),
            np.ascontiguousarray(np.vstack([p.params for p in parts])[order], dtype=float),
            np.ascontiguousarray(np.vstack([p.shapes for p in parts]).reshape(-1, 8), dtype=float),
            np.array(sorted(places), dtype=np.int64),
            np.vstack(gint).astype(np.int64) if gint else np.zeros((0, 3), dtype=np.int64),
            np.ascontiguousarray(np.vstack(gfloat)) if gfloat else np.zeros((0, 12)),
            np.ascontiguousarray(np.vstack(glever)) if glever else np.zeros((0, nv)))
