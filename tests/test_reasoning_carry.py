"""A robot hand's carry: the part turned into the hole's axis, the grasp's pose kept, the hand clear of the hole."""

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from pmp_schema.errors import InvalidParameterError
from pmp_schema.reasoning.imagine import Simulator
from pmp_schema.reasoning.insertion import EDGE, HAND_CLEARANCE, RUN_UP, SKIM, grasp_shift, hole_axis, waypoints
from pmp_schema.reasoning.wrist import CARRY_TOLERANCE
from pmp_schema.robots.hand_depth import hand_depth, hand_reach
from pmp_schema.world import Tabletop

#: The catalog's face (screw out of its +y side) and body (hole in its -y side), half widths (m).
FACE_HALF, BODY_HALF = 0.03, 0.03


def _sides(centre, yaw, half, sign):
    """The point ``half`` out of an object's +y (sign 1) or -y (sign -1) side, the object turned by ``yaw``."""
    return np.asarray(centre) + Rotation.from_euler("z", yaw).apply([0.0, sign * half, 0.0])


@settings(max_examples=60, deadline=None)
@given(face_yaw=st.floats(-np.pi, np.pi), body_yaw=st.floats(-np.pi, np.pi))
def test_the_part_is_turned_until_its_screw_points_into_the_turned_hole(face_yaw, body_yaw):
    face, body = np.array([-0.25, 0.2, -0.1225]), np.array([-0.28, -0.05, -0.105])
    screw, hole = _sides(face, face_yaw, FACE_HALF, 1), _sides(body, body_yaw, BODY_HALF, -1)
    hole[2] = screw[2]
    into = hole_axis(hole, body)
    np.testing.assert_allclose(into, Rotation.from_euler("z", body_yaw).apply([0.0, 1.0, 0.0]), atol=1e-12)
    wp = waypoints(part_centre=face, part_extents=(0.06, 0.06, 0.015), screw=screw, hole=hole, tallest=-0.08,
                   into=into)
    # The part turned by wp.turn about the vertical through the hand: its screw along the hole's axis.
    turned = Rotation.from_euler("z", wp.turn)
    screw_dir = turned.apply(screw - face)
    np.testing.assert_allclose(screw_dir / np.linalg.norm(screw_dir), into, atol=1e-9)
    np.testing.assert_allclose(wp.offset, turned.apply(screw - wp.grasp), atol=1e-12)
    # The turned screw's tip ends at the hole's mouth after a run-up along the hole's axis.
    np.testing.assert_allclose(wp.insert + wp.offset, hole + [0.0, 0.0, SKIM], atol=1e-12)
    np.testing.assert_allclose(wp.insert - wp.pre, RUN_UP * into, atol=1e-12)
    assert abs(wp.turn) <= np.pi + 1e-12
    assert abs(np.angle(np.exp(1j * (wp.turn - (body_yaw - face_yaw))))) < 1e-9


def test_without_a_holes_axis_the_part_keeps_its_heading():
    face, screw = np.array([-0.25, 0.2, -0.1225]), np.array([-0.25, 0.23, -0.1225])
    hole = np.array([-0.33, -0.05, -0.1225])  # a hole facing -x: a floating hand cannot turn the part to it
    wp = waypoints(part_centre=face, part_extents=(0.06, 0.06, 0.015), screw=screw, hole=hole, tallest=-0.08)
    assert wp.turn == 0.0
    np.testing.assert_allclose(wp.insert - wp.pre, [0.0, RUN_UP, 0.0])


def test_a_hole_over_its_objects_centre_has_no_axis():
    with pytest.raises(InvalidParameterError, match="not in the side"):
        hole_axis(np.array([-0.3, 0.1, -0.08]), np.array([-0.3, 0.1, -0.105]))


def _turn(body, q0, q1, effector):
    """The rotation (rad) of an effector's frame between two postures."""
    r0, r1 = body.frame_placement(q0, effector).rotation, body.frame_placement(q1, effector).rotation
    return r1 @ r0.T


def test_an_imagined_carry_keeps_the_grasps_wrist_pose_as_the_robots_hand_does(icub_schema):
    body, q0 = icub_schema.body, icub_schema.body.neutral()
    top = np.array([-0.27, 0.31, -0.07])
    across = [top + [0.0, 0.0, 0.08], np.array([-0.28, 0.0, 0.01]), np.array([-0.28, 0.0, -0.07])]
    turns = {}
    for kept in (False, True):
        sim = Simulator(icub_schema, wrist=kept)
        pick = sim.chain("r_hand", (top + [0.0, 0.0, 0.05], top), q0)
        assert pick.feasible
        carry = sim.chain("r_hand", across, pick.q_final, fields=sim.carrying("r_hand", pick.q_final))
        assert carry.feasible, carry
        turns[kept] = max(np.linalg.norm(pin.log3(_turn(body, pick.q_final, r.q_final, "r_hand")))
                          for r in carry.rollouts)
    # The bare body schema turns the hand carrying across the body (measured 63 degrees): the robot's hand,
    # holding its wrist, would not be where imagination put it.
    assert turns[False] > 3 * CARRY_TOLERANCE
    assert turns[True] < CARRY_TOLERANCE


def test_an_imagined_carry_turns_the_part_by_the_turn_the_hole_needs(icub_schema):
    body, q0 = icub_schema.body, icub_schema.body.neutral()
    sim = Simulator(icub_schema, wrist=True)
    top = np.array([-0.25, 0.15, -0.07])
    pick = sim.chain("r_hand", (top + [0.0, 0.0, 0.05], top), q0)
    assert sim.carrying("r_hand", pick.q_final) and not Simulator(icub_schema).carrying("r_hand", pick.q_final)
    for turn in (-0.6, 0.4):
        carry = sim.chain("r_hand", [top + [0.0, 0.0, 0.06]], pick.q_final,
                          fields=sim.carrying("r_hand", pick.q_final, turn=turn))
        assert carry.feasible
        rot = _turn(body, pick.q_final, carry.q_final, "r_hand")
        want = Rotation.from_euler("z", turn).as_matrix()
        assert np.linalg.norm(pin.log3(rot @ want.T)) < CARRY_TOLERANCE
        assert abs(Rotation.from_matrix(rot).as_euler("zyx")[0] - turn) < CARRY_TOLERANCE


def _mujoco_reach(world, hand, direction):
    """How far the world's (MuJoCo's) geoms of a hand reach from its site along a direction: the reference."""
    m, d = world.model, world.data
    arm = world._robot()
    origin, out = d.site_xpos[arm.sites[hand]], -np.inf
    for g in arm.hand_geoms[hand]:
        rot, pos = d.geom_xmat[g].reshape(3, 3), d.geom_xpos[g]
        mesh = int(m.geom_dataid[g])
        first, count = int(m.mesh_vertadr[mesh]), int(m.mesh_vertnum[mesh])
        out = max(out, float(np.max((m.mesh_vert[first:first + count] @ rot.T + pos - origin) @ direction)))
    return out


def test_the_hands_reach_along_a_direction_is_the_worlds(icub):
    rng = np.random.default_rng(5)
    for q in [icub.neutral(), *(icub.random_configuration(rng) for _ in range(2))]:
        world = Tabletop([], robot=icub, q0=q)
        for hand in ("r_hand", "l_hand"):
            for angle in rng.uniform(-np.pi, np.pi, 3):
                d = np.array([np.cos(angle), np.sin(angle), 0.0])
                assert hand_reach(icub, hand, world.q, d) == pytest.approx(_mujoco_reach(world, hand, d), abs=1e-6)
            # straight down it is the hand's depth below its frame
            assert hand_reach(icub, hand, world.q, np.array([0.0, 0.0, -2.0])) == pytest.approx(
                hand_depth(icub, hand, world.q), abs=1e-9)
    with pytest.raises(InvalidParameterError, match="direction"):
        hand_reach(icub, "r_hand", icub.neutral(), np.zeros(3))


@settings(max_examples=60, deadline=None)
@given(reach=st.floats(0.0, 0.12), yaw=st.floats(-np.pi, np.pi), half=st.floats(0.015, 0.06))
def test_a_hand_grasps_far_enough_behind_to_clear_the_hole_s_object_or_at_the_edge(reach, yaw, half):
    centre = np.array([-0.25, 0.2, -0.1225])
    screw = _sides(centre, yaw, half + 0.02, 1)  # a 2 cm screw out of the +y side
    shift = grasp_shift(reach, centre=centre, extents=(2 * half, 2 * half, 0.015), screw=screw)
    axis = (screw - centre)[:2] / np.linalg.norm((screw - centre)[:2])
    back = -float(shift @ axis)
    np.testing.assert_allclose(shift, -back * axis, atol=1e-12)  # straight back, away from the screw
    assert -1e-12 <= back <= half - EDGE + 1e-12  # the frame stays over the top, EDGE inside its edge
    # From where it grasps, the hand reaches HAND_CLEARANCE short of the screw's tip (where the hole's
    # object begins), unless it grasps at the centre already clear, or at the edge.
    room = (half + 0.02 + back) - reach
    if 1e-12 < back < half - EDGE - 1e-12:
        assert room == pytest.approx(HAND_CLEARANCE, abs=1e-9)
    elif back <= 1e-12:
        assert room >= HAND_CLEARANCE - 1e-9


def test_a_robot_hand_comes_down_behind_the_part_in_imagination(icub_schema):
    from reasoning_scenarios import FIG10_FACE, world

    from pmp_schema.concepts import ConceptNetwork
    from pmp_schema.reasoning import perceive
    from pmp_schema.reasoning.imagine import table_obstacle
    from pmp_schema.reasoning.simulate import Deliberation

    w = world(FIG10_FACE, (-0.25, 0.0))
    wm = perceive.observe(w, ConceptNetwork(seed=0), icub_schema.effectors)
    sim = Simulator(icub_schema, keep_out=table_obstacle(w.table), self_collision=False, wrist=True)
    think = Deliberation(sim, wm, w, None)
    im = wm.imagined()
    centre, screw = im.position("face"), im.site("face/screw")
    chain, radius, shift = think.come_down("face", "r_hand", im, icub_schema.body.neutral(), screw=screw)
    assert chain.feasible and radius > 0.03
    axis = (screw - centre)[:2] / np.linalg.norm((screw - centre)[:2])
    assert float(shift @ axis) < -0.005  # behind the centre: this hand reaches far towards the screw
    hand = icub_schema.forward(chain.q_final)["r_hand"]
    np.testing.assert_allclose(hand[:2], centre[:2] + shift, atol=1.5e-3)
    # At the grasp the hand stays clear of where the hole's object will be, within the posture's change.
    tip = float((screw - centre)[:2] @ axis) - float(shift @ axis)
    reach = hand_reach(icub_schema.body, "r_hand", chain.q_final, np.array([*axis, 0.0]))
    assert reach < tip
    plain = think.come_down("face", "r_hand", im, icub_schema.body.neutral())
    assert plain[2] is None
