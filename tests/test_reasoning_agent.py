"""The Fig. 10 scenario and its variants, with the real world, body schema, concept and pushing networks."""

import numpy as np
import pytest
from reasoning_scenarios import BODY_NEAR, FACE_NEAR, FIG10_BODY, FIG10_FACE, kinds, world

import pmp_schema as pmp
from pmp_schema.actions import ActionHub
from pmp_schema.actions.action_hub import AFFORDED
from pmp_schema.reasoning import ASSEMBLED, Agent, Assemble, Grasp, Push, Reach, perceive


@pytest.fixture(scope="module")
def fig10(icub_schema, learnt):
    concepts, pushing = learnt
    hub = ActionHub(concepts)  # a copy of what exploring the body taught, so that other tests do not learn here
    hub.restore(pushing.hub.state())
    w = world(FIG10_FACE, FIG10_BODY)
    before = hub.affordances(w.perceive()["face"])["grasp"]
    outcome = Agent(icub_schema, *learnt, w, actions=hub).achieve(Assemble("face", into="body"))
    return w, outcome, before, hub


def test_fig10_assembly_succeeds_in_the_world(fig10):
    w, outcome, _, _ = fig10
    assert outcome.success, outcome.summary()
    d = np.linalg.norm(w.site_position("face/screw") - w.site_position("body/hole"))
    assert d < ASSEMBLED
    assert outcome.distance == pytest.approx(d, abs=1e-6)


def test_fig10_virtual_actions_come_in_the_papers_order(fig10):
    _, outcome, _, _ = fig10
    seen = kinds(outcome)
    paper = [("grasp", "r_hand", True), ("insert", "r_hand", False),  # 1-2: the default plan fails
             ("reach", "l_hand", True),  # 3: the free left arm reaches the body
             ("push", "l_hand", True),  # 4: the pushing network's prediction
             ("grasp", "r_hand", True), ("insert", "r_hand", True)]  # 5: the assembly in the imagined world
    it = iter(seen)
    assert all(k in it for k in paper), seen  # in this order, with other candidates in between
    default_insert = next(v for v in outcome.virtual_actions if v.kind == "insert")
    assert not default_insert.feasible and default_insert.residual > 0.01  # inferred from the residual


def test_fig10_push_goal_comes_from_simulation(fig10):
    _, outcome, _, _ = fig10
    push = next(s for s in outcome.steps if s.kind == "push")
    va = push.virtual[-1]
    assert va.kind == "push" and va.feasible and len(va.predicted_path) > 1
    # The imagined world after the push has the body where the pushing network predicts it ...
    np.testing.assert_allclose(va.world.position("body"), va.predicted_path[-1])
    # ... and the goal is near it, not at a fixed offset from the face.
    assert np.linalg.norm(va.predicted_path[-1][:2] - np.array(push.target)) <= 0.011
    assembled = next(s for s in outcome.steps if s.kind == "assemble")
    assert assembled.hand == "r_hand" and push.hand == "l_hand"  # roles found by the search


def test_fig10_executes_the_push_first_then_the_assembly(fig10):
    w, outcome, _, _ = fig10
    real = [(a.kind, a.effector) for a in outcome.real_actions if a.kind != "explore"]
    pushes = [i for i, r in enumerate(real) if r == ("push", "l_hand")]
    assert pushes and ("grasp", "r_hand") in real and ("insert", "r_hand") in real
    assert real.index(("grasp", "r_hand")) > pushes[0]
    assert w.object_position("body")[1] > FIG10_BODY[1] + 0.05  # the body was slid towards the face
    assert outcome.plan[0].startswith("push body")


def test_fig10_grasp_is_learnt_by_an_exploratory_grasp(fig10):
    w, outcome, before, hub = fig10
    assert before < AFFORDED  # the hub did not afford grasping the face ...
    assert outcome.explorations and "exploratory grasp of face" in outcome.explorations[0]
    explore = [a for a in outcome.real_actions if a.kind == "explore"]
    assert len(explore) == 1 and explore[0].ok
    assert outcome.real_actions.index(explore[0]) < min(
        i for i, a in enumerate(outcome.real_actions) if a.kind == "push")
    percept = w.perceive()["face"]
    assert hub.affordances(percept)["grasp"] >= AFFORDED  # ... until it tried


def test_the_outcome_explains_the_search(fig10):
    _, outcome, _, _ = fig10
    rejected = [c for c in outcome.considered if not c.feasible]
    assert rejected and all(c.why for c in rejected)
    assert any("insert face into body with r_hand: INFEASIBLE" in c.why for c in rejected)
    assert np.isfinite(outcome.cost) and outcome.cost == pytest.approx(sum(s.cost for s in outcome.steps))
    text = "\n".join(outcome.summary())
    assert "plans considered:" in text and "REJECTED" in text and "cost" in text
    assert outcome.simulations >= len(outcome.virtual_actions) >= 6
    assert outcome.expanded >= 2 and 0 < outcome.simulation_time


def test_no_needless_pushing(icub_schema, learnt):
    w = world(FACE_NEAR, BODY_NEAR)
    outcome = Agent(icub_schema, *learnt, w).achieve(Assemble("face", into="body"))
    assert outcome.success, outcome.summary()
    assert not outcome.pushed
    assert all(a.kind != "push" for a in outcome.real_actions)
    assert [s.kind for s in outcome.steps] == ["assemble"]


def test_the_mirror_image_of_fig10_swaps_the_hands(icub_schema, learnt):
    # Face and body turned by 180 degrees and mirrored left to right.
    w = world((FIG10_FACE[0], -FIG10_FACE[1]), (FIG10_BODY[0], -FIG10_BODY[1]), yaw=np.pi)
    outcome = Agent(icub_schema, *learnt, w).achieve(Assemble("face", into="body"))
    assert outcome.success, outcome.summary()
    steps = [(s.kind, s.hand) for s in outcome.steps]
    assert steps[0] == ("push", "r_hand") and steps[-1] == ("assemble", "l_hand")


def test_honest_failure_executes_nothing_and_leaves_the_world_unchanged(icub_schema, learnt):
    w = world((-0.47, 0.36), (-0.47, -0.36))
    before = w.snapshot()
    hands = {e: w.effector_position(e) for e in w.effectors}
    outcome = Agent(icub_schema, *learnt, w).achieve(Assemble("face", into="body"))
    assert not outcome.success
    assert outcome.real_actions == () and outcome.plan == ()
    assert "INFEASIBLE" in outcome.reason and "mm" in outcome.reason
    failed = [v for v in outcome.virtual_actions if not v.feasible]
    assert failed and all(v.residual > 0.001 for v in failed)
    np.testing.assert_array_equal(w.snapshot().state, before.state)
    for e, p in hands.items():
        np.testing.assert_array_equal(w.effector_position(e), p)


def test_without_a_pushing_network_the_agent_says_so(icub_schema, learnt):
    concepts, _ = learnt
    w = world(FIG10_FACE, FIG10_BODY)
    outcome = Agent(icub_schema, concepts, None, w).achieve(Assemble("face", into="body", effector="r_hand"))
    assert not outcome.success and outcome.real_actions == ()
    assert "no pushing network" in outcome.reason


def test_building_blocks_reach_and_grasp(icub_schema, learnt):
    w = world(FACE_NEAR, BODY_NEAR)
    agent = Agent(icub_schema, *learnt, w)
    out = agent.achieve(Reach("body", effector="l_hand"))
    assert out.success and out.virtual_actions[0].feasible
    out = agent.achieve(Grasp("face", effector="r_hand"))
    assert out.success and w.holding("r_hand") == "face"


def test_building_block_push_is_simulated_then_done(icub_schema, learnt):
    w = world(FIG10_FACE, FIG10_BODY)
    out = Agent(icub_schema, *learnt, w).achieve(Push("body", to=(-0.28, -0.18)))
    assert out.success, out.summary()
    push = next(v for v in out.virtual_actions if v.kind == "push")
    assert push.feasible and push.effector == "l_hand"  # the right hand cannot get behind the body
    np.testing.assert_allclose(push.predicted_path[-1][:2], (-0.28, -0.18), atol=0.011)
    np.testing.assert_allclose(w.object_position("body")[:2], (-0.28, -0.18), atol=0.011)


def test_bad_goals_name_what_is_wrong(icub_schema, learnt):
    agent = Agent(icub_schema, *learnt, world(FACE_NEAR, BODY_NEAR))
    out = agent.achieve(Assemble("face", into="bodx"))  # no object is called so, none resonates with it
    assert not out.success and out.real_actions == () and "'bodx'" in out.reason and "never taught" in out.reason
    with pytest.raises(pmp.errors.UnknownEffectorError):
        agent.achieve(Assemble("face", into="body", effector="r_foot"))
    with pytest.raises(pmp.errors.InvalidParameterError):
        agent.achieve("assemble")  # type: ignore[arg-type]
    with pytest.raises(pmp.errors.InvalidParameterError, match="stick"):
        Agent(agent.schema, *learnt, agent.world, tools={"stick": "a stick"})


def test_working_memory_holds_objects_positions_affordances_and_effectors(icub_schema, learnt):
    concepts, pushing = learnt
    w = world(FACE_NEAR, BODY_NEAR)
    wm = perceive.observe(w, concepts, icub_schema.effectors, actions=pushing.hub)
    assert set(wm.objects) == {"face", "body"}
    # resting on the table: the height from the table and the seen extent (MuJoCo's contact sinks 0.1 mm)
    np.testing.assert_allclose(wm.position("body"), w.object_position("body"), atol=5e-4)
    assert wm["body"].affords("push") and not wm["face"].affords("push")
    assert "push" in wm["body"].tried and "push" not in wm["face"].tried
    assert wm["face"].neuron is not None
    assert set(wm["body"].sites) == {"body/hole"}
    # estimated from the percept and the one seen example, within a millimetre of the world's site
    np.testing.assert_allclose(wm["body"].sites["body/hole"], w.site_position("body/hole"), atol=1e-3)
    assert wm.free_effectors() == ("r_hand", "l_hand")
    wm.couple("l_hand", "a goal")
    assert wm.free_effectors() == ("r_hand",) and not wm.is_free("l_hand")
    wm.release("l_hand")
    assert wm.is_free("l_hand")
