"""The assembly's virtual and real actions, like the paper's Fig. 10: simulated and executed effector paths."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from pmp_schema.files import write_figure  # noqa: E402

_EFFECTOR_COLOURS = {"r_hand": "tab:red", "l_hand": "tab:blue"}


def plot_assembly(outcome: Any, path: str | Path, *, start: dict[str, np.ndarray] | None = None,
                  end: dict[str, np.ndarray] | None = None, title: str | None = None) -> Path:
    """Top view (x, y) and side view (y, z) of every virtual action (dashed, numbered) and real one (gold).

    The key sits below both views, so that it hides no path.

    Args:
        outcome: an :class:`~pmp_schema.reasoning.Outcome` (its virtual and real actions are drawn).
        path: the PNG to write.
        start: object name -> centre before acting (m), drawn as hollow squares.
        end: object name -> centre afterwards (m), drawn as filled squares.
        title: the figure's title.

    Returns:
        The path written.

    """
    fig, (top, side) = plt.subplots(1, 2, figsize=(13, 6.2))
    views = ((top, (1, 0)), (side, (1, 2)))
    numbers: dict[tuple[int, int, int], list[str]] = {}
    for i, va in enumerate(outcome.virtual_actions):
        if len(va.path) == 0:
            continue
        c = _EFFECTOR_COLOURS.get(va.effector, "tab:gray")
        for k, (ax, (a, b)) in enumerate(views):
            ax.plot(va.path[:, a], va.path[:, b], "--" if va.feasible else ":", color=c, lw=1.2, alpha=0.8)
            # Actions that end at the same place share one label ("5, 6") instead of overprinting.
            numbers.setdefault((k, round(va.path[-1, a] / 0.01), round(va.path[-1, b] / 0.01)), []).append(str(i + 1))
        if len(va.predicted_path):
            top.plot(va.predicted_path[:, 1], va.predicted_path[:, 0], "-.", color="tab:purple", lw=2.2, zorder=6,
                     marker="o", ms=3)
    for (k, ya, yb), labels in numbers.items():
        views[k][0].annotate(", ".join(labels), (ya * 0.01, yb * 0.01), textcoords="offset points", xytext=(4, 4),
                             fontsize=8, color="0.15", zorder=7)
    for act in outcome.real_actions:
        if len(act.commanded) < 2:
            continue
        for ax, (a, b) in views:
            ax.plot(act.commanded[:, a], act.commanded[:, b], "-", color="gold", lw=3, alpha=0.75, zorder=2)
    for marks, face in ((start or {}, "none"), (end or {}, "k")):
        for name, p in marks.items():
            top.scatter([p[1]], [p[0]], marker="s", s=120, facecolors=face, edgecolors="k", zorder=8)
            top.annotate(name, (p[1], p[0]), textcoords="offset points", xytext=(6, -12), fontsize=8)
    top.set_xlabel("y (m, robot's right)")
    top.set_ylabel("x (m; in front of the robot is negative)")
    top.invert_yaxis()
    top.set_aspect("equal", adjustable="datalim")
    top.set_title("top view (numbers: virtual actions, in the order simulated)", fontsize=10)
    side.set_xlabel("y (m, robot's right)")
    side.set_ylabel("z (m, up)")
    side.set_title("side view", fontsize=10)
    for ax in (top, side):
        ax.grid(alpha=0.3)
    handles = [Line2D([], [], ls="--", color="tab:red", label="right hand, simulated (feasible)"),
               Line2D([], [], ls="--", color="tab:blue", label="left hand, simulated (feasible)"),
               Line2D([], [], ls=":", color="0.3", label="simulated, infeasible"),
               Line2D([], [], ls="-.", marker="o", ms=3, color="tab:purple", lw=2,
                      label="predicted body path (pushing network)"),
               Line2D([], [], color="gold", lw=3, label="real actions (commanded)"),
               Line2D([], [], ls="", marker="s", mfc="none", mec="k", ms=9, label="object before acting"),
               Line2D([], [], ls="", marker="s", mfc="k", mec="k", ms=9, label="object afterwards")]
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle(title or "assembly through embodied simulation")
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    out = write_figure(fig, path, dpi=110)
    plt.close(fig)
    return out
