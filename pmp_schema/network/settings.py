"""How a relaxation integrates the flow: its settings and the TBG schedule they give."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from pmp_schema.errors import InvalidParameterError
from pmp_schema.network.links import Stiffness
from pmp_schema.network.tbg import TimeBaseGenerator


@dataclass(frozen=True)
class RelaxationSettings:
    """How one relaxation integrates the flow.

    Attributes:
        steps: intervals of the TBG grid (the rollout has steps + 1 samples).
        ratio: 0 for samples uniform in time; in (0, 1) for the geometric grid of
            :meth:`TimeBaseGenerator.geometric_grid` (each interval leaves ``ratio`` of the error).
        tracking_rate: 0 to gate the goals by the TBG (reaching); > 0 (1/s) for a constant gate
            Gamma, the right one for a moving attractor whose path sets the timing itself.
        fade_intrinsic: scale the torque fields by 1 - xi(t), so that they hand over to the goal as
            the movement ends: the null-space posture pull otherwise keeps the joints, and through
            the chain's curvature the effector, moving until the last sample.
        stiffness: the effectors' stiffness (normalised: straight, bell-shaped movements).
        alpha: TBG alpha (1: terminal attractor).
        terminal_iterations: extra Gauss-Newton relaxations at t = T, folded into the last sample,
            while the residual is above ``tolerance`` (the terminal attractor holding on).
        tolerance: residual (m) below which a target counts as reached.
        limit_passes: how often a step is re-solved after stopping joints at their limits.
        nonlinearity: step control (point goals): an interval whose outcome misses its own linear
            prediction by more than this fraction of the predicted motion is halved; 0 disables it.
        max_splits: at most this many halvings per relaxation.

    """

    steps: int = 10
    ratio: float = 0.0
    tracking_rate: float = 0.0
    fade_intrinsic: bool = False
    stiffness: Stiffness = Stiffness()
    alpha: float = 1.0
    terminal_iterations: int = 6
    tolerance: float = 1e-3
    limit_passes: int = 4
    nonlinearity: float = 0.0
    max_splits: int = 12

    def __post_init__(self) -> None:
        if int(self.steps) != self.steps or self.steps < 1:
            raise InvalidParameterError(f"steps must be a positive integer, got {self.steps!r}")
        if not (self.ratio == 0 or 0 < self.ratio < 1):
            raise InvalidParameterError(f"ratio must be 0 or in (0, 1), got {self.ratio!r}")
        if not np.isfinite(self.tracking_rate) or self.tracking_rate < 0:
            raise InvalidParameterError(f"tracking_rate must be >= 0 (1/s), got {self.tracking_rate!r}")
        if not np.isfinite(self.tolerance) or self.tolerance <= 0:
            raise InvalidParameterError(f"tolerance must be > 0 m, got {self.tolerance!r}")


@functools.lru_cache(maxsize=64)
def schedule(duration: float, st: RelaxationSettings) -> tuple[np.ndarray, list[float], list[float]]:
    """Sample times, step gains G_n, and the intrinsic fields' step h_n (faded if asked) of a grid."""
    tbg = TimeBaseGenerator(duration, st.alpha)
    times = tbg.grid(st.steps) if st.ratio == 0 else tbg.geometric_grid(st.steps, ratio=st.ratio)
    h = np.diff(times)
    if st.tracking_rate > 0:  # a moving attractor: a constant gate instead of the terminal TBG
        gains = (st.tracking_rate * h).tolist()
    else:
        gains = tbg.gains_at(times).tolist()
    fade = 1.0 - tbg.xi(times[:-1]) if st.fade_intrinsic else np.ones(len(h))
    return times, gains, (h * fade).tolist()
