"""Grasping as a weld: whether an effector touches an object, and the weld that keeps their relative pose."""

from __future__ import annotations

import mujoco
import numpy as np

#: Collision bits (contype, conaffinity) of an object that a robot's hand holds: it keeps colliding with
#: the table, the other objects and floating effectors, not with the robot's links, whose contacts
#: would fight the weld and turn the object in the hand.
HELD_BITS = (4, 1)
#: The objects' bits otherwise (see ``scene.SCENE_BITS``).
FREE_BITS = (1, 3)

#: Gap (m) under which an effector counts as touching an object; a resting contact in MuJoCo's soft
#: contact model leaves a sub-millimetre gap or overlap, never exactly zero.
TOUCH_TOLERANCE = 0.003


def gap(model: mujoco.MjModel, data: mujoco.MjData, geom: int, body: int, *, distmax: float = 0.05) -> float:
    """Smallest signed distance between one geom and any geom of a body (m; negative when they overlap).

    Distances beyond ``distmax`` (m) are reported as ``distmax``.
    """
    first, count = int(model.body_geomadr[body]), int(model.body_geomnum[body])
    fromto = np.zeros(6)
    gaps = (float(mujoco.mj_geomDistance(model, data, geom, g, distmax, fromto))
            for g in range(first, first + count))
    return min(gaps, default=distmax)


def set_weld_pose(model: mujoco.MjModel, data: mujoco.MjData, eq: int) -> None:
    """Make weld ``eq`` hold its two bodies in their current relative pose.

    MuJoCo's weld constrains body2's pose to equal body1's pose composed with ``relpose``, so ``relpose``
    is body2's pose in body1's frame (anchor at body2's origin).
    """
    b1, b2 = int(model.eq_obj1id[eq]), int(model.eq_obj2id[eq])
    r1 = data.xmat[b1].reshape(3, 3)
    relpos = r1.T @ (data.xpos[b2] - data.xpos[b1])
    q1inv = np.zeros(4)
    mujoco.mju_negQuat(q1inv, data.xquat[b1])
    relquat = np.zeros(4)
    mujoco.mju_mulQuat(relquat, q1inv, data.xquat[b2])
    model.eq_data[eq, 0:3] = 0.0
    model.eq_data[eq, 3:6] = relpos
    model.eq_data[eq, 6:10] = relquat
    model.eq_data[eq, 10] = 1.0


def mark_held(model: mujoco.MjModel, body: int, held: bool) -> None:
    """Set the collision bits of a body's geoms for being held by a robot's hand, or not."""
    first, count = int(model.body_geomadr[body]), int(model.body_geomnum[body])
    model.geom_contype[first:first + count], model.geom_conaffinity[first:first + count] = (
        HELD_BITS if held else FREE_BITS)
