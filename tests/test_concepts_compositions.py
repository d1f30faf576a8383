"""Size comes from the words that carry it: a novel composition resonates with the object it describes."""

import pytest

from pmp_schema.concepts import ConceptNetwork, Percept, size_from_extents
from pmp_schema.demos.naming import FIVE

ORANGE, PURPLE = (1.0, 0.5, 0.0), (0.5, 0.2, 0.8)
CONE = size_from_extents((0.06, 0.06, 0.06))
TORUS = size_from_extents((0.07, 0.07, 0.02))
PROPERTIES = ("color", "shape", "magnitude", "proportion")


@pytest.fixture(scope="module")
def taught():
    """Five objects, among them an orange cone (6 cm) and a purple torus (7 cm)."""
    cn = ConceptNetwork(seed=0)
    objects = {w: p for w, p in FIVE.items() if w != "white sphere"}
    objects["orange cone"] = Percept(color=ORANGE, shape="cone", size=CONE)
    objects["purple torus"] = Percept(color=PURPLE, shape="torus", size=TORUS)
    for words, p in objects.items():
        cn.teach(p, words)
    return cn


def mismatched(cn, words, percept):
    v = cn.compare(cn.imagine(words), cn.perceive(percept, learn=False))
    return {m for m in PROPERTIES if v.saliency[m] >= cn.threshold}


def test_colour_from_one_word_shape_and_size_from_the_other(taught):
    assert mismatched(taught, "orange torus", Percept(color=ORANGE, shape="torus", size=TORUS)) == set()


def test_the_colour_word_does_not_bring_its_objects_size(taught):
    # an orange torus as big as the cone (of the torus's proportion) is not what "orange torus" says
    small = size_from_extents((0.06, 0.06, 0.017))
    assert mismatched(taught, "orange torus", Percept(color=ORANGE, shape="torus", size=small)) == {"magnitude"}


def test_the_other_compositions_are_told_apart(taught):
    assert mismatched(taught, "purple cone", Percept(color=PURPLE, shape="cone", size=CONE)) == set()
    assert "color" in mismatched(taught, "purple torus", Percept(color=ORANGE, shape="torus", size=TORUS))
    assert "shape" in mismatched(taught, "orange cone", Percept(color=ORANGE, shape="torus", size=TORUS))
