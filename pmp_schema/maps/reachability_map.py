"""A reachability map: what the body schema says at every point of a grid, saved and loaded as .npz."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pmp_schema.errors import InvalidParameterError
from pmp_schema.maps.grids import Grid

if TYPE_CHECKING:
    from pmp_schema.robots.body import Body

_ARRAYS = ("reached", "residual", "manipulability", "limit_margin")


@dataclass(frozen=True)
class MapSlice:
    """One z layer of a map, as (nx, ny) arrays indexed [ix, iy].

    Attributes:
        z: height of the layer (m).
        x, y: the layer's coordinates along x and y (m).
        reached, residual, manipulability, limit_margin: the map's quantities on the layer.

    """

    z: float
    x: np.ndarray
    y: np.ndarray
    reached: np.ndarray
    residual: np.ndarray
    manipulability: np.ndarray
    limit_margin: np.ndarray


@dataclass(frozen=True)
class ReachabilityMap:
    """Covert reaches to every point of a grid, each from the same start.

    Attributes:
        grid: the grid (origin, resolution, shape).
        effectors: the effectors that reached together; effector e aimed at point + offsets[e].
        offsets: (E, 3) offsets of the effectors' targets from each grid point (m).
        reached: (N,) every effector reached, inside the joint limits at every sample of the movement.
        residual: (N,) the largest final distance of an effector to its target (m).
        manipulability: (N,) Yoshikawa's sqrt(det(J J^T)) of the position Jacobian at the final
            configuration, the smallest over the effectors (m^3).
        limit_margin: (N,) smallest distance of a moving joint to its nearer limit over every sample,
            as a fraction of the joint's range (0.5 at mid-range, < 0 outside); NaN if nothing moved.
        meta: how the map was made: body, duration, mode, orientation, backend, seconds (wall time)
            and cpu_seconds (processor time of the reaches, summed over the workers).

    """

    grid: Grid
    effectors: tuple[str, ...]
    offsets: np.ndarray
    reached: np.ndarray
    residual: np.ndarray
    manipulability: np.ndarray
    limit_margin: np.ndarray
    meta: dict

    @property
    def points(self) -> np.ndarray:
        """(N, 3) the grid points (m), x slowest, z fastest."""
        return self.grid.points()

    def __len__(self) -> int:
        return int(self.reached.shape[0])

    @property
    def reachable_fraction(self) -> float:
        """Share of the grid points reached."""
        return float(self.reached.mean())

    def summary(self) -> str:
        """One line: points, reachable fraction and the time the map took."""
        took = self.meta.get("seconds")
        time = f" in {took:.1f} s" if isinstance(took, int | float) else ""
        return (f"{'+'.join(self.effectors)} map of {self.meta.get('body', '?')}: {len(self)} points at "
                f"{1000 * self.grid.resolution:.0f} mm, {100 * self.reachable_fraction:.1f} % reachable{time}")

    def slice(self, z: float) -> MapSlice:
        """The layer of the grid nearest to height ``z`` (m).

        Raises:
            InvalidParameterError: ``z`` is not finite or lies outside the grid by more than half a step.

        """
        zs = self.grid.axes[2]
        if not np.isfinite(z) or z < zs[0] - self.grid.resolution / 2 or z > zs[-1] + self.grid.resolution / 2:
            raise InvalidParameterError(f"z = {z!r} m is outside the map's heights [{zs[0]:.3f}, {zs[-1]:.3f}] m")
        k = int(np.argmin(np.abs(zs - z)))
        nx, ny, nz = self.grid.shape

        def layer(a: np.ndarray) -> np.ndarray:
            return a.reshape(nx, ny, nz)[:, :, k]

        x, y, _ = self.grid.axes
        return MapSlice(float(zs[k]), x, y, *(layer(getattr(self, a)) for a in _ARRAYS))

    def plot(self, path: str | Path, *, heights: int = 4, quantity: str = "manipulability") -> Path:
        """Write a figure of ``heights`` z layers, coloured by a quantity where reached (see maps.figures)."""
        from pmp_schema.maps.figures import plot_map

        return plot_map(self, path, heights=heights, quantity=quantity)

    def page(self, body: Body, path: str | Path, *, max_points: int = 200_000) -> Path:
        """Write a meshcat page of the reached points around ``body`` (see maps.page)."""
        from pmp_schema.maps.page import map_page

        return map_page(self, body, path, max_points=max_points)

    def save(self, path: str | Path) -> Path:
        """Write the map to a .npz file atomically (the suffix is added if missing); returns the path written.

        Raises:
            MissingPathError: the directory does not exist.
            InvalidParameterError: the path is a directory or not writable.

        """
        from pmp_schema.maps import map_file

        return map_file.save(self, path)

    @classmethod
    def load(cls, path: str | Path) -> ReachabilityMap:
        """Read a map written by :meth:`save`.

        Raises:
            MissingPathError: no file at ``path``.
            CorruptStateError: not a map file, of another format, failing its checksum, or with
                content no map has (see :mod:`pmp_schema.maps.map_file`).

        """
        from pmp_schema.maps import map_file

        grid, effectors, offsets, arrays, meta = map_file.load(path)
        return cls(grid, effectors, offsets, *(arrays[k] for k in _ARRAYS), meta)
