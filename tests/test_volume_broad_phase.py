"""The broad phase of the compiled volume fields: its group bounds and levers hold for every item (Pinocchio)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.network.contributions import PointAttractor
from pmp_schema.network.contributions.volume import point_rows
from pmp_schema.network.engine import compiled, volume_kernels
from pmp_schema.network.engine.bound import BoundNetwork


@pytest.fixture(scope="module")
def panda_volume() -> tuple:
    body = pmp.robots.example_robot("panda")
    schema = pmp.BodySchema(body, effectors=["panda_hand_tcp"])
    q0 = body.neutral()
    table = pmp.fields.Obstacle.box((0.5, 0.0, 0.1), (0.2, 0.3, 0.05), links="all", effectors=())
    plan = BoundNetwork(schema.network, [PointAttractor("panda_hand_tcp", np.array([0.4, 0.1, 0.4])),
                                         pmp.fields.SelfCollision(), table], q0)
    cp = compiled.loop_arrays(plan, 1e-3)
    return body, cp, table


def _items_exact(body: pmp.robots.Body, volume: tuple, table: pmp.fields.Obstacle,
                 q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every item's gap (m) and row n^T (J_a - J_b) at q, from Pinocchio's kinematics and the field's own shape."""
    model = body.model
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    joint, centre, radius, items, params = volume[:5]
    c = np.array([data.oMi[int(j)].act(x) for j, x in zip(joint, centre, strict=True)])
    a, b = items[:, 0], items[:, 1]
    pair = b >= 0
    gap, rows = np.empty(len(items)), np.zeros((len(items), model.nv))
    v = c[a[pair]] - c[b[pair]]
    dist = np.linalg.norm(v, axis=1)
    n = v / dist[:, None]
    gap[pair] = dist - radius[a[pair]] - radius[b[pair]] - params[pair, 0]
    rows[pair] = (point_rows(model, data, joint[a[pair]], c[a[pair]] - radius[a[pair], None] * n, n)
                  - point_rows(model, data, joint[b[pair]], c[b[pair]] + radius[b[pair], None] * n, n))
    d, m = table.clearances(c[a[~pair]], radius[a[~pair]])
    gap[~pair] = d  # (to the clearance surface: margin and radius taken off)
    rows[~pair] = point_rows(model, data, joint[a[~pair]], c[a[~pair]] - radius[a[~pair], None] * m, m)
    return gap, rows


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_group_bounds_and_levers_hold_every_item(panda_volume: tuple, seed: int) -> None:
    """No item of a group is nearer than the group's bound, nor closes faster per joint speed than its lever."""
    body, cp, table = panda_volume
    volume = cp.volume
    q = body.random_configuration(np.random.default_rng(seed))
    vw = volume_kernels.volume_workspace(volume, cp.kin[0].shape[0], body.nq)
    volume_kernels.evaluate(cp.kin, volume, q, vw)
    gap, rows = _items_exact(body, volume, table, q)
    group = volume[3][:, 3]
    bound, lever = vw[12], volume[9]
    assert np.all(bound[group] <= gap + 1e-9)
    assert np.all(np.abs(rows) <= lever[group] + 1e-9)
    evaluated = np.isfinite(vw[3])
    np.testing.assert_allclose(vw[3][evaluated], gap[evaluated], atol=1e-9)  # the kernels' gaps where evaluated
    skipped = ~evaluated
    assert np.all(gap[skipped] >= volume[4][skipped, 2])  # a skipped item is out of its influence


def test_the_broad_phase_skips_far_groups(panda_volume: tuple) -> None:
    """At home most of the panda's link pairs are out of influence: their items are not evaluated."""
    body, cp, _ = panda_volume
    vw = volume_kernels.volume_workspace(cp.volume, cp.kin[0].shape[0], body.nq)
    volume_kernels.evaluate(cp.kin, cp.volume, body.neutral(), vw)
    assert np.mean(np.isinf(vw[3])) > 0.5
