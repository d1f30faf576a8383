"""The tabletop's scene, percepts, state copies and errors."""

from __future__ import annotations

import numpy as np
import pytest

import pmp_schema as pmp
from pmp_schema.concepts.percept import size_from_extents
from pmp_schema.errors import (
    InvalidParameterError,
    InvalidTargetError,
    PmpError,
    UnknownEffectorError,
    UnknownObjectError,
)

ALL = tuple(pmp.world.KINDS)


@pytest.fixture()
def world() -> pmp.world.Tabletop:
    return pmp.world.Tabletop([pmp.world.catalog(k) for k in ALL], seed=0)


def test_objects_rest_on_the_table_where_the_catalog_put_them(world):
    for name in world.objects:
        spec = world.spec(name)
        expected = [*spec.position, world.table.height + spec.half_height]
        assert world.object_position(name) == pytest.approx(expected, abs=1e-3)
    assert world.settle(0.5) < 1e-3


def test_default_layout_is_within_the_icub_reach_and_effectors_park_above_the_table(world):
    # sampled reach at z = -0.10 (pinocchio, icub.urdf): right hand x in (-0.47, 0.2), y in (-0.22, 0.43);
    # the left hand mirrors it in y
    for name in world.objects:
        x, y, z = world.object_position(name)
        assert -0.47 < x < -0.10
        assert -0.22 < y < 0.43 or -0.43 < y < 0.22
        assert -0.13 < z < 0.0
    for eff in world.effectors:
        assert world.effector_position(eff)[2] > world.table.height + 0.2


def test_perceive_reports_true_positions_and_catalog_properties(world):
    percepts = world.perceive()
    assert set(percepts) == set(ALL)
    for name, p in percepts.items():
        spec = world.spec(name)
        assert p.name == name
        assert np.allclose(p.position, world.object_position(name), atol=1e-12)
        assert p.color == spec.color
        assert p.shape == spec.shape
        s1, s2, s3 = size_from_extents(spec.extents)
        assert p.size[:2] == pytest.approx((s1, s2))
        assert 0.0 <= p.size[2] <= np.pi / 2


def test_catalog_colour_and_names():
    red = pmp.world.catalog("cube", color=(1, 0, 0), position=(-0.25, 0.1), name="red_cube")
    blue = pmp.world.catalog("cube", color=(0, 0, 1), position=(-0.25, -0.1), name="blue_cube")
    world = pmp.world.Tabletop([red, blue])
    percepts = world.perceive()
    assert percepts["red_cube"].color == (1.0, 0.0, 0.0)
    assert percepts["blue_cube"].color == (0.0, 0.0, 1.0)
    assert percepts["red_cube"].shape == percepts["blue_cube"].shape == "cube"


def test_perception_noise_is_seeded():
    def seen(seed):
        w = pmp.world.Tabletop([pmp.world.catalog("cube")], seed=seed, perception_noise=0.002)
        return w.perceive()["cube"].position

    assert seen(1) == seen(1)
    assert seen(1) != seen(2)


def test_face_screw_and_body_hole_are_sites_at_the_same_height(world):
    screw, hole = world.site_position("face/screw"), world.site_position("body/hole")
    face, body = world.object_position("face"), world.object_position("body")
    assert screw[1] == pytest.approx(face[1] + 0.03 + 0.02, abs=1e-3)  # tip out of the +y side
    assert hole[1] == pytest.approx(body[1] - 0.03, abs=1e-3)  # mouth on the -y side
    assert screw[2] == pytest.approx(hole[2], abs=1e-3)
    with pytest.raises(UnknownObjectError, match="face/screw"):
        world.site_position("face/scerw")


def test_a_free_effector_tracks_its_path_within_a_few_mm_and_does_not_sag(world):
    t = np.linspace(0, 2 * np.pi, 50)
    path = np.c_[-0.25 + 0.08 * np.cos(t), 0.1 + 0.08 * np.sin(t), np.full_like(t, 0.05)]
    world.move_effector("r_hand", path[:1], duration=1.0, hold=0.5)
    result = world.move_effector("r_hand", path, duration=2.0)
    assert result.max_tracking_error < 0.003
    assert result.touched == () and result.max_contact_force == 0.0
    world.settle(1.0)
    assert np.linalg.norm(world.effector_position("r_hand") - path[-1]) < 0.001


def test_park_effector_does_not_disturb_objects(world):
    before = {n: world.object_position(n) for n in world.objects}
    cube = world.object_position("cube")
    world.move_effector("r_hand", [cube + [0, 0, 0.1], cube + [0.045, 0, 0]], duration=1.0, hold=0.2)
    world.park_effector("r_hand")
    assert world.effector_position("r_hand")[2] > world.table.height + 0.2
    for n in world.objects:
        assert np.linalg.norm(world.object_position(n) - before[n]) < 0.002


def test_snapshot_restore_is_exact_and_replays_identically(world):
    snap = world.snapshot()
    positions = np.array([world.object_position(n) for n in world.objects])
    cube = world.object_position("cube")
    path = [cube + [0.06, 0, 0], cube - [0.03, 0, 0]]
    first = world.move_effector("r_hand", path, duration=0.8)
    world.restore(snap)
    assert np.array_equal(np.array([world.object_position(n) for n in world.objects]), positions)
    assert np.array_equal(world.snapshot().state, snap.state)
    second = world.move_effector("r_hand", path, duration=0.8)
    assert first == second


def test_copy_is_independent_and_in_the_same_state(world):
    cube = world.object_position("cube")
    world.move_effector("r_hand", [cube + [0, 0, 0.047]], duration=1.0, hold=0.3)
    assert world.grasp("r_hand", "cube")
    twin = world.copy()
    assert twin.holding("r_hand") == "cube"
    assert np.array_equal(twin.snapshot().state, world.snapshot().state)
    twin.move_effector("r_hand", [twin.effector_position("r_hand") + [0, 0, 0.05]], duration=0.5)
    assert twin.object_position("cube")[2] > cube[2] + 0.04
    assert world.object_position("cube") == pytest.approx(cube, abs=1e-3)


def test_bad_names_are_reported_with_the_closest_known(world):
    with pytest.raises(UnknownObjectError, match="'cub'.*closest: cube"):
        world.object_position("cub")
    with pytest.raises(UnknownEffectorError, match="'r_hnd'.*closest: r_hand"):
        world.move_effector("r_hnd", [[-0.3, 0, 0]], duration=1.0)
    with pytest.raises(UnknownObjectError):
        world.grasp("r_hand", "sphere")
    with pytest.raises(UnknownEffectorError):
        world.release("hand")


@pytest.mark.parametrize(
    "path, error, text",
    [
        ([[0.0, 0.0, np.nan], [0.1, 0.0, 0.0]], InvalidTargetError, "index 0"),
        ([[0.0, 0.0, 0.0], [0.1, np.inf, 0.0]], InvalidTargetError, "index 1"),
        (np.zeros((4, 2)), InvalidTargetError, r"\(4, 2\)"),
        ("somewhere", InvalidTargetError, "somewhere"),
        (np.zeros((0, 3)), InvalidTargetError, r"\(0, 3\)"),
    ],
)
def test_bad_paths_raise_and_change_nothing(world, path, error, text):
    snap = world.snapshot()
    with pytest.raises(error, match=text):
        world.move_effector("r_hand", path, duration=1.0)
    assert np.array_equal(world.snapshot().state, snap.state)


@pytest.mark.parametrize("duration", [0.0, -1.0, float("nan"), float("inf"), "1"])
def test_bad_durations_raise_naming_the_value(world, duration):
    with pytest.raises(InvalidParameterError, match="duration"):
        world.move_effector("r_hand", [[-0.3, 0, 0]], duration=duration)
    with pytest.raises(PmpError):
        world.settle(-1.0)


@pytest.mark.parametrize(
    "make, text",
    [
        (lambda: [pmp.world.catalog("cube"), pmp.world.catalog("cube", position=(-0.2, 0.2))], "two objects"),
        (lambda: [pmp.world.catalog("cube", position=(-0.8, 0.0))], "off the table"),
        (lambda: [pmp.world.catalog("cube"), pmp.world.catalog("ball", position=(-0.31, 0.01))], "overlap"),
        (lambda: [pmp.world.catalog("cube", name="a/b")], "a/b"),
    ],
)
def test_bad_layouts_raise(make, text):
    with pytest.raises(InvalidParameterError, match=text):
        pmp.world.Tabletop(make())


def test_bad_catalog_entries_and_effectors_raise():
    with pytest.raises(InvalidParameterError, match="'pyramid'"):
        pmp.world.catalog("pyramid")
    with pytest.raises(InvalidParameterError, match="'weight'"):
        pmp.world.catalog("cube", weight=2.0)
    with pytest.raises(InvalidParameterError, match="mass"):
        pmp.world.catalog("cube", mass=-1.0)
    with pytest.raises(InvalidParameterError, match="color"):
        pmp.world.catalog("cube", color=(2, 0, 0))
    with pytest.raises(InvalidParameterError, match="extents"):
        pmp.world.catalog("ball", extents=(0.05, 0.06, 0.05))
    with pytest.raises(InvalidParameterError, match="radius"):
        pmp.world.Tabletop([], effectors={"r_hand": 0.0})
    with pytest.raises(InvalidParameterError, match="table x range"):
        pmp.world.Tabletop([], table_x=(-0.1, -0.5))
    with pytest.raises(InvalidParameterError, match="snapshot"):
        pmp.world.Tabletop([]).restore(pmp.world.Tabletop([pmp.world.catalog("cube")]).snapshot())


def test_grasping_a_second_object_without_releasing_is_an_error():
    world = pmp.world.Tabletop([pmp.world.catalog("cube"), pmp.world.catalog("ball")])
    cube = world.object_position("cube")
    world.move_effector("r_hand", [cube + [0, 0, 0.047]], duration=1.0, hold=0.3)
    assert world.grasp("r_hand", "cube")
    with pytest.raises(InvalidParameterError, match="'cube'"):
        world.grasp("r_hand", "ball")


def test_the_scene_is_generated_mjcf():
    xml = pmp.world.build_mjcf([pmp.world.catalog("ball")], {"tip": 0.01}, table=pmp.world.Table(),
                               drive=pmp.world.EffectorDrive())
    assert 'condim="6"' in xml and "grasp/tip/ball" in xml and 'actuatorfrcrange="-10 10"' in xml
