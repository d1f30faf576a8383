"""Scenarios beyond Fig. 10: a body reachable only with the stick, and a body too heavy to push far enough."""

import numpy as np
import pytest
from reasoning_scenarios import FACE_NEAR, FIG10_BODY, FIG10_FACE, WITH_STICK, copies, world

import pmp_schema as pmp
from pmp_schema.actions import PushingNetwork
from pmp_schema.concepts import ConceptNetwork
from pmp_schema.reasoning import ASSEMBLED, Agent, Assemble
from pmp_schema.reasoning.imagine_push import MAX_PUSH_UNITS, STANDOFF
from pmp_schema.world import Tabletop, catalog

#: A body beyond both hands, and beyond pushing with them: within reach of the stick's tip.
BODY_FAR = (-0.45, -0.25)
#: A body as heavy as the servos can just slide (kg), red so the concept network tells it apart.
HEAVY = dict(mass=2.0, color=(1.0, 0.0, 0.0))


@pytest.fixture(scope="module")
def heavy_learnt(icub_schema):
    """Networks that have explored only the heavy body: it moves a few millimetres per unit push."""
    concepts = ConceptNetwork(seed=0)
    pushing = PushingNetwork(concepts)
    pushing.explore(Tabletop(objects=[catalog("body", position=(-0.28, -0.12), **HEAVY)]), icub_schema, "body",
                    effector="l_hand")
    return concepts, pushing


def test_the_stick_makes_a_body_beyond_both_hands_reachable(icub_schema, learnt):
    bare = world(FACE_NEAR, BODY_FAR)
    without = Agent(icub_schema, *learnt, bare).achieve(Assemble("face", into="body"))
    assert not without.success and without.real_actions == ()  # the hands alone cannot do it
    # a default table top, built with no effector for the stick's tip: picking the stick up adds it
    w = world(FACE_NEAR, BODY_FAR)
    assert not any(e.endswith("_stick_tip") for e in w.effectors)
    effectors = icub_schema.effectors
    outcome = Agent(icub_schema, *learnt, w, tools={"stick": pmp.robots.tool("stick")}).achieve(
        Assemble("face", into="body"))
    assert outcome.success, outcome.summary()
    assert [s.kind for s in outcome.steps] == ["attach", "push", "detach", "assemble"]
    attach, push, detach, _ = outcome.steps
    assert push.effector == f"{attach.hand}_stick_tip" and detach.hand == attach.hand
    real = [a.kind for a in outcome.real_actions]
    assert real.index("attach") < real.index("push") < real.index("detach") < real.index("insert")
    assert [a.effector for a in outcome.real_actions if a.kind == "push"] == [push.effector]
    assert push.effector in w.effectors  # the world was rebuilt with the tip when the hand took the stick
    d = np.linalg.norm(w.site_position("face/screw") - w.site_position("body/hole"))
    assert d < ASSEMBLED
    assert icub_schema.effectors == effectors  # the stick was put down: the bare body schema again


def test_a_body_too_heavy_to_push_far_enough_is_an_honest_failure(icub_schema, heavy_learnt):
    w = world(FIG10_FACE, FIG10_BODY, **HEAVY)
    before = w.snapshot()
    outcome = Agent(icub_schema, *heavy_learnt, w).achieve(Assemble("face", into="body"))
    assert not outcome.success and outcome.real_actions == ()
    pushes = [v for v in outcome.virtual_actions if v.kind == "push"]
    assert pushes and not any(v.feasible for v in pushes)
    assert f"in {MAX_PUSH_UNITS} unit pushes" in outcome.reason and "short of the goal" in outcome.reason
    np.testing.assert_array_equal(w.snapshot().state, before.state)


def test_the_layout_nobody_scripted_is_solved_with_the_hands_swapped_and_the_stick(icub_schema, learnt):
    # The part on the left, beyond the right hand; the body on the right, beyond the left hand and beyond
    # pushing with either bare hand.
    face, body = (-0.27, -0.31), (-0.42, 0.30)
    hands_only = Agent(icub_schema, *learnt, world(face, body)).achieve(Assemble("face", into="body"))
    assert not hands_only.success and hands_only.real_actions == ()
    w = world(face, body, effectors=WITH_STICK)
    out = Agent(icub_schema, *learnt, w, tools={"stick": pmp.robots.tool("stick")}).achieve(
        Assemble("face", into="body"))
    assert out.success, out.summary()
    assert [(s.kind, s.hand) for s in out.steps] == [("attach", "r_hand"), ("push", "r_hand"), ("detach", "r_hand"),
                                                      ("assemble", "l_hand")]


def test_a_third_object_in_the_way_of_the_push_is_pushed_aside_first(icub_schema, learnt, tmp_path):
    """Fig. 10 with a red block between the body and where it must go: any object may be pushed."""
    concepts, pushing = copies(learnt, tmp_path / "concepts.json")  # the crate is learnt on sight
    crate = (-0.28, -0.16)
    w = world(FIG10_FACE, FIG10_BODY, others=[catalog("body", name="crate", color=(1.0, 0.0, 0.0), position=crate)])
    out = Agent(icub_schema, concepts, pushing, w).achieve(Assemble("face", into="body"))
    assert out.success, out.summary()
    assert [(s.kind, s.obj) for s in out.steps] == [("push", "crate"), ("push", "body"), ("assemble", "face")]
    moved = w.object_position("crate")[:2] - crate
    body_push = out.steps[1]
    # the crate left the way the body took: it is now farther from the body's path than the standoff
    a, b = np.asarray(FIG10_BODY), np.asarray(body_push.target)
    t = np.clip((w.object_position("crate")[:2] - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
    assert np.linalg.norm(w.object_position("crate")[:2] - (a + t * (b - a))) >= STANDOFF - 0.011
    assert np.linalg.norm(moved) > 0.03
    rejected = [c for c in out.considered if not c.feasible and c.steps[-1].obj == "body"]
    assert rejected  # pushing the body alone was judged first, and found blocked


#: A body a short push from where the right hand assembles, and a red crate right behind it: where the left
#: hand must come down to push the body towards the face.
BODY_CLOSE = (-0.28, -0.22)
CRATE_BEHIND = (-0.28, -0.31)


def test_a_third_object_where_the_pushing_hand_comes_down_is_pushed_away_first(icub_schema, learnt, tmp_path):
    concepts, pushing = copies(learnt, tmp_path / "concepts.json")  # the crate is learnt on sight
    crate = catalog("body", name="crate", color=(1.0, 0.0, 0.0), position=CRATE_BEHIND)
    w = world(FIG10_FACE, BODY_CLOSE, others=[crate])
    out = Agent(icub_schema, concepts, pushing, w).achieve(Assemble("face", into="body"))
    assert out.success, out.summary()
    assert [(s.kind, s.obj) for s in out.steps] == [("push", "crate"), ("push", "body"), ("assemble", "face")]
    blocked = [c for c in out.considered if not c.feasible and c.steps[-1].obj == "body" and "taken by crate" in c.why]
    assert blocked  # pushing the body first was judged, and its hand's place found taken
    # the crate left the place behind the body where the hand came down: its footprint (6 cm square) is now
    # farther from it than the hand's sphere
    spot = np.array([BODY_CLOSE[0], BODY_CLOSE[1] - 0.08])
    gap = np.linalg.norm(np.maximum(np.abs(w.object_position("crate")[:2] - spot) - 0.03, 0.0))
    assert gap > 0.02 and np.linalg.norm(w.object_position("crate")[:2] - CRATE_BEHIND) > 0.03
    d = np.linalg.norm(w.site_position("face/screw") - w.site_position("body/hole"))
    assert d < ASSEMBLED


def _assembled_among(icub_schema, learnt, tmp_path, other):
    """The Fig. 10 face and the close body with a third object: the world and the agent's outcome, a success."""
    concepts, pushing = copies(learnt, tmp_path / "concepts.json")
    w = world(FIG10_FACE, BODY_CLOSE, others=[other])
    out = Agent(icub_schema, concepts, pushing, w).achieve(Assemble("face", into="body"))
    assert out.success, out.summary()
    return w, out


def test_a_third_object_out_of_the_way_is_left_alone(icub_schema, learnt, tmp_path):
    aside = (-0.42, -0.30)
    crate = catalog("body", name="crate", color=(1.0, 0.0, 0.0), position=aside)
    w, out = _assembled_among(icub_schema, learnt, tmp_path, crate)
    assert [(s.kind, s.obj) for s in out.steps] == [("push", "body"), ("assemble", "face")]
    assert not any(c.steps[-1].obj == "crate" for c in out.considered)  # never even a candidate
    assert np.linalg.norm(w.object_position("crate")[:2] - aside) < 0.002


@pytest.mark.slow
@pytest.mark.parametrize("crate_xy", [(-0.26, -0.31), (-0.30, -0.31), (-0.28, -0.325), (-0.25, -0.30)])
def test_a_crate_anywhere_behind_the_body_is_pushed_out_of_the_hands_way(icub_schema, learnt, tmp_path, crate_xy):
    """The crate behind the body, a little to either side: pushed towards or away from the robot, as it lies."""
    crate = catalog("body", name="crate", color=(1.0, 0.0, 0.0), position=crate_xy)
    w, out = _assembled_among(icub_schema, learnt, tmp_path, crate)
    assert [(s.kind, s.obj) for s in out.steps] == [("push", "crate"), ("push", "body"), ("assemble", "face")]
    assert np.linalg.norm(w.site_position("face/screw") - w.site_position("body/hole")) < ASSEMBLED


def test_a_way_blocked_by_what_cannot_be_pushed_is_left_for_a_direction_sampled_around_the_body(icub_schema, learnt,
                                                                                               tmp_path):
    """A green plate (never pushed: it affords no push) in the body's way towards the face and the right hand."""
    plate_xy = (-0.31, -0.10)
    plate = catalog("face", name="plate", color=(0.2, 0.8, 0.2), position=plate_xy)
    w, out = _assembled_among(icub_schema, learnt, tmp_path, plate)
    assert [(s.kind, s.obj) for s in out.steps] == [("push", "body"), ("assemble", "face")]
    assert any("plate is in the way of pushing body and does not afford push" in c.why for c in out.considered)
    # pushed along a direction neuron around it (towards the robot and the right), not towards the face
    way = np.asarray(out.steps[0].target) - BODY_CLOSE
    assert way[0] > 0.05 and way[1] > 0.03
    assert np.linalg.norm(w.object_position("plate")[:2] - plate_xy) < 0.002
    assert np.linalg.norm(w.site_position("face/screw") - w.site_position("body/hole")) < ASSEMBLED
