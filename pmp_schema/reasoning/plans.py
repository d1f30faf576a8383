"""Plans as the search sees them: steps of real actions, their simulated cost, and the plans considered."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pmp_schema.reasoning.outcome import VirtualAction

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
