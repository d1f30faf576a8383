"""Retries on behaviour: an arm whose base turns less than a full circle reaches behind it by folding back.

so_arm's shoulder_pan turns +-110 deg: a target further round than that is reached only by leaning
the arm back over its base, bent the other way, across the straight-arm singularity. The first
relaxation moves along the straight line, turns the pan into its limit and stalls there; the retries
must find the folded posture, starting at the home posture and inside the limits at every sample.
"""

from dataclasses import fields

import numpy as np
import pytest

import pmp_schema as pmp
from pmp_schema.network import RelaxationSettings
from pmp_schema.schema import RETRIES

EFFECTOR = "gripper_frame_link"
PAN_LIMIT = np.deg2rad(110.0)


@pytest.fixture(scope="module")
def so_arm() -> tuple[pmp.robots.Body, pmp.BodySchema]:
    body = pmp.robots.example_robot("so_arm")
    return body, pmp.BodySchema(body, effectors=[EFFECTOR])


def _pan_axis(body: pmp.robots.Body) -> np.ndarray:
    """Where the pan axis (vertical) crosses the base plane (m), from the model's joint placement."""
    return np.array(body.model.jointPlacements[body.model.getJointId("shoulder_pan")].translation)


def _azimuth(body: pmp.robots.Body, x: np.ndarray) -> float:
    """The angle (rad) by which the pan must turn the arm's plane to face x, 0 at the home posture.

    The pan turns about -z in this URDF: a positive pan angle moves the effector towards -y.
    """
    d = x - _pan_axis(body)
    return float(np.arctan2(-d[1], d[0]))


def _folded_back_targets(body: pmp.robots.Body, schema: pmp.BodySchema, n: int, seed: int) -> list[np.ndarray]:
    """Targets of postures leaning back and bent backwards: all further round than the pan's limit."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        q = body.neutral()
        q[:4] = [rng.uniform(-0.6, 0.6), rng.uniform(-1.7, -0.7), rng.uniform(-1.6, -0.6), rng.uniform(-1.6, 0.0)]
        x = schema.forward(q)[EFFECTOR]
        if abs(_azimuth(body, x)) > PAN_LIMIT + 0.1:
            out.append(x)
    return out


def _inside(body: pmp.robots.Body, r: pmp.Rollout) -> bool:
    return bool(np.all(r.q >= body.lower - 1e-12) and np.all(r.q <= body.upper + 1e-12))


def test_the_joint_limits_are_what_makes_these_targets_hard(so_arm) -> None:
    body, _ = so_arm
    i = body.joint_indices(["shoulder_pan"])[0]
    np.testing.assert_allclose([body.lower[i], body.upper[i]], [-PAN_LIMIT, PAN_LIMIT], atol=1e-4)


def test_targets_behind_the_base_are_reached_by_folding_back_over_it(so_arm) -> None:
    body, schema = so_arm
    targets = _folded_back_targets(body, schema, 60, seed=3)
    home = body.neutral()
    first = reached = 0
    for x in targets:
        first += schema.reach({EFFECTOR: x}, retries=0).reached
        r = schema.reach({EFFECTOR: x})
        np.testing.assert_array_equal(r.q[0], home)
        assert _inside(body, r) and r.t[-1] == pytest.approx(1.0)
        if r.reached:
            reached += 1
            # the arm's plane faces away from the target: the effector is behind the pan axis, folded over
            facing = -r.q_final[body.joint_indices(["shoulder_pan"])[0]]
            turn = np.angle(np.exp(1j * (_azimuth(body, r.x[EFFECTOR][-1]) - facing)))
            assert abs(turn) > np.pi / 2
    assert first <= 0.5 * len(targets)  # the straight-line relaxation alone stalls on most of them
    assert reached >= 0.8 * len(targets)


@pytest.mark.parametrize("posture", [[-0.49, -1.27, -1.12, -1.34], [0.51, -1.49, -0.75, -1.33]])
def test_a_target_folded_back_over_the_base_is_reached_from_home(so_arm, posture: list[float]) -> None:
    body, schema = so_arm
    q = body.neutral()
    q[:4] = posture
    x = schema.forward(q)[EFFECTOR]
    assert abs(_azimuth(body, x)) > PAN_LIMIT  # out of the pan's reach: the arm must fold back
    assert not schema.reach({EFFECTOR: x}, retries=0).reached  # the straight line stalls at the pan's limit
    r = schema.reach({EFFECTOR: x})
    assert r.reached and r.error[EFFECTOR] < 1e-3 and _inside(body, r)
    assert r.changed and r.attempts > 1


def test_a_retry_holds_the_terminal_attractor_on_longer_and_changes_nothing_it_does_not_name() -> None:
    named = {"steps", "terminal_iterations", "nonlinearity", "stiffness", "fade_intrinsic"}
    for caller in (RelaxationSettings(steps=3, terminal_iterations=2), RelaxationSettings(terminal_iterations=80)):
        for retry in RETRIES:
            changed = retry.settings(caller)
            # a caller's longer hold is kept; a shorter one is lengthened to the retry's
            assert changed.terminal_iterations == max(caller.terminal_iterations, retry.terminal_iterations or 0)
            for f in fields(RelaxationSettings):
                if f.name not in named:
                    assert getattr(changed, f.name) == getattr(caller, f.name), f.name


def _icub_arm_targets(n: int) -> tuple[pmp.BodySchema, list[dict[str, np.ndarray]]]:
    """The first n targets of benchmarks/bench_reach.py's icub_arm case (seed 0)."""
    body = pmp.robots.icub()
    schema = pmp.BodySchema(body, effectors=["r_hand"])
    rng = np.random.default_rng(0)
    joints = body.group_joints(["waist", "right_arm"])
    return schema, [schema.forward(body.random_configuration(rng, joints=joints)) for _ in range(n)]


def test_a_near_miss_stalled_on_the_limits_is_reached_by_a_pull_to_a_drawn_posture() -> None:
    """iCub target 491: the straight reach and the first three retries stall 52 mm short, three joints on limits."""
    schema, targets = _icub_arm_targets(492)
    body = schema.body
    base = sum(retry.within is None for retry in RETRIES)
    stalled = schema.reach(targets[491], retries=base)
    assert not stalled.reached and 0.02 < stalled.residual < 0.1
    r = schema.reach(targets[491])
    assert r.reached and r.attempts > 1 + base and "drawn inside the limits" in r.changed[0]
    assert _inside(body, r) and r.q[0].tolist() == body.neutral().tolist()  # it still starts at home
    batch = schema.reach_many(targets[491]["r_hand"][None])
    assert batch.reached[0] and batch.attempts[0] == r.attempts
    np.testing.assert_array_equal(batch.q_final[0], r.q_final)


def test_a_far_miss_runs_no_drawn_posture() -> None:
    schema, _ = _icub_arm_targets(0)
    r = schema.reach({"r_hand": [1.0, 0.0, 0.0]})  # a metre away: no null-space pull brings it within reach
    assert not r.reached and r.attempts == 1 + sum(retry.within is None for retry in RETRIES)


def test_drawn_postures_are_inside_the_limits_and_keep_unlimited_joints_at_the_start() -> None:
    lower, upper, start = np.array([-1.0, -np.inf, 0.0]), np.array([1.0, np.inf, 2.0]), np.array([0.5, 7.0, 1.0])
    drawn = [retry for retry in RETRIES if retry.posture == "random"]
    assert len({retry.seed for retry in drawn}) == len(drawn) > 0
    for retry in drawn:
        ref = retry.reference(start, lower, upper)
        assert lower[0] <= ref[0] <= upper[0] and ref[1] == 7.0 and lower[2] <= ref[2] <= upper[2]
        np.testing.assert_array_equal(ref, retry.reference(start, lower, upper))  # seeded: the same every time
