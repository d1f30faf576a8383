"""Pose goals: reach and reach_many with full 6-D poses, checked against independent kinematics."""

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import pmp_schema as pmp
from pmp_schema import poses as pmp_poses
from pmp_schema.closest import closer, rollout_shortfall, shortfall
from pmp_schema.errors import InvalidParameterError, InvalidTargetError
from pmp_schema.modes import COVERT, POSE_FIRST, POSE_RETRIES, RETRIES, reach_attempts, retries_for
from pmp_schema.network import Orientation, RelaxationSettings
from pmp_schema.network.contributions.orientation import ORTHONORMAL, as_rotation
from pmp_schema.network.engine import kernels, relax
from pmp_schema.network.rotations import AXIS, ROTATION, goal_error, log3, long_way
from pmp_schema.robots import example_robots

FINE = replace(COVERT, position_tolerance=1e-5, angle_tolerance=1e-5)


@pytest.fixture(scope="module")
def panda():
    body = pmp.robots.example_robot("panda")
    urdf = yourdfpy.URDF.load(str(example_robots.robots_dir() / "panda_description/urdf/panda.urdf"),
                              load_meshes=False, build_collision_scene_graph=False)
    return body, pmp.BodySchema(body, effectors=["panda_hand_tcp"]), urdf


def _poses(body, effector: str, n: int, seed: int) -> list[pin.SE3]:
    rng = np.random.default_rng(seed)
    return [body.frame_placement(body.random_configuration(rng), effector) for _ in range(n)]


def _yourdfpy_pose(body, urdf, q: np.ndarray, frame: str) -> np.ndarray:
    """The frame's 4x4 placement at q by yourdfpy (its own URDF parser and kinematics)."""
    urdf.update_cfg({j: float(v) for j, v in zip(body.joint_names, q, strict=True)})
    return urdf.get_transform(frame_to=frame, frame_from=urdf.base_link)


def test_a_reached_pose_is_the_pose_by_independent_kinematics(panda) -> None:
    """The final configuration puts the hand within 1e-5 m and 1e-5 rad of the pose by yourdfpy and scipy."""
    body, schema, urdf = panda
    reached = 0
    for pose in _poses(body, "panda_hand_tcp", 12, seed=3):
        r = schema.reach({"panda_hand_tcp": pose}, settings=FINE)
        m = _yourdfpy_pose(body, urdf, r.q_final, "panda_hand_tcp")
        dist = np.linalg.norm(m[:3, 3] - pose.translation)
        angle = Rotation.from_matrix(pose.rotation @ m[:3, :3].T).magnitude()
        assert abs(dist - r.error["panda_hand_tcp"]) < 1e-9
        assert abs(angle - r.angle_error["panda_hand_tcp"]) < 1e-9
        assert r.reached == (dist < 1e-5 and angle < 1e-5)
        reached += r.reached
    assert reached >= 11


def test_the_forms_of_a_pose_are_the_same_goal(panda) -> None:
    """An SE3, a (position, rotation) pair and a 4x4 give the same reach; a point alone gives no angle error."""
    body, schema, _ = panda
    pose = _poses(body, "panda_hand_tcp", 1, seed=5)[0]
    runs = [schema.reach({"panda_hand_tcp": v}, settings=FINE)
            for v in (pose, (pose.translation, pose.rotation), pose.homogeneous)]
    for r in runs[1:]:
        np.testing.assert_array_equal(r.q, runs[0].q)
    assert runs[0].angle_error["panda_hand_tcp"] < 1e-5 and runs[0].moment["panda_hand_tcp"].shape == (
        len(runs[0].t), 3)
    point = schema.reach({"panda_hand_tcp": pose.translation})
    assert point.angle_error == {}


def test_reach_many_with_poses_equals_reach(panda) -> None:
    """(N, 4, 4) arrays and lists of SE3: each row's verdict, angle error and configuration are its reach's."""
    body, schema, _ = panda
    poses = _poses(body, "panda_hand_tcp", 20, seed=9)
    stacked = np.array([p.homogeneous for p in poses])
    batch = schema.reach_many(stacked, settings=FINE)
    listed = schema.reach_many(poses, settings=FINE)
    np.testing.assert_array_equal(batch.q_final, listed.q_final)
    for i, pose in enumerate(poses):
        r = schema.reach({"panda_hand_tcp": pose}, settings=FINE)
        assert batch.reached[i] == r.reached and batch.attempts[i] == r.attempts
        np.testing.assert_allclose(batch.q_final[i], r.q_final, rtol=0, atol=1e-10)
        assert abs(batch.angle_error["panda_hand_tcp"][i] - r.angle_error["panda_hand_tcp"]) < 1e-10
    np.testing.assert_array_equal(batch.rotations["panda_hand_tcp"], stacked[:, :3, :3])
    assert batch.attempts.max() > 1  # the pose retries ran
    assert "mrad" in batch.summary()


def test_pose_reaches_retry_the_long_way_round_and_points_keep_their_retries() -> None:
    """A full target rotation among the goals or fields selects the pose retries; an axis goal does not."""
    rotation = Orientation("tool0", rotation=np.eye(3))
    axis = Orientation("tool0", axis=[0, 0, 1], direction=[0, 0, -1])
    assert retries_for([rotation]) is POSE_RETRIES and any(r.settings(COVERT).long_way for r in POSE_RETRIES)
    assert retries_for([axis]) is RETRIES and retries_for([]) is RETRIES
    assert not any(r.settings(COVERT).long_way for r in RETRIES)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_icub_poses_reached_within_both_tolerances(icub_schema, seed: int) -> None:
    """Random poses of the iCub's hand (arm and waist): the verdict is the two tolerances, met by Pinocchio's FK."""
    body, schema = icub_schema
    pose = _poses(body, "r_hand", 1, seed)[0]
    st_ = replace(FINE, position_tolerance=1e-4, angle_tolerance=1e-4)
    r = schema.reach({"r_hand": pose}, settings=st_)
    final = body.frame_placement(r.q_final, "r_hand")
    angle = Rotation.from_matrix(pose.rotation @ final.rotation.T).magnitude()
    assert abs(angle - r.angle_error["r_hand"]) < 1e-9
    assert r.reached == (np.linalg.norm(final.translation - pose.translation) < 1e-4 and angle < 1e-4)
    assert r.reached or r.attempts == len(POSE_RETRIES)  # POSE_FIRST, then the pose retries after the first


@pytest.fixture(scope="module")
def icub_schema():
    body = pmp.robots.icub()
    return body, pmp.BodySchema(body, effectors=["r_hand"])


@settings(max_examples=200, deadline=None)
@given(axis=st.lists(st.floats(-1, 1), min_size=3, max_size=3), angle=st.floats(0, np.pi),
       near=st.sampled_from([0.0, 1e-9, 1e-4, 0.3]))
def test_log3_is_scipys_rotation_vector(axis: list[float], angle: float, near: float) -> None:
    """The kernel's rotation vector against scipy's, near 0 and near a half turn too."""
    a = np.array(axis)
    if np.linalg.norm(a) < 1e-3:
        return
    a /= np.linalg.norm(a)
    for theta in (angle, near, np.pi - near):
        r = Rotation.from_rotvec(theta * a).as_matrix()
        ref = Rotation.from_matrix(r).as_rotvec()
        got = log3(r)
        if np.linalg.norm(ref) > np.pi - 1e-6 and got @ ref < 0:  # a half turn: either sign is the rotation
            ref = -ref
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9)
        np.testing.assert_allclose(goal_error(ROTATION, r, np.eye(3)), got, rtol=0, atol=0)


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_axis_error_turns_the_axis_onto_the_direction(seed: int) -> None:
    """Turning a frame by the axis goal's error puts its axis on the direction (scipy's rotation)."""
    rng = np.random.default_rng(seed)
    rot = Rotation.random(random_state=rng.integers(2**31)).as_matrix()
    axis, direction = (v / np.linalg.norm(v) for v in rng.normal(size=(2, 3)))
    e = goal_error(AXIS, np.stack([axis, direction, np.zeros(3)]), rot)
    turned = Rotation.from_rotvec(e).as_matrix() @ rot
    np.testing.assert_allclose(turned @ axis, direction, atol=1e-9)
    assert np.linalg.norm(e) <= np.pi + 1e-12


def test_the_long_way_is_the_other_turn_until_the_half_turn() -> None:
    """2 pi - theta the other way on the start's side beyond a quarter turn; the short way past the half turn."""
    a = np.array([0.0, 0.6, 0.8])
    e = 2.0 * a
    np.testing.assert_allclose(long_way(e, a), -(2 * np.pi - 2.0) * a, atol=1e-15)
    np.testing.assert_array_equal(long_way(-2.0 * a, a), -2.0 * a)  # past the half turn
    np.testing.assert_array_equal(long_way(0.5 * a, a), 0.5 * a)  # near the goal: no full turn


@pytest.mark.parametrize("value, match", [
    ((np.zeros(3), np.ones((3, 3))), "not a rotation"),
    ((np.zeros(3), np.diag([1.0, 1.0, -1.0])), "not a rotation"),
    ((np.zeros(3), np.full((3, 3), np.nan)), "finite"),
    ((np.zeros(3), np.eye(4)), "3x3"),
    (np.eye(4) * 2, "homogeneous"),
    (np.ones((3, 4)), "homogeneous"),
    (pin.SE3(np.eye(3), np.array([np.nan, 0.0, 0.0])), "finite"),
])
def test_bad_poses_are_refused_naming_the_value(panda, value, match: str) -> None:
    _, schema, _ = panda
    with pytest.raises(InvalidTargetError, match=match):
        schema.reach({"panda_hand_tcp": value})


def test_bad_pose_arrays_are_refused_naming_the_row(panda) -> None:
    body, schema, _ = panda
    stacked = np.array([p.homogeneous for p in _poses(body, "panda_hand_tcp", 4, seed=1)])
    bad = stacked.copy()
    bad[2, :3, :3] *= 1.01
    with pytest.raises(InvalidTargetError, match="row 2"):
        schema.reach_many(bad)
    bad = stacked.copy()
    bad[3, 0, 3] = np.inf
    with pytest.raises(InvalidTargetError, match="row 3"):
        schema.reach_many(bad)
    with pytest.raises(InvalidTargetError, match=r"\(N, 3\) or \(N, 4, 4\)"):
        schema.reach_many(stacked[:, :3, :])


def test_tolerances_are_checked_and_tolerance_reads_the_position_one() -> None:
    st_ = RelaxationSettings(position_tolerance=2e-3, angle_tolerance=1e-3)
    assert st_.tolerance == 2e-3
    for bad in (dict(angle_tolerance=0.0), dict(position_tolerance=-1.0), dict(angle_tolerance=np.nan)):
        with pytest.raises(InvalidParameterError):
            RelaxationSettings(**bad)


def test_reach_many_with_a_wrist_field_and_poses_equals_reach(panda) -> None:
    """A palm-down axis goal among the fields, with points and with poses: compiled rows equal their reaches."""
    body, schema, _ = panda
    poses = _poses(body, "panda_hand_tcp", 6, seed=2)
    down = Orientation("panda_hand_tcp", axis=[0, 0, 1], direction=[0, 0, -1], tolerance=0.1)
    points = np.array([p.translation for p in poses])
    for targets, form in ((points, lambda i: poses[i].translation), (poses, lambda i: poses[i])):
        batch = schema.reach_many(targets, fields=[down])
        for i in range(len(poses)):
            r = schema.reach({"panda_hand_tcp": form(i)}, fields=[down])
            assert batch.reached[i] == r.reached
            np.testing.assert_allclose(batch.q_final[i], r.q_final, rtol=0, atol=1e-10)


@pytest.fixture(scope="module")
def ur5():
    body = pmp.robots.example_robot("ur5")
    return body, pmp.BodySchema(body, effectors=["tool0"])


def test_a_pose_that_only_a_restart_reaches(ur5) -> None:
    """A pose the three short relaxations miss is reached by a pull to a drawn posture, in reach and reach_many too."""
    body, schema = ur5
    pose = _poses(body, "tool0", 9, seed=8)[8]
    without = schema.reach({"tool0": pose}, settings=FINE, retries=2)  # POSE_FIRST, the long way round, the softer
    assert not without.reached and without.attempts == 3
    r = schema.reach({"tool0": pose}, settings=FINE)
    assert r.reached and r.attempts > 3 and "drawn inside the limits" in r.changed[0]
    final = body.frame_placement(r.q_final, "tool0")  # Pinocchio's FK, not the rollout's own errors
    assert np.linalg.norm(final.translation - pose.translation) < 1e-5
    assert Rotation.from_matrix(pose.rotation @ final.rotation.T).magnitude() < 1e-5
    batch = schema.reach_many([pose], settings=FINE)
    assert batch.reached[0] and batch.attempts[0] == r.attempts
    np.testing.assert_allclose(batch.q_final[0], r.q_final, rtol=0, atol=1e-10)


def test_the_shortfall_weighs_distance_and_angle_in_tolerances() -> None:
    """A pose missed by 1 mm and 1 rad is further than one missed by 2 mm and 1 mrad; below 1 is within both."""
    assert shortfall(2e-3, 1e-3, 1e-3, 1e-2) < shortfall(1e-3, 1.0, 1e-3, 1e-2)
    assert closer(shortfall(2e-3, 1e-3, 1e-3, 1e-2), shortfall(1e-3, 1.0, 1e-3, 1e-2))
    assert shortfall(0.9e-3, 0.9e-2, 1e-3, 1e-2) < 1 <= shortfall(0.9e-3, 1.1e-2, 1e-3, 1e-2)
    np.testing.assert_array_equal(shortfall(np.array([1.0, 3.0]), np.array([4.0, 0.0]), 1.0, 2.0), [2.0, 3.0])


def test_a_missed_pose_returns_the_attempt_closest_in_distance_and_angle(ur5) -> None:
    """Out of reach, every attempt misses: reach and reach_many return the least shortfall, not the least distance."""
    body, schema = ur5
    rng = np.random.default_rng(3)
    far = [pin.SE3(pin.exp3(rng.normal(size=3)), np.array([1.5, 0.0, 0.3]) + 0.1 * rng.normal(size=3))
           for _ in range(6)]
    every = len(POSE_RETRIES) - 1  # all the retries of a covert pose reach: those after the first
    prepared = schema.prepared(("tool0",), body.neutral(), (), FINE, 1.0, retries=every, mode="covert", poses=True)
    differs = 0
    for pose in far:
        goals = pmp_poses.goals("tool0", pose)
        each = [prepared.relax_one(prepared.bound(k, goals), goals) for k in range(1 + every)]
        assert not any(a.reached for a in each)
        best = each[int(np.argmin([rollout_shortfall(a) for a in each]))]
        differs += best is not each[int(np.argmin([a.residual for a in each]))]
        r = schema.reach({"tool0": pose}, settings=FINE)
        assert not r.reached and r.attempts == len(each)
        np.testing.assert_allclose(r.q_final, best.q_final, rtol=0, atol=1e-12)
        batch = schema.reach_many([pose], settings=FINE)
        np.testing.assert_allclose(batch.q_final[0], r.q_final, rtol=0, atol=1e-10)
        assert abs(batch.angle_error["tool0"][0] - r.angle_error["tool0"]) < 1e-10
    assert differs >= 1  # the shortest distance alone would have chosen another attempt


def test_a_pose_reach_on_a_bound_plan_is_the_relaxation_bound_anew(panda) -> None:
    """An attempt towards another pose turns the bound plan's goals: relax()'s rollout on a new plan, bit for bit."""
    body, schema, _ = panda
    every = len(POSE_RETRIES) - 1  # all the retries of a covert pose reach: those after the first
    prepared = schema.prepared(("panda_hand_tcp",), body.neutral(), (), FINE, 1.0, retries=every, mode="covert",
                               poses=True)
    first = pmp_poses.goals("panda_hand_tcp", _poses(body, "panda_hand_tcp", 1, seed=11)[0])
    assert prepared.bound(every, first) is not None and prepared.bound(every + 1, first) is None  # every attempt bound
    for k, pose in zip([0, 1, 2, 5], _poses(body, "panda_hand_tcp", 4, seed=12), strict=True):
        goals = pmp_poses.goals("panda_hand_tcp", pose)
        b = prepared.bound(k, goals)
        fast = prepared.relax_one(b, goals)
        slow = relax(schema.network_for(("panda_hand_tcp",)), goals, body.neutral(), duration=1.0, fields=b.fields,
                     settings=b.settings)
        assert "_parts" in fast.__dict__  # the trajectories are not built until read
        assert (fast.reached, fast.error, fast.angle_error) == (slow.reached, slow.error, slow.angle_error)
        for name in ("t", "q", "tau", "tau_intrinsic", "gate"):
            np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name))
        for name in ("x", "force", "target", "moment"):
            for e in getattr(slow, name):
                np.testing.assert_array_equal(getattr(fast, name)[e], getattr(slow, name)[e])


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), scale=st.sampled_from([1.0, 1.0 + 1e-7, 1.0 + 1e-5]),
       flip=st.booleans(), bad=st.sampled_from([None, np.nan, np.inf]))
def test_a_rotation_is_accepted_exactly_when_numpy_says_it_is_one(seed: int, scale: float, flip: bool, bad) -> None:
    """Orthonormal within float32 round-off, det +1 and finite, by numpy's own det and Gram matrix."""
    r = Rotation.random(random_state=seed).as_matrix() * scale
    if flip:
        r[:, 2] *= -1.0
    if bad is not None:
        r[1, 1] = bad
    finite = bool(np.all(np.isfinite(r)))
    ok = finite and np.max(np.abs(r.T @ r - np.eye(3))) <= ORTHONORMAL and np.linalg.det(r) > 0
    if ok:
        np.testing.assert_array_equal(as_rotation(r, what="rotation"), r)
    else:
        with pytest.raises(InvalidTargetError, match="not a rotation" if finite else "finite"):
            as_rotation(r, what="rotation")


@settings(max_examples=20, deadline=None)
@given(e=st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=12), factor=st.floats(0.0, 1.0))
def test_the_levenberg_damping_grows_with_the_squared_error(e: list[float], factor: float) -> None:
    """GN_DAMPING + levenberg |e|^2 (numpy's dot as the reference), and plain Gauss-Newton's without it."""
    err = np.array(e)
    expected = kernels.GN_DAMPING + (factor * float(np.dot(err, err)) if factor > 0 else 0.0)
    assert kernels.gauss_newton_damping(err, factor) == pytest.approx(expected, rel=1e-12, abs=0)
    assert kernels.gauss_newton_damping(err, 0.0) == kernels.GN_DAMPING
    with pytest.raises(InvalidParameterError, match="levenberg"):
        RelaxationSettings(levenberg=-factor - 1e-3)


def test_levenberg_damped_retries_reach_more_poses_than_plain_gauss_newton(ur5) -> None:
    """The first pose retry alone, with and without its error-damped Gauss-Newton steps, on the same 30 poses."""
    body, schema = ur5
    retry = POSE_RETRIES[0].settings(FINE)
    assert retry.levenberg > 0
    plain = replace(retry, levenberg=0.0)
    poses = _poses(body, "tool0", 30, seed=5)
    damped = sum(schema.reach({"tool0": p}, settings=retry, retries=0).reached for p in poses)
    undamped = sum(schema.reach({"tool0": p}, settings=plain, retries=0).reached for p in poses)
    assert damped >= undamped + 3, (damped, undamped)


def test_a_covert_pose_reach_starts_with_the_damped_isotropic_relaxation(ur5) -> None:
    """POSE_FIRST replaces the caller's covert relaxation when retries follow, and reaches more poses than it."""
    body, schema = ur5
    poses = _poses(body, "tool0", 30, seed=5)
    first = [schema.reach({"tool0": p}, settings=FINE, retries=1) for p in poses]
    caller = [schema.reach({"tool0": p}, settings=FINE, retries=0) for p in poses]  # the caller's relaxation alone
    assert all(r.changed == (POSE_FIRST.what,) for r in first if r.reached and r.attempts == 1)
    assert all(r.changed == () and r.attempts == 1 for r in caller)
    goals = pmp_poses.goals("tool0", poses[0])
    for mode, changed in (("covert", (POSE_FIRST.what,)), ("overt", ())):  # overt: the caller's movement first
        prepared = schema.prepared(("tool0",), body.neutral(), (), FINE, 1.0, retries=1, mode=mode, poses=True)
        assert prepared.bound(0, goals).changed == changed
    by_first = sum(r.reached and r.attempts == 1 for r in first)
    assert by_first >= sum(r.reached for r in caller) + 5, (by_first, sum(r.reached for r in caller))
    assert POSE_FIRST.settings(FINE).steps == FINE.steps  # on the caller's grid


def test_a_covert_pose_reach_does_not_run_the_first_pose_retry_again(ur5) -> None:
    """Covert: POSE_FIRST, then POSE_RETRIES[1:N + 1] for retries=N; overt: the caller's, then POSE_RETRIES[:N]."""
    body, schema = ur5
    goals = pmp_poses.goals("tool0", _poses(body, "tool0", 1, seed=2)[0])

    def changed(mode: str, retries: int) -> list[tuple[str, ...]]:
        prepared = schema.prepared(("tool0",), body.neutral(), (), FINE, 1.0, retries=retries, mode=mode, poses=True)
        out, k = [], 0
        while (b := prepared.bound(k, goals)) is not None:
            out.append(b.changed)
            k += 1
        return out

    pose_retries = [(r.what,) for r in POSE_RETRIES]
    assert changed("covert", 3) == [(POSE_FIRST.what,), *pose_retries[1:4]]
    assert changed("covert", 99) == [(POSE_FIRST.what,), *pose_retries[1:]]  # len(POSE_RETRIES) attempts in all
    assert changed("overt", 3) == [(), *pose_retries[:3]]
    assert changed("covert", 0) == [()]  # the caller's relaxation alone
    assert reach_attempts([], mode="covert", poses=True).retries == POSE_RETRIES[1:]
    assert reach_attempts([Orientation("tool0", rotation=np.eye(3))], mode="covert").first is POSE_FIRST
    assert reach_attempts([], mode="covert") == (None, RETRIES)  # points keep the caller's relaxation and RETRIES
    missed = schema.reach({"tool0": pin.SE3(np.eye(3), np.array([2.0, 0.0, 0.3]))}, settings=FINE)  # out of reach
    assert not missed.reached and missed.attempts == len(POSE_RETRIES)
    assert schema.reach_many([pin.SE3(np.eye(3), np.array([2.0, 0.0, 0.3]))], settings=FINE).attempts[0] == len(
        POSE_RETRIES)
