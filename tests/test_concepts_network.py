"""Scenario tests of the paper's naming games (Figs. 2-4), on behaviour."""

import numpy as np
import pytest

from pmp_schema.concepts import ConceptNetwork, Percept, size_from_extents
from pmp_schema.errors import InvalidParameterError

P = Percept
FIVE = {
    "yellow cylinder": P(color=(1, 1, 0), shape="cylinder", size=size_from_extents((0.06, 0.06, 0.12))),
    "red pyramid": P(color=(1, 0, 0), shape="pyramid", size=size_from_extents((0.08, 0.08, 0.07))),
    "blue container": P(color=(0, 0, 1), shape="container", size=size_from_extents((0.2, 0.15, 0.1))),
    "green cube": P(color=(0, 1, 0), shape="cube", size=size_from_extents((0.05, 0.05, 0.05))),
    "white sphere": P(color=(1, 1, 1), shape="sphere", size=size_from_extents((0.035, 0.035, 0.035))),
}
CUBE_SIZE = size_from_extents((0.05, 0.05, 0.05))
CONTAINER_SIZE = size_from_extents((0.2, 0.15, 0.1))


@pytest.fixture(scope="module")
def taught():
    cn = ConceptNetwork(seed=0)
    winners = {}
    for words, p in FIVE.items():
        cn.teach(p, words)
        winners[words] = cn.perceive(p, learn=False).winners
    return cn, winners


def fresh():
    cn = ConceptNetwork(seed=0)
    for words, p in FIVE.items():
        cn.teach(p, words)
    return cn


def test_each_new_stimulus_gets_its_own_neuron_and_is_reactivated(taught):
    cn, winners = taught
    for m in ("color", "shape", "magnitude", "word", "hub"):
        ids = [w[m] for w in winners.values()]
        assert None not in ids and len(set(ids)) == 5, m
    # S2 is the proportion alone: the cube, the sphere and the squat pyramid (S2 = 1, 1, 1.07) share it
    prop = {words: w["proportion"] for words, w in winners.items()}
    assert prop["green cube"] == prop["white sphere"] == prop["red pyramid"]
    assert len({prop["green cube"], prop["yellow cylinder"], prop["blue container"]}) == 3
    assert cn.neurons["word"] == 10  # one neuron per word, not per phrase
    for words, p in FIVE.items():
        again = cn.perceive(p, learn=False)
        assert again.winners == winners[words]
        assert cn.recall_words(again) == words.split()


def test_a_shared_proportion_does_not_evoke_the_other_objects_words(taught):
    """The cube, the sphere and the pyramid share one S2 neuron; a word needs all it was taught with."""
    cn, _ = taught
    s = cn.perceive(FIVE["green cube"], learn=False)
    word = dict(zip(s.word_labels, s.activity["word"], strict=True))
    assert word["green"] >= 0.6 and word["cube"] >= 0.6
    assert word["sphere"] < 0.1 and word["pyramid"] < 0.1
    assert cn.recall_words(cn.imagine("white sphere")) == ["white", "sphere"]


def test_partial_cue_red_colour_completes_the_word_red_and_no_shape(taught):
    cn, winners = taught
    s = cn.perceive(P(color=(1, 0, 0)), learn=False)
    assert s.winners["color"] == winners["red pyramid"]["color"]
    assert cn.recall_words(s) == ["red"]
    assert s.winners["shape"] is None and s.activity["shape"].max() < 0.1
    assert s.activity["magnitude"].max() < 0.1 and s.activity["proportion"].max() < 0.1
    assert s.global_saliency < cn.threshold


def test_words_alone_retroactivate_colour_and_shape_top_down(taught):
    cn, winners = taught
    s = cn.imagine("yellow cylinder")
    assert s.sensed == {"word"}
    assert s.winners["color"] == winners["yellow cylinder"]["color"]
    assert s.winners["shape"] == winners["yellow cylinder"]["shape"]
    assert sorted(s.active("color")) == [winners["yellow cylinder"]["color"]]
    # activity reaches the colour map gradually, after the word map (Fig. 3 top)
    h = s.history
    col = h.activity["color"][:, winners["yellow cylinder"]["color"]]
    word = h.activity["word"][:, winners["yellow cylinder"]["word"]]
    assert col[1] < word[1] and np.all(np.diff(col) >= -1e-9)
    # the fixed point of Eqs. 1-2 for one dyad: h = (1 + x) / 2 (mean of its inputs), x = b h
    b = s.b_used
    assert col[-1] == pytest.approx(b / (2 - b), abs=1e-3)


def test_novel_composition_blue_cube_anticipated_and_resonates(taught):
    cn, winners = taught
    top = cn.imagine("blue cube")
    assert top.winners["color"] == winners["blue container"]["color"]
    assert top.winners["shape"] == winners["green cube"]["shape"]
    seen = cn.perceive(P(color=(0, 0, 1), shape="cube", size=CUBE_SIZE), learn=False)
    v = cn.compare(top, seen)
    assert v.resonant and all(s < cn.threshold for s in v.saliency.values())


def test_goal_red_container_green_one_mismatches_in_colour_alone(taught):
    cn, _ = taught
    goal = cn.imagine("red container")
    green = cn.compare(goal, cn.perceive(P(color=(0, 1, 0), shape="container", size=CONTAINER_SIZE),
                                         learn=False))
    assert not green.resonant  # the goal is not present
    assert [m for m in green.mismatched if m != "hub"] == ["color"]
    red = cn.compare(goal, cn.perceive(P(color=(1, 0, 0), shape="container", size=CONTAINER_SIZE),
                                       learn=False))
    assert red.resonant


def test_cross_modal_contradiction_green_sphere_called_green_container(taught):
    cn, _ = taught
    s = cn.perceive(FIVE["white sphere"].__class__(color=(0, 1, 0), shape="sphere",
                                                  size=FIVE["white sphere"].size), "green container",
                    learn=False)
    for m in ("shape", "word", "hub"):
        assert s.saliency[m] >= cn.threshold, m
    assert s.saliency["color"] < cn.threshold
    # the same object named right is not salient anywhere
    ok = cn.perceive(P(color=(0, 1, 0), shape="sphere", size=FIVE["white sphere"].size), "green sphere",
                     learn=False)
    assert max(ok.saliency.values()) < cn.threshold
    assert s.b < ok.b


def test_novel_object_is_salient_everywhere_lowers_b_grows_and_is_learnt():
    cn = fresh()
    novel = P(color=(0.5, 0.2, 0.8), shape="rod", size=size_from_extents((0.4, 0.03, 0.03)))
    familiar = cn.perceive(FIVE["green cube"], learn=False)
    before = dict(cn.neurons)
    s = cn.perceive(novel, "purple rod")
    assert all(s.saliency[m] >= cn.threshold for m in ("color", "shape", "magnitude", "proportion", "word", "hub"))
    assert s.b < familiar.b / 2
    after = cn.neurons
    assert all(after[m] == before[m] + 1 for m in ("color", "shape", "magnitude", "proportion"))
    assert after["word"] == before["word"] + 2
    cn.teach(novel, "purple rod")
    again = cn.perceive(novel, "purple rod")
    assert max(again.saliency.values()) < cn.threshold
    assert cn.recall_words(cn.perceive(novel, learn=False)) == ["purple", "rod"]


def test_size_maps_alone_tell_green_cube_from_green_stick():
    cn = ConceptNetwork(seed=3)
    cube = P(color=(0, 1, 0), shape="cuboid", size=CUBE_SIZE)
    stick = P(color=(0, 1, 0), shape="cuboid", size=size_from_extents((0.3, 0.02, 0.02)))
    cn.teach(cube, "green cube")
    cn.teach(stick, "green stick")
    a, b = cn.perceive(cube, learn=False), cn.perceive(stick, learn=False)
    assert a.winners["color"] == b.winners["color"] and a.winners["shape"] == b.winners["shape"]
    assert a.winners["magnitude"] != b.winners["magnitude"] and a.winners["proportion"] != b.winners["proportion"]
    v = cn.compare(a, b)
    assert [m for m in v.mismatched if m != "hub"] == ["magnitude", "proportion"]
    assert cn.recall_words(a) == ["green", "cube"] and cn.recall_words(b) == ["green", "stick"]
    assert cn.object_neuron(cube) != cn.object_neuron(stick)


def test_s1_tells_magnitudes_apart_and_s2_proportions_in_perception_hubs_saliency_and_imagination():
    cn = ConceptNetwork(seed=5)
    block = P(color=(0, 0, 1), shape="block", size=size_from_extents((0.08, 0.08, 0.08)))  # S1 8 cm, S2 1
    tile = P(color=(0, 0, 1), shape="block", size=size_from_extents((0.08, 0.08, 0.02)))  # S1 8 cm, S2 1.6
    crate = P(color=(0, 0, 1), shape="block", size=size_from_extents((0.24, 0.24, 0.24)))  # S1 24 cm, S2 1
    objects = {"blue block": block, "blue tile": tile, "blue crate": crate}
    for words, p in objects.items():
        cn.teach(p, words)
    seen = {w.split()[1]: cn.perceive(p, learn=False) for w, p in objects.items()}
    win = {w: (s.winners["magnitude"], s.winners["proportion"]) for w, s in seen.items()}
    assert None not in sum(win.values(), ())
    assert win["block"][0] == win["tile"][0] and win["block"][1] != win["tile"][1]  # S2 alone tells them apart
    assert win["block"][1] == win["crate"][1] and win["block"][0] != win["crate"][0]  # S1 alone
    for other, differs in (("tile", "proportion"), ("crate", "magnitude")):
        v = cn.compare(seen["block"], seen[other])
        assert [m for m in v.mismatched if m != "hub"] == [differs], other
        assert cn.recall_words(seen[other]) == ["blue", other]
    assert len({cn.object_neuron(p) for p in objects.values()}) == 3  # the connector hub tells all three apart
    # the block's words, heard against the tile, contradict the proportion and nothing else it senses
    s = cn.perceive(tile, "blue block", learn=False)
    assert s.saliency["proportion"] >= cn.threshold > max(s.saliency[m] for m in ("color", "shape", "magnitude"))
    for words in objects:  # imagination completes both size maps with the taught neurons
        imagined = cn.imagine(words)
        assert (imagined.winners["magnitude"], imagined.winners["proportion"]) == win[words.split()[1]], words


def test_object_neurons_for_the_action_layer():
    cn = ConceptNetwork(seed=0)
    red_cube = P(color=(1, 0, 0), shape="cube", size=CUBE_SIZE)
    blue_cube = P(color=(0, 0, 1), shape="cube", size=size_from_extents((0.055, 0.055, 0.055)))
    red_ball = P(color=(1, 0, 0), shape="sphere", size=CUBE_SIZE)
    o = cn.learn_object(red_cube)
    assert cn.object_neuron(red_cube) == o
    act = cn.object_activity(blue_cube)
    assert all(0.0 <= a <= 1.0 for a in act.values())
    above = [k for k, a in act.items() if a > 0.86]
    assert above and o not in above  # a shape-level (cube) neuron, not the red cube's own neuron
    assert cn.object_neuron(red_ball) is None
    o2 = cn.learn_object(blue_cube)
    assert o2 != o and cn.object_neuron(blue_cube) == o2 and cn.object_neuron(red_cube) == o
    assert cn.learn_object(red_cube, "red cube") == o  # naming does not change the object neuron


@pytest.mark.parametrize("words", ["", "one two three four", "red cub3", "naïve"])
def test_bad_words_raise_naming_the_value(taught, words):
    cn, _ = taught
    with pytest.raises(InvalidParameterError):
        cn.imagine(words)


def test_small_world_of_the_learnt_graph(taught):
    cn, _ = taught
    sw = cn.small_world()
    assert sw.sigma > 1 and sw.clustering > sw.random_clustering
    assert sw.path_length < 2 * sw.random_path_length
