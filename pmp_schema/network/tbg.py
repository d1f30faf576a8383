"""The Time Base Generator: the terminal-attractor gain that makes a movement take exactly its duration."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pmp_schema.errors import InvalidParameterError
from pmp_schema.jit import kernel


@kernel
def _profile(s: float | np.ndarray) -> float | np.ndarray:
    """The minimum-jerk profile xi(s) = 10 s^3 - 15 s^4 + 6 s^5 of the normalised time s in [0, 1]."""
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


@kernel
def _profile_rate(s: float | np.ndarray) -> float | np.ndarray:
    """The rate of the profile, d xi / d s = 30 s^2 (1 - s)^2."""
    return 30.0 * s * s * (1.0 - s) ** 2


@dataclass(frozen=True)
class TimeBaseGenerator:
    """Gamma(t) = xi_dot / (alpha - xi), with xi the minimum-jerk profile over the duration.

    With ``alpha = 1`` Gamma diverges at ``t = duration``: a terminal attractor, so that the relaxation
    reaches its equilibrium at ``duration`` and not asymptotically. The relaxation works on a grid of
    ``steps`` intervals and uses the exact integral of Gamma over each one (:meth:`gains`), which stays
    finite except on the last interval, where it is infinite and the step is a Gauss-Newton step.

    Attributes:
        duration: movement time T (s), > 0.
        alpha: 1 for a terminal attractor; > 1 leaves a residual of (alpha - 1) / alpha of the way.

    """

    duration: float = 1.0
    alpha: float = 1.0

    def __post_init__(self) -> None:
        if not np.isfinite(self.duration) or self.duration <= 0:
            raise InvalidParameterError(f"duration must be a positive number of seconds, got {self.duration!r}")
        if not np.isfinite(self.alpha) or self.alpha < 1:
            raise InvalidParameterError(f"alpha must be >= 1, got {self.alpha!r}")

    def xi(self, t: np.ndarray | float) -> np.ndarray:
        """Minimum-jerk profile xi(t) in [0, 1]."""
        return _profile(np.clip(np.asarray(t, dtype=float) / self.duration, 0.0, 1.0))

    def xi_dot(self, t: np.ndarray | float) -> np.ndarray:
        """Time derivative of xi (1/s)."""
        return _profile_rate(np.clip(np.asarray(t, dtype=float) / self.duration, 0.0, 1.0)) / self.duration

    def gamma(self, t: np.ndarray | float) -> np.ndarray:
        """Gamma(t) (1/s); infinite at t = duration when alpha = 1."""
        times = np.asarray(t, dtype=float)
        return gamma_values(times.ravel(), self.duration, self.alpha).reshape(times.shape)

    def grid(self, steps: int) -> np.ndarray:
        """Sample times 0 = t_0 < ... < t_steps = duration (s)."""
        if int(steps) != steps or steps < 1:
            raise InvalidParameterError(f"steps must be a positive integer, got {steps!r}")
        return np.linspace(0.0, self.duration, int(steps) + 1)

    def time_of(self, xi: np.ndarray) -> np.ndarray:
        """Inverse of the profile: the times (s) at which xi takes the given values in [0, 1]."""
        xi = np.asarray(xi, dtype=float)
        if np.any(xi < 0) or np.any(xi > 1):
            raise InvalidParameterError(f"xi must lie in [0, 1], got {xi}")
        lo, hi = np.zeros_like(xi), np.full_like(xi, self.duration)
        for _ in range(60):  # bisection: xi is monotonic, 60 halvings reach machine precision
            mid = 0.5 * (lo + hi)
            below = self.xi(mid) < xi
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        return 0.5 * (lo + hi)

    def geometric_grid(self, steps: int, *, ratio: float) -> np.ndarray:
        """Sample times at which the remaining fraction of the movement, 1 - xi, shrinks by ``ratio``.

        Each interval then removes the same share of the remaining error, and the last (Gauss-Newton)
        interval is short, which is what a stiff terminal attractor needs. The times still follow
        the TBG: t_n = xi^-1(1 - ratio^n), and t_steps = duration.
        """
        if int(steps) != steps or steps < 1:
            raise InvalidParameterError(f"steps must be a positive integer, got {steps!r}")
        if not 0 < ratio < 1:
            raise InvalidParameterError(f"ratio must lie in (0, 1), got {ratio!r}")
        xi = 1.0 - ratio ** np.arange(int(steps) + 1, dtype=float)
        xi[-1] = 1.0
        t = self.time_of(xi)
        t[0], t[-1] = 0.0, self.duration
        return t

    def gains(self, steps: int) -> np.ndarray:
        """Step gains G_n = (xi_{n+1} - xi_n) / (alpha - xi_{n+1}), n = 0 .. steps - 1 (:func:`gate_gain`).

        ``G_n`` is what a linearly implicit Euler step multiplies the elastic flow by; with a
        normalised stiffness it moves the error exactly along the minimum-jerk profile,
        e_{n+1} = e_n (alpha - xi_{n+1}) / (alpha - xi_n).
        """
        times = self.grid(steps).tolist()
        return np.array([gate_gain(t0, t1, self.duration, self.alpha, 0.0, False)
                         for t0, t1 in zip(times[:-1], times[1:], strict=True)])


@kernel
def gamma_values(times: np.ndarray, duration: float, alpha: float) -> np.ndarray:  # pragma: no cover
    """Gamma(t) = xi_dot / (alpha - xi) at each time (s) of a 1-D array (1/s); infinite where xi reaches alpha."""
    out = np.empty(times.shape[0])
    for i in range(times.shape[0]):
        s = min(max(times[i] / duration, 0.0), 1.0)
        # alpha - xi written without the cancellation of 1 - xi near T: 1 - xi = (1 - s)^3 (1 + 3 s + 6 s^2)
        rest = (alpha - 1.0) + (1.0 - s) ** 3 * (1.0 + 3.0 * s + 6.0 * s * s)
        out[i] = _profile_rate(s) / duration / rest if rest > 0.0 else math.inf
    return out


@kernel
def gate_gain(t0: float, t1: float, duration: float, alpha: float, rate: float, integral: bool) -> float:
    """The gain of the implicit step over [t0, t1] (s): see :meth:`Gate.gain` (compiled: the loops call it too)."""
    if rate > 0:
        return rate * (t1 - t0)
    xi0 = _profile(min(max(t0 / duration, 0.0), 1.0))
    xi1 = _profile(min(max(t1 / duration, 0.0), 1.0))
    if alpha <= xi1:
        return math.inf
    if integral:
        return math.log((alpha - xi0) / (alpha - xi1))
    return (xi1 - xi0) / (alpha - xi1)


@dataclass(frozen=True)
class Gate:
    """The gate Gamma(t) of the goals' elastic pull during one relaxation, and its step gains.

    Either the TBG's terminal attractor (``rate == 0``), or a constant gate Gamma = ``rate`` (1/s),
    the right one for a moving attractor whose path sets the timing itself. Scalar arithmetic: it is
    called once per step.

    Attributes:
        duration: movement time T (s).
        alpha: TBG alpha (1: terminal attractor).
        rate: 0 for the TBG, else the constant gate (1/s).
        integral: the step gain is the plain integral of the gate, ln((alpha - xi0) / (alpha - xi1)),
            the implicit Euler step of Eq. 3 in the TBG's own time (first order: for fine grids);
            otherwise dxi / (alpha - xi1), with which a normalised spring follows the minimum-jerk
            profile exactly on any grid.

    """

    duration: float
    alpha: float = 1.0
    rate: float = 0.0
    integral: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "_gains", {})  # the planned grid's gains, computed once per gate

    def xi(self, t: float) -> float:
        """The TBG's minimum-jerk profile at t (s)."""
        return float(_profile(min(max(t / self.duration, 0.0), 1.0)))

    def gain(self, t0: float, t1: float) -> float:
        """The gain G of the implicit step over [t0, t1]: dxi / (alpha - xi1), or the gate's integral.

        With the TBG, ``G`` moves the error of a normalised spring exactly along the minimum-jerk
        profile, e1 = e0 (alpha - xi1) / (alpha - xi0); it is infinite on the interval that ends at T
        when alpha = 1 (a Gauss-Newton step).
        """
        cached = self._gains.get((t0, t1))
        if cached is not None:
            return cached
        gain = gate_gain(t0, t1, self.duration, self.alpha, self.rate, self.integral)
        if len(self._gains) < 4096:
            self._gains[(t0, t1)] = gain
        return gain

    def values(self, times: np.ndarray) -> np.ndarray:
        """Gamma at the given times (1/s); infinite at t = T for a terminal attractor."""
        if self.rate > 0:
            return np.full(len(times), self.rate)
        return gamma_values(np.asarray(times, dtype=float), self.duration, self.alpha)
