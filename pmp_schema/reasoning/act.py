"""Overt execution of a chosen plan in the world: the same body schema, now driving the world's effectors.

In a world with the robot's own body (``Tabletop(objects, robot=body)``) every movement starts where the
robot stands (the actor's rule), a hand leaves what it pushed by lifting itself, grasps from as high as
its geometry reaches below its frame and carries with its wrist held, and a tool taken up is wielded by
the hand; the world keeps each execution (``world.execution_log``: imagined against executed hand
paths, the contacts).
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any

import numpy as np

from pmp_schema.actions import Actor
from pmp_schema.actions.looking import look, look_at
from pmp_schema.actions.motor import Refusal, judged_failed
from pmp_schema.actions.results import PushOutcome
from pmp_schema.network.contributions import Posture
from pmp_schema.network.rollout import Rollout
from pmp_schema.reasoning import insertion, wrist
from pmp_schema.reasoning.memory import SiteKnowledge
from pmp_schema.reasoning.real import RealAction
from pmp_schema.robots.hand_depth import sparing
from pmp_schema.robots.tools import Tool
from pmp_schema.schema import OVERT, BodySchema
from pmp_schema.world.execution import Contact, Execution
from pmp_schema.world.grasp import TOUCH_TOLERANCE
from pmp_schema.world.scene import object_obstacle

#: Speed of the carrying hand (m/s) and the shortest movement (s).
SPEED = 0.15
MIN_DURATION = 0.5
#: Time the inserting hand keeps pressing the screw home (s).
INSERT_HOLD = 0.2
#: Stiffness of the pull to the home posture when the robot's body goes back there (N m/rad).
HOME_PULL = 10.0
#: Stiffness (N m/rad) of the pull towards the posture imagination reached a target with, for a movement
#: that the body cannot make from where it stands otherwise (:meth:`Executor._move`).
IMAGINED_PULL = 3.0
#: Residual (m) within which the hands' return home counts as done: every movement starts from where the
#: body stands (the actor's rule), so home need only bring the hands near where imagination starts them
#: (measured in Fig. 10 and its mirror: the pull to the home posture leaves them 6.6-6.7 mm short).
HOME_TOLERANCE = 0.02


class Executor:
    """Executes real actions and keeps the log, the wall time they take and the physical time they last.

    Args:
        world: the tabletop; only its perception, its effectors and the robot's own hand positions are read.
        schema: the body schema.
        sites: where the agent expects fixing sites on what it sees.

    """

    def __init__(self, world: Any, schema: BodySchema, *, sites: SiteKnowledge | None = None) -> None:
        self.world, self.schema = world, schema
        self.sites = sites if sites is not None else SiteKnowledge()
        self.actions: list[RealAction] = []
        self.seconds = 0.0
        self.world_seconds = 0.0
        self.embodied = getattr(world, "robot", None) is not None
        self._executed = world.execution_count if self.embodied else 0
        #: The refused action that ended the last assembly, if one did.
        self.stopped_by: RealAction | None = None

    def _hand(self, effector: str) -> float:
        """The hand's reach below its frame (m): the floating effector's radius, or the robot's hand geometry."""
        return self.world.hand_depth(effector) if self.embodied else insertion.HAND_RADIUS

    def _lift(self, effector: str, handled: str) -> None:
        """Take a hand straight up from what it pushed: parking a floating effector, or the robot's own reach."""
        if not self.embodied:
            move = self.world.park_effector(effector)
            self._log("retract", effector, "park", np.array([move.target]))
            return
        actor = Actor(self.world, self.schema, effector, handling=(handled,))
        self._move(actor, "retract", "up", actor.hand + [0.0, 0.0, insertion.APPROACH])

    @contextmanager
    def _timed(self) -> Iterator[None]:
        """Add the enclosed block's wall time to :attr:`seconds`, its physical time to :attr:`world_seconds`."""
        t0, w0 = time.perf_counter(), self.world.time
        try:
            yield
        finally:
            self.seconds += time.perf_counter() - t0
            self.world_seconds += self.world.time - w0

    def _log(self, kind: str, effector: str, goal: str, commanded: np.ndarray, ok: bool = True,
             rollouts: tuple[Rollout, ...] = (), refused: str = "") -> None:
        objects = {n: np.asarray(p.position) for n, p in look(self.world).items()}
        executions, unpredicted = self._executions(effector)
        self.actions.append(RealAction(kind=kind, effector=effector, goal=goal, commanded=np.asarray(commanded),
                                       final_position=self.world.effector_position(effector), ok=ok,
                                       rollouts=rollouts, objects=objects, executions=executions,
                                       unpredicted=unpredicted, refused=refused))

    @property
    def refusal(self) -> RealAction | None:
        """The last action not done because imagination judged its movement failed, if any."""
        return next((a for a in reversed(self.actions) if a.refused), None)

    def _executions(self, effector: str) -> tuple[tuple[Execution, ...], tuple[Contact, ...]]:
        """The robot's executions since the last logged action, and their contacts imagination did not predict.

        Imagination keeps every link out of the table and lets only the acting hand (or the tool it
        wields) touch an object: any other contact is unpredicted.
        """
        if not self.embodied:
            return (), ()
        new, log = self.world.execution_count - self._executed, list(self.world.execution_log)
        self._executed = self.world.execution_count
        executions = tuple(log[len(log) - min(new, len(log)):]) if new > 0 else ()
        hand = self.world.hand_links.get(effector, set())
        return executions, tuple(c for ex in executions for c in ex.contacts
                                 if c.other == "table" or c.link not in hand)

    def _move(self, actor: Actor, kind: str, goal: str, target: np.ndarray, *, hold: float = 0.0,
              tolerance: float | None = None, imagined: np.ndarray | None = None) -> bool:
        """Move the hand to a target along a minimum-jerk path; a movement imagination judged failed is refused.

        A path the body schema cannot follow to its end is tried as a reach of its end (a point
        attractor, as imagination judged the plan's targets with; retried as reaches are), and then,
        given the posture ``imagined`` with which the plan's imagination reached the same target, as
        that reach pulled towards it (:data:`IMAGINED_PULL`, no retries): near the joint limits the
        body may stand where no relaxation from it finds the posture imagination found (measured in
        the mirror layout, the left elbow at its limit: the carry over the body 38.0 mm short and
        0.35 rad off the wrist goal after 15 relaxations, 0.8 mm and 0.157 rad pulled). Only a movement judged failed
        every way is refused. ``tolerance``: the residual the action needs (m;
        :func:`~pmp_schema.actions.motor.judged_failed`).

        Returns:
            Whether the movement was done (refused: nothing moved, and the log says why).
        """
        here = actor.hand
        duration = max(MIN_DURATION, float(np.linalg.norm(target - here)) / SPEED)
        done = actor.follow(insertion.min_jerk(here, target), duration=duration, hold=hold, tolerance=tolerance)
        if isinstance(done, Refusal) and not self._reach(actor, target, duration=duration, hold=hold,
                                                         tolerance=tolerance, imagined=imagined):
            self._log(kind, actor.effector, goal, np.array([target]), False, refused=done.why)
            return False
        r = actor.rollouts[-1]
        self._log(kind, actor.effector, goal, r.x[actor.effector], True, (r,))
        return True

    @staticmethod
    def _reach(actor: Actor, target: np.ndarray, *, duration: float, hold: float, tolerance: float | None,
               imagined: np.ndarray | None) -> bool:
        """:meth:`_move`'s reaches of a target: the point attractor, then pulled towards the imagined posture."""
        if actor.reach(target, duration=duration, hold=hold, tolerance=tolerance, at_rest=False):
            return True
        if imagined is None:
            return False
        fields = actor.fields
        actor.fields = [*fields, Posture(q_ref=np.asarray(imagined, dtype=float), stiffness=IMAGINED_PULL)]
        try:  # the pull as given: a wrist goal's retries would begin with their own pull to the start
            return actor.reach(target, duration=duration, hold=hold, tolerance=tolerance, at_rest=False, retries=0)
        finally:
            actor.fields = fields

    def home(self, q_home: np.ndarray) -> None:
        """Bring the robot's body back to the posture imagination starts from (nothing to do for floating hands).

        Every hand goes to where it is at ``q_home`` while the posture is pulled there, every link but
        the hands kept off the table: the next plan, imagined from ``q_home``, starts where the body is.
        """
        if not self.embodied:
            return
        start = self.world.q_command
        home, here = self.schema.forward(q_home), self.schema.forward(start)
        far = max(float(np.linalg.norm(home[e] - here[e])) for e in home)
        if far < 1e-3 and float(np.max(np.abs(start - q_home))) < 1e-2:
            return
        table = sparing(self.world.table.obstacle(), self.schema.body, list(home))
        objects = [object_obstacle(p.position, p.extents, yaw=p.yaw or 0.0) for p in look(self.world).values()
                   if p.extents is not None]
        r = self.schema.reach(dict(home), q0=start, duration=max(MIN_DURATION, far / SPEED), settings=OVERT,
                              fields=[table, *objects, Posture(q_ref=np.asarray(q_home, dtype=float),
                                                               stiffness=HOME_PULL)])
        first = next(iter(home))
        why = judged_failed(r, tolerance=HOME_TOLERANCE)
        if why:  # the body stays where it is; the next movement starts from there (the actor's rule)
            self._log("retract", first, "home", np.array([home[first]]), False, refused=why)
            return
        self.world.execute(r)
        self._log("retract", first, "home", r.x[first], True, (r,))

    def push(self, pushing: Any, obj: str, goal_xy: np.ndarray, effector: str, q0: np.ndarray, *,
             max_rounds: int = 40) -> PushOutcome:
        """Push an object to a goal with the pushing network, then lift the hand clear of it.

        Args:
            pushing: the pushing network.
            obj: the object.
            goal_xy: its goal (m).
            effector: the hand or tool tip that pushes.
            q0: the body's configuration at the start.
            max_rounds: bound on the rounds (one unit force each).

        Returns:
            The pushing network's report (``arrived``; ``reason`` "contradiction" when the object moved
            unlike the prediction and the push stopped).

        """
        with self._timed():
            out = pushing.push(self.world, self.schema, obj, goal_xy, effector=effector, q0=q0,
                               max_rounds=max_rounds)
            path = np.vstack([r.x[effector] for r in out.rollouts]) if out.rollouts else np.zeros((0, 3))
            self._log("push", effector, f"{obj} to ({goal_xy[0]:+.3f}, {goal_xy[1]:+.3f})", path, out.arrived,
                      tuple(out.rollouts))
            # Straight up first, so that the hand leaves the pushed object where it is.
            self._lift(effector, obj)
            self.home(q0)
            return out

    def attach(self, hand: str, item: Tool) -> str:
        """Pick a tool up: the body schema is re-wired, the tool's tip becomes an effector; returns its name.

        A world built without an effector for the tip is rebuilt with it first (the world's state carried
        over: :meth:`~pmp_schema.world.Tabletop.hold_tool`).
        """
        with self._timed():
            self.world.hold_tool(hand, item)
            tip = self.schema.attach_tool(hand, item)
            if self.embodied:  # the robot's hand takes up the tool: its geometry acts in the world
                self.world.wield(hand, item.name)
            self._log("attach", hand, item.name, np.array([self.world.effector_position(hand)]))
            return tip

    def detach(self, hand: str, tip: str, tool: str) -> None:
        """Put a tool down: its tip goes back to its parking spot and the body schema is the bare body again."""
        with self._timed():
            if self.embodied:
                self.world.unwield(hand)
            else:
                move = self.world.park_effector(tip)
                self._log("retract", tip, "park", np.array([move.target]))
            self.schema.detach_tool(tip)
            self._log("detach", hand, tool, np.array([self.world.effector_position(hand)]))

    def explore_grasp(self, part: str, effector: str, q0: np.ndarray) -> bool | None:
        """An exploratory grasp: come down on the part, close the hand, open it again and lift the hand.

        Returns:
            Whether the grasp engaged (what the action hub then learns); None when a movement to the part
            was refused (:attr:`stopped_by` says why): the grasp was not tried, so nothing is learnt.

        """
        with self._timed():
            w = self.world
            actor = Actor(w, self.schema, effector, q0=q0, handling=(part,))
            seen = look_at(w, part)
            top = insertion.grasp_point(np.asarray(seen.position), seen.extents, hand_radius=self._hand(effector))
            ok = self._move(actor, "reach", f"above {part}", top + [0.0, 0.0, insertion.APPROACH])
            if ok and self.embodied:  # the hand's reach below its frame, in the posture it comes down in
                top = insertion.grasp_point(np.asarray(seen.position), seen.extents, hand_radius=self._hand(effector))
            ok = ok and self._move(actor, "reach", part, top, tolerance=TOUCH_TOLERANCE)
            held = ok and w.grasp(effector, part)
            if ok:
                self._log("explore", effector, f"grasp {part}", np.array([w.effector_position(effector)]), held)
            w.release(effector)
            self._move(actor, "retract", "up", actor.hand + [0.0, 0.0, insertion.APPROACH])
            self.home(q0)
            w.settle(0.3)
            return bool(held) if ok else None

    def assemble(self, part: str, into: str, effector: str, q0: np.ndarray, *, tallest: float,
                 imagined: Sequence[np.ndarray] = ()) -> float:
        """Pick the part up, carry it over to the hole, slide its screw in, let go and lift the hand.

        The targets are recomputed from what the agent sees now (the part and the other object, and the
        sites it expects on them) and, once the part is held, from the offset between the hand (which
        the body feels) and where the screw was seen before the grasp. A movement that imagination
        judges failed is refused and ends the assembly there (:attr:`stopped_by`): a held part is let go.
        ``imagined``: the postures (rad) with which the plan's imagination reached the assembly's six
        targets in order (above the part, the grasp, the lift, over, beside and into the hole); a
        movement the body cannot make otherwise is pulled towards its own (:data:`IMAGINED_PULL`).

        Returns:
            The final distance between the screw's tip and the hole (m) as the world measures it: the
            experimenter's verdict on the outcome, never read by the reasoning; inf if the grasp failed
            or a movement before the release was refused.

        """
        self.stopped_by = None
        with self._timed():
            w = self.world
            actor = Actor(w, self.schema, effector, q0=q0, handling=(part,), beside=(into,))
            seen = look(w)
            centre, ext = np.asarray(seen[part].position), seen[part].extents
            screw, hole = self.sites.estimate(seen[part])["screw"], self.sites.estimate(seen[into])["hole"]
            radius = self._hand(effector)
            plan = insertion.waypoints(part_centre=centre, part_extents=ext, screw=screw, hole=hole, tallest=tallest,
                                       hand_radius=radius)
            hints = [*imagined, *([None] * 6)][:6]
            if not self._move(actor, "reach", f"above {part}", plan.above, imagined=hints[0]):
                return self._stop()
            shift = None
            if self.embodied:  # the hand's reach below its frame and towards the screw, in the posture it comes down in
                radius = self._hand(effector)
                shift = insertion.clear_grasp(self.schema.body, effector, w.q_command, centre=centre, extents=ext,
                                              screw=screw)
                plan = insertion.waypoints(part_centre=centre, part_extents=ext, screw=screw, hole=hole,
                                           tallest=tallest, hand_radius=radius, shift=shift)
            if not self._move(actor, "reach", f"{part}", plan.grasp, tolerance=TOUCH_TOLERANCE, imagined=hints[1]):
                return self._stop()
            held = w.grasp(effector, part)
            self._log("grasp", effector, part, np.array([w.effector_position(effector)]), held)
            if not held:
                return float("inf")
            grasp = w.effector_position(effector)
            offset = screw - grasp
            # The robot's wrist turns the part into the hole's own axis and keeps that pose while carrying
            # (:mod:`wrist`); a floating effector carries the part as it lies.
            axis = insertion.hole_axis(hole, seen[into].position) if self.embodied else None
            moves = (("carry", f"{part} up", "lift"), ("carry", f"{part} over {into}", "over"),
                     ("carry", f"{part} down next to {into}", "pre"), ("insert", f"{part} into {into}", "insert"))
            stopped = None
            for k, (kind, goal, where) in enumerate(moves):
                # A floating effector carries the part without turning it: the offset seen at the grasp
                # serves every move. The robot's wrist may still turn it a little: look again before each.
                if k and self.embodied:  # the held part is seen again; the hole stays where it was seen
                    held = look_at(w, part)
                    centre, screw = np.asarray(held.position), self.sites.estimate(held)["screw"]
                    offset = screw - w.effector_position(effector)
                if k == 0 or self.embodied:
                    plan = insertion.waypoints(part_centre=centre, part_extents=ext, screw=screw, hole=hole,
                                               tallest=tallest, offset=offset, grasp=grasp, hand_radius=radius,
                                               into=axis)
                if k == 0 and self.embodied:  # the wrist's goal: the grasp pose, turned as the hole needs
                    actor.fields = [wrist.grasp_wrist(self.schema, w.q_command, effector, turn=plan.turn)]
                hold = INSERT_HOLD if kind == "insert" else 0.0
                if not self._move(actor, kind, goal, getattr(plan, where), hold=hold, imagined=hints[2 + k]):
                    stopped = self.refusal
                    break
            w.release(effector)
            actor.fields = []
            self._log("release", effector, part, np.array([w.effector_position(effector)]))
            self._move(actor, "retract", "up", actor.hand + [0.0, 0.0, insertion.APPROACH])
            w.settle(0.5)
            if stopped is not None:
                self.stopped_by = stopped
                return float("inf")
            return float(np.linalg.norm(w.site_position(f"{part}/screw") - w.site_position(f"{into}/hole")))

    def _stop(self) -> float:
        """End an assembly at the refusal just logged: :attr:`stopped_by` names it; no distance to report (inf)."""
        self.stopped_by = self.refusal
        return float("inf")

    def reach_block(self, goal: object, va: Any, q0: np.ndarray, *, grasp: bool) -> bool:
        """Execute a simulated reach (or grasp) along the targets of its covert rollouts."""
        with self._timed():
            actor = Actor(self.world, self.schema, va.effector, q0=q0, handling=(va.goal,))
            for r in va.rollouts:  # a refused reach ends the block: the rest would start where it did not go
                if not self._move(actor, "reach", va.goal, r.target[va.effector][-1]):
                    return False
            ok = True
            if grasp:
                held = self.world.grasp(va.effector, va.goal)
                self._log("grasp", va.effector, va.goal, np.array([self.world.effector_position(va.effector)]), held)
                ok = ok and held
            return ok
