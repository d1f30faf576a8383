"""Intrinsic fields: torques and admittance limits in joint space (posture, joint range, joint speed)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pmp_schema.errors import InvalidParameterError
from pmp_schema.network.contributions.base import (
    BoundContribution,
    Contribution,
    FieldContext,
    TorqueField,
    linear_torque,
)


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
        return linear_torque(*self.linear(ctx), ctx.q)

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
    (``hard``, on by default: no joint ever leaves its range); and a soft barrier torque that grows
    linearly as a joint enters the ``margin`` next to a limit (off by default). With ``hard=False``
    only the barrier acts, the smooth intrinsic field of the DARWIN code, which a joint can press
    through. Paper mode uses the barrier with the stops kept (:data:`pmp_schema.modes.PAPER_RANGE`):
    near t = T the TBG's gate diverges, so any finite barrier gives way to the pull.

    Attributes:
        margin: width of the barrier zone next to each limit (rad), >= 0.
        stiffness: barrier gain (N m/rad), >= 0.
        hard: joints stop at their limits.

    """

    margin: float = 0.0
    stiffness: float = 1.0
    hard: bool = True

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

    def bind(self, ctx: FieldContext) -> BoundContribution:
        """The stops at the limits (if hard) and the barrier torque (if any)."""
        return BoundContribution(stops=bool(self.hard), torque=None if self.is_null else self.torque)


@dataclass(frozen=True)
class JointVelocity(Contribution):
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

    def bind(self, ctx: FieldContext) -> BoundContribution:
        """An admittance limit only: no torque."""
        return BoundContribution(speed=self.bound(ctx.q.size))

    def bound(self, nq: int) -> np.ndarray:
        """The bound of every body joint (rad/s)."""
        lim = np.broadcast_to(self.limit, (nq,)) if self.limit.ndim == 0 or self.limit.size == nq else None
        if lim is None:
            raise InvalidParameterError(f"joint velocity limit needs 1 or {nq} values, got {self.limit.size}")
        return np.array(lim, dtype=float)


