"""The assembly's virtual and real actions, like the paper's Fig. 10: simulated and executed effector paths."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

_EFFECTOR_COLOURS = {"r_hand": "tab:red", "l_hand": "tab:blue"}


def plot_assembly(outcome: Any, path: str | Path, *, start: dict[str, np.ndarray] | None = None,
                  end: dict[str, np.ndarray] | None = None, title: str | None = None) -> Path:
    """Top view (x, y) and side view (y, z) of every virtual action (dashed, numbered) and real one (yellow).

    Args:
        outcome: an :class:`~pmp_schema.reasoning.Outcome` (its virtual and real actions are drawn).
        path: the PNG to write.
        start: object name -> centre before acting (m), drawn as hollow squares.
        end: object name -> centre afterwards (m), drawn as filled squares.
        title: the figure's title.

    Returns:
        The path written.

    """
    fig, (top, side) = plt.subplots(1, 2, figsize=(12, 5.5))
    for i, va in enumerate(outcome.virtual_actions):
        if len(va.path) == 0:
            continue
        c = _EFFECTOR_COLOURS.get(va.effector, "tab:gray")
        style = "--" if va.feasible else ":"
        for ax, (a, b) in ((top, (1, 0)), (side, (1, 2))):
            ax.plot(va.path[:, a], va.path[:, b], style, color=c, lw=1.2, alpha=0.8)
            ax.annotate(str(i + 1), (va.path[-1, a], va.path[-1, b]), fontsize=8, color=c)
        if len(va.predicted_path):
            top.plot(va.predicted_path[:, 1], va.predicted_path[:, 0], "-", color="tab:purple", lw=2,
                     label="predicted body path (pushing network)")
    labelled = False
    for act in outcome.real_actions:
        if len(act.commanded) < 2:
            continue
        for ax, (a, b) in ((top, (1, 0)), (side, (1, 2))):
            ax.plot(act.commanded[:, a], act.commanded[:, b], "-", color="gold", lw=2.5, alpha=0.9,
                    label=None if labelled else "real actions")
            labelled = True
    for marks, face in ((start or {}, "none"), (end or {}, "k")):
        for name, p in marks.items():
            top.scatter([p[1]], [p[0]], marker="s", s=120, facecolors=face, edgecolors="k")
            top.annotate(name, (p[1], p[0]), textcoords="offset points", xytext=(6, 6), fontsize=8)
    top.set_xlabel("y (m, robot's right)")
    top.set_ylabel("x (m, in front of the robot is negative)")
    top.invert_yaxis()
    top.set_aspect("equal", adjustable="datalim")
    top.set_title("top view: virtual actions (dashed, numbered; dotted = infeasible) and real ones")
    side.set_xlabel("y (m)")
    side.set_ylabel("z (m)")
    side.set_title("side view")
    top.plot([], [], "--", color="tab:red", label="right hand (simulated)")
    top.plot([], [], "--", color="tab:blue", label="left hand (simulated)")
    top.legend(fontsize=7, loc="best")
    fig.suptitle(title or "assembly through embodied simulation")
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
