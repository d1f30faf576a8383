"""Goals in words (Fig. 3, right): the words are imagined, compared with what is seen, the resonant object acted on."""

import numpy as np
import pytest
from reasoning_scenarios import BODY_NEAR, FACE_NEAR, copies, world

from pmp_schema.reasoning import ASSEMBLED, Agent, Assemble, Push, Reach
from pmp_schema.world import Tabletop, catalog

GREEN, RED, BLUE = (0.0, 0.8, 0.2), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)
#: A third object's spot, reachable and out of the way of the assembly.
ASIDE = (-0.40, -0.22)


@pytest.fixture(scope="module")
def taught(learnt, tmp_path_factory):
    """Copies of the learnt networks, then taught three names: a blue face, a red body, a green cube.

    Green is never taught with a face, nor blue with a body: "green face" is a novel composition.
    """
    cn, net = copies(learnt, tmp_path_factory.mktemp("words") / "concepts.json")
    teacher = Tabletop(objects=[catalog("face", color=BLUE, position=FACE_NEAR),
                                catalog("body", color=RED, position=BODY_NEAR),
                                catalog("cube", color=GREEN, position=ASIDE)]).perceive()
    for name, words in (("face", "blue face"), ("body", "red body"), ("cube", "green cube")):
        cn.teach(teacher[name], words)
    return cn, net


def table(*, body_colour=RED, other_colour=BLUE, face_colour=GREEN):
    """A face, a body, and a second body of the same shape in another colour (the distractor)."""
    return world(FACE_NEAR, BODY_NEAR, color=body_colour, others=[
        catalog("body", name="other", color=other_colour, position=ASIDE)], face_colour=face_colour)


def test_a_novel_composition_in_words_picks_the_resonant_objects_past_a_distractor(icub_schema, taught):
    w = table()
    before = w.object_position("other")
    out = Agent(icub_schema, *taught, w).achieve(Assemble("green face", into="red body"))
    assert out.success, out.summary()
    assert out.goal == Assemble("green face", into="red body")
    assert any("into body" in line for line in out.plan)
    d = np.linalg.norm(w.site_position("face/screw") - w.site_position("body/hole"))
    assert d <= ASSEMBLED  # into the red body, not into the blue one
    np.testing.assert_allclose(w.object_position("other"), before, atol=1e-3)


def test_the_distractor_is_chosen_when_its_colour_is_asked_for(icub_schema, taught):
    w = table(body_colour=BLUE, other_colour=RED)  # the red body is now the one aside
    agent = Agent(icub_schema, *taught, w)
    agent.observe()
    named, why = agent.resolve(Assemble("green face", into="red body"))
    assert named == Assemble("face", into="other") and why == ""


def test_no_resonant_object_is_a_clear_outcome_and_nothing_moves(icub_schema, taught):
    w = table()
    before = w.snapshot()
    out = Agent(icub_schema, *taught, w).achieve(Assemble("blue face", into="red body"))
    assert not out.success and out.real_actions == () and out.virtual_actions == ()
    assert "nothing on the table resonates with 'blue face'" in out.reason and "color" in out.reason
    np.testing.assert_array_equal(w.snapshot().state, before.state)


def test_several_resonant_objects_are_a_clear_outcome(icub_schema, taught):
    w = table(other_colour=RED)  # two red bodies
    out = Agent(icub_schema, *taught, w).achieve(Push("red body", to=(-0.27, 0.0)))
    assert not out.success and out.real_actions == ()
    assert "2 objects resonate with 'red body'" in out.reason


def test_words_never_taught_are_said_so(icub_schema, taught):
    out = Agent(icub_schema, *taught, table()).achieve(Reach("purple torus"))
    assert not out.success and "never taught" in out.reason
