"""Force fields that superpose in the body schema: goals (attractors) and intrinsic constraints.

A field is one of two kinds:
  * a *goal* of an effector (:class:`PointAttractor`, :class:`VirtualTrajectory`): an elastic pull
    towards a target position, timed by the Time Base Generator and integrated implicitly;
  * a *torque field* (:class:`Posture`, :class:`JointRange`, and the extrinsic constraints of
    ``pmp_schema.network.constraints``): a torque on the joints at the current posture, not gated by
    the TBG, so it keeps acting at the end of the movement (where the gate is infinite).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from pmp_schema.errors import InvalidParameterError, InvalidTargetError


def as_point(value: object, *, what: str) -> np.ndarray:
    """A finite 3-vector, or :class:`InvalidTargetError` naming ``what`` and the bad value."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidTargetError(f"{what} must be a 3-vector (m), got {value!r}") from exc
    if arr.shape != (3,):
        raise InvalidTargetError(f"{what} must be a 3-vector (m), got shape {arr.shape}: {value!r}")
    if not np.all(np.isfinite(arr)):
        raise InvalidTargetError(f"{what} must be finite, got {arr.tolist()}")
    return arr


class FieldContext:
    """What a torque field may read at one sample (one object per relaxation, updated per sample).

    Attributes:
        q: the configuration (rad).
        t: time (s).
        model: the Pinocchio model; ``data`` holds joint Jacobians and frame placements at ``q``.
        data: the Pinocchio data.
        lower: joint lower limits (rad).
        upper: joint upper limits (rad).
        columns: indices of the joints the network moves.
        effectors: the network's effector frames.

    """

    __slots__ = ("columns", "data", "effectors", "lower", "model", "q", "t", "upper")

    def __init__(
        self, q: np.ndarray, t: float, model: object, data: object, lower: np.ndarray, upper: np.ndarray,
        columns: np.ndarray, effectors: tuple[str, ...] = (),
    ) -> None:
        self.q, self.t, self.model, self.data = q, t, model, data
        self.lower, self.upper, self.columns, self.effectors = lower, upper, columns, effectors


class TorqueField:
    """Base of the fields that add a joint torque (N m) at the current posture."""

    @property
    def is_null(self) -> bool:
        """True when the field adds no torque anywhere (the relaxation then skips it)."""
        return False

    def linear(self, ctx: FieldContext) -> tuple[np.ndarray, np.ndarray] | None:
        """(b, k) when the torque is b - k * q with constant b and diagonal k, else None.

        The relaxation sums linear fields once per run instead of calling them at every sample.
        """
        return None

    def torque(self, ctx: FieldContext) -> np.ndarray:
        """Torque on every body joint (N m), shape (nq,)."""
        raise NotImplementedError


@dataclass(frozen=True)
class PointAttractor:
    """A fixed target for one effector: the reaching goal.

    Attributes:
        effector: the effector frame.
        target: target position in the root frame (m).

    """

    effector: str
    target: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "target", as_point(self.target, what=f"target of {self.effector!r}"))

    def position(self, t: float) -> np.ndarray:
        """The attractor's position at time t (m): fixed."""
        return self.target


@dataclass(frozen=True)
class VirtualTrajectory:
    """A moving attractor (an "attracting wave"): the effector is pulled along a path.

    Attributes:
        effector: the effector frame.
        path: an (N, 3) array of points (m) traversed at uniform speed over ``duration``, or a
            function of time t (s) returning a 3-vector (m).
        duration: time over which an array path is traversed (s).

    """

    effector: str
    path: np.ndarray | Callable[[float], object]
    duration: float = 1.0
    _points: np.ndarray = field(init=False, repr=False, default_factory=lambda: np.zeros((0, 3)))

    def __post_init__(self) -> None:
        if not np.isfinite(self.duration) or self.duration <= 0:
            raise InvalidParameterError(f"duration must be > 0 s, got {self.duration!r}")
        if callable(self.path):
            as_point(self.path(0.0), what=f"path of {self.effector!r} at t=0")
            return
        try:
            pts = np.asarray(self.path, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidTargetError(f"path of {self.effector!r} must be an (N, 3) array, got {self.path!r}") from exc
        if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2:
            raise InvalidTargetError(f"path of {self.effector!r} must be an (N >= 2, 3) array, got shape {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise InvalidTargetError(f"path of {self.effector!r} must be finite")
        object.__setattr__(self, "_points", pts)

    def position(self, t: float) -> np.ndarray:
        """The attractor's position at time t (m)."""
        if callable(self.path):
            return as_point(self.path(float(t)), what=f"path of {self.effector!r} at t={t:.4g}")
        s = np.clip(t / self.duration, 0.0, 1.0) * (len(self._points) - 1)
        i = min(int(s), len(self._points) - 2)
        return self._points[i] + (s - i) * (self._points[i + 1] - self._points[i])


@dataclass(frozen=True)
class Posture(TorqueField):
    """Intrinsic pull towards a reference posture: tau = stiffness (q_ref - q).

    In a redundant chain the goal's implicit step leaves only the null-space share of this pull, so
    it shapes the posture without fighting the effector.

    Attributes:
        q_ref: reference posture (rad), one value per body joint; ``None`` means mid-range.
        stiffness: N m/rad, >= 0.

    """

    q_ref: np.ndarray | None = None
    stiffness: float = 1.0

    def __post_init__(self) -> None:
        if not np.isfinite(self.stiffness) or self.stiffness < 0:
            raise InvalidParameterError(f"posture stiffness must be >= 0, got {self.stiffness!r}")
        if self.q_ref is not None:
            ref = np.asarray(self.q_ref, dtype=float)
            if ref.ndim != 1 or not np.all(np.isfinite(ref)):
                raise InvalidParameterError(f"posture q_ref must be a finite vector, got {self.q_ref!r}")
            object.__setattr__(self, "q_ref", ref)

    @property
    def is_null(self) -> bool:
        """No torque at zero stiffness."""
        return self.stiffness == 0

    def torque(self, ctx: FieldContext) -> np.ndarray:
        """The pull stiffness (q_ref - q) (N m)."""
        b, k = self.linear(ctx)
        return b - k * ctx.q

    def linear(self, ctx: FieldContext) -> tuple[np.ndarray, np.ndarray]:
        """The posture pull is linear: b = stiffness q_ref, k = stiffness."""
        ref = 0.5 * (ctx.lower + ctx.upper) if self.q_ref is None else self.q_ref
        if ref.shape != ctx.q.shape:
            raise InvalidParameterError(f"posture q_ref must have shape {ctx.q.shape}, got {ref.shape}")
        return self.stiffness * ref, np.full(ref.shape, self.stiffness)


@dataclass(frozen=True)
class JointRange(TorqueField):
    """Intrinsic field that keeps joints inside their range.

    Two parts: in the relaxation, an admittance that drops to zero for a joint pressed against its
    limit, so that the rest of the chain takes over the motion instead of the joint being clipped
    (always on: no joint ever leaves its range); and, optionally, a soft barrier torque that grows as
    a joint enters the ``margin`` next to a limit (off by default).

    Attributes:
        margin: width of the barrier zone next to each limit (rad), >= 0.
        stiffness: barrier gain (N m/rad), >= 0.

    """

    margin: float = 0.0
    stiffness: float = 1.0

    @property
    def is_null(self) -> bool:
        """No barrier torque when the margin or its stiffness is zero (the range itself still holds)."""
        return self.margin == 0 or self.stiffness == 0

    def __post_init__(self) -> None:
        if not np.isfinite(self.margin) or self.margin < 0:
            raise InvalidParameterError(f"joint range margin must be >= 0 rad, got {self.margin!r}")
        if not np.isfinite(self.stiffness) or self.stiffness < 0:
            raise InvalidParameterError(f"joint range stiffness must be >= 0, got {self.stiffness!r}")

    def torque(self, ctx: FieldContext) -> np.ndarray:
        """Barrier torque (N m), zero outside the margins."""
        if self.margin == 0 or self.stiffness == 0:
            return np.zeros_like(ctx.q)
        low = np.maximum(ctx.lower + self.margin - ctx.q, 0.0)
        high = np.maximum(ctx.q - (ctx.upper - self.margin), 0.0)
        return self.stiffness * (low - high)


@dataclass(frozen=True)
class JointVelocity(TorqueField):
    """Joint velocity bounds, as an admittance limit (the paper's "joint power" constraint).

    Adds no torque: in the relaxation, a step that would move some joint faster than its bound has
    the network's admittance lowered for that step, uniformly, so the motion keeps its direction
    and every joint stays within its bound. A movement that the bounds make too slow for its
    duration ends short of its target, with ``reached=False``; the terminal hold at t = T, which
    moves in no time, is off when this field is present.

    Attributes:
        limit: largest joint speed (rad/s), one value for all joints or one per body joint, > 0.
    """

    limit: float | np.ndarray = 1.0

    def __post_init__(self) -> None:
        lim = np.asarray(self.limit, dtype=float)
        if lim.ndim > 1 or not np.all(np.isfinite(lim)) or np.any(lim <= 0):
            raise InvalidParameterError(f"joint velocity limit must be > 0 rad/s, got {self.limit!r}")
        object.__setattr__(self, "limit", lim)

    def torque(self, ctx: FieldContext) -> np.ndarray:
        """No torque: the bound acts on the admittance."""
        return np.zeros_like(ctx.q)

    def bound(self, nq: int) -> np.ndarray:
        """The bound of every body joint (rad/s)."""
        lim = np.broadcast_to(self.limit, (nq,)) if self.limit.ndim == 0 or self.limit.size == nq else None
        if lim is None:
            raise InvalidParameterError(f"joint velocity limit needs 1 or {nq} values, got {self.limit.size}")
        return np.array(lim, dtype=float)


Goal = PointAttractor | VirtualTrajectory
