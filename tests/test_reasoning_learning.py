"""Pushing that learns: a push whose object moves unlike the prediction stops, explores it again, re-plans."""

import numpy as np
import pytest
from reasoning_scenarios import FIG10_BODY, FIG10_FACE, copies, world

from pmp_schema.reasoning import ASSEMBLED, Agent, Assemble, Push
from pmp_schema.reasoning.imagine import Simulator
from pmp_schema.reasoning.simulate import Deliberation
from pmp_schema.world import catalog

#: The learnt body's look (blue, same shape and size) but 20 times its mass: the servos barely slide it.
HEAVY = dict(mass=2.0)
GOAL = (-0.28, -0.20)


@pytest.fixture()
def fresh(learnt, tmp_path):
    return copies(learnt, tmp_path / "concepts.json")


def test_a_contradicted_push_stops_explores_again_and_replans(icub_schema, fresh):
    concepts, pushing = fresh
    w = world(FIG10_FACE, FIG10_BODY, **HEAVY)
    seen = w.perceive()["body"]
    before, neurons = pushing.mobility(seen), len(pushing.som)
    out = Agent(icub_schema, concepts, pushing, w).achieve(Push("body", to=GOAL))
    pushes = [a for a in out.real_actions if a.kind == "push"]
    assert len(pushes) >= 2  # the first push stopped; a second one was planned from what was learnt
    assert not pushes[0].ok
    assert out.explorations and "explored again" in out.explorations[0]
    after = pushing.mobility(w.perceive()["body"])
    assert len(pushing.som) > neurons and after < 0.5 * before  # it learnt the body is heavy
    arrived = np.linalg.norm(w.object_position("body")[:2] - GOAL) <= 0.011
    assert out.success == arrived, out.summary()


def test_a_push_as_predicted_is_not_stopped(icub_schema, fresh):
    concepts, pushing = fresh
    w = world(FIG10_FACE, FIG10_BODY)
    neurons = len(pushing.som)
    out = Agent(icub_schema, concepts, pushing, w).achieve(Push("body", to=GOAL))
    assert out.success and out.explorations == () and len(pushing.som) == neurons


def test_eq4_chosen_once_reaches_the_imagined_and_the_real_push(icub_schema, learnt, tmp_path):
    concepts, pushing = copies(learnt, tmp_path / "concepts.json", eq4="paper")
    w = world(FIG10_FACE, FIG10_BODY)
    agent = Agent(icub_schema, concepts, pushing, w)
    think = Deliberation(Simulator(icub_schema), agent.observe(), w, pushing)
    start = think.memory.position("body")
    assert think.pushes._plan("body", start, np.array(GOAL)).eq4 == "paper"
    out = pushing.push(w, icub_schema, "body", GOAL, effector="l_hand")
    assert out.rounds and all(r.plan.eq4 == "paper" for r in out.rounds)


def test_attention_orders_the_next_look_and_saliency_carries_over(icub_schema, fresh):
    concepts, pushing = fresh
    odd = catalog("ball", name="odd", color=(0.9, 0.2, 0.9), position=(-0.40, 0.05))  # never seen before
    w = world(FIG10_FACE, FIG10_BODY, others=[odd])
    agent = Agent(icub_schema, concepts, pushing, w)
    first = agent.observe()
    assert first.objects == ("face", "body", "odd")  # the first look follows the world
    assert first["odd"].saliency == max(first[n].saliency for n in first.objects)
    second = agent.observe()
    assert second.objects[0] == first.attention[0]  # the next look starts where attention went
    # the object seen right after the salient one is perceived from the low b it left, half way back to rest
    assert second[second.objects[1]].b < concepts.b_rest - 0.1


@pytest.mark.slow
def test_fig10_with_a_body_heavier_than_learnt_relearns_and_still_assembles(icub_schema, fresh):
    """The push of Fig. 10 contradicts its prediction: explore the body again, push it on, assemble."""
    concepts, pushing = fresh
    w = world(FIG10_FACE, FIG10_BODY, **HEAVY)
    out = Agent(icub_schema, concepts, pushing, w).achieve(Assemble("face", into="body"))
    assert any("explored again" in e for e in out.explorations), out.summary()
    kinds = [s.kind for s in out.steps]
    assert kinds.count("push") >= 2 and kinds[-1] == "assemble"
    d = np.linalg.norm(w.site_position("face/screw") - w.site_position("body/hole"))
    assert out.success == (d <= ASSEMBLED), out.summary()


def test_attention_chooses_what_is_explored_next(icub_schema, fresh):
    """Two objects the pushing network cannot predict; the one attention went to, the novel ball, is explored."""
    concepts, pushing = fresh
    odd = catalog("ball", name="odd", color=(0.9, 0.2, 0.9), position=(-0.28, -0.10))  # never seen before
    w = world(FIG10_FACE, FIG10_BODY, others=[odd])
    agent = Agent(icub_schema, concepts, pushing, w)
    before = w.snapshot()
    note = agent.explore()
    seen = w.perceive()
    # the face comes first in the world's order and is not known to push either: attention passed it by
    assert agent.memory.objects[0] == "face" and pushing.mobility(seen["face"]) is None
    assert agent.memory.attention[0] == "odd" and note.startswith("attention went to odd"), note
    assert 0.04 < pushing.mobility(seen["odd"]) < 0.09  # a ball rolls about 6.4 cm per unit push
    np.testing.assert_array_equal(w.snapshot().state, before.state)  # put back as it was
