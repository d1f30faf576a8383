"""Deliberation: simulating candidate plans covertly, in an imagined world, and logging the virtual actions."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pmp_schema.actions import directions
from pmp_schema.actions.motor import contact_offset
from pmp_schema.errors import InvalidParameterError
from pmp_schema.reasoning import insertion
from pmp_schema.reasoning.goals import Assemble, Grasp, Push, Reach
from pmp_schema.reasoning.imagined import ImaginedWorld
from pmp_schema.reasoning.outcome import VirtualAction
from pmp_schema.reasoning.simulation import Chain, Simulator, tracking_error
from pmp_schema.reasoning.working_memory import WorkingMemory

#: Centre distance (m) at which a push towards the part stops, so the pushed object stays clear of it.
STANDOFF = 0.10
#: How much further (m) the object is pushed than the first point that makes the assembly feasible, so
#: that the real push's error (about its 1 cm tolerance) does not undo the feasibility.
MARGIN = 0.03
#: Largest tracking error (m) of a simulated push for the push to count as feasible.
PUSH_TRACKING = 0.01
#: Clearance (m) above the tallest object of the pushing hand's transit, as the actions' actor uses.
TRANSIT = 0.05
_PICK = ("above the part", "the grasp point")
_CARRY = ("the lift", "above the hole's side", "the pre-insertion pose", "the insertion pose")


@dataclass(frozen=True)
class Found:
    """The result of planning: the plan (or None), the pushes it needs, and why there is none."""

    plan: tuple[str, ...] | None
    pushes: tuple[tuple[str, np.ndarray], ...] = ()
    reason: str = ""


@dataclass
class Deliberation:
    """Simulates the actions of candidate plans and keeps them, in order, in :attr:`log`.

    Args:
        sim: the simulator (body schema, counters, timer).
        memory: the working memory.
        world: the tabletop, read only for object descriptions.
        pushing: the pushing network, or None.
        log: the virtual actions so far (shared between deliberations on the same goal).

    """

    sim: Simulator
    memory: WorkingMemory
    world: Any
    pushing: Any
    log: list[VirtualAction] = field(default_factory=list)

    @property
    def tallest(self) -> float:
        """Height (z, m) of the highest top on the table."""
        return self.world.table.height + max(self.memory[n].extents[2] for n in self.memory.objects)

    def _record(self, va: VirtualAction) -> VirtualAction:
        self.log.append(va)
        return va

    @staticmethod
    def _why(chain: Chain, names: Sequence[str]) -> str:
        if chain.feasible:
            return ""
        return f"the hand stays {1000 * chain.residual:.1f} mm from {names[chain.failed_at]}"

    # -- the assembly ---------------------------------------------------------------------------------
    def _waypoints(self, goal: Assemble, im: ImaginedWorld) -> insertion.InsertionWaypoints:
        return insertion.waypoints(part_centre=im.position(goal.part), part_extents=self.memory[goal.part].extents,
                                   screw=im.site(f"{goal.part}/screw"), hole=im.site(f"{goal.into}/hole"),
                                   tallest=self.tallest)

    def assembly(self, goal: Assemble, arm: str, im: ImaginedWorld, q: np.ndarray, plan: str) -> bool:
        """Simulate picking the part up (one virtual action) and inserting it (another); log both."""
        wp = self._waypoints(goal, im)
        pick = self.sim.chain(arm, wp.pick, q)
        held = im.holding(arm, goal.part) if pick.feasible else im
        self._record(VirtualAction("grasp", arm, goal.part, pick.residual, pick.feasible, held, plan,
                                   pick.path(arm), rollouts=pick.rollouts, why=self._why(pick, _PICK)))
        if not pick.feasible:
            return False
        carry = self.sim.chain(arm, wp.carry, pick.q_final)
        after = held
        if carry.feasible:
            moved = im.position(goal.part) + (wp.insert - wp.grasp)
            after = held.moved(goal.part, moved, note=f"{goal.part} in {goal.into}").holding(arm, None)
        self._record(VirtualAction("insert", arm, f"{goal.part} into {goal.into}", carry.residual, carry.feasible,
                                   after, plan, carry.path(arm), rollouts=carry.rollouts,
                                   why=self._why(carry, _CARRY)))
        return carry.feasible

    def insertion_feasible(self, goal: Assemble, arm: str, im: ImaginedWorld, q: np.ndarray) -> Chain:
        """The assembly's chain of reaches in an imagined world, not logged (a probe inside a push)."""
        wp = self._waypoints(goal, im)
        return self.sim.chain(arm, (*wp.pick, *wp.carry), q)

    def plan_assembly(self, goal: Assemble, arm: str, helpers: Sequence[str], q: np.ndarray, *,
                      label: str = "default") -> Found:
        """The default plan if the simulation says it works; else a push by a free helper that makes it work."""
        im = self.memory.imagined()
        steps = (f"grasp {goal.part} with {arm}", f"insert {goal.part} into {goal.into} with {arm}")
        if self.assembly(goal, arm, im, q, label):
            return Found(steps)
        reasons = [f"{label} plan: {self.log[-1].summary()}"]
        if self.pushing is None:
            return Found(None, reason="; ".join([*reasons, "no pushing network to change the world with"]))
        if not self.memory[goal.into].affords("push"):
            return Found(None, reason="; ".join([*reasons, f"{goal.into} does not afford push"]))
        for helper in helpers:
            if not self.memory.is_free(helper):
                continue
            toward = im.position(goal.part)[:2]
            approach, reach = self.reach_for_push(helper, goal.into, toward, im, q)
            if not reach.feasible:
                reasons.append(reach.summary())
                continue
            push, target = self.push_until_feasible(goal, arm, helper, im, q, approach, reach.rollouts[-1].q_final)
            if not push.feasible:
                reasons.append(push.summary())
                continue
            if self.assembly(goal, arm, push.world, q, f"push {goal.into} with {helper}"):
                where = f"({target[0]:+.3f}, {target[1]:+.3f})"
                return Found((f"push {goal.into} to {where} with {helper}", *steps), pushes=((helper, target),))
            reasons.append(self.log[-1].summary())
        return Found(None, reason="; ".join(reasons))

    # -- pushing ----------------------------------------------------------------------------------------
    def _approach(self, helper: str, obj: str, toward: np.ndarray, im: ImaginedWorld) -> tuple[np.ndarray, ...]:
        centre = im.position(obj)
        d = np.asarray(toward, dtype=float) - centre[:2]
        u = np.array([*(d / max(float(np.linalg.norm(d)), 1e-9)), 0.0])
        radius = self.pushing.strokes.effector_radius
        gap = self.pushing.strokes.gap
        start = centre - u * (contact_offset(self.world, obj, u, radius=radius) + gap)
        above = np.array([start[0], start[1], max(start[2], self.tallest + TRANSIT)])
        return start, above, u

    def reach_for_push(self, helper: str, obj: str, toward: np.ndarray, im: ImaginedWorld,
                       q: np.ndarray) -> tuple[np.ndarray, VirtualAction]:
        """Couple the object as a goal to the helper: reach the spot behind it, coming down from above."""
        start, above, _ = self._approach(helper, obj, toward, im)
        chain = self.sim.chain(helper, (above, start), q)
        va = VirtualAction("reach", helper, obj, chain.residual, chain.feasible, im, f"push {obj} with {helper}",
                           chain.path(helper), rollouts=chain.rollouts,
                           why=self._why(chain, ("above the spot behind it", "the spot behind it")))
        return start, self._record(va)

    def simulate_push(self, helper: str, obj: str, target: np.ndarray, im: ImaginedWorld, approach: np.ndarray,
                      q: np.ndarray, plan: str) -> VirtualAction:
        """Predict a push with the pushing network and simulate the hand following its virtual trajectory."""
        percept = self.memory[obj].percept
        start = im.position(obj)
        pp = self.sim.predict(self.pushing.plan, percept, start, np.asarray(target)[:2])
        u = np.array([*directions.unit(directions.decode(pp.direction_activity[0]))[:2], 0.0]) \
            if pp.iterations else np.zeros(3)
        offset = contact_offset(self.world, obj, u, radius=self.pushing.strokes.effector_radius)
        hand = np.vstack([approach, pp.virtual_trajectory - u * offset])
        length = float(np.linalg.norm(np.diff(hand, axis=0), axis=1).sum())
        roll = self.sim.follow(helper, hand, q, duration=max(length / self.pushing.strokes.speed, 0.5))
        err = tracking_error(roll, helper)
        ok = bool(pp.converged and err <= PUSH_TRACKING)
        why = "" if ok else ("the predicted object does not reach the goal" if not pp.converged
                             else f"the hand falls {1000 * err:.1f} mm behind the virtual trajectory")
        after = im.moved(obj, pp.predicted_path[-1], note=f"after pushing {obj} with {helper}")
        goal = f"{obj} to ({target[0]:+.3f}, {target[1]:+.3f})"
        return VirtualAction("push", helper, goal, err, ok, after, plan, roll.x[helper],
                             predicted_path=pp.predicted_path, rollouts=(roll,), why=why)

    def push_until_feasible(self, goal: Assemble, arm: str, helper: str, im: ImaginedWorld, q: np.ndarray,
                            approach: np.ndarray, q_helper: np.ndarray) -> tuple[VirtualAction, np.ndarray]:
        """Imagine pushing ``into`` towards the part until the assembly becomes feasible; simulate that push.

        The pushing network predicts the object's path towards the part; along it the first point where
        the carrying arm's reaches all succeed, plus :data:`MARGIN`, becomes the push's goal.
        """
        obj, plan = goal.into, f"push {goal.into} with {helper}"
        start = im.position(obj)
        d = im.position(goal.part)[:2] - start[:2]
        dist = float(np.linalg.norm(d))
        end = start[:2] + d / max(dist, 1e-9) * max(dist - STANDOFF, 0.0)
        pp = self.sim.predict(self.pushing.plan, self.memory[obj].percept, start, end)
        path = pp.predicted_path
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path[:, :2], axis=0), axis=1))])
        first, best = None, np.inf
        end_probe = self.insertion_feasible(goal, arm, im.moved(obj, path[-1]), q)
        if end_probe.feasible:
            # Feasibility grows as the object nears the part: bisect for the first feasible point.
            lo, first = 0, len(path) - 1
            while first - lo > 1:
                mid = (lo + first) // 2
                if self.insertion_feasible(goal, arm, im.moved(obj, path[mid]), q).feasible:
                    first = mid
                else:
                    lo = mid
        else:
            best = end_probe.residual
        if first is None:
            va = VirtualAction("push", helper, f"{obj} towards {goal.part}", float(best), False,
                               im.moved(obj, path[-1]), plan, np.zeros((0, 3)), predicted_path=path,
                               why="no point of the predicted path brings the assembly within reach")
            return self._record(va), path[-1][:2]
        k = min(int(np.searchsorted(arc, arc[first] + MARGIN)), len(path) - 1)
        target = path[k][:2].copy()
        return self._record(self.simulate_push(helper, obj, target, im, approach, q_helper, plan)), target

    # -- building blocks ------------------------------------------------------------------------------
    def building_block(self, goal: Reach | Grasp | Push, effector: str | None, q: np.ndarray) -> VirtualAction:
        """Simulate one Reach, Grasp or Push with the given effector, or with the first free one that can."""
        im = self.memory.imagined()
        candidates = [effector] if effector else list(self.memory.free_effectors())
        va: VirtualAction | None = None
        for eff in candidates:
            if isinstance(goal, Push):
                if self.pushing is None:
                    raise InvalidParameterError("a push needs a pushing network; the agent has none")
                start, reach = self.reach_for_push(eff, goal.part, np.asarray(goal.to), im, q)
                va = reach if not reach.feasible else self._record(
                    self.simulate_push(eff, goal.part, np.asarray(goal.to), im, start, reach.rollouts[-1].q_final,
                                       f"push {goal.part}"))
            else:
                if isinstance(goal.target if isinstance(goal, Reach) else goal.part, str):
                    name = goal.target if isinstance(goal, Reach) else goal.part
                    top = insertion.grasp_point(im.position(name), self.memory[name].extents)
                    targets = (top + [0, 0, insertion.APPROACH], top)
                else:
                    name, targets = "point", (np.asarray(goal.target),)
                chain = self.sim.chain(eff, targets, q)
                kind = "grasp" if isinstance(goal, Grasp) else "reach"
                va = self._record(VirtualAction(kind, eff, name, chain.residual, chain.feasible, im, kind,
                                                chain.path(eff), rollouts=chain.rollouts))
            if va.feasible:
                return va
        assert va is not None
        return va
