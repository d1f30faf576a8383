"""What the normalised stiffness changes against the paper's Eq. 3: path and speed of the same reach."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from pmp_schema.files import write_figure
from pmp_schema.network.rollout import Rollout


def _chord_frame(start: np.ndarray, end: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors along the chord and across it (the direction the paper-mode path bows to)."""
    along = (end - start) / np.linalg.norm(end - start)
    helper = np.array([0.0, 0.0, 1.0]) if abs(along[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    across = helper - (helper @ along) * along
    return along, across / np.linalg.norm(across)


def plot_stiffness_modes(rollouts: dict[str, Rollout], effector: str, path: str | Path, *,
                         title: str | None = None) -> Path:
    """Draw the same reach under different stiffness modes: the path in the chord's plane, and the speed.

    Args:
        rollouts: label -> rollout of one reach (same start and target), e.g. "overt (normalised K)" and
            "paper (K = 30 N/m, Eq. 3)".
        effector: the effector drawn.
        path: the PNG to write.
        title: the figure's title.

    Returns:
        The path written.
    """
    first = next(iter(rollouts.values()))
    start, end = first.x[effector][0], first.target[effector][-1]
    along, across = _chord_frame(start, end)
    chord = float(np.linalg.norm(end - start))
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    a_path, a_speed = fig.subplots(1, 2)
    for label, r in rollouts.items():
        rel = r.x[effector] - start
        (line,) = a_path.plot(1000 * rel @ along, 1000 * rel @ across, lw=1.8, label=label)
        speed = r.speed(effector)[:-1]  # the last interval holds the terminal attractor's last millimetres
        mid = 0.5 * (r.t[1:] + r.t[:-1])[:-1]
        a_speed.plot(mid / r.duration, speed, lw=1.8, color=line.get_color(), label=label)
    a_path.plot([0, 1000 * chord], [0, 0], ":", color="0.4", lw=1, label="straight chord")
    a_path.set_xlabel("along the chord (mm)")
    a_path.set_ylabel("across the chord (mm)")
    a_path.set_aspect("equal", adjustable="datalim")
    a_path.set_title("hand path")
    a_speed.set_xlabel("t / T")
    a_speed.set_ylabel(f"{effector} speed (m/s)")
    a_speed.set_title("hand speed")
    for ax in (a_path, a_speed):
        ax.grid(alpha=0.3)
    a_path.legend(loc="upper right", fontsize=8)
    a_speed.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
    fig.suptitle(title or "the same reach with the paper's constant stiffness and the normalised one")
    out = write_figure(fig, path, dpi=110)
    return out
