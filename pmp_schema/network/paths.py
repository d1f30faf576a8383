"""The attractor of a virtual trajectory given as points, in one compiled kernel that both engine loops call.

A moving attractor along an (N, 3) path of points traverses it at uniform speed over its duration:
piecewise linear between the points, at the first point before t = 0 and at the last after the
duration. The Python loop (:class:`~pmp_schema.network.contributions.goals.VirtualTrajectory`) and
the compiled loop (:mod:`~pmp_schema.network.engine.compiled`) both compute it here.
"""

from __future__ import annotations

import numpy as np

from pmp_schema.jit import kernel


@kernel(inline=True)
def point_at_into(points: np.ndarray, n: int, duration: float, t: float, out: np.ndarray) -> None:  # pragma: no cover
    """The attractor's position (m) at time t (s) along the first n rows of ``points``, into out (3,)."""
    s = min(max(t / duration, 0.0), 1.0) * (n - 1)
    i = min(int(s), n - 2)
    f = s - i
    for r in range(3):
        out[r] = points[i, r] + f * (points[i + 1, r] - points[i, r])


@kernel
def point_at(points: np.ndarray, duration: float, t: float) -> np.ndarray:  # pragma: no cover
    """:func:`point_at_into` a new array, over every row of ``points``: the attractor as the Python loop takes it."""
    out = np.empty(3)
    point_at_into(points, points.shape[0], duration, t, out)
    return out
