"""The search over imagined actions: bounded best-first search for the cheapest plan that realises an assembly.

Every state is an imagined world; every candidate action is expanded from working memory, gated by the
object's affordances, and simulated (covert reaches of the body schema, the pushing network's predicted
motion) before its state is kept. No hand has a role: which hand assembles, which pushes and with what
comes out of the simulations and the costs.
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from pmp_schema.actions import directions
from pmp_schema.errors import InvalidParameterError
from pmp_schema.reasoning import clearing
from pmp_schema.reasoning.goals import Assemble
from pmp_schema.reasoning.imagine import ImaginedWorld
from pmp_schema.reasoning.imagine_push import PushGoal
from pmp_schema.reasoning.outcome import (
    ACTION_COST,
    ASSEMBLY_ACTIONS,
    EXPLORATION_ACTIONS,
    Considered,
    SearchResult,
    Step,
    VirtualAction,
    step_cost,
)
from pmp_schema.reasoning.simulate import Deliberation


@dataclass(frozen=True)
class Limits:
    """Bounds on one search.

    Attributes:
        depth: most steps in a plan.
        simulations: most covert rollouts and predictions the search may run.
        states: most imagined states it may expand.

    """

    depth: int = 4
    simulations: int = 4000
    states: int = 40

    def __post_init__(self) -> None:
        for name in ("depth", "simulations", "states"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise InvalidParameterError(f"search limit {name} must be a positive integer, got {v!r}")


@dataclass(order=True)
class _Node:
    priority: float
    order: int
    cost: float = field(compare=False)
    world: ImaginedWorld = field(compare=False)
    steps: tuple[Step, ...] = field(compare=False)
    done: bool = field(compare=False, default=False)


class PlanSearch:
    """Best-first search (A*, with the assembly still to come as the heuristic) over imagined states.

    Args:
        think: the deliberation (simulator, working memory, pushing network, log of virtual actions).
        goal: the assembly.
        hands: the hands that may act (assemble, push, hold a tool).
        assemblers: the hands that may carry the part (``goal.effector`` if given, else ``hands``).
        tools: the tool names the agent may pick up; a hand may hold one when the world has an
            effector for its tip.
        world_effectors: the world's effectors, and the tool tips it can make effectors when a hand picks
            a tool up.
        q: the body's configuration at the start of every action.
        limits: the bounds.
        context: what the search starts from, in words ("default" for the first look, "after pushing", ...);
            it labels the candidates and the virtual actions.

    """

    def __init__(self, think: Deliberation, goal: Assemble, *, hands: Sequence[str], assemblers: Sequence[str],
                 tools: Sequence[str], world_effectors: Sequence[str], q: np.ndarray, limits: Limits,
                 context: str = "default") -> None:
        self.think, self.goal, self.q, self.limits, self.context = think, goal, q, limits, context
        self.hands, self.assemblers = tuple(hands), tuple(assemblers)
        self.tools, self.world_effectors = tuple(tools), tuple(world_effectors)
        self.considered: list[Considered] = []
        self._probes: dict[tuple, PushGoal] = {}
        self._counter = itertools.count()
        self._cut = False

    # -- the loop -------------------------------------------------------------------------------------
    def run(self, start: ImaginedWorld) -> SearchResult:
        """Search from an imagined world; returns the cheapest plan found within the limits."""
        sims0 = self.think.sim.count
        frontier = [_Node(self._heuristic(start), next(self._counter), 0.0, start, ())]
        expanded, limit = 0, ""
        while frontier:
            node = heapq.heappop(frontier)
            if node.done:
                return self._result(node.steps, node.cost, expanded, sims0, "")
            if expanded >= self.limits.states:
                limit = "states"
                break
            if self.think.sim.count - sims0 >= self.limits.simulations:
                limit = "simulations"
                break
            expanded += 1
            for child in self._expand(node):
                heapq.heappush(frontier, child)
        if not limit and self._cut:
            limit = "depth"
        return self._result(None, float("inf"), expanded, sims0, limit)

    def _result(self, plan: tuple[Step, ...] | None, cost: float, expanded: int, sims0: int,
                limit: str) -> SearchResult:
        return SearchResult(plan=plan, cost=cost, considered=tuple(self.considered), expanded=expanded,
                            simulations=self.think.sim.count - sims0, limit=limit)

    def _heuristic(self, world: ImaginedWorld) -> float:
        # Still to come: the assembly, and putting down every tool held (never overestimates).
        return ACTION_COST * (ASSEMBLY_ACTIONS + len(world.tools))

    def _child(self, node: _Node, step: Step, world: ImaginedWorld, *, done: bool = False) -> _Node:
        cost = node.cost + step.cost
        self.considered.append(Considered((*node.steps, step), True, cost, context=self.context))
        priority = cost + (0.0 if done else self._heuristic(world))
        return _Node(priority, next(self._counter), cost, world, (*node.steps, step), done)

    def _reject(self, node: _Node, step: Step, why: str, rejected_by: VirtualAction | None = None) -> None:
        self.considered.append(Considered((*node.steps, step), False, node.cost + step.cost, rejected_by, why,
                                          context=self.context))

    def _label(self, node: _Node) -> str:
        return " -> ".join(s.describe() for s in node.steps) or self.context

    # -- expansion ------------------------------------------------------------------------------------
    def _expand(self, node: _Node) -> list[_Node]:
        children: list[_Node] = []
        room = self.limits.depth - len(node.steps)
        last = node.steps[-1].kind if node.steps else ""
        with self.think.sim.wielding(node.world.tools) as tips:
            if not node.world.tools:
                children += self._assemblies(node)
            if children:
                return children  # the assembly is feasible here: changing the world first only adds cost
            if self.think.pushes is not None:
                if room >= 2 + len(node.world.tools):
                    children += self._pushes(node, tips)
                else:
                    self._cut = True  # a push might have helped, but the plan would be too long
        if last != "attach":
            for hand, tool in node.world.tools.items():
                step = Step("detach", hand, hand, tool=tool, cost=ACTION_COST)
                children.append(self._child(node, step, node.world.wielding(hand, None)))
        if room >= 4 and last not in ("detach", "attach"):
            children += self._attachments(node)
        return children

    def _grasp_gate(self) -> tuple[bool, bool]:
        """(may the part be grasped, must it be tried first): the action hub, or an untried affordance."""
        part = self.think.memory[self.goal.part]
        if part.affords("grasp"):
            return True, False
        return "grasp" not in part.tried, True

    def _assemblies(self, node: _Node) -> list[_Node]:
        allowed, explore = self._grasp_gate()
        out = []
        for hand in self.assemblers:
            step = Step("assemble", hand, hand, obj=self.goal.part, into=self.goal.into, explore=explore)
            if not allowed:
                self._reject(node, step, f"{self.goal.part} does not afford grasp (an earlier grasp failed)")
                continue
            virtual = self.think.assembly(self.goal, hand, node.world, self.q, self._label(node))
            actions = ASSEMBLY_ACTIONS + (EXPLORATION_ACTIONS if explore else 0)
            step = Step("assemble", hand, hand, obj=self.goal.part, into=self.goal.into, explore=explore,
                        virtual=virtual, cost=step_cost(actions, virtual))
            if virtual[-1].feasible and virtual[-1].kind == "insert":
                out.append(self._child(node, step, virtual[-1].world, done=True))
            else:
                self._reject(node, step, f"simulated {virtual[-1].summary()}", virtual[-1])
        return out

    def _pushers(self, node: _Node, tips: dict[str, str]) -> list[tuple[str, str]]:
        """(hand, effector) pairs that may push: bare hands, and the tips of the tools held.

        Right after picking a tool up only its tip pushes: a bare hand's push was judged before the pick-up.
        """
        if node.steps and node.steps[-1].kind == "attach":
            hand = node.steps[-1].hand
            return [(hand, tips[hand])]
        bare = [(h, h) for h in self.hands if h not in node.world.tools and h not in node.world.held]
        return bare + [(h, tips[h]) for h in node.world.tools]

    def _probe(self, obj: str, toward: np.ndarray, hand: str, world: ImaginedWorld) -> PushGoal:
        key = (obj, hand, tuple(np.round(toward, 3)),
               tuple((n, *np.round(p, 4)) for n, p in sorted(world.positions.items())))
        if key not in self._probes:
            assert self.think.pushes is not None
            self._probes[key] = self.think.pushes.goal_for(
                obj, toward, world, lambda w: self.think.assembly_probe(self.goal, hand, w, self.q))
        return self._probes[key]

    def _pushes(self, node: _Node, tips: dict[str, str]) -> list[_Node]:
        """Pushes of the goal's objects towards each other or the assembling hand; else in sampled directions.

        Only when neither way gives a push goal are the direction neurons around the object tried
        (:data:`~pmp_schema.actions.directions.PREFERRED`, those not already tried): each costs a probe
        of covert assemblies along its predicted path.
        """
        out, tried = [], []
        im = node.world
        home = self.think.sim.schema.forward(self.q)
        needed: list[tuple[str, str, list[np.ndarray]]] = []
        for obj, other in ((self.goal.into, self.goal.part), (self.goal.part, self.goal.into)):
            if not self.think.memory[obj].affords("push"):
                continue
            for assembler in self.assemblers:
                here = self.think.assembly_probe(self.goal, assembler, im, self.q)
                if here.feasible:
                    continue  # the assembly is feasible where the objects are: no push is needed for it
                if obj == self.goal.into and here.failed_at is not None and here.failed_at < 2:
                    continue  # the hand cannot pick the part up: moving the other object cannot help
                towards = [im.position(other)[:2]]
                if np.linalg.norm(home[assembler][:2] - towards[0]) > 0.05:
                    towards.append(home[assembler][:2])
                needed.append((obj, assembler, towards))
                for toward in towards:
                    out += self._towards(node, tips, obj, toward, assembler, tried)
        if out:
            return out
        for obj, assembler, towards in needed:
            for toward in _sampled(im.position(obj)[:2], towards):
                out += self._towards(node, tips, obj, toward, assembler, tried)
        return out

    def _towards(self, node: _Node, tips: dict[str, str], obj: str, toward: np.ndarray, assembler: str,
                 tried: list) -> list[_Node]:
        """Pushes of ``obj`` towards a point, to where the assembly with ``assembler`` becomes feasible."""
        pg = self._probe(obj, toward, assembler, node.world)
        if pg.target is None:
            out = self._clear(node, tips, obj, toward, tried)
            # Where the object would have to go does not depend on who pushes: judged once.
            where = f"towards ({toward[0]:+.2f}, {toward[1]:+.2f})"
            self._reject(node, Step("push", "", "", obj=obj),
                         f"no point of the predicted path of {obj} {where} makes the assembly with "
                         f"{assembler} feasible (best residual {1000 * pg.residual:.1f} mm over "
                         f"{pg.probes} probes)")
            return out
        out = []
        for hand, eff in self._pushers(node, tips):
            if any(o == obj and e == eff and np.linalg.norm(t - pg.target) < 0.01 for o, e, t in tried):
                continue
            tried.append((obj, eff, pg.target))
            out += self._push(node, hand, eff, obj, pg.target, tips=tips, tried=tried)
        return out

    def _kept(self, node: _Node) -> tuple[str, ...]:
        """The objects never pushed aside: the goal's, and those the plan has pushed already."""
        return (self.goal.part, self.goal.into, *(s.obj for s in node.steps if s.kind == "push"))

    def _clear(self, node: _Node, tips: dict[str, str], obj: str, toward: np.ndarray, tried: list) -> list[_Node]:
        """Pushes that take a third object out of the way of pushing ``obj`` towards ``toward``."""
        out = []
        for blocker in clearing.blockers(obj, toward, node.world, self._kept(node)):
            memory = self.think.memory[blocker]
            if not memory.affords("push"):
                self._reject(node, Step("push", "", "", obj=blocker), f"{blocker} is in the way of pushing {obj} "
                             f"and does not afford push")
                continue
            way = (node.world.position(obj), toward)
            out += self._aside(node, tips, blocker, way, tried)
        return out

    def _aside(self, node: _Node, tips: dict[str, str], blocker: str, way: tuple[np.ndarray, np.ndarray],
               tried: list) -> list[_Node]:
        """Pushes of a blocker out of a way, by every pusher, each (object, effector, goal) tried once."""
        out = []
        half = 0.5 * float(np.hypot(*self.think.memory[blocker].extents[:2]))
        for target in clearing.aside(blocker, way, node.world, self.think.world.table, half):
            for hand, eff in self._pushers(node, tips):
                if any(o == blocker and e == eff and np.linalg.norm(t - target) < 0.01 for o, e, t in tried):
                    continue
                tried.append((blocker, eff, target))
                out += self._push(node, hand, eff, blocker, target)
        return out

    def _push(self, node: _Node, hand: str, eff: str, obj: str, target: np.ndarray, *,
              tips: dict[str, str] | None = None, tried: list | None = None) -> list[_Node]:
        """A push simulated; one whose hand would come down on a third object, with ``tips``, clears it first."""
        assert self.think.pushes is not None
        reach, push = self.think.pushes.simulate(eff, obj, target, node.world, self.q, self._label(node))
        virtual = (reach,) if push is None else (reach, push)
        units = push.units if push is not None else 0.0
        step = Step("push", hand, eff, obj=obj, target=(float(target[0]), float(target[1])), virtual=virtual,
                    cost=step_cost(max(1.0, float(np.ceil(units - 1e-6))), virtual))
        if push is None or not push.feasible:
            failed = virtual[-1]
            self._reject(node, step, f"simulated {failed.summary()}", failed)
            blocked = self.think.pushes.hand_blocker(obj, target, node.world) if tips is not None else None
            if blocked is None:
                return []
            why = ("is the goal's own or pushed already in this plan" if blocked.blocker in self._kept(node)
                   else "does not afford push" if not self.think.memory[blocked.blocker].affords("push") else "")
            if why:
                self._reject(node, Step("push", "", "", obj=blocked.blocker), f"{blocked.blocker} is where the "
                             f"hand must come down to push {obj}, and {why}")
                return []
            # The hand's way: from where it comes down behind the object to where the object goes.
            return self._aside(node, tips, blocked.blocker, (blocked.spot, target), [] if tried is None else tried)
        return [self._child(node, step, push.world)]

    def _attachments(self, node: _Node) -> list[_Node]:
        out = []
        for tool in self.tools:
            if tool in node.world.tools.values():
                continue
            for hand in self.hands:
                if hand in node.world.tools or hand in node.world.held:
                    continue
                if f"{hand}_{tool}_tip" not in self.world_effectors:
                    continue  # the world has no effector for the tip; the agent's outcome says so
                step = Step("attach", hand, hand, tool=tool, cost=ACTION_COST)
                out.append(self._child(node, step, node.world.wielding(hand, tool)))
        return out


#: How far (m) a sampled direction's point lies from the object (the push stops where the table or another
#: object ends it, see :meth:`~pmp_schema.reasoning.imagine_push.ImaginedPush.far_goal`).
SAMPLED_REACH = 0.5


def _sampled(start: np.ndarray, towards: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Points along the direction neurons around ``start`` more than half their spacing from every way tried."""
    tried = [np.arctan2(*(np.asarray(t) - start)[::-1]) for t in towards]
    out = []
    for angle in directions.PREFERRED:
        if all(abs(np.angle(np.exp(1j * (float(angle) - t)))) > np.pi / 8 for t in tried):
            out.append(start + SAMPLED_REACH * directions.unit(float(angle))[:2])
    return out
