"""How a reach relaxes: its modes (covert, overt, paper) and the retries a missed covert reach falls back on."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import numpy as np

from pmp_schema.network.contributions import JointRange, Orientation
from pmp_schema.network.links import Stiffness
from pmp_schema.network.settings import RelaxationSettings

PAPER_STIFFNESS = 30.0  # N/m: the hand's speed peaks near 0.3 T, as the constant spring of Eq. 3 does
#: Covert (fast, for feasibility and reasoning) and overt (faithful bell-shaped movement) settings.
COVERT = RelaxationSettings(steps=3, nonlinearity=0.5)
OVERT = RelaxationSettings(steps=100, fade_intrinsic=True)
#: The paper's Eq. 3 literally: a constant isotropic stiffness (N/m), the TBG gate, 0.25 ms steps that
#: are halved where the gate grows fast (the flow, not the step, decides the path), and at t = T the
#: equilibrium that the diverging gate drives the flow to (the terminal hold).
PAPER = RelaxationSettings(steps=4000, stiffness=Stiffness(k=PAPER_STIFFNESS, normalised=False),
                           gate_integral=True, max_gain=0.05, max_splits=1000)
#: The joint range of paper mode: a barrier torque within 0.1 rad of the limits, as in the DARWIN code,
#: with the stops at the limits kept: near t = T the gate diverges and the pull overpowers any finite
#: barrier (without the stops 6 of 50 random iCub arm targets took a joint past its limit, by up to
#: 1.39 rad). The stops are the flow projected onto the limits' box (tests/test_network_paper_mode.py).
PAPER_RANGE = JointRange(margin=0.1, stiffness=20.0)


@dataclass(frozen=True)
class Retry:
    """A fallback relaxation when a target is missed: what it changes, nothing else."""

    what: str
    steps: int
    posture: str  # "mid" (pull to mid-range), "start" (to the start posture) or "random" (to a posture drawn with seed)
    pull: float  # N m/rad
    stiffness: Stiffness | None = None
    fade_intrinsic: bool | None = None
    step_control: bool = True  # False: a fixed grid, the caller's step control off
    terminal_iterations: int | None = None  # Gauss-Newton relaxations at t = T, at most
    long_way: bool = False  # full target rotations turn the long way round (RelaxationSettings.long_way)
    seed: int = 0  # of the posture drawn uniformly inside the joint limits, for posture="random"
    within: float | None = None  # m: tried only when the closest attempt so far ended this near its target
    levenberg: float | None = None  # the Gauss-Newton steps damped by the error (RelaxationSettings.levenberg)

    def reference(self, start: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray | None:
        """The posture this retry pulls towards (rad or m; None: mid-range); a joint without limits keeps its start."""
        if self.posture == "mid":
            return None
        if self.posture == "start":
            return start
        bounded = np.isfinite(lower) & np.isfinite(upper)
        drawn = np.random.default_rng(self.seed).uniform(np.where(bounded, lower, 0.0), np.where(bounded, upper, 0.0))
        return np.where(bounded, drawn, start)

    def settings(self, st: RelaxationSettings) -> RelaxationSettings:
        """The caller's settings with just this retry's changes."""
        changes: dict[str, Any] = {"steps": max(st.steps, self.steps)}
        if not self.step_control:
            changes["nonlinearity"] = 0.0
        if self.stiffness is not None:
            changes["stiffness"] = self.stiffness
        if self.fade_intrinsic is not None:
            changes["fade_intrinsic"] = self.fade_intrinsic
        if self.long_way:
            changes["long_way"] = True
        if self.terminal_iterations is not None:
            changes["terminal_iterations"] = max(st.terminal_iterations, self.terminal_iterations)
        if self.levenberg is not None:
            changes["levenberg"] = self.levenberg
        return replace(st, **changes)


#: Retries that pull towards postures drawn inside the limits: the random restarts of IK solvers, with
#: the start kept (the movement still starts at q0; only the null-space pull leads elsewhere).
RANDOM_RESTARTS = 6
#: They run only for a reach whose closest attempt ended within this distance (m): the stalls they
#: resolve ended 2-58 mm short (a joint pair pressed on its limits), while a target far outside the
#: workspace, most of a reachability map's grid, is not brought within reach by a null-space pull.
#: A reach with collision fields whose target the reach without them gets to runs them from farther
#: too (its body, not the workspace, holds it: :meth:`~pmp_schema.attempts.PreparedReach.relax`).
RESTART_WITHIN = 0.1
#: Fallback relaxations when a covert one misses its target, each holding the terminal attractor on
#: for longer (up to 50 Gauss-Newton relaxations at t = T instead of 6): a fixed finer grid with a
#: pull to mid-range (away from the joint limits, where a far reach from the home posture stalls);
#: then the paper's isotropic spring (Eq. 3), whose curved path goes round what blocks the straight
#: one: it folds an arm whose base turns less than a full circle back over the base, across the
#: straight-arm singularity, to a target behind it, where the straight line stalls against the base
#: joint's limit; then a softer spring under a stiffer pull to mid-range, the posture leading.
RETRIES = (
    Retry("a fixed finer grid (>= 10 steps, no step control), up to 50 Gauss-Newton relaxations at t = T, with a "
          "pull to mid-range (1 N m/rad)", 10, "mid", 1.0, step_control=False, terminal_iterations=50),
    Retry(f"the paper's isotropic spring (k = {PAPER_STIFFNESS:g} N/m) on the overt grid (>= 100 steps), up to 50 "
          "Gauss-Newton relaxations at t = T, with a pull to the start (1 N m/rad)", 100, "start", 1.0,
          stiffness=Stiffness(k=PAPER_STIFFNESS, normalised=False), terminal_iterations=50),
    Retry("a softer isotropic spring (k = 10 N/m, >= 100 steps), up to 50 Gauss-Newton relaxations at t = T, with "
          "a stiffer pull to mid-range (3 N m/rad)", 100, "mid", 3.0, stiffness=Stiffness(k=10.0, normalised=False),
          terminal_iterations=50),
    *(Retry(f"the paper's isotropic spring (k = {PAPER_STIFFNESS:g} N/m, >= 100 steps), up to 50 Gauss-Newton "
            f"relaxations at t = T, with a stiff pull (3 N m/rad) to a posture drawn inside the limits (seed {k})",
            100, "random", 3.0, stiffness=Stiffness(k=PAPER_STIFFNESS, normalised=False), terminal_iterations=50,
            seed=k, within=RESTART_WITHIN) for k in range(RANDOM_RESTARTS)),
)

#: Random restarts of a pose: twice as many postures drawn inside the limits as for positions.
POSE_RESTARTS = 2 * RANDOM_RESTARTS
#: The Levenberg-Marquardt damping of a pose retry's Gauss-Newton steps (RelaxationSettings.levenberg):
#: measured on the 200 poses of each robot of ``benchmarks/bench_pose.py``, it raised the share of
#: poses each retry reaches from 50-74 % to 63-86 % (kinova, ur5, panda, xarm; iCub arm unchanged
#: at 93 %), where plain Gauss-Newton from a metre or a radian off ran 97 % of the misses into a
#: joint limit.
POSE_LEVENBERG = 0.01
_SHORT = (" on a fixed grid of >= 10 steps (no step control), up to 20 Gauss-Newton relaxations at t = T damped "
          f"by the error (Levenberg-Marquardt, {POSE_LEVENBERG:g} |e|^2)")
_SHORT_SETTINGS = {"step_control": False, "terminal_iterations": 20, "levenberg": POSE_LEVENBERG}
#: The retries of a reach with a full target rotation (a pose), each a short relaxation (a fixed grid
#: of 10 steps, no step control, up to 20 Gauss-Newton relaxations at t = T damped by the error): the
#: paper's isotropic spring (its curved path) with a pull to the start, then the same with the wrist
#: turned the long way round (where the short way runs the wrist into its joint limits), then the
#: softer spring under a stiffer pull to mid-range, then :data:`POSE_RESTARTS` pulls to postures drawn
#: inside the limits. A pose drawn from the robot's configurations is reached from one of them whatever
#: the distance of the closest attempt so far (it can end a metre off, in another branch of the inverse
#: kinematics), so the restarts of a pose run for every miss. Measured on 200 random poses of each
#: robot of ``benchmarks/bench_pose.py`` (1e-5 m and 1e-5 rad): each short retry reaches 50-70 % of the
#: first relaxation's misses (the 100-step retries of :data:`RETRIES`: 60-80 %; that was before the
#: error damping of :data:`POSE_LEVENBERG`, which raised them further) at a fifth of their cost (the
#: fixed grid: 10-20 % less than the same with step control, for as many reached); all of them reach
#: 99.5-100 % of every robot's poses (kinova 99.0 % on poses of another seed). A failing retry is not
#: cut short: the Gauss-Newton relaxations at t = T do not shrink the error monotonically (a stop at
#: 0.9 of the error before cost 3.5 % of the first relaxation's reaches on panda), and a tenth of the
#: retries' reaches come after the 8th, from up to 3 m or rad off.
POSE_RETRIES = (
    Retry(f"the paper's isotropic spring (k = {PAPER_STIFFNESS:g} N/m){_SHORT}, with a pull to the start "
          "(1 N m/rad)", 10, "start", 1.0, stiffness=Stiffness(k=PAPER_STIFFNESS, normalised=False),
          **_SHORT_SETTINGS),
    Retry(f"the wrist turned the long way round, the paper's isotropic spring (k = {PAPER_STIFFNESS:g} N/m)"
          f"{_SHORT}, with a pull to the start (1 N m/rad)", 10, "start", 1.0,
          stiffness=Stiffness(k=PAPER_STIFFNESS, normalised=False), long_way=True, **_SHORT_SETTINGS),
    Retry(f"a softer isotropic spring (k = 10 N/m){_SHORT}, with a stiffer pull to mid-range (3 N m/rad)", 10,
          "mid", 3.0, stiffness=Stiffness(k=10.0, normalised=False), **_SHORT_SETTINGS),
    *(Retry(f"the paper's isotropic spring (k = {PAPER_STIFFNESS:g} N/m){_SHORT}, with a stiff pull (3 N m/rad) "
            f"to a posture drawn inside the limits (seed {k})", 10, "random", 3.0,
            stiffness=Stiffness(k=PAPER_STIFFNESS, normalised=False), seed=k, **_SHORT_SETTINGS)
      for k in range(POSE_RESTARTS)),
)

#: The first relaxation of a covert reach with a full target rotation and retries, in place of the
#: caller's: the first pose retry on the caller's grid (3 steps in covert mode). The caller's
#: normalised spring, undamped, ran 35-55 % of the arm poses of ``benchmarks/bench_pose.py`` into
#: another branch of the inverse kinematics, and cost 30-50 % of a batch's compiled time before the
#: retries began. Measured on the same 200 poses of each robot (1e-5 m, 1e-5 rad), ``reach_many``'s
#: CPU per pose fell from 0.099 / 0.097 / 0.088 / 0.107 / 0.072 / 0.048 ms to 0.077 / 0.069 / 0.059 /
#: 0.080 / 0.046 / 0.042 ms (kinova, ur5, panda, z1, xarm, iCub arm), as many poses reached (100 / 99.5
#: / 99.5 / 99.5 / 100 / 100 %). ``retries=0`` and the overt mode run the caller's relaxation. Its
#: retries are those of :data:`POSE_RETRIES` after the first (:func:`reach_attempts`): leaving out that
#: 10-step copy cut ``reach_many``'s CPU per pose by 0 / 8 / 14 / 10 / 4 / 20 % (panda, ur5, kinova,
#: xarm, z1, iCub arm; the least of 4 interleaved runs), as many poses reached.
POSE_FIRST = Retry(f"the paper's isotropic spring (k = {PAPER_STIFFNESS:g} N/m) on the caller's grid without "
                   "step control, up to 20 Gauss-Newton relaxations at t = T damped by the error "
                   f"(Levenberg-Marquardt, {POSE_LEVENBERG:g} |e|^2), with a pull to the start (1 N m/rad)", 1,
                   "start", 1.0, stiffness=Stiffness(k=PAPER_STIFFNESS, normalised=False), **_SHORT_SETTINGS)


def retries_for(contributions: Sequence[object]) -> tuple[Retry, ...]:
    """:data:`POSE_RETRIES` for a reach with a full target rotation among its goals and fields, else :data:`RETRIES`."""
    pose = any(isinstance(c, Orientation) and c.rotation is not None for c in contributions)
    return POSE_RETRIES if pose else RETRIES


class ReachAttempts(NamedTuple):
    """The relaxations of a reach with retries: the one it runs first, and the retries that may follow it."""

    first: Retry | None  # None: the caller's relaxation
    retries: tuple[Retry, ...]  # a reach's ``retries=N`` runs the first N of them after ``first``


def reach_attempts(contributions: Sequence[object], *, mode: str, poses: bool = False) -> ReachAttempts:
    """The relaxations of a reach with retries, towards the goals and fields ``contributions`` (``poses``: pose goals).

    A covert reach with a full target rotation runs :data:`POSE_FIRST` first and then the retries of
    :data:`POSE_RETRIES` after its first: POSE_FIRST is that retry on the caller's grid, and its
    10-step copy ran nearly the same relaxation again (the same one when the caller's grid has 10 steps
    or more). Every other reach runs the caller's relaxation first, then all of
    :func:`retries_for`'s. A reach with ``retries=0`` runs the caller's relaxation alone.
    """
    table = POSE_RETRIES if poses else retries_for(contributions)
    if mode == "covert" and table is POSE_RETRIES:
        return ReachAttempts(POSE_FIRST, POSE_RETRIES[1:])
    return ReachAttempts(None, table)


def default_retries(contributions: Sequence[object], *, mode: str, poses: bool = False) -> int:
    """A reach's ``retries`` when the caller gives none: all of :func:`reach_attempts`' retries, none in paper mode."""
    return 0 if mode == "paper" else len(reach_attempts(contributions, mode=mode, poses=poses).retries)


MODES = {"covert": COVERT, "overt": OVERT, "paper": PAPER}
DEFAULT_RANGE = JointRange()  # the default joint range: stops at the limits

__all__ = ["COVERT", "DEFAULT_RANGE", "MODES", "OVERT", "PAPER", "PAPER_RANGE", "PAPER_STIFFNESS", "POSE_FIRST",
           "POSE_RESTARTS", "POSE_LEVENBERG", "POSE_RETRIES", "RANDOM_RESTARTS", "RESTART_WITHIN", "RETRIES",
           "ReachAttempts", "Retry", "default_retries", "reach_attempts", "retries_for"]
