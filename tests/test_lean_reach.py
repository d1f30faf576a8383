"""The lean single reach: lazy rollouts equal the eager construction; kept plans equal plans bound anew."""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.attempts import relax_attempts
from pmp_schema.network.contributions import PointAttractor
from pmp_schema.network.engine import compiled
from pmp_schema.network.engine.relaxation import _COMPILED, prepare
from pmp_schema.network.engine.sampling import build_rollout
from pmp_schema.network.rollout import LAZY, VIEWS, Rollout, reached
from pmp_schema.schema import COVERT, DEFAULT_RANGE, OVERT, RETRIES


def _fields_equal(a: Rollout, b: Rollout) -> None:
    """Every field of the two rollouts bit-equal (arrays, and dicts of arrays or floats)."""
    for f in dataclasses.fields(Rollout):
        va, vb = getattr(a, f.name), getattr(b, f.name)
        if isinstance(va, dict):
            assert list(va) == list(vb), f.name
            for k in va:
                np.testing.assert_array_equal(va[k], vb[k], err_msg=f"{f.name}[{k}]")
        elif isinstance(va, np.ndarray):
            np.testing.assert_array_equal(va, vb, err_msg=f.name)
        else:
            assert va == vb, f.name


@pytest.fixture(scope="module")
def arm(icub) -> pmp.BodySchema:
    return pmp.BodySchema(icub, effectors=["r_hand"])


@pytest.fixture(scope="module")
def both(icub) -> pmp.BodySchema:
    return pmp.BodySchema(icub, effectors=["r_hand", "l_hand"])


def _targets(schema: pmp.BodySchema, n: int, seed: int) -> list[dict[str, np.ndarray]]:
    body = schema.body
    rng = np.random.default_rng(seed)
    out = [schema.forward(body.random_configuration(rng)) for _ in range(n)]
    out.append({e: np.array([3.0, -2.0, 1.0]) for e in schema.effectors})  # out of reach
    out.append({e: np.array([2e3, 1e3, -5e2]) for e in schema.effectors})  # beyond MAX_PULL: pulled from 1 km
    return out


@pytest.mark.parametrize("settings", [COVERT, RETRIES[0].settings(COVERT), OVERT], ids=["covert", "retry", "overt"])
@pytest.mark.parametrize("which", ["arm", "both"])
def test_a_lazy_rollout_equals_the_eager_construction(request, which: str, settings) -> None:
    schema = request.getfixturevalue(which)
    start = schema.body.neutral()
    posture = pmp.fields.Posture(start, stiffness=schema.posture_stiffness)
    for targets in _targets(schema, 4, seed=1):
        goals = [PointAttractor(e, p) for e, p in targets.items()]
        net = schema.network_for(tuple(targets))
        lazy = pmp.network.relax(net, goals, start, fields=[DEFAULT_RANGE, posture], settings=settings)
        assert "_parts" in lazy.__dict__  # nothing built yet
        assert ("q" in lazy.__dict__) == (settings is OVERT)  # a short relaxation's samples: views made when read
        plan, cp = prepare(net, [*goals, DEFAULT_RANGE, posture], start, settings)
        assert cp is not None
        eager = build_rollout(plan, _COMPILED, compiled.integrate(plan, cp, start, 1.0, settings), settings,
                              lazy=False)
        _fields_equal(lazy, eager)
        assert "_parts" not in lazy.__dict__ and set(LAZY) | set(VIEWS) <= set(lazy.__dict__)


def test_a_rollouts_trajectories_read_before_its_samples_equal_the_eager_construction(both) -> None:
    """Reading a trajectory first builds the samples' views too: the same rollout, read in either order."""
    unread = 0
    for targets in _targets(both, 4, seed=4):
        first = both.reach(targets)
        unread += "q" not in first.__dict__  # (a retry's residual was read: its samples' views are made)
        force = first.force  # the trajectories first
        again = pmp.BodySchema(both.body, effectors=["r_hand", "l_hand"]).reach(targets)
        _fields_equal(again, first)  # the samples first (the fields in their order)
        assert force is first.force and "_parts" not in first.__dict__
    assert unread >= 2


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.sampled_from([0.0, 1e-3, 2e-3, 0.5, np.inf, np.nan]),
                          st.sampled_from([1e-3, 1e-2, np.inf])), min_size=1, max_size=4))
def test_the_compiled_verdict_is_the_rollouts(pairs: list[tuple[float, float]]) -> None:
    """compiled.below, the verdict of a compiled covert reach, is Rollout.reached: an error at its tolerance misses."""
    errors, tolerances = np.array([e for e, _ in pairs]), np.array([t for _, t in pairs])
    assert compiled.below(errors, tolerances) == reached(errors.tolist(), tolerances.tolist())


def test_a_lazy_rollout_of_the_python_loop_equals_its_eager_construction(arm) -> None:
    start = arm.body.neutral()
    obstacle = pmp.fields.Obstacle.sphere([-0.27, 0.15, 0.0], 0.03, effectors=("r_hand",))
    goals = [PointAttractor("r_hand", [-0.30, 0.12, -0.02])]
    r = pmp.network.relax(arm.network, goals, start, fields=[obstacle, DEFAULT_RANGE], settings=COVERT)
    rebuilt = Rollout(**{f.name: getattr(r, f.name) for f in dataclasses.fields(Rollout)})
    _fields_equal(r, rebuilt)
    assert r.force["r_hand"].shape == (len(r.t), 3)


def test_a_lazy_rollout_pickles_and_updates_with_its_values(arm) -> None:
    r = arm.reach({"r_hand": [-0.30, 0.12, -0.02]})
    moved = r.updated(attempts=3, changed=("a retry",))
    assert "_parts" in moved.__dict__ and moved.attempts == 3 and moved.changed == ("a retry",)
    assert "q" not in moved.__dict__  # its samples' views not made yet either
    back = pickle.loads(pickle.dumps(r))
    assert "_parts" not in back.__dict__
    _fields_equal(back, r)
    _fields_equal(dataclasses.replace(moved, attempts=1, changed=()), r)
    with pytest.raises(AttributeError, match="no_such"):
        r.no_such  # noqa: B018


def test_kept_plans_give_what_plans_bound_anew_give(both) -> None:
    """Reaches through the schema's kept plans equal the same attempts bound for each reach alone."""
    start = both.body.neutral()
    for targets in _targets(both, 12, seed=2):
        r = both.reach(targets)
        goals = [PointAttractor(e, p) for e, p in targets.items()]
        fresh = relax_attempts(both.network_for(tuple(targets)), goals, start, 1.0, (), COVERT, retries=3,
                               mode="covert", posture_stiffness=both.posture_stiffness)
        np.testing.assert_array_equal(r.q_final, fresh.q_final)
        assert r.error == fresh.error and r.reached == fresh.reached and r.attempts == fresh.attempts
        assert r.changed == fresh.changed
        _fields_equal(r, fresh)
    toward = next(iter(both._by_arguments.values()))[0].bound(0, ()).toward
    assert toward._relax_measured.direct  # the kept plan's relaxation entered its compiled code without dispatch


def test_a_start_changed_in_place_is_a_new_start(icub) -> None:
    arm = pmp.BodySchema(icub, effectors=["r_hand"])  # nothing kept yet: the first start is this array
    q0 = arm.body.neutral()
    target = {"r_hand": [-0.28, 0.10, 0.05]}
    a = arm.reach(target, q0=q0)
    q0[arm.body.joint_indices(["r_elbow"])] += 0.3  # the same array, another posture
    b = arm.reach(target, q0=q0)
    np.testing.assert_array_equal(b.q[0], q0)
    assert not np.array_equal(a.q[0], b.q[0])
    fresh = pmp.BodySchema(arm.body, effectors=["r_hand"]).reach(target, q0=q0.copy())
    _fields_equal(b, fresh)
    again = arm.reach(target, q0=arm.body.neutral())  # the first start again: its kept plans start there still
    np.testing.assert_array_equal(again.q[0], arm.body.neutral())
    _fields_equal(again, a)


def test_a_tool_attached_drops_the_kept_plans(icub) -> None:
    schema = pmp.BodySchema(icub, effectors=["r_hand"])
    target = {"r_hand": [-0.28, 0.10, 0.05]}
    before = schema.reach(target)
    tip = schema.attach_tool("r_hand", pmp.robots.tool("stick"))
    assert schema.reach({tip: [-0.40, 0.10, 0.05]}).q.shape[1] == schema.body.nq
    schema.detach_tool(tip)
    _fields_equal(schema.reach(target), before)


def test_the_nodes_hold_the_last_rollout_when_read(arm) -> None:
    r = arm.reach({"r_hand": [-0.30, 0.12, -0.02]})
    unit = arm.network.effector_units["r_hand"]
    np.testing.assert_array_equal(unit.displacement, r.x["r_hand"][-1])
    np.testing.assert_array_equal(unit.force, r.force["r_hand"][-1])
    for joints in arm.network.joint_units.values():
        np.testing.assert_array_equal(joints.force, r.tau[-1, joints.indices])


def test_points_and_poses_of_one_effector_keep_plans_of_their_own(arm) -> None:
    """A pose batch after a point batch (same effector, start and settings) is not run on the points' plan."""
    import pinocchio as pin

    body = arm.body
    rng = np.random.default_rng(5)
    qs = [body.random_configuration(rng, joints=body.group_joints(["waist", "right_arm"])) for _ in range(3)]
    placements = [body.frame_placement(q, "r_hand") for q in qs]
    points = np.array([p.translation for p in placements])
    arm.reach_many(points)
    poses = arm.reach_many([pin.SE3(p.rotation, p.translation) for p in placements])
    fresh = pmp.BodySchema(body, effectors=["r_hand"]).reach_many([pin.SE3(p.rotation, p.translation)
                                                                  for p in placements])
    np.testing.assert_array_equal(poses.q_final, fresh.q_final)
    np.testing.assert_array_equal(poses.angle_error["r_hand"], fresh.angle_error["r_hand"])
    single = arm.reach({"r_hand": placements[0]})
    assert "r_hand" in single.angle_error
    np.testing.assert_array_equal(single.q_final, fresh.q_final[0])


def _differs(a: Rollout, b: Rollout) -> bool:
    """Two reaches that did not run the same relaxations (a stale kept plan would make them equal)."""
    return (a.attempts != b.attempts or a.t.shape != b.t.shape or not np.array_equal(a.t, b.t)
            or not np.array_equal(a.q_final, b.q_final))


def test_a_kept_plan_serves_only_the_reaches_it_was_bound_for(icub) -> None:
    """Each argument that changes a plan but not its targets gets its own: a stale kept plan would fail here.

    Each reach of one schema, run right after the same reach with the defaults (which keeps its
    plans), equals the reach of a schema that has kept nothing, and differs from the default one.
    """
    body = icub
    schema = pmp.BodySchema(body, effectors=["r_hand"])
    near = {"r_hand": np.array([-0.28, 0.10, 0.05])}
    far = {"r_hand": np.array([-0.9, 0.3, 0.2])}  # out of reach: every retry runs
    start = body.neutral()
    start[body.joint_indices(["r_elbow"])] += 0.4
    changes = {
        "settings": (near, {"settings": dataclasses.replace(COVERT, steps=6)}),
        "tolerance": (near, {"settings": dataclasses.replace(COVERT, position_tolerance=1e-7)}),
        "fields": (near, {"fields": (pmp.fields.JointRange(margin=0.2, stiffness=5.0),)}),
        "duration": (near, {"duration": 0.5}),
        "mode": (near, {"mode": "overt"}),
        "start": (near, {"q0": start}),
        "retries": (far, {"retries": 1}),
    }
    for name, (target, change) in changes.items():
        default = schema.reach(target)
        changed = schema.reach(target, **change)
        fresh = pmp.BodySchema(body, effectors=["r_hand"]).reach(target, **change)
        _fields_equal(changed, fresh)
        assert _differs(changed, default), name
    default = schema.reach(near)
    schema.posture_stiffness = 3.0
    changed = schema.reach(near)
    _fields_equal(changed, pmp.BodySchema(body, effectors=["r_hand"], posture_stiffness=3.0).reach(near))
    assert _differs(changed, default)
    with pytest.raises(pmp.errors.InvalidParameterError, match="posture_stiffness"):
        schema.posture_stiffness = -1.0


def test_a_lazy_rollout_keeps_the_targets_it_was_given(arm) -> None:
    """A target array changed in place after the reach does not change the rollout's lazy trajectories."""
    target = np.array([-0.30, 0.12, -0.02])
    r = arm.reach({"r_hand": target})
    target += 0.05
    eager = pmp.BodySchema(arm.body, effectors=["r_hand"]).reach({"r_hand": [-0.30, 0.12, -0.02]})
    _fields_equal(r, eager)


def test_the_trajectories_read_late_are_those_of_the_reach(both) -> None:
    """Reaches in between (same kept plans, other targets) leave an earlier rollout's lazy trajectories as they were."""
    targets = _targets(both, 3, seed=7)
    first = both.reach(targets[0])
    for t in targets[1:]:
        both.reach(t)
    fresh = pmp.BodySchema(both.body, effectors=["r_hand", "l_hand"]).reach(targets[0])
    _fields_equal(first, fresh)


def test_a_reach_with_checked_arguments_still_checks_its_targets(icub) -> None:
    """Arguments kept from an earlier reach skip their checks; the targets, new each time, do not."""
    schema = pmp.BodySchema(icub, effectors=["r_hand"])
    q0 = schema.body.neutral()
    first = schema.reach({"r_hand": np.array([-0.28, 0.10, 0.05])}, q0=q0)
    with pytest.raises(pmp.errors.InvalidTargetError, match="finite"):
        schema.reach({"r_hand": np.array([np.nan, 0.10, 0.05])}, q0=q0)
    with pytest.raises(pmp.errors.InvalidTargetError, match="3-vector"):
        schema.reach({"r_hand": np.array([-0.28, 0.10])}, q0=q0)
    with pytest.raises(pmp.errors.UnknownFrameError):
        schema.reach({"l_hand": np.array([-0.28, 0.10, 0.05])}, q0=q0)
    pose = schema.body.frame_placement(q0, "r_hand")
    turned = schema.reach({"r_hand": pose.homogeneous}, q0=q0)  # a pose of the same effector: its own plans
    assert "r_hand" in turned.angle_error and "r_hand" not in first.angle_error
    bad = q0.copy()
    bad[0] = 1e3  # the same kind of start, out of its limits: checked, being another start
    with pytest.raises(pmp.errors.InvalidConfigurationError):
        schema.reach({"r_hand": np.array([-0.28, 0.10, 0.05])}, q0=bad)
    with pytest.raises(pmp.errors.PmpError):
        schema.reach({"r_hand": np.array([-0.28, 0.10, 0.05])}, q0=q0, duration=True)  # equal to 1.0, not a float
    again = schema.reach({"r_hand": np.array([-0.28, 0.10, 0.05])}, q0=q0.tolist())  # no key: checked, equal
    np.testing.assert_array_equal(again.q_final, first.q_final)
