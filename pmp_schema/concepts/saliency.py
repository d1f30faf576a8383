"""Saliency: novelty, cross-modal contradictions, and mismatches of anticipation against observation.

Within one input, a map is salient when its stimulus is new (no neuron codes it: 1 - best activity) or
when the teacher's words contradict the senses: a heard word anticipates, through its provincial-hub
neurons, a colour, shape or size other than the one sensed. The provincial hub is salient when a heard
word finds none of its bound properties in the senses, or when no hub neuron codes the input at all.
Between two inputs (:func:`compare`), a map is salient where their activities disagree on a neuron that
is active in at least one of them.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from pmp_schema.concepts.hubs import Hub
from pmp_schema.concepts.state import ACTIVE, MAPS, PROPERTY_MAPS, State, Verdict


def _named(provincial: Hub, word_map: str) -> dict[int, dict[str, list[int]]]:
    """For every word neuron bound in the hub: the neurons of each property map that it names."""
    out: dict[int, dict[str, list[int]]] = {}
    for members in provincial.members.values():
        words = [i for s, i in members if s == word_map]
        props = [(s, i) for s, i in members if s != word_map]
        for j in words:
            for s, i in props:
                out.setdefault(j, {}).setdefault(s, []).append(i)
    return out


def state_saliency(
    sensory: Mapping[str, np.ndarray], h: np.ndarray, provincial: Hub, *, word_map: str = "word"
) -> dict[str, float]:
    """Local saliency of every map in :data:`MAPS`, each in [0, 1].

    Args:
        sensory: S_prop of each map that had a sensory stream.
        h: final provincial-hub activity.
        provincial: the provincial hub (its bindings say what each word names).
        word_map: name of the word map.

    """
    sal = dict.fromkeys(MAPS, 0.0)
    for m, s in sensory.items():
        sal[m] = 1.0 - float(s.max()) if s.size else 1.0
    named = _named(provincial, word_map)
    heard = np.flatnonzero(sensory[word_map] >= ACTIVE) if word_map in sensory else np.array([], int)
    hub_conflict = 0.0
    for m in PROPERTY_MAPS:
        if m not in sensory:
            continue
        s = sensory[m]
        anticipated = np.zeros_like(s)
        said = False
        for j in heard:
            for i in named.get(int(j), {}).get(m, []):
                anticipated[i] = max(anticipated[i], float(sensory[word_map][j]))
                said = True
        claimed = (s >= ACTIVE) | (anticipated >= ACTIVE)
        if said and claimed.any():
            sal[m] = max(sal[m], float(np.max(np.abs(s - anticipated)[claimed])))
    for j in heard:
        found = [
            max(float(sensory[m][i]) for i in idx) for m, idx in named.get(int(j), {}).items() if m in sensory
        ]
        if found:
            # A word is the conjunction of the properties it names: it is missing if any of them is.
            miss = 1.0 - min(found)
            sal[word_map] = max(sal[word_map], miss)
            hub_conflict = max(hub_conflict, miss)
    bound = np.zeros(h.shape[0], dtype=bool)
    bound[list(provincial.members)] = True
    novelty = 1.0 - float(h[bound].max()) if bound.any() else 1.0
    sal["hub"] = max(hub_conflict, novelty if sensory else 0.0)
    return sal


def bifurcation(global_saliency: float, *, rest: float, scale: float = 1.0) -> float:
    """Return the bifurcation parameter after an input: b = rest * exp(-global saliency / scale).

    Greater global saliency, smaller b: the network switches from endogenous simulation to attending
    to the world and learning.
    """
    return float(rest * np.exp(-global_saliency / scale))


def _pad(a: np.ndarray, n: int) -> np.ndarray:
    return np.concatenate([a, np.zeros(n - a.shape[0])]) if a.shape[0] < n else a


def compare(expected: State, observed: State, *, threshold: float) -> Verdict:
    """Check an anticipation (e.g. from :meth:`imagine`) against an observation (e.g. from :meth:`perceive`).

    A layer-1 map is compared only if the observation sensed it: a word the observer merely recalls is
    not evidence against the words of a goal, and a size that was not seen cannot contradict one. The
    provincial hub is always compared; it integrates the maps, so it registers any of their mismatches.

    Args:
        expected: the anticipated state.
        observed: the state driven by the senses.
        threshold: saliency at and above which a map is mismatched.

    Returns:
        the :class:`Verdict`.

    """
    sal = dict.fromkeys(MAPS, 0.0)
    for m in MAPS:
        if m != "hub" and m not in observed.sensed:
            continue
        a, o = expected.activity[m], observed.activity[m]
        n = max(a.shape[0], o.shape[0])
        a, o = _pad(a, n), _pad(o, n)
        # Only neurons active in either state count: the graded tails of similar stimuli are not a claim.
        claimed = (a >= ACTIVE) | (o >= ACTIVE)
        if claimed.any():
            sal[m] = float(np.max(np.abs(a - o)[claimed]))
    mismatched = tuple(m for m in MAPS if sal[m] >= threshold)
    return Verdict(
        saliency=sal, global_saliency=float(sum(sal.values())), resonant=not mismatched, mismatched=mismatched
    )
