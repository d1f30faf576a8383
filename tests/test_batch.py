"""reach_many equals looping reach; its input is validated with errors that name the value."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.batch import limit_margin
from pmp_schema.errors import InvalidConfigurationError, InvalidTargetError, UnknownFrameError


@pytest.fixture(scope="module")
def arm(icub) -> pmp.BodySchema:
    return pmp.BodySchema(icub, effectors=["r_hand"])


def _targets(schema: pmp.BodySchema, n: int, seed: int, *, far: int = 0) -> dict[str, np.ndarray]:
    body = schema.body
    rng = np.random.default_rng(seed)
    joints = body.group_joints(list(body.groups))
    out = {e: [] for e in schema.effectors}
    for _ in range(n):
        x = schema.forward(body.random_configuration(rng, joints=joints))
        for e in schema.effectors:
            out[e].append(x[e])
    arr = {e: np.array(v) for e, v in out.items()}
    for e in arr:  # a few out of reach, so that both verdicts are compared
        arr[e][:far] += np.array([0.0, 0.0, 2.0])
    return arr


def test_equals_looping_reach_on_500_targets(arm) -> None:
    targets = _targets(arm, 500, seed=0, far=10)["r_hand"]
    batch = arm.reach_many(targets)
    assert len(batch) == 500 and batch.rollouts is None
    for i, t in enumerate(targets):
        r = arm.reach({"r_hand": t})
        assert batch.reached[i] == r.reached
        np.testing.assert_array_equal(batch.q_final[i], r.q_final)  # the same compiled relaxations, bit for bit
        assert batch.error["r_hand"][i] == r.error["r_hand"]
        assert batch.attempts[i] == r.attempts
    assert not batch.reached[:10].any() and batch.reached[10:].mean() > 0.95


def test_bimanual_dict_and_per_target_starts(icub_schema) -> None:
    targets = _targets(icub_schema, 6, seed=1)
    rng = np.random.default_rng(2)
    body = icub_schema.body
    q0 = np.array([body.random_configuration(rng, joints=body.group_joints(["left_arm", "right_arm"]))
                   for _ in range(6)])
    batch = icub_schema.reach_many(targets, q0=q0, rollouts=True)
    assert batch.effectors == ("r_hand", "l_hand")
    for i in range(6):
        r = icub_schema.reach({e: targets[e][i] for e in targets}, q0=q0[i])
        np.testing.assert_allclose(batch.q_final[i], r.q_final, rtol=0, atol=1e-9)
        np.testing.assert_allclose(batch.rollouts[i].q, r.q, rtol=0, atol=1e-9)
        assert batch.limit_margin[i] == pytest.approx(limit_margin(r.q, body.lower, body.upper))
    assert np.all(batch.residual >= batch.error["l_hand"]) and np.all(batch.residual >= batch.error["r_hand"])


def test_limit_margin_is_the_worst_sample_of_a_moving_joint() -> None:
    lower, upper = np.array([-1.0, 0.0, -2.0]), np.array([1.0, 1.0, 2.0])
    q = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 1.0], [0.1, 0.0, 1.9]])  # joint 1 stays at its limit
    assert limit_margin(q, lower, upper) == pytest.approx(0.1 / 4.0)
    q[1, 0] = 1.2
    assert limit_margin(q, lower, upper) == pytest.approx(-0.1)
    assert np.isnan(limit_margin(np.zeros((3, 3)), lower, upper))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), samples=st.integers(1, 6))
def test_limit_margin_from_the_extremes_equals_every_sample(seed: int, samples: int) -> None:
    """The margin is computed from each joint's lowest and highest sample: the same value, to the bit."""
    rng = np.random.default_rng(seed)
    lower = rng.uniform(-3.0, 0.0, 5)
    upper = lower + rng.uniform(0.1, 4.0, 5)
    q = rng.uniform(lower - 0.2, upper + 0.2, (samples, 5))
    still = rng.random(5) < 0.4  # joints that never move
    q[:, still] = q[0, still]
    moved = np.any(q != q[:1], axis=0)
    if not moved.any():
        assert np.isnan(limit_margin(q, lower, upper))
        return
    lo, hi, qm = lower[moved], upper[moved], q[:, moved]
    every_sample = float(np.min(np.minimum(qm - lo, hi - qm) / (hi - lo)))
    assert limit_margin(q, lower, upper) == every_sample


def test_bad_targets_are_named(arm, icub_schema) -> None:
    with pytest.raises(InvalidTargetError, match=r"\(5, 2\)"):
        arm.reach_many(np.zeros((5, 2)))
    with pytest.raises(InvalidTargetError, match="row 1"):
        arm.reach_many(np.array([[0.0, 0.0, 0.0], [np.nan, 0.0, 0.0]]))
    with pytest.raises(InvalidTargetError, match="dict"):
        icub_schema.reach_many(np.zeros((2, 3)))
    with pytest.raises(InvalidTargetError, match="as many"):
        icub_schema.reach_many({"r_hand": np.zeros((2, 3)), "l_hand": np.zeros((3, 3))})
    with pytest.raises(UnknownFrameError, match="r_hnd"):
        arm.reach_many({"r_hnd": np.zeros((2, 3))})
    with pytest.raises(InvalidConfigurationError, match=r"\(2, 17\)"):
        arm.reach_many(np.zeros((2, 3)), q0=np.zeros((3, 17)))
    with pytest.raises(InvalidTargetError, match="N >= 1"):
        arm.reach_many(np.zeros((0, 3)))


@settings(max_examples=20, deadline=None)
@given(st.lists(st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3), min_size=1, max_size=4))
def test_any_finite_targets_give_one_row_each(arm, points) -> None:
    batch = arm.reach_many(np.array(points))
    assert batch.q_final.shape == (len(points), arm.body.nq)
    assert np.all(batch.error["r_hand"] >= 0) and np.all((batch.error["r_hand"] < 1e-3) == batch.reached)


def test_compiled_batches_equal_looping_reach_in_every_mode_and_start(icub_schema, monkeypatch) -> None:
    """Per-row starts, overt mode, a schema of two effectors: each row bit-equal to its own reach."""
    from pmp_schema.network.engine import compiled

    calls = []
    original = compiled.relax_many
    monkeypatch.setattr(compiled, "relax_many", lambda *a: calls.append(a[5].shape[0]) or original(*a))
    targets = _targets(icub_schema, 8, seed=3, far=2)
    body = icub_schema.body
    rng = np.random.default_rng(4)
    q0 = np.array([body.random_configuration(rng, joints=body.group_joints(["left_arm", "right_arm"]))
                   for _ in range(4)])
    q0 = np.concatenate([q0, q0])  # rows 4-7 start where rows 0-3 do: four starts, two rows each
    for mode in ("covert", "overt"):
        calls.clear()
        batch = icub_schema.reach_many(targets, q0=q0, mode=mode)
        assert calls and max(calls) == 2  # the rows of a start ran together, compiled
        for i in range(8):
            r = icub_schema.reach({e: targets[e][i] for e in targets}, q0=q0[i], mode=mode)
            np.testing.assert_array_equal(batch.q_final[i], r.q_final)
            assert batch.reached[i] == r.reached and batch.attempts[i] == r.attempts
            for e in targets:
                assert batch.error[e][i] == r.error[e]
        assert not batch.reached[:2].any()


def test_fields_with_python_parts_batch_one_by_one(arm) -> None:
    """An obstacle's torque field is Python: the batch runs each reach through the Python loop, equal to reach."""
    targets = _targets(arm, 6, seed=6)["r_hand"]
    sphere = pmp.network.Obstacle.sphere(targets[0] + np.array([0.0, 0.05, 0.0]), 0.02)
    batch = arm.reach_many(targets, fields=[sphere])
    for i, t in enumerate(targets):
        r = arm.reach({"r_hand": t}, fields=[sphere])
        np.testing.assert_array_equal(batch.q_final[i], r.q_final)
        assert batch.reached[i] == r.reached


def test_far_targets_pull_from_the_same_point_as_reach(arm) -> None:
    targets = np.array([[5e3, 1.0, 0.0], [0.2, -0.2, 1e9]])
    batch = arm.reach_many(targets)
    for i, t in enumerate(targets):
        r = arm.reach({"r_hand": t})
        np.testing.assert_array_equal(batch.q_final[i], r.q_final)
        assert batch.error["r_hand"][i] == r.error["r_hand"] and np.isfinite(r.error["r_hand"])
    assert not batch.reached.any()
