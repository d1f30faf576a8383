"""Tools extend the schema: the stick's tip Jacobian, and reaches that need the stick."""

import numpy as np
import pytest
from conftest import assert_links_match_finite_differences

import pmp_schema as pmp
from pmp_schema.errors import RobotLoadError, UnknownFrameError


@pytest.fixture()
def schema(icub) -> pmp.BodySchema:
    return pmp.BodySchema(icub, effectors=["r_hand", "l_hand"])


def test_stick_is_about_30_cm() -> None:
    stick = pmp.robots.tool("stick")
    assert 0.25 <= stick.length <= 0.35
    with pytest.raises(RobotLoadError, match="stick"):
        pmp.robots.tool("hammer")


def test_tip_jacobian_includes_the_tool_offset(schema) -> None:
    tip = schema.attach_tool("r_hand", pmp.robots.tool("stick"))
    body = schema.body
    net = schema.network_for([tip])
    assert_links_match_finite_differences(body, net, np.random.default_rng(4))
    for q in (body.neutral(), body.random_configuration(np.random.default_rng(5))):
        hand = body.frame_position(q, "r_hand")
        assert np.linalg.norm(body.frame_position(q, tip) - hand) > 0.3  # palm offset plus the stick


def test_a_target_beyond_the_hand_is_reached_with_the_stick_only(icub, schema) -> None:
    tip = schema.attach_tool("r_hand", pmp.robots.tool("stick"))
    rng = np.random.default_rng(8)
    tried = 0
    while tried < 20:
        q = icub.random_configuration(rng, joints=icub.group_joints(["waist", "right_arm"]))
        target = schema.forward(q)[tip]
        bare = pmp.BodySchema(icub, effectors=["r_hand"]).reach({"r_hand": target})
        if bare.error["r_hand"] < 0.2:
            continue  # not 20 cm beyond the bare hand's reach
        tried += 1
        assert not bare.reached
        with_stick = schema.reach({tip: target})
        assert with_stick.reached and with_stick.error[tip] < 1e-3


def test_detach_restores_the_bare_hand(schema) -> None:
    before = str(schema.network)
    tip = schema.attach_tool("r_hand", pmp.robots.tool("stick"))
    assert tip in schema.effectors and tip in str(schema.network)
    schema.detach_tool(tip)
    assert tip not in schema.effectors and str(schema.network) == before
    with pytest.raises(UnknownFrameError):
        schema.reach({tip: [-0.3, 0.2, 0.0]})
    with pytest.raises(UnknownFrameError):
        schema.detach_tool(tip)
