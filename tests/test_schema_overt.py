"""Overt reaches (``mode="overt"``, the OVERT settings): straight, bell-shaped movements, on random targets."""

import numpy as np
import pytest

import pmp_schema as pmp
from pmp_schema.network.shape import movement_shape


@pytest.fixture(scope="module")
def arm(icub):
    return icub, pmp.BodySchema(icub, effectors=["r_hand"])


def _limits_reached(r, body) -> np.ndarray:
    """The joints that moved and touched a limit at some sample."""
    moved = np.ptp(r.q, axis=0) > 0
    return np.flatnonzero((((r.q <= body.lower + 1e-9) | (r.q >= body.upper - 1e-9)) & moved).any(axis=0))


def test_overt_reaches_that_keep_off_the_joint_limits_are_bell_shaped_and_straight(arm) -> None:
    body, schema = arm
    rng = np.random.default_rng(3)
    free = 0
    for _ in range(40):
        target = schema.forward(body.random_configuration(rng, joints=body.group_joints(["waist", "right_arm"])))
        r = schema.reach(target, mode="overt")
        assert r.reached, r.summary()
        if _limits_reached(r, body).size == 0:
            free += 1
            shape = movement_shape(r)
            assert shape.ok, (target, shape)
    assert free >= 20  # most random reaches from home keep off the limits: the check is not vacuous


@pytest.mark.parametrize("offset", [[0.069, -0.233, -0.038], [0.238, -0.010, 0.264]])
def test_a_joint_that_stops_at_its_limit_leaves_the_speed_bell_shaped(arm, offset) -> None:
    """The stopped joint's pulled motion counts towards the interval's step: no jump in the hand's speed."""
    body, schema = arm
    target = schema.forward(body.neutral())["r_hand"] + np.array(offset)
    r = schema.reach({"r_hand": target}, mode="overt")
    assert r.reached and r.attempts == 1 and _limits_reached(r, body).size == 1
    assert movement_shape(r).ok, movement_shape(r)
