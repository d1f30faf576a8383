"""Results of reasoning: virtual (simulated) and real (executed) actions, plans and their cost, a goal's outcome."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pmp_schema.network.rollout import Rollout
from pmp_schema.reasoning.imagine import ImaginedWorld
from pmp_schema.reasoning.real import RealAction
from pmp_schema.world.execution import Contact, Execution

#: Cost of one real action (the unit of plan cost).
ACTION_COST = 1.0
#: Cost per metre of simulated effector path (effort).
EFFORT_COST = 1.0
#: Cost per metre of the largest simulated residual.
RESIDUAL_COST = 10.0
#: Real actions of an assembly: grasp, carry, insert, release.
ASSEMBLY_ACTIONS = 4
#: Real actions of an exploratory grasp before the part may be assembled: reach, grasp, let go.
EXPLORATION_ACTIONS = 3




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
class Step:
    """One step of a plan: a few real actions, with the virtual actions that simulated them.

    Attributes:
        kind: "push", "assemble", "attach" or "detach".
        hand: the hand that acts (for a push with a tool: the hand that holds it).
        effector: the effector coupled to the goal (the hand, or a tool's tip for a push).
        obj: the object acted on: pushed, or the part assembled ("" for attach and detach).
        target: for a push, the object's goal (x, y) (m); None for a push judged before any goal was found.
        tool: for attach and detach, the tool's name.
        explore: for an assembly, the part's grasp affordance is untried: try a grasp in the world first.
        virtual: the virtual actions that simulated the step.
        cost: the step's simulated cost (see :func:`step_cost`).
        into: for an assembly, the object the part goes into.

    """

    kind: str
    hand: str
    effector: str
    obj: str = ""
    target: tuple[float, float] | None = None
    tool: str = ""
    explore: bool = False
    virtual: tuple[VirtualAction, ...] = ()
    cost: float = 0.0
    into: str = ""

    def describe(self) -> str:
        """The step in words, e.g. "push body to (-0.270, -0.138) with l_hand"."""
        if self.kind == "push":
            if self.target is None:
                return f"push {self.obj}"
            by = self.hand if self.effector == self.hand else f"the {self.effector.split('_')[-2]} in {self.hand}"
            return f"push {self.obj} to ({self.target[0]:+.3f}, {self.target[1]:+.3f}) with {by}"
        if self.kind == "assemble":
            first = f"try grasping {self.obj} with {self.hand}, then " if self.explore else ""
            return f"{first}assemble {self.obj} into {self.into} with {self.hand}"
        if self.kind == "attach":
            return f"pick up the {self.tool} with {self.hand}"
        return f"put the {self.tool} in {self.hand} down"


def step_cost(actions: float, virtual: tuple[VirtualAction, ...]) -> float:
    """Real actions, plus effort (simulated path length) and the largest residual, in action units."""
    effort = sum(float(np.linalg.norm(np.diff(v.path, axis=0), axis=1).sum()) for v in virtual if len(v.path) > 1)
    residual = max((v.residual for v in virtual), default=0.0)
    return ACTION_COST * actions + EFFORT_COST * effort + RESIDUAL_COST * residual


@dataclass(frozen=True)
class Considered:
    """A candidate plan the search simulated, and what the simulation said of it.

    Attributes:
        steps: the plan as far as it was simulated (its last step is the one judged).
        feasible: whether the simulation says its last step works.
        cost: its cost so far (action units).
        rejected_by: for an infeasible candidate, the virtual action that failed, if one was run.
        why: for an infeasible candidate, why, in words (names the simulation and its residual).
        context: what the search that judged it started from ("default", "after pushing", ...).

    """

    steps: tuple[Step, ...]
    feasible: bool
    cost: float
    rejected_by: VirtualAction | None = None
    why: str = ""
    context: str = "default"

    def summary(self) -> str:
        """One line: the plan, and its cost or what rejected it."""
        plan = f"[{self.context}] " + " -> ".join(s.describe() for s in self.steps)
        if self.feasible:
            return f"{plan}: feasible, cost {self.cost:.2f}"
        return f"{plan}: REJECTED, {self.why}"


@dataclass(frozen=True)
class SearchResult:
    """What the search found.

    Attributes:
        plan: the cheapest plan found, or None.
        cost: its cost (action units); inf without a plan.
        considered: every candidate judged, in the order judged.
        expanded: how many imagined states were expanded.
        simulations: covert rollouts and pushing-network predictions the search ran.
        limit: which limit stopped the search ("depth", "simulations", "states"), or "" if none did.

    """

    plan: tuple[Step, ...] | None
    cost: float
    considered: tuple[Considered, ...]
    expanded: int
    simulations: int
    limit: str = ""

    def reason(self) -> str:
        """Why no plan was found: each rejected candidate's verdict, the limit that stopped the search."""
        seen: list[str] = []
        for c in self.considered:
            if not c.feasible and c.summary() not in seen:
                seen.append(c.summary())
        lines = seen[:8] + ([f"and {len(seen) - 8} more"] if len(seen) > 8 else [])
        stop = f"; the search stopped at its {self.limit} limit" if self.limit else ""
        return "no plan found: " + "; ".join(lines) + stop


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
    def executions(self) -> tuple[Execution, ...]:
        """Every execution by the robot's own body, in order (empty with floating effectors)."""
        return tuple(ex for a in self.real_actions for ex in a.executions)

    @property
    def deviation(self) -> float:
        """Largest distance between an executed and an imagined hand path over the real actions (m); nan if none."""
        return max((a.deviation for a in self.real_actions if a.executions), default=float("nan"))

    @property
    def unpredicted(self) -> tuple[Contact, ...]:
        """The contacts during the real actions that imagination did not predict, in order."""
        return tuple(c for a in self.real_actions for c in a.unpredicted)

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
        if self.executions:
            odd = self.unpredicted
            lines += [f"the robot's body: hands within {1000 * self.deviation:.1f} mm of the imagined paths over "
                      f"{len(self.executions)} executions; {len(odd)} contacts imagination did not predict"
                      + (f" ({', '.join(sorted({f'{c.link} on {c.other}' for c in odd}))})" if odd else "")]
        if np.isfinite(self.distance):
            lines += [f"screw-hole distance {1000 * self.distance:.1f} mm"]
        stop = f", stopped by its {self.limit} limit" if self.limit else ""
        lines += [f"search: {len(self.considered)} candidates judged, {self.expanded} imagined states expanded{stop}"]
        lines += [f"{self.simulations} simulated actions in {1000 * self.simulation_time:.1f} ms; "
                  f"execution {1000 * self.execution_time:.1f} ms ({self.world_time:.1f} s of the robot's time)"]
        return lines


@dataclass
class Trace:
    """What the searches of one goal considered, and the steps executed so far (the agent's record)."""

    steps: list[Step] = field(default_factory=list)
    considered: list[Considered] = field(default_factory=list)
    explorations: list[str] = field(default_factory=list)
    expanded: int = 0
    limit: str = ""

    def add(self, found: SearchResult) -> None:
        """Fold one search's candidates and counts in."""
        self.considered += found.considered
        self.expanded += found.expanded
        self.limit = found.limit
