"""The lean (compiled) relaxation of point goals and the general one integrate the same network."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.network import JointRange, PointAttractor, Posture, RelaxationSettings, relax


class _PostureCalledPerSample(Posture):
    """The same posture pull, but not declared linear: it sends the relaxation down the general path."""

    def linear(self, ctx):  # noqa: ANN001, ANN201
        return None

    def torque(self, ctx):  # noqa: ANN001, ANN201
        return self.stiffness * (self.q_ref - ctx.q)


@pytest.fixture(scope="module")
def arm():
    body = pmp.robots.icub()
    return body, pmp.BodySchema(body, effectors=["r_hand"])


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from([3, 10]))
def test_lean_and_general_paths_give_the_same_rollout(arm, seed: int, steps: int) -> None:
    body, schema = arm
    rng = np.random.default_rng(seed)
    target = schema.forward(body.random_configuration(rng, joints=body.group_joints(["waist", "right_arm"])))
    net = schema.network_for(["r_hand"])
    goals = [PointAttractor("r_hand", target["r_hand"])]
    q0 = body.neutral()
    settings_ = RelaxationSettings(steps=steps, terminal_iterations=0)
    lean = relax(net, goals, q0, fields=[Posture(q0, stiffness=0.5), JointRange()], settings=settings_)
    general = relax(net, goals, q0, fields=[_PostureCalledPerSample(q0, stiffness=0.5)], settings=settings_)
    np.testing.assert_allclose(lean.t, general.t)
    np.testing.assert_allclose(lean.q, general.q, atol=1e-9)
    np.testing.assert_allclose(lean.x["r_hand"], general.x["r_hand"], atol=1e-9)
    np.testing.assert_allclose(lean.tau, general.tau, atol=1e-7)
    np.testing.assert_allclose(lean.force["r_hand"], general.force["r_hand"], atol=1e-7)


def test_step_control_adds_samples_only_where_the_flow_is_curved(arm) -> None:
    body, schema = arm
    start = schema.forward(body.neutral())["r_hand"]
    easy = schema.reach({"r_hand": start + np.array([-0.01, 0.005, 0.0])})
    assert len(easy.t) == 4  # the planned TBG grid, nothing added
    rng = np.random.default_rng(3)
    grown = 0
    for _ in range(30):
        target = schema.forward(body.random_configuration(rng, joints=body.group_joints(["waist", "right_arm"])))
        r = schema.reach(target)
        assert np.all(np.diff(r.t) > 0) and r.t[-1] == pytest.approx(1.0)
        grown += len(r.t) > 4
    assert grown > 0


def test_goals_must_pull_every_effector_once(arm) -> None:
    body, _ = arm
    schema = pmp.BodySchema(body, effectors=["r_hand", "l_hand"])
    net = schema.network_for(["r_hand", "l_hand"])
    from pmp_schema.errors import InvalidTargetError

    with pytest.raises(InvalidTargetError, match="l_hand"):
        relax(net, [PointAttractor("r_hand", [-0.3, 0.1, 0.0])], body.neutral())


def test_deep_step_control_never_takes_an_empty_interval(arm) -> None:
    body, _ = arm
    schema = pmp.BodySchema(body, effectors=["r_hand", "l_hand"])
    net = schema.network_for(["r_hand", "l_hand"])
    st_ = RelaxationSettings(steps=10, nonlinearity=0.05, max_splits=200)
    rng = np.random.default_rng(7)
    for _ in range(10):
        target = schema.forward(body.random_configuration(rng))
        r = relax(net, [PointAttractor(e, p) for e, p in target.items()], body.neutral(),
                  fields=[Posture(None, stiffness=0.2)], settings=st_)
        assert np.all(np.diff(r.t) >= 0.5e-4) and np.all(np.isfinite(r.q)) and r.t[-1] == pytest.approx(1.0)
