"""Result types of the concept network: the activity of every map after a perception or an imagination."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

SIZE_MAPS = ("magnitude", "proportion")
"""The paper's two size maps: S1, magnitude (the largest extent), and S2, proportion (the largest extent
over the mean of the other two)."""

PROPERTY_MAPS = ("color", "shape", *SIZE_MAPS)
"""Layer-1 maps fed by the sensory layer."""

MAPS = (*PROPERTY_MAPS, "word", "hub")
"""Every map whose activity and saliency a :class:`State` reports ("hub" is the provincial hub)."""

ACTIVE = 0.6
"""A neuron whose activity reaches this is active (a winner, a recalled word)."""


@dataclass(frozen=True)
class History:
    """Activity over time during one relaxation of Eqs. 1-2 (for the retro-activation plot).

    Only the neurons the relaxation stepped are stored; the others were at rest throughout.

    Attributes:
        t: sample times (in units of the map time constant), shape (T,).
        b: the bifurcation parameter at each sample, shape (T,).
        recorded: per map (and "hub", "connector"): (its number of neurons, the indices of the neurons
            stored, their activity of shape (T, len(indices))).

    """

    t: np.ndarray
    b: np.ndarray
    recorded: dict[str, tuple[int, np.ndarray, np.ndarray]]

    @cached_property
    def activity(self) -> dict[str, np.ndarray]:
        """Per map, including "connector": activity of shape (T, neurons of that map)."""
        out = {}
        for m, (n, idx, samples) in self.recorded.items():
            a = np.zeros((self.t.shape[0], n))
            a[:, idx] = samples
            out[m] = a
        return out

    def extend(self, later: History) -> History:
        """This history followed by a later one over the same neurons (a later phase of one relaxation)."""
        rec = {}
        for m, (n, idx, samples) in self.recorded.items():
            n2, idx2, samples2 = later.recorded[m]
            if n2 != n or not np.array_equal(idx, idx2):
                raise ValueError(f"histories of {m!r} record different neurons")
            rec[m] = (n, idx, np.concatenate([samples, samples2]))
        return History(t=np.concatenate([self.t, later.t]), b=np.concatenate([self.b, later.b]), recorded=rec)


@dataclass(frozen=True)
class State:
    """The network after relaxing on one input.

    Attributes:
        activity: per map in :data:`MAPS`, the final activity of every neuron, in [0, 1].
        winners: per map, the most active neuron if it is active (>= :data:`ACTIVE`), else None.
        saliency: per map, in [0, 1]: the largest mismatch between the map's relaxed top-down and
            bottom-up activity, or the novelty of its stimulus (1 - best bottom-up activity).
        global_saliency: the sum of the local saliencies.
        b: the bifurcation parameter this input's global saliency asks for next: the higher the global
            saliency, the lower b (attend to the world rather than simulate).
        b_used: the bifurcation parameter the relaxation started with.
        exploring: True when b fell below the exploration threshold: the network switched to
            attention-driven exploration for the rest of this perception (Fig. 4).
        attention: the maps it then attends to, most salient first (empty when not exploring).
        sensed: the maps that had a sensory stream (the others were completed top-down).
        connector: connector-hub (object) neuron activities.
        word_labels: the word of every word-map neuron.
        steps: Euler steps of the relaxation (all phases).
        history: activity over time.

    """

    activity: dict[str, np.ndarray]
    winners: dict[str, int | None]
    saliency: dict[str, float]
    global_saliency: float
    b: float
    b_used: float
    exploring: bool
    attention: tuple[str, ...]
    sensed: frozenset[str]
    connector: np.ndarray
    word_labels: tuple[str | None, ...] = ()
    steps: int = 0
    history: History | None = field(default=None, compare=False, repr=False)

    def active(self, name: str) -> list[int]:
        """Return the indices of the active neurons of a map, most active first."""
        a = self.activity[name]
        idx = np.flatnonzero(a >= ACTIVE)
        return [int(i) for i in idx[np.argsort(-a[idx], kind="stable")]]


@dataclass(frozen=True)
class Verdict:
    """Outcome of comparing an anticipation with an observation.

    Attributes:
        saliency: per map in :data:`MAPS`, the largest disagreement between the two states, in [0, 1].
        global_saliency: the sum of the local saliencies.
        resonant: True when no map disagrees (every saliency under the threshold).
        mismatched: the maps whose saliency reaches the threshold, in :data:`MAPS` order.

    """

    saliency: dict[str, float]
    global_saliency: float
    resonant: bool
    mismatched: tuple[str, ...]
