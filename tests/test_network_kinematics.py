"""Compiled kinematics equal Pinocchio's, to 1e-12, on every example-robot-data body, with and without the stick."""

import warnings

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.errors import InvalidConfigurationError, PmpError, UnknownFrameError
from pmp_schema.network.kinematics import compile_kinematics

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _loadable() -> list[str]:
    names = []
    for name in pmp.robots.available_robots():
        try:
            pmp.robots.example_robot(name)
        except PmpError:
            continue
        names.append(name)
    return names


ROBOTS = _loadable()


def _assert_matches_pinocchio(model: pin.Model, qs: list[np.ndarray]) -> None:
    prog = compile_kinematics(model)
    assert prog.supported, prog.unsupported
    ws = prog.workspace(range(model.nframes))
    data = model.createData()
    for q in qs:
        prog.evaluate(q, ws)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        for j in range(model.njoints):
            np.testing.assert_allclose(ws.joint_rotation[j], data.oMi[j].rotation, rtol=0, atol=1e-12)
            np.testing.assert_allclose(ws.joint_translation[j], data.oMi[j].translation, rtol=0, atol=1e-12)
        for f in range(model.nframes):
            np.testing.assert_allclose(ws.frame_rotation[f], data.oMf[f].rotation, rtol=0, atol=1e-12)
            np.testing.assert_allclose(ws.frame_translation[f], data.oMf[f].translation, rtol=0, atol=1e-12)
            np.testing.assert_allclose(ws.jacobian[f], pin.getFrameJacobian(model, data, f, LWA), rtol=0, atol=1e-12)


def _configurations(body: pmp.robots.Body, seed: int, n: int = 3) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [body.neutral(), *(body.random_configuration(rng) for _ in range(n))]


def test_every_example_robot_loads_into_the_comparison() -> None:
    # the comparison below must cover the robots the issue names, not a lucky few
    assert {"icub", "panda", "ur5", "talos"} <= set(ROBOTS)
    assert len(ROBOTS) >= 30


@pytest.mark.parametrize("name", ROBOTS)
def test_matches_pinocchio(name: str) -> None:
    body = pmp.robots.example_robot(name)
    _assert_matches_pinocchio(body.model, _configurations(body, seed=len(name)))


@pytest.mark.parametrize("name", ROBOTS)
def test_matches_pinocchio_with_the_stick(name: str) -> None:
    body = pmp.robots.example_robot(name)
    held, tip = pmp.robots.attach(body, body.effectors[0], pmp.robots.tool("stick"))
    assert held.model.existFrame(tip)
    _assert_matches_pinocchio(held.model, _configurations(held, seed=1 + len(name)))


def test_whole_icub_matches_pinocchio() -> None:
    body = pmp.robots.icub(upper_body=False)
    _assert_matches_pinocchio(body.model, _configurations(body, seed=3, n=5))


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).filter(lambda a: np.linalg.norm(a) > 0.1),
       st.lists(st.floats(-3.0, 3.0), min_size=4, max_size=4))
def test_unaligned_axes_match_pinocchio(axis: list[float], q: list[float]) -> None:
    a = np.array(axis) / np.linalg.norm(axis)
    rng = np.random.default_rng(0)
    model = pin.Model()
    parent = 0
    joints = (pin.JointModelRevoluteUnaligned(a), pin.JointModelPrismaticUnaligned(a[::-1].copy()),
              pin.JointModelRY(), pin.JointModelPZ())
    for i, jm in enumerate(joints):
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
        parent = model.addJoint(parent, jm, placement, f"j{i}")
        model.addFrame(pin.Frame(f"f{i}", parent, 0, pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3)),
                                 pin.FrameType.OP_FRAME))
    _assert_matches_pinocchio(model, [np.array(q)])


def test_uncovered_joint_is_flagged_once_and_falls_back_to_pinocchio() -> None:
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelRX(), pin.SE3.Random(), "hinge")
    model.addJoint(j, pin.JointModelSpherical(), pin.SE3.Random(), "ball_of_test_model")
    model.addFrame(pin.Frame("tip", 2, 0, pin.SE3.Random(), pin.FrameType.OP_FRAME))
    with pytest.warns(RuntimeWarning, match="ball_of_test_model"):
        prog = compile_kinematics(model)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        compile_kinematics(model)  # said once, not on every compilation
    assert not prog.supported and "JointModelSpherical" in prog.unsupported[0]
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    ws = prog.evaluate(q, prog.workspace(["tip"]))
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    fid = model.getFrameId("tip")
    np.testing.assert_allclose(ws.frame_translation[0], data.oMf[fid].translation, atol=1e-12)
    np.testing.assert_allclose(ws.jacobian[0], pin.getFrameJacobian(model, data, fid, LWA), atol=1e-12)


def test_bad_input_is_named(icub) -> None:
    prog = compile_kinematics(icub.model)
    with pytest.raises(UnknownFrameError, match="r_hnd"):
        prog.workspace(["r_hnd"])
    with pytest.raises(InvalidConfigurationError, match=r"\(17,\)"):
        prog.evaluate(np.zeros(3), prog.workspace(["r_hand"]))


@pytest.mark.parametrize(("name", "frame"), [("icub", "r_hand"), ("talos", "gripper_left_base_link"),
                                             ("panda", "panda_hand_tcp")])
def test_a_frame_places_only_its_supporting_joints(name: str, frame: str) -> None:
    body = pmp.robots.example_robot(name)
    model, data = body.model, body.model.createData()
    prog = compile_kinematics(model)
    ws = prog.workspace([frame])
    fid = model.getFrameId(frame)
    np.testing.assert_array_equal(ws.joints, list(model.supports[model.frames[fid].parentJoint])[1:])
    for q in _configurations(body, seed=5):
        prog.evaluate(q, ws)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        np.testing.assert_allclose(ws.frame_rotation[0], data.oMf[fid].rotation, rtol=0, atol=1e-12)
        np.testing.assert_allclose(ws.frame_translation[0], data.oMf[fid].translation, rtol=0, atol=1e-12)
        np.testing.assert_allclose(ws.jacobian[0], pin.getFrameJacobian(model, data, fid, LWA), rtol=0, atol=1e-12)
