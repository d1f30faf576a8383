"""The pieces of the search: push goals found by probing, tools in imagination, limits, affordance gates."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reasoning_scenarios import FIG10_BODY, FIG10_FACE, world

import pmp_schema as pmp
from pmp_schema.actions import ActionHub
from pmp_schema.concepts import ConceptNetwork
from pmp_schema.reasoning import Agent, Assemble, ImaginedWorld
from pmp_schema.reasoning.imagine import Chain, Simulator
from pmp_schema.reasoning.imagine_push import MARGIN, PROBE_STEP, STANDOFF
from pmp_schema.reasoning.insertion import RUN_UP, waypoints
from pmp_schema.reasoning.search import Limits
from pmp_schema.reasoning.simulate import Deliberation


@pytest.fixture(scope="module")
def fig10_mind(icub_schema, learnt):
    w = world(FIG10_FACE, FIG10_BODY)
    agent = Agent(icub_schema, *learnt, w)
    wm = agent.observe()
    think = Deliberation(Simulator(icub_schema), wm, w, learnt[1])
    return agent, think


def test_push_goal_is_the_first_point_of_the_predicted_path_where_the_assembly_becomes_feasible(fig10_mind):
    agent, think = fig10_mind
    goal = Assemble("face", into="body")
    im = think.memory.imagined()
    feasible = lambda w: think.assembly_probe(goal, "r_hand", w, agent.q)  # noqa: E731
    assert not feasible(im).feasible
    pg = think.pushes.goal_for("body", im.position("face")[:2], im, feasible)
    assert pg.target is not None and pg.probes >= 2
    # Independent check on the predicted path: feasible at the goal, infeasible one probe step before
    # the first feasible point (the goal is MARGIN beyond it).
    assert feasible(im.moved("body", pg.target)).feasible
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pg.path[:, :2], axis=0), axis=1))])
    k = int(np.argmin(np.linalg.norm(pg.path[:, :2] - pg.target, axis=1)))
    early = int(np.searchsorted(arc, arc[k] - MARGIN - PROBE_STEP))
    assert not feasible(im.moved("body", pg.path[early])).feasible
    # The goal lies on the pushing network's predicted path, not at an offset from the face.
    assert np.min(np.linalg.norm(pg.path[:, :2] - pg.target, axis=1)) < 1e-9


def test_a_push_goal_lies_a_margin_into_where_the_next_action_stays_feasible(fig10_mind):
    """An action feasible at an island of the path (around the probe step's second point), then not, then again
    from before the island's margin ends: the goal is a margin into where it holds throughout (the push stops
    short of its goal by up to its tolerance), not the island plus the margin."""
    agent, think = fig10_mind
    im = think.memory.imagined()
    start = im.position("body")[:2]
    island, solid = (PROBE_STEP * 1.8, PROBE_STEP * 2.2), PROBE_STEP * 2.4
    assert solid < island[0] + MARGIN

    def pushed(w: ImaginedWorld) -> float:
        return float(np.linalg.norm(w.position("body")[:2] - start))

    def holds(d: float) -> bool:
        return island[0] <= d <= island[1] or d >= solid

    def feasible(w: ImaginedWorld) -> Chain:
        d = pushed(w)
        return Chain((), holds(d), 0.0 if holds(d) else min(abs(d - solid), abs(d - island[0])), agent.q,
                     None if holds(d) else 0)

    pg = think.pushes.goal_for("body", im.position("face")[:2], im, feasible)
    assert pg.target is not None
    goal = pushed(im.moved("body", pg.target))
    along = np.linalg.norm(pg.path[:, :2] - start, axis=1)
    assert all(holds(d) for d in along[(along >= goal - MARGIN + 1e-3) & (along <= goal)])
    # Feasible nowhere but on the island: no goal, and the residual of the best infeasible probe.
    only = think.pushes.goal_for("body", im.position("face")[:2], im,
                                 lambda w: Chain((), island[0] <= pushed(w) <= island[1], 0.05, agent.q, None))
    assert only.target is None and only.residual == pytest.approx(0.05)


def test_a_push_toward_nowhere_useful_is_rejected_with_the_best_residual(fig10_mind):
    agent, think = fig10_mind
    goal = Assemble("face", into="body")
    im = think.memory.imagined()
    # Pushed away from the face, the body never comes within the right hand's assembly.
    pg = think.pushes.goal_for("body", np.array([-0.45, -0.35]), im,
                               lambda w: think.assembly_probe(goal, "r_hand", w, agent.q))
    assert pg.target is None and pg.residual > 0.01 and np.isfinite(pg.residual)


@settings(max_examples=40, deadline=None)
@given(angle=st.floats(-np.pi, np.pi))
def test_a_probing_push_stays_on_the_table_and_clear_of_the_other_objects(fig10_mind, angle):
    _, think = fig10_mind
    im = think.memory.imagined()
    start = im.position("body")[:2]
    end = think.pushes.far_goal("body", start + [np.cos(angle), np.sin(angle)], im)
    half = 0.5 * np.hypot(0.06, 0.06)
    (x0, x1), (y0, y1) = think.world.table.x_range, think.world.table.y_range
    assert x0 + half <= end[0] <= x1 - half and y0 + half <= end[1] <= y1 - half
    assert np.linalg.norm(end - im.position("face")[:2]) >= STANDOFF
    # It is a point of the ray from the start towards the given direction.
    d = end - start
    assert np.linalg.norm(d) < 1e-9 or abs(d[0] * np.sin(angle) - d[1] * np.cos(angle)) < 1e-9


def test_helpers_bound_who_may_change_the_world(icub_schema, learnt):
    w = world(FIG10_FACE, FIG10_BODY)
    out = Agent(icub_schema, *learnt, w).achieve(Assemble("face", into="body", helpers=("r_hand",)))
    assert not out.success and out.real_actions == ()
    assert not any(v.kind == "push" and v.effector == "l_hand" for v in out.virtual_actions)
    with pytest.raises(pmp.errors.UnknownEffectorError):
        Agent(icub_schema, *learnt, w).achieve(Assemble("face", into="body", helpers=("l_foot",)))


def test_tools_are_attached_in_imagination_and_always_detached(icub_schema):
    sim = Simulator(icub_schema, {"stick": pmp.robots.tool("stick")})
    before = icub_schema.effectors
    with pytest.raises(RuntimeError), sim.wielding({"l_hand": "stick"}) as tips:
        assert tips == {"l_hand": "l_hand_stick_tip"} and "l_hand_stick_tip" in icub_schema.effectors
        q = icub_schema.body.neutral()
        hand, tip = icub_schema.forward(q)["l_hand"], icub_schema.forward(q)["l_hand_stick_tip"]
        assert np.linalg.norm(tip - hand) > 0.3  # the tip is the stick's length beyond the hand
        raise RuntimeError("an interrupted simulation")
    assert icub_schema.effectors == before


def test_a_tool_held_for_real_is_put_down_in_imagination_and_taken_up_again(icub_schema):
    from pmp_schema.robots.hand_depth import hand_reach

    stick = pmp.robots.tool("stick")
    sim = Simulator(icub_schema, {"stick": stick})
    tip = icub_schema.attach_tool("l_hand", stick)  # held for real
    try:
        q = icub_schema.body.neutral()
        at = icub_schema.forward(q)
        along = at[tip] - at["l_hand"]
        held = hand_reach(icub_schema.body, "l_hand", q, along)
        assert held > 0.3  # the stick's geometry is the hand's
        with sim.wielding({}) as tips:  # a plan that puts it down first imagines the bare hand
            assert tips == {} and tip not in icub_schema.effectors
            assert hand_reach(icub_schema.body, "l_hand", q, along) < held - 0.25
        assert tip in icub_schema.effectors
        with sim.wielding({"l_hand": "stick"}) as tips:
            assert tips == {"l_hand": tip}
        assert hand_reach(icub_schema.body, "l_hand", q, along) == pytest.approx(held)
    finally:
        icub_schema.detach_tool(tip)


def test_reach_each_is_the_covert_reach_of_each_target(icub_schema):
    sim = Simulator(icub_schema)
    q = icub_schema.body.neutral()
    targets = [np.array([-0.25, 0.15, -0.05]), np.array([-0.6, 0.4, 0.3])]
    out = sim.reach_each("r_hand", targets, q)
    assert sim.count == 2 and [r.reached for r in out] == [True, False]
    for t, r in zip(targets, out, strict=True):
        ref = icub_schema.reach({"r_hand": t}, q0=q, mode="covert")
        np.testing.assert_allclose(r.q_final, ref.q_final)


def test_the_search_reports_the_limit_that_stopped_it(icub_schema, learnt):
    for limits, name in ((Limits(states=1), "states"), (Limits(simulations=3), "simulations"),
                         (Limits(depth=1), "depth")):
        w = world(FIG10_FACE, FIG10_BODY)
        before = w.snapshot()
        out = Agent(icub_schema, *learnt, w, limits=limits).achieve(Assemble("face", into="body"))
        assert not out.success and out.real_actions == () and out.limit == name, out.summary()
        assert f"stopped at its {name} limit" in out.reason
        np.testing.assert_array_equal(w.snapshot().state, before.state)


@pytest.mark.parametrize("bad", [dict(depth=0), dict(simulations=-1), dict(states=2.5), dict(depth=True)])
def test_bad_limits_name_the_limit(bad):
    with pytest.raises(pmp.errors.InvalidParameterError, match=next(iter(bad))):
        Limits(**bad)


def test_a_grasp_tried_and_failed_is_not_afforded_and_an_untried_one_is_open(icub_schema, learnt):
    concepts, pushing = learnt
    w = world(FIG10_FACE, FIG10_BODY)
    hub = ActionHub(concepts)
    percept = w.perceive()["face"]
    if concepts.object_neuron(percept) is None:
        concepts.learn_object(percept)
    assert "grasp" not in hub.tried(percept)
    hub.experience(percept, "grasp", success=False)
    assert "grasp" in hub.tried(percept) and not hub.affords(percept, "grasp")
    out = Agent(icub_schema, concepts, pushing, w, actions=hub).achieve(Assemble("face", into="body"))
    assert not out.success and out.real_actions == () and out.explorations == ()
    assert "face does not afford grasp" in out.reason
    with pytest.raises(pmp.errors.InvalidParameterError, match="screw"):
        Agent(icub_schema, concepts, pushing, w).achieve(Assemble("body", into="face"))


def test_affordances_are_learnt_from_the_connector_hub_not_from_names():
    concepts = ConceptNetwork(seed=3)
    hub = ActionHub(concepts)
    red = pmp.concepts.Percept(color=(1, 0, 0), shape="cube", size=(0.05, 1.0, 0.0))
    blue = pmp.concepts.Percept(color=(0, 0, 1), shape="sphere", size=(0.08, 1.0, 0.0))
    concepts.learn_object(red)
    concepts.learn_object(blue)
    hub.experience(red, "grasp", success=True)
    assert hub.tried(red) == frozenset({"grasp"}) and hub.tried(blue) == frozenset()


@settings(max_examples=40, deadline=None)
@given(dx=st.floats(-0.2, 0.2), dy=st.floats(-0.2, 0.2), yaw=st.sampled_from([0.0, np.pi]))
def test_insertion_slides_along_the_screw_axis_whatever_way_it_points(dx, dy, yaw):
    centre = np.array([-0.25 + dx, 0.1 + dy, -0.1225])
    axis = np.array([0.0, 1.0 if yaw == 0.0 else -1.0, 0.0])
    screw = centre + 0.05 * axis
    hole = np.array([-0.3, -0.1, -0.1225])
    wp = waypoints(part_centre=centre, part_extents=(0.06, 0.06, 0.015), screw=screw, hole=hole, tallest=-0.08)
    np.testing.assert_allclose(wp.insert - wp.pre, RUN_UP * axis, atol=1e-12)
    np.testing.assert_allclose(wp.insert + wp.offset, hole + [0, 0, 0.0015], atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(x=st.floats(-0.4, -0.2), y=st.floats(-0.3, 0.3), hand=st.sampled_from(["r_hand", "l_hand"]))
def test_an_imagined_tool_survives_imagined_moves_and_grasps(x, y, hand):
    im = ImaginedWorld(positions={"body": np.array([-0.3, -0.3, -0.1])}, sites={"body/hole": np.zeros(3)})
    held = im.wielding(hand, "stick").moved("body", (x, y)).holding(hand, "body")
    assert held.tools == {hand: "stick"} and held.held == {hand: "body"}
    assert im.tools == {} and held.wielding(hand, None).tools == {}
