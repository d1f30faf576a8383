"""The rotation error of a wrist goal, in one compiled kernel that both engine loops call.

A wrist goal is either a full target rotation R_T of an effector frame, whose error at the frame's
rotation R is the rotation vector log(R_T R^T) (rad, root frame: the axis-angle that turns the frame
onto the goal), or an axis of the frame that must point along a direction of the root frame, whose
error is the shortest rotation that turns the axis onto the direction. The Python loop
(:class:`~pmp_schema.network.contributions.orientation.Orientation`) and the compiled loop
(:mod:`~pmp_schema.network.engine.compiled`) both compute it here, so that they agree bit for bit.
"""

from __future__ import annotations

import numpy as np

from pmp_schema.jit import kernel

#: Goal kinds of a task: a position, a full rotation, an axis along a direction.
POSITION, ROTATION, AXIS = 0, 1, 2


@kernel(inline=True)
def _log3(r00: float, r01: float, r02: float, r10: float, r11: float, r12: float, r20: float, r21: float,
          r22: float, out: np.ndarray) -> None:  # pragma: no cover
    """The rotation vector (rad) of the rotation matrix r (by entries), into out (3,): |out| in [0, pi].

    From the skew part (sin(theta) times the axis) while theta is below about 3 rad, where that is
    accurate; nearer pi, the axis comes from the symmetric part (its largest diagonal entry) and the
    skew part gives only its sign.
    """
    v0, v1, v2 = 0.5 * (r21 - r12), 0.5 * (r02 - r20), 0.5 * (r10 - r01)
    s = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    c = min(max(0.5 * (r00 + r11 + r22 - 1.0), -1.0), 1.0)
    theta = np.arctan2(s, c)
    if c > -0.99:
        f = 1.0 + s * s / 6.0 if s < 1e-8 else theta / s  # theta / sin(theta), its series at 0
        out[0], out[1], out[2] = f * v0, f * v1, f * v2
        return
    d = 1.0 - c
    if r00 >= r11 and r00 >= r22:  # the axis from the largest diagonal entry: a_i^2 = (r_ii - c) / (1 - c)
        a0 = np.sqrt(max((r00 - c) / d, 0.0))
        a1, a2 = (r01 + r10) / (2.0 * d * a0), (r02 + r20) / (2.0 * d * a0)
    elif r11 >= r22:
        a1 = np.sqrt(max((r11 - c) / d, 0.0))
        a0, a2 = (r01 + r10) / (2.0 * d * a1), (r12 + r21) / (2.0 * d * a1)
    else:
        a2 = np.sqrt(max((r22 - c) / d, 0.0))
        a0, a1 = (r02 + r20) / (2.0 * d * a2), (r12 + r21) / (2.0 * d * a2)
    n = np.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    f = (-theta if a0 * v0 + a1 * v1 + a2 * v2 < 0.0 else theta) / n
    out[0], out[1], out[2] = f * a0, f * a1, f * a2


@kernel
def log3(r: np.ndarray) -> np.ndarray:  # pragma: no cover
    """The rotation vector (rad) of the rotation matrix r (3, 3): |log3(r)| in [0, pi]."""
    out = np.empty(3)
    _log3(r[0, 0], r[0, 1], r[0, 2], r[1, 0], r[1, 1], r[1, 2], r[2, 0], r[2, 1], r[2, 2], out)
    return out


@kernel(inline=True)
def goal_error_into(kind: int, goal: np.ndarray, rotation: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
    """The rotation (rad, root frame) that takes a frame at ``rotation`` to its wrist goal, into out (3,).

    Args:
        kind: ROTATION (``goal`` is the 3 x 3 target rotation) or AXIS (``goal``'s row 0 is the
            frame's unit axis, row 1 the unit direction it must point along).
        goal: (3, 3), see ``kind``.
        rotation: (3, 3) the frame's rotation in the root frame.
        out: (3,) output.

    """
    if kind == ROTATION:
        g, r = goal, rotation  # goal . rotation^T, entry by entry
        _log3(g[0, 0] * r[0, 0] + g[0, 1] * r[0, 1] + g[0, 2] * r[0, 2],
              g[0, 0] * r[1, 0] + g[0, 1] * r[1, 1] + g[0, 2] * r[1, 2],
              g[0, 0] * r[2, 0] + g[0, 1] * r[2, 1] + g[0, 2] * r[2, 2],
              g[1, 0] * r[0, 0] + g[1, 1] * r[0, 1] + g[1, 2] * r[0, 2],
              g[1, 0] * r[1, 0] + g[1, 1] * r[1, 1] + g[1, 2] * r[1, 2],
              g[1, 0] * r[2, 0] + g[1, 1] * r[2, 1] + g[1, 2] * r[2, 2],
              g[2, 0] * r[0, 0] + g[2, 1] * r[0, 1] + g[2, 2] * r[0, 2],
              g[2, 0] * r[1, 0] + g[2, 1] * r[1, 1] + g[2, 2] * r[1, 2],
              g[2, 0] * r[2, 0] + g[2, 1] * r[2, 1] + g[2, 2] * r[2, 2], out)
        return
    r, a, d = rotation, goal[0], goal[1]  # u: the frame's axis in the root frame
    u0 = r[0, 0] * a[0] + r[0, 1] * a[1] + r[0, 2] * a[2]
    u1 = r[1, 0] * a[0] + r[1, 1] * a[1] + r[1, 2] * a[2]
    u2 = r[2, 0] * a[0] + r[2, 1] * a[1] + r[2, 2] * a[2]
    w0, w1, w2 = u1 * d[2] - u2 * d[1], u2 * d[0] - u0 * d[2], u0 * d[1] - u1 * d[0]
    s = np.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    c = u0 * d[0] + u1 * d[1] + u2 * d[2]
    if s < 1e-12:
        if c > 0.0:
            out[0] = out[1] = out[2] = 0.0
            return
        # opposite: a half turn about any axis perpendicular to the current one
        if abs(u0) < 0.9:  # u x (1, 0, 0)
            w0, w1, w2 = 0.0, u2, -u1
        else:  # u x (0, 1, 0)
            w0, w1, w2 = -u2, 0.0, u0
        s = np.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
        out[0], out[1], out[2] = np.pi * w0 / s, np.pi * w1 / s, np.pi * w2 / s
        return
    f = np.arctan2(s, c) / s
    out[0], out[1], out[2] = f * w0, f * w1, f * w2


@kernel
def goal_error(kind: int, goal: np.ndarray, rotation: np.ndarray) -> np.ndarray:  # pragma: no cover
    """:func:`goal_error_into` a new array: the error as the Python loop takes it."""
    out = np.empty(3)
    goal_error_into(kind, goal, rotation, out)
    return out
