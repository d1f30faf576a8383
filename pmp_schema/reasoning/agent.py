"""The agent: finds out by embodied simulation whether a goal can be realised, and how, before acting."""

from __future__ import annotations

from typing import Any

import numpy as np

from pmp_schema.concepts import ConceptNetwork
from pmp_schema.errors import InvalidParameterError, UnknownEffectorError
from pmp_schema.reasoning.deliberation import Deliberation
from pmp_schema.reasoning.execution import Executor
from pmp_schema.reasoning.goals import Assemble, Goal, Grasp, Push, Reach
from pmp_schema.reasoning.outcome import Outcome
from pmp_schema.reasoning.simulation import Simulator
from pmp_schema.reasoning.working_memory import WorkingMemory
from pmp_schema.schema import BodySchema

#: Largest screw-hole distance (m) that counts as assembled.
ASSEMBLED = 0.01
#: How many times the agent re-pushes when the world did not end up as imagined.
REPUSHES = 2


class Agent:
    """A robot that reasons through embodied simulation (the paper's Fig. 10).

    Args:
        schema: the body schema; covert (simulated) and overt (executed) actions use the same network.
        concepts: the concept network that recognises the objects.
        pushing: the pushing network (its forward/inverse model of pushing); ``None``: cannot push.
        world: the tabletop where real actions happen.
        actions: the action hub whose neurons give the affordances; by default the pushing network's.
        q0: the body's configuration at the start (default: its home posture).

    """

    def __init__(
        self,
        schema: BodySchema,
        concepts: ConceptNetwork,
        pushing: Any,
        world: Any,
        *,
        actions: Any = None,
        q0: np.ndarray | None = None,
    ) -> None:
        self.schema, self.concepts, self.pushing, self.world = schema, concepts, pushing, world
        self.actions = actions if actions is not None else getattr(pushing, "hub", None)
        self.q = schema.body.neutral() if q0 is None else np.array(q0, dtype=float)
        for e in schema.effectors:
            if e not in world.effectors:
                raise UnknownEffectorError(e, world.effectors)
        self.memory: WorkingMemory | None = None

    def observe(self) -> WorkingMemory:
        """Look at the table and fill the working memory."""
        self.memory = WorkingMemory.observe(self.world, self.concepts, self.schema.effectors, actions=self.actions)
        return self.memory

    def achieve(self, goal: Goal) -> Outcome:
        """Simulate candidate plans for a goal, and execute the first one the simulations say will work.

        Nothing is executed unless a plan was found feasible in simulation; then the world is changed
        only by the plan's real actions.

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
        sim = Simulator(self.schema)
        think = Deliberation(sim, wm, self.world, self.pushing)
        run = Executor(self.world, self.schema)
        if isinstance(goal, Assemble):
            return self._assemble(goal, wm, sim, think, run)
        return self._simple(goal, wm, sim, think, run)

    # -- the assembly -------------------------------------------------------------------------------
    def _assemble(self, goal: Assemble, wm: WorkingMemory, sim: Simulator, think: Deliberation,
                  run: Executor) -> Outcome:
        for name in (goal.part, goal.into):
            wm[name]
        arm = self._effector(goal.effector)
        helpers = [self._effector(h) for h in (goal.helpers if goal.helpers is not None else wm.effectors)
                   if h != arm]
        found = think.plan_assembly(goal, arm, helpers, self.q)
        if found.plan is None:
            return self._outcome(goal, False, found.reason, think, (), sim, run)
        steps = list(found.plan)
        for helper, target in found.pushes:
            wm.couple(helper, Push(goal.into, to=tuple(target), effector=helper))
            run.push(self.pushing, goal.into, np.asarray(target), helper, self.q)
            wm.release(helper)
        # The world rarely ends up exactly as imagined: look again, and push again if the assembly is not
        # feasible where the object really came to rest.
        for _ in range(REPUSHES):
            if not found.pushes:
                break
            wm2 = self.observe()
            again = Deliberation(sim, wm2, self.world, self.pushing, log=think.log)
            found = again.plan_assembly(goal, arm, [found.pushes[-1][0]], self.q, label="after pushing")
            if found.plan is None:
                return self._outcome(goal, False, found.reason, think, steps, sim, run)
            for helper, target in found.pushes:
                steps.append(f"push {goal.into} again with {helper}")
                run.push(self.pushing, goal.into, np.asarray(target), helper, self.q)
        wm.couple(arm, goal)
        tallest = self.world.table.height + max(wm[n].extents[2] for n in wm.objects)
        distance = run.assemble(goal.part, goal.into, arm, self.q, tallest=tallest)
        wm.release(arm)
        ok = distance <= ASSEMBLED
        reason = "" if ok else (f"the screw ended {1000 * distance:.1f} mm from the hole" if np.isfinite(distance)
                                else f"the grasp of {goal.part} did not engage")
        return self._outcome(goal, ok, reason, think, steps, sim, run, distance=distance)

    # -- building blocks ----------------------------------------------------------------------------
    def _simple(self, goal: Reach | Grasp | Push, wm: WorkingMemory, sim: Simulator, think: Deliberation,
                run: Executor) -> Outcome:
        eff = self._effector(goal.effector) if goal.effector else None
        va = think.building_block(goal, eff, self.q)
        if not va.feasible:
            return self._outcome(goal, False, f"simulated {va.summary()}", think, (), sim, run)
        if isinstance(goal, Push):
            ok = run.push(self.pushing, goal.part, np.asarray(goal.to), va.effector, self.q)
            reason = "" if ok else f"{goal.part} did not arrive within the pushing tolerance"
        else:
            ok = run.reach_block(goal, va, self.q, grasp=isinstance(goal, Grasp))
            reason = "" if ok else f"the real {va.kind} with {va.effector} did not succeed"
        return self._outcome(goal, ok, reason, think, (f"{va.kind} {va.goal} with {va.effector}",), sim, run)

    def _effector(self, name: str) -> str:
        if name not in self.schema.effectors:
            raise UnknownEffectorError(str(name), self.schema.effectors)
        return name

    @staticmethod
    def _outcome(goal: Goal, success: bool, reason: str, think: Deliberation, plan: Any, sim: Simulator,
                 run: Executor, *, distance: float = float("nan")) -> Outcome:
        return Outcome(goal=goal, success=success, reason=reason, virtual_actions=tuple(think.log),
                       plan=tuple(plan), real_actions=tuple(run.actions), simulations=sim.count,
                       simulation_time=sim.seconds, execution_time=run.seconds, distance=distance)
