"""Saliency: the mismatch of top-down and bottom-up activity, felt by the dynamics, and its effect on b.

Within one input (:func:`local_saliency`), a layer-1 map that senses is salient where its relaxed
top-down drive W_hub,prop h and its bottom-up drive S_prop disagree on a neuron that either of them
claims (a heard word whose dyads anticipate a shape that is not seen, a seen colour the word heard does
not name), or where its stimulus is new (no neuron codes it: 1 - max S_prop). The provincial hub is
salient where a neuron's relaxed activity departs from the drive its sensed inputs alone give it (the
dual dyad of a seen sphere and a heard "container" is half driven bottom up, and fully active after the
top-down loop), or when no hub neuron codes the input. Nothing here reads what a word names: only the
relaxed activities and the binary connectivity the dynamics use. Between two inputs (:func:`compare`), a
map is salient where their activities disagree on a neuron that either of them claims: its active
winner in a property map (one object, one property), any active neuron in the word map and the hub.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from pmp_schema.concepts.dynamics import Relaxed, Wiring
from pmp_schema.concepts.state import ACTIVE, MAPS, PROPERTY_MAPS, State, Verdict
from pmp_schema.jit import kernel


@kernel
def _terms(s, top_down, h, sensed, bounds, map_live, hub_live, up_ptr, up_idx, deg_h, active):
    """The mismatches that make local saliency, visiting only neurons that can claim activity.

    A map neuron claims when its bottom-up drive S or its top-down drive reaches ``active``; outside
    the live set both are below :data:`~pmp_schema.concepts.dynamics.EPS` and 0, so only live neurons
    are compared. A provincial neuron is compared when its relaxed activity or its drive from sensed
    maps reaches ``active``, and only if a sensed map feeds it.

    Args:
        s: S_prop of every layer-1 neuron.
        top_down: relaxed top-down drive of every layer-1 neuron.
        h: relaxed provincial-hub activity.
        sensed: whether each layer-1 neuron's map has a sensory stream.
        bounds: first neuron of every layer-1 map, then the end of the last, shape (maps + 1,).
        map_live: the stepped layer-1 neurons (sorted).
        hub_live: the stepped provincial neurons.
        up_ptr: CSR row pointers of W_prop,hub.
        up_idx: CSR column indices of W_prop,hub.
        deg_h: inputs of every provincial neuron.
        active: activity from which a neuron claims (:data:`~pmp_schema.concepts.state.ACTIVE`).

    Returns:
        (per map: largest |S - top-down| over claimed neurons (0 if none), per map: largest S (-1 for
        an empty map), hub: largest |sensed drive - h| over claimed neurons, hub: largest h over bound
        neurons (-1 if none is bound)).

    """
    n_maps = bounds.shape[0] - 1
    mismatch = np.zeros(n_maps)
    peak = np.full(n_maps, -1.0)
    for m in range(n_maps):
        for i in range(bounds[m], bounds[m + 1]):
            if s[i] > peak[m]:
                peak[m] = s[i]
    m = 0
    for i in map_live:
        while i >= bounds[m + 1]:
            m += 1
        if s[i] >= active or top_down[i] >= active:
            d = abs(s[i] - top_down[i])
            if d > mismatch[m]:
                mismatch[m] = d
    nh = h.shape[0]
    on = np.zeros(nh, dtype=np.bool_)
    for k in hub_live:
        on[k] = True
    hub_mismatch = 0.0
    hub_peak = -1.0
    for k in range(nh):
        if deg_h[k] > 0 and h[k] > hub_peak:
            hub_peak = h[k]
        if not (on[k] or h[k] >= active):
            continue
        acc, n = 0.0, 0
        for p in range(up_ptr[k], up_ptr[k + 1]):
            i = up_idx[p]
            if sensed[i]:
                acc += s[i]
                n += 1
        if n == 0:
            continue
        ff = acc / n
        if ff >= active or h[k] >= active:
            d = abs(ff - h[k])
            if d > hub_mismatch:
                hub_mismatch = d
    return mismatch, peak, hub_mismatch, hub_peak


def local_saliency(relaxed: Relaxed, wiring: Wiring, s: np.ndarray, sensed: frozenset[str]) -> dict[str, float]:
    """Local saliency of every map in :data:`MAPS`, each in [0, 1].

    Args:
        relaxed: the relaxation at the b it ran with.
        wiring: the connectivity it ran on.
        s: S_prop of every layer-1 neuron (0 where nothing is sensed).
        sensed: the layer-1 maps that had a sensory stream.

    """
    sal = dict.fromkeys(MAPS, 0.0)
    if not sensed:
        return sal
    mask = np.zeros(wiring.n_maps, dtype=np.bool_)
    for m in sensed:
        mask[slice(*wiring.offsets[m])] = True
    mismatch, peak, hub_mismatch, hub_peak = _terms(
        s, relaxed.top_down, relaxed.h, mask, wiring.bounds, relaxed.live[0], relaxed.live[1], *wiring.up,
        wiring.deg_h, ACTIVE,
    )
    for k, m in enumerate(wiring.offsets):
        if m in sensed:
            novelty = 1.0 - float(peak[k]) if peak[k] >= 0.0 else 1.0
            sal[m] = max(novelty, float(mismatch[k]))
    sal["hub"] = max(float(hub_mismatch), 1.0 - float(hub_peak) if hub_peak >= 0.0 else 1.0)
    return sal


def bifurcation(global_saliency: float, *, rest: float, scale: float = 2.4) -> float:
    """Return the bifurcation parameter after an input: b = rest * exp(-global saliency / scale).

    Greater global saliency, smaller b: the network switches from endogenous simulation to attending
    to the world and learning. The scale (in units of saliency) is such that a familiar object seen
    without its words (each of its four property maps about 0.15 short of completion: a global
    saliency of about 0.6) keeps b near rest, while one contradicted map or more (global saliency
    >= 1.7) brings b under half of it. It is 0.4 per map summed (six, with the two size maps).
    """
    return float(rest * np.exp(-global_saliency / scale))


def _winner(a: np.ndarray) -> np.ndarray:
    """The map's winner, if it is active, as a mask."""
    out = np.zeros(a.shape[0], dtype=np.bool_)
    if a.size and a.max() >= ACTIVE:
        out[int(np.argmax(a))] = True
    return out


def _claiming(n: int, members: Mapping[int, Sequence[tuple[str, int]]], winners: Mapping[str, set[int]],
              unsensed: frozenset[str]) -> np.ndarray:
    """Provincial neurons with a claimed input (a word, or a winner of a property map) and none unsensed.

    A neuron bound to a map the observation did not sense (a dyad of a word that was only recalled) is
    driven there by recall alone, so it is no evidence either way, as the unsensed map itself is not.
    """
    out = np.zeros(n, dtype=np.bool_)
    for k, inputs in members.items():
        if k < n and not any(src in unsensed for src, _ in inputs) and any(
                src not in winners or i in winners[src] for src, i in inputs):
            out[k] = True
    return out


def _pad(a: np.ndarray, n: int) -> np.ndarray:
    return np.concatenate([a, np.zeros(n - a.shape[0])]) if a.shape[0] < n else a


def compare(expected: State, observed: State, *, threshold: float,
            hub_members: Mapping[int, Sequence[tuple[str, int]]] | None = None) -> Verdict:
    """Check an anticipation (e.g. from ``imagine``) against an observation (e.g. from ``perceive``).

    The two states come from :meth:`~pmp_schema.concepts.network.ConceptNetwork.imagine` and
    :meth:`~pmp_schema.concepts.network.ConceptNetwork.perceive`.

    A layer-1 map is compared only if the observation sensed it: a word the observer merely recalls is
    not evidence against the words of a goal, and a size that was not seen cannot contradict one. The
    provincial hub is always compared; it integrates the maps, so it registers any of their mismatches.

    Args:
        expected: the anticipated state.
        observed: the state driven by the senses.
        threshold: saliency at and above which a map is mismatched.
        hub_members: provincial neuron -> its inputs (map, neuron); when given, a provincial neuron claims
            only if one of its inputs is claimed (a word, or a property map's winner in either state),
            so that the graded tail of a property map does not reach the hub as a claim, and none of its
            inputs is a map the observation did not sense: a seen object's dyads with the words it merely
            recalls are half driven by recall (a novel composition recalls its words weakly, as no object
            neuron completes them), which is no mismatch of what was seen.

    Returns:
        the :class:`Verdict`.

    """
    sal = dict.fromkeys(MAPS, 0.0)
    unsensed = frozenset(m for m in MAPS if m != "hub" and m not in observed.sensed)
    winners = {m: {int(np.argmax(st.activity[m])) for st in (expected, observed)
                   if st.activity[m].size and st.activity[m].max() >= ACTIVE} for m in PROPERTY_MAPS}
    for m in MAPS:
        if m != "hub" and m not in observed.sensed:
            continue
        a, o = expected.activity[m], observed.activity[m]
        n = max(a.shape[0], o.shape[0])
        a, o = _pad(a, n), _pad(o, n)
        # Only neurons active in either state count: the graded tails of similar stimuli are not a claim.
        # A property map codes one object's property by its winner, so there only the winners claim: a
        # real 7 cm torus also activates the 6 cm cone's size neuron (0.67), which is not a claim of size.
        claimed = _winner(a) | _winner(o) if m in PROPERTY_MAPS else (a >= ACTIVE) | (o >= ACTIVE)
        if m == "hub" and hub_members is not None:
            claimed &= _claiming(n, hub_members, winners, unsensed)
        if claimed.any():
            sal[m] = float(np.max(np.abs(a - o)[claimed]))
    mismatched = tuple(m for m in MAPS if sal[m] >= threshold)
    return Verdict(
        saliency=sal, global_saliency=float(sum(sal.values())), resonant=not mismatched, mismatched=mismatched
    )
