"""Task constraints superposed at run time: obstacles, wrist pose."""

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.errors import InvalidParameterError, InvalidTargetError, UnknownFrameError


@pytest.fixture(scope="module")
def arm(icub) -> pmp.BodySchema:
    return pmp.BodySchema(icub, effectors=["r_hand"])


@pytest.mark.parametrize("mode", ["covert", "overt"])
@pytest.mark.parametrize("offset", [(-0.15, 0.05, -0.10), (-0.10, -0.12, 0.0), (-0.05, 0.10, -0.15)])
def test_sphere_on_the_straight_path_is_avoided_and_the_target_still_reached(icub, arm, mode, offset) -> None:
    start = arm.forward(icub.neutral())["r_hand"]
    target = start + np.array(offset)
    sphere = pmp.fields.Obstacle.sphere((start + target) / 2, 0.03, margin=0.01)
    free = arm.reach({"r_hand": target}, mode="overt")
    assert min(sphere.clearance(p)[0] for p in free.x["r_hand"]) < 0  # without it, the path goes through
    r = arm.reach({"r_hand": target}, fields=[sphere], mode=mode)
    assert r.reached and r.error["r_hand"] < 1e-3
    centre = sphere.centre
    dist = np.linalg.norm(r.x["r_hand"] - centre, axis=1)
    assert np.all(dist >= 0.03 + 0.01 - 1e-4)


def _deepest(ob: pmp.fields.Obstacle, r: pmp.Rollout) -> float:
    """The least clearance (m) of the rollout's effectors over every sample, the terminal hold's included."""
    return min(ob.clearance(p)[0] for x in r.x.values() for p in x)


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), direction=st.tuples(*[st.floats(-1.0, 1.0)] * 3),
       depth=st.floats(0.0, 0.9), radius=st.floats(0.01, 0.06), margin=st.floats(0.0, 0.02),
       stiffness=st.sampled_from([0.0, 2.0]), mode=st.sampled_from(["covert", "overt"]))
def test_a_target_inside_an_obstacle_is_not_reached_and_the_clearance_holds(
        icub, arm, seed, direction, depth, radius, margin, stiffness, mode) -> None:
    target = arm.forward(icub.random_configuration(np.random.default_rng(seed),
                                                   joints=icub.group_joints(["waist", "right_arm"])))["r_hand"]
    d = np.array(direction)
    assume(np.linalg.norm(d) > 0.1)
    # the centre lies within depth * (radius + margin - 2 mm) of the target: the target is >= 2 mm inside
    centre = target + depth * (radius + margin - 0.002) * d / np.linalg.norm(d)
    ob = pmp.fields.Obstacle.sphere(centre, radius, margin=margin, stiffness=stiffness)
    assume(ob.clearance(arm.forward(icub.neutral())["r_hand"])[0] > 0)  # the hand starts outside
    r = arm.reach({"r_hand": target}, fields=[ob], mode=mode)
    inside = -ob.clearance(target)[0]
    assert not r.reached
    assert _deepest(ob, r) >= -1e-5  # m: contacts hold to 1 um, pressed back in at most three steps
    assert r.error["r_hand"] >= inside - 1e-5 > r.tolerance  # the residual is the honest distance


def test_the_last_step_does_not_press_the_hand_into_an_obstacle(icub, arm) -> None:
    # found at random: the pull towards a target 5.6 cm inside used to slide the hand along the
    # contact while it was pressed back onto the surface, and it ended 2.3 mm inside at t = T
    target = np.array([-0.28795011560109746, 0.3820160181377894, 0.00378050044969758])
    ob = pmp.fields.Obstacle.sphere([-0.29080645239454134, 0.3762304433823549, -0.002481450614498],
                                    0.04866322990206341, margin=0.01642453212155845, stiffness=2.0)
    r = arm.reach({"r_hand": target}, fields=[ob], mode="overt")
    assert not r.reached and _deepest(ob, r) >= -1e-5


def test_the_hold_does_not_end_inside_a_contact_it_cannot_press_out_of(icub, arm) -> None:
    # found at random: a random restart's Gauss-Newton hold at t = T ended 6 mm inside the clearance of a
    # sphere around a point 2.7 cm from the target, after three steps that did not press it back out
    target = arm.forward(icub.random_configuration(np.random.default_rng(2570729),
                                                   joints=icub.group_joints(["waist", "right_arm"])))["r_hand"]
    ob = pmp.fields.Obstacle.sphere(target + np.array([0.0, -0.00259033203125, 0.0]), 0.015625, margin=0.01953125,
                                    stiffness=0.0)
    r = arm.reach({"r_hand": target}, fields=[ob])
    assert not r.reached and _deepest(ob, r) >= -1e-5


def test_box_and_capsule_keep_their_clearance(icub, arm) -> None:
    start = arm.forward(icub.neutral())["r_hand"]
    target = start + np.array([-0.12, 0.0, -0.12])
    mid = (start + target) / 2
    for ob in (pmp.fields.Obstacle.box(mid, (0.02, 0.06, 0.02), margin=0.01),
               pmp.fields.Obstacle.capsule(mid - [0, 0.05, 0], mid + [0, 0.05, 0], 0.02, margin=0.01)):
        r = arm.reach({"r_hand": target}, fields=[ob], mode="overt")
        assert r.reached
        assert min(ob.clearance(p)[0] for p in r.x["r_hand"]) >= -1e-4


def test_obstacle_guarding_a_link_bends_the_body(icub, arm) -> None:
    """An obstacle on the forearm's path: without it the forearm's mesh goes through; with it the body bends round."""
    start = arm.forward(icub.neutral())["r_hand"]
    target = start + np.array([-0.1, 0.05, -0.1])
    elbow = icub.frame_position(icub.neutral(), "r_forearm")
    ob = pmp.fields.Obstacle.sphere(elbow + np.array([-0.092, 0.016, -0.074]), 0.03, margin=0.005,
                                    effectors=(), links=("r_forearm",))
    plain = arm.reach({"r_hand": target}, mode="overt")
    assert icub.volume.check(plain.q, (ob,), False) < -0.02
    r = arm.reach({"r_hand": target}, fields=[ob], mode="overt")
    assert r.reached and r.collision_free and r.min_distance > 0.0


def test_full_wrist_pose_on_random_reachable_poses(icub, arm) -> None:
    rng = np.random.default_rng(11)
    n, ok = 100, 0
    for _ in range(n):
        q = icub.random_configuration(rng, joints=icub.group_joints(["waist", "right_arm"]))
        pose = icub.frame_placement(q, "r_hand")
        r = arm.reach({"r_hand": pose.translation}, fields=[pmp.fields.Orientation("r_hand", rotation=pose.rotation)])
        final = icub.frame_placement(r.q_final, "r_hand")
        angle = np.linalg.norm(pin.log3(pose.rotation @ final.rotation.T))
        good = r.error["r_hand"] < 1e-3 and angle < np.deg2rad(3)
        assert good == r.reached  # the verdict is honest about both position and orientation
        ok += good
    assert ok / n >= 0.95


def test_palm_down_axis_goal(icub, arm) -> None:
    start = arm.forward(icub.neutral())["r_hand"]
    palm_down = pmp.fields.Orientation("r_hand", axis=(0, 1, 0), direction=(0, 0, -1))
    r = arm.reach({"r_hand": start + np.array([-0.1, 0.0, -0.1])}, fields=[palm_down])
    assert r.reached
    axis = icub.frame_placement(r.q_final, "r_hand").rotation @ np.array([0, 1, 0])
    assert np.degrees(np.arccos(np.clip(axis @ [0, 0, -1], -1, 1))) < 3.0
    assert r.moment["r_hand"].shape == (len(r.t), 3)


def test_bad_constraints() -> None:
    with pytest.raises(InvalidParameterError):
        pmp.fields.Obstacle.sphere((0, 0, 0), -0.1)
    with pytest.raises(InvalidTargetError):
        pmp.fields.Obstacle.sphere((0, np.nan, 0), 0.1)
    with pytest.raises(InvalidTargetError):
        pmp.fields.Orientation("r_hand", rotation=np.ones((3, 3)))
    with pytest.raises(InvalidTargetError):
        pmp.fields.Orientation("r_hand", axis=(0, 0, 0), direction=(0, 0, 1))


def test_orientation_of_an_unknown_effector(arm) -> None:
    with pytest.raises(UnknownFrameError):
        arm.reach({"r_hand": [-0.2, 0.1, 0.0]}, fields=[pmp.fields.Orientation("l_hand", axis=(0, 1, 0),
                                                                               direction=(0, 0, 1))])


def test_joint_velocity_bounds_hold_at_every_interval(icub, arm) -> None:
    start = arm.forward(icub.neutral())["r_hand"]
    target = start + np.array([-0.12, 0.08, -0.12])
    free = arm.reach({"r_hand": target}, mode="overt")
    fastest = np.max(np.abs(np.diff(free.q, axis=0)) / np.diff(free.t)[:, None])
    bound = 0.5 * fastest
    r = arm.reach({"r_hand": target}, fields=[pmp.fields.JointVelocity(bound)], mode="overt", duration=1.0)
    speeds = np.abs(np.diff(r.q, axis=0)) / np.diff(r.t)[:, None]
    assert speeds.max() <= bound * (1 + 1e-9)
    assert r.t[-1] == pytest.approx(1.0)
    slow = arm.reach({"r_hand": target}, fields=[pmp.fields.JointVelocity(bound)], mode="overt", duration=3.0)
    assert slow.reached  # given time, the bounded movement gets there
    roomy = arm.reach({"r_hand": target}, fields=[pmp.fields.JointVelocity(10 * fastest)], mode="overt")
    assert roomy.reached and roomy.error["r_hand"] < 1e-3
    with pytest.raises(InvalidParameterError):
        pmp.fields.JointVelocity(-1.0)
