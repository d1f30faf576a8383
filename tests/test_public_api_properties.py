"""The public API driven with bad and extreme values: only PmpError escapes, and every result is sound.

A result is sound when it holds no NaN or inf, keeps every joint inside its limits at every sample
and says ``reached`` exactly when every residual is within the tolerance.
"""

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.errors import InvalidParameterError, InvalidTargetError, PmpError
from pmp_schema.fields import JointRange, Obstacle, Posture
from pmp_schema.network.settings import RelaxationSettings
from pmp_schema.reasoning.goals import Assemble, Grasp, Push, Reach
from pmp_schema.testing import assert_within_limits

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
NAMES = ["r_hand", "l_hand", "r_foot", "no_hand", "", "r_elbow_1", "torso_1"]
junk = st.one_of(st.none(), st.text(max_size=3), st.booleans(), st.dictionaries(st.text(max_size=2), st.integers()))
any_float = st.floats(allow_nan=True, allow_infinity=True)
good_point = st.one_of(st.tuples(*[st.floats(-1.0, 1.0)] * 3),  # in and out of reach
                       st.tuples(*[st.floats(-1e3, 1e3)] * 3))  # far away
bad_point = st.one_of(st.tuples(any_float, any_float, any_float).filter(lambda p: not np.all(np.isfinite(p))),
                      st.lists(st.floats(-1, 1), max_size=5).filter(lambda p: len(p) != 3), junk)
good_duration = st.floats(1e-3, 3.0)
bad_duration = st.one_of(st.sampled_from([0.0, -1.0, 1e-9, 1e12, np.nan, np.inf]), junk)
good_fields = st.lists(st.one_of(
    st.builds(lambda c, r, links: Obstacle.sphere(c, r, links=links), st.tuples(*[st.floats(-0.5, 0.5)] * 3),
              st.floats(0.005, 0.1), st.lists(st.sampled_from(["r_elbow_1", "l_elbow_1"]), max_size=2).map(tuple)),
    st.builds(Posture, st.none(), st.floats(0, 5)),
    st.just(JointRange(margin=0.05)),
), max_size=3)
bad_fields = st.one_of(
    st.lists(st.sampled_from(["r_foot_x", "no_hand", ""]), min_size=1, max_size=2).map(
        lambda links: [Obstacle.sphere([0, 0, 0], 0.05, links=tuple(links))]),
    st.lists(junk, min_size=1, max_size=2), junk)


def configurations(body, *, good: bool):
    if good:
        inside = st.tuples(*[st.floats(float(lo), float(hi)) for lo, hi in zip(body.lower, body.upper, strict=True)])
        return st.one_of(st.none(), inside.map(np.array))
    return st.one_of(st.lists(any_float, min_size=body.nq, max_size=body.nq).filter(
        lambda q: not np.all((np.array(q) >= body.lower) & (np.array(q) <= body.upper))),
        st.lists(st.floats(-1, 1), max_size=4), st.text(min_size=1, max_size=3))


def assert_finite(r) -> None:
    """Every array and number of the rollout is finite, but the gate at t = T of a terminal attractor (+inf)."""
    for f in dataclasses.fields(r):
        value = getattr(r, f.name)
        for key, v in (value.items() if isinstance(value, dict) else [(None, value)]):
            if f.name == "gate":  # documented: infinite at t = T for a terminal attractor, finite elsewhere
                assert np.all(np.isfinite(v[:-1])) and np.all(v >= 0) and not np.isnan(v[-1]), v
            elif isinstance(v, np.ndarray | float):
                assert np.all(np.isfinite(v)), (f.name, key)


def assert_sound(r, body) -> None:
    assert_within_limits(r, body)
    assert_finite(r)
    assert r.reached == all(e <= r.tolerance for e in r.error.values())


@pytest.fixture(scope="module")
def schema(icub) -> pmp.BodySchema:
    return pmp.BodySchema(icub, effectors=["r_hand", "l_hand"])


def _draw(data, bad: str | None, name: str, good, wrong):
    return data.draw(wrong if bad == name else good, label=name)


@SETTINGS
@given(data=st.data(), bad=st.sampled_from([None, None, None, "targets", "q0", "duration", "fields", "retries"]))
def test_reach_raises_a_pmp_error_for_a_bad_argument_and_is_sound_otherwise(schema, icub, data, bad) -> None:
    targets = _draw(data, bad, "targets", st.dictionaries(st.sampled_from(["r_hand", "l_hand"]), good_point,
                                                          min_size=1, max_size=2),
                    st.one_of(st.dictionaries(st.sampled_from(NAMES[2:]), good_point, min_size=1, max_size=1),
                              st.dictionaries(st.just("r_hand"), bad_point, min_size=1), junk))
    kwargs = dict(q0=_draw(data, bad, "q0", configurations(icub, good=True), configurations(icub, good=False)),
                  duration=_draw(data, bad, "duration", good_duration, bad_duration),
                  fields=_draw(data, bad, "fields", good_fields, bad_fields),
                  retries=_draw(data, bad, "retries", st.one_of(st.none(), st.integers(0, 3)),
                                st.one_of(st.integers(-3, -1), st.integers(4, 10**6),
                                          junk.filter(lambda v: v is not None))),
                  mode=data.draw(st.sampled_from(["covert", "overt"])))
    if bad is None:
        assert_sound(schema.reach(targets, **kwargs), icub)
    else:
        with pytest.raises(PmpError):
            schema.reach(targets, **kwargs)


@SETTINGS
@given(data=st.data(), bad=st.sampled_from([None, None, "path", "q0", "duration", "settings"]))
def test_follow_raises_a_pmp_error_for_a_bad_argument_and_is_sound_otherwise(schema, icub, data, bad) -> None:
    path = _draw(data, bad, "path", st.lists(st.tuples(*[st.floats(-0.6, 0.6)] * 3), min_size=2, max_size=4).map(
        np.array), st.one_of(bad_point, st.lists(st.tuples(*[st.floats(-1, 1)] * 3), max_size=1)))
    rates = st.one_of(st.just(0.0), st.floats(1e-3, 1e3))
    settings_ = _draw(data, bad, "settings", st.one_of(st.none(), st.builds(
        RelaxationSettings, steps=st.integers(1, 60), tracking_rate=rates)), junk.filter(lambda v: v is not None))
    kwargs = dict(q0=_draw(data, bad, "q0", configurations(icub, good=True), configurations(icub, good=False)),
                  duration=_draw(data, bad, "duration", good_duration, bad_duration), settings=settings_)
    effector = data.draw(st.sampled_from(["r_hand", "l_hand"]))
    if bad is None:
        r = schema.follow({effector: path}, **kwargs)
        assert_within_limits(r, icub)
        assert_finite(r)
    else:
        with pytest.raises(PmpError):
            schema.follow({effector: path}, **kwargs)


@SETTINGS
@given(data=st.data())
def test_forward_and_construction_with_any_input(icub, schema, data) -> None:
    try:
        x = schema.forward(data.draw(st.one_of(configurations(icub, good=True), configurations(icub, good=False))))
    except PmpError:
        pass
    else:
        assert all(np.all(np.isfinite(p)) for p in x.values())
    effectors = data.draw(st.one_of(st.lists(st.sampled_from(NAMES), max_size=3), st.sampled_from(NAMES), junk))
    try:
        s = pmp.BodySchema(icub, effectors=effectors, posture_stiffness=data.draw(st.one_of(any_float, junk)),
                           admittance=data.draw(st.one_of(st.none(), st.dictionaries(
                               st.sampled_from(["waist", "right_arm", "neck"]), st.one_of(any_float, junk)), junk)))
    except PmpError:
        return
    assert set(s.effectors) <= {"r_hand", "l_hand", "r_elbow_1", "torso_1"}


@pytest.mark.parametrize("far", [1e200, 1e307])
def test_a_huge_target_is_not_reached_with_a_finite_residual(schema, icub, far) -> None:
    r = schema.reach({"r_hand": [far, 0.0, 0.0]})
    assert not r.reached
    assert_sound(r, icub)
    assert r.error["r_hand"] == pytest.approx(far, rel=1e-12)  # the true distance, not the limited pull


def test_a_target_whose_distance_overflows_is_refused(schema) -> None:
    with pytest.raises(InvalidTargetError, match="too far"):
        schema.reach({"r_hand": [1.7e308, -1.7e308, 1.7e308]})
    with pytest.raises(InvalidTargetError, match="too far"):
        schema.follow({"r_hand": [[0.0, 0.0, 0.0], [1.7e308, 1.7e308, 0.0]]})


@pytest.mark.parametrize(("make", "error"), [
    (lambda: Reach({"x": 1}), InvalidTargetError),
    (lambda: Reach([0.1, 0.2]), InvalidTargetError),
    (lambda: Reach("cube", effector=3), InvalidParameterError),
    (lambda: Push("cube", to="ab"), InvalidTargetError),
    (lambda: Push("cube", to=(0.1, np.nan)), InvalidTargetError),
    (lambda: Grasp("cube", effector=["r_hand"]), InvalidParameterError),
    (lambda: Assemble("face", into="body", helpers="l_hand"), InvalidParameterError),
    (lambda: Assemble("face", into="body", helpers=[3]), InvalidParameterError),
    (lambda: Assemble("face", into="body", effector=3), InvalidParameterError),
])
def test_bad_goals_raise(make, error) -> None:
    with pytest.raises(error):
        make()


def test_a_list_of_helpers_is_kept_whole() -> None:
    assert Assemble("face", into="body", helpers=["l_hand"]).helpers == ("l_hand",)
    assert Reach((0.1, 0.2, 0.3)).target == (0.1, 0.2, 0.3)


@pytest.mark.parametrize("kwargs", [dict(pushes="3"), dict(pushes=0), dict(pushes=10**6), dict(pushes=2.5)])
def test_bad_exploration_counts_raise_before_anything_moves(schema, kwargs) -> None:
    from pmp_schema.actions import PushingNetwork
    from pmp_schema.concepts import ConceptNetwork

    world = pmp.world.Tabletop([pmp.world.catalog("cube", position=(-0.30, 0.10))])
    t0 = world.time
    with pytest.raises(InvalidParameterError, match="pushes"):
        PushingNetwork(ConceptNetwork(seed=0)).explore(world, schema, "cube", **kwargs)
    assert world.time == t0


@pytest.mark.parametrize("kwargs", [dict(max_rounds="40"), dict(max_rounds=0), dict(max_rounds=10**9),
                                    dict(units_per_round=np.nan), dict(tolerance=-1.0), dict(tolerance="1 cm")])
def test_bad_push_arguments_raise_before_anything_moves(schema, kwargs) -> None:
    from pmp_schema.actions import PushingNetwork
    from pmp_schema.concepts import ConceptNetwork

    world = pmp.world.Tabletop([pmp.world.catalog("cube", position=(-0.30, 0.10))])
    t0 = world.time
    with pytest.raises(InvalidParameterError):
        PushingNetwork(ConceptNetwork(seed=0)).push(world, schema, "cube", (-0.30, 0.0), **kwargs)
    assert world.time == t0
