"""When each rollout of a page plays, and the body's configuration at any time of the page."""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass

import numpy as np

from pmp_schema.errors import InvalidParameterError
from pmp_schema.network.rollout import Rollout
from pmp_schema.robots.body import Body


@dataclass(frozen=True)
class Segment:
    """One rollout's slot on the page's clock.

    Attributes:
        index: position of the rollout in the list given to the page.
        start: page time at which it starts (s).
        end: page time at which it ends (s).
        ghost: drawn as a virtual (simulated, not executed) action.
        q: its joint angles mapped onto the body's joints (samples x body joints, rad or m).
        t: its sample times on the page's clock (s).

    """

    index: int
    start: float
    end: float
    ghost: bool
    q: np.ndarray
    t: np.ndarray


def sequence_starts(rollouts: Sequence[Rollout], *, pause: float = 0.5) -> list[float]:
    """Page time (s) at which each rollout starts when played one after the other with ``pause`` (s) between."""
    starts, clock = [], 0.0
    for r in rollouts:
        starts.append(clock)
        clock += r.duration + pause
    return starts


def _body_q(body: Body, rollout: Rollout) -> np.ndarray:
    q = np.asarray(rollout.q, dtype=float)
    if tuple(rollout.joint_names) == tuple(body.joint_names):
        return q
    # A rollout of a sub-body (a few joints): the others stay at the body's default posture.
    full = np.tile(body.neutral(), (q.shape[0], 1))
    full[:, body.joint_indices(rollout.joint_names)] = q
    return full


def segments(body: Body, rollouts: Sequence[Rollout], *, ghost: Collection[int] = (),
             pause: float = 0.5) -> list[Segment]:
    """Each rollout's slot on the page's clock, with its configurations in the body's joints.

    Raises:
        InvalidParameterError: a ghost index names no rollout, or a rollout has no samples.
        UnknownJointError: a rollout moves joints the body does not have.

    """
    bad = sorted(i for i in ghost if not 0 <= i < len(rollouts))
    if bad:
        raise InvalidParameterError(f"ghost indices {bad} name no rollout (there are {len(rollouts)})")
    out = []
    for i, (r, s) in enumerate(zip(rollouts, sequence_starts(rollouts, pause=pause), strict=True)):
        if len(r.t) == 0:
            raise InvalidParameterError(f"rollout {i} has no samples")
        t = s + np.asarray(r.t, dtype=float) - float(r.t[0])
        out.append(Segment(i, s, float(t[-1]), i in ghost, _body_q(body, r), t))
    return out


def resample(times: np.ndarray, values: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Values (samples x n) at ``fps`` frames per second over ``times`` (s), the last sample kept."""
    n = max(2, int(np.ceil((times[-1] - times[0]) * fps)) + 1)
    grid = np.linspace(times[0], times[-1], n) if times[-1] > times[0] else times[:1]
    cols = [np.interp(grid, times, values[:, j]) for j in range(values.shape[1])]
    return grid, np.stack(cols, axis=1)


def keyframes(segs: Sequence[Segment], *, which: str, fps: float, rest: np.ndarray) -> list[tuple[float, np.ndarray]]:
    """(page time, q) keyframes of one drawn body: the real one or the ghost.

    Args:
        segs: the page's segments.
        which: "real" (moves in the real segments, holds its pose during ghost ones) or "ghost"
            (moves in the ghost segments only).
        fps: frames per second of the keyframes.
        rest: the real body's pose before its first real segment (rad or m).

    """
    keys: dict[float, np.ndarray] = {}
    current = rest
    for seg in segs:
        if seg.ghost == (which == "ghost"):
            grid, q = resample(seg.t, seg.q, fps)
            for t, qi in zip(grid, q, strict=True):
                keys[round(float(t), 6)] = qi
            current = seg.q[-1]
        elif which == "real":
            # Hold still while a virtual action plays, so that the move does not bleed into it.
            keys[round(seg.start, 6)] = current
            keys[round(seg.end, 6)] = current
    return sorted(keys.items(), key=lambda kv: kv[0])


def ghost_visibility(segs: Sequence[Segment]) -> list[tuple[float, bool]]:
    """(page time, visible) steps of the ghost: shown from a ghost segment's start to the next real one's."""
    steps = [(0.0, False)]
    for seg in segs:
        steps.append((seg.start, seg.ghost))
    merged: list[tuple[float, bool]] = []
    for t, v in steps:
        if merged and merged[-1][0] == t:
            merged[-1] = (t, v)
        elif not merged or merged[-1][1] != v:
            merged.append((t, v))
    return merged
