"""Bad input at the body schema's public entry points: a clear PmpError before anything reaches the engine."""

from pathlib import Path

import numpy as np
import pytest

import pmp_schema as pmp
from pmp_schema.errors import (
    InvalidConfigurationError,
    InvalidParameterError,
    InvalidTargetError,
    InvalidTypeError,
    LimitExceededError,
    PmpError,
    RobotLoadError,
    UndrivenEffectorError,
    UnknownFrameError,
    UnknownJointError,
    UnknownRobotError,
)
from pmp_schema.fields import JointVelocity, Obstacle, Orientation, Posture
from pmp_schema.modes import RETRIES
from pmp_schema.network.checks import MAX_SAMPLES
from pmp_schema.network.settings import RelaxationSettings

TARGET = {"r_hand": [-0.30, 0.12, -0.02]}


def arm_urdf(n: int) -> str:
    """A planar arm of n revolute joints (limits +-2 rad), 0.3 m links, ending in a frame "hand"."""
    inertial = ('<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" '
                'iyz="0"/></inertial>')
    links = ['<link name="base"/>', '<link name="hand"/>'] + [f'<link name="l{i}">{inertial}</link>' for i in range(n)]
    joints = [
        f'<joint name="j{i}" type="revolute"><parent link="{"base" if i == 0 else f"l{i - 1}"}"/>'
        f'<child link="l{i}"/><origin xyz="{0.0 if i == 0 else 0.3} 0 0"/><axis xyz="0 0 1"/>'
        f'<limit lower="-2" upper="2" effort="1" velocity="1"/></joint>' for i in range(n)
    ]
    joints.append(f'<joint name="hand_fixed" type="fixed"><parent link="l{n - 1}"/><child link="hand"/>'
                  f'<origin xyz="0.3 0 0"/></joint>')
    return f'<robot name="arm{n}">{"".join(links)}{"".join(joints)}</robot>'


@pytest.fixture(scope="module")
def arm_path(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("urdf") / "arm3.urdf"
    path.write_text(arm_urdf(3))
    return path


@pytest.fixture(scope="module")
def schema(icub) -> pmp.BodySchema:
    return pmp.BodySchema(icub, effectors=["r_hand", "l_hand"])


@pytest.mark.parametrize(("field", "name"), [
    (Obstacle.sphere([-0.27, 0.15, 0.0], 0.03, links=("no_link",)), "no_link"),
    (Obstacle.sphere([-0.27, 0.15, 0.0], 0.03, effectors=("no_hand",)), "no_hand"),
    (Obstacle.sphere([-0.27, 0.15, 0.0], 0.03, links=("r_elbow_1", 7)), "7"),
])
def test_unknown_obstacle_frames_are_refused_not_a_crash(schema, field, name) -> None:
    # these names used to reach Pinocchio's unchecked getFrameId: a segfault or a double free
    with pytest.raises(UnknownFrameError, match=name) as info:
        schema.reach(TARGET, fields=[field])
    assert isinstance(info.value, KeyError)


def test_an_effector_no_joint_drives_is_refused_when_the_schema_is_built(icub) -> None:
    with pytest.raises(UndrivenEffectorError, match="r_foot"):
        pmp.BodySchema(icub, effectors=["r_hand", "r_foot"])


def test_an_effector_on_the_axis_of_its_only_joint_is_refused(arm_path) -> None:
    body = pmp.robots.from_urdf(arm_path, effectors=["hand", "l0"])  # l0's origin is on j0's axis
    with pytest.raises(UndrivenEffectorError, match="'l0'.*zero Jacobian"):
        pmp.BodySchema(body)
    assert pmp.BodySchema(body, effectors=["hand", "l1"]).effectors == ("hand", "l1")


def test_a_body_with_every_joint_locked_is_refused(arm_path) -> None:
    body = pmp.robots.from_urdf(arm_path, effectors=["hand"], locked=["j0", "j1", "j2"])
    with pytest.raises(InvalidConfigurationError, match="no moving joint"):
        pmp.BodySchema(body)


def test_a_one_joint_body_reaches_on_its_circle(tmp_path) -> None:
    path = tmp_path / "arm1.urdf"
    path.write_text(arm_urdf(1))
    schema = pmp.BodySchema(pmp.robots.from_urdf(path, effectors=["hand"]))
    r = schema.reach({"hand": [0.3 * np.cos(1.0), 0.3 * np.sin(1.0), 0.0]})
    assert r.reached and abs(r.q_final[0] - 1.0) < 1e-2
    # an obstacle behind the start: its contacts and repulsion read the frame Jacobian every step
    behind = Obstacle.sphere([0.3, -0.07, 0.0], 0.02, margin=0.01)
    r = schema.reach({"hand": [0.3 * np.cos(1.0), 0.3 * np.sin(1.0), 0.0]}, fields=[behind], mode="overt")
    assert r.reached and abs(r.q_final[0] - 1.0) < 1e-2
    walked = schema.reach({"hand": [0.3 * np.cos(1.0), 0.3 * np.sin(1.0), 0.0]}, engine="reference")
    np.testing.assert_allclose(walked.q, schema.reach({"hand": [0.3 * np.cos(1.0), 0.3 * np.sin(1.0), 0.0]}).q,
                               atol=1e-9)


@pytest.mark.parametrize(("locked", "error", "match"), [
    ({"j1": float("nan")}, InvalidParameterError, "finite"),
    ({"j1": 3.0}, InvalidConfigurationError, "outside its limits"),
    ({"j1": "0.5"}, InvalidTypeError, "number"),
    ({"j9": 0.0}, UnknownJointError, "j9"),
    ("j1", InvalidTypeError, "list of names"),
])
def test_locked_values_are_checked(arm_path, locked, error, match) -> None:
    with pytest.raises(error, match=match):
        pmp.robots.from_urdf(arm_path, effectors=["hand"], locked=locked)


def test_a_valid_locked_value_is_baked_into_the_body(arm_path) -> None:
    body = pmp.robots.from_urdf(arm_path, effectors=["hand"], locked={"j1": 1.0})
    full = pmp.robots.from_urdf(arm_path, effectors=["hand"])
    assert body.nq == 2
    np.testing.assert_allclose(body.frame_position([0.2, -0.4], "hand"), full.frame_position([0.2, 1.0, -0.4], "hand"))


@pytest.mark.parametrize(("kwargs", "error"), [
    (dict(retries=-1), InvalidParameterError),
    (dict(retries="3"), InvalidTypeError),
    (dict(retries=True), InvalidTypeError),
    (dict(retries=len(RETRIES) + 1), LimitExceededError),
    (dict(q0="abc"), InvalidConfigurationError),
    (dict(q0=[0.0, 1.0]), InvalidConfigurationError),
    (dict(q0=np.full(17, np.nan)), InvalidConfigurationError),
    (dict(duration="1"), InvalidTypeError),
    (dict(duration=None), InvalidTypeError),
    (dict(duration=-1.0), InvalidParameterError),
    (dict(duration=1e-9), InvalidParameterError),
    (dict(duration=1e12), LimitExceededError),
    (dict(fields=Obstacle.sphere([0, 0, 0], 0.1)), InvalidTypeError),
    (dict(fields="obstacle"), InvalidTypeError),
    (dict(fields=[None]), InvalidTypeError),
    (dict(fields=[Posture(np.zeros(3))]), InvalidParameterError),
    (dict(fields=[JointVelocity(np.ones(4))]), InvalidParameterError),
    (dict(fields=[Orientation("l_foot", axis=[0, 0, 1], direction=[0, 0, -1])]), UnknownFrameError),
    (dict(settings=5), InvalidTypeError),
    (dict(settings=RelaxationSettings(steps=10 * MAX_SAMPLES)), LimitExceededError),
    (dict(settings=RelaxationSettings(terminal_iterations=10**9)), LimitExceededError),
    (dict(mode=["covert"]), InvalidParameterError),
])
def test_bad_reach_arguments_raise_a_pmp_error_naming_them(schema, kwargs, error) -> None:
    with pytest.raises(error) as info:
        schema.reach(TARGET, **kwargs)
    name = next(iter(kwargs))
    assert name.split("_")[0] in str(info.value) or name == "fields"


def test_bad_settings_are_refused_when_made() -> None:
    with pytest.raises(InvalidParameterError, match="alpha"):
        RelaxationSettings(alpha=float("nan"))
    with pytest.raises(InvalidTypeError, match="stiffness"):
        RelaxationSettings(stiffness=10.0)
    with pytest.raises(InvalidParameterError, match="nonlinearity"):
        RelaxationSettings(nonlinearity=-1.0)
    with pytest.raises(InvalidTypeError, match="steps"):
        RelaxationSettings(steps=2.5)


@pytest.mark.parametrize(("targets", "error"), [
    ({"r_hand": "abc"}, InvalidTargetError),
    ({"r_hand": [0, 0]}, InvalidTargetError),
    ({"r_hand": [np.inf, 0, 0]}, InvalidTargetError),
    ({("r_hand",): [0, 0, 0]}, UnknownFrameError),
    ([("r_hand", [0, 0, 0])], InvalidTargetError),
    ({}, InvalidTargetError),
])
def test_bad_targets_raise(schema, targets, error) -> None:
    with pytest.raises(error):
        schema.reach(targets)


def test_errors_are_the_python_types_a_user_expects(schema) -> None:
    with pytest.raises(TypeError):
        schema.reach(TARGET, duration="1")
    with pytest.raises(ValueError):
        schema.reach(TARGET, duration=-1.0)
    with pytest.raises(ValueError):
        schema.forward(np.full(17, 10.0))


def test_follow_refuses_a_grid_beyond_the_sample_limit_up_front(schema) -> None:
    path = np.array([[-0.30, 0.12, -0.02], [-0.28, 0.10, 0.0]])
    with pytest.raises(LimitExceededError, match=str(MAX_SAMPLES)):
        schema.follow({"r_hand": path}, duration=1e3)
    with pytest.raises(LimitExceededError, match="the limit"):
        schema.follow({"r_hand": path}, duration=1e6)


@pytest.mark.parametrize(("call", "error"), [
    (lambda s: s.forward("q"), InvalidConfigurationError),
    (lambda s: s.forward(None), InvalidConfigurationError),
    (lambda s: s.network_for("r_hand"), InvalidTypeError),
    (lambda s: s.attach_tool("r_hand", "stick"), InvalidTypeError),
    (lambda s: s.attach_tool("r_hand", pmp.robots.tool("stick"), grip=np.eye(4)), InvalidTypeError),
    (lambda s: s.detach_tool(["tip"]), UnknownFrameError),
])
def test_other_schema_methods_check_their_arguments(schema, call, error) -> None:
    with pytest.raises(error):
        call(schema)


@pytest.mark.parametrize(("kwargs", "error"), [
    (dict(effectors="r_hand"), InvalidTypeError),
    (dict(effectors=["r_hand", "r_hand"]), InvalidParameterError),
    (dict(effectors=[]), InvalidParameterError),
    (dict(effectors=["r_hnd"]), UnknownFrameError),
    (dict(admittance=[1.0]), InvalidTypeError),
    (dict(admittance={"waist": -1.0}), InvalidParameterError),
    (dict(admittance={"waist": "fast"}), InvalidTypeError),
    (dict(posture_stiffness="stiff"), InvalidTypeError),
    (dict(posture_stiffness=np.nan), InvalidParameterError),
])
def test_bad_schema_arguments_raise(icub, kwargs, error) -> None:
    with pytest.raises(error):
        pmp.BodySchema(icub, **kwargs)


def test_a_body_that_is_not_a_body_is_refused() -> None:
    with pytest.raises(InvalidTypeError, match="Body"):
        pmp.BodySchema("icub")


@pytest.mark.parametrize("name", [5, None, "pandaa", ["panda"], {}])
def test_robot_names_of_any_type_give_an_unknown_robot_error(name) -> None:
    with pytest.raises(UnknownRobotError):
        pmp.robots.example_robot(name)


def test_every_error_is_a_pmp_error() -> None:
    for error in (InvalidTypeError, LimitExceededError, UndrivenEffectorError):
        assert issubclass(error, PmpError)
    assert issubclass(InvalidTypeError, TypeError) and issubclass(InvalidTypeError, InvalidParameterError)


@pytest.mark.parametrize(("call", "error"), [
    (lambda path: pmp.robots.from_urdf(5), InvalidTypeError),
    (lambda path: pmp.robots.from_urdf(""), InvalidTypeError),
    (lambda path: pmp.robots.from_urdf(path, effectors="hand"), InvalidTypeError),
    (lambda path: pmp.robots.from_urdf(path, groups={"arm": "j0"}), InvalidTypeError),
    (lambda path: pmp.robots.from_urdf(path, groups=["j0"]), InvalidTypeError),
    (lambda path: pmp.robots.from_urdf(path, home={"j0": "up"}), InvalidTypeError),
    (lambda path: pmp.robots.from_urdf(path, home=[0.1]), InvalidTypeError),
    (lambda path: pmp.robots.tool("../tools/stick"), RobotLoadError),
    (lambda path: pmp.robots.tool(["stick"]), RobotLoadError),
])
def test_loader_arguments_are_checked(arm_path, call, error) -> None:
    with pytest.raises(error):
        call(arm_path)
