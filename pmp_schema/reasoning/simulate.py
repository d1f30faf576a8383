"""Deliberation: each candidate action simulated covertly in an imagined world, and logged as a virtual action."""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import AbstractContextManager
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pmp_schema.errors import InvalidParameterError
from pmp_schema.network.contributions import Obstacle
from pmp_schema.reasoning import insertion
from pmp_schema.reasoning.goals import Assemble, Grasp, Push, Reach
from pmp_schema.reasoning.imagine import Chain, ImaginedWorld, Simulator
from pmp_schema.reasoning.imagine_push import ImaginedPush
from pmp_schema.reasoning.memory import WorkingMemory
from pmp_schema.reasoning.outcome import VirtualAction
from pmp_schema.robots.hand_depth import hand_depth
from pmp_schema.world.scene import object_obstacle

_PICK = ("above the part", "the grasp point")
_CARRY = ("the lift", "above the hole's side", "the pre-insertion pose", "the insertion pose")


@dataclass
class Deliberation:
    """Simulates candidate actions and keeps them, in order, in :attr:`log`.

    Args:
        sim: the simulator (body schema, counters, timer).
        memory: the working memory.
        world: the tabletop, read only for object descriptions and the table's extent.
        pushing: the pushing network, or None.
        log: the virtual actions so far (shared between deliberations on the same goal).

    """

    sim: Simulator
    memory: WorkingMemory
    world: Any
    pushing: Any
    log: list[VirtualAction] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.pushes = ImaginedPush(self) if self.pushing is not None else None

    @property
    def tallest(self) -> float:
        """Height (z, m) of the highest top on the table."""
        return self.world.table.height + max(self.memory[n].extents[2] for n in self.memory.objects)

    def others(self, im: ImaginedWorld, handled: set[str]) -> dict[str, Obstacle]:
        """With the body's volume, the objects not handled as obstacles, where imagined (none without)."""
        return self.obstacles(im, [n for n in im.positions if n not in handled])

    def obstacles(self, im: ImaginedWorld, names: Sequence[str]) -> dict[str, Obstacle]:
        """With the body's volume, these objects as obstacles, where imagined (none without)."""
        if not self.sim.keep_out:
            return {}
        seen = {n: self.memory[n] for n in names}
        return {f"the {n}": object_obstacle(im.position(n), m.extents, yaw=m.percept.yaw or 0.0)
                for n, m in seen.items() if m.extents is not None}

    def record(self, va: VirtualAction) -> VirtualAction:
        """Append a virtual action to the log and return it."""
        self.log.append(va)
        return va

    @staticmethod
    def why(chain: Chain, names: Sequence[str]) -> str:
        """For an infeasible chain of reaches, which target was missed and by how much."""
        if chain.feasible:
            return ""
        if chain.collision:
            return f"reaching {names[chain.failed_at]} takes the {chain.collision}"
        return f"the hand stays {1000 * chain.residual:.1f} mm from {names[chain.failed_at]}"

    # -- the assembly ---------------------------------------------------------------------------------
    def _waypoints(self, goal: Assemble, im: ImaginedWorld, hand_radius: float = insertion.HAND_RADIUS,
                   shift: np.ndarray | None = None) -> insertion.InsertionWaypoints:
        hole = im.site(f"{goal.into}/hole")
        # A hand with a wrist turns the part into the hole's own axis (floating hands slide it as it lies).
        into = insertion.hole_axis(hole, im.position(goal.into)) if self.sim.wrist else None
        return insertion.waypoints(part_centre=im.position(goal.part), part_extents=self.memory[goal.part].extents,
                                   screw=im.site(f"{goal.part}/screw"), hole=hole, tallest=self.tallest,
                                   hand_radius=hand_radius, into=into, shift=shift)

    def _pick(self, goal: Assemble, hand: str, im: ImaginedWorld,
              q: np.ndarray) -> tuple[insertion.InsertionWaypoints, Chain]:
        """The waypoints and the picking reaches, the grasp height the hand's own (:meth:`come_down`)."""
        pick, radius, shift = self.come_down(goal.part, hand, im, q, screw=im.site(f"{goal.part}/screw"))
        return self._waypoints(goal, im, hand_radius=radius, shift=shift), pick

    def come_down(self, name: str, hand: str, im: ImaginedWorld, q: np.ndarray, *,
                  screw: np.ndarray | None = None) -> tuple[Chain, float, np.ndarray | None]:
        """Reach above an object's top, then down onto it, as the hand would; (the reaches, the hand's radius, shift).

        With the body's volume the hand comes down, as the world's robot does, to where its geometry
        in the posture it has above the part (:func:`~pmp_schema.robots.hand_depth.hand_depth`) touches
        the top; otherwise to where the floating hand's sphere does. With a ``screw`` (a part to insert)
        a robot's hand grasps behind the centre as far as its geometry in that posture reaches towards
        the screw (:func:`~pmp_schema.reasoning.insertion.grasp_shift`; the returned shift, else None).
        """
        centre, extents = im.position(name), self.memory[name].extents
        top = insertion.grasp_point(centre, extents)
        if not self.sim.keep_out:
            return self.sim.chain(hand, (top + [0, 0, insertion.APPROACH], top), q), insertion.HAND_RADIUS, None
        above = self.sim.chain(hand, (top + [0, 0, insertion.APPROACH],), q)
        if not above.feasible:
            return above, insertion.HAND_RADIUS, None
        radius = hand_depth(self.sim.schema.body, hand, above.q_final)
        shift = None if screw is None else insertion.clear_grasp(self.sim.schema.body, hand, above.q_final,
                                                                    centre=centre, extents=extents, screw=screw)
        top = insertion.grasp_point(centre, extents, hand_radius=radius, shift=shift)
        return above.then(self.sim.chain(hand, (top,), above.q_final)), radius, shift

    def _beside(self, goal: Assemble, im: ImaginedWorld) -> AbstractContextManager:
        """An assembly's keep-outs: every object but the part, the one it goes into kept off all but the hand."""
        return self.sim.among(self.others(im, {goal.part, goal.into}), beside=self.obstacles(im, [goal.into]))

    def assembly(self, goal: Assemble, hand: str, im: ImaginedWorld, q: np.ndarray,
                 plan: str) -> tuple[VirtualAction, ...]:
        """Simulate picking the part up (one virtual action) and inserting it (another); log both.

        Returns:
            The grasp, and the insertion unless the grasp failed; the last one's world is the result.

        """
        with self._beside(goal, im):
            return self._assembly(goal, hand, im, q, plan)

    def _assembly(self, goal: Assemble, hand: str, im: ImaginedWorld, q: np.ndarray,
                  plan: str) -> tuple[VirtualAction, ...]:
        wp, pick = self._pick(goal, hand, im, q)
        held = im.holding(hand, goal.part) if pick.feasible else im
        grasp = self.record(VirtualAction("grasp", hand, goal.part, pick.residual, pick.feasible, held, plan,
                                          pick.path(hand), rollouts=pick.rollouts, why=self.why(pick, _PICK)))
        if not pick.feasible:
            return (grasp,)
        carry = self.sim.chain(hand, wp.carry, pick.q_final,
                               fields=self.sim.carrying(hand, pick.q_final, turn=wp.turn))
        after = held
        if carry.feasible:
            moved = im.position(goal.part) + (wp.insert - wp.grasp)
            after = held.moved(goal.part, moved, note=f"{goal.part} in {goal.into}").holding(hand, None)
        insert = self.record(VirtualAction("insert", hand, f"{goal.part} into {goal.into}", carry.residual,
                                           carry.feasible, after, plan, carry.path(hand), rollouts=carry.rollouts,
                                           why=self.why(carry, _CARRY)))
        return grasp, insert

    def assembly_probe(self, goal: Assemble, hand: str, im: ImaginedWorld, q: np.ndarray) -> Chain:
        """The assembly's chain of reaches in an imagined world, not logged (a probe inside a push)."""
        with self._beside(goal, im):
            wp, pick = self._pick(goal, hand, im, q)
            if not pick.feasible:
                return pick
            carrying = self.sim.carrying(hand, pick.q_final, turn=wp.turn)
            return pick.then(self.sim.chain(hand, wp.carry, pick.q_final, fields=carrying))

    # -- building blocks ------------------------------------------------------------------------------
    def building_block(self, goal: Reach | Grasp | Push, effector: str | None, q: np.ndarray) -> VirtualAction:
        """Simulate one Reach, Grasp or Push with the given effector, or with the first free one that can."""
        im = self.memory.imagined()
        candidates = [effector] if effector else list(self.memory.free_effectors())
        va: VirtualAction | None = None
        for eff in candidates:
            if isinstance(goal, Push):
                if self.pushes is None:
                    raise InvalidParameterError("a push needs a pushing network; the agent has none")
                reach, push = self.pushes.simulate(eff, goal.part, np.asarray(goal.to), im, q, f"push {goal.part}")
                va = push if push is not None else reach
            else:
                if isinstance(goal.target if isinstance(goal, Reach) else goal.part, str):
                    name = goal.target if isinstance(goal, Reach) else goal.part
                    with self.sim.among(self.others(im, {name})):
                        chain = self.come_down(name, eff, im, q)[0]
                else:
                    name = "point"
                    with self.sim.among(self.others(im, set())):
                        chain = self.sim.chain(eff, (np.asarray(goal.target),), q)
                kind = "grasp" if isinstance(goal, Grasp) else "reach"
                va = self.record(VirtualAction(kind, eff, name, chain.residual, chain.feasible, im, kind,
                                               chain.path(eff), rollouts=chain.rollouts))
            if va.feasible:
                return va
        assert va is not None
        return va
