"""The relaxation engine: compiled plan against the graph-walking reference, step control, gate, retries."""

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.errors import InvalidParameterError, InvalidTargetError
from pmp_schema.network import (
    JointRange,
    Obstacle,
    PointAttractor,
    Posture,
    RelaxationSettings,
    TimeBaseGenerator,
    relax,
)
from pmp_schema.network.engine.bound import MAX_PULL, BoundNetwork, pull_point
from pmp_schema.network.engine.reference import GraphSolver
from pmp_schema.network.engine.relaxation import _integrate as integrate
from pmp_schema.network.engine.sampling import build_rollout
from pmp_schema.network.engine.step import KernelSolver
from pmp_schema.schema import COVERT, OVERT, RETRIES

ROBOTS = {
    "icub": (lambda: pmp.robots.icub(), ["r_hand", "l_hand"]),
    "talos": (lambda: pmp.robots.example_robot("talos"), ["gripper_left_base_link", "gripper_right_base_link"]),
    "panda": (lambda: pmp.robots.example_robot("panda"), ["panda_hand_tcp"]),
}


@pytest.fixture(scope="module")
def schemas():
    out = {}
    for name, (make, effectors) in ROBOTS.items():
        body = make()
        out[name] = (body, pmp.BodySchema(body, effectors=effectors))
    return out


def _hard_case(body, schema, rng):
    """A start next to the joint limits, a far target, and a sphere on the straight path."""
    q0 = body.random_configuration(rng)
    q0 = np.where(rng.random(len(q0)) < 0.5, body.lower + 0.02 * (body.upper - body.lower), q0)
    start = schema.forward(q0)
    target = schema.forward(body.random_configuration(rng))
    e = schema.effectors[0]
    centre = 0.5 * (start[e] + target[e])
    return q0, target, Obstacle.sphere(centre, 0.05, stiffness=0.0)  # contacts only: the hand slides on it


#: rad: the two engines' steps from the same state differ by round-off amplified by the contact rows
#: (seeds 835308 and 4706 on iCub: 1.13e-9 and 2.40e-9 rad in one covert step).
STEP_TOLERANCE = 3e-9


def _rounding_floor(jac: np.ndarray, force_g: np.ndarray) -> float:
    """How finely float64 resolves the step dq = A J^T (G F) of the rows ``jac`` (rad; A <= 1).

    Each joint's motion is a sum of terms J_ij (G F)_i as large as sum_i |J_ij| |G F_i|: rounded to
    eps times that, whatever the summation order, however small their sum.
    """
    return float(np.finfo(float).eps * np.max(np.abs(force_g)) * np.max(np.sum(np.abs(jac), axis=0)))


class _Shadow:
    """Takes every step with both solvers from the same state and records how far they differ.

    ``worst_step`` is the largest difference (rad) over the bound :data:`STEP_TOLERANCE` plus the
    step's :func:`_rounding_floor` with the reference's multipliers. A step whose two contact rows
    hold against the task rows on the last free joints (15 of talos's 16 stopped, seed 100085; 5 of
    panda's 7, seed 44417) has multipliers G F of 9e10 and 6e11, whose terms cancel to a step of
    about 1 rad: there the engines differ by 2.6e-7 and 3.4e-6 rad, and a 60-digit solve of the
    same step puts both within 3.1e-6 rad of the exact one, under its floor of 4.5e-5 and 1.4e-4 rad
    (the other steps' floors stay under 6e-9 rad, so the bound stays 3e-9 rad to a factor 3).
    """

    reads_data = True

    def __init__(self, network) -> None:
        self.compiled, self.reference = KernelSolver(), GraphSolver(network)
        self.steps, self.worst_step, self.worst_force = 0, 0.0, 0.0

    def step(self, plan, pose, q, err, h, tau, scale, damping, hard, *, passes, stops):
        args = (plan, pose, q, err, h, tau, scale, damping, hard)
        new = self.compiled.step(*args, passes=passes, stops=stops)
        new_r = self.reference.step(*args, passes=passes, stops=stops)
        self.steps += 1
        rows = pose.jac if hard is None else np.vstack([pose.jac, hard[0]])  # those kept are among them
        bound = STEP_TOLERANCE + _rounding_floor(rows, self.reference.force_g)
        self.worst_step = max(self.worst_step, float(np.max(np.abs(new - new_r))) / bound)
        return new

    def _force(self, f, ref) -> None:
        scale = max(1.0, float(np.max(np.abs(ref))))
        self.worst_force = max(self.worst_force, float(np.max(np.abs(f - ref))) / scale)

    def torques(self, *args):
        out, ref = self.compiled.torques(*args), self.reference.torques(*args)
        self._force(out, ref)
        return out


@pytest.mark.parametrize("robot", list(ROBOTS))
@settings(max_examples=4, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
@example(seed=44417)  # panda: a step of 5 stopped joints and 2 contact rows, multipliers of 6e11 N
@example(seed=100085)  # talos: 15 of 16 joints stopped, 2 contact rows, multipliers of 9e10 N
def test_every_step_of_the_engine_equals_the_graph_walk(schemas, robot: str, seed: int) -> None:
    """From the same state, the compiled step and the plain-Python graph walk agree to 3e-9 rad.

    Plus the step's rounding floor (:class:`_Shadow`): a contact row outweighs the task rows by 1e6
    and multiplies the round-off of the two summation orders as much.
    """
    body, schema = schemas[robot]
    q0, target, sphere = _hard_case(body, schema, np.random.default_rng(seed))
    net = schema.network
    goals = [PointAttractor(e, p) for e, p in target.items()]
    repelling = Obstacle.sphere(sphere.centre + 0.06, 0.02)  # a repulsive field near the path too
    fields = [sphere, repelling, JointRange(), Posture(q0, stiffness=0.5)]
    for st_ in (COVERT, OVERT):
        shadow = _Shadow(net)
        plan = BoundNetwork(net, [*goals, *fields], q0)
        build_rollout(plan, shadow, integrate(plan, shadow, q0.copy(), 1.0, st_).arrays(plan), st_, lazy=False)
        assert shadow.steps >= st_.steps
        assert shadow.worst_step < 1.0 and shadow.worst_force < 1e-9  # of the bound; N or N m relative to the largest


@pytest.mark.parametrize("robot", ["icub", "panda"])
@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
@example(seed=476)  # iCub: the joints apart by 3.2e-5 rad along the arms' null space at T
def test_engine_equals_the_graph_walk_at_every_sample(schemas, robot: str, seed: int) -> None:
    """Whole covert rollouts from random starts: the two engines agree at every sample.

    (Talos's two 7-joint arms on a 2-joint torso give Gauss-Newton steps conditioned badly enough that
    whole rollouts drift apart by up to 1e-7 rad; its steps are compared from the same state above.)

    With joints on their limits, to 1e-8: without a field the default engine runs the whole loop in
    compiled code with the compiled kinematics, equal to Pinocchio's to 1e-12, and a Gauss-Newton
    step (damping 1e-6 m^2) amplifies that by up to 1e3. With an obstacle's contacts, to 1e-6: a contact row
    outweighs the task rows by 1e6 (CONTACT_DAMPING), which multiplies the round-off of the two
    summation orders as much. Over the 100 steps of an overt movement that slides along a sphere the
    path itself is that sensitive; there the step is compared from the same state at every sample
    (above), to 1e-9. And a contact row is an inequality (dropped when its multiplier would pull the
    point into the obstacle): a decision at a threshold that round-off can take one step apart in the
    two engines, measured up to 1.02e-5 rad on 2 of 153 values of one iCub rollout, which meet again
    at the next samples; hence 3e-5 with an obstacle. In the joints, 1e-4: the Gauss-Newton step at
    T amplifies that round-off along the arms' null space (seed 476: 3.2e-5 rad in one joint at the
    last two samples, the hands equal to 1e-12).
    """
    body, schema = schemas[robot]
    rng = np.random.default_rng(seed)
    q0 = body.random_configuration(rng)
    target = schema.forward(body.random_configuration(rng))
    e = schema.effectors[0]
    sphere = Obstacle.sphere(0.5 * (schema.forward(q0)[e] + target[e]), 0.03)
    for fields, tol, joint_tol in (((), 1e-8, 1e-8), ((sphere,), 3e-5, 1e-4)):
        # the covert grid alone: a retry's 100-step overt grid is the sensitive path described above
        fast = schema.reach(target, q0=q0, fields=fields, retries=0)
        slow = schema.reach(target, q0=q0, fields=fields, retries=0, engine="reference")
        np.testing.assert_allclose(fast.t, slow.t, atol=1e-12)
        np.testing.assert_allclose(fast.q, slow.q, rtol=0, atol=joint_tol)
        np.testing.assert_allclose(fast.tau, slow.tau, rtol=1e-7, atol=1e3 * tol)
        for eff in schema.effectors:
            np.testing.assert_allclose(fast.x[eff], slow.x[eff], rtol=0, atol=tol)
            np.testing.assert_allclose(fast.force[eff], slow.force[eff], rtol=1e-7, atol=1e3 * tol)
        assert fast.reached == slow.reached and fast.attempts == slow.attempts


def test_the_comparison_covers_joint_stops_and_contacts(schemas, monkeypatch) -> None:
    """The hard cases above do press joints on their limits and put contact rows into the steps."""
    body, schema = schemas["icub"]
    contacts = []
    original = BoundNetwork.hard_rows

    def counted(self, q, dq):
        rows = original(self, q, dq)
        contacts.append(rows is not None)
        return rows

    monkeypatch.setattr(BoundNetwork, "hard_rows", counted)
    rng = np.random.default_rng(0)
    at_limit = with_contact = 0
    for _ in range(12):
        q0, target, sphere = _hard_case(body, schema, rng)
        contacts.clear()
        r = schema.reach(target, q0=q0, fields=[sphere], engine="reference")  # the Python loop: its rows counted
        moved = np.abs(r.q - r.q[0]).max(axis=0) > 1e-6
        at_limit += bool(np.any(moved & np.any((r.q <= body.lower + 1e-9) | (r.q >= body.upper - 1e-9), axis=0)))
        with_contact += any(contacts)
        clearance = min(sphere.clearance(p)[0] for e in schema.effectors for p in r.x[e][1:])
        start = min(sphere.clearance(p)[0] for p in r.x[schema.effectors[0]][:1])
        assert clearance > min(start, 0.0) - 1e-6  # no sample ends deeper inside than the start was
    assert at_limit >= 3 and with_contact >= 3


def test_follow_through_the_graph_walk_too(schemas) -> None:
    body, schema = schemas["panda"]
    start = schema.forward(body.neutral())["panda_hand_tcp"]
    path = np.array([start, start + [0.05, -0.05, 0.0], start + [0.1, 0.0, -0.05]])
    st_ = RelaxationSettings(steps=30, tracking_rate=100.0)
    fast = schema.follow({"panda_hand_tcp": path}, duration=0.5, settings=st_)
    slow = schema.follow({"panda_hand_tcp": path}, duration=0.5, settings=st_, engine="reference")
    np.testing.assert_allclose(fast.q, slow.q, atol=1e-9)
    np.testing.assert_allclose(fast.target["panda_hand_tcp"], slow.target["panda_hand_tcp"])


def test_work_units_hold_the_final_values(schemas) -> None:
    body, schema = schemas["icub"]
    r = schema.reach({"r_hand": [-0.3, 0.12, -0.02], "l_hand": [-0.28, -0.16, 0.05]})
    net = schema.network
    for e, unit in net.effector_units.items():
        np.testing.assert_array_equal(unit.displacement, r.x[e][-1])
        np.testing.assert_array_equal(unit.force, r.force[e][-1])
    for unit in net.joint_units.values():
        np.testing.assert_array_equal(unit.displacement, r.q_final[unit.indices])
        np.testing.assert_array_equal(unit.force, r.tau[-1, unit.indices])


def test_gate_is_recorded_and_the_tracking_rate_honoured(schemas) -> None:
    body, schema = schemas["icub"]
    target = {"r_hand": [-0.3, 0.12, -0.02], "l_hand": [-0.28, -0.16, 0.05]}
    tbg = schema.reach(target, settings=RelaxationSettings(steps=10))
    np.testing.assert_allclose(tbg.gate[:-1], TimeBaseGenerator(1.0).gamma(tbg.t[:-1]))
    assert tbg.gate[-1] == np.inf
    slow = schema.reach(target, settings=RelaxationSettings(steps=10, tracking_rate=2.0, terminal_iterations=0),
                        retries=0)
    np.testing.assert_allclose(slow.gate, 2.0)
    # a constant gate of 2/s over 1 s leaves about 1/(1 + 0.2)^10 = 16 % of the way: far from the target
    assert slow.residual > 0.01 and tbg.residual < 1e-3


def test_retries_keep_the_callers_settings_and_say_what_they_changed(schemas) -> None:
    caller = RelaxationSettings(steps=3, alpha=1.5, position_tolerance=2e-3, nonlinearity=0.3, limit_passes=2)
    for retry in RETRIES:
        changed = retry.settings(caller)
        assert (changed.alpha, changed.tolerance, changed.limit_passes, changed.ratio) == (1.5, 2e-3, 2, 0.0)
        assert changed.steps >= retry.steps
        # step control kept, or off where the retry says it is a fixed grid
        assert changed.nonlinearity == (0.3 if retry.step_control else 0.0)
        assert ("fixed" in retry.what) != retry.step_control
    body, schema = schemas["icub"]
    rng = np.random.default_rng(5)
    retried = 0
    for _ in range(40):
        target = schema.forward(body.random_configuration(rng))
        r = schema.reach(target, settings=caller)
        np.testing.assert_allclose(r.gate[:-1], TimeBaseGenerator(1.0, 1.5).gamma(r.t[:-1]))
        if r.attempts > 1 and r.changed:
            retried += 1
            assert r.changed[0] in {x.what for x in RETRIES}
    assert retried > 0  # alpha = 1.5 leaves a third of the way: every reach needs its retries


def test_step_control_adds_samples_only_where_the_flow_is_curved(schemas) -> None:
    body, _ = schemas["icub"]
    schema = pmp.BodySchema(body, effectors=["r_hand"])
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


def test_step_control_acts_on_moving_attractors_too(schemas) -> None:
    body, _ = schemas["icub"]
    schema = pmp.BodySchema(body, effectors=["r_hand"])
    start = schema.forward(body.neutral())["r_hand"]

    def circle(t: float) -> np.ndarray:
        return start + 0.08 * np.array([np.cos(4 * t) - 1, np.sin(4 * t), 0.0])

    plain = schema.follow({"r_hand": circle}, duration=1.0, settings=RelaxationSettings(steps=10, tracking_rate=50))
    ctrl = schema.follow({"r_hand": circle}, duration=1.0,
                         settings=RelaxationSettings(steps=10, tracking_rate=50, nonlinearity=0.05))
    assert len(ctrl.t) > len(plain.t) == 11


def test_goals_must_pull_every_effector_once(schemas) -> None:
    body, schema = schemas["icub"]
    net = schema.network_for(["r_hand", "l_hand"])
    with pytest.raises(InvalidTargetError, match="l_hand"):
        relax(net, [PointAttractor("r_hand", [-0.3, 0.1, 0.0])], body.neutral())
    with pytest.raises(InvalidParameterError, match="engine"):
        schema.reach({"r_hand": [-0.3, 0.1, 0.0], "l_hand": [-0.3, -0.1, 0.0]}, engine="fast")


def test_deep_step_control_never_takes_an_empty_interval(schemas) -> None:
    body, schema = schemas["icub"]
    net = schema.network_for(["r_hand", "l_hand"])
    st_ = RelaxationSettings(steps=10, nonlinearity=0.05, max_splits=200)
    rng = np.random.default_rng(7)
    for _ in range(10):
        target = schema.forward(body.random_configuration(rng))
        r = relax(net, [PointAttractor(e, p) for e, p in target.items()], body.neutral(),
                  fields=[Posture(None, stiffness=0.2)], settings=st_)
        assert np.all(np.diff(r.t) >= 0.5e-4) and np.all(np.isfinite(r.q)) and r.t[-1] == pytest.approx(1.0)


@settings(max_examples=200, deadline=None)
@given(point=st.tuples(*[st.floats(-1.7e308, 1.7e308, allow_nan=False)] * 3).filter(
    lambda p: math.isfinite(math.hypot(*p))))
def test_a_far_attractor_pulls_from_max_pull_away_in_its_direction(point) -> None:
    p = np.array(point)
    pulled = pull_point(p)
    norm = math.hypot(*p)
    if norm <= MAX_PULL:
        assert pulled is p
        return
    assert np.linalg.norm(pulled) == pytest.approx(MAX_PULL, rel=1e-12)
    np.testing.assert_allclose(pulled / MAX_PULL, p / norm, atol=1e-12)  # same direction


def test_a_far_target_moves_the_body_as_its_pull_point_does(schemas) -> None:
    body, schema = schemas["icub"]
    direction = np.array([-0.6, 0.0, 0.8])
    near = {"r_hand": [-0.3, 0.12, -0.02], "l_hand": [-0.28, -0.16, 0.05]}
    ref = schema.reach({**near, "r_hand": MAX_PULL * direction}, retries=0)
    for far in (1e4, 1e150, 1e300):
        r = schema.reach({**near, "r_hand": far * direction}, retries=0)
        np.testing.assert_array_equal(r.q, ref.q)
        true = math.hypot(*(far * direction - r.x["r_hand"][-1]))
        assert r.error["r_hand"] == pytest.approx(true, rel=1e-12)  # the residual is the true distance
        np.testing.assert_array_equal(r.target["r_hand"][-1], far * direction)


def test_the_retry_count_bound_is_the_number_of_retries() -> None:
    from pmp_schema.arguments import MAX_RETRIES
    from pmp_schema.modes import POSE_RETRIES

    assert MAX_RETRIES == max(len(RETRIES), len(POSE_RETRIES))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), gain=st.floats(0.05, 20.0))
def test_a_joint_that_stops_leaves_the_effector_step_unchanged(seed: int, gain: float) -> None:
    """A joint stopped at its limit in mid-step: the others take over, the task moves as without the stop.

    The stopped joint's pulled motion is part of the interval's step (else the effector overshoots
    by (1 - 1/c1) J d, a jump in its speed profile).
    """
    from pmp_schema.network.engine import kernels
    from pmp_schema.network.links import Stiffness

    rng = np.random.default_rng(seed)
    n = 7
    jac, q = rng.normal(size=(3, n)), np.zeros(n)
    err = rng.normal(size=3) * 0.1
    c1, c2 = kernels.coefficients(gain, 1.0, Stiffness().mu, True)
    joints = np.array([np.ones(n), np.zeros(n), np.zeros(n), np.full(n, -10.0), np.full(n, 10.0)])
    free = kernels.robust_step(jac, joints, c1, c2, 3, err, 0.0, np.zeros(n), q, 4, True) - q
    stop = int(np.argmax(np.abs(free)))
    bound = 0.5 * free[stop]  # the joint reaches its limit half way through its free step
    joints[3 if bound < 0 else 4, stop] = bound
    limited = kernels.robust_step(jac, joints, c1, c2, 3, err, 0.0, np.zeros(n), q, 4, True) - q
    assert limited[stop] == pytest.approx(bound, abs=1e-15)
    # (the damping mu = 1e-6 m^2 weighs a little differently on fewer joints: 1e-5 of the step;
    # without the stopped joint's share counted, the miss is (1 - 1/c1) J d, 5 to 95 % of J d here)
    np.testing.assert_allclose(jac @ limited, jac @ free, rtol=0, atol=1e-5 * np.abs(jac @ free).max())


def test_after_retries_the_network_holds_the_rollout_returned(schemas) -> None:
    """The work units' nodes hold the closest relaxation's final values, not the last one run."""
    _, schema = schemas["panda"]
    r = schema.reach({"panda_hand_tcp": np.array([2.0, 0.0, 0.5])})  # out of reach: every retry for far misses runs
    assert not r.reached and r.attempts == 1 + sum(retry.within is None for retry in RETRIES) > 1
    unit = schema.network.effector_units["panda_hand_tcp"]
    np.testing.assert_array_equal(unit.displacement, r.x["panda_hand_tcp"][-1])
    np.testing.assert_array_equal(unit.force, r.force["panda_hand_tcp"][-1])


@pytest.mark.parametrize("mode", ["covert", "paper"])
def test_the_force_nodes_are_the_stiffness_times_the_error(schemas, mode: str) -> None:
    """F = K (x_T - x) at the first and last samples, K written here from its definition with Pinocchio's J.

    Normalised (covert): K = k (J A J^T + mu I)^-1; isotropic (paper): K = k I.
    """
    import pinocchio as pin

    body, schema = schemas["icub"]
    targets = {"r_hand": np.array([-0.27, 0.14, 0.02]), "l_hand": np.array([-0.26, -0.15, 0.05])}
    r = schema.reach(targets, mode=mode, retries=0)
    stiffness = pmp.schema.MODES[mode].stiffness
    net = schema.network_for(tuple(targets))
    data = body.model.createData()
    for i in (0, -1):
        pin.computeJointJacobians(body.model, data, r.q[i])
        pin.updateFramePlacements(body.model, data)
        jac = np.vstack([pin.getFrameJacobian(body.model, data, body.frame_id(e), pin.LOCAL_WORLD_ALIGNED)[:3]
                         for e in targets])
        err = np.concatenate([targets[e] - data.oMf[body.frame_id(e)].translation for e in targets])
        if stiffness.normalised:
            force = stiffness.k * np.linalg.solve(jac @ np.diag(net.admittance_full) @ jac.T
                                                  + stiffness.mu * np.eye(6), err)
        else:
            force = stiffness.k * err
        np.testing.assert_allclose(np.concatenate([r.force[e][i] for e in targets]), force, rtol=1e-7,
                                   atol=1e-12)
