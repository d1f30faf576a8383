"""Pushing that learns: a push whose object moves unlike the prediction stops, explores it again, re-plans."""

import numpy as np
import pytest
from reasoning_scenarios import FIG10_BODY, FIG10_FACE, copies, world

from pmp_schema.reasoning import Agent, Push
from pmp_schema.reasoning.imagine import Simulator
from pmp_schema.reasoning.simulate import Deliberation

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
