"""BodySchema on behaviour: reaching, bimanual coordination, timing, moving attractors, bad input."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.errors import (
    InvalidConfigurationError,
    InvalidParameterError,
    InvalidTargetError,
    UnknownFrameError,
)


def _reachable(body, schema, rng, groups):
    q = body.random_configuration(rng, joints=body.group_joints(groups))
    return schema.forward(q)


def test_reach_returns_four_trajectories_of_matching_length(icub, icub_schema) -> None:
    rng = np.random.default_rng(0)
    target = _reachable(icub, icub_schema, rng, ["waist", "right_arm"])["r_hand"]
    r = icub_schema.reach({"r_hand": target})
    n = len(r.t)
    assert r.q.shape == (n, icub.nq) and r.tau.shape == (n, icub.nq)
    assert r.x["r_hand"].shape == (n, 3) and r.force["r_hand"].shape == (n, 3)
    assert r.reached and r.error["r_hand"] < 1e-3
    np.testing.assert_allclose(r.x["r_hand"][-1], icub_schema.forward(r.q_final)["r_hand"], atol=1e-12)
    assert r.t[0] == 0.0 and r.t[-1] == pytest.approx(1.0)


def test_tau_is_jacobian_transpose_force_plus_intrinsic_at_every_sample(icub, icub_schema) -> None:
    targets = _reachable(icub, icub_schema, np.random.default_rng(1), ["waist", "left_arm", "right_arm"])
    r = icub_schema.reach(targets, mode="overt")
    net = icub_schema.network
    for i in range(0, len(r.t), 7):
        torques = net.joint_torques(r.q[i], {e: r.force[e][i] for e in net.effectors})
        for unit, tau in torques.items():
            idx = net.joint_units[unit].indices
            np.testing.assert_allclose(r.tau[i, idx], tau + r.tau_intrinsic[i, idx], atol=1e-9)


def test_bimanual_reach_shares_the_waist_through_sum_and_assignment(icub, icub_schema) -> None:
    rng = np.random.default_rng(2)
    net = icub_schema.network
    waist = net.joint_units["waist"].indices
    for _ in range(5):
        targets = _reachable(icub, icub_schema, rng, ["waist", "left_arm", "right_arm"])
        r = icub_schema.reach(targets)
        assert r.reached, r.summary()
        assert max(r.error.values()) < 1e-3
    i = len(r.t) // 2
    contribs = {c.effector: c for c in net.contributions(r.q[i], {e: r.force[e][i] for e in net.effectors})
                if c.unit == "waist"}
    # independent of the network: Pinocchio's own Jacobians at that sample
    import pinocchio as pin

    data = icub.model.createData()
    pin.computeJointJacobians(icub.model, data, r.q[i])
    pin.updateFramePlacements(icub.model, data)
    expected = sum(
        pin.getFrameJacobian(icub.model, data, icub.frame_id(e), pin.LOCAL_WORLD_ALIGNED)[:3, waist].T @ r.force[e][i]
        for e in ("r_hand", "l_hand")
    )
    np.testing.assert_allclose(contribs["r_hand"].torque + contribs["l_hand"].torque, expected, atol=1e-9)
    np.testing.assert_allclose(r.tau[i, waist] - r.tau_intrinsic[i, waist], expected, atol=1e-9)
    assert np.linalg.norm(contribs["r_hand"].torque) > 0 and np.linalg.norm(contribs["l_hand"].torque) > 0
    views = net.chain_motion(r.q[i + 1] - r.q[i])
    np.testing.assert_array_equal(views["r_hand"]["waist"], views["l_hand"]["waist"])
    assert np.linalg.norm(views["r_hand"]["waist"]) > 0
    assert "left_arm" not in views["r_hand"] and "right_arm" not in views["l_hand"]


@pytest.mark.parametrize("duration", [0.5, 1.0, 2.5])
def test_overt_reach_ends_at_duration_with_a_bell_shaped_speed(icub, icub_schema, duration: float) -> None:
    start = icub_schema.forward(icub.neutral())["r_hand"]
    r = icub_schema.reach({"r_hand": start + np.array([-0.08, 0.05, -0.1])}, duration=duration, mode="overt")
    assert r.reached and r.t[-1] == pytest.approx(duration)
    v = r.speed("r_hand")
    peak = int(np.argmax(v))
    assert 0.4 * len(v) < peak < 0.6 * len(v)
    assert v[0] < 0.05 * v[peak] and v[-1] < 0.05 * v[peak]
    rising, falling = np.diff(v[: peak + 1]), np.diff(v[peak:])
    assert np.all(rising > -1e-3 * v[peak]) and np.all(falling < 1e-3 * v[peak])  # one peak


def test_covert_reach_is_a_tbg_timed_movement_too(icub, icub_schema) -> None:
    start = icub_schema.forward(icub.neutral())["r_hand"]
    r = icub_schema.reach({"r_hand": start + np.array([-0.08, 0.05, -0.1])}, duration=1.5)
    assert r.reached and r.t[-1] == pytest.approx(1.5) and len(r.t) >= 4
    v = r.speed("r_hand")
    assert np.argmax(v) not in (0, len(v) - 1)


def _rms_after_first_tenth(r) -> float:
    e = np.linalg.norm(r.x["r_hand"] - r.target["r_hand"], axis=1)
    return float(np.sqrt(np.mean(e[len(e) // 10 :] ** 2)))


def test_moving_attractor_follows_a_line_and_a_circle(icub, icub_schema) -> None:
    x0 = icub_schema.forward(icub.neutral())["r_hand"]
    line = np.linspace(x0, x0 + np.array([-0.2, 0.0, 0.0]), 40)
    r = icub_schema.follow({"r_hand": line}, duration=2.0)
    assert _rms_after_first_tenth(r) < 2e-3
    np.testing.assert_allclose(r.target["r_hand"][-1], line[-1])

    def circle(t: float) -> np.ndarray:
        a = 2 * np.pi * t / 3.0
        return x0 + 0.08 * np.array([0.0, np.cos(a) - 1.0, np.sin(a)])

    r = icub_schema.follow({"r_hand": circle}, duration=3.0)
    assert _rms_after_first_tenth(r) < 2e-3
    assert np.ptp(r.x["r_hand"][:, 1]) > 0.15  # it really went round


@pytest.mark.parametrize("robot", ["panda", "ur5"])
def test_any_chain_reaches_random_reachable_targets(robot: str) -> None:
    body = pmp.robots.example_robot(robot)
    schema = pmp.BodySchema(body, effectors=[body.effectors[0]])
    rng = np.random.default_rng(5)
    ok = 0
    n = 150
    for _ in range(n):
        target = schema.forward(body.random_configuration(rng))[body.effectors[0]]
        r = schema.reach({body.effectors[0]: target})
        ok += r.reached
        assert np.all(r.q >= body.lower - 1e-12) and np.all(r.q <= body.upper + 1e-12)
    assert ok / n >= 0.99


def test_rollouts_never_leave_the_joint_limits(icub, icub_schema) -> None:
    rng = np.random.default_rng(9)
    for _ in range(40):
        targets = _reachable(icub, icub_schema, rng, ["waist", "right_arm"])
        r = icub_schema.reach({"r_hand": targets["r_hand"]})
        assert np.all(r.q >= icub.lower - 1e-12) and np.all(r.q <= icub.upper + 1e-12)


def test_unreachable_target_is_no_error(icub, icub_schema) -> None:
    r = icub_schema.reach({"r_hand": [-2.0, 0.0, 0.0]})
    assert not r.reached
    assert 1.3 < r.error["r_hand"] < 2.1
    assert all(np.all(np.isfinite(a)) for a in (r.q, r.tau, r.x["r_hand"], r.force["r_hand"]))


def test_unknown_effector_names_the_closest(icub_schema) -> None:
    with pytest.raises(UnknownFrameError, match="r_hand"):
        icub_schema.reach({"r_hnd": [0.0, 0.0, 0.0]})
    with pytest.raises(UnknownFrameError):
        pmp.BodySchema(pmp.robots.icub(), effectors=["r_palm"])


@pytest.mark.parametrize("bad", [[np.nan, 0, 0], [np.inf, 0, 0], [0.0, 0.0], [[0, 0, 0]], "abc", None])
def test_bad_targets(icub_schema, bad) -> None:
    with pytest.raises(InvalidTargetError):
        icub_schema.reach({"r_hand": bad})


def test_bad_start_posture_and_parameters(icub, icub_schema) -> None:
    q = icub.neutral()
    q[3] = icub.lower[3] - 0.2
    with pytest.raises(InvalidConfigurationError, match=icub.joint_names[3]):
        icub_schema.reach({"r_hand": [-0.2, 0.1, 0.0]}, q0=q)
    with pytest.raises(InvalidConfigurationError, match="shape"):
        icub_schema.reach({"r_hand": [-0.2, 0.1, 0.0]}, q0=np.zeros(3))
    with pytest.raises(InvalidParameterError, match="duration"):
        icub_schema.reach({"r_hand": [-0.2, 0.1, 0.0]}, duration=0.0)
    with pytest.raises(InvalidParameterError, match="mode"):
        icub_schema.reach({"r_hand": [-0.2, 0.1, 0.0]}, mode="fast")
    with pytest.raises(InvalidTargetError):
        icub_schema.follow({"r_hand": np.zeros((1, 3))})


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_reach_is_the_forward_model_of_its_own_motor_commands(seed: int) -> None:
    body = pmp.robots.icub()
    schema = pmp.BodySchema(body, effectors=["r_hand"])
    target = schema.forward(body.random_configuration(np.random.default_rng(seed), joints=body.group_joints(
        ["waist", "right_arm"])))["r_hand"]
    r = schema.reach({"r_hand": target})
    for i in (0, len(r.t) // 2, len(r.t) - 1):
        np.testing.assert_allclose(r.x["r_hand"][i], schema.forward(r.q[i])["r_hand"], atol=1e-12)
    left = body.joint_indices(body.groups["left_arm"])
    np.testing.assert_array_equal(r.q[:, left], np.broadcast_to(body.neutral()[left], (len(r.t), len(left))))


def test_a_stiffer_waist_moves_less_for_the_same_reaches(icub) -> None:
    waist = icub.joint_indices(icub.groups["waist"])
    start = pmp.BodySchema(icub, effectors=["r_hand"]).forward(icub.neutral())["r_hand"]
    rng = np.random.default_rng(0)
    offsets = [0.04 * v / np.linalg.norm(v) for v in rng.normal(size=(10, 3))]
    moves = {}
    for a in (1.0, 0.1):
        schema = pmp.BodySchema(icub, effectors=["r_hand"], admittance={"waist": a})
        rollouts = [schema.reach({"r_hand": start + d}) for d in offsets]
        assert all(r.reached for r in rollouts)
        moves[a] = np.array([np.linalg.norm(r.q_final[waist] - r.q[0, waist]) for r in rollouts])
    assert np.all(moves[0.1] <= moves[1.0] + 1e-9) and moves[0.1].mean() < 0.75 * moves[1.0].mean()
    with pytest.raises(InvalidParameterError, match="wst"):
        pmp.BodySchema(icub, admittance={"wst": 0.1})
