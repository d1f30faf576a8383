"""The bell-shaped-and-straight criterion, on movements whose shape is known by construction."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.errors import InvalidParameterError, UnknownFrameError
from pmp_schema.network.shape import PATH_TOLERANCE, SPEED_TOLERANCE, minimum_jerk_speed, movement_shape, shape_of


def _min_jerk(start: np.ndarray, goal: np.ndarray, t: np.ndarray) -> np.ndarray:
    s = t / t[-1]
    return start + np.outer(10 * s**3 - 15 * s**4 + 6 * s**5, goal - start)


vectors = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).map(np.array)


@settings(max_examples=40, deadline=None)
@given(start=vectors, step=vectors, duration=st.floats(0.2, 5.0), samples=st.integers(15, 400))
def test_a_straight_minimum_jerk_movement_passes_on_any_grid(start, step, duration, samples) -> None:
    if np.linalg.norm(step) < 1e-3:
        step = np.array([0.1, 0.0, 0.0])
    t = np.linspace(0.0, duration, samples)
    shape = shape_of(t, _min_jerk(start, start + step, t), start + step)
    assert shape.ok and shape.speed_rms < 0.02 and shape.path_deviation < 1e-9
    assert shape.chord == pytest.approx(np.linalg.norm(step))


def test_the_normalised_profile_peaks_at_one_mid_movement() -> None:
    s = np.linspace(0.0, 1.0, 1001)
    v = minimum_jerk_speed(s)
    assert v.max() == pytest.approx(1.0) and s[np.argmax(v)] == pytest.approx(0.5)
    # the speed of the position profile, over its peak
    x = 10 * s**3 - 15 * s**4 + 6 * s**5
    speed = np.diff(x) / np.diff(s)
    np.testing.assert_allclose(speed / speed.max(), minimum_jerk_speed(0.5 * (s[1:] + s[:-1])), atol=1e-5)


def test_a_curved_path_with_a_bell_shaped_speed_fails_on_the_path_alone() -> None:
    t = np.linspace(0.0, 1.0, 101)
    s = 10 * (t**3) - 15 * t**4 + 6 * t**5
    radius = 0.2  # a half circle from (-r, 0) to (r, 0): 50 % of its chord off it, at the same speed profile
    x = np.stack([-radius * np.cos(np.pi * s), radius * np.sin(np.pi * s), np.zeros_like(s)], axis=1)
    shape = shape_of(t, x, np.array([radius, 0.0, 0.0]))
    assert shape.bell_shaped and not shape.straight and not shape.ok
    assert shape.path_deviation == pytest.approx(0.5, abs=1e-3)


def test_a_double_peaked_speed_fails_on_the_speed() -> None:
    t = np.linspace(0.0, 1.0, 101)
    half = 10 * (2 * t % 1) ** 3 - 15 * (2 * t % 1) ** 4 + 6 * (2 * t % 1) ** 5
    s = np.where(t < 0.5, 0.5 * half, 0.5 + 0.5 * half)  # two sub-movements, each minimum jerk
    s[-1] = 1.0
    x = np.outer(s, [0.3, 0.0, 0.0])
    shape = shape_of(t, x, np.array([0.3, 0.0, 0.0]))
    assert shape.straight and not shape.bell_shaped and shape.speed_rms > 3 * SPEED_TOLERANCE


def test_one_interval_twice_as_fast_fails_on_the_speed() -> None:
    t = np.linspace(0.0, 1.0, 101)
    x = _min_jerk(np.zeros(3), np.array([0.3, 0.0, 0.0]), t)
    v = np.diff(x[:, 0])
    v[50] *= 2.0  # one sample's jump along the line, the rest of the movement shortened to the same goal
    v *= 0.3 / v.sum()
    x[1:, 0] = np.cumsum(v)
    shape = shape_of(t, x, np.array([0.3, 0.0, 0.0]))
    assert shape.straight and not shape.bell_shaped


def test_an_overshoot_past_the_goal_counts_as_leaving_the_chord() -> None:
    t = np.linspace(0.0, 1.0, 101)
    x = _min_jerk(np.zeros(3), np.array([0.33, 0.0, 0.0]), t)
    x[-1] = [0.3, 0.0, 0.0]
    shape = shape_of(t, x, np.array([0.3, 0.0, 0.0]))
    assert shape.path_deviation == pytest.approx(0.1, abs=1e-3) and shape.path_deviation > PATH_TOLERANCE


def test_a_movement_that_never_moves_is_neither() -> None:
    t = np.linspace(0.0, 1.0, 11)
    shape = shape_of(t, np.zeros((11, 3)), np.array([0.1, 0.0, 0.0]))
    assert not shape.bell_shaped and not shape.straight and shape.speed_rms == np.inf


@pytest.mark.parametrize(("t", "x", "goal"), [
    (np.linspace(0, 1, 2), np.zeros((2, 3)), np.zeros(3)),  # too few samples
    (np.linspace(0, 1, 5), np.zeros((4, 3)), np.zeros(3)),  # shapes disagree
    (np.linspace(0, 1, 5), np.zeros((5, 3)), np.zeros(2)),
    (np.array([0.0, 0.5, 0.5, 1.0]), np.zeros((4, 3)), np.zeros(3)),  # times not increasing
    (np.linspace(0, 1, 4), np.full((4, 3), np.nan), np.zeros(3)),
])
def test_bad_arrays_are_refused(t, x, goal) -> None:
    with pytest.raises(InvalidParameterError):
        shape_of(t, x, goal)


def test_overt_reach_in_free_space_passes_and_the_paper_modes_curved_one_fails(icub) -> None:
    schema = pmp.BodySchema(icub, effectors=["r_hand"])
    start = schema.forward(icub.neutral())["r_hand"]
    target = start + np.array([0.05, 0.12, 0.10])  # curved by the paper's constant spring (test_network_paper_mode)
    overt = movement_shape(schema.reach({"r_hand": target}, mode="overt"))
    paper = movement_shape(schema.reach({"r_hand": target}, mode="paper"), "r_hand")
    assert overt.ok and overt.speed_rms < 0.05
    assert not paper.straight
    with pytest.raises(UnknownFrameError):
        movement_shape(schema.reach({"r_hand": target}), "l_hand")
