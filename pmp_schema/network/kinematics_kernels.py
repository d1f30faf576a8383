"""Compiled forward kinematics and frame Jacobians over a kinematic program's arrays.

Every function writes into arrays its caller allocated once, so that a compiled relaxation step can
call them in its loop without returning to Python. The arrays are those of
:class:`pmp_schema.network.kinematics.KinematicProgram` (``parents``, ``types``, ``axes``,
``joint_rotation``, ``joint_translation``, ``idx_q``, ``idx_v``, ``frame_joint``, ``frame_rotation``,
``frame_translation``); joint 0 is the root ("universe"), placed at the identity.
"""

from __future__ import annotations

import numpy as np

from pmp_schema.jit import kernel

#: Joint type codes of the program: the root, a revolute joint about ``axes[j]``, a prismatic one along it.
FIXED, REVOLUTE, PRISMATIC = 0, 1, 2


@kernel(inline=True)
def _mul33(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    # Explicit loops: for 3x3 blocks a BLAS call costs more than the product; inlined, as the call
    # with its three array views cost as much again (0.3 of a 1 us evaluation of the iCub's arm).
    for i in range(3):
        for k in range(3):
            out[i, k] = a[i, 0] * b[0, k] + a[i, 1] * b[1, k] + a[i, 2] * b[2, k]


# The three kernels are inlined into their callers (numba's IR inlining): a call that passes a dozen
# arrays costs as much as placing the joints of an arm.
@kernel(inline=True)
def joint_forward_kinematics(
    parents: np.ndarray, types: np.ndarray, axes: np.ndarray, joint_rotation: np.ndarray,
    joint_translation: np.ndarray, idx_q: np.ndarray, joints: np.ndarray, q: np.ndarray, rotation: np.ndarray,
    translation: np.ndarray,
) -> None:
    """Placements of the given joints in the root frame at ``q``, as Pinocchio's ``forwardKinematics``.

    Args:
        parents: (njoints,) parent joint of each joint.
        types: (njoints,) FIXED, REVOLUTE or PRISMATIC.
        axes: (njoints, 3) unit joint axes in the joint frame.
        joint_rotation: (njoints, 3, 3) joint placements' rotations in the parent joint.
        joint_translation: (njoints, 3) joint placements' translations in the parent joint (m).
        idx_q: (njoints,) index of each joint's coordinate in q.
        joints: the joints to place, ascending and closed under parents (e.g. the support of some
            frames, or 1 .. njoints - 1 for all); the others' outputs are left as they were.
        q: configuration (rad or m per coordinate).
        rotation: (njoints, 3, 3) output, the joints' orientations in the root frame.
        translation: (njoints, 3) output, the joints' origins in the root frame (m).

    """
    # Element by element, without the views of the joints' 3x3 blocks: creating (and counting the
    # references of) five views per joint cost as much as the arithmetic itself.
    for i in range(3):
        for k in range(3):
            rotation[0, i, k] = 1.0 if i == k else 0.0
        translation[0, i] = 0.0
    for m in range(joints.shape[0]):
        j = joints[m]
        p = parents[j]
        t0, t1, t2 = joint_translation[j, 0], joint_translation[j, 1], joint_translation[j, 2]
        for i in range(3):
            translation[j, i] = (translation[p, i] + rotation[p, i, 0] * t0 + rotation[p, i, 1] * t1
                                 + rotation[p, i, 2] * t2)
        t = types[j]
        if t == REVOLUTE:
            # Rodrigues' formula, as Pinocchio's revolute joints compute it: c I + s [a]x + (1 - c) a a^T
            c, s = np.cos(q[idx_q[j]]), np.sin(q[idx_q[j]])
            x, y, z = axes[j, 0], axes[j, 1], axes[j, 2]
            v = 1.0 - c
            r00, r01, r02 = c + v * x * x, v * x * y - s * z, v * x * z + s * y
            r10, r11, r12 = v * x * y + s * z, c + v * y * y, v * y * z - s * x
            r20, r21, r22 = v * x * z - s * y, v * y * z + s * x, c + v * z * z
            for i in range(3):  # (parent rotation . placement rotation) . joint rotation
                p0, p1, p2 = rotation[p, i, 0], rotation[p, i, 1], rotation[p, i, 2]
                m0 = p0 * joint_rotation[j, 0, 0] + p1 * joint_rotation[j, 1, 0] + p2 * joint_rotation[j, 2, 0]
                m1 = p0 * joint_rotation[j, 0, 1] + p1 * joint_rotation[j, 1, 1] + p2 * joint_rotation[j, 2, 1]
                m2 = p0 * joint_rotation[j, 0, 2] + p1 * joint_rotation[j, 1, 2] + p2 * joint_rotation[j, 2, 2]
                rotation[j, i, 0] = m0 * r00 + m1 * r10 + m2 * r20
                rotation[j, i, 1] = m0 * r01 + m1 * r11 + m2 * r21
                rotation[j, i, 2] = m0 * r02 + m1 * r12 + m2 * r22
            continue
        for i in range(3):
            p0, p1, p2 = rotation[p, i, 0], rotation[p, i, 1], rotation[p, i, 2]
            for k in range(3):
                rotation[j, i, k] = (p0 * joint_rotation[j, 0, k] + p1 * joint_rotation[j, 1, k]
                                     + p2 * joint_rotation[j, 2, k])
        if t == PRISMATIC:
            d = q[idx_q[j]]
            for i in range(3):
                translation[j, i] += d * (rotation[j, i, 0] * axes[j, 0] + rotation[j, i, 1] * axes[j, 1]
                                          + rotation[j, i, 2] * axes[j, 2])


@kernel(inline=True)
def frame_forward_kinematics(
    frame_joint: np.ndarray, frame_rotation: np.ndarray, frame_translation: np.ndarray, frames: np.ndarray,
    joint_rotation_world: np.ndarray, joint_translation_world: np.ndarray, rotation: np.ndarray,
    translation: np.ndarray,
) -> None:
    """Placements of the given frames in the root frame, from the joints' placements.

    Args:
        frame_joint: (nframes,) the joint carrying each frame.
        frame_rotation: (nframes, 3, 3) frame placements' rotations in their joint.
        frame_translation: (nframes, 3) frame placements' translations in their joint (m).
        frames: indices of the frames wanted (Pinocchio frame ids).
        joint_rotation_world: output ``rotation`` of :func:`joint_forward_kinematics`.
        joint_translation_world: output ``translation`` of :func:`joint_forward_kinematics` (m).
        rotation: (len(frames), 3, 3) output.
        translation: (len(frames), 3) output (m).

    """
    for k in range(frames.shape[0]):
        f = frames[k]
        j = frame_joint[f]
        jr = joint_rotation_world[j]
        ft = frame_translation[f]
        _mul33(jr, frame_rotation[f], rotation[k])
        for i in range(3):
            translation[k, i] = joint_translation_world[j, i] + jr[i, 0] * ft[0] + jr[i, 1] * ft[1] + jr[i, 2] * ft[2]


@kernel(inline=True)
def frame_jacobians(
    parents: np.ndarray, types: np.ndarray, axes: np.ndarray, idx_v: np.ndarray, frame_joint: np.ndarray,
    frames: np.ndarray, joint_rotation_world: np.ndarray, joint_translation_world: np.ndarray,
    frame_translation_world: np.ndarray, jacobian: np.ndarray,
) -> None:
    """Frame Jacobians in LOCAL_WORLD_ALIGNED: rows 0-2 the frame origin's velocity, 3-5 the angular one.

    Args:
        parents: (njoints,) parent joint of each joint.
        types: (njoints,) FIXED, REVOLUTE or PRISMATIC.
        axes: (njoints, 3) unit joint axes in the joint frame.
        idx_v: (njoints,) index of each joint's velocity coordinate (the Jacobian's column).
        frame_joint: (nframes,) the joint carrying each frame.
        frames: indices of the frames wanted (Pinocchio frame ids).
        joint_rotation_world: output ``rotation`` of :func:`joint_forward_kinematics`.
        joint_translation_world: output ``translation`` of :func:`joint_forward_kinematics` (m).
        frame_translation_world: (len(frames), 3) frame origins, output of :func:`frame_forward_kinematics` (m).
        jacobian: (len(frames), 6, nv) output, zero outside each frame's supporting joints (m/rad, 1).

    """
    for k in range(frames.shape[0]):
        jac = jacobian[k]
        jac[:] = 0.0
        pf = frame_translation_world[k]
        j = frame_joint[frames[k]]
        while j > 0:
            t = types[j]
            if t != FIXED:
                r = joint_rotation_world[j]
                a = axes[j]
                w0 = r[0, 0] * a[0] + r[0, 1] * a[1] + r[0, 2] * a[2]
                w1 = r[1, 0] * a[0] + r[1, 1] * a[1] + r[1, 2] * a[2]
                w2 = r[2, 0] * a[0] + r[2, 1] * a[1] + r[2, 2] * a[2]
                c = idx_v[j]
                if t == REVOLUTE:
                    d0 = pf[0] - joint_translation_world[j, 0]
                    d1 = pf[1] - joint_translation_world[j, 1]
                    d2 = pf[2] - joint_translation_world[j, 2]
                    jac[0, c] = w1 * d2 - w2 * d1
                    jac[1, c] = w2 * d0 - w0 * d2
                    jac[2, c] = w0 * d1 - w1 * d0
                    jac[3, c] = w0
                    jac[4, c] = w1
                    jac[5, c] = w2
                else:
                    jac[0, c] = w0
                    jac[1, c] = w1
                    jac[2, c] = w2
            j = parents[j]


@kernel
def kinematics(
    parents: np.ndarray, types: np.ndarray, axes: np.ndarray, joint_rotation: np.ndarray,
    joint_translation: np.ndarray, idx_q: np.ndarray, idx_v: np.ndarray, frame_joint: np.ndarray,
    frame_rotation: np.ndarray, frame_translation: np.ndarray, joints: np.ndarray, frames: np.ndarray, q: np.ndarray,
    out_joint_rotation: np.ndarray, out_joint_translation: np.ndarray, out_frame_rotation: np.ndarray,
    out_frame_translation: np.ndarray, out_jacobian: np.ndarray, with_jacobians: bool,
) -> None:
    """The three kernels above in one call: joints, then the frames, then (optionally) their Jacobians.

    The arguments are the program's arrays in the order of
    :attr:`pmp_schema.network.kinematics.KinematicProgram.arrays`, the joints to place (those that
    carry the frames: :attr:`~pmp_schema.network.kinematics.KinematicWorkspace.joints`), the frames, q, then the outputs
    of the three kernels (shapes as there) and whether to compute the Jacobians.
    """
    joint_forward_kinematics(parents, types, axes, joint_rotation, joint_translation, idx_q, joints, q,
                             out_joint_rotation, out_joint_translation)
    frame_forward_kinematics(frame_joint, frame_rotation, frame_translation, frames, out_joint_rotation,
                             out_joint_translation, out_frame_rotation, out_frame_translation)
    if with_jacobians:
        frame_jacobians(parents, types, axes, idx_v, frame_joint, frames, out_joint_rotation, out_joint_translation,
                        out_frame_translation, out_jacobian)
