"""The engine's compiled loop runs the same relaxation as its Python loop, decision for decision."""

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.network import (
    JointRange,
    JointVelocity,
    Obstacle,
    Orientation,
    PointAttractor,
    Posture,
    RelaxationSettings,
    VirtualTrajectory,
)
from pmp_schema.network.engine import compiled
from pmp_schema.network.engine.bound import BoundNetwork, Pose
from pmp_schema.network.engine.relaxation import _integrate
from pmp_schema.network.engine.step import KernelSolver
from pmp_schema.network.kinematics import program_for
from pmp_schema.schema import COVERT, OVERT, PAPER, PAPER_RANGE, POSE_RETRIES, RETRIES

ROBOTS = {
    "icub": (lambda: pmp.robots.icub(), ["r_hand", "l_hand"]),
    "talos": (lambda: pmp.robots.example_robot("talos"), ["gripper_left_base_link", "gripper_right_base_link"]),
    "ur5": (lambda: pmp.robots.example_robot("ur5"), ["tool0"]),
}
#: The covert and overt grids, every retry's settings (the long way round of a pose's), and the paper's gate and
#: accuracy control.
LONG_WAY = next(r for r in POSE_RETRIES if r.long_way)  # the pose retry that turns the wrist the long way round
SETTINGS = [COVERT, OVERT, *(r.settings(COVERT) for r in (*RETRIES, LONG_WAY)), PAPER.__class__(
    steps=200, stiffness=PAPER.stiffness, gate_integral=True, max_gain=0.05, max_splits=200)]


@pytest.fixture(scope="module")
def schemas():
    out = {}
    for name, (make, effectors) in ROBOTS.items():
        body = make()
        out[name] = (body, pmp.BodySchema(body, effectors=effectors))
    return out


#: Wrist goals on every effector: none, the full rotation of a random pose, a random axis along a random direction.
WRISTS = (None, "rotation", "axis")


def _contributions(body, schema, seed: int, near_limits: bool, wrist: str | None = None) -> list:
    rng = np.random.default_rng(seed)
    q0 = body.random_configuration(rng)
    if near_limits:  # joints on their limits: the stops act in the first steps
        q0 = np.where(rng.random(len(q0)) < 0.4, body.lower, q0)
    q_goal = body.random_configuration(rng)
    target = schema.forward(q_goal)
    out = [PointAttractor(e, p) for e, p in target.items()]
    pin.framesForwardKinematics(body.model, body.data, q_goal)
    for e in target:
        if wrist == "rotation":
            out.append(Orientation(e, rotation=body.data.oMf[body.frame_id(e)].rotation.copy(), tolerance=None))
        elif wrist == "axis":
            out.append(Orientation(e, axis=rng.normal(size=3), direction=rng.normal(size=3), length=0.3))
    return [*out, JointRange(), Posture(q0, stiffness=0.5)]


def _plan(body, schema, seed: int, near_limits: bool, wrist: str | None = None):
    contributions = _contributions(body, schema, seed, near_limits, wrist)
    q0 = contributions[-1].q_ref
    return BoundNetwork(schema.network, contributions, q0), q0


class _CompiledPosePlan(BoundNetwork):
    """The Python loop's plan with the compiled loop's kinematics (the compiled program's, not Pinocchio's)."""

    def pose(self, q: np.ndarray) -> Pose:
        program = program_for(self.model)
        ws = program.evaluate(q, program.workspace([t.frame for t in self.tasks]))
        rows = [t.weight * ws.jacobian[k, 3:] if t.angular else ws.jacobian[k, :3] for k, t in enumerate(self.tasks)]
        rotations = None if self.target is not None else tuple(ws.frame_rotation.copy())
        return Pose(ws.frame_translation.reshape(-1).copy(), np.vstack(rows), rotations)


@pytest.mark.parametrize("robot", list(ROBOTS))
@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), near_limits=st.booleans(), which=st.integers(0, len(SETTINGS) - 1),
       wrist=st.sampled_from(WRISTS))
def test_compiled_loop_equals_the_python_loop(schemas, robot: str, seed: int, near_limits: bool, which: int,
                                              wrist: str | None) -> None:
    """Given the same kinematics, both loops take the same steps: every sample is bit-equal, wrist goals included.

    (The compiled kinematics equal Pinocchio's to 1e-12, ``test_network_kinematics.py``; with
    Pinocchio's the Python loop drifts from the compiled one as the flow amplifies round-off: by
    about ten times per ten steps once joints stop at their limits, and on ur5, whose joints turn
    2 pi, to another branch of the movement.)
    """
    body, schema = schemas[robot]
    st_ = SETTINGS[which]
    plan, q0 = _plan(body, schema, seed, near_limits, wrist)
    cp = compiled.loop_arrays(plan, st_.position_tolerance, st_.angle_tolerance)
    assert cp is not None
    fast = compiled.integrate(plan, cp, q0.copy(), 1.0, st_)
    goals_fields = _contributions(body, schema, seed, near_limits, wrist)
    python_plan = _CompiledPosePlan(schema.network, goals_fields, q0)
    slow = _integrate(python_plan, KernelSolver(), q0.copy(), 1.0, st_).arrays(python_plan)
    if wrist is not None:  # the rollouts' verdicts read the last rotations of either loop
        np.testing.assert_array_equal(np.array(fast.last.rotations), np.array(slow.last.rotations))
    np.testing.assert_array_equal(fast.t, slow.t)
    np.testing.assert_array_equal(fast.q, slow.q)
    np.testing.assert_array_equal(fast.x, slow.x)
    np.testing.assert_array_equal(fast.jac, slow.jac)
    np.testing.assert_array_equal(fast.err[1:-1], slow.err[1:-1])


def test_with_pinocchio_the_python_loop_stays_close_on_the_covert_grid(schemas) -> None:
    """The Python loop with Pinocchio's kinematics, as plans with Python parts run: within 1e-8 rad on covert grids."""
    for robot in ROBOTS:
        body, schema = schemas[robot]
        for seed in range(5):
            plan, q0 = _plan(body, schema, seed, near_limits=False)
            fast = compiled.integrate(plan, compiled.loop_arrays(plan, 1e-3), q0.copy(), 1.0, COVERT)
            slow = _integrate(plan, KernelSolver(), q0.copy(), 1.0, COVERT).arrays(plan)
            np.testing.assert_array_equal(fast.t, slow.t)
            np.testing.assert_allclose(fast.q, slow.q, rtol=0, atol=1e-8)


def test_the_comparison_halves_steps_and_stops_joints(schemas) -> None:
    """The cases above do exercise the step control and the stops (else they would compare little)."""
    body, schema = schemas["icub"]
    halved = stopped = 0
    for seed in range(20):
        plan, q0 = _plan(body, schema, seed, near_limits=True)
        s = compiled.integrate(plan, compiled.loop_arrays(plan, 1e-3), q0.copy(), 1.0, COVERT)
        halved += len(s.t) > COVERT.steps + 1
        stopped += bool(np.any(np.isclose(s.q[1:], body.lower) & ~np.isclose(s.q[:1], body.lower)))
    assert halved >= 3 and stopped >= 1


def test_plans_with_python_parts_run_the_python_loop(schemas) -> None:
    """Torque fields, contacts and attractors moved by functions are not compiled.

    Fixed wrist goals, speed bounds and attractors moving along points are.
    """
    body, schema = schemas["ur5"]
    q0 = body.neutral()
    x = schema.forward(q0)["tool0"]
    goal = PointAttractor("tool0", x + 0.1)
    assert compiled.loop_arrays(BoundNetwork(schema.network, [goal, JointRange()], q0), 1e-3) is not None
    for part in (Orientation("tool0", np.eye(3)), Orientation("tool0", axis=[0, 0, 1], direction=[0, 0, -1]),
                 JointVelocity(1.0)):
        assert compiled.loop_arrays(BoundNetwork(schema.network, [goal, part, JointRange()], q0), 1e-3) is not None
    assert compiled.loop_arrays(BoundNetwork(schema.network, [goal, Obstacle.sphere(x + 0.05, 0.02)], q0),
                                1e-3) is not None

    class Own(pmp.network.TorqueField):  # a user's own field: Python only
        def torque(self, ctx):
            return np.zeros(len(ctx.q))

    for field in (Own(), PAPER_RANGE):
        assert compiled.loop_arrays(BoundNetwork(schema.network, [goal, field], q0), 1e-3) is None, field
    along = VirtualTrajectory("tool0", np.array([x, x + 0.1]), 1.0)
    assert compiled.loop_arrays(BoundNetwork(schema.network, [along], q0), 1e-3) is not None
    moving = VirtualTrajectory("tool0", lambda t: x + 0.1 * t, 1.0)
    assert compiled.loop_arrays(BoundNetwork(schema.network, [moving], q0), 1e-3) is None


def test_a_reach_through_the_compiled_loop_equals_the_python_loop(schemas, monkeypatch) -> None:
    """Whole reaches, retries included, give the same verdicts either way."""
    body, schema = schemas["icub"]
    rng = np.random.default_rng(5)
    targets = [schema.forward(body.random_configuration(rng)) for _ in range(30)]
    targets += [{e: p + 0.3 for e, p in t.items()} for t in targets[:5]]  # some out of reach: retries run
    fast = [schema.reach(t) for t in targets]
    monkeypatch.setattr(compiled, "loop_arrays", lambda *args: None)
    slow = [schema.reach(t) for t in targets]
    assert [r.reached for r in fast] == [r.reached for r in slow]
    assert [r.attempts for r in fast] == [r.attempts for r in slow]
    assert sum(r.attempts > 1 for r in fast) >= 5
    for a, b in zip(fast, slow, strict=True):
        if a.reached:  # (a missed target's overt retry grid is sensitive to round-off)
            np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-8)


def test_a_pose_reach_through_the_compiled_loop_equals_the_python_loop(schemas, monkeypatch) -> None:
    """Whole pose reaches (SE3 goals, retries included) give the same verdicts and angle errors either way."""
    body, schema = schemas["ur5"]
    rng = np.random.default_rng(11)
    fid = body.frame_id("tool0")
    goals = []
    for _ in range(12):
        pin.framesForwardKinematics(body.model, body.data, body.random_configuration(rng))
        goals.append({"tool0": body.data.oMf[fid].copy()})
    one = pmp.BodySchema(body, effectors=["tool0"])
    fast = [one.reach(g) for g in goals]
    monkeypatch.setattr(compiled, "loop_arrays", lambda *args: None)
    slow = [one.reach(g) for g in goals]
    assert [r.reached for r in fast] == [r.reached for r in slow]
    assert [r.attempts for r in fast] == [r.attempts for r in slow]
    assert sum(r.reached for r in fast) >= 9
    for a, b in zip(fast, slow, strict=True):
        if a.reached:
            np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-8)
            assert abs(a.angle_error["tool0"] - b.angle_error["tool0"]) < 1e-8


@pytest.mark.parametrize("robot", ["icub", "ur5"])
def test_the_long_way_round_is_the_same_in_both_loops(schemas, robot: str) -> None:
    """The pose retry's long way round: bit-equal samples, and a first step that turns the other way than the short."""
    body, schema = schemas[robot]
    long_way = LONG_WAY.settings(COVERT)
    short = replace(long_way, long_way=False)
    turned = 0
    for seed in range(4):
        plan, q0 = _plan(body, schema, seed, near_limits=False, wrist="rotation")
        fast = compiled.integrate(plan, compiled.loop_arrays(plan, 1e-3, 1e-2), q0.copy(), 1.0, long_way)
        python_plan = _CompiledPosePlan(schema.network, _contributions(body, schema, seed, False, "rotation"), q0)
        slow = _integrate(python_plan, KernelSolver(), q0.copy(), 1.0, long_way).arrays(python_plan)
        np.testing.assert_array_equal(fast.t, slow.t)
        np.testing.assert_array_equal(fast.q, slow.q)
        np.testing.assert_array_equal(fast.err[1:-1], slow.err[1:-1])
        plain = compiled.integrate(plan, compiled.loop_arrays(plan, 1e-3, 1e-2), q0.copy(), 1.0, short)
        rows = slice(3 * len(schema.effectors), None)  # the wrist rows: opposite first pulls where the long way acts
        turned += bool(np.any(np.sum(fast.err[1, rows].reshape(-1, 3) * plain.err[1, rows].reshape(-1, 3), axis=1)
                              < 0))
    assert turned >= 2


def _along(start: dict, end: dict, q0: np.ndarray, wrist: str | None) -> list:
    """Moving attractors along 7 points from start to end, a palm-down axis goal if asked, the default fields."""
    out = [VirtualTrajectory(e, np.linspace(start[e], end[e], 7), 1.0) for e in start]
    if wrist:
        out += [Orientation(e, axis=[0, 0, 1], direction=[0, 0, -1], length=0.3) for e in start]
    return [*out, JointRange(), Posture(q0, stiffness=0.5)]


@pytest.mark.parametrize("robot", list(ROBOTS))
@pytest.mark.parametrize("wrist", [None, "axis"])
def test_moving_attractors_along_points_are_the_same_in_both_loops(schemas, robot: str, wrist: str | None) -> None:
    """A followed path (the follow grid, a constant tracking gate), with or without a wrist goal: bit-equal."""
    body, schema = schemas[robot]
    follow = RelaxationSettings(steps=50, tracking_rate=500.0)
    for seed in range(2):
        rng = np.random.default_rng(seed)
        q0 = body.random_configuration(rng)
        start, end = schema.forward(q0), schema.forward(body.random_configuration(rng))

        plan = BoundNetwork(schema.network, _along(start, end, q0, wrist), q0)
        fast = compiled.integrate(plan, compiled.loop_arrays(plan, 1e-3, 1e-2), q0.copy(), 1.0, follow)
        python_plan = _CompiledPosePlan(schema.network, _along(start, end, q0, wrist), q0)
        slow = _integrate(python_plan, KernelSolver(), q0.copy(), 1.0, follow).arrays(python_plan)
        np.testing.assert_array_equal(fast.t, slow.t)
        np.testing.assert_array_equal(fast.q, slow.q)
        np.testing.assert_array_equal(fast.err[1:-1], slow.err[1:-1])
        assert len(fast.t) >= 51 and np.max(np.abs(np.diff(fast.q, axis=0))) > 0


def test_follow_through_the_compiled_loop_equals_the_python_loop(schemas, monkeypatch) -> None:
    """Whole follows along points: the same rollouts within round-off of the two kinematics."""
    body, schema = schemas["icub"]
    rng = np.random.default_rng(3)
    q0 = body.neutral()
    x = schema.forward(q0)
    paths = {e: np.array([p, p + rng.normal(scale=0.05, size=3), p + rng.normal(scale=0.08, size=3)])
             for e, p in x.items()}
    fast = schema.follow(paths, q0=q0, duration=1.0)
    monkeypatch.setattr(compiled, "loop_arrays", lambda *args: None)
    slow = schema.follow(paths, q0=q0, duration=1.0)
    np.testing.assert_array_equal(fast.t, slow.t)
    np.testing.assert_allclose(fast.q, slow.q, rtol=0, atol=1e-8)
    for e in x:
        np.testing.assert_array_equal(fast.target[e], slow.target[e])
        assert abs(fast.error[e] - slow.error[e]) < 1e-8


@pytest.mark.parametrize("robot", list(ROBOTS))
def test_speed_bounds_are_the_same_in_both_loops(schemas, robot: str) -> None:
    """Joint speed bounds slow the steps that would be too fast, in both loops bit for bit (reaches and follows)."""
    body, schema = schemas[robot]
    slowed = 0
    for seed, st_ in ((0, COVERT), (1, OVERT), (2, RelaxationSettings(steps=50, tracking_rate=500.0))):
        rng = np.random.default_rng(seed)
        q0 = body.random_configuration(rng)
        start, end = schema.forward(q0), schema.forward(body.random_configuration(rng))
        bound = JointVelocity(0.8)

        def parts(bound=bound, start=start, end=end, q0=q0, st_=st_):
            goals = (_along(start, end, q0, None)[:-2] if st_.tracking_rate else
                     [PointAttractor(e, p) for e, p in end.items()])
            return [*goals, bound, JointRange(), Posture(q0, stiffness=0.5)]

        plan = BoundNetwork(schema.network, parts(), q0)
        fast = compiled.integrate(plan, compiled.loop_arrays(plan, 1e-3, 1e-2), q0.copy(), 1.0, st_)
        python_plan = _CompiledPosePlan(schema.network, parts(), q0)
        slow = _integrate(python_plan, KernelSolver(), q0.copy(), 1.0, st_).arrays(python_plan)
        np.testing.assert_array_equal(fast.t, slow.t)
        np.testing.assert_array_equal(fast.q, slow.q)
        speeds = np.abs(np.diff(fast.q, axis=0)) / np.diff(fast.t)[:, None]
        assert np.all(speeds <= 0.8 * (1 + 1e-9))
        slowed += bool(np.any(speeds > 0.8 * (1 - 1e-6)))
    assert slowed >= 2


def _volume_fields(x: np.ndarray) -> dict:
    """The volume fields: self-collision, a table under every link, a sphere and a capsule by the effector."""
    return {"self": [pmp.fields.SelfCollision()],
            "table": [Obstacle.box((0.4, 0.0, x[2] - 0.12), (0.3, 0.4, 0.05), links="all", effectors=())],
            "sphere": [Obstacle.sphere(x + np.array([0.06, 0.0, 0.0]), 0.03)],
            "capsule": [Obstacle.capsule(x + np.array([0.05, -0.1, 0.0]), x + np.array([0.05, 0.1, 0.0]), 0.02),
                        pmp.fields.SelfCollision()]}


@pytest.mark.parametrize("which", ["self", "table", "sphere", "capsule"])
def test_volume_fields_run_compiled_as_the_python_loop_runs_them(which: str, monkeypatch) -> None:
    """Reaches with the volume fields: the compiled loop's samples equal the Python loop's, verdicts included."""
    body = pmp.robots.example_robot("panda")
    schema = pmp.BodySchema(body, effectors=["panda_hand_tcp"])
    rng = np.random.default_rng(3)
    q0 = body.neutral()
    x = schema.forward(q0)["panda_hand_tcp"]
    fields = _volume_fields(x)[which]
    targets = [schema.forward(body.random_configuration(rng, collision_free=True)) for _ in range(6)]
    targets += [{"panda_hand_tcp": x + rng.normal(scale=0.12, size=3)} for _ in range(3)]
    plan = BoundNetwork(schema.network, [PointAttractor("panda_hand_tcp", targets[0]["panda_hand_tcp"]), *fields], q0)
    assert compiled.loop_arrays(plan, 1e-3) is not None
    fast = [schema.reach(t, q0=q0, fields=fields) for t in targets]
    monkeypatch.setattr(compiled, "loop_arrays", lambda *args: None)
    slow = [schema.reach(t, q0=q0, fields=fields) for t in targets]
    plain = [schema.reach(t, q0=q0) for t in targets]
    acted = 0
    for a, b, p in zip(fast, slow, plain, strict=True):
        assert a.reached == b.reached and a.collision_free == b.collision_free
        np.testing.assert_array_equal(a.t, b.t)
        np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-7)
        np.testing.assert_allclose(a.tau, b.tau, rtol=0, atol=1e-5)
        acted += a.q.shape != p.q.shape or float(np.max(np.abs(a.q - p.q))) > 1e-6
    assert acted  # the fields did act (else the comparison would be of plain reaches)
