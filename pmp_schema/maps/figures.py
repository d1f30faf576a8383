"""Figures of reachability maps: z layers coloured by a quantity where the body reaches."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pmp_schema.errors import InvalidParameterError
from pmp_schema.files import write_figure

if TYPE_CHECKING:
    from pmp_schema.maps.reachability_map import ReachabilityMap

#: Quantity -> (colorbar label with units, scale from stored units to shown ones).
QUANTITIES = {
    "manipulability": ("manipulability sqrt(det(J J^T)) (m^3)", 1.0),
    "residual": ("final residual (mm)", 1000.0),
    "limit_margin": ("joint-limit margin over the movement (fraction of range)", 1.0),
}


def _layers(m: ReachabilityMap, heights: int) -> list[int]:
    nx, ny, nz = m.grid.shape
    occupied = np.flatnonzero(m.reached.reshape(nx, ny, nz).any(axis=(0, 1)))
    pool = occupied if len(occupied) else np.arange(nz)
    picks = np.linspace(0, len(pool) - 1, min(heights, len(pool))).round().astype(int)
    return [int(pool[i]) for i in dict.fromkeys(picks)]


def plot_map(m: ReachabilityMap, path: str | Path, *, heights: int = 4, quantity: str = "manipulability") -> Path:
    """Write a figure of up to ``heights`` z layers of the map (those with reached points first).

    Reached points are coloured by ``quantity`` on one scale shared by every layer; unreached points
    are light grey; outside the grid is white.

    Args:
        m: the map.
        path: the image file to write (its suffix picks the format: .png, .pdf, .svg).
        heights: how many z layers to draw, evenly spaced over those with reached points.
        quantity: "manipulability", "residual" or "limit_margin".

    Returns:
        The path written.

    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import colors

    if quantity not in QUANTITIES:
        raise InvalidParameterError(f"quantity must be one of {list(QUANTITIES)}, got {quantity!r}")
    if not isinstance(heights, int) or heights < 1:
        raise InvalidParameterError(f"heights must be a positive integer, got {heights!r}")
    label, scale = QUANTITIES[quantity]
    values = np.where(m.reached, getattr(m, quantity) * scale, np.nan)
    finite = values[np.isfinite(values)]
    vmin, vmax = (float(finite.min()), float(finite.max())) if len(finite) else (0.0, 1.0)
    norm = colors.Normalize(vmin=vmin, vmax=vmax if vmax > vmin else vmin + 1e-12)
    layers = _layers(m, heights)
    fig, axes = plt.subplots(1, len(layers), figsize=(3.2 * len(layers) + 1.5, 3.6), squeeze=False,
                             layout="constrained")
    xs, ys, zs = m.grid.axes
    r = m.grid.resolution
    extent = (ys[0] - r / 2, ys[-1] + r / 2, xs[0] - r / 2, xs[-1] + r / 2)
    image = None
    for ax, k in zip(axes[0], layers, strict=True):
        layer = m.slice(float(zs[k]))
        ax.imshow(np.where(layer.reached, np.nan, 0.85), cmap="gray", vmin=0, vmax=1, origin="lower",
                  extent=extent, interpolation="nearest")
        shown = np.where(layer.reached, getattr(layer, quantity) * scale, np.nan)
        image = ax.imshow(shown, cmap="viridis", norm=norm, origin="lower", extent=extent, interpolation="nearest")
        ax.set_title(f"z = {layer.z:.3f} m ({100 * layer.reached.mean():.0f} % reached)", fontsize=9)
        ax.set_xlabel("y (m)")
        ax.set_ylabel("x (m)")
        ax.set_aspect("equal")
    fig.colorbar(image, ax=axes[0].tolist(), label=label, shrink=0.85)
    fig.suptitle(m.summary(), fontsize=9)
    out = write_figure(fig, path, dpi=110)
    plt.close(fig)
    return out
