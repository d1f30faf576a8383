"""Batched covert simulation: many reaches of one body schema, their verdicts gathered into arrays."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from pmp_schema.errors import InvalidConfigurationError, InvalidTargetError, UnknownFrameError
from pmp_schema.network.rollout import Rollout

if TYPE_CHECKING:
    from pmp_schema.schema import BodySchema


@dataclass(frozen=True)
class Batch:
    """The outcome of N reaches, one row per target.

    Attributes:
        effectors: the effectors that reached, in the order of ``targets``.
        targets: effector -> (N, 3) target positions in the root frame (m).
        reached: (N,) every effector ended within the tolerance of its target.
        error: effector -> (N,) final distance to its target (m).
        q_final: (N, nq) last joint configuration of each movement (rad or m).
        attempts: (N,) relaxations each reach needed (1 when the first one reached).
        limit_margin: (N,) smallest distance of a joint that moved to its nearer limit, over every
            sample of the movement, as a fraction of that joint's range: 0 at a limit, 0.5 at
            mid-range, negative if a sample left the limits; NaN when no joint moved.
        rollouts: the full rollouts, only when asked for.

    """

    effectors: tuple[str, ...]
    targets: dict[str, np.ndarray]
    reached: np.ndarray
    error: dict[str, np.ndarray]
    q_final: np.ndarray
    attempts: np.ndarray
    limit_margin: np.ndarray
    rollouts: tuple[Rollout, ...] | None = None

    def __len__(self) -> int:
        return int(self.reached.shape[0])

    @property
    def residual(self) -> np.ndarray:
        """(N,) the largest final error over the effectors (m)."""
        return np.max(np.stack([self.error[e] for e in self.effectors]), axis=0)

    def summary(self) -> str:
        """One line: how many reached, and the median residual."""
        return (f"{int(self.reached.sum())}/{len(self)} reached ({100 * self.reached.mean():.1f} %), "
                f"median residual {1000 * float(np.median(self.residual)):.3f} mm")


def checked_targets(schema: BodySchema, targets: object) -> dict[str, np.ndarray]:
    """Targets as effector -> finite (N, 3) float arrays of one N, from an array or a mapping.

    Raises:
        InvalidTargetError: wrong shape, not finite, empty, of unequal lengths, or a bare array
            for a schema with several effectors.
        UnknownFrameError: a key that is not an effector of the schema.

    """
    if isinstance(targets, Mapping):
        if not targets:
            raise InvalidTargetError("targets must name at least one effector, got an empty mapping")
        raw = dict(targets)
    else:
        if len(schema.effectors) != 1:
            raise InvalidTargetError(f"an (N, 3) array of targets needs a schema of one effector; this one has "
                                     f"{list(schema.effectors)}: pass a dict effector -> (N, 3) array")
        raw = {schema.effectors[0]: targets}
    out: dict[str, np.ndarray] = {}
    for e, value in raw.items():
        if e not in schema.effectors:
            raise UnknownFrameError(str(e), schema.effectors)
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidTargetError(f"targets of {e!r} must be an (N, 3) array of numbers, got {value!r}") from exc
        if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] == 0:
            raise InvalidTargetError(f"targets of {e!r} must have shape (N, 3) with N >= 1, got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            row = int(np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0])
            raise InvalidTargetError(f"targets of {e!r} must be finite; row {row} is {arr[row]}")
        out[e] = arr
    lengths = {e: a.shape[0] for e, a in out.items()}
    if len(set(lengths.values())) > 1:
        raise InvalidTargetError(f"every effector needs as many targets; got {lengths}")
    return out


def _starts(schema: BodySchema, q0: object | None, n: int) -> np.ndarray:
    body = schema.body
    if q0 is None:
        return np.tile(body.neutral(), (n, 1))
    arr = np.asarray(q0, dtype=float)
    if arr.ndim == 1:
        return np.tile(body.check_configuration(arr), (n, 1))
    if arr.shape != (n, body.nq):
        raise InvalidConfigurationError(f"q0 must have shape ({body.nq},) or ({n}, {body.nq}), got {arr.shape}")
    return np.array([body.check_configuration(q) for q in arr])


def limit_margin(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """Smallest distance to the nearer limit over every sample, of the joints that moved (fraction of range).

    Args:
        q: (samples, nq) joint trajectory (rad or m).
        lower: (nq,) lower limits.
        upper: (nq,) upper limits.

    Returns:
        0 at a limit, 0.5 at mid-range, negative outside; NaN when no joint moved.

    """
    return float(_margins(q.min(axis=0)[None], q.max(axis=0)[None], lower, upper)[0])


def _margins(q_min: np.ndarray, q_max: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """:func:`limit_margin` of N movements from their joints' extremes over the samples, (N, nq) each.

    The nearer limit's distance is smallest at a sample where the joint is at its lowest or its
    highest, and rounding keeps that order, so the extremes give the same value as every sample.
    """
    moved = q_max != q_min
    span = upper - lower
    with np.errstate(divide="ignore", invalid="ignore"):
        near = np.minimum((q_min - lower) / span, (upper - q_max) / span)
    out = np.min(np.where(moved, near, np.inf), axis=1)
    out[~moved.any(axis=1)] = np.nan
    return out


def reach_many(
    schema: BodySchema,
    targets: object,
    q0: object | None = None,
    duration: float = 1.0,
    fields: Sequence[object] = (),
    *,
    mode: str = "covert",
    rollouts: bool = False,
) -> Batch:
    """Reach N targets, each from its own start, as N independent reaches of ``schema``.

    Args:
        schema: the body schema.
        targets: an (N, 3) array for a schema of one effector, or effector -> (N, 3) array, the
            i-th rows reached together (m, root frame).
        q0: start configuration, one (nq,) for every reach or (N, nq), one per reach (default: home).
        duration: movement time of each reach (s).
        fields: torque fields superposed on every reach.
        mode: "covert" or "overt", as for :meth:`BodySchema.reach`.
        rollouts: keep every full rollout in the result.

    Returns:
        The batch of verdicts, in the order of the targets.

    """
    from pmp_schema.network.contributions.goals import PointAttractor
    from pmp_schema.schema import _MODES, RETRIES

    checked = checked_targets(schema, targets)
    effectors = tuple(checked)
    n = next(iter(checked.values())).shape[0]
    starts = _starts(schema, q0, n)
    nq = schema.body.nq
    reached = np.zeros(n, dtype=bool)
    error = {e: np.zeros(n) for e in effectors}
    q_final, q_min, q_max = np.zeros((n, nq)), np.zeros((n, nq)), np.zeros((n, nq))
    attempts = np.zeros(n, dtype=np.int64)
    kept: list[Rollout] = []
    for i in range(n):
        if i == 0:  # the first reach checks the arguments every reach shares, as reach() does
            r = schema.reach({e: checked[e][0] for e in effectors}, q0=starts[0], duration=duration, fields=fields,
                             mode=mode)
            retries = 0 if mode == "paper" else len(RETRIES)  # reach()'s default for the mode
        else:  # the same relaxations as reach(), without checking the same arguments again
            goals = [PointAttractor(e, checked[e][i]) for e in effectors]
            r = schema._relax(goals, starts[i], duration, fields, _MODES[mode], retries=retries, mode=mode,
                              engine="default")
        reached[i], q_final[i], attempts[i] = r.reached, r.q_final, r.attempts
        q_min[i], q_max[i] = r.q.min(axis=0), r.q.max(axis=0)
        for e in effectors:
            error[e][i] = r.error[e]
        if rollouts:
            kept.append(r)
    margin = _margins(q_min, q_max, schema.body.lower, schema.body.upper)
    return Batch(effectors, checked, reached, error, q_final, attempts, margin, tuple(kept) if rollouts else None)
