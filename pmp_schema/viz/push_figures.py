"""Figures of goal-directed pushing like the paper's Fig. 9, one column per object.

Top: direction-neuron activity over the plan; bottom: the virtual trajectory and the predicted object path.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from pmp_schema.actions.directions import N_DIRECTIONS, PREFERRED
from pmp_schema.actions.planning import PushPlan
from pmp_schema.errors import InvalidParameterError
from pmp_schema.files import write_figure


def plot_push_plans(
    plans: Mapping[str, PushPlan],
    path: str | Path,
    *,
    executed: Mapping[str, np.ndarray] | None = None,
    title: str | None = None,
    dpi: int = 110,
) -> Path:
    """Draw Fig. 9-like panels for several objects' push plans and write them as a PNG.

    Args:
        plans: object label -> its plan (same goal for a comparison, as in the paper).
        path: the PNG to write.
        executed: object label -> (N, 3) perceived object positions in the world (m), drawn if given.
        title: the figure's title.
        dpi: resolution.

    Returns:
        The path written.

    Raises:
        InvalidParameterError: no plans.

    """
    if not plans:
        raise InvalidParameterError("plot_push_plans needs at least one plan")
    n = len(plans)
    fig = Figure(figsize=(4.4 * n, 8.0), layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(2, n, height_ratios=(1, 2.2))
    labels = [f"{np.degrees(a):.0f}" for a in PREFERRED]
    for c, (name, plan) in enumerate(plans.items()):
        top = fig.add_subplot(grid[0, c])
        act = plan.direction_activity.T if plan.iterations else np.zeros((N_DIRECTIONS, 1))
        im = top.imshow(act, aspect="auto", origin="lower", cmap="viridis", vmin=0, vmax=1,
                        interpolation="nearest")
        top.set_yticks(range(N_DIRECTIONS), labels)
        top.set_xlabel("iteration")
        top.set_ylabel("direction neuron (deg)")
        top.set_title(f"{name}: P = {100 * plan.mobility:.1f} cm / unit push", fontsize=10)
        fig.colorbar(im, ax=top, fraction=0.05, pad=0.02, label="activity")
        ax = fig.add_subplot(grid[1, c])
        vt, xp = plan.virtual_trajectory, plan.predicted_path
        ax.plot(vt[:, 1], vt[:, 0], "o-", color="tab:green", ms=3, lw=1,
                label=f"virtual trajectory ({100 * plan.virtual_length:.1f} cm)")
        ax.plot(xp[:, 1], xp[:, 0], "o-", color="tab:red", ms=3, lw=1,
                label=f"predicted object ({100 * plan.predicted_length:.1f} cm)")
        if executed is not None and name in executed:
            real = np.asarray(executed[name])
            ax.plot(real[:, 1], real[:, 0], "s--", color="tab:blue", ms=4, lw=1, label="object in the world")
        ax.plot(vt[0, 1], vt[0, 0], "k^", ms=8, label="start")
        ax.plot(plan.goal[1], plan.goal[0], "k*", ms=12, label="goal", zorder=5)
        ax.set_xlabel("y (m, robot's right)")
        ax.set_ylabel("x (m, backward)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
        # Below the panel, so that it hides neither the paths nor the goal.
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, frameon=False)
    if title:
        fig.suptitle(title)
    out = write_figure(fig, path, dpi=dpi)
    return out
