"""What exploring and pushing to a goal report."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pmp_schema.actions.planning import PushPlan
from pmp_schema.actions.strokes import Stroke
from pmp_schema.network.rollout import Rollout


@dataclass(frozen=True)
class Exploration:
    """What one exploration of an object taught the pushing network.

    Attributes:
        object: the world's name of the object.
        effector: the effector that pushed.
        neuron: the pushing neuron that codes the object afterwards.
        predicted: the mobility the network predicted before the first push (m per unit push), or None.
        grew_at: index of the push after which the pushing SOM grew, or None (no growth).
        displacements: direction index (0-7, 45 degrees apart) -> observed displacement of each of its
            unit pushes (m).
        skipped: (direction index, push index) of pushes whose approach point the body schema could not
            reach, even after the object was put back.
        recentred: how many times the object was put back where the exploration began.
        mobility: P for the object after the exploration (m per unit push).

    """

    object: str
    effector: str
    neuron: int
    predicted: float | None
    grew_at: int | None
    displacements: dict[int, tuple[float, ...]]
    skipped: tuple[tuple[int, int], ...]
    recentred: int
    mobility: float

    @property
    def grew(self) -> bool:
        """Whether the pushing SOM grew a neuron for this object."""
        return self.grew_at is not None

    @property
    def observed(self) -> np.ndarray:
        """Every observed displacement per unit push (m), in the order of the pushes."""
        return np.array([d for ds in self.displacements.values() for d in ds])

    @property
    def mean(self) -> float:
        """Mean displacement per unit push that the world showed during the exploration (m)."""
        return float(self.observed.mean())


@dataclass(frozen=True)
class PushRound:
    """One round of goal-directed pushing: a plan, the part of it executed, and what happened.

    Attributes:
        plan: the plan made from the object's perceived position at the start of the round.
        executed: rows of the plan's virtual trajectory driven in this round.
        stroke: what the stroke did in the world.
        predicted: where the plan predicted the object would be after the executed part (m, (3,)).

    """

    plan: PushPlan
    executed: int
    stroke: Stroke
    predicted: np.ndarray

    @property
    def predicted_displacement(self) -> float:
        """How far the plan predicted the object would move in this round (m)."""
        return float(np.linalg.norm((self.predicted - self.stroke.before)[:2]))

    @property
    def prediction_error(self) -> float:
        """Distance between the predicted and the perceived position after the round (m)."""
        return float(np.linalg.norm((self.stroke.after - self.predicted)[:2]))


@dataclass(frozen=True)
class PushOutcome:
    """The result of :meth:`PushingNetwork.push`.

    Attributes:
        object: the object's name.
        effector: the effector that pushed.
        goal: the goal (m, (3,)).
        positions: (rounds + 1, 3) perceived object positions, before the first round and after each (m).
        rounds: the rounds, in order.
        tolerance: the distance to the goal that counts as arrived (m).
        reason: "arrived", "rounds" (the bound on rounds was used up), "refused" (the next stroke was
            not done: the body schema could not reach its approach point, or imagination judged the
            stroke failed; :attr:`refused` says which) or "contradiction" (the object moved unlike the
            prediction, beyond the network's stopping bound: the push stopped, to explore it again).
        rollouts: every body-schema rollout driven in the world, in order (for animation).
        round_ends: for each round, how many of ``rollouts`` had been driven when it ended.
        refused: for a push that ended "refused", why the stroke was not done, in words; else "".

    """

    object: str
    effector: str
    goal: np.ndarray
    positions: np.ndarray
    rounds: tuple[PushRound, ...]
    tolerance: float
    reason: str
    rollouts: tuple[Rollout, ...] = field(repr=False, default=())
    round_ends: tuple[int, ...] = ()
    refused: str = ""

    @property
    def final_error(self) -> float:
        """Distance of the object from the goal at the end (m)."""
        return float(np.linalg.norm(self.positions[-1, :2] - self.goal[:2]))

    @property
    def arrived(self) -> bool:
        """Whether the object ended within the tolerance of the goal."""
        return self.final_error <= self.tolerance

    @property
    def n_rounds(self) -> int:
        """Number of rounds (plan, push, re-perceive) executed."""
        return len(self.rounds)
