"""Figures of the concept small world: map activity per case (Figs. 2 and 4) and retro-activation (Fig. 3).

Each map is drawn as the paper draws it, a square grid of neurons in order of growth, coloured by
activity; every neuron carries its index, and word neurons their words.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pmp_schema.concepts.state import ACTIVE, MAPS, State  # noqa: E402
from pmp_schema.errors import InvalidParameterError  # noqa: E402
from pmp_schema.files import write_figure  # noqa: E402

_TITLES = {
    "color": "colour", "shape": "shape", "magnitude": "size S1 (magnitude)", "proportion": "size S2 (proportion)",
    "word": "word", "hub": "provincial hub",
}


def _grid(a: np.ndarray) -> np.ndarray:
    side = max(1, math.ceil(math.sqrt(max(a.size, 1))))
    g = np.full(side * side, np.nan)
    g[: a.size] = a
    return g.reshape(side, side)


def plot_map_activity(state: State, path: str | Path, *, title: str = "") -> Path:
    """Draw the activity of every map of a state, one panel per map, and write it to ``path``.

    Args:
        state: the network state to draw.
        path: image file to write (PNG by suffix).
        title: figure title (the case, e.g. "partial cue: red").

    Returns:
        the path written.

    """
    fig, axes = plt.subplots(1, len(MAPS), figsize=(2.6 * len(MAPS) + 1.0, 3.2), layout="constrained")
    for ax, m in zip(axes, MAPS, strict=True):
        a = state.activity[m]
        g = _grid(a)
        im = ax.imshow(g, vmin=0.0, vmax=1.0, cmap="viridis")
        side = g.shape[0]
        words = state.word_labels if m == "word" else ()
        for j in range(a.size):
            # Each neuron's index (and a word neuron's word), dark on bright cells.
            text = f"{j}\n{words[j]}" if j < len(words) and words[j] else str(j)
            ax.text(j % side, j // side, text, ha="center", va="center", fontsize=6 if side < 6 else 5,
                    color="white" if a[j] < ACTIVE else "black")
        ax.set_title(f"{_TITLES[m]}\nsaliency {state.saliency[m]:.2f}", fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.colorbar(im, ax=axes, shrink=0.8, label="activity (0 to 1)")
    fig.suptitle(f"{title}  (global saliency {state.global_saliency:.2f}, b -> {state.b:.2f})", fontsize=10)
    out = write_figure(fig, path, dpi=110)
    plt.close(fig)
    return out


def plot_retroactivation(state: State, path: str | Path, *, title: str = "") -> Path:
    """Draw activity over time during a relaxation, one panel per map (the paper's Fig. 3, top).

    Each panel shows the neurons that become active; the word map's lines carry their words.

    Args:
        state: a state with its history (from perceive or imagine).
        path: image file to write.
        title: figure title.

    Returns:
        the path written.

    """
    h = state.history
    if h is None:
        raise InvalidParameterError("this state has no history to plot")
    fig, axes = plt.subplots(1, len(MAPS), figsize=(3.0 * len(MAPS), 3.4), sharey=True, layout="constrained")
    for ax, m in zip(axes, MAPS, strict=True):
        act = h.activity[m]
        shown = np.flatnonzero(act.max(axis=0) >= 0.1) if act.size else []
        for i in shown:
            label = state.word_labels[i] if m == "word" and i < len(state.word_labels) else f"neuron {i}"
            ax.plot(h.t, act[:, i], label=label)
        if len(shown):
            # Below the panel, so that it hides no curve.
            ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.25), ncol=2, frameon=False)
        ax.set_title(_TITLES[m], fontsize=9)
        ax.set_xlabel("time (units of tau)")
        ax.set_ylim(-0.02, 1.02)
    axes[0].set_ylabel("activity")
    fig.suptitle(title or "retro-activation", fontsize=10)
    out = write_figure(fig, path, dpi=110)
    plt.close(fig)
    return out
