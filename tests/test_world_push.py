"""Pushing in the real MuJoCo tabletop: light objects move, heavy ones barely, and it repeats exactly."""

from __future__ import annotations

import numpy as np
import pytest

import pmp_schema as pmp

RADIUS = 0.02  # effector contact sphere (m)
GAP = 0.03  # the effector starts this far behind the object's surface (m)
PUSH = 0.05  # attempted movement past the first contact: one "unit force" (m)


def unit_push(world: pmp.world.Tabletop, name: str, direction=(-1.0, 0.0), *, duration=1.0, hold=0.5,
              effector: str = "r_hand") -> pmp.world.MoveResult:
    """Approach from above, push through the object along ``direction`` and back off along the push line."""
    u = np.array([*direction, 0.0]) / np.linalg.norm(direction)
    spec = world.spec(name)
    centre = world.object_position(name)
    half = abs(u[0]) * spec.extents[0] / 2 + abs(u[1]) * spec.extents[1] / 2
    start = centre - u * (half + RADIUS + GAP)
    end = start + u * (GAP + PUSH)
    world.move_effector(effector, [start + [0, 0, 0.08], start], duration=1.0)
    result = world.move_effector(effector, [start, end], duration=duration, hold=hold)
    world.move_effector(effector, [result.target, start], duration=0.5)
    return result


def pushed_distance(kind: str, **kwargs) -> float:
    world = pmp.world.Tabletop([pmp.world.catalog(kind, position=(-0.28, 0.0))])
    before = world.object_position(kind)
    unit_push(world, kind, **kwargs)
    world.settle(2.0)
    return float(np.linalg.norm((world.object_position(kind) - before)[:2]))


@pytest.fixture(scope="module")
def distances() -> dict[str, float]:
    return {kind: pushed_distance(kind) for kind in ("ball", "cube", "heavy_box")}


def test_a_unit_push_moves_the_ball_furthest_and_the_heavy_box_least(distances):
    # measured: ball 6.4 cm, cube 5.0 cm, heavy box 1.1 cm
    assert distances["ball"] > distances["cube"] + 0.005 > distances["heavy_box"]
    assert 0.02 < distances["cube"] < 0.08
    assert 0.002 < distances["heavy_box"] < 0.02
    assert distances["ball"] > 0.055


def test_a_faster_push_sends_the_ball_further():
    assert pushed_distance("ball", duration=0.5) > pushed_distance("ball", duration=1.0) + 0.01


@pytest.mark.parametrize("direction", [(1, 0), (0, 1), (0, -1), (-1, -1)])
def test_the_cube_moves_along_the_push_direction(direction):
    world = pmp.world.Tabletop([pmp.world.catalog("cube", position=(-0.30, 0.0))])
    before = world.object_position("cube")
    result = unit_push(world, "cube", direction)
    moved = (world.object_position("cube") - before)[:2]
    u = np.asarray(direction, float) / np.linalg.norm(direction)
    assert result.touched == ("cube",)
    assert 0.04 < np.linalg.norm(moved) < 0.06
    assert moved @ u / np.linalg.norm(moved) > np.cos(np.radians(10))


def test_the_effector_force_is_limited_against_a_heavy_box():
    world = pmp.world.Tabletop([pmp.world.catalog("heavy_box", position=(-0.30, 0.0))])
    result = unit_push(world, "heavy_box")
    limit = world.drive.force_limit
    assert 0.8 * limit < result.max_contact_force < 1.2 * limit
    # the effector falls behind its target by about the resistance over the stiffness
    assert result.max_tracking_error > 0.03


def test_the_ball_comes_to_rest():
    world = pmp.world.Tabletop([pmp.world.catalog("ball", position=(-0.22, 0.0))])
    unit_push(world, "ball", duration=0.4, hold=0.0)
    speeds = [world.settle(0.5) for _ in range(8)]
    assert speeds[0] > 0.0
    assert min(speeds) < 0.001
    assert speeds[-1] < 0.001
    assert np.linalg.norm(world.object_velocity("ball")) < 0.001


def test_same_seed_and_actions_give_bit_identical_positions():
    def run() -> np.ndarray:
        objects = [pmp.world.catalog(k) for k in ("ball", "cube", "heavy_box")]
        world = pmp.world.Tabletop(objects, seed=3)
        unit_push(world, "ball", (0, 1), duration=0.5)
        unit_push(world, "cube", (-1, 1), effector="l_hand")
        world.settle(0.5)
        return np.array([world.object_position(n) for n in world.objects])

    first, second = run(), run()
    assert np.array_equal(first, second)
