"""A reachability map: what the body schema says at every point of a grid, saved and loaded as .npz."""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pmp_schema.errors import CorruptStateError, InvalidParameterError
from pmp_schema.maps.grids import Grid

if TYPE_CHECKING:
    from pmp_schema.robots.body import Body

FORMAT = "pmp_schema.reachability_map/1"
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
        """Write the map to a .npz file (the suffix is added if missing); returns the path written."""
        p = Path(path)
        if p.suffix != ".npz":
            p = p.with_name(p.name + ".npz")
        header = {"format": FORMAT, "effectors": list(self.effectors), "shape": list(self.grid.shape),
                  "resolution": self.grid.resolution, "meta": self.meta}
        np.savez_compressed(p, header=np.array(json.dumps(header)), origin=self.grid.origin, offsets=self.offsets,
                            **{a: getattr(self, a) for a in _ARRAYS})
        return p

    @classmethod
    def load(cls, path: str | Path) -> ReachabilityMap:
        """Read a map written by :meth:`save`.

        Raises:
            CorruptStateError: missing, not a map file, of another format, or with arrays of the
                wrong shape or type.

        """
        p = Path(path)
        try:
            with np.load(p, allow_pickle=False) as f:
                data = {k: f[k] for k in f.files}
        except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
            raise CorruptStateError(f"cannot read a reachability map from {str(p)!r}: {exc}") from exc
        return cls._from_arrays(data, p)

    @classmethod
    def _from_arrays(cls, data: dict[str, np.ndarray], p: Path) -> ReachabilityMap:
        missing = [k for k in ("header", "origin", "offsets", *_ARRAYS) if k not in data]
        if missing:
            raise CorruptStateError(f"{str(p)!r} is not a reachability map: it lacks {missing}")
        try:
            header = json.loads(str(data["header"]))
            fmt, effectors = header["format"], tuple(header["effectors"])
            shape, resolution = tuple(int(s) for s in header["shape"]), float(header["resolution"])
            meta = header["meta"]
        except (ValueError, KeyError, TypeError) as exc:
            raise CorruptStateError(f"{str(p)!r} has an unreadable map header: {exc}") from exc
        if fmt != FORMAT:
            raise CorruptStateError(f"{str(p)!r} is of format {fmt!r}, not {FORMAT!r}")
        n = int(np.prod(shape))
        bad = [f"{k} {data[k].shape}" for k in _ARRAYS if data[k].shape != (n,)]
        bad += [] if data["origin"].shape == (3,) else [f"origin {data['origin'].shape}"]
        bad += [] if data["offsets"].shape == (len(effectors), 3) else [f"offsets {data['offsets'].shape}"]
        if bad or len(shape) != 3 or not resolution > 0 or data["reached"].dtype != bool:
            raise CorruptStateError(f"{str(p)!r} has arrays that do not fit its grid {shape} of {n} points and "
                                    f"{len(effectors)} effectors: {bad or 'reached is not boolean'}")
        grid = Grid(np.asarray(data["origin"], dtype=float), resolution, shape)  # type: ignore[arg-type]
        return cls(grid, effectors, np.asarray(data["offsets"], dtype=float),
                   *(np.asarray(data[k]) for k in _ARRAYS), meta)
