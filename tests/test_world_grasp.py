"""Grasping in the tabletop: the weld engages only on contact, carries the object, and lets it go."""

from __future__ import annotations

import numpy as np
import pytest

import pmp_schema as pmp


def world_with_cube() -> pmp.world.Tabletop:
    return pmp.world.Tabletop([pmp.world.catalog("cube", position=(-0.28, 0.0)),
                               pmp.world.catalog("ball", position=(-0.28, 0.25))])


def touch_top(world: pmp.world.Tabletop, name: str, effector: str = "r_hand") -> np.ndarray:
    top = world.object_position(name) + [0, 0, world.spec(name).half_height + 0.02]
    world.move_effector(effector, [top + [0, 0, 0.06], top - [0, 0, 0.002]], duration=1.0, hold=0.3)
    return top


def test_grasp_does_not_engage_at_a_distance():
    world = world_with_cube()
    top = world.object_position("cube") + [0, 0, 0.025 + 0.02 + 0.02]
    world.move_effector("r_hand", top, duration=1.0, hold=0.3)
    before = world.snapshot()
    assert world.grasp("r_hand", "cube") is False
    assert world.holding("r_hand") is None
    assert np.array_equal(world.snapshot().state, before.state)


def test_grasp_engages_on_contact_and_only_with_the_touched_object():
    world = world_with_cube()
    touch_top(world, "cube")
    assert world.grasp("r_hand", "ball") is False
    assert world.grasp("r_hand", "cube") is True
    assert world.holding("r_hand") == "cube"
    assert world.grasp("r_hand", "cube") is True  # already held
    assert world.release("r_hand") == "cube"
    assert world.release("r_hand") is None


def test_a_grasped_cube_is_lifted_carried_and_stays_where_released():
    world = world_with_cube()
    start = world.object_position("cube")
    touch_top(world, "cube")
    assert world.grasp("r_hand", "cube")
    here = world.effector_position("r_hand")
    up, over = here + [0, 0, 0.08], here + [0, 0.10, 0.08]
    world.move_effector("r_hand", [here, up], duration=1.0, hold=0.2)
    assert world.object_position("cube")[2] > start[2] + 0.07  # off the table
    world.move_effector("r_hand", [up, over, over - [0, 0, 0.08]], duration=1.5, hold=0.3)
    world.release("r_hand")
    world.park_effector("r_hand")
    world.settle(1.0)
    assert np.linalg.norm(world.object_position("cube") - (start + [0, 0.10, 0])) < 0.01
    # the ball, never touched, is where the catalog put it
    ball = world.spec("ball")
    assert world.object_position("ball") == pytest.approx(
        [*ball.position, world.table.height + ball.half_height], abs=1e-3)
