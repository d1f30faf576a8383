"""Eqs. 1-2 with b that acts, saliency felt by the dynamics, and the switch to exploration (Figs. 3-4).

Objects here are not those of the naming-game tests (held out).
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pmp_schema.concepts import ConceptNetwork, Percept, size_from_extents
from pmp_schema.concepts.dynamics import relax
from pmp_schema.concepts.state import ACTIVE, PROPERTY_MAPS

P = Percept
HELD_OUT = {
    "orange cone": P(color=(1, 0.5, 0), shape="cone", size=size_from_extents((0.07, 0.07, 0.15))),
    "black bowl": P(color=(0, 0, 0), shape="bowl", size=size_from_extents((0.16, 0.16, 0.06))),
    "pink ring": P(color=(1, 0.4, 0.7), shape="ring", size=size_from_extents((0.09, 0.09, 0.02))),
}


@pytest.fixture(scope="module")
def cn():
    net = ConceptNetwork(seed=7)
    for words, p in HELD_OUT.items():
        net.teach(p, words)
    return net


def taught_neurons(cn, words):
    s = cn.perceive(HELD_OUT[words], words, learn=False)
    return {m: s.winners[m] for m in PROPERTY_MAPS}


@pytest.mark.parametrize("b", [0.0, 0.3, 0.85])
@pytest.mark.parametrize("case", ["seen", "heard", "contradiction"])
def test_relaxed_state_is_the_fixed_point_of_eqs_1_2(cn, b, case):
    """Independent reference: the fixed point evaluated with dense matrices from the hubs' bindings."""
    percept, words = {
        "seen": (HELD_OUT["black bowl"], None),
        "heard": (None, "pink ring"),
        "contradiction": (P(color=(1, 0.5, 0), shape="bowl", size=HELD_OUT["black bowl"].size), "orange cone"),
    }[case]
    sensory = cn._sensory(percept, words)
    w = cn.wiring()
    s = np.zeros(w.n_maps)
    mask = np.zeros(w.n_maps, dtype=bool)
    for m, v in sensory.items():
        a, e = w.offsets[m]
        s[a:e], mask[a:e] = v, True
    r = relax(w, s, mask, b=b, dynamics=cn.dynamics)
    assert r.steps < round(cn.dynamics.duration / cn.dynamics.dt)  # it settled, by the stopping rule
    up = np.hstack([cn.provincial.matrix(m, cn.maps[m].size).toarray() for m in cn.maps])
    deg = up.sum(axis=1)
    ff = np.divide(up @ r.x, deg, out=np.zeros_like(deg), where=deg > 0)
    wc = cn.connector.matrix("hub", cn.provincial.capacity).toarray()
    dc = wc.sum(axis=1)
    c_target = np.divide(wc @ r.h, dc, out=np.zeros_like(dc), where=dc > 0)
    recognised = np.where(r.c >= cn.dynamics.recognise, r.c, 0.0)
    td_hub = (wc * recognised[:, None]).max(axis=0) if wc.size else np.zeros_like(r.h)
    h_target = ff + b * np.maximum(td_hub - ff, 0)
    dyad = deg >= 2
    desc = np.where(dyad, r.h, b * td_hub)
    is_word = w.is_word
    bound = (up * dyad[:, None]) > 0  # (hub neuron, map neuron): a dyad binds it
    least = np.where(bound, r.h[:, None], np.inf).min(axis=0)
    td = np.where(is_word, np.where(bound.any(axis=0), least, 0.0), (up * desc[:, None]).max(axis=0))
    x_target = np.where(mask, s + b * np.maximum(td - s, 0), b * td)
    assert np.abs(r.x - np.clip(x_target, 0, 1)).max() < 2e-3
    assert np.abs(r.h - np.clip(h_target, 0, 1)).max() < 2e-3
    assert np.abs(r.c - c_target).max() < 2e-3


def test_b_zero_imagines_nothing_b_near_one_completes_the_taught_object(cn):
    for words in HELD_OUT:
        taught = taught_neurons(cn, words)
        off = cn.imagine(words, b=0.0)
        assert all(off.activity[m].max() < ACTIVE for m in PROPERTY_MAPS), words
        assert all(off.winners[m] is None for m in PROPERTY_MAPS)
        on = cn.imagine(words, b=0.95)
        assert {m: on.winners[m] for m in PROPERTY_MAPS} == taught, words
        assert on.b_used == 0.95 and not on.exploring


@settings(max_examples=25, deadline=None)
@given(b1=st.floats(0.0, 1.0), b2=st.floats(0.0, 1.0))
def test_completion_grows_monotonically_with_b(cn, b1, b2):
    lo, hi = sorted((b1, b2))
    taught = taught_neurons(cn, "orange cone")
    a, z = cn.imagine("orange cone", b=lo), cn.imagine("orange cone", b=hi)
    for m in PROPERTY_MAPS:
        assert a.activity[m][taught[m]] <= z.activity[m][taught[m]] + 1e-6, (m, lo, hi)


def test_seen_colour_completes_its_word_only_with_top_down_weight(cn):
    seen = HELD_OUT["black bowl"]
    assert cn.recall_words(cn.perceive(seen, b=0.0, learn=False)) == []
    assert cn.recall_words(cn.perceive(seen, learn=False)) == ["black", "bowl"]


def test_contradiction_is_felt_lowers_b_and_switches_to_exploration(cn):
    orange_bowl = P(color=(1, 0.5, 0), shape="bowl", size=HELD_OUT["black bowl"].size)
    s = cn.perceive(orange_bowl, "orange cone", learn=False)
    # words and senses agree on colour, not on shape (nor on proportion, which "cone" also names)
    for m in ("shape", "word", "hub"):
        assert s.saliency[m] >= cn.threshold, m
    assert s.saliency["color"] < cn.threshold
    assert s.global_saliency == pytest.approx(sum(s.saliency.values()))
    assert s.b_used == cn.b_rest and s.b < cn.b_explore and s.exploring
    # the cone and the bowl have one magnitude (S1 15 and 16 cm) but not one proportion (S2 2.1 and 1.5)
    assert s.saliency["magnitude"] < cn.threshold <= s.saliency["proportion"]
    assert set(s.attention) == {"shape", "word", "proportion", "hub"}
    # the rest of the perception ran at the lowered b: the anticipated cone fades, the seen bowl stays
    hist = s.history
    assert hist.b[0] == cn.b_rest and hist.b[-1] == pytest.approx(s.b)
    cone = taught_neurons(cn, "orange cone")["shape"]
    bowl = taught_neurons(cn, "black bowl")["shape"]
    switch = int(np.argmax(hist.b < cn.b_rest))
    assert hist.activity["shape"][-1, cone] < hist.activity["shape"][switch - 1, cone] - 0.3
    assert s.winners["shape"] == bowl
    ok = cn.perceive(HELD_OUT["black bowl"], "black bowl", learn=False)
    assert not ok.exploring and ok.attention == () and ok.b > s.b


def test_cross_modal_contradiction_on_colour_alone(cn):
    black_cone = P(color=(0, 0, 0), shape="cone", size=HELD_OUT["orange cone"].size)
    s = cn.perceive(black_cone, "orange cone", learn=False)
    assert s.saliency["color"] >= cn.threshold and s.saliency["hub"] >= cn.threshold
    assert all(s.saliency[m] < cn.threshold for m in ("shape", "magnitude", "proportion"))
    assert s.exploring and "color" in s.attention


def test_unknown_object_is_salient_and_attended_everywhere(cn):
    s = cn.perceive(P(color=(0.2, 0.8, 0.6), shape="helix", size=size_from_extents((0.3, 0.01, 0.01))),
                    learn=False)
    assert all(s.saliency[m] >= cn.threshold for m in ("color", "shape", "magnitude", "proportion", "hub"))
    assert s.exploring and set(s.attention) >= {"color", "shape", "magnitude", "proportion", "hub"}
