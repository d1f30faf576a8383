"""A tool's tip added to a world built without it: the world is rebuilt in the state it was in."""

from __future__ import annotations

import numpy as np
import pytest

import pmp_schema as pmp
from pmp_schema.errors import InvalidTypeError, UnknownEffectorError
from pmp_schema.world import Tabletop, catalog


def _scene() -> Tabletop:
    return Tabletop([catalog("cube", position=(-0.28, 0.10)), catalog("ball", position=(-0.30, -0.12))],
                    perception_noise=0.002, seed=3)


def _mid_task(world: Tabletop) -> None:
    """The cube held by the right hand, lifted; the left hand pressed against the ball."""
    cube = world.object_position("cube")
    world.move_effector("r_hand", [cube + [0, 0, 0.047]], duration=1.0, hold=0.3)
    assert world.grasp("r_hand", "cube")
    world.move_effector("r_hand", [world.effector_position("r_hand") + [0, 0, 0.04]], duration=0.5)
    ball = world.object_position("ball")
    world.move_effector("l_hand", [ball + [0.08, 0, 0], ball + [0.05, 0, 0]], duration=1.0)


def _where(world: Tabletop) -> np.ndarray:
    """Where the objects and the hands are (m, one row each)."""
    return np.array([world.object_position(n) for n in world.objects]
                    + [world.effector_position(e) for e in ("r_hand", "l_hand")])


def _then(world: Tabletop) -> np.ndarray:
    """What happens next: the ball pushed, the cube carried; where everything ends (m)."""
    world.move_effector("l_hand", [world.effector_position("l_hand") - [0.06, 0, 0]], duration=0.8, hold=0.3)
    world.move_effector("r_hand", [world.effector_position("r_hand") + [0, -0.05, 0]], duration=0.6)
    return _where(world)


def test_a_tip_added_mid_task_keeps_the_world_as_it_was_and_it_goes_on_the_same():
    control, w = _scene(), _scene()
    _mid_task(control)
    _mid_task(w)
    before = _where(w)
    t, percepts, q = w.time, w.perceive(), w.data.qpos.copy()
    tip = w.hold_tool("l_hand", pmp.robots.tool("stick"))
    assert tip == "l_hand_stick_tip" and w.effectors == ("r_hand", "l_hand", tip)
    assert w.time == t and w.holding("r_hand") == "cube"
    assert np.array_equal(_where(w), before)
    assert np.array_equal(w.data.qpos[: q.size], q)  # the new tip's joints come last
    control.perceive()
    assert w.perceive() == control.perceive() != percepts  # the perception noise goes on as it would have
    # the tip is parked out of the way: the rest of the task goes on as in the world built without it
    after, expected = _then(w), _then(control)
    assert np.abs(after - expected).max() < 1e-6 and np.abs(expected - before).max() > 0.02
    # the tip is a floating effector as big as the hand's sphere, and moves
    r = w.move_effector(tip, [w.effector_position(tip) + [0, 0, 0.03]], duration=0.5)
    assert r.max_tracking_error < 0.01
    assert w.copy().effectors == w.effectors  # a copy is built with it
    model = w.model
    assert w.hold_tool("l_hand", pmp.robots.tool("stick")) == tip and w.model is model  # there already


def test_holding_a_tool_checks_the_hand_and_the_tool_first():
    w = _scene()
    model = w.model
    with pytest.raises(UnknownEffectorError, match="r_hnd"):
        w.hold_tool("r_hnd", pmp.robots.tool("stick"))
    with pytest.raises(InvalidTypeError, match="stick"):
        w.hold_tool("r_hand", "stick")
    assert w.model is model


def test_a_robot_world_built_without_the_stick_is_rebuilt_with_it_in_every_gripping_hand(icub):
    w = Tabletop([catalog("cube", position=(-0.28, 0.10))], robot=icub)
    assert not any(e.endswith("_tip") for e in w.effectors)
    q, cube = w.q, w.object_position("cube")
    tip = w.hold_tool("r_hand", pmp.robots.tool("stick"))
    assert tip == "r_hand_stick_tip" and {"r_hand_stick_tip", "l_hand_stick_tip"} <= set(w.effectors)
    assert np.array_equal(w.q, q) and np.array_equal(w.object_position("cube"), cube)
    assert w.wield("r_hand", "stick") == tip and w.wielded == {"r_hand": "stick"}
