"""Results of reasoning: virtual (simulated) actions, real (executed) actions, and the outcome of a goal."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from pmp_schema.network.rollout import Rollout
from pmp_schema.reasoning.imagined import ImaginedWorld

if TYPE_CHECKING:
    from pmp_schema.reasoning.plans import Considered, Step


@dataclass(frozen=True)
class VirtualAction:
    """One simulated action: a covert body-schema rollout (and, for a push, a pushing-network prediction).

    Attributes:
        kind: "reach", "grasp", "insert" or "push".
        effector: the effector coupled to the goal.
        goal: what the action aimed at, in words (e.g. "insert face into body").
        residual: the forward model's final distance to the goal (m); for a push, the body schema's
            tracking residual at the end of the virtual trajectory.
        feasible: whether the simulation says the action would succeed.
        world: the imagined world after the action.
        plan: the candidate plan it belongs to ("default", "push body with l_hand", ...).
        path: the simulated effector path (m, (N, 3)), for pictures.
        predicted_path: for a push, the object's predicted path (m, (M, 3)); else empty.
        rollouts: the covert rollouts behind the action, in order.
        why: for an infeasible action, what made it so.
        units: for a push, the unit forces it takes (the world pushes one per round).

    """

    kind: str
    effector: str
    goal: str
    residual: float
    feasible: bool
    world: ImaginedWorld
    plan: str
    path: np.ndarray
    predicted_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    rollouts: tuple[Rollout, ...] = ()
    why: str = ""
    units: float = 0.0

    def summary(self) -> str:
        """One line: goal, effector, verdict and residual."""
        verdict = "feasible" if self.feasible else "INFEASIBLE"
        extra = f" ({self.why})" if self.why else ""
        return f"[{self.plan}] {self.kind} {self.goal} with {self.effector}: {verdict}, residual " \
               f"{1000 * self.residual:.1f} mm{extra}"


@dataclass(frozen=True)
class RealAction:
    """One action executed in the world.

    Attributes:
        kind: "reach", "grasp", "carry", "insert", "release", "push", "retract", "attach", "detach" or
            "explore" (an exploratory grasp, to learn whether the object affords grasping).
        effector: the effector that acted.
        goal: what it aimed at, in words.
        commanded: the path sent to the effector (m, (N, 3)).
        final_position: where the effector ended (m, (3,)).
        ok: whether the world did what was intended (a grasp engaged, a push moved the object, ...).
        rollouts: the overt body-schema rollouts that drove it (for animation).
        objects: every object's perceived position once the action was done (m, (3,)).

    """

    kind: str
    effector: str
    goal: str
    commanded: np.ndarray
    final_position: np.ndarray
    ok: bool = True
    rollouts: tuple[Rollout, ...] = ()
    objects: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass(frozen=True)
class Outcome:
    """What :meth:`Agent.achieve` did.

    Attributes:
        goal: the goal.
        success: whether the goal was achieved in the world (for an assembly: the screw's tip ends
            within the tolerance of the hole).
        reason: why not, naming the simulated action that failed and its residual; "" on success.
        virtual_actions: every simulated action, in the order they were simulated.
        plan: the chosen plan, one line per step; empty when no plan was found.
        real_actions: the actions executed in the world, in order; empty when nothing was executed.
        simulations: how many covert rollouts and pushing-network predictions were run.
        simulation_time: wall time spent simulating (s).
        execution_time: wall time spent executing in the world (s).
        distance: for an assembly, the final distance between the screw's tip and the hole (m).
        steps: the chosen plan's steps, each with the virtual actions that simulated it.
        cost: the chosen plan's simulated cost (action units: real actions, effort, residual); inf if none.
        considered: every candidate plan the search judged, in order; a rejected one names the
            simulation that rejected it.
        explorations: the exploratory actions done in the world to learn an affordance, in words.
        expanded: imagined states the searches expanded.
        limit: the search limit that stopped a search without a plan ("" if none did).
        world_time: physical time the real actions lasted in the world (s): the robot's time.

    """

    goal: object
    success: bool
    reason: str
    virtual_actions: tuple[VirtualAction, ...]
    plan: tuple[str, ...]
    real_actions: tuple[RealAction, ...]
    simulations: int
    simulation_time: float
    execution_time: float
    distance: float = float("nan")
    steps: tuple[Step, ...] = ()
    cost: float = float("inf")
    considered: tuple[Considered, ...] = ()
    explorations: tuple[str, ...] = ()
    expanded: int = 0
    limit: str = ""
    world_time: float = 0.0

    @property
    def pushed(self) -> bool:
        """Whether any push was simulated."""
        return any(v.kind == "push" for v in self.virtual_actions)

    def summary(self) -> list[str]:
        """Human-readable lines: virtual actions, plans considered, the plan chosen, real actions, verdict."""
        lines = [f"{i + 1}. {v.summary()}" for i, v in enumerate(self.virtual_actions)]
        if self.considered:
            lines += ["plans considered:", *(f"  - {c.summary()}" for c in self.considered)]
        lines += [f"explored: {e}" for e in self.explorations]
        cost = f" (cost {self.cost:.2f})" if np.isfinite(self.cost) else ""
        lines += [f"plan: {' -> '.join(self.plan) if self.plan else 'none'}{cost}"]
        lines += [f"executed: {', '.join(f'{a.kind} ({a.effector})' for a in self.real_actions) or 'nothing'}"]
        verdict = "SUCCESS" if self.success else f"FAILURE: {self.reason}"
        lines += [verdict]
        if np.isfinite(self.distance):
            lines += [f"screw-hole distance {1000 * self.distance:.1f} mm"]
        stop = f", stopped by its {self.limit} limit" if self.limit else ""
        lines += [f"search: {len(self.considered)} candidates judged, {self.expanded} imagined states expanded{stop}"]
        lines += [f"{self.simulations} simulated actions in {1000 * self.simulation_time:.1f} ms; "
                  f"execution {1000 * self.execution_time:.1f} ms ({self.world_time:.1f} s of the robot's time)"]
        return lines
