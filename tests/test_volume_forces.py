"""The compiled volume kernels' torque and hard rows, per joint, against the fields' own (Pinocchio) per item."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_volume_broad_phase import _items_exact

import pmp_schema as pmp
from pmp_schema.network.contributions import PointAttractor
from pmp_schema.network.engine import compiled, volume_forces, volume_kernels
from pmp_schema.network.engine.bound import BoundNetwork


@pytest.fixture(scope="module")
def near_plan() -> tuple:
    """A panda plan whose volume fields reach far (10 cm of influence): many items act at once."""
    body = pmp.robots.example_robot("panda")
    schema = pmp.BodySchema(body, effectors=["panda_hand_tcp"])
    q0 = body.neutral()
    table = pmp.fields.Obstacle.box((0.5, 0.0, 0.1), (0.2, 0.3, 0.05), links="all", effectors=(), influence=0.1)
    fields = [pmp.fields.SelfCollision(influence=0.1, stiffness=3.0), table]
    plan = BoundNetwork(schema.network, [PointAttractor("panda_hand_tcp", np.array([0.4, 0.1, 0.4])), *fields], q0)
    return body, plan, compiled.loop_arrays(plan, 1e-3), table


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_the_repulsion_summed_per_joint_is_the_fields_torque_per_item(near_plan: tuple, seed: int) -> None:
    """torque_into (wrenches per joint, down the tree) equals the fields' J^T F at the witness points."""
    body, plan, cp, _ = near_plan
    q = body.random_configuration(np.random.default_rng(seed))
    vw = volume_kernels.volume_workspace(cp.volume, cp.kin[0].shape[0], body.nq)
    tau = np.empty(body.nq)
    volume_forces.torque_into(cp.kin, cp.volume, q, vw, tau)
    plan.pose(q)
    expected = plan.nonlinear(q, 0.0)
    np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-9 * (1.0 + np.abs(expected).max()))


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), size=st.floats(0.02, 0.6))
def test_the_rows_are_the_deepest_predicted_item_of_each_group(near_plan: tuple, seed: int, size: float) -> None:
    """Each row is, of its group, the item whose exact first-order gap after dq is deepest, and only those inside."""
    body, plan, cp, table = near_plan
    rng = np.random.default_rng(seed)
    q = body.random_configuration(rng)
    dq = rng.normal(size=body.nq)
    dq *= size / np.abs(dq).sum()
    volume = cp.volume
    vw = volume_kernels.volume_workspace(volume, cp.kin[0].shape[0], body.nq)
    groups = vw[9].shape[0]
    jac, rhs = np.zeros((groups, body.nq)), np.zeros(groups)
    n = volume_forces.rows_into(cp.kin, volume, q, dq, vw, jac, rhs, 0)
    gap, rows = _items_exact(body, volume, table, q)
    gap -= volume[4][:, 3]  # to the floor
    predicted, group = gap + rows @ dq, volume[3][:, 3]
    expected = [int(np.flatnonzero(group == g)[np.argmin(predicted[group == g])]) for g in np.unique(group)
                if predicted[group == g].min() < -1e-9]
    assert n >= len(expected)  # (an item within rounding of the clearance may be counted by the kernels)
    chosen = [int(np.flatnonzero(np.all(np.isclose(rows, jac[k], atol=1e-9), axis=1)
                                 & np.isclose(-gap, rhs[k], atol=1e-9))[0]) for k in range(n)]
    for i in expected:
        assert i in chosen
    for i in chosen:
        assert predicted[i] < 1e-9
        assert predicted[i] <= predicted[group == group[i]].min() + 1e-9
