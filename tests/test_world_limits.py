"""The tabletop refuses what it cannot simulate: far targets, endless moves, coarse steps, overhanging objects."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.errors import (
    InvalidParameterError,
    InvalidTargetError,
    InvalidTypeError,
    LimitExceededError,
    PmpError,
    UnknownEffectorError,
    UnknownObjectError,
)
from pmp_schema.world import Tabletop, catalog
from pmp_schema.world.effector import MAX_STEPS, WORKSPACE, EffectorDrive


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


@pytest.mark.parametrize("label", ["force_limit", "stiffness", "damping", "mass"])
def test_the_effector_drive_takes_positive_numbers_only(label) -> None:
    """A bool is no servo gain: True would pass as 1 N/m (or 1 kg) and give a limp effector."""
    with pytest.raises(InvalidTypeError, match=f"effector {label}.*True"):
        EffectorDrive(**{label: True})
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(InvalidParameterError, match=f"effector {label}"):
            EffectorDrive(**{label: bad})
    kept = getattr(EffectorDrive(**{label: 3}), label)
    assert type(kept) is float and kept == 3.0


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


junk = st.one_of(st.none(), st.text(max_size=3), st.booleans(), st.dictionaries(st.text(max_size=2), st.integers()))
any_float = st.floats(allow_nan=True, allow_infinity=True)


def _pick(data, bad, name, good, wrong):
    return data.draw(wrong if bad == name else good, label=name)


@settings(max_examples=40, deadline=None)
@given(data=st.data(), bad=st.sampled_from([None, None, None, "path", "duration", "hold", "name"]))
def test_a_move_raises_a_pmp_error_for_a_bad_argument_and_leaves_a_finite_world_otherwise(data, bad) -> None:
    world = Tabletop([catalog("cube", position=(-0.30, 0.0))])
    here = world.effector_position("r_hand")
    path = _pick(data, bad, "path", st.lists(st.tuples(*[st.floats(-0.3, 0.3)] * 3), min_size=1, max_size=4).map(
        lambda offsets: here + np.array(offsets)), st.one_of(
        st.lists(st.tuples(any_float, any_float, any_float), min_size=1, max_size=3).filter(
            lambda p: not np.all(np.isfinite(p))), st.tuples(*[st.floats(11.0, 1e12)] * 3), junk))
    kwargs = dict(duration=_pick(data, bad, "duration", st.floats(0.01, 0.3), st.one_of(
                      st.sampled_from([0.0, -1.0, np.nan, 1e7]), junk)),
                  hold=_pick(data, bad, "hold", st.floats(0.0, 0.2), st.one_of(st.sampled_from([-1.0, np.inf, 1e7]),
                                                                              junk.filter(lambda v: v is not None))))
    name = _pick(data, bad, "name", st.just("r_hand"), st.sampled_from(["l_foot", "", "R_HAND"]))
    if bad is not None:
        with pytest.raises(PmpError):
            world.move_effector(name, path, **kwargs)
        return
    r = world.move_effector(name, path, **kwargs)
    assert np.all(np.isfinite(r.final_position)) and np.isfinite(r.max_contact_force)
    assert np.all(np.isfinite(world.data.qpos)) and np.all(np.isfinite(world.data.qvel))
    assert world.object_position("cube")[2] > world.table.height  # nothing fell through the table


@settings(max_examples=40, deadline=None)
@given(data=st.data(), bad=st.sampled_from([None, None, None, "kind", "position", "mass", "seed", "timestep"]))
def test_a_world_is_built_sound_or_refused_with_a_pmp_error(data, bad) -> None:
    kind = _pick(data, bad, "kind", st.sampled_from(["cube", "ball", "heavy_box", "face", "body", "cylinder"]),
                 st.one_of(st.sampled_from(["sphere", "Cube", ""]), junk))
    position = _pick(data, bad, "position", st.tuples(st.floats(-0.40, -0.20), st.floats(-0.25, 0.25)),
                     st.one_of(st.tuples(st.floats(-0.6, 0.0), st.floats(0.41, 2.0)),
                               st.tuples(any_float, any_float).filter(lambda p: not np.all(np.isfinite(p))),
                               junk.filter(lambda v: v is not None)))
    mass = _pick(data, bad, "mass", st.floats(1e-2, 10.0), st.one_of(st.sampled_from([0.0, -1.0, np.nan, np.inf]),
                                                                      junk))
    seed = _pick(data, bad, "seed", st.integers(0, 5), st.one_of(st.integers(max_value=-1), st.floats(), junk))
    timestep = _pick(data, bad, "timestep", st.floats(5e-4, 0.005), st.one_of(st.floats(0.0101, 1e3),
                                                                               st.sampled_from([0.0, -1e-3]), junk))
    if bad is not None:
        with pytest.raises(PmpError):
            Tabletop([catalog(kind, position=position, mass=mass)], seed=seed, timestep=timestep)
        return
    world = Tabletop([catalog(kind, position=position, mass=mass)], seed=seed, timestep=timestep)
    name = world.objects[0]
    world.settle(0.3)
    assert world.object_position(name)[2] > world.table.height  # it stands on the table
    assert np.all(np.isfinite(world.data.qpos))
