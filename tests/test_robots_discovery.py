"""Continuous joints, default locks, joint groups and effectors found from URDFs written here."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.errors import InvalidParameterError, UnknownFrameError

L1, L2 = 0.3, 0.2


def _joint(name: str, kind: str, parent: str, child: str, xyz: str = "0 0 0", limit: str | None = None) -> str:
    lim = f"<limit {limit}/>" if limit else ""
    return (f"<joint name='{name}' type='{kind}'><parent link='{parent}'/><child link='{child}'/>"
            f"<origin xyz='{xyz}'/><axis xyz='0 0 1'/>{lim}</joint>")


def _urdf(tmp_path, name: str, links: list[str], joints: list[str]):
    path = tmp_path / f"{name}.urdf"
    body = "".join(f"<link name='{n}'/>" for n in links) + "".join(joints)
    path.write_text(f"<robot name='{name}'>{body}</robot>")
    return path


@pytest.fixture(scope="module")
def planar(tmp_path_factory):
    """A planar two-link arm on a continuous shoulder (no limit element at all), a wheel beside it."""
    return _urdf(
        tmp_path_factory.mktemp("planar"), "planar", ["base", "upper", "fore", "tip", "wheel"],
        [_joint("shoulder", "continuous", "base", "upper"),
         _joint("elbow", "revolute", "upper", "fore", f"{L1} 0 0", "lower='-2' upper='2' effort='1' velocity='1'"),
         _joint("tip_joint", "fixed", "fore", "tip", f"{L2} 0 0"),
         _joint("wheel_joint", "continuous", "base", "wheel", "0 -0.2 0", "effort='5' velocity='3'")],
    )


def _planar_tip(q: np.ndarray) -> np.ndarray:
    return np.array([L1 * math.cos(q[0]) + L2 * math.cos(q[0] + q[1]),
                     L1 * math.sin(q[0]) + L2 * math.sin(q[0] + q[1]), 0.0])


def test_continuous_joints_load_as_revolute_over_one_turn(planar) -> None:
    body = pmp.robots.from_urdf(planar)
    assert body.joint_names == ("shoulder", "elbow") and body.model.nq == body.model.nv == 2
    assert body.continuous == ("shoulder",)
    np.testing.assert_allclose([body.lower[0], body.upper[0]], [-math.pi, math.pi])
    assert body.locked == {"wheel_joint": "wheel"}
    assert "continuous=['shoulder']" in repr(body) and "wheel: wheel_joint" in repr(body)
    assert body.effectors == ("tip",)
    rng = np.random.default_rng(0)
    for _ in range(10):
        q = body.random_configuration(rng)
        np.testing.assert_allclose(body.frame_position(q, "tip"), _planar_tip(q), atol=1e-12)


def test_the_continuous_range_is_configurable(planar) -> None:
    body = pmp.robots.from_urdf(planar, continuous_range=(0.0, 2 * math.pi))
    np.testing.assert_allclose([body.lower[0], body.upper[0]], [0.0, 2 * math.pi])
    for bad in [(1.0, 1.0), (0.0, math.inf), "full"]:
        with pytest.raises(InvalidParameterError, match="continuous_range"):
            pmp.robots.from_urdf(planar, continuous_range=bad)


@settings(max_examples=12, deadline=None)
@given(st.floats(2.1, 2.65), st.sampled_from([-1.0, 1.0]), st.floats(-0.6, 0.6))
def test_reaches_targets_beyond_a_quarter_turn_of_a_continuous_joint(planar, shoulder, side, elbow) -> None:
    # With |elbow| <= 0.6 the tip is within 0.24 rad of the upper arm's direction, so both elbow
    # solutions of these targets turn the shoulder by more than pi/2 and less than pi.
    body = pmp.robots.from_urdf(planar)
    schema = pmp.BodySchema(body, effectors=["tip"])
    target = _planar_tip(np.array([side * shoulder, elbow]))
    r = schema.reach({"tip": target})
    assert r.reached and r.error["tip"] < 1e-3
    assert math.pi / 2 < abs(r.q_final[0]) < math.pi
    assert np.all(r.q >= body.lower - 1e-12) and np.all(r.q <= body.upper + 1e-12)


@pytest.fixture
def twin(tmp_path):
    """A torso with two arms, each with a tcp, a camera and a finger; a head; a planar base."""
    links = ["world", "base", "torso", "head", "head_camera"]
    joints = [
        "<joint name='base_joint' type='planar'><parent link='world'/><child link='base'/></joint>",
        _joint("torso_joint", "revolute", "base", "torso", "0 0 0.5", "lower='-1' upper='1' effort='1' velocity='1'"),
        _joint("head_pan", "revolute", "torso", "head", "0 0 0.3", "lower='-1' upper='1' effort='1' velocity='1'"),
        _joint("head_camera_joint", "fixed", "head", "head_camera", "0.05 0 0"),
    ]
    for side, y in (("left", 0.2), ("right", -0.2)):
        links += [f"{side}_upper", f"{side}_fore", f"{side}_tcp", f"{side}_camera_link", f"{side}_finger"]
        lim = "lower='-2' upper='2' effort='1' velocity='1'"
        joints += [
            _joint(f"{side}_shoulder", "revolute", "torso", f"{side}_upper", f"0 {y} 0.2", lim),
            _joint(f"{side}_elbow", "revolute", f"{side}_upper", f"{side}_fore", "0.3 0 0", lim),
            _joint(f"{side}_tcp_joint", "fixed", f"{side}_fore", f"{side}_tcp", "0.25 0 0"),
            _joint(f"{side}_camera_joint", "fixed", f"{side}_fore", f"{side}_camera_link", "0.1 0 0.05"),
            _joint(f"{side}_finger_joint", "prismatic", f"{side}_fore", f"{side}_finger", "0.2 0 0",
                   "lower='0' upper='0.04' effort='1' velocity='1'"),
        ]
    return _urdf(tmp_path, "twin", links, joints)


def test_discovery_locks_head_fingers_and_base_and_finds_chains_and_effectors(twin) -> None:
    body = pmp.robots.from_urdf(twin)
    assert body.locked == {"base_joint": "base", "head_pan": "head", "left_finger_joint": "finger",
                           "right_finger_joint": "finger"}
    assert body.groups == {"torso": ("torso_joint",), "left": ("left_shoulder", "left_elbow"),
                           "right": ("right_shoulder", "right_elbow")}
    assert body.effectors == ("left_tcp", "right_tcp")
    cands = body.effector_candidates()
    assert cands[:2] == ["left_tcp", "right_tcp"]
    assert cands.index("left_camera_link") > 1 and cands[-1] == "head_camera"  # shortest chain last
    assert not any("finger" in c for c in cands)
    both = pmp.BodySchema(body, effectors=list(body.effectors))
    q = body.random_configuration(np.random.default_rng(3))
    r = both.reach(both.forward(q))
    assert r.reached


def test_joints_named_in_groups_move_and_explicit_locks_add_to_the_defaults(twin) -> None:
    body = pmp.robots.from_urdf(twin, groups={"head": ["head_pan"], "left": ["left_shoulder", "left_elbow"]},
                                locked={"right_elbow": 0.5})
    assert "head_pan" in body.joint_names and "right_elbow" not in body.joint_names
    assert body.locked["right_elbow"] == "requested" and body.locked["right_finger_joint"] == "finger"
    q = body.neutral()
    # right_elbow is baked in at 0.5 rad: the right tcp sits off the upper arm's axis
    assert abs(body.frame_position(q, "right_tcp")[1] - (-0.2 + 0.25 * math.sin(0.5))) < 1e-9
    with pytest.raises(InvalidParameterError, match="head_pan"):
        pmp.robots.from_urdf(twin, groups={"head": ["head_pan"]}, locked=["head_pan"])
    with pytest.raises(pmp.errors.InvalidConfigurationError, match="base_joint"):
        pmp.robots.from_urdf(twin, groups={"base": ["base_joint"]})
    for bad in [{"groups": None}, {"groups": "chains"}, {"effectors": "left_tcp"}, {"effectors": []}]:
        with pytest.raises(InvalidParameterError, match=next(iter(bad))):
            pmp.robots.from_urdf(twin, **bad)


def test_unknown_effectors_name_the_candidates_not_universe(twin) -> None:
    body = pmp.robots.from_urdf(twin)
    with pytest.raises(UnknownFrameError) as info:
        pmp.BodySchema(body, effectors=["left_tpc"])
    assert "left_tcp" in info.value.closest and "universe" not in str(info.value)
    assert "effector candidates: left_tcp, right_tcp" in str(info.value)


def test_camel_case_fingers_lock_but_a_hand_keeps_its_fingers(tmp_path) -> None:
    lim = "lower='-1' upper='1' effort='1' velocity='1'"
    arm = _urdf(tmp_path, "arm", ["base", "upper", "LFinger1Link"],
                [_joint("ShoulderPitch", "revolute", "base", "upper", limit=lim),
                 _joint("LFinger1", "revolute", "upper", "LFinger1Link", "0.2 0 0", lim)])
    body = pmp.robots.from_urdf(arm)
    assert body.locked == {"LFinger1": "finger"} and body.joint_names == ("ShoulderPitch",)
    assert body.effectors == ("upper",)  # the link that carries the locked finger ends the chain
    # a hand: every joint is a finger, so none is locked; a revolute joint without limits turns fully
    hand = _urdf(tmp_path, "hand", ["palm", "finger_a", "finger_a_tip", "thumb", "thumb_tip"],
                 [_joint("finger_a_joint", "revolute", "palm", "finger_a", "0.05 0 0", lim),
                  _joint("finger_a_tip_joint", "fixed", "finger_a", "finger_a_tip", "0.04 0 0"),
                  _joint("thumb_joint", "revolute", "palm", "thumb", "0 0.03 0"),
                  _joint("thumb_tip_joint", "fixed", "thumb", "thumb_tip", "0.03 0 0")])
    body = pmp.robots.from_urdf(hand)
    assert body.locked == {} and body.continuous == ("thumb_joint",)
    assert set(body.effectors) == {"finger_a_tip", "thumb_tip"}
    i = body.joint_names.index("thumb_joint")
    np.testing.assert_allclose([body.lower[i], body.upper[i]], [-math.pi, math.pi])
