"""Reverse inference through the pushing SOM: from an observed motion back to the object that made it.

Forward, an object's connector-hub neurons activate pushing neurons through W and predict its
displacement per unit push, P = sum A_i P_i. Backwards, an observed displacement d activates each
pushing neuron i by how well P_i explains it, and W reversed carries that activity to the connector
neurons linked to i, whose words name the object. How well P_i explains d is the likelihood of d under
a Gaussian around P_i whose width adds, in quadrature, the spread of the pushes neuron i learnt from
(for a neuron of one push, the tolerance within which the network does not call an observation a
contradiction, max(contradiction * P_i, floor)) and the observation's own noise, the same whichever
object moved: a displacement is the difference of two perceived positions, and the servo and the
contact make it scatter by about a tenth of itself. So a deterministic pusher's zero spread does not
make the network certain, and a displacement halfway between two learnt mobilities is explained about
equally by both. One more than :data:`UNKNOWN_WIDTHS` widths from every learnt mobility is explained by
none of them: the answer is "unknown".
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from pmp_schema import checks
from pmp_schema.concepts import Percept
from pmp_schema.errors import InvalidParameterError, InvalidTypeError, NoExperienceError

if TYPE_CHECKING:
    from pmp_schema.actions.pushing import PushingNetwork


class Identity(NamedTuple):
    """One answer of the reverse inference.

    Attributes:
        words: the words that name the object (size-colour-shape order; empty if never named).
        probability: its posterior probability given the observed displacement, in [0, 1].

    """

    words: tuple[str, ...]
    probability: float


#: Observation noise of a displacement: this fraction of the displacement seen ...
NOISE_FRACTION = 0.1
#: ... and this much (m) besides: the difference of two averaged, noisy looks.
OBSERVATION_NOISE = 0.002
#: A displacement farther than this many widths from every learnt mobility is "unknown".
UNKNOWN_WIDTHS = 3.0
#: The words of the answer when no learnt mobility explains a displacement.
UNKNOWN = ("unknown",)


def widths(net: PushingNetwork, displacement: float) -> np.ndarray:
    """The likelihood width of every pushing neuron for an observed displacement (m).

    The object's own scatter (the learnt spread; for a neuron of one push, the contradiction tolerance)
    and the observation's noise, which is the same whichever object moved, add in quadrature.
    """
    p = np.array([n.mobility for n in net.som.neurons])
    tolerance = np.maximum(net.contradiction * p, net.floor)
    learnt = np.array([np.nan if n.std is None else n.std for n in net.som.neurons])
    spread = np.where(np.isnan(learnt), tolerance, learnt)
    return np.sqrt(spread**2 + OBSERVATION_NOISE**2 + (NOISE_FRACTION * displacement) ** 2)


def likelihoods(net: PushingNetwork, displacement: float) -> np.ndarray:
    """p(d | i) for every pushing neuron i, a Gaussian around P_i of the neuron's :func:`widths` (per m)."""
    p = np.array([n.mobility for n in net.som.neurons])
    width = widths(net, displacement)
    return np.exp(-0.5 * ((displacement - p) / width) ** 2) / (width * math.sqrt(2 * math.pi))


def _check(displacement: object, among: object) -> float:
    if among is not None and (isinstance(among, str | bytes | Percept) or not isinstance(among, Sequence)):
        raise InvalidTypeError(f"among must be a list of Percepts or None, got {among!r}")
    return checks.real(displacement, "displacement", low=0.0, unit="m")


def identify(net: PushingNetwork, displacement: object, among: Sequence[Percept] | None = None) -> list[Identity]:
    """Rank the objects whose learnt mobility explains an observed displacement per unit push.

    Args:
        net: the pushing network.
        displacement: observed displacement per unit push (m), >= 0.
        among: candidate objects as perceived; each gets p(d | object) = sum_i A_i p(d | i) with A its
            forward activation of the pushing SOM (so an object of a colour never seen still counts
            through its shape-level neuron), and the words of its winning connector neuron. None: every
            connector neuron W links to a pushing neuron.

    Returns:
        the candidates, most probable first; probabilities sum to 1 over those with any likelihood;
        ``[Identity(UNKNOWN, 1.0)]`` when the displacement is more than :data:`UNKNOWN_WIDTHS` widths
        from every learnt mobility (or no candidate explains it at all).

    Raises:
        InvalidParameterError: a negative or non-finite displacement, or a candidate that is not a Percept.
        InvalidTypeError: a displacement that is not a number, or candidates that are not a list.
        NoExperienceError: nothing has been pushed yet.

    """
    d = _check(displacement, among)
    if not len(net.som):
        raise NoExperienceError("the pushing SOM has no neuron yet: explore an object first")
    mobilities = np.array([n.mobility for n in net.som.neurons])
    if np.min(np.abs(d - mobilities) / widths(net, d)) > UNKNOWN_WIDTHS:
        return [Identity(words=UNKNOWN, probability=1.0)]
    like = likelihoods(net, d)
    scores: dict[tuple[str, ...], float] = {}
    if among is not None:
        for p in among:
            if not isinstance(p, Percept):
                raise InvalidParameterError(f"candidates must be Percepts, got {p!r}")
            neuron = net.concepts.object_neuron(p)
            words = () if neuron is None else tuple(net.concepts.object_words(neuron))
            scores[words] = scores.get(words, 0.0) + float(net.activation(p) @ like)
    else:
        # W reversed: pushing neuron i -> the connector neurons j with W_ji = 1 -> their words.
        named: dict[int, set[tuple[str, ...]]] = {}
        for j, targets in net.som.links.items():
            words = tuple(net.concepts.object_words(j))
            for i in targets:
                named.setdefault(i, set()).add(words)
        for i, entries in named.items():
            # the most specific names only: "red cube" over the shape-level "cube", and any name over none
            kept = [w for w in entries if not any(set(w) < set(o) for o in entries)]
            for w in kept:
                scores[w] = scores.get(w, 0.0) + float(like[i]) / len(kept)
    total = sum(scores.values())
    if not total > 0:
        return [Identity(words=UNKNOWN, probability=1.0)]
    ranked = sorted(scores.items(), key=lambda kv: -kv[1])
    return [Identity(words=w, probability=v / total) for w, v in ranked]
