"""The robot's own body in the MuJoCo world: its model, servos, execution of rollouts, contacts, grasps."""

import dataclasses
import re

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.errors import InvalidConfigurationError, InvalidParameterError, InvalidTypeError
from pmp_schema.schema import OVERT
from pmp_schema.world import Tabletop, catalog

#: What a 1 s overt reach's tracking must achieve (stated in JointServo's docstring: about a milliradian).
TRACKING = 5e-3  # rad, any joint, any step
HAND_DEVIATION = 2e-3  # m, executed against imagined hand path


@pytest.fixture(scope="module")
def fingers_forward(icub):
    """An orientation goal: the right hand's fingers pointing forward (-x), the palm level."""
    axis = icub.grips["r_hand"].translation / np.linalg.norm(icub.grips["r_hand"].translation)
    return pmp.fields.Orientation(effector="r_hand", axis=axis, direction=np.array([-1.0, 0.0, 0.0]))


def reach(schema, world, effector, point, *, fields=(), duration=1.0):
    return schema.reach({effector: np.asarray(point, float)}, q0=world.q_command, duration=duration,
                        settings=OVERT, fields=list(fields))


def test_model_matches_the_body_schema_inertias_and_kinematics(icub):
    """MuJoCo's joint-space inertia and frames at random postures equal Pinocchio's (the armature added)."""
    world = Tabletop([], robot=icub)
    m, d = world.model, world.data
    arm = world._arm
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = icub.random_configuration(rng)
        d.qpos[arm.qadr] = q
        mujoco.mj_forward(m, d)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        mine = full[arm.dofadr, arm.dofadr]
        ref = pin.crba(icub.model, icub.model.createData(), q)
        ref = np.triu(ref) + np.triu(ref, 1).T + world.servo.armature * np.eye(icub.nq)
        np.testing.assert_allclose(mine, ref, atol=5e-8)  # MuJoCo bounds principal inertias at 1e-8 kg m^2
        for e in icub.effectors:
            np.testing.assert_allclose(d.site_xpos[arm.sites[e]], icub.frame_position(q, e), atol=1e-9)


@settings(max_examples=4, deadline=None)
@given(offset=st.tuples(*[st.floats(-0.05, 0.05)] * 3))
def test_executed_q_tracks_an_overt_reach(icub, icub_schema, offset):
    world = Tabletop([], robot=icub)
    r = reach(icub_schema, world, "r_hand", world.effector_position("r_hand") + np.array(offset))
    ex = world.execute(r, hold=0.3)
    assert ex.q.shape == (round(1.3 / world.timestep), icub.nq)
    assert ex.tracking_error < TRACKING
    assert np.abs(ex.q[-1] - r.q_final).max() < 1e-3  # settled on the rollout's end after the hold
    assert ex.hand_deviation("r_hand") < HAND_DEVIATION
    # The executed hand path is the body schema's forward kinematics of the executed joint angles.
    for k in range(0, len(ex.t), 97):
        np.testing.assert_allclose(ex.hands["r_hand"][k], icub.frame_position(ex.q[k], "r_hand"), atol=1e-9)
    assert ex.contacts == ()
    np.testing.assert_allclose(world.q_command, r.q_final)


def test_gravity_is_compensated(icub):
    q0 = icub.neutral() + np.random.default_rng(1).uniform(-0.2, 0.2, icub.nq)  # clear of the table
    world = Tabletop([], robot=icub, q0=np.clip(q0, icub.lower, icub.upper))
    q = world.q
    world.settle(1.0)
    assert np.abs(world.q - q).max() < 1e-6


def test_forearm_pressed_into_the_table_shows_up_in_the_contacts(icub, icub_schema, fingers_forward):
    axis = fingers_forward.axis
    hand_up = pmp.fields.Orientation(effector="r_hand", axis=axis, direction=np.array([0.0, 0.0, 1.0]))
    low = (-0.25, 0.15, -0.06)
    world = Tabletop([], robot=icub)
    ex = world.execute(reach(icub_schema, world, "r_hand", low, fields=[hand_up]), hold=0.2)
    forearm = [c for c in ex.contacts if (c.link, c.other) == ("r_forearm", "table")]
    assert forearm and forearm[0].peak_force > 10.0 and 0.0 < forearm[0].start < forearm[0].end
    assert forearm[0] in ex.unexpected(world.hand_links)
    assert ex.tracking_error > 0.1  # the table stops the arm
    # The same point with the fingers forward keeps the forearm above the table.
    world = Tabletop([], robot=icub)
    ex = world.execute(reach(icub_schema, world, "r_hand", low, fields=[fingers_forward]), hold=0.2)
    assert ex.contacts == () and ex.tracking_error < TRACKING


def test_the_hand_link_grasps_and_lifts_a_cube(icub, icub_schema, fingers_forward):
    world = Tabletop([catalog("cube", position=(-0.30, 0.15))], robot=icub)
    c = world.object_position("cube")
    world.execute(reach(icub_schema, world, "r_hand", c + [0, 0, 0.10], fields=[fingers_forward]))
    assert not world.grasp("r_hand", "cube")  # 5 cm of air between the hand and the cube
    ex = world.execute(reach(icub_schema, world, "r_hand", c + [0, 0, 0.07], fields=[fingers_forward]), hold=0.2)
    assert "cube" in ex.touched and {x.link for x in ex.contacts} == {"r_hand"}
    assert world.grasp("r_hand", "cube")
    world.execute(reach(icub_schema, world, "r_hand", c + [0, 0, 0.15], fields=[fingers_forward]), hold=0.2)
    assert world.holding("r_hand") == "cube"
    assert world.object_position("cube")[2] > c[2] + 0.06
    assert world.release("r_hand") == "cube"
    world.settle(0.5)
    assert world.object_position("cube")[2] == pytest.approx(c[2], abs=2e-3)


def test_the_hand_pushes_with_its_own_geometry(icub, icub_schema, fingers_forward):
    world = Tabletop([catalog("cube", position=(-0.30, 0.15))], robot=icub)
    c = world.object_position("cube")
    behind = c + [0.13, 0.0, 0.045]  # the fingers reach 8 cm ahead of the hand's frame
    world.execute(reach(icub_schema, world, "r_hand", behind + [0, 0, 0.06], fields=[fingers_forward]))
    world.execute(reach(icub_schema, world, "r_hand", behind, fields=[fingers_forward]))
    assert np.linalg.norm(world.object_position("cube") - c) < 1e-3
    ex = world.execute(reach(icub_schema, world, "r_hand", behind - [0.12, 0, 0], fields=[fingers_forward],
                             duration=1.5), hold=0.3)
    moved = np.asarray(ex.displacements["cube"])
    assert moved[0] < -0.02 and abs(moved[1]) < abs(moved[0])
    assert "cube" in ex.touched


def test_bad_rollouts_and_bad_use_raise(icub, icub_schema):
    world = Tabletop([], robot=icub)
    panda = pmp.BodySchema(pmp.robots.example_robot("panda"))
    other = panda.reach({panda.effectors[0]: [0.4, 0.1, 0.5]}, duration=0.5, settings=OVERT)
    with pytest.raises(InvalidParameterError, match="another body"):
        world.execute(other)
    away = icub_schema.reach({"r_hand": [-0.25, 0.15, 0.05]}, q0=icub.random_configuration(np.random.default_rng(0)),
                             duration=0.5, settings=OVERT)
    with pytest.raises(InvalidConfigurationError, match="q_command"):
        world.execute(away)
    with pytest.raises(InvalidParameterError, match="Rollout"):
        world.execute("reach")
    mine = reach(icub_schema, world, "r_hand", world.effector_position("r_hand") + [0.0, 0.0, 0.02])
    beyond = mine.q.copy()
    beyond[-1, 0] = icub.upper[0] + 0.1
    with pytest.raises(InvalidConfigurationError, match="outside its limits"):
        world.execute(dataclasses.replace(mine, q=beyond))
    with pytest.raises(InvalidParameterError, match="non-finite"):
        world.execute(dataclasses.replace(mine, q=np.where(beyond > 1e3, 0, np.nan * beyond)))
    with pytest.raises(InvalidParameterError, match="at least 2 samples"):
        world.execute(dataclasses.replace(mine, t=mine.t[:1], q=mine.q[:1]))
    with pytest.raises(InvalidParameterError, match="execute"):
        world.move_effector("r_hand", [-0.3, 0.1, 0.0], duration=1.0)
    with pytest.raises(InvalidTypeError, match="robot must be"):
        Tabletop([], robot="icub")
    with pytest.raises(InvalidParameterError, match="names of the robot"):
        Tabletop([], robot=icub, effectors={"r_hand": 0.02})
    with pytest.raises(InvalidParameterError, match="no robot"):
        Tabletop([]).execute(other)
    assert world.time == pytest.approx(0.2)  # nothing ran


def test_a_copy_executes_bit_identically(icub, icub_schema):
    world = Tabletop([catalog("cube", position=(-0.30, 0.15))], robot=icub)
    r = reach(icub_schema, world, "r_hand", world.effector_position("r_hand") + [-0.03, 0.0, -0.05])
    twin = world.copy()
    a, b = world.execute(r), twin.execute(r)
    np.testing.assert_array_equal(a.q, b.q)
    snap = world.snapshot()
    c = world.execute(reach(icub_schema, world, "r_hand", world.effector_position("r_hand") + [0, 0, 0.03]))
    world.restore(snap)
    d = world.execute(reach(icub_schema, world, "r_hand", world.effector_position("r_hand") + [0, 0, 0.03]))
    np.testing.assert_array_equal(c.q, d.q)


@pytest.mark.parametrize("name", ["panda", "ur5", "talos", "kinova", "z1"])
def test_any_body_loads_and_executes_an_overt_reach(name):
    body = pmp.robots.example_robot(name)
    world = Tabletop([], robot=body)
    schema = pmp.BodySchema(body)
    e = schema.effectors[0]
    r = reach(schema, world, e, world.effector_position(e) + [0.03, -0.03, 0.03])
    assert r.reached
    ex = world.execute(r, hold=0.2)
    assert ex.tracking_error < TRACKING
    assert ex.hand_deviation(e) < HAND_DEVIATION
    np.testing.assert_allclose(world.effector_position(e), r.x[e][-1], atol=1e-3)


def test_hand_depth_and_held_objects_leave_the_robots_links_alone(icub, icub_schema, fingers_forward):
    world = Tabletop([catalog("cube", position=(-0.30, 0.15))], robot=icub)
    depth = world.hand_depth("r_hand")
    assert 0.03 < depth < 0.09  # the iCub's hand reaches about 4 cm below its frame (DESIGN.md)
    with pytest.raises(InvalidParameterError, match="no robot"):
        Tabletop([]).hand_depth("r_hand")
    c = world.object_position("cube")
    world.execute(reach(icub_schema, world, "r_hand", c + [0, 0, 0.07], fields=[fingers_forward]), hold=0.2)
    cube = world.model.body("object/cube").id
    geom = world.model.body_geomadr[cube]
    before = world.snapshot()
    assert world.model.geom_contype[geom] == 1
    assert world.grasp("r_hand", "cube")
    assert (world.model.geom_contype[geom], world.model.geom_conaffinity[geom]) == (4, 1)
    held = world.snapshot()
    world.restore(before)
    assert world.holding("r_hand") is None and world.model.geom_contype[geom] == 1
    world.restore(held)
    assert world.holding("r_hand") == "cube" and world.model.geom_contype[geom] == 4
    world.release("r_hand")
    assert (world.model.geom_contype[geom], world.model.geom_conaffinity[geom]) == (1, 3)


def test_an_execution_as_a_rollout(icub, icub_schema):
    world = Tabletop([], robot=icub)
    r = reach(icub_schema, world, "r_hand", world.effector_position("r_hand") + [-0.04, 0.0, -0.04])
    ex = world.execute(r, hold=0.1)
    executed = ex.as_rollout()
    np.testing.assert_array_equal(executed.q, ex.q)
    np.testing.assert_array_equal(executed.x["r_hand"], ex.hands["r_hand"])
    np.testing.assert_array_equal(executed.target["r_hand"], ex.imagined["r_hand"])
    assert executed.t.shape[0] == executed.q.shape[0] == executed.tau.shape[0]
    assert ex.rollout is r and executed.joint_names == r.joint_names


@settings(max_examples=30, deadline=None)
@given(dt=st.lists(st.floats(1e-3, 0.05), min_size=1, max_size=6), dq=st.lists(st.floats(-0.5, 0.5), min_size=6,
                                                                             max_size=6))
def test_retiming_stretches_only_the_intervals_faster_than_the_servos_follow(dt, dq):
    from pmp_schema.world.execution import MAX_JOINT_SPEED, retimed

    t = np.concatenate([[0.0], np.cumsum(dt)])
    q = np.zeros((len(t), 2))
    q[1:, 0] = np.cumsum(dq[:len(dt)])
    out = retimed(t, q)
    spans, moves = np.diff(out), np.abs(np.diff(q[:, 0]))
    assert out[0] == 0.0 and np.all(spans >= np.diff(t) - 1e-15)
    assert np.all(moves <= MAX_JOINT_SPEED * spans * (1 + 1e-12))  # no joint faster than the bound
    slow = moves <= MAX_JOINT_SPEED * np.diff(t)
    np.testing.assert_allclose(spans[slow], np.diff(t)[slow], rtol=1e-12)  # the others keep their time


def test_a_jump_in_a_rollout_is_followed_along_its_path_not_lagged(icub, icub_schema):
    """A rollout that moves the hand 4 cm in its last 10 ms: the body follows the path, slower there."""
    world = Tabletop([], robot=icub)
    r = reach(icub_schema, world, "r_hand", world.effector_position("r_hand") + [-0.03, 0.0, 0.0], duration=0.5)
    shoulder = icub.joint_names.index("r_shoulder_pitch")
    last = r.q[-1].copy()
    last[shoulder] += 0.3
    q = np.vstack([r.q, last])
    t = np.concatenate([r.t, [r.t[-1] + 0.01]])
    x = {e: np.vstack([r.x[e], icub.frame_position(last, e)]) for e in r.x}
    jumped = dataclasses.replace(r, t=t, q=q, x=x, target={e: np.vstack([p, p[-1:]]) for e, p in r.target.items()},
                                 q_final=last)
    assert np.linalg.norm(x["r_hand"][-1] - x["r_hand"][-2]) > 0.03
    ex = world.execute(jumped, hold=0.1)
    # Commanded in its 10 ms, the servos lagged the jump by 45.3 mm (measured); stretched, 8.8 mm.
    assert ex.hand_deviation("r_hand") < 0.012
    assert len(ex.t) * world.timestep > t[-1] + 0.1 + 0.05  # the last interval took about 0.1 s, not 10 ms
    assert np.abs(ex.q[-1] - last).max() < 2e-2


@pytest.mark.slow
def test_the_agent_assembles_through_the_robots_body(tmp_path):
    from pmp_schema.demos.assembly import run

    text = "\n".join(run(tmp_path, scenario="near", robot=True))
    assert "SUCCESS" in text
    assert "the robot's body executed the real actions" in text
    deviations = [float(m) for m in re.findall(r"executed within ([0-9.]+) mm of the imagined path", text)]
    # the executions that push an object deviate most (the contact loads the servos): 18.6 mm measured with the
    # compiled volume fields keeping the forearm off the table, 6.6 mm before; a free reach tracks within 1 mm
    assert len(deviations) >= 8 and max(deviations) < 25.0
    # The page plays the executed body (from the world's states), the imagined paths beside it.
    assert (tmp_path / "assembly_near.html").stat().st_size > 10_000


def test_a_wielded_stick_pushes_and_an_unwielded_one_passes_through(icub):
    stick = pmp.robots.tool("stick")
    schema = pmp.BodySchema(icub, effectors=["r_hand", "l_hand"])
    tip = schema.attach_tool("r_hand", stick)
    moved = {}
    for wielded in (False, True):
        world = Tabletop([catalog("cube", position=(-0.40, 0.15))], robot=icub, tools=[stick])
        assert tip in world.effectors
        if wielded:
            assert world.wield("r_hand", "stick") == tip
        np.testing.assert_allclose(world.effector_position(tip), schema.forward(world.q)[tip], atol=1e-9)
        c = world.object_position("cube")
        start = c + [0.06, 0.0, 0.0]
        for p in (start + [0, 0, 0.08], start, start - [0.08, 0, 0]):
            ex = world.execute(reach(schema, world, tip, p), hold=0.3)
        moved[wielded] = world.object_position("cube")[0] - c[0]
        assert ("r_hand_stick", "cube") in {(x.link, x.other) for x in ex.contacts} or not wielded
    assert abs(moved[False]) < 1e-3 and moved[True] < -0.02
    world = Tabletop([], robot=icub, tools=[stick])
    with pytest.raises(InvalidParameterError, match="no 'broom'"):
        world.wield("r_hand", "broom")
    world.wield("l_hand", "stick")
    with pytest.raises(InvalidParameterError, match="already wields"):
        world.wield("l_hand", "stick")
    assert world.copy().wielded == {"l_hand": "stick"}
    assert world.unwield("l_hand") == "stick" and world.unwield("l_hand") is None
    with pytest.raises(InvalidParameterError, match="robot=body"):
        Tabletop([], tools=[stick])


def test_a_stick_lying_unwielded_in_the_hand_is_no_part_of_its_depth_or_grasp(icub, icub_schema):
    """Above the face the unwielded stick hangs 39.8 mm below the iCub's right hand (measured): the hand's depth
    and its grasp are its own geometry's until it wields the stick, then the stick's too."""
    depth, grasped = {}, {}
    for tools in ((), (pmp.robots.tool("stick"),)):
        world = Tabletop([catalog("face", position=(-0.25, 0.15))], robot=icub, tools=tools)
        top = world.object_position("face") + [0.0, 0.0, 0.10]
        world.execute(reach(icub_schema, world, "r_hand", top), hold=0.1)
        depth[bool(tools)] = world.hand_depth("r_hand")
        if tools:
            world.wield("r_hand", "stick")
            wielded = world.hand_depth("r_hand")
            world.unwield("r_hand")
        half = world.perceive()["face"].extents[2] / 2
        down = world.object_position("face") + [0.0, 0.0, half + depth[bool(tools)]]
        world.execute(reach(icub_schema, world, "r_hand", down), hold=0.2)
        grasped[bool(tools)] = world.grasp("r_hand", "face")
    assert depth[True] == pytest.approx(depth[False], abs=1e-9)
    assert wielded > depth[True] + 0.005
    assert grasped == {False: True, True: True}
