"""Covert simulation: body-schema rollouts and pushing-network predictions, counted and timed."""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from pmp_schema.network.rollout import Rollout
from pmp_schema.schema import BodySchema


@dataclass(frozen=True)
class Chain:
    """A sequence of covert reaches, each starting where the previous one ended.

    Attributes:
        rollouts: the rollouts, up to and including the first that missed its target.
        feasible: every target was reached.
        residual: the largest final error (m); for an infeasible chain, the missed target's error.
        q_final: the configuration at the end.
        failed_at: index of the missed target, or None.

    """

    rollouts: tuple[Rollout, ...]
    feasible: bool
    residual: float
    q_final: np.ndarray
    failed_at: int | None

    def path(self, effector: str) -> np.ndarray:
        """The simulated effector path over the whole chain (m, (N, 3))."""
        return np.vstack([r.x[effector] for r in self.rollouts])


class Simulator:
    """Runs covert actions on the body schema and keeps count of them and of the time they take.

    Args:
        schema: the body schema (the same network that executes overt actions).

    """

    def __init__(self, schema: BodySchema) -> None:
        self.schema = schema
        self.count = 0
        self.seconds = 0.0

    @contextmanager
    def timing(self) -> Iterator[None]:
        """Add the wall time of the enclosed block to :attr:`seconds`."""
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.seconds += time.perf_counter() - t0

    def chain(self, effector: str, targets: Sequence[np.ndarray], q0: np.ndarray) -> Chain:
        """Reach the targets one after another, covertly; stop at the first one missed."""
        with self.timing():
            q = np.asarray(q0, dtype=float)
            rollouts: list[Rollout] = []
            for i, target in enumerate(targets):
                r = self.schema.reach({effector: np.asarray(target, dtype=float)}, q0=q, mode="covert")
                self.count += 1
                rollouts.append(r)
                if not r.reached:
                    return Chain(tuple(rollouts), False, r.residual, r.q_final, i)
                q = r.q_final
            residual = max((r.residual for r in rollouts), default=0.0)
            return Chain(tuple(rollouts), True, residual, q, None)

    def follow(self, effector: str, path: np.ndarray, q0: np.ndarray, *, duration: float) -> Rollout:
        """Follow a path as a moving attractor, covertly; its residual is the largest tracking error."""
        with self.timing():
            self.count += 1
            return self.schema.follow({effector: np.asarray(path, dtype=float)}, q0=q0, duration=duration)

    def predict(self, fn, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003, ANN201 (any forward model)
        """Run one prediction of another learnt model (e.g. the pushing network's plan), counted and timed."""
        with self.timing():
            self.count += 1
            return fn(*args, **kwargs)


def tracking_error(rollout: Rollout, effector: str) -> float:
    """Largest distance between an effector and its moving attractor over a rollout (m)."""
    return float(np.max(np.linalg.norm(rollout.x[effector] - rollout.target[effector], axis=1)))
