"""Bodies: loaders, groups, limits, and forward kinematics against yourdfpy's independent one."""

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from hypothesis import given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.errors import (
    InvalidConfigurationError,
    RobotLoadError,
    UnknownFrameError,
    UnknownJointError,
    UnknownRobotError,
)
from pmp_schema.robots import example_robots

ROBOTS = {
    "icub": ("icub_description/robots/icub.urdf", ["r_hand", "l_hand"]),
    "panda": ("panda_description/urdf/panda.urdf", ["panda_hand_tcp"]),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", ["tool0"]),
}


@pytest.fixture(scope="module")
def bodies() -> dict[str, tuple[pmp.robots.Body, yourdfpy.URDF]]:
    out = {}
    for name, (rel, _) in ROBOTS.items():
        body = pmp.robots.example_robot(name)
        path = str(example_robots.robots_dir() / rel)
        urdf = yourdfpy.URDF.load(path, load_meshes=False, build_collision_scene_graph=False)
        out[name] = (body, urdf)
    return out


def test_icub_upper_body_is_the_17_dof_body_of_fig5b(icub: pmp.robots.Body) -> None:
    assert icub.nq == 17
    assert set(icub.groups) == {"waist", "left_arm", "right_arm"}
    assert len(icub.groups["waist"]) == 3 and len(icub.groups["right_arm"]) == 7
    assert set(icub.effectors) == {"r_hand", "l_hand"}
    assert not any(n.startswith(("l_hip", "r_knee", "neck")) for n in icub.joint_names)
    q = icub.neutral()
    assert np.all(q >= icub.lower) and np.all(q <= icub.upper)


def test_icub_whole_body_has_legs_and_neck() -> None:
    body = pmp.robots.icub(upper_body=False)
    assert body.nq == 32
    assert {"left_leg", "right_leg", "neck"} <= set(body.groups)


@pytest.mark.parametrize("name", ["icub", "panda", "ur5"])
def test_forward_kinematics_matches_yourdfpy(bodies, name: str) -> None:
    body, urdf = bodies[name]
    rng = np.random.default_rng(7)
    for _ in range(25):
        q = body.random_configuration(rng)
        urdf.update_cfg({j: float(v) for j, v in zip(body.joint_names, q, strict=True)})
        for frame in ROBOTS[name][1]:
            ref = urdf.get_transform(frame_to=frame, frame_from=urdf.base_link)[:3, 3]
            np.testing.assert_allclose(body.frame_position(q, frame), ref, atol=1e-9)


def test_talos_has_two_arms_and_a_torso() -> None:
    body = pmp.robots.example_robot("talos")
    assert {"torso", "left_arm", "right_arm"} <= set(body.groups)
    assert body.nq == 16


def test_unknown_robot_names_the_closest() -> None:
    with pytest.raises(UnknownRobotError, match="panda"):
        pmp.robots.example_robot("pandaa")


def test_unknown_frame_names_the_closest(icub: pmp.robots.Body) -> None:
    with pytest.raises(UnknownFrameError) as info:
        icub.frame_position(icub.neutral(), "r_hnd")
    assert "r_hnd" in str(info.value) and "r_hand" in info.value.closest


def test_configuration_checks(icub: pmp.robots.Body) -> None:
    with pytest.raises(InvalidConfigurationError, match="shape"):
        icub.check_configuration(np.zeros(5))
    q = icub.neutral()
    q[4] = icub.upper[4] + 0.1
    with pytest.raises(InvalidConfigurationError, match=icub.joint_names[4]):
        icub.check_configuration(q)
    q = icub.neutral()
    q[0] = np.nan
    with pytest.raises(InvalidConfigurationError, match="finite"):
        icub.check_configuration(q)


def test_from_urdf_with_groups_and_locks(tmp_path) -> None:
    path = example_robots.robots_dir() / "ur_description/urdf/ur5_robot.urdf"
    body = pmp.robots.from_urdf(
        path, groups={"shoulder": ["shoulder_pan_joint", "shoulder_lift_joint"]},
        locked={"wrist_3_joint": 0.5}, effectors=["tool0"],
    )
    assert body.nq == 5 and "wrist_3_joint" not in body.joint_names
    with pytest.raises(UnknownJointError):
        pmp.robots.from_urdf(path, locked=["no_such_joint"])
    with pytest.raises(RobotLoadError):
        pmp.robots.from_urdf(tmp_path / "missing.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j' type='revolute'>")
    with pytest.raises(RobotLoadError):
        pmp.robots.from_urdf(bad)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_random_configurations_stay_inside_the_limits(seed: int) -> None:
    body = pmp.robots.example_robot("panda")
    q = body.random_configuration(np.random.default_rng(seed))
    assert np.all(q >= body.lower) and np.all(q <= body.upper)


def test_every_listed_robot_loads_or_says_why() -> None:
    loaded = 0
    for name in pmp.robots.available_robots():
        try:
            body = pmp.robots.example_robot(name)
        except RobotLoadError as exc:
            assert name in str(exc)
            continue
        assert body.nq >= 1 and body.effectors
        loaded += 1
    assert loaded >= 30


# Curated robots: moving joints, groups (name -> size), effectors, joints that load from continuous ones.
CURATED = {
    "baxter": (14, {"left_arm": 7, "right_arm": 7}, ("left_gripper", "right_gripper"), ()),
    "pr2": (15, {"torso": 1, "left_arm": 7, "right_arm": 7}, ("l_gripper_tool_frame", "r_gripper_tool_frame"),
            ("l_forearm_roll_joint", "l_wrist_roll_joint", "r_forearm_roll_joint", "r_wrist_roll_joint")),
    "kinova": (6, {"arm": 6}, ("j2s6s200_end_effector",),
               ("j2s6s200_joint_1", "j2s6s200_joint_4", "j2s6s200_joint_6")),
    "z1": (6, {"arm": 6}, ("gripperMover",), ()),
    "xarm": (7, {"arm": 7}, ("link_eef",), ()),
    "so_arm": (5, {"arm": 5}, ("gripper_frame_link",), ()),
    "g1": (17, {"waist": 3, "left_arm": 7, "right_arm": 7}, ("left_rubber_hand", "right_rubber_hand"), ()),
    "tiago": (8, {"torso": 1, "arm": 7}, ("hand_tool_link", "arm_tool_link"), ()),
    "tiago_dual": (15, {"torso": 1, "left_arm": 7, "right_arm": 7}, ("hand_left_tool_link", "hand_right_tool_link"),
                   ()),
}


@pytest.mark.parametrize("name", sorted(CURATED))
def test_curated_robot_loads_and_its_effectors_move(name: str) -> None:
    nq, groups, effectors, continuous = CURATED[name]
    body = pmp.robots.example_robot(name)
    assert body.nq == nq and body.model.nv == nq
    assert {g: len(j) for g, j in body.groups.items()} == groups
    assert body.effectors == effectors
    assert sorted(body.continuous) == sorted(continuous)
    assert body.effector_candidates()[0] in effectors
    for joint in continuous:
        i = body.joint_names.index(joint)
        np.testing.assert_allclose([body.lower[i], body.upper[i]], [-np.pi, np.pi])
    # every effector moves with its own joints: central differences of FK equal Pinocchio's Jacobian
    q = body.random_configuration(np.random.default_rng(4))
    pin.computeJointJacobians(body.model, body.data, q)
    pin.updateFramePlacements(body.model, body.data)
    eps = 1e-6
    for effector in effectors:
        jac = pin.getFrameJacobian(body.model, body.data, body.frame_id(effector), pin.LOCAL_WORLD_ALIGNED)[:3]
        fd = np.empty((3, body.nq))
        for i in range(body.nq):
            dq = np.zeros(body.nq)
            dq[i] = eps
            lo, hi = np.clip(q - dq, body.lower, body.upper), np.clip(q + dq, body.lower, body.upper)
            fd[:, i] = (body.frame_position(hi, effector) - body.frame_position(lo, effector)) / (hi[i] - lo[i])
        np.testing.assert_allclose(fd, jac, atol=1e-6)
        assert np.count_nonzero(np.linalg.norm(fd, axis=0) > 1e-3) >= 5


@pytest.mark.parametrize(("name", "rel", "frame"), [
    ("kinova", "kinova_description/robots/kinova.urdf", "j2s6s200_end_effector"),
    ("pr2", "pr2_description/urdf/pr2.urdf", "r_gripper_tool_frame"),
])
def test_continuous_joints_turn_as_yourdfpy_turns_them(name: str, rel: str, frame: str) -> None:
    body = pmp.robots.example_robot(name)
    urdf = yourdfpy.URDF.load(str(example_robots.robots_dir() / rel), load_meshes=False,
                              build_collision_scene_graph=False)
    assert set(body.locked.values()) <= {"finger", "head"}  # locked at 0, inside their limits
    rng = np.random.default_rng(8)
    for _ in range(10):
        q = body.random_configuration(rng)
        cfg = {j: 0.0 for j in urdf.actuated_joint_names}
        cfg.update({j: float(v) for j, v in zip(body.joint_names, q, strict=True)})
        urdf.update_cfg(cfg)
        ref = urdf.get_transform(frame_to=frame, frame_from=urdf.base_link)[:3, 3]
        np.testing.assert_allclose(body.frame_position(q, frame), ref, atol=1e-9)


def test_baxter_locks_head_and_fingers_and_names_its_grippers() -> None:
    body = pmp.robots.example_robot("baxter")
    assert body.locked["head_pan"] == "head"
    assert [j for j, why in body.locked.items() if why == "finger"] == [
        "l_gripper_l_finger_joint", "l_gripper_r_finger_joint", "r_gripper_l_finger_joint", "r_gripper_r_finger_joint"]
    assert "head: head_pan" in repr(body)
    with pytest.raises(UnknownFrameError) as info:
        pmp.BodySchema(body, effectors=["left_grippr"])
    assert info.value.closest[0] == "left_gripper" and "universe" not in str(info.value)


def test_tiago_locks_its_wheels_and_hand() -> None:
    body = pmp.robots.example_robot("tiago")
    assert {body.locked[j] for j in ("wheel_left_joint", "wheel_right_joint")} == {"wheel"}
    assert sum(why == "finger" for why in body.locked.values()) == 36
    assert not body.continuous  # the wheels were the only continuous joints


def _reach_rate(body: pmp.robots.Body, effectors: list[str], groups: list[str], n: int, seed: int) -> float:
    schema = pmp.BodySchema(body, effectors=effectors)
    joints = body.group_joints(groups)
    rng = np.random.default_rng(seed)
    ok = 0
    for _ in range(n):
        x = schema.forward(body.random_configuration(rng, joints=joints))
        r = schema.reach({e: x[e] for e in effectors})
        assert np.all(r.q >= body.lower - 1e-12) and np.all(r.q <= body.upper + 1e-12)
        ok += r.reached and max(r.error.values()) < 1e-3
    return ok / n


# so_arm's pan turns +-110 deg: targets behind its base are reached by folding back over it (the
# retries, test_schema_retries.py); some of the others need the gripper inside its own links (bench: ~97 %).
ARMS = {
    "kinova": (["j2s6s200_end_effector"], ["arm"], 0.98), "z1": (["gripperMover"], ["arm"], 0.98),
    "xarm": (["link_eef"], ["arm"], 0.98), "so_arm": (["gripper_frame_link"], ["arm"], 0.94),
    "tiago": (["hand_tool_link"], ["torso", "arm"], 0.98),
    "g1": (["right_rubber_hand"], ["waist", "right_arm"], 0.98),
    "pr2": (["r_gripper_tool_frame"], ["torso", "right_arm"], 0.98),
}


@pytest.mark.parametrize("name", sorted(ARMS))
def test_every_curated_arm_reaches_random_reachable_targets(name: str) -> None:
    effectors, groups, rate = ARMS[name]
    assert _reach_rate(pmp.robots.example_robot(name), effectors, groups, 150, seed=11) >= rate


def test_baxter_reaches_with_both_arms_at_once() -> None:
    body = pmp.robots.example_robot("baxter")
    assert _reach_rate(body, ["left_gripper", "right_gripper"], ["left_arm", "right_arm"], 60, seed=12) >= 59 / 60


def test_a_urdf_whose_joint_and_link_share_a_name_says_why_it_cannot_lock_it() -> None:
    # so100 names both a joint and a link "gripper": Pinocchio cannot reduce the model by that joint
    path = example_robots.robots_dir() / "so_arm_description/urdf/so100.urdf"
    with pytest.raises(RobotLoadError, match="cannot lock joints \\['gripper'\\]"):
        pmp.robots.from_urdf(path)
    assert pmp.robots.from_urdf(path, groups={"arm": ["shoulder_pan", "gripper"]}).nq == 6


def test_collision_model_holds_every_collision_element_of_the_urdf():
    import xml.etree.ElementTree as ET

    body = pmp.robots.example_robot("ur5")
    geom = body.collision_model
    assert geom is body.collision_model  # loaded once
    urdf = example_robots.robots_dir() / "ur_description" / "urdf" / "ur5_robot.urdf"
    links = {link.get("name"): len(link.findall("collision")) for link in ET.parse(urdf).getroot().iter("link")}
    assert geom.ngeoms == sum(links.values()) > 0
    assert sorted({g.name.rsplit("_", 1)[0] for g in geom.geometryObjects}) == sorted(k for k, v in links.items() if v)
