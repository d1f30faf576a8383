"""Imagined pushes: where an object must go for the next action to work, and whether a push gets it there.

The pushing network's forward model (Eqs. 4-5) predicts the object's path; the body schema, covertly,
says whether the pushing effector (a hand or a tool's tip) can follow the virtual trajectory behind it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from pmp_schema.actions import directions
from pmp_schema.actions.motor import contact_offset, path_length
from pmp_schema.actions.planning import PushPlan
from pmp_schema.actions.strokes import cleared, descent_height, over_the_top, raised
from pmp_schema.network.rollout import Rollout
from pmp_schema.reasoning.imagine import Chain, ImaginedWorld, tracking_error
from pmp_schema.reasoning.outcome import VirtualAction

if TYPE_CHECKING:
    from pmp_schema.reasoning.simulate import Deliberation

#: The far end of a probing push stays this far from every other object's centre (m): no collision.
STANDOFF = 0.10
#: How much further (m) an object is pushed than the first point that makes the next action feasible,
#: so that the real push's error (about its 1 cm tolerance) does not undo the feasibility.
MARGIN = 0.03
#: Spacing (m) of the points probed along a predicted push path.
PROBE_STEP = 0.05
#: Spacing (m) of the points probed over the :data:`MARGIN` past the first feasible point: the pushes' own
#: tolerance (an imagined or a real push stops within 1 cm of its goal), so that wherever a push stops
#: short of its goal, the next action was found feasible within that much of it.
MARGIN_STEP = 0.01
#: Largest tracking error (m) of a simulated push for the push to count as feasible.
PUSH_TRACKING = 0.01
#: Bound on one push's effort, in unit forces (the world pushes one per round).
MAX_PUSH_UNITS = 20
#: Clearance (m) above the tallest object of the pushing effector's transit.
TRANSIT = 0.05
#: Room (m) the pushing effector needs around its contact sphere where it comes down behind an object.
HAND_ROOM = 0.005
_CLEAR = 0.005


@dataclass(frozen=True)
class Blocked:
    """A third object where a pushing effector must come down behind the object it pushes.

    Attributes:
        blocker: the object in the way.
        spot: where the effector would come down (m, (3,)).
        overlap: how far the effector's sphere, with :data:`HAND_ROOM`, reaches into its footprint (m).

    """

    blocker: str
    spot: np.ndarray
    overlap: float


@dataclass(frozen=True)
class PushGoal:
    """Where a push should take an object, found by probing the next action along the predicted path.

    Attributes:
        target: the goal (x, y) of the object's centre (m), or None when no probed point made it feasible
            or no push is needed (the next action is feasible where the object is).
        residual: for a failure, the smallest residual (m) of the next action over the probed points;
            0 when no push is needed.
        path: the predicted path that was probed (m, (N, 3)).
        probes: how many points were probed.

    """

    target: np.ndarray | None
    residual: float
    path: np.ndarray
    probes: int


class ImaginedPush:
    """Push goals and push simulations for a :class:`~pmp_schema.reasoning.simulate.Deliberation`."""

    def __init__(self, think: Deliberation) -> None:
        self.think = think
        self.sim, self.memory, self.world, self.pushing = think.sim, think.memory, think.world, think.pushing
        self._plans: dict[tuple, PushPlan] = {}

    def _plan(self, obj: str, start: np.ndarray, goal: np.ndarray) -> PushPlan:
        key = (obj, *np.round(start, 6), *np.round(np.asarray(goal)[:2], 6))
        if key not in self._plans:  # the same push is judged for its hand's place, then simulated
            self._plans[key] = self._predict(obj, start, goal)
        return self._plans[key]

    def _predict(self, obj: str, start: np.ndarray, goal: np.ndarray) -> PushPlan:
        seen = self.memory[obj]
        return self.sim.predict(self.pushing.plan, seen.percept, start, np.asarray(goal)[:2], preferred=True,
                                allowed=directions.faces(seen.percept), b=seen.b)

    def hand_blocker(self, obj: str, target: np.ndarray, im: ImaginedWorld) -> Blocked | None:
        """The first object that takes a place where the effector comes down behind ``obj`` to push it to ``target``.

        The places are those of :meth:`simulate`: behind the object at the start of each leg of the
        predicted push. An object is in the way when the effector's sphere (plus :data:`HAND_ROOM`)
        reaches into its footprint (its seen extents, turned by its seen heading) below its top.
        """
        pp = self._plan(obj, im.position(obj), target)
        return self._blocked(obj, pp, im) if pp.iterations else None

    def _blocked(self, obj: str, pp: PushPlan, im: ImaginedWorld) -> Blocked | None:
        steps = np.diff(pp.virtual_trajectory, axis=0)
        spots = [self._behind(obj, pp.predicted_path[a], _unit(steps[a]))[0] for a, b in _legs(steps) if b > a]
        radius = self.pushing.strokes.effector_radius + HAND_ROOM
        held = set(im.held.values())
        for spot in spots:
            for other in im.positions:
                if other == obj or other in held:
                    continue
                seen = self.memory[other]
                centre, half = im.position(other), 0.5 * np.asarray(seen.extents, dtype=float)
                if centre[2] + half[2] <= spot[2] - radius:
                    continue  # the effector comes down above it
                c, s = np.cos(seen.percept.yaw or 0.0), np.sin(seen.percept.yaw or 0.0)
                d = spot[:2] - centre[:2]
                local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
                gap = float(np.linalg.norm(np.maximum(np.abs(local) - half[:2], 0.0)))
                if gap < radius:
                    return Blocked(other, np.asarray(spot, dtype=float), radius - gap)
        return None

    def far_goal(self, obj: str, toward: np.ndarray, im: ImaginedWorld) -> np.ndarray:
        """The farthest point towards ``toward`` the object can be pushed: on the table, clear of the others."""
        start = im.position(obj)[:2]
        d = np.asarray(toward, dtype=float)[:2] - start
        u = d / max(float(np.linalg.norm(d)), 1e-9)
        ts = np.arange(0.0, 0.8, 0.005)
        pts = start + ts[:, None] * u
        ext = self.memory[obj].extents
        half = 0.5 * float(np.hypot(ext[0], ext[1])) + _CLEAR
        (x0, x1), (y0, y1) = self.world.table.x_range, self.world.table.y_range
        ok = (pts[:, 0] >= x0 + half) & (pts[:, 0] <= x1 - half) & (pts[:, 1] >= y0 + half) & (pts[:, 1] <= y1 - half)
        ok[:int(np.argmax(ok))] = True  # an object near the edge may still be pushed inwards
        for other in im.positions:
            if other != obj:
                # No nearer than the standoff, or than it starts if it starts nearer: it may move away.
                d = np.linalg.norm(pts - im.position(other)[:2], axis=1)
                ok &= d >= min(STANDOFF, float(d[0]) - 1e-9)
        bad = np.flatnonzero(~ok)
        last = (int(bad[0]) - 1) if bad.size else len(ts) - 1
        return pts[max(last, 0)]

    def goal_for(self, obj: str, toward: np.ndarray, im: ImaginedWorld,
                 feasible: Callable[[ImaginedWorld], Chain]) -> PushGoal:
        """Where must ``obj`` be for ``feasible`` (the next action, simulated) to succeed, pushing it ``toward``.

        The pushing network predicts the path to the farthest clear point; points along it are probed
        (every :data:`PROBE_STEP`, then bisected) and the first feasible one plus :data:`MARGIN` is the
        goal when the next action is feasible over the margin too (probed every :data:`MARGIN_STEP`).
        Feasibility need not hold on along the path (the iCub's left hand inserting into a body pushed
        along y: feasible at +0.170 m, not from +0.165 to +0.155, again from +0.150; a push to +0.149
        stopped in the gap): a point of the margin where it does not counts as a point before the
        first feasible one, and the probing goes on from there.
        """
        start = im.position(obj)
        pp = self._plan(obj, start, self.far_goal(obj, toward, im))
        path = pp.predicted_path
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path[:, :2], axis=0), axis=1))])
        if arc[-1] < PROBE_STEP:
            return PushGoal(None, float("inf"), path, 0)
        marks = np.unique(np.minimum(np.searchsorted(arc, np.arange(PROBE_STEP, arc[-1] + PROBE_STEP, PROBE_STEP)),
                                     len(path) - 1))
        best, probes, lo = float("inf"), 0, 0
        while True:
            first = None
            for k in marks[marks > lo]:
                c = feasible(im.moved(obj, path[k]))
                probes += 1
                if c.feasible:
                    first = int(k)
                    break
                best, lo = min(best, c.residual), int(k)
            if first is None:
                return PushGoal(None, best, path, probes)
            while first - lo > 1:
                mid = (lo + first) // 2
                probes += 1
                if feasible(im.moved(obj, path[mid])).feasible:
                    first = mid
                else:
                    lo = mid
            over = np.minimum(np.searchsorted(arc, arc[first] + np.arange(MARGIN_STEP, MARGIN + 1e-9, MARGIN_STEP)),
                              len(path) - 1)
            broken = None
            for k in np.unique(over[over > first]):
                c = feasible(im.moved(obj, path[k]))
                probes += 1
                if not c.feasible:
                    best, broken = min(best, c.residual), int(k)
                    break
            if broken is None:
                return PushGoal(path[int(over[-1])][:2].copy(), 0.0, path, probes)
            lo = broken

    # -- the push itself ----------------------------------------------------------------------------------
    def _behind(self, obj: str, centre: np.ndarray, u: np.ndarray,
                floor: float = -np.inf) -> tuple[np.ndarray, np.ndarray, float]:
        radius, gap = self.pushing.strokes.effector_radius, self.pushing.strokes.gap
        offset = contact_offset(self.memory[obj].percept, u, radius=radius)
        start = raised((np.asarray(centre, dtype=float) - u * (offset + gap))[None], floor)[0]
        above = np.array([start[0], start[1], max(start[2], self.think.tallest + TRANSIT)])
        return start, above, offset

    def _floor(self, effector: str, above: np.ndarray, spot: np.ndarray, q: np.ndarray) -> float:
        """With the body's volume, the lowest height of the pushing frame coming down onto a spot, as the world's.

        :func:`~pmp_schema.actions.strokes.descent_height`: the hand's geometry clear of the top in the
        postures it comes down in from ``above``, reached from ``q``.
        """
        if not self.sim.keep_out:
            return -np.inf

        def reach(p: np.ndarray, q0: np.ndarray) -> Rollout:
            return self.sim.reach_each(effector, [p], q0)[0]

        return descent_height(reach, self.sim.schema.body, effector, above, spot, q, self.world.table.height)

    def simulate(self, effector: str, obj: str, target: np.ndarray, im: ImaginedWorld, q: np.ndarray,
                 plan: str) -> tuple[VirtualAction, VirtualAction | None]:
        """Imagine pushing ``obj`` to ``target`` with ``effector``: the reach behind it, then the push.

        The push goes as in the world: leg by leg (one direction each), one unit force per round, each
        round reaching behind the object where it is predicted to be and following one unit of the
        virtual trajectory from there. The first and the last round of each leg are simulated (those in
        between lie on the same line). It is feasible when every reach succeeds, the effector tracks
        every stroke within :data:`PUSH_TRACKING`, and the predicted object arrives within
        :data:`MAX_PUSH_UNITS` unit forces.

        Returns:
            The reach (logged) and the push (logged), or None for the push when the reach failed.

        """
        # Only the pushing hand (or the tool it holds) touches the object: every other link keeps off it.
        with self.sim.among(self.think.others(im, {obj}), beside=self.think.obstacles(im, [obj])):
            return self._simulate(effector, obj, target, im, q, plan)

    def _simulate(self, effector: str, obj: str, target: np.ndarray, im: ImaginedWorld, q: np.ndarray,
                  plan: str) -> tuple[VirtualAction, VirtualAction | None]:
        start = im.position(obj)
        pp = self._plan(obj, start, target)
        blocked = self._blocked(obj, pp, im) if pp.iterations else None
        if blocked is not None:
            at = blocked.spot
            return self.think.record(VirtualAction(
                "reach", effector, obj, blocked.overlap, False, im, plan, np.zeros((0, 3)),
                why=f"the place behind {obj} where the hand comes down, ({at[0]:+.3f}, {at[1]:+.3f}), is taken by "
                    f"{blocked.blocker}")), None
        vt, path = pp.virtual_trajectory, pp.predicted_path
        if pp.iterations == 0:
            vt, path = np.vstack([vt, vt]), np.vstack([path, path])
        steps = np.diff(vt, axis=0)
        units = pp.units()
        legs = _legs(steps)
        u0 = _unit(steps[legs[0][0]]) if pp.iterations else np.zeros(3)
        first, above, _ = self._behind(obj, path[0], u0)
        floor = self._floor(effector, above, first, q)
        first, above, _ = self._behind(obj, path[0], u0, floor)
        reach = self.sim.chain(effector, (above, first), q)
        reach_va = self.think.record(VirtualAction(
            "reach", effector, obj, reach.residual, reach.feasible, im, plan, reach.path(effector),
            rollouts=reach.rollouts, why=self.think.why(reach, ("above the spot behind it", "the spot behind it"))))
        if not reach.feasible:
            return reach_va, None
        limit = int(np.searchsorted(units, MAX_PUSH_UNITS + 1e-9, side="right"))
        rolls, err, why = self._strokes(effector, obj, vt, path, _rounds(steps, units, legs, limit), q, reach.q_final,
                                        floor)
        hand = [r.x[effector] for r in rolls]
        end = path[min(limit, len(path)) - 1]
        moved = float(np.linalg.norm((end - start)[:2]))
        needed = float(np.linalg.norm(np.asarray(target)[:2] - start[:2]))
        short = units[-1] > MAX_PUSH_UNITS + 1e-9 or not pp.converged
        ok = bool(not why and not short and err <= PUSH_TRACKING)
        if not why and short:
            why = (f"the pushing network predicts {obj} moves {100 * moved:.1f} cm in {MAX_PUSH_UNITS} unit pushes, "
                   f"{100 * (needed - moved):.1f} cm short of the goal")
        elif not why and not ok:
            why = f"the hand falls {1000 * err:.1f} mm behind the virtual trajectory"
        after = im.moved(obj, end, note=f"after pushing {obj} with {effector}")
        goal = f"{obj} to ({target[0]:+.3f}, {target[1]:+.3f})"
        push_va = self.think.record(VirtualAction(
            "push", effector, goal, err, ok, after, plan, np.vstack(hand) if hand else np.zeros((0, 3)),
            predicted_path=path[:limit], rollouts=tuple(rolls), why=why, units=float(min(units[-1], MAX_PUSH_UNITS))))
        return reach_va, push_va


    def _strokes(self, effector: str, obj: str, vt: np.ndarray, path: np.ndarray,
                 rounds: list[tuple[int, int, np.ndarray, bool]], q: np.ndarray,
                 q_first: np.ndarray, floor: float) -> tuple[list[Rollout], float, str]:
        """Follow each simulated stroke behind the predicted object; (rollouts, worst tracking error, why not)."""
        floors = [floor] * len(rounds)
        places = [self._behind(obj, path[c], u, floor) for c, _, u, _ in rounds]
        if self.sim.keep_out:  # each stroke from its own height, the hand's depth above its start (as the world's)
            floors[1:] = [self._floor(effector, top, begin, q) for begin, top, _ in places[1:]]
            places = [self._behind(obj, path[c], u, f) for (c, _, u, _), f in zip(rounds, floors, strict=True)]
        # A later stroke along the same line starts from its approach point, reached from the body's start
        # posture: independent covert reaches, run as one batch.
        same = [i for i, r in enumerate(rounds) if i > 0 and not r[3]]
        batch = dict(zip(same, self.sim.reach_each(effector, [places[i][0] for i in same], q), strict=True))
        rolls, err = [], 0.0
        for i, ((c, d, u, new_leg), (begin, top, offset)) in enumerate(zip(rounds, places, strict=True)):
            q_round = q_first
            if i > 0:
                again = self.sim.chain(effector, (top, begin), q) if new_leg else None
                if not (again.feasible if again is not None else batch[i].reached):
                    miss = again.residual if again is not None else batch[i].residual
                    return rolls, max(err, miss), f"the hand cannot get behind {obj} for a later stroke"
                q_round = again.q_final if again is not None else batch[i].q_final
            # Each round re-plans from where the object is: the stroke follows one unit of the virtual
            # trajectory, restarted at the object's predicted centre.
            stroke = raised(np.vstack([begin, path[c] + (vt[c:d + 1] - vt[c]) - u * offset]), floors[i])
            def follow(p: np.ndarray, q0: np.ndarray = q_round) -> Rollout:
                return self.sim.follow(effector, p, q0, duration=max(path_length(p) / self.pushing.strokes.speed, 0.5))

            if self.sim.keep_out:  # the hand clears the top along the whole stroke, as the world's
                _, roll = cleared(follow, self.sim.schema.body, effector, stroke, self.world.table.height)
                over = over_the_top(self.sim.schema.body, effector, roll, path[c][2] + self.memory[obj].extents[2] / 2)
                if over > 0:
                    return rolls, err, (f"clearing the table lifts a stroke {1000 * over:.1f} mm over the highest "
                                        f"line that pushes {obj}")
            else:
                roll = follow(stroke)
            rolls.append(roll)
            err = max(err, tracking_error(roll, effector))
        return rolls, err, ""


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 0 else np.zeros(3)


def _rounds(steps: np.ndarray, units: np.ndarray, legs: list[tuple[int, int]],
            limit: int) -> list[tuple[int, int, np.ndarray, bool]]:
    """The strokes to simulate: the first and the last unit-force round of each leg, as the world pushes.

    Returns:
        (first row, last row, direction, starts a leg) of each; rounds in between lie on the same line.

    """
    out = []
    for a, b in legs:
        b = min(b, limit - 1)
        if a >= b:
            break
        marks = [a]
        while marks[-1] < b:
            nxt = int(np.searchsorted(units, units[marks[-1]] + 1.0 - 1e-9))
            marks.append(min(max(nxt, marks[-1] + 1), b))
        rounds = list(zip(marks[:-1], marks[1:], strict=True))
        picked = rounds if len(rounds) <= 2 else [rounds[0], rounds[-1]]
        u = _unit(steps[a])
        out += [(c, d, u, k == 0) for k, (c, d) in enumerate(picked)]
    return out


def _legs(steps: np.ndarray) -> list[tuple[int, int]]:
    """Runs of virtual-trajectory steps in one direction: (first row, last row) of each, rows of the VT."""
    if len(steps) == 0:
        return [(0, 0)]
    legs, a = [], 0
    for i in range(1, len(steps)):
        if float(_unit(steps[i]) @ _unit(steps[a])) < 1 - 1e-6:
            legs.append((a, i))
            a = i
    legs.append((a, len(steps)))
    return legs
