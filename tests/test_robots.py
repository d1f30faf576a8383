"""Bodies: loaders, groups, limits, and forward kinematics against yourdfpy's independent one."""

import numpy as np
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


@pytest.mark.parametrize("name", ["xarm", "z1"])
def test_a_generic_example_robot_reaches(name: str) -> None:
    body = pmp.robots.example_robot(name)
    schema = pmp.BodySchema(body, effectors=[body.effectors[0]])
    rng = np.random.default_rng(2)
    ok = 0
    for _ in range(30):
        target = schema.forward(body.random_configuration(rng))[body.effectors[0]]
        ok += schema.reach({body.effectors[0]: target}).reached
    assert ok >= 27
