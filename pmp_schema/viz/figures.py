"""Figures of rollouts (matplotlib, Agg): the four trajectories of one rollout, and effector paths."""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from pmp_schema.errors import InvalidParameterError, InvalidTypeError
from pmp_schema.files import figure_file, write_figure
from pmp_schema.network.rollout import Rollout
from pmp_schema.viz.markers import Marker

_AXIS_STYLES = {"x": "-", "y": "--", "z": ":"}
_EFFECTOR_COLORS = ("tab:red", "tab:blue", "tab:green", "tab:orange", "tab:purple")


@dataclass(frozen=True)
class RolloutFigure:
    """A figure written to disk.

    Attributes:
        path: the PNG.
        panels: the panels' titles, in reading order.
        size: width and height (pixels).

    """

    path: Path
    panels: tuple[str, ...]
    size: tuple[int, int]


def _save(fig: Figure, path: str | Path, dpi: int) -> RolloutFigure:
    # Agg canvas on the figure itself: no pyplot state, whatever backend the caller chose.
    FigureCanvasAgg(fig)
    out = write_figure(fig, path, dpi=dpi)
    w, h = fig.get_size_inches() * dpi
    panels = tuple(ax.get_title() for ax in fig.axes)
    return RolloutFigure(out, panels, (round(w), round(h)))


def _plot_joints(a_q: Axes, a_tau: Axes, rollout: Rollout) -> None:
    t = np.asarray(rollout.t)
    q, tau = np.asarray(rollout.q), np.asarray(rollout.tau)
    moved = np.ptp(q, axis=0) > 1e-4 if len(t) else np.zeros(q.shape[1], dtype=bool)
    colors = matplotlib.colormaps["tab20"].colors
    still_labelled = False
    for j, name in enumerate(rollout.joint_names):
        if moved[j]:
            style = dict(lw=1.2, color=colors[int(np.sum(moved[:j])) % len(colors)], label=name)
        else:
            # Joints that stayed put would bury the ones that moved under a long legend.
            style = dict(lw=0.6, color="0.75", label=None if still_labelled else "joints that did not move")
            still_labelled = True
        a_q.plot(t, q[:, j], **style)
        a_tau.plot(t, tau[:, j], **style)
    # Outside the panel, so that no curve hides under it.
    entries = int(np.sum(moved)) + int(still_labelled)
    a_q.legend(fontsize=6, ncol=1 if entries <= 14 else 2, frameon=False, loc="upper left",
               bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


def plot_rollout(rollout: Rollout, path: str | Path, *, title: str | None = None, dpi: int = 110) -> RolloutFigure:
    """Draw a rollout's four trajectories against time, one panel each, to a PNG.

    Panels: joint angles (rad), effector positions (m, with the attractor drawn thin), joint torques
    (N m) and effector forces (N); x, y, z of a point are solid, dashed and dotted lines. Legends sit
    beside the panels, so that they hide no curve.

    Args:
        rollout: the rollout to draw.
        path: the PNG to write.
        title: a title over the four panels; the rollout's summary if ``None``.
        dpi: resolution (dots per inch; the figure is 12 x 8 inches).

    Returns:
        The written figure.

    Raises:
        InvalidTypeError: ``rollout`` is not a Rollout, or ``path`` not a file name.
        MissingPathError: the folder of ``path`` does not exist.

    """
    if not isinstance(rollout, Rollout):
        raise InvalidTypeError(f"rollout must be a pmp_schema.Rollout, got {rollout!r}")
    figure_file(path)
    t = np.asarray(rollout.t)
    fig = Figure(figsize=(12, 8), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True)
    (a_q, a_x), (a_tau, a_f) = axes
    _plot_joints(a_q, a_tau, rollout)
    for k, (e, x) in enumerate(rollout.x.items()):
        color = _EFFECTOR_COLORS[k % len(_EFFECTOR_COLORS)]
        target = np.asarray(rollout.target[e])
        force = np.asarray(rollout.force[e])
        for i, (axis, style) in enumerate(_AXIS_STYLES.items()):
            a_x.plot(t, x[:, i], style, color=color, lw=1.5, label=f"{e} {axis}")
            a_x.plot(t, target[:, i], style, color=color, lw=0.6, alpha=0.6)
            a_f.plot(t, force[:, i], style, color=color, lw=1.5, label=f"{e} {axis}")
    a_x.plot([], [], "-", color="0.4", lw=0.6, alpha=0.6, label="attractor (thin)")
    for ax in (a_x, a_f):
        ax.legend(fontsize=7, frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    for ax, label, unit in ((a_q, "joint angles", "rad"), (a_x, "effector positions", "m"),
                            (a_tau, "joint torques", "N m"), (a_f, "effector forces", "N")):
        ax.set_title(label)
        ax.set_ylabel(unit)
        ax.grid(alpha=0.3)
    for ax in (a_tau, a_f):
        ax.set_xlabel("time (s)")
    fig.suptitle(title if title is not None else rollout.summary(), fontsize=10)
    return _save(fig, path, dpi)


def plot_paths(
    rollouts: Rollout | Sequence[Rollout],
    path: str | Path,
    *,
    view: str = "top",
    ghost: Collection[int] = (),
    markers: Sequence[Marker] = (),
    labels: Sequence[str] | None = None,
    title: str | None = None,
    dpi: int = 110,
) -> RolloutFigure:
    """Draw effector paths with their targets (and moving attractors) to a PNG, from above or in 3-D.

    Args:
        rollouts: one rollout or several.
        path: the PNG to write.
        view: "top" (x-y plane, root frame) or "3d".
        ghost: indices of rollouts that were only simulated (drawn thin and translucent).
        markers: obstacles or objects to draw (spheres and cylinders as circles, boxes as their extents).
        labels: one legend label per rollout; "rollout k" if ``None``.
        title: the figure's title.
        dpi: resolution (dots per inch).

    Returns:
        The written figure.

    Raises:
        InvalidParameterError: an unknown view, or labels that do not match the rollouts.

    """
    rollouts = [rollouts] if isinstance(rollouts, Rollout) else list(rollouts)
    if view not in ("top", "3d"):
        raise InvalidParameterError(f"view must be 'top' or '3d', got {view!r}")
    labels = [f"rollout {k}" for k in range(len(rollouts))] if labels is None else list(labels)
    if len(labels) != len(rollouts):
        raise InvalidParameterError(f"{len(labels)} labels for {len(rollouts)} rollouts")
    fig = Figure(figsize=(9, 6), layout="constrained")
    ax = fig.add_subplot(projection="3d" if view == "3d" else None)
    dims = 3 if view == "3d" else 2
    for k, (r, label) in enumerate(zip(rollouts, labels, strict=True)):
        faint = k in ghost
        for m, (e, x) in enumerate(r.x.items()):
            color = _EFFECTOR_COLORS[(k + m) % len(_EFFECTOR_COLORS)]
            target = np.asarray(r.target[e])
            ax.plot(*np.asarray(x)[:, :dims].T, color=color, lw=0.8 if faint else 1.8,
                    alpha=0.45 if faint else 1.0, ls="--" if faint else "-", label=f"{label}: {e}")
            ax.scatter(*target[-1, :dims], color=color, marker="x", s=50, label=f"{label}: {e} target")
            if np.max(np.linalg.norm(target - target[-1], axis=1)) > 1e-3:
                ax.plot(*target[:, :dims].T, color=color, lw=0.6, ls=":", label=f"{label}: {e} moving attractor")
    for i, marker in enumerate(markers):
        c = np.asarray(marker.centre)
        name = marker.label or f"obstacle {i + 1}"
        if view == "3d":
            ax.scatter(*c, color=marker.color, s=200 * (marker.radius or max(marker.extents)) / 0.05, alpha=0.5,
                       label=name)
        elif marker.kind == "box":
            ex, ey, _ = marker.extents
            ax.add_patch(Rectangle((c[0] - ex / 2, c[1] - ey / 2), ex, ey, color=marker.color, alpha=0.4, label=name))
        else:
            ax.add_patch(Circle((c[0], c[1]), marker.radius, color=marker.color, alpha=0.4, label=name))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if view == "3d":
        ax.set_zlabel("z (m)")
    else:
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    ax.set_title(title if title is not None else "effector paths")
    ax.legend(fontsize=7, frameon=False, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    return _save(fig, path, dpi)
