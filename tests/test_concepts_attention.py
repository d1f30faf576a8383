"""Saliency over time: the b a perception ends with is where the next starts, on its way back to rest; the
connector hub the action layer reads is the relaxed network's at the perception's b."""

import dataclasses

import numpy as np
import pytest

from pmp_schema.concepts import ConceptNetwork, Percept, size_from_extents
from pmp_schema.concepts.encoders import encode_shape

CUBE = Percept(color=(1.0, 0.0, 0.0), shape="cube", size=size_from_extents((0.05, 0.05, 0.05)))
NOVEL = Percept(color=(0.2, 0.9, 0.9), shape="torus", size=size_from_extents((0.3, 0.3, 0.05)))


@pytest.fixture()
def cn():
    net = ConceptNetwork(seed=0)
    net.teach(CUBE, "red cube")
    return net


def test_a_salient_perception_lowers_the_b_the_next_one_starts_with(cn):
    familiar = cn.perceive(CUBE, b=cn.next_b(), learn=False)
    assert familiar.b_used == pytest.approx(cn.b_rest)
    surprise = cn.perceive(NOVEL, b=cn.next_b(), learn=False)
    assert surprise.global_saliency > familiar.global_saliency and cn.b < 0.5 * cn.b_rest
    after = cn.perceive(CUBE, b=cn.next_b(), learn=False)
    # the familiar cube is now seen from a lower b: half way back from where the surprise left it
    assert after.b_used == pytest.approx(surprise.b + cn.b_return * (cn.b_rest - surprise.b))
    assert after.b_used < familiar.b_used


def test_the_carried_b_returns_to_rest_at_the_stated_rate(cn):
    cn.perceive(NOVEL, b=cn.next_b(), learn=False)
    gaps = []
    for _ in range(6):
        s = cn.perceive(CUBE, b=cn.next_b(), learn=False)
        gaps.append(cn.b_rest - s.b_used)
    assert all(g > 0 for g in gaps)
    # each start is b_return of the way back from the b the last one ended with; a familiar cube seen
    # without its words asks for a b a little under rest itself, so the run settles there, geometrically
    steps = np.abs(np.diff(gaps))
    assert np.all(np.diff(gaps) < 0) and steps[-1] < 0.1 * steps[0]


def test_a_single_perception_starts_at_rest(cn):
    cn.perceive(NOVEL, learn=False)
    assert cn.perceive(CUBE, learn=False).b_used == cn.b_rest


def test_object_activity_is_the_relaxed_connector_hub_at_the_perceptions_b(cn):
    bluish = dataclasses.replace(CUBE, color=(0.8, 0.0, 0.25))
    for b in (0.0, 0.5, 0.85):
        relaxed = cn.connector_activity(cn.perceive(bluish, b=b, learn=False))
        assert cn.object_activity(bluish, b=b) == pytest.approx(relaxed)
    low, high = cn.object_activity(bluish, b=0.0), cn.object_activity(bluish, b=0.85)
    assert max(abs(high[k] - low[k]) for k in low) > 0.01  # top-down completion shows in the connector hub


def test_a_grown_neuron_is_bound_to_the_hubs_at_once(cn):
    before = dict(cn.neurons)
    s = cn.perceive(NOVEL)  # learn=True: salient and novel in every property map
    assert s.exploring
    after = cn.neurons
    for m in ("color", "shape", "magnitude", "proportion"):
        assert after[m] == before[m] + 1
        grown = cn.maps[m].size - 1
        assert cn.provincial.find([(m, grown)]) is not None  # its relay in the provincial hub
    assert after["connector"] > before["connector"] and cn.object_neuron(NOVEL) is not None


def test_a_contradiction_between_words_and_what_is_seen_grows_the_hub(cn):
    sphere = Percept(color=(1.0, 0.0, 0.0), shape="sphere", size=size_from_extents((0.05, 0.05, 0.05)))
    cn.teach(sphere, "red sphere")
    hub = cn.neurons["hub"]
    told = cn.perceive(sphere, "red cube")  # the teacher calls the sphere a cube (Fig. 4)
    assert {"shape", "word"} & set(m for m in told.saliency if told.saliency[m] >= cn.threshold)
    assert cn.neurons["hub"] > hub  # the new pairing is bound: "cube" with the sphere's shape
    cube_word = cn.maps["word"].labels.index("cube")
    sphere_shape = cn.maps["shape"].winner(encode_shape("sphere"))[0]
    assert cn.provincial.find([("shape", sphere_shape), ("word", cube_word)]) is not None
