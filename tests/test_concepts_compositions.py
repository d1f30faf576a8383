"""Size comes from the words that carry it: a novel composition resonates with the object it describes."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pmp_schema.concepts import ConceptNetwork, Percept, size_from_extents
from pmp_schema.demos.naming import FIVE

ORANGE, PURPLE = (1.0, 0.5, 0.0), (0.5, 0.2, 0.8)
CONE = size_from_extents((0.06, 0.06, 0.06))
TORUS = size_from_extents((0.07, 0.07, 0.02))
PROPERTIES = ("color", "shape", "magnitude", "proportion")
#: Every map a composition is judged on: the properties and the provincial hub that integrates them.
JUDGED = (*PROPERTIES, "hub")
#: Colours at least 0.5 apart in RGB (the colour map tells them apart), by the words that name them.
PALETTE = {"red": (1.0, 0.0, 0.0), "green": (0.0, 1.0, 0.0), "blue": (0.0, 0.0, 1.0), "yellow": (1.0, 1.0, 0.0),
           "orange": ORANGE, "purple": PURPLE, "white": (1.0, 1.0, 1.0), "cyan": (0.0, 1.0, 1.0)}
SHAPES = ("cube", "cone", "torus", "ring", "bowl", "rod", "wedge", "disc")
#: Largest extents (m) 1.5 times apart, and flatness (height over width) of the objects taught.
MAGNITUDES = (0.04, 0.06, 0.09, 0.135, 0.2)
FLATNESS = (1.0, 0.3)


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


def mismatched(cn, words, percept, maps=PROPERTIES):
    v = cn.compare(cn.imagine(words), cn.perceive(percept, learn=False))
    return {m for m in maps if v.saliency[m] >= cn.threshold}


def test_colour_from_one_word_shape_and_size_from_the_other(taught):
    # the provincial hub too: the object's dyads with its words it only recalls are no mismatch
    assert mismatched(taught, "orange torus", Percept(color=ORANGE, shape="torus", size=TORUS), JUDGED) == set()


def test_the_colour_word_does_not_bring_its_objects_size(taught):
    # an orange torus as big as the cone (of the torus's proportion) is not what "orange torus" says
    small = size_from_extents((0.06, 0.06, 0.017))
    assert mismatched(taught, "orange torus", Percept(color=ORANGE, shape="torus", size=small)) == {"magnitude"}


def test_the_other_compositions_are_told_apart(taught):
    assert mismatched(taught, "purple cone", Percept(color=PURPLE, shape="cone", size=CONE)) == set()
    assert "color" in mismatched(taught, "purple torus", Percept(color=ORANGE, shape="torus", size=TORUS))
    assert "shape" in mismatched(taught, "orange cone", Percept(color=ORANGE, shape="torus", size=TORUS))


def test_every_composition_of_the_taught_colours_and_shapes_resonates_with_its_object(taught):
    objects = [("yellow", "cylinder"), ("red", "pyramid"), ("blue", "container"), ("green", "cube"),
               ("orange", "cone"), ("purple", "torus")]
    percepts = {w.split()[1]: p for w, p in FIVE.items()}
    percepts.update(cone=Percept(color=ORANGE, shape="cone", size=CONE),
                    torus=Percept(color=PURPLE, shape="torus", size=TORUS))
    colours = {c: percepts[s].color for c, s in objects}
    for colour, _ in objects:
        for _, shape in objects:
            seen = Percept(color=colours[colour], shape=shape, size=percepts[shape].size)
            assert mismatched(taught, f"{colour} {shape}", seen, JUDGED) == set(), (colour, shape)


@st.composite
def lessons(draw):
    """Three to five objects of distinct colours, shapes and sizes, and two of them to compose."""
    n = draw(st.integers(3, 5))
    colours = draw(st.permutations(list(PALETTE)))[:n]
    shapes = draw(st.permutations(list(SHAPES)))[:n]
    magnitudes = draw(st.permutations(list(MAGNITUDES)))[:n]
    flat = [draw(st.sampled_from(FLATNESS)) for _ in range(n)]
    drawn = zip(colours, shapes, magnitudes, flat, strict=True)
    objects = [(c, s, size_from_extents((m, m, m * f))) for c, s, m, f in drawn]
    i, j = draw(st.permutations(range(n)))[:2]
    return objects, i, j


@settings(max_examples=25, deadline=None)
@given(lessons())
def test_a_novel_composition_takes_colour_from_one_word_shape_and_size_from_the_other(lesson):
    objects, i, j = lesson
    cn = ConceptNetwork(seed=0)
    for c, s, size in objects:
        cn.teach(Percept(color=PALETTE[c], shape=s, size=size), f"{c} {s}")
    (colour, shape_i, size_i), (other, shape, size) = objects[i], objects[j]
    words = f"{colour} {shape}"
    assert mismatched(cn, words, Percept(color=PALETTE[colour], shape=shape, size=size), JUDGED) == set()
    assert "color" in mismatched(cn, words, Percept(color=PALETTE[other], shape=shape, size=size))
    assert "shape" in mismatched(cn, words, Percept(color=PALETTE[colour], shape=shape_i, size=size))
    # the colour word does not bring its own object's size: that size is not what the words say
    assert {"magnitude", "proportion"} & mismatched(cn, words, Percept(color=PALETTE[colour], shape=shape,
                                                                       size=size_i))
