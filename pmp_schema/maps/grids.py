"""The regular grid of target points a reachability map samples."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pmp_schema.errors import InvalidParameterError, LimitExceededError
from pmp_schema.schema import BodySchema

#: Largest grid a map accepts: beyond it a typo in the resolution would run for days.
MAX_POINTS = 5_000_000


@dataclass(frozen=True)
class Grid:
    """A box sampled every ``resolution`` metres along x, y and z.

    Attributes:
        origin: the grid's first point (m).
        resolution: spacing (m).
        shape: points along x, y and z.

    """

    origin: np.ndarray
    resolution: float
    shape: tuple[int, int, int]

    @property
    def axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The coordinates along x, y and z (m)."""
        return tuple(self.origin[i] + self.resolution * np.arange(self.shape[i]) for i in range(3))  # type: ignore

    def points(self) -> np.ndarray:
        """(nx * ny * nz, 3) points, x slowest, z fastest (m)."""
        xs, ys, zs = np.meshgrid(*self.axes, indexing="ij")
        return np.stack([xs.ravel(), ys.ravel(), zs.ravel()], axis=1)


def checked_resolution(resolution: object) -> float:
    """The grid spacing as a float, or InvalidParameterError if it is not a positive distance (m)."""
    if isinstance(resolution, bool) or not isinstance(resolution, int | float) or not np.isfinite(resolution) \
            or resolution <= 0:
        raise InvalidParameterError(f"resolution must be a positive distance (m), got {resolution!r}")
    return float(resolution)


def grid(bounds: object, resolution: float) -> Grid:
    """The grid of a box ((xmin, xmax), (ymin, ymax), (zmin, zmax)) in metres, ends included.

    Raises:
        InvalidParameterError: a resolution that is not a positive number, bounds not of shape
            (3, 2) with min <= max, or more than :data:`MAX_POINTS` points.

    """
    resolution = checked_resolution(resolution)
    try:
        b = np.asarray(bounds, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(f"bounds must be ((xmin, xmax), (ymin, ymax), (zmin, zmax)) in m, "
                                    f"got {bounds!r}") from exc
    if b.shape != (3, 2) or not np.all(np.isfinite(b)) or np.any(b[:, 1] < b[:, 0]):
        raise InvalidParameterError(f"bounds must be ((xmin, xmax), (ymin, ymax), (zmin, zmax)) in m with "
                                    f"min <= max, got {bounds!r}")
    shape = point_counts(b, resolution)
    return Grid(b[:, 0].copy(), float(resolution), shape)  # type: ignore[arg-type]


def point_counts(bounds: np.ndarray, resolution: float) -> tuple[int, int, int]:
    """Points along x, y and z of a (3, 2) box at ``resolution`` (m), checked against :data:`MAX_POINTS`.

    The count is taken in exact integer arithmetic: a product of numpy integers wraps around (a
    resolution of 1 nm over a metre gave a negative count that passed the limit).

    Raises:
        LimitExceededError: more than :data:`MAX_POINTS` points.

    """
    spans = [(float(hi) - float(lo)) / resolution for lo, hi in bounds]
    if any(not math.isfinite(s) or s >= MAX_POINTS for s in spans):  # before any count is made an integer
        count_text = "more than " + str(MAX_POINTS)
    else:
        shape = tuple(math.floor(s + 1e-9) + 1 for s in spans)
        count = math.prod(shape)
        if count <= MAX_POINTS:
            return shape  # type: ignore[return-value]
        count_text = f"{count} ({shape})"
    raise LimitExceededError(f"a grid of {count_text} points at resolution {resolution:g} m exceeds the limit "
                             f"MAX_POINTS = {MAX_POINTS}: coarsen the resolution or shrink the bounds")


def workspace_bounds(schema: BodySchema, effectors: Sequence[str], offsets: np.ndarray, *, samples: int = 2000,
                     resolution: float = 0.02, seed: int = 0) -> np.ndarray:
    """A box around every point the effectors reach in random configurations, padded by one resolution.

    For several effectors with offsets (a pair of targets around a centre point), the box holds
    the centres ``x_e - offset_e`` that any one effector reaches.

    Returns:
        (3, 2) bounds (m), snapped outward to multiples of the resolution.

    """
    body = schema.body
    rng = np.random.default_rng(seed)
    pts = []
    for _ in range(samples):
        x = schema.forward(body.random_configuration(rng))
        pts.extend(x[e] - offsets[i] for i, e in enumerate(effectors))
    arr = np.array(pts)
    lo = np.floor(arr.min(axis=0) / resolution - 1) * resolution
    hi = np.ceil(arr.max(axis=0) / resolution + 1) * resolution
    return np.stack([lo, hi], axis=1)
