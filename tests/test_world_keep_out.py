"""The robot's body keeps its links off the table when it acts, and knows how far its hand reaches below its frame."""

import numpy as np
import pytest

from pmp_schema.actions import Actor
from pmp_schema.actions.motor import path_length
from pmp_schema.actions.strokes import TABLE_CLEARANCE, cleared, descent_height, evenly, pushing_height
from pmp_schema.robots.hand_depth import hand_bottoms, hand_depth, hand_links, sparing
from pmp_schema.world import Table, Tabletop

#: Far out on the left, low: the plain overt reach bends the torso and lays the chest on the table.
FAR_LEFT = (-0.28, -0.355, -0.075)


def test_the_hand_depth_of_the_body_is_the_worlds(icub) -> None:
    """The body's collision meshes (Pinocchio) and the world's (MuJoCo) agree on the hand's reach below its frame."""
    rng = np.random.default_rng(3)
    depths = []
    for q in [icub.neutral(), *(icub.random_configuration(rng) for _ in range(3))]:
        world = Tabletop([], robot=icub, q0=q)
        for hand in ("r_hand", "l_hand"):
            depths.append(hand_depth(icub, hand, world.q))
            assert depths[-1] == pytest.approx(world.hand_depth(hand), abs=1e-6)
    assert max(depths) > 0.05 and min(depths) < max(depths) - 0.02  # it depends on the posture
    assert hand_depth(icub, "r_hand", icub.neutral()) > 0.05  # at home the fingers point down


def test_the_table_spares_only_the_acting_hand(icub) -> None:
    table = Tabletop([]).table.obstacle()
    assert table.links == "all"
    kept = sparing(table, icub, "l_hand")
    assert hand_links(icub, "l_hand") == ("l_hand",)
    assert "l_hand" not in kept.links and {"l_forearm", "chest", "r_hand"} <= set(kept.links)
    assert sparing(kept, icub, "r_hand") is kept  # an obstacle on named links stays as it is


def test_the_robots_body_keeps_chest_and_forearm_off_the_table(icub, icub_schema) -> None:
    """Without the table on its links the reach lays the body on the table; with it, no link but the hand touches."""
    touched = {}
    for kept in (False, True):
        world = Tabletop([], robot=icub)
        actor = Actor(world, icub_schema, "l_hand")
        if not kept:
            actor.keep_out = []
        assert actor.reach(np.array(FAR_LEFT), duration=1.5)
        ex = world.execution_log[-1]
        touched[kept] = {c.link for c in ex.contacts if c.other == "table"}
    assert touched[False] - {"l_hand"}  # the chest or the forearm on the table
    assert not touched[True] - {"l_hand"}


def test_a_static_link_through_the_table_collides_with_nothing(icub) -> None:
    from pmp_schema.world import JointServo, Table
    from pmp_schema.world.robot_model import UNWIELDED_BITS, robot_mjcf

    assert robot_mjcf(icub, JointServo()).through_table == ()
    assert robot_mjcf(icub, JointServo(), table=Table()).through_table == ("l_upper_leg",)
    assert robot_mjcf(icub, JointServo(), table=Table(height=-0.25)).through_table == ()  # below the thigh
    world = Tabletop([], robot=icub)
    thigh = [g for g, link in world._arm.geom_link.items() if link == "l_upper_leg"]
    assert thigh and all((world.model.geom_contype[g], world.model.geom_conaffinity[g]) == UNWIELDED_BITS
                         for g in thigh)


def test_a_push_stroke_across_the_body_keeps_the_hand_clear_of_the_top(icub, icub_schema) -> None:
    """The wrist turns along a stroke across the body: from the height where it comes down the hand would dig
    into the table; cleared, it stays the clearance above it past the lift at the start."""
    table, speed = Table(), 0.08
    fields = [sparing(table.obstacle(), icub, "l_hand")]
    above = icub_schema.reach({"l_hand": np.array([-0.284, -0.336, 0.0])}, fields=fields)
    floor = pushing_height(icub, "l_hand", above.q_final, table.height)
    begin = np.array([-0.284, -0.336, floor])
    down = icub_schema.reach({"l_hand": begin}, q0=above.q_final, fields=fields)
    assert above.reached and down.reached

    def follow(path):
        return icub_schema.follow({"l_hand": path}, q0=down.q_final, duration=max(path_length(path) / speed, 0.5),
                                  fields=fields)

    stroke = np.array([begin, [-0.284, -0.1, floor]])
    plain = follow(stroke)
    assert float(np.min(hand_bottoms(icub, "l_hand", plain.q)[1])) < table.height  # into the top (10.8 mm)
    path, r = cleared(follow, icub, "l_hand", stroke, table.height)
    np.testing.assert_array_equal(path[0], begin)  # it comes down where it was planned to, then rises
    lift = float(path[-1, 2] - begin[2])
    assert lift > 0.01 and np.allclose(path[-1], stroke[-1] + [0.0, 0.0, lift])
    past = r.t >= r.t[-1] * lift / path_length(path)
    assert float(np.min(hand_bottoms(icub, "l_hand", r.q[past])[1])) >= table.height + TABLE_CLEARANCE - 1e-3
    assert r.reached


def test_a_hand_coming_down_behind_an_object_keeps_its_geometry_clear_of_the_top(icub, icub_schema) -> None:
    """The right hand comes down behind a spot beyond its left side: the wrist turns on the way down and the hand
    reaches deeper than it did above the spot. From the height its posture above says, it comes below the
    clearance; from the descent's height it stays the clearance above it, and no higher than the clearance needs."""
    table = Table()
    fields = [sparing(table.obstacle(), icub, "r_hand")]

    def reach(p, q0):
        return icub_schema.reach({"r_hand": np.asarray(p, dtype=float)}, q0=q0, fields=fields, mode="covert")

    above, spot = np.array([-0.28, 0.36, -0.03]), np.array([-0.28, 0.36, -0.105])
    over = reach(above, icub.neutral())
    naive = pushing_height(icub, "r_hand", over.q_final, table.height)
    lowest = {}
    for name, height in (("naive", naive), ("descent", descent_height(reach, icub, "r_hand", above, spot,
                                                                      icub.neutral(), table.height))):
        down = reach([*spot[:2], max(spot[2], height)], over.q_final)
        assert down.reached
        lowest[name] = float(np.min(hand_bottoms(icub, "r_hand", down.q)[1]))
    assert lowest["naive"] < table.height + TABLE_CLEARANCE - 1e-3  # 6.2 mm short of it
    assert table.height + TABLE_CLEARANCE - 1e-3 <= lowest["descent"] < table.height + 2 * TABLE_CLEARANCE


def test_the_hand_bottoms_are_the_hand_depths(icub) -> None:
    rng = np.random.default_rng(5)
    qs = np.array([icub.random_configuration(rng) for _ in range(4)])
    frames, bottoms = hand_bottoms(icub, "r_hand", qs)
    np.testing.assert_allclose(frames - bottoms, [hand_depth(icub, "r_hand", q) for q in qs], atol=1e-12)
    assert np.all(frames - bottoms > 0.0)


def test_a_resampled_stroke_is_evenly_spaced_along_the_same_line() -> None:
    path = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.02], [0.0, 0.1, 0.02]])
    even = evenly(path)
    steps = np.linalg.norm(np.diff(even, axis=0), axis=1)
    np.testing.assert_allclose(steps, steps[0], rtol=1e-9)
    assert steps[0] <= 0.02 + 1e-12 and path_length(even) == pytest.approx(path_length(path), rel=1e-12)
    np.testing.assert_array_equal(even[[0, -1]], path[[0, -1]])
    assert any(np.allclose(p, path[1]) for p in even)  # the corner is kept (its arc length is a multiple)


def test_a_stroke_raised_over_an_objects_top_runs_over_it_with_a_tool_not_with_a_hand(icub) -> None:
    """The stick's own end pushes, the hand holding it may reach lower; a hand pushes with its fingers, below it."""
    import pmp_schema as pmp
    from pmp_schema.actions.strokes import PUSH_BELOW_TOP, over_the_top
    from pmp_schema.schema import BodySchema

    schema = BodySchema(icub, effectors=["r_hand", "l_hand"])
    tip = schema.attach_tool("r_hand", pmp.robots.tool("stick"))
    top = -0.08  # the catalog body's top on the table at -0.13
    for z, over in ((top + 0.01, True), (top - 0.02, False)):
        r = schema.reach({tip: [-0.38, 0.15, z]}, settings=pmp.schema.OVERT)
        assert r.reached
        tool_bottom = z - 0.01  # nothing of the stick hangs more than its radius below its tip
        assert (over_the_top(schema.body, tip, r, top) > 0) is over
        assert over_the_top(schema.body, tip, r, top) > tool_bottom - (top - PUSH_BELOW_TOP) - 0.005
    # The bare hand with its frame above the top pushes with the fingers that reach below it.
    bare = BodySchema(icub, effectors=["r_hand"])
    r = bare.reach({"r_hand": [-0.30, 0.15, top + 0.02]}, settings=pmp.schema.OVERT)
    assert r.reached and hand_depth(icub, "r_hand", r.q[-1]) > 0.03
    assert over_the_top(icub, "r_hand", r, top) < 0
