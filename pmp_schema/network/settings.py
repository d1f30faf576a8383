"""How a relaxation integrates the flow: its settings, the grid and the gate they give."""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from pmp_schema.errors import InvalidParameterError, InvalidTypeError
from pmp_schema.network.links import Stiffness
from pmp_schema.network.tbg import Gate, TimeBaseGenerator


@dataclass(frozen=True)
class RelaxationSettings:
    """How one relaxation integrates the flow.

    Attributes:
        steps: intervals of the planned TBG grid (the rollout has at least steps + 1 samples).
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
            while a residual is above 0.9 of its tolerance (the terminal attractor holding on), up to
            one that moves no joint by more than ``kernels.STALL`` of the error (the joints on their
            limits leave no way down it).
        position_tolerance: distance (m) below which a position target counts as reached (read
            also as ``tolerance``).
        angle_tolerance: angle (rad) below which a wrist goal (a target rotation, or an axis
            along a direction) counts as reached, when the goal does not set its own.
        limit_passes: how often a step is re-solved after stopping joints at their limits.
        nonlinearity: step control: an interval whose outcome misses its own linear prediction by
            more than this fraction of the predicted motion is halved; 0 disables it.
        max_splits: at most this many halvings per relaxation.
        gate_integral: step gains are the plain integral of the TBG gate (the implicit Euler step of
            Eq. 3, first order, for fine grids: ``mode="paper"``) instead of dxi / (alpha - xi1) (with
            which a normalised spring follows the minimum-jerk profile exactly on any grid).
        max_gain: accuracy control: an interval whose gate integral G exceeds this is halved (down to
            1e-4 of the duration), so that the flow, not the step, decides the path near t = T where
            the gate diverges; 0 disables it. The halvings count against ``max_splits``.
        long_way: full target rotations that start more than a quarter turn away are turned the
            long way round (:func:`pmp_schema.network.rotations.long_way_into`): where the short
            way runs a wrist into its joint limits, the other way may not (a retry's change).
        levenberg: damping of the Gauss-Newton steps (the interval that ends at T and the terminal
            hold) that grows with the error, as in Levenberg-Marquardt (Sugihara's damping): their
            step matrix is J A J^T + (GN_DAMPING + levenberg |e|^2) I, with e the stacked task error
            (m, weighted rad), so that a step from far (a metre or a radian off) is a short one
            instead of a jump that runs the joints into their limits; near the goal it is
            Gauss-Newton's. 0: plain Gauss-Newton (a pose retry's change).

    """

    steps: int = 10
    ratio: float = 0.0
    tracking_rate: float = 0.0
    fade_intrinsic: bool = False
    stiffness: Stiffness = Stiffness()
    alpha: float = 1.0
    terminal_iterations: int = 6
    position_tolerance: float = 1e-3
    angle_tolerance: float = 1e-2
    limit_passes: int = 4
    nonlinearity: float = 0.0
    max_splits: int = 12
    gate_integral: bool = False
    max_gain: float = 0.0
    long_way: bool = False
    levenberg: float = 0.0

    def __post_init__(self) -> None:
        for name in ("steps", "terminal_iterations", "limit_passes", "max_splits"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer):
                raise InvalidTypeError(f"{name} must be an integer, got {value!r}")
            if value < (name == "steps"):
                raise InvalidParameterError(f"{name} must be an integer >= {int(name == 'steps')}, got {value!r}")
        if self.steps > 1_000_000:
            raise InvalidParameterError(f"steps must be at most 1000000, got {self.steps!r}")
        for name in ("ratio", "tracking_rate", "alpha", "position_tolerance", "angle_tolerance", "nonlinearity",
                     "max_gain", "levenberg"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
                raise InvalidTypeError(f"{name} must be a number, got {value!r}")
            if not np.isfinite(value):
                raise InvalidParameterError(f"{name} must be a finite number, got {value!r}")
        if not (self.ratio == 0 or 0 < self.ratio < 1):
            raise InvalidParameterError(f"ratio must be 0 or in (0, 1), got {self.ratio!r}")
        if self.tracking_rate < 0 or 0 < self.tracking_rate < 1e-9:
            raise InvalidParameterError(f"tracking_rate must be 0 (the TBG) or >= 1e-9 1/s, got {self.tracking_rate!r}")
        if self.position_tolerance <= 0:
            raise InvalidParameterError(f"position_tolerance must be > 0 m, got {self.position_tolerance!r}")
        if self.angle_tolerance <= 0:
            raise InvalidParameterError(f"angle_tolerance must be > 0 rad, got {self.angle_tolerance!r}")
        if self.alpha < 1:
            raise InvalidParameterError(f"alpha must be >= 1, got {self.alpha!r}")
        if self.nonlinearity < 0 or self.max_gain < 0:
            raise InvalidParameterError(f"nonlinearity and max_gain must be >= 0, got {self.nonlinearity!r}, "
                                        f"{self.max_gain!r}")
        if self.levenberg < 0:
            raise InvalidParameterError(f"levenberg must be >= 0, got {self.levenberg!r}")
        if not isinstance(self.long_way, bool | np.bool_):
            raise InvalidTypeError(f"long_way must be a bool, got {self.long_way!r}")
        if not isinstance(self.stiffness, Stiffness):
            raise InvalidTypeError(f"stiffness must be a pmp.network.Stiffness, got {self.stiffness!r}")

    def __hash__(self) -> int:
        # settings key the prepared plans and the compiled settings arrays of every reach: hashed once
        cached = self.__dict__.get("_hash")
        if cached is None:
            cached = hash(tuple([getattr(self, f.name) for f in dataclasses.fields(self)]))
            object.__setattr__(self, "_hash", cached)
        return cached

    @property
    def tolerance(self) -> float:
        """The position tolerance (m): ``position_tolerance``, by its earlier name."""
        return self.position_tolerance

    def gate(self, duration: float) -> Gate:
        """The gate of the goals over a movement of ``duration`` (s)."""
        return _gate(float(duration), self.alpha, self.tracking_rate, bool(self.gate_integral))

    def grid(self, duration: float) -> np.ndarray:
        """The planned sample times (s), from 0 to ``duration``."""
        return _grid(float(duration), self.steps, self.ratio)


@functools.lru_cache(maxsize=64)
def _gate(duration: float, alpha: float, rate: float, integral: bool) -> Gate:
    return Gate(duration, alpha, rate, integral)


@functools.lru_cache(maxsize=64)
def _grid(duration: float, steps: int, ratio: float) -> np.ndarray:
    tbg = TimeBaseGenerator(duration)
    times = tbg.grid(steps) if ratio == 0 else tbg.geometric_grid(steps, ratio=ratio)
    times.setflags(write=False)
    return times
