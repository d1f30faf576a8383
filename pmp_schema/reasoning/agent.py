"""The agent: finds out by embodied simulation whether a goal can be realised, and how, before acting.

One look goes down the layers once: perceive (what the world's perception returns, into working memory,
the goal's words resolved by resonance) -> search (imagined actions in an imagined world) -> act (the
plan's real actions) -> learn (a push that contradicts its prediction is explored again); then the
agent looks again and plans the rest from what it sees.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from pmp_schema.actions.action_hub import ActionHub
from pmp_schema.actions.results import PushOutcome
from pmp_schema.concepts import ConceptNetwork
from pmp_schema.errors import InvalidParameterError, UnknownEffectorError
from pmp_schema.reasoning import learn, perceive
from pmp_schema.reasoning.act import Executor
from pmp_schema.reasoning.arguments import check_agent
from pmp_schema.reasoning.goals import Assemble, Goal, Grasp, Push, Reach
from pmp_schema.reasoning.imagine import Simulator, table_obstacle
from pmp_schema.reasoning.imagine_push import MAX_PUSH_UNITS
from pmp_schema.reasoning.memory import SiteKnowledge, WorkingMemory
from pmp_schema.reasoning.outcome import Outcome, SearchResult, Step, Trace
from pmp_schema.reasoning.search import Limits, PlanSearch
from pmp_schema.reasoning.simulate import Deliberation
from pmp_schema.robots.tools import Tool
from pmp_schema.schema import BodySchema
from pmp_schema.world import rebuild

#: Largest screw-hole distance (m) that counts as assembled.
ASSEMBLED = 0.01
#: How many times the agent looks again after a push and plans the rest from what it sees.
REPLANS = 2
#: Bound on the rounds of a real push (one unit force each): the simulated bound, with room for corrections.
PUSH_ROUNDS = MAX_PUSH_UNITS + 10
#: How many times one goal may send the agent back to exploring an object whose push contradicted it.
REEXPLORES = 2


class Agent:
    """A robot that reasons through embodied simulation (the paper's Fig. 10).

    Args:
        schema: the body schema; covert (simulated) and overt (executed) actions use the same network.
        concepts: the concept network that recognises the objects.
        pushing: the pushing network (its forward/inverse model of pushing); ``None``: cannot push.
        world: the tabletop where real actions happen.
        actions: the action hub whose neurons give the affordances; by default the pushing network's
            (a fresh one without a pushing network). Exploratory grasps are learnt into it.
        tools: tool name -> tool the agent may pick up (e.g. ``{"stick": pmp.robots.tool("stick")}``);
            picking one up makes its tip, ``"<hand>_<tool>_tip"``, an effector of the world (a world
            built without it is rebuilt with it, see :func:`~pmp_schema.world.rebuild.add_tool_tip`).
        q0: the body's configuration at the start (default: its home posture).
        limits: bounds on the search (depth, simulations, imagined states).
        sites: what the agent knows of fixing sites (learnt from one seen example per shape class; a
            class it meets for the first time is learnt on the first look).
        seed: seeds the agent's own draws (the noise with which a demonstration's sites are seen).
        body_volume: imagined movements keep every link of the body out of the table top (the body's
            collision geometry; slower): a plan that needs the forearm through the table is rejected in
            imagination, with that reason. Default: when the world has the robot's own body, which then
            keeps every link out of the table top when it acts too.
        self_collision: imagined movements keep the body out of itself too
            (:class:`~pmp_schema.fields.SelfCollision`, with ``body_volume``): a plan that needs the
            chest into the hips is rejected in imagination, with that reason. Off by default: from a
            start out of itself, 19 of 20 of the iCub's imagined table reaches put the chest into its
            hips or a forearm into its torso without it, 8 of 20 are feasible with it (none into
            itself), at 10-400 ms an imagined reach that is feasible and 0.6-1.8 s one that is not,
            against 10 ms without.

    Raises:
        UnknownEffectorError: a schema effector the world does not have.
        InvalidTypeError: a part of the wrong type (see :func:`~pmp_schema.reasoning.arguments.check_agent`).
        InvalidParameterError: ``self_collision`` not a bool, or True without ``body_volume``.

    """

    def __init__(
        self,
        schema: BodySchema,
        concepts: ConceptNetwork,
        pushing: Any,
        world: Any,
        *,
        actions: Any = None,
        tools: Mapping[str, Tool] | None = None,
        q0: np.ndarray | None = None,
        limits: Limits | None = None,
        sites: SiteKnowledge | None = None,
        seed: int = 0,
        body_volume: bool | None = None,
        self_collision: bool = False,
    ) -> None:
        self.tools, q = check_agent(schema, concepts, pushing, world, actions=actions, tools=tools, q0=q0,
                                    limits=limits)
        self.schema, self.concepts, self.pushing, self.world = schema, concepts, pushing, world
        hub = actions if actions is not None else getattr(pushing, "hub", None)
        self.actions = hub if hub is not None else ActionHub(concepts)
        self.q = schema.body.neutral() if q is None else q
        for e in schema.effectors:
            if e not in world.effectors:
                raise UnknownEffectorError(e, world.effectors)
        self.limits = limits if limits is not None else Limits()
        embodied = getattr(world, "robot", None) is not None
        self.body_volume = embodied if body_volume is None else bool(body_volume)
        if not isinstance(self_collision, bool):
            raise InvalidParameterError(f"self_collision must be True or False, got {self_collision!r}")
        if self_collision and not self.body_volume:
            raise InvalidParameterError("self_collision=True keeps imagined movements out of the body itself, "
                                        "which needs the body's volume in imagination: pass body_volume=True")
        self.self_collision = self_collision
        #: hand -> the tool it holds now, in the world.
        self.held: dict[str, str] = {}
        self.memory: WorkingMemory | None = None
        self.sites = sites if sites is not None else SiteKnowledge()
        self.rng = np.random.default_rng(seed)

    def observe(self) -> WorkingMemory:
        """Look at the table and fill the working memory."""
        attend = self.memory.attention if self.memory is not None else ()
        self.memory = perceive.observe(self.world, self.concepts, self.schema.effectors, actions=self.actions,
                                       sites=self.sites, rng=self.rng, attend=attend)
        return self.memory

    def explore(self) -> str | None:
        """With no goal: look, and explore what attention picks, the most salient object not known to push.

        Returns:
            What was learnt, in words (:func:`~pmp_schema.reasoning.learn.explore_attended`); None when
            every object in view is known, or there is no pushing network.

        """
        wm = self.observe()
        if self.pushing is None:
            return None
        return learn.explore_attended(wm, self.pushing, self.world, self.schema, self._hands(), self.q)

    def resolve(self, goal: Goal) -> tuple[Goal | None, str]:
        """The goal with its words replaced by the perceived objects they resonate with; (None, why) if not one."""
        return perceive.resolve_goal(goal, self.memory, self.concepts)

    def achieve(self, goal: Goal) -> Outcome:
        """Search the imagined actions for the cheapest plan that realises a goal, then execute it.

        Nothing is executed unless a plan was found feasible in simulation (an exploratory grasp, to
        learn an affordance the plan relies on, is the one exception, and is reported as such); then
        the world is changed only by the plan's real actions. After each push the agent looks again
        and plans the rest from what it sees.

        Args:
            goal: an :class:`Assemble`, :class:`Reach`, :class:`Grasp` or :class:`Push`.

        Returns:
            The :class:`Outcome`.

        Raises:
            UnknownObjectError, UnknownEffectorError: the goal names an object or effector that is not there.
            InvalidParameterError: not a goal.

        """
        if not isinstance(goal, Assemble | Reach | Grasp | Push):
            raise InvalidParameterError(f"not a goal: {goal!r}")
        wm = self.observe()
        keep_out = table_obstacle(self.world.table) if self.body_volume else None
        embodied = getattr(self.world, "robot", None) is not None  # the robot's hand carries with its wrist kept
        sim = Simulator(self.schema, self.tools, keep_out=keep_out, self_collision=self.self_collision,
                        wrist=embodied)
        think = Deliberation(sim, wm, self.world, self.pushing)
        run = Executor(self.world, self.schema, sites=self.sites)
        named, why = self.resolve(goal)
        if named is None:
            return self._outcome(goal, False, why, think, sim, run)
        if isinstance(named, Assemble):
            out = self._assemble(named, wm, sim, think, run)
        else:
            out = self._simple(named, wm, sim, think, run)
        return replace(out, goal=goal)  # the goal as given, in words; the plan names what they resonated with

    # -- the assembly -------------------------------------------------------------------------------
    def _hands(self) -> list[str]:
        tips = {f"{h}_{t}_tip" for h, t in self.held.items()}
        return [e for e in self.schema.effectors if e not in tips]

    def _search(self, goal: Assemble, think: Deliberation, context: str) -> SearchResult:
        hands = self._hands()
        assemblers = [self._effector(goal.effector)] if goal.effector else hands
        helpers = [self._effector(h) for h in goal.helpers] if goal.helpers is not None else hands
        search = PlanSearch(think, goal, hands=helpers, assemblers=assemblers, tools=list(self.tools),
                            world_effectors=self._holdable(), q=self.q, limits=self.limits, context=context)
        return search.run(think.memory.imagined(tools=self.held))

    def _assemble(self, goal: Assemble, wm: WorkingMemory, sim: Simulator, think: Deliberation,
                  run: Executor) -> Outcome:
        for name, site in ((goal.part, "screw"), (goal.into, "hole")):
            if f"{name}/{site}" not in wm[name].sites:
                raise InvalidParameterError(f"cannot assemble {goal.part!r} into {goal.into!r}: {name!r} has no {site}")
        trace = Trace()
        replans, explored, relearnt, context = 0, False, 0, "default"
        while True:
            found = self._search(goal, think, context)
            trace.add(found)
            if found.plan is None:
                self._put_tools_down(run)
                after = "after acting, " if trace.steps else ""
                none = "" if self.pushing is not None else "; no pushing network to change the world with"
                none += self._tools_note()
                return self._outcome(goal, False, after + found.reason() + none, think, sim, run, trace)
            explore = next((s for s in found.plan if s.explore), None)
            if explore is not None and not explored:
                explored = True
                hands = [explore.hand, *(h for h in self._hands() if h != explore.hand and h not in self.held)]
                note = learn.explore_grasp(explore.obj, hands, think, run, self.actions, self.q)
                if note is None:
                    return self._outcome(goal, False, f"the grasp of {goal.part} was never tried and no hand "
                                         f"can reach it to try", think, sim, run, trace)
                trace.explorations.append(note)
                think = Deliberation(sim, self.observe(), self.world, self.pushing, log=think.log)
                context = "after exploring"
                continue
            for step in found.plan:
                trace.steps.append(step)
                if step.kind == "assemble":
                    return self._finish(goal, step, think, sim, run, trace)
                pushed = self._execute(step, run)
                if pushed is not None and pushed.reason == "contradiction" and relearnt < REEXPLORES:
                    # The object moved unlike the prediction: explore it again, then plan from what is seen.
                    relearnt += 1
                    trace.explorations.append(learn.explore_again(self.pushing, self.world, self.schema, step.obj,
                                                                  step.effector, pushed, self.q))
                    think = Deliberation(sim, self.observe(), self.world, self.pushing, log=think.log)
                    context = f"after exploring {step.obj} again"
                    break
                if step.kind == "push" and replans < REPLANS:
                    # The world rarely ends up exactly as imagined: look again, and plan the rest from there.
                    replans += 1
                    think = Deliberation(sim, self.observe(), self.world, self.pushing, log=think.log)
                    context = f"looking again after: {' -> '.join(s.describe() for s in trace.steps)}"
                    break

    def _holdable(self) -> tuple[str, ...]:
        """The world's effectors, and the tips of the tools it can put in a hand when the hand picks one up."""
        tips = [f"{h}_{t}_tip" for h in self._hands() if rebuild.can_hold(self.world, h) for t in self.tools]
        return tuple(dict.fromkeys((*self.world.effectors, *tips)))

    def _tools_note(self) -> str:
        """What a failure owes to the world: tools no hand of it can hold (a robot hand without a grip)."""
        missing = [t for t in self.tools if not any(f"{h}_{t}_tip" in self._holdable() for h in self._hands())]
        if not missing:
            return ""
        return f"; no hand of the world can hold the {', '.join(missing)} (no floating hand, no robot hand with a grip)"

    def _put_tools_down(self, run: Executor) -> None:
        """A plan given up half-way leaves no tool in a hand: the body schema is the bare body again."""
        for hand, tool in list(self.held.items()):
            run.detach(hand, f"{hand}_{tool}_tip", tool)
            del self.held[hand]

    def _execute(self, step: Step, run: Executor) -> PushOutcome | None:
        wm = self.memory
        assert wm is not None
        if step.kind == "attach":
            run.attach(step.hand, self.tools[step.tool])
            self.held[step.hand] = step.tool
            wm.couple(step.hand, f"holding the {step.tool}")
        elif step.kind == "detach":
            run.detach(step.hand, f"{step.hand}_{step.tool}_tip", step.tool)
            del self.held[step.hand]
            wm.release(step.hand)
        else:
            assert step.target is not None
            return run.push(self.pushing, step.obj, np.asarray(step.target), step.effector, self.q,
                            max_rounds=PUSH_ROUNDS)
        return None

    def _finish(self, goal: Assemble, step: Step, think: Deliberation, sim: Simulator, run: Executor,
                trace: Trace) -> Outcome:
        wm = self.memory
        assert wm is not None
        wm.couple(step.hand, goal)
        tallest = self.world.table.height + max(wm[n].extents[2] for n in wm.objects)
        imagined = [r.q_final for va in step.virtual for r in va.rollouts]  # the plan's postures, target by target
        distance = run.assemble(goal.part, goal.into, step.hand, self.q, tallest=tallest, imagined=imagined)
        wm.release(step.hand)
        ok = distance <= ASSEMBLED
        stopped = run.stopped_by
        if stopped is not None:
            reason = f"the real {stopped.kind} ({stopped.goal}) with {stopped.effector} was refused: {stopped.refused}"
        else:
            reason = "" if ok else (f"the screw ended {1000 * distance:.1f} mm from the hole" if np.isfinite(distance)
                                    else f"the grasp of {goal.part} did not engage")
        return self._outcome(goal, ok, reason, think, sim, run, trace, distance=distance)

    # -- building blocks ----------------------------------------------------------------------------
    def _simple(self, goal: Reach | Grasp | Push, wm: WorkingMemory, sim: Simulator, think: Deliberation,
                run: Executor) -> Outcome:
        eff = self._effector(goal.effector) if goal.effector else None
        trace = Trace()
        for attempt in range(REEXPLORES + 1):
            va = think.building_block(goal, eff, self.q)
            if not va.feasible:
                return self._outcome(goal, False, f"simulated {va.summary()}", think, sim, run, trace)
            plan = (f"{va.kind} {va.goal} with {va.effector}",)
            if not isinstance(goal, Push):
                ok = run.reach_block(goal, va, self.q, grasp=isinstance(goal, Grasp))
                refused = run.refusal
                reason = "" if ok else (f"the real {va.kind} with {va.effector} was refused: {refused.refused}"
                                        if refused is not None else f"the real {va.kind} with {va.effector} did "
                                                                    f"not succeed")
                return self._outcome(goal, ok, reason, think, sim, run, trace, plan=plan)
            pushed = run.push(self.pushing, goal.part, np.asarray(goal.to), va.effector, self.q)
            if pushed.reason != "contradiction" or attempt == REEXPLORES:
                reason = "" if pushed.arrived else f"{goal.part} did not arrive within the pushing tolerance " \
                                                   f"({pushed.reason}{': ' + pushed.refused if pushed.refused else ''})"
                return self._outcome(goal, pushed.arrived, reason, think, sim, run, trace, plan=plan)
            trace.explorations.append(learn.explore_again(self.pushing, self.world, self.schema, goal.part,
                                                          va.effector, pushed, self.q))
            think = Deliberation(sim, self.observe(), self.world, self.pushing, log=think.log)
        raise AssertionError("unreachable")  # the loop returns on its last attempt

    def _effector(self, name: str) -> str:
        if name not in self.schema.effectors:
            raise UnknownEffectorError(str(name), self.schema.effectors)
        return name

    @staticmethod
    def _outcome(goal: Goal, success: bool, reason: str, think: Deliberation, sim: Simulator, run: Executor,
                 trace: Trace | None = None, *, plan: tuple[str, ...] = (),
                 distance: float = float("nan")) -> Outcome:
        t = trace or Trace()
        steps = tuple(t.steps)
        cost = sum(s.cost for s in steps) if steps and success else float("inf")
        return Outcome(goal=goal, success=success, reason=reason, virtual_actions=tuple(think.log),
                       plan=plan or tuple(s.describe() for s in steps), real_actions=tuple(run.actions),
                       simulations=sim.count, simulation_time=sim.seconds, execution_time=run.seconds,
                       distance=distance, steps=steps, cost=cost, considered=tuple(t.considered),
                       explorations=tuple(t.explorations), expanded=t.expanded, limit=t.limit,
                       world_time=run.world_seconds)
