"""The Fig. 10 scenario and its variants, with the real world, body schema, concept and pushing networks."""

import numpy as np
import pytest

import pmp_schema as pmp
from pmp_schema.reasoning import ASSEMBLED, Agent, Assemble, Grasp, Reach, WorkingMemory
from pmp_schema.world import Tabletop, catalog

FACE = (-0.25, 0.15)
BODY_FAR_RIGHT = (-0.28, -0.28)  # left hand only: the Fig. 10 layout
BODY_NEAR = (-0.27, -0.02)  # within the right hand's reach already
BODY_OUT = (-0.46, -0.36)  # beyond both arms


def world(body_xy, face_xy=FACE):
    return Tabletop(objects=[catalog("face", position=face_xy), catalog("body", position=body_xy)])


@pytest.fixture(scope="module")
def fig10(icub_schema, learnt):
    w = world(BODY_FAR_RIGHT)
    outcome = Agent(icub_schema, *learnt, w).achieve(Assemble("face", into="body"))
    return w, outcome


def kinds(outcome):
    return [(v.kind, v.effector, v.feasible) for v in outcome.virtual_actions]


def test_fig10_assembly_succeeds_in_the_world(fig10):
    w, outcome = fig10
    assert outcome.success, outcome.summary()
    d = np.linalg.norm(w.site_position("face/screw") - w.site_position("body/hole"))
    assert d < ASSEMBLED
    assert outcome.distance == pytest.approx(d, abs=1e-6)


def test_fig10_virtual_actions_come_in_the_papers_order(fig10):
    _, outcome = fig10
    assert kinds(outcome)[:6] == [
        ("grasp", "r_hand", True), ("insert", "r_hand", False),  # 1-2: the default plan fails
        ("reach", "l_hand", True),  # 3: the free left arm reaches the body
        ("push", "l_hand", True),  # 4: the pushing network's prediction
        ("grasp", "r_hand", True), ("insert", "r_hand", True),  # 5: the assembly in the imagined world
    ]
    default_insert = outcome.virtual_actions[1]
    assert default_insert.residual > 0.01  # inferred from the residual, not from a rule
    push = outcome.virtual_actions[3]
    assert push.predicted_path.shape[1] == 3 and len(push.predicted_path) > 1
    # The imagined world after the push has the body where the pushing network predicts it.
    np.testing.assert_allclose(push.world.position("body"), push.predicted_path[-1])


def test_fig10_executes_the_push_first_then_the_assembly(fig10):
    w, outcome = fig10
    real = [(a.kind, a.effector) for a in outcome.real_actions]
    assert real[0] == ("push", "l_hand")
    assert ("grasp", "r_hand") in real and ("insert", "r_hand") in real
    assert real.index(("grasp", "r_hand")) > real.index(("push", "l_hand"))
    assert w.object_position("body")[1] > BODY_FAR_RIGHT[1] + 0.05  # the body was slid towards the face
    assert outcome.plan[0].startswith("push body")


def test_thinking_is_counted_and_much_cheaper_than_acting(fig10):
    _, outcome = fig10
    assert outcome.simulations >= len(outcome.virtual_actions) >= 6
    assert 0 < outcome.simulation_time
    # Both wall times come from the same run: a property of the design, with a generous factor.
    assert outcome.simulation_time * 3 < outcome.execution_time


def test_no_needless_pushing(icub_schema, learnt):
    w = world(BODY_NEAR)
    outcome = Agent(icub_schema, *learnt, w).achieve(Assemble("face", into="body"))
    assert outcome.success, outcome.summary()
    assert kinds(outcome) == [("grasp", "r_hand", True), ("insert", "r_hand", True)]
    assert not outcome.pushed
    assert all(a.kind != "push" and a.effector == "r_hand" for a in outcome.real_actions)


def test_honest_failure_executes_nothing_and_leaves_the_world_unchanged(icub_schema, learnt):
    w = world(BODY_OUT)
    before = w.snapshot()
    positions = {n: w.object_position(n) for n in w.objects}
    hands = {e: w.effector_position(e) for e in w.effectors}
    outcome = Agent(icub_schema, *learnt, w).achieve(Assemble("face", into="body"))
    assert not outcome.success
    assert outcome.real_actions == ()
    assert outcome.plan == ()
    assert "reach body with l_hand: INFEASIBLE" in outcome.reason and "mm" in outcome.reason
    failed = [v for v in outcome.virtual_actions if not v.feasible]
    assert failed[-1].kind == "reach" and failed[-1].effector == "l_hand" and failed[-1].residual > 0.001
    np.testing.assert_array_equal(w.snapshot().state, before.state)
    for n, p in positions.items():
        np.testing.assert_array_equal(w.object_position(n), p)
    for e, p in hands.items():
        np.testing.assert_array_equal(w.effector_position(e), p)


def test_without_a_pushing_network_the_agent_says_so(icub_schema, learnt):
    concepts, _ = learnt
    w = world(BODY_FAR_RIGHT)
    outcome = Agent(icub_schema, concepts, None, w).achieve(Assemble("face", into="body"))
    assert not outcome.success and outcome.real_actions == ()
    assert "no pushing network" in outcome.reason


def test_building_blocks_reach_and_grasp(icub_schema, learnt):
    w = world(BODY_NEAR)
    agent = Agent(icub_schema, *learnt, w)
    out = agent.achieve(Reach("body", effector="l_hand"))
    assert out.success and out.virtual_actions[0].feasible
    out = agent.achieve(Grasp("face", effector="r_hand"))
    assert out.success and w.holding("r_hand") == "face"


def test_bad_goals_name_what_is_wrong(icub_schema, learnt):
    agent = Agent(icub_schema, *learnt, world(BODY_NEAR))
    with pytest.raises(pmp.errors.UnknownObjectError, match="bodx"):
        agent.achieve(Assemble("face", into="bodx"))
    with pytest.raises(pmp.errors.UnknownEffectorError):
        agent.achieve(Assemble("face", into="body", effector="r_foot"))
    with pytest.raises(pmp.errors.InvalidParameterError):
        agent.achieve("assemble")  # type: ignore[arg-type]


def test_working_memory_holds_objects_positions_affordances_and_effectors(icub_schema, learnt):
    concepts, pushing = learnt
    w = world(BODY_NEAR)
    wm = WorkingMemory.observe(w, concepts, icub_schema.effectors, actions=pushing.hub)
    assert set(wm.objects) == {"face", "body"}
    np.testing.assert_allclose(wm.position("body"), w.object_position("body"))
    assert wm["body"].affords("push") and not wm["face"].affords("push")
    assert wm["face"].neuron is not None
    assert set(wm["body"].sites) == {"body/hole"}
    assert wm.free_effectors() == ("r_hand", "l_hand")
    wm.couple("l_hand", "a goal")
    assert wm.free_effectors() == ("r_hand",) and not wm.is_free("l_hand")
    wm.release("l_hand")
    assert wm.is_free("l_hand")
