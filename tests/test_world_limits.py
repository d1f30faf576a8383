"""The tabletop refuses what it cannot simulate: far targets, endless moves, coarse steps, overhanging objects."""

import numpy as np
import pytest

import pmp_schema as pmp
from pmp_schema.errors import (
    InvalidParameterError,
    InvalidTargetError,
    InvalidTypeError,
    LimitExceededError,
    UnknownEffectorError,
    UnknownObjectError,
)
from pmp_schema.world import Tabletop, catalog
from pmp_schema.world.effector import MAX_STEPS, WORKSPACE


@pytest.fixture(scope="module")
def world() -> Tabletop:
    return Tabletop([catalog("cube", position=(-0.30, 0.0))])


def test_a_target_beyond_the_workspace_is_refused_and_the_world_is_untouched(world) -> None:
    before, t0 = world.snapshot(), world.time
    for path in ([1e11, 0, 0], [[-0.3, 0, 0], [-0.3, 0, 2 * WORKSPACE]]):
        with pytest.raises(InvalidTargetError, match=f"{WORKSPACE:g} m"):
            world.move_effector("r_hand", path, duration=1.0)
    assert world.time == t0
    # a near target is still simulated
    here = world.effector_position("r_hand")
    r = world.move_effector("r_hand", [here, here + [0, 0, 0.05]], duration=0.2)
    assert np.all(np.isfinite(r.final_position)) and abs(r.final_position[2] - here[2] - 0.05) < 0.01
    world.restore(before)


@pytest.mark.parametrize(("kwargs", "what"), [(dict(duration=1e6), "duration"),
                                              (dict(duration=1.0, hold=1e6), "hold")])
def test_a_move_beyond_the_step_limit_is_refused_up_front(world, kwargs, what) -> None:
    with pytest.raises(LimitExceededError, match=str(MAX_STEPS)) as info:
        world.move_effector("r_hand", [-0.3, 0.1, 0.0], **kwargs)
    assert what in str(info.value)
    with pytest.raises(LimitExceededError, match=str(MAX_STEPS)):
        world.settle(1e6)


@pytest.mark.parametrize("timestep", [10.0, 0.02])
def test_a_coarse_timestep_is_refused(timestep) -> None:
    with pytest.raises(LimitExceededError, match="timestep"):
        Tabletop([], timestep=timestep)


def test_an_object_overhanging_the_edge_is_refused_and_one_just_inside_stays_put() -> None:
    edge_y = 0.40
    with pytest.raises(InvalidParameterError, match="overhangs"):
        Tabletop([catalog("heavy_box", position=(-0.30, edge_y - 0.01))])  # centre on the table, 5 cm over
    world = Tabletop([catalog("heavy_box", position=(-0.30, edge_y - 0.061))])
    z0 = world.object_position("heavy_box")[2]
    world.settle(1.0)
    assert abs(world.object_position("heavy_box")[2] - z0) < 1e-3


@pytest.mark.parametrize(("make", "error"), [
    (lambda: catalog("cube", mass=True), InvalidParameterError),
    (lambda: catalog("cube", yaw=True), InvalidParameterError),
    (lambda: catalog("cube", condim=True), InvalidParameterError),
    (lambda: catalog(["cube"]), InvalidParameterError),
    (lambda: Tabletop(catalog("cube")), InvalidTypeError),
    (lambda: Tabletop("cube"), InvalidTypeError),
    (lambda: Tabletop([], seed="abc"), InvalidTypeError),
    (lambda: Tabletop([], seed=-1), InvalidTypeError),
    (lambda: Tabletop([], seed=1.5), InvalidTypeError),
    (lambda: Tabletop([], effectors=["r_hand"]), InvalidTypeError),
    (lambda: Tabletop([], effectors={"r_hand": True}), InvalidParameterError),
    (lambda: Tabletop([], drive="soft"), InvalidTypeError),
    (lambda: Tabletop([], viewpoint="above"), InvalidParameterError),
    (lambda: Tabletop([], parks={"r_hand": [1e11, 0, 0]}), InvalidParameterError),
])
def test_bad_world_arguments_raise(make, error) -> None:
    with pytest.raises(error):
        make()


def test_names_of_any_type_give_unknown_name_errors(world) -> None:
    with pytest.raises(UnknownObjectError):
        world.object_position(["cube"])
    with pytest.raises(UnknownObjectError):
        world.object_position(None)
    with pytest.raises(UnknownEffectorError):
        world.move_effector({"r_hand"}, [-0.3, 0.1, 0.0], duration=1.0)
    with pytest.raises(UnknownObjectError):
        world.site_position(3)
    assert isinstance(pmp.errors.UnknownObjectError(["x"], ["cube"]), KeyError)
