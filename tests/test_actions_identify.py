"""Reverse inference with an observation-noise floor: the three cases, for a deterministic pusher."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pmp_schema.actions import PushingNetwork
from pmp_schema.actions.identify import UNKNOWN
from pmp_schema.concepts import ConceptNetwork, Percept

KINDS = (("red", "cube", (1.0, 0.0, 0.0)), ("orange", "ball", (1.0, 0.5, 0.0)), ("yellow", "box", (1.0, 1.0, 0.0)),
         ("blue", "cylinder", (0.0, 0.0, 1.0)))


def network(mobilities):
    """A network whose pushing SOM learnt each named object from 24 identical pushes: zero spread."""
    concepts = ConceptNetwork(seed=0)
    net = PushingNetwork(concepts)
    for (colour, shape, rgb), p in zip(KINDS, mobilities, strict=False):
        percept = Percept(color=rgb, shape=shape, size=(0.05, 1.0, 0.0))
        concepts.teach(percept, f"{colour} {shape}")
        i = net.som.grow(concepts.object_activity(percept), p)
        for _ in range(23):
            net.som.neurons[i].add(p)
        assert net.som.neurons[i].std == 0.0
    return net


def spaced(draw_values):
    """Mobilities (m) 1 to 12 cm, consecutive ones at least 40 % and 1 cm apart."""
    out = sorted(draw_values)
    return all(b >= 1.4 * a and b - a >= 0.01 for a, b in zip(out, out[1:], strict=False))


mobilities = st.lists(st.floats(0.01, 0.12), min_size=2, max_size=4).filter(spaced)


def named(net, d):
    return {r.words: r.probability for r in net.identify(d)}


@settings(max_examples=40, deadline=None)
@given(mobilities, st.integers(0, 3), st.floats(-0.1, 0.1))
def test_within_ten_percent_of_a_learnt_mobility_names_it(ps, k, off):
    ps = sorted(ps)
    k = k % len(ps)
    net = network(ps)
    words = (KINDS[k][0], KINDS[k][1])
    answer = named(net, ps[k] * (1 + off))
    assert max(answer, key=answer.get) == words and answer[words] >= 0.6, answer


@settings(max_examples=40, deadline=None)
@given(mobilities, st.integers(0, 2))
def test_halfway_between_two_learnt_mobilities_is_neither_certain(ps, k):
    k = k % (len(ps) - 1)
    net = network(ps)
    order = sorted(range(len(ps)), key=lambda i: ps[i])
    answer = named(net, (ps[order[k]] + ps[order[k + 1]]) / 2)
    pair = [(KINDS[i][0], KINDS[i][1]) for i in order[k:k + 2]]
    # neither of the two is named with more than 0.9 (far apart, "unknown" names neither)
    assert all(answer.get(w, 0.0) <= 0.9 for w in pair), answer


@settings(max_examples=40, deadline=None)
@given(mobilities, st.floats(2.0, 5.0))
def test_far_from_every_learnt_mobility_is_unknown(ps, factor):
    net = network(ps)
    assert net.identify(max(ps) * factor) == [(UNKNOWN, 1.0)]


def test_a_ball_a_cube_and_a_heavy_box_explored_by_a_deterministic_pusher():
    ball, cube, box = 0.0638, 0.0484, 0.0102  # m per unit push, as the world gives them
    net = network([cube, ball, box])
    assert named(net, 1.05 * ball)[("orange", "ball")] >= 0.6
    assert named(net, 0.9 * ball)[("orange", "ball")] >= 0.6
    halfway = named(net, (ball + cube) / 2)
    assert set(halfway) >= {("orange", "ball"), ("red", "cube")} and max(halfway.values()) <= 0.9
    assert net.identify(0.15) == [(UNKNOWN, 1.0)]
    with pytest.raises(Exception, match="no neuron"):
        PushingNetwork(ConceptNetwork(seed=0)).identify(0.05)
