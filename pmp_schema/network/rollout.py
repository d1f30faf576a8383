"""The result of one relaxation: four trajectories and a verdict on feasibility."""

from __future__ import annotations

import dataclasses
import operator
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: The trajectories a rollout builds on first access (the verdict is built at once).
LAZY = ("x", "tau", "tau_intrinsic", "force", "target", "moment", "gate")
#: What a rollout may take on first access from the relaxation's own arrays (views of them, no relaxation
#: run again): a compiled reach hands over its samples, its last configuration and its errors in one array.
VIEWS = ("t", "q", "q_final", "error")


def reached(errors: Any, tolerances: Any) -> Any:
    """The verdict: every task's final error (m or rad) below its tolerance.

    Args:
        errors: one relaxation's errors per task (a sequence of floats), or an array whose last axis
            runs over the tasks (one row per relaxation of a batch).
        tolerances: the tasks' tolerances, in the same order.

    Returns:
        A bool, or an array of bools for an array of errors.

    """
    if isinstance(errors, np.ndarray):
        return np.all(errors < tolerances, axis=-1)
    if len(errors) != len(tolerances):
        raise ValueError(f"{len(errors)} errors for {len(tolerances)} tolerances")
    return all(map(operator.lt, errors, tolerances))  # a few floats: no array (NaN < tol is False: no reach)


@dataclass(frozen=True)
class Rollout:
    """One relaxation of the body schema: inverse model (q, tau) and forward model (x, force) at once.

    All arrays share their first axis, the samples at times ``t``.

    Attributes:
        t: sample times (s), from 0 to the movement's duration.
        q: joint angles (samples x body joints, rad or m), the joint units' displacement nodes.
        x: effector -> positions (samples x 3, m), the effector units' displacement nodes.
        tau: joint torques (samples x body joints, N m): J^T F plus the intrinsic torques.
        tau_intrinsic: the intrinsic fields' share of ``tau`` (posture, joint range, obstacles on links).
        force: effector -> force (samples x 3, N), the effector units' force nodes.
        target: effector -> attractor position (samples x 3, m) that pulled it at each sample.
        error: effector -> final distance to its final target (m).
        reached: every effector ended within the tolerance of its target.
        q_final: the last joint configuration.
        joint_names: names of the columns of ``q`` and ``tau``.
        attempts: how many relaxations were run (the first one and the retries).
        tolerance: the residual (m) below which a target counts as reached.
        angle_tolerance: the angle (rad) below which a wrist goal without its own tolerance counts
            as reached.
        angle_error: effector -> final angle to its wrist goal (rad), for pose and orientation goals.
        moment: effector -> virtual moment of its orientation goal (samples x 3, N m).
        gate: the TBG gate Gamma(t) at each sample (1/s); infinite at t = T for a terminal attractor.
        changed: what the returned relaxation changed against the caller's settings (empty for the
            first relaxation; e.g. a retry's finer grid, pull to mid-range or isotropic spring). A
            reach continued from where an attempt stopped (:mod:`pmp_schema.continuation`) is two or
            more relaxations one after the other: its samples run over their durations.
        collision_free: with a collision field (``SelfCollision``, an ``Obstacle`` on links), whether
            the exact geometry stayed out of itself and the obstacles at every sample; None unchecked.
            A movement that is not collision free is not ``reached``.
        min_distance: the smallest signed distance (m) of the exact geometry over the samples (to
            itself and those obstacles): exact when negative (the deepest penetration); for a
            collision-free movement a lower bound >= 0 from the fitted spheres and the hulls, 0
            where a pair's meshes had to be asked (exact clearances: ``body.distances(q)``); None
            unchecked, or with nothing left to measure (every guarded pair in contact at the start,
            left out).

    A relaxation's rollout builds ``x``, ``tau``, ``tau_intrinsic``, ``force``, ``target``,
    ``moment`` and ``gate`` on first access (:meth:`lazy`): a covert reach whose caller reads only the
    verdict and ``q_final`` does not pay for them; a compiled reach's ``t``, ``q``, ``q_final`` and
    ``error`` too, as views of the one array its relaxation returned (:data:`VIEWS`). The values
    are the same either way.

    """

    t: np.ndarray
    q: np.ndarray
    x: dict[str, np.ndarray]
    tau: np.ndarray
    tau_intrinsic: np.ndarray
    force: dict[str, np.ndarray]
    target: dict[str, np.ndarray]
    error: dict[str, float]
    reached: bool
    q_final: np.ndarray
    joint_names: tuple[str, ...]
    attempts: int = 1
    tolerance: float = 1e-3
    angle_tolerance: float = 1e-2
    angle_error: dict[str, float] = field(default_factory=dict)
    moment: dict[str, np.ndarray] = field(default_factory=dict)
    gate: np.ndarray = field(default_factory=lambda: np.zeros(0))
    changed: tuple[str, ...] = ()
    collision_free: bool | None = None
    min_distance: float | None = None

    @classmethod
    def lazy(cls, parts: Callable[..., dict[str, Any]], eager: dict[str, Any], *args: Any) -> Rollout:
        """A rollout of the ``eager`` fields (name -> value) whose :data:`LAZY` fields ``parts(*args)`` builds if read.

        ``eager`` may leave out the :data:`VIEWS` fields too: ``parts(*args, views=True)`` builds
        those, on the first read of one of them. The rollout takes ``eager`` as its own: the caller
        passes a new dict and keeps no reference to it.
        """
        eager["_parts"] = (parts, args)  # (no functools.partial: a covert reach makes one rollout in 25 us)
        r = object.__new__(cls)
        object.__setattr__(r, "__dict__", eager)  # frozen: the fields are set once, here (the dict taken, not copied)
        return r

    def updated(self, **changes: Any) -> Rollout:
        """A copy with ``changes`` to its eager fields (``attempts``, ``changed``...); lazy fields stay lazy."""
        if "_parts" not in self.__dict__ or any(name in LAZY or name in VIEWS for name in changes):
            return dataclasses.replace(self, **changes)
        r = object.__new__(Rollout)
        object.__setattr__(r, "__dict__", {**self.__dict__, **changes})  # what builds the lazy fields shared
        return r

    def __getattr__(self, name: str) -> Any:
        # called only for an attribute not set yet: a lazy field before its first access
        state = self.__dict__
        if "_parts" not in state or (name not in LAZY and name not in VIEWS):
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        parts, args = state["_parts"]
        if VIEWS[0] not in state:
            for key, value in parts(*args, views=True).items():
                object.__setattr__(self, key, value)
            if name in VIEWS:
                return state[name]
        built = parts(*args)
        for key in LAZY:
            object.__setattr__(self, key, built[key])
        del state["_parts"]
        return built[name]

    def __getstate__(self) -> dict[str, Any]:
        """Every field, the lazy ones built (what builds them stays behind: it holds the relaxation's plan)."""
        if "_parts" in self.__dict__:
            getattr(self, LAZY[0])
        return dict(self.__dict__)

    @property
    def duration(self) -> float:
        """Movement time (s)."""
        return float(self.t[-1])

    @property
    def effectors(self) -> tuple[str, ...]:
        """The effectors the rollout moved."""
        return tuple(self.x)

    @property
    def residual(self) -> float:
        """The largest final error over the effectors (m)."""
        return max(self.error.values())

    def speed(self, effector: str) -> np.ndarray:
        """Effector speed between samples (m/s), one value per interval."""
        return np.linalg.norm(np.diff(self.x[effector], axis=0), axis=1) / np.diff(self.t)

    def summary(self) -> str:
        """One line: verdict, residual per effector and duration."""
        verdict = "reached" if self.reached else "NOT reached"
        errs = ", ".join(f"{e}: {1000 * v:.3f} mm" + (f" {1000 * self.angle_error[e]:.3f} mrad"
                                                      if e in self.angle_error else "")
                         for e, v in self.error.items())
        return f"{verdict} in {self.duration:.2f} s ({errs}; {len(self.t)} samples)"
