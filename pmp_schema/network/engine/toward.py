"""The compiled relaxation of a plan of fixed position targets towards targets elsewhere, at its arithmetic's cost.

A plan of fixed position targets and its compiled arrays do not depend on where the targets are
(:meth:`~pmp_schema.network.engine.bound.BoundNetwork.retargeted`). :class:`Toward` binds the compiled
call's arguments and the verdict's parts once; each relaxation then costs the compiled call
(:func:`~pmp_schema.network.engine.compiled.relax_measured`, which measures the final errors and
gives the verdict as a row of a batch does, into one array) and the rollout object. The rollout's
``t``, ``q``, ``q_final`` and ``error`` are views of that array made when first read
(:data:`~pmp_schema.network.rollout.VIEWS`); its other trajectories are built when first read
(:meth:`~pmp_schema.network.rollout.Rollout.lazy`), from the same compiled call run again and the
plan retargeted then. A plan with volume fields gets its exact collision verdict on every movement
(:mod:`~pmp_schema.network.engine.collision_verdicts`), its check bound once with the plan.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pmp_schema.jit import DirectCall
from pmp_schema.network.engine import compiled
from pmp_schema.network.engine.bound import BoundNetwork, pull_point
from pmp_schema.network.engine.collision_verdicts import collision_check, collision_fields
from pmp_schema.network.engine.sampling import trajectories
from pmp_schema.network.engine.step import KernelSolver
from pmp_schema.network.rollout import Rollout, reached
from pmp_schema.network.settings import RelaxationSettings

_SOLVER = KernelSolver()
#: Planned samples above which a relaxation hands all its samples over at once (overt: 101): then its
#: trajectories are built from them when read. Fewer (covert: 4; the 10-step retries: 11) are run
#: again when the trajectories are read: handing the four arrays over and measuring the errors in
#: Python costs a fifth of a covert reach, which is mostly read for its verdict (ur5, 300 targets, 47
#: retried: a sequential reach 1.96x a reach_many row with the retries' samples handed over, 1.71x
#: without).
KEEP_SAMPLES = 20


class Toward:
    """The compiled relaxation of ``plan`` (fixed position targets only) towards any fixed targets.

    Args:
        plan: a plan whose tasks all pull towards fixed positions (``plan.retargetable``).
        cp: its compiled arrays (:func:`~pmp_schema.network.engine.compiled.loop_arrays`, with the
            settings' tolerances).
        settings: the relaxation's settings.
        duration: movement time (s).

    """

    def __init__(self, plan: BoundNetwork, cp: compiled.LoopArrays, settings: RelaxationSettings,
                 duration: float) -> None:
        self.plan, self.settings = plan, settings
        grid, float_settings, int_settings = compiled.settings_arrays(settings, float(duration), plan.stops,
                                                                      plan.speed is not None)
        self._head = (cp.kin, cp.support, cp.frames, plan.joints, cp.goals)
        self._plan_arrays = (*self._head, cp.limits, cp.tolerances, grid, float_settings, int_settings, cp.volume)
        self._limits, self._tail = cp.limits, (grid, float_settings, int_settings, cp.volume)
        self._effectors = tuple([t.effector for t in plan.tasks])
        self._one = self._effectors[0] if len(self._effectors) == 1 else None  # one task: its effector
        self._tolerances = cp.tolerances.tolist()
        self._fixed = {"joint_names": plan.network.joint_names, "tolerance": settings.position_tolerance,
                       "angle_tolerance": settings.angle_tolerance}  # what every rollout of these reaches shares
        self._keep = grid.shape[0] > KEEP_SAMPLES
        # relax_measured's one array: the errors, q_final, then room for every sample's t and q
        self._tasks, self._nq = len(self._effectors), plan.model.nq
        cap = int(compiled.capacity(grid, int_settings))
        self._samples = self._tasks + self._nq + cap  # where the configurations start
        self._size = self._samples + cap * self._nq
        self._hold = plan.network.hold  # the work units' nodes hold the last rollout
        self._check = collision_check(plan.network, plan.contributions) if plan.contacts else None
        # the arguments' kinds are the same on every call (the plan's arrays; targets, pulls and q0 contiguous
        # float vectors): the compiled code is entered without numba's dispatch
        self._relax_arrays = DirectCall(compiled.relax_arrays)
        self._relax_measured = DirectCall(compiled.relax_measured)

    def __call__(self, targets: Sequence[np.ndarray], q0: np.ndarray) -> Rollout:
        """The rollout towards ``targets`` (m, finite 3-vectors, one per task in the order of ``plan.tasks``) from q0.

        ``q0`` is a contiguous float array (rad or m), not changed afterwards. The rollout equals
        :func:`~pmp_schema.network.engine.relaxation.relax_compiled`'s on ``plan.retargeted(targets)``;
        the work units' nodes hold its final values afterwards.
        """
        if len(targets) == 1:  # a copy: the lazy trajectories read the targets later
            true = targets[0].copy()
            pulls = pull_point(true)
        else:
            true = np.concatenate(targets)
            pulls = np.concatenate([pull_point(p) for p in targets])
        eager = self._fixed.copy()  # a new dict, the rollout's own
        eager["angle_error"] = {}
        if self._keep:
            out = self._relax_arrays(*self._head, pulls, self._limits, q0, *self._tail)
            n = out[0]
            eager["t"], eager["q"], eager["q_final"] = out[1][:n], out[2][:n], out[2][n - 1].copy()
            errors = compiled.measure(self._head[4], true, out).tolist()
            eager["error"], eager["reached"] = self._errors(errors), reached(errors, self._tolerances)
            parts, args = self._built, (true, out)
        else:  # t, q, q_final and the errors stay in the call's one array until read (Rollout.VIEWS)
            out = np.empty(self._size)
            n, eager["reached"] = self._relax_measured(*self._plan_arrays, pulls, true, q0, out)
            parts, args = self._parts, (true, pulls, q0, n, out)
            if self._check is not None:
                eager.update(self._views(n, out))
        if self._check is not None:
            eager.update(collision_fields(self._check(eager["q"]), eager["reached"]))
        rollout = Rollout.lazy(parts, eager, *args)
        self._hold(rollout)
        return rollout

    def _errors(self, errors: list[float]) -> dict[str, float]:
        """Effector -> its final error (m), from the tasks' in the order of ``plan.tasks``."""
        return {self._one: errors[0]} if self._one is not None else dict(zip(self._effectors, errors, strict=True))

    def _views(self, n: int, out: np.ndarray) -> dict:
        """t, q, q_final and error of a rollout: views of the array ``compiled.relax_measured`` filled."""
        tasks, nq, at = self._tasks, self._nq, self._samples
        return {"t": out[tasks + nq : tasks + nq + n], "q": out[at : at + n * nq].reshape(n, nq),
                "q_final": out[tasks : tasks + nq], "error": self._errors(out[:tasks].tolist())}

    def _parts(self, true: np.ndarray, pulls: np.ndarray, q0: np.ndarray, n: int, out: np.ndarray, *,
               views: bool = False) -> dict:
        """A rollout's lazy fields: its :data:`~pmp_schema.network.rollout.VIEWS`, or its other trajectories."""
        return self._views(n, out) if views else self._trajectories(true, pulls, q0)

    def _trajectories(self, true: np.ndarray, pulls: np.ndarray, q0: np.ndarray) -> dict:
        """The rollout's other trajectories: the samples of the same compiled call again, on the retargeted plan."""
        return self._built(true, compiled.relax_arrays(*self._head, pulls, self._limits, q0, *self._tail))

    def _built(self, true: np.ndarray, out: tuple) -> dict:
        """The rollout's other trajectories from the samples ``out`` of the compiled loop (``relax_arrays``)."""
        plan = self.plan.retargeted([true[3 * i : 3 * i + 3] for i in range(len(self._effectors))])
        return trajectories(plan, _SOLVER, compiled.sample_arrays(plan, *out), self.settings)


def relax_toward(plan: BoundNetwork, cp: compiled.LoopArrays, targets: Sequence[np.ndarray], q0: np.ndarray,
                 duration: float, settings: RelaxationSettings) -> Rollout:
    """The compiled relaxation of a plan of fixed position targets towards other ones (m, one per task, in order).

    The rollout of :func:`~pmp_schema.network.engine.relaxation.relax_compiled` on
    ``plan.retargeted(targets)`` (:class:`Toward`, bound for this relaxation only).
    """
    return Toward(plan, cp, settings, duration)(targets, np.array(q0, dtype=float))  # a copy: read lazily


__all__ = ["Toward", "relax_toward"]
