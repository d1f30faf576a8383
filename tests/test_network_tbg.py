"""The Time Base Generator: a terminal attractor whose steps follow the minimum-jerk profile."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pmp_schema.errors import InvalidParameterError
from pmp_schema.network import TimeBaseGenerator


@settings(max_examples=40, deadline=None)
@given(st.floats(0.1, 10.0), st.integers(2, 200))
def test_step_gains_move_a_linear_error_along_the_min_jerk_profile(duration: float, steps: int) -> None:
    tbg = TimeBaseGenerator(duration)
    gains = tbg.gains(steps)
    xi = tbg.xi(tbg.grid(steps))
    e = 1.0
    for n, g in enumerate(gains):
        e = 0.0 if np.isinf(g) else e / (1 + g)  # implicit step of e' = -Gamma e with normalised stiffness
        assert e == pytest.approx(1 - xi[n + 1], abs=1e-9)
    assert np.isinf(gains[-1]) and np.all(np.isfinite(gains[:-1]))


def test_gamma_diverges_at_the_end_only() -> None:
    tbg = TimeBaseGenerator(2.0)
    assert np.isfinite(tbg.gamma(1.99)) and np.isinf(tbg.gamma(2.0))
    assert tbg.gamma(0.0) == 0.0


def test_inverse_profile_and_geometric_grid() -> None:
    tbg = TimeBaseGenerator(1.5)
    t = np.array([0.1, 0.7, 1.2])
    np.testing.assert_allclose(tbg.time_of(tbg.xi(t)), t, atol=1e-9)
    grid = tbg.geometric_grid(4, ratio=0.3)
    np.testing.assert_allclose(1 - tbg.xi(grid[:-1]), 0.3 ** np.arange(4), atol=1e-9)
    assert grid[-1] == 1.5


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_duration(bad: float) -> None:
    with pytest.raises(InvalidParameterError, match="duration"):
        TimeBaseGenerator(bad)
