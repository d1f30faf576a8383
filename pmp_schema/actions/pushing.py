"""PushingNetwork: learning how objects move when pushed, and pushing them to a goal (Figs. 7-9, Eqs. 4-5)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pmp_schema import checks
from pmp_schema.actions import directions, looking
from pmp_schema.actions.action_hub import ActionHub
from pmp_schema.actions.identify import Identity, identify
from pmp_schema.actions.looking import look_at
from pmp_schema.actions.motor import Actor, Refusal, check_effector
from pmp_schema.actions.planning import EQ4, PushPlan, as_point, plan_push
from pmp_schema.actions.pushing_som import PushingSOM
from pmp_schema.actions.results import Exploration, PushOutcome, PushRound
from pmp_schema.actions.strokes import Stroke, StrokeSettings, contact_path, stroke, unit_stroke
from pmp_schema.concepts import ConceptNetwork, Percept
from pmp_schema.errors import InvalidParameterError, InvalidTargetError, InvalidTypeError, NoExperienceError
from pmp_schema.schema import BodySchema
from pmp_schema.world import Tabletop

#: Bounds on ``explore(pushes=)`` and ``push(max_rounds=)``: each is a simulated movement of about a second.
MAX_PUSHES = 100
MAX_ROUNDS = 1_000


class PushingNetwork:
    """The push sub-network: a growing pushing SOM fed by the object connector hub, and 8 direction neurons.

    Args:
        concepts: the concept network whose connector hub codes the objects.
        hub: the action connector hub that learns "push" (and "reach") affordances while exploring;
            a fresh one if None.
        contradiction: relative difference between predicted and observed displacement that counts as
            a contradiction (and grows the SOM).
        floor: absolute difference below which the two never contradict (m), for barely movable objects.
        strokes: how each push stroke is carried out in the world.
        eq4: the reading of Eq. 4 ("linear" or "paper", see :func:`plan_push`), chosen once for every
            plan, real push and imagined push this network makes.
        stop_beyond: a goal-directed push stops when a round's observed displacement differs from the
            predicted one by more than this fraction of it (and by more than twice ``floor``): the
            object is not what the network thought, and must be explored again.

    """

    def __init__(
        self,
        concepts: ConceptNetwork,
        *,
        hub: ActionHub | None = None,
        contradiction: float = 0.2,
        floor: float = 0.005,
        strokes: StrokeSettings | None = None,
        eq4: str = "linear",
        stop_beyond: float = 0.5,
    ) -> None:
        if not isinstance(concepts, ConceptNetwork):
            raise InvalidTypeError(f"concepts must be a ConceptNetwork, got {concepts!r}")
        contradiction = checks.real(contradiction, "contradiction", low=0.0, open_low=True)
        if contradiction >= 1:
            raise InvalidParameterError(f"contradiction must be in (0, 1), got {contradiction!r}")
        floor = checks.real(floor, "floor", low=0.0, unit="m")
        if eq4 not in EQ4:
            raise InvalidParameterError(f"eq4 must be one of {EQ4}, got {eq4!r}")
        checks.real(stop_beyond, "stop_beyond", low=0.0, open_low=True)
        self.eq4 = eq4
        self.stop_beyond = float(stop_beyond)
        self.concepts = concepts
        self.hub = hub if hub is not None else ActionHub(concepts)
        self.som = PushingSOM()
        self.contradiction = float(contradiction)
        self.floor = float(floor)
        self.strokes = strokes or StrokeSettings()

    # -- recall ----------------------------------------------------------------------------------------
    def activation(self, percept: Percept, *, b: float | None = None) -> np.ndarray:
        """A_i of every pushing neuron for a perceived object (sums to 1, or all zeros).

        The connector hub's activity is that of the relaxed concept network at the perception's ``b``
        (``b_rest`` when None), as every readout of this network.
        """
        return self.som.activation(self.concepts.object_activity(percept, b=b))

    def neuron(self, percept: Percept, *, b: float | None = None) -> int | None:
        """The pushing neuron that codes a perceived object, or None (never pushed, nor anything like it)."""
        return self.som.winner(self.concepts.object_activity(percept, b=b))

    def mobility(self, percept: Percept, *, b: float | None = None) -> float | None:
        """P = sum A_i P_i: the predicted displacement per unit force (m per unit push), or None."""
        return self.som.mobility(self.concepts.object_activity(percept, b=b))

    def contradicts(self, predicted: float | None, observed: float) -> bool:
        """Whether an observed displacement (m) contradicts the predicted one (no prediction always does)."""
        if predicted is None:
            return True
        return abs(observed - predicted) > max(self.contradiction * predicted, self.floor)

    def surprised(self, r: PushRound) -> bool:
        """Whether a round of a goal-directed push contradicts its prediction beyond :attr:`stop_beyond`."""
        predicted, observed = r.predicted_displacement, r.stroke.displacement
        return abs(observed - predicted) > max(self.stop_beyond * predicted, 2 * self.floor)

    def identify(self, displacement: float, among: Sequence[Percept] | None = None) -> list[Identity]:
        """Which object moved ``displacement`` m per unit push? Ranked (words, probability); see identify."""
        return identify(self, displacement, among)

    def plan(self, percept: Percept, start: object, goal: object, *, step: float = 0.2,
             tolerance: float = 0.01, preferred: bool = False,
             allowed: Sequence[int] | None = None, eq4: str | None = None, b: float | None = None) -> PushPlan:
        """Plan a push by the loop of Eqs. 4-5 until the predicted object is within ``tolerance`` of the goal.

        Args:
            percept: the object as perceived.
            start: the object's position, (x, y) or (x, y, z) (m); z defaults to the percept's height.
            goal: where it should go, (x, y) or (x, y, z) (m).
            step: fraction of a unit force per iteration.
            tolerance: stopping distance (m).
            preferred: push along the 8 preferred directions only (see :func:`plan_push`).
            allowed: with ``preferred``, the direction neurons that may be used.
            eq4: the reading of Eq. 4 for this plan alone (to compare them); None: the network's :attr:`eq4`.
            b: the bifurcation parameter the object was perceived at (see :meth:`mobility`).

        Raises:
            NoExperienceError: no pushing neuron is active for the object.
            InvalidTargetError: start or goal not 2 or 3 finite numbers.

        """
        p = self.mobility(percept, b=b)
        if p is None:
            raise NoExperienceError(f"no pushing experience of an object like {percept!r}; explore it first")
        z = percept.position[2] if percept.position is not None else 0.0
        return plan_push(p, as_point(start, z=z, what="start"), as_point(goal, z=z, what="goal"),
                         step=step, tolerance=tolerance, preferred=preferred, allowed=allowed,
                         eq4=self.eq4 if eq4 is None else eq4)

    # -- learning by exploration ------------------------------------------------------------------------
    def explore(
        self,
        world: Tabletop,
        schema: BodySchema,
        obj: str,
        effector: str = "r_hand",
        *,
        pushes: int = 3,
        q0: np.ndarray | None = None,
    ) -> Exploration:
        """Learn an object's mobility: reach it, then push it ``pushes`` unit forces in each of 8 directions.

        The object's connector-hub activity is what it is for the whole exploration. Before the first
        push the network predicts the displacement from what it has learnt; the pushing SOM grows a
        neuron, linked from every connector neuron above 0.86, only when an observed displacement
        contradicts the prediction (or there is none). Otherwise each displacement is averaged into the
        P_i of the coding neuron. Between directions, and when the next push would carry the object
        off the table or out of reach, the object is put back where the exploration began (the world
        goes back to its snapshot, as if the experimenter re-placed it); at the end the world is back in
        that state too.

        Raises:
            UnknownObjectError, UnknownEffectorError: a bad name (nothing moved).
            InvalidParameterError: ``pushes`` not an integer in [1, MAX_PUSHES].

        """
        percept = look_at(world, obj)
        check_effector(world, schema, effector)
        checks.integer(pushes, "pushes", low=1, high=MAX_PUSHES)
        if self.concepts.object_neuron(percept) is None:
            self.concepts.learn_object(percept)
        hub = self.concepts.object_activity(percept)
        predicted = self.som.mobility(hub)
        neuron = self.som.winner(hub)
        actor = Actor(world, schema, effector, q0=q0, handling=(obj,), beside=(obj,))
        home = (world.snapshot(), actor.state())

        def recentre() -> None:
            world.restore(home[0])
            actor.restore(home[1])

        seen: dict[int, list[float]] = {}
        skipped: list[tuple[int, int]] = []
        grew_at: int | None = None
        recentred, count, guess = 0, 0, predicted
        for k, angle in enumerate(directions.PREFERRED):
            u = directions.unit(float(angle))
            if k > 0:
                recentre()
                recentred += 1
            seen[k] = []
            for n in range(pushes):
                s = unit_stroke(actor, obj, u, self.strokes)
                if isinstance(s, Refusal) and n > 0:
                    recentre()
                    recentred += 1
                    s = unit_stroke(actor, obj, u, self.strokes)
                self.hub.experience(percept, "reach", success=isinstance(s, Stroke))
                if isinstance(s, Refusal):
                    skipped.extend((k, m) for m in range(n, pushes))
                    break
                d = s.displacement
                self.hub.experience(percept, "push", success=d > self.floor / 2)
                if self.contradicts(guess, d):
                    neuron = self.som.grow(hub, d)
                    if grew_at is None:
                        grew_at = count
                else:
                    assert neuron is not None
                    self.som.neurons[neuron].add(d)
                guess = self.som.mobility(hub)
                seen[k].append(d)
                count += 1
                if n + 1 < pushes and not looking.on_table(world.table, percept, s.after + u * d):
                    recentre()
                    recentred += 1
        recentre()
        if neuron is None:
            raise NoExperienceError(f"no push of {obj!r} could be made with {effector!r}: nothing reachable")
        return Exploration(
            object=obj, effector=effector, neuron=neuron, predicted=predicted, grew_at=grew_at,
            displacements={k: tuple(v) for k, v in seen.items()}, skipped=tuple(skipped),
            recentred=recentred, mobility=float(self.som.mobility(hub) or 0.0),
        )

    # -- goal-directed pushing ---------------------------------------------------------------------------
    def push(
        self,
        world: Tabletop,
        schema: BodySchema,
        obj: str,
        goal: object,
        effector: str = "r_hand",
        *,
        tolerance: float = 0.01,
        max_rounds: int = 40,
        units_per_round: float = 1.0,
        q0: np.ndarray | None = None,
    ) -> PushOutcome:
        """Push an object to a goal on the table, in closed loop with perception.

        Each round perceives the object, plans by Eqs. 4-5 from where it is (along the preferred
        directions, and for a flat-sided object only those normal to its faces: a point contact pushing
        a box obliquely or on a corner slides off it),
        drives the effector along the first leg of the virtual trajectory, at most ``units_per_round``
        unit forces (a moving attractor of the body
        schema, executed in the world), lets the object come to rest and perceives it again; rounds
        repeat until it is within ``tolerance`` of the goal. One unit force per round keeps every stroke
        within the experience the mobility was learnt from (a heavy box's response is far from linear
        in the attempted movement).

        Args:
            world: the tabletop.
            schema: the body schema.
            obj: the object's name.
            goal: (x, y) or (x, y, z) on the table (m).
            effector: the effector that pushes (a hand or a tool tip).
            tolerance: distance to the goal that counts as arrived (m).
            max_rounds: bound on the rounds.
            units_per_round: unit forces of the virtual trajectory executed per round, > 0.
            q0: the body's configuration at the start.

        Raises:
            UnknownObjectError, UnknownEffectorError: a bad name.
            InvalidTargetError: a goal that is not a point on the table where the object fits.
            NoExperienceError: the object has never been pushed, nor anything like it. Nothing moves
                when any of these is raised.

        """
        percept = look_at(world, obj)
        check_effector(world, schema, effector)
        checks.real(units_per_round, "units_per_round", low=0.0, open_low=True, high=MAX_PUSHES)
        checks.integer(max_rounds, "max_rounds", low=1, high=MAX_ROUNDS)
        checks.real(tolerance, "tolerance", low=0.0, open_low=True, unit="m")
        target = as_point(goal, z=percept.position[2], what="goal")
        if not looking.on_table(world.table, percept, target):
            raise InvalidTargetError(f"goal {np.round(target[:2], 3).tolist()} is off the table for {obj!r}")
        if self.mobility(percept) is None:
            raise NoExperienceError(f"no pushing experience of {obj!r} nor of anything like it; explore it first")
        actor = Actor(world, schema, effector, q0=q0, handling=(obj,), beside=(obj,))
        here = np.asarray(percept.position)
        positions, rounds, reason, ends, refusal = [here], [], "rounds", [], ""
        for _ in range(max_rounds):
            if np.linalg.norm((target - here)[:2]) <= tolerance:
                reason = "arrived"
                break
            plan = self.plan(percept, here, target, tolerance=tolerance, preferred=True,
                             allowed=directions.faces(percept))
            virtual, u = _first_stroke(plan, units_per_round)
            k = len(virtual)
            s = stroke(actor, obj, contact_path(actor, obj, virtual, u, self.strokes), self.strokes)
            if isinstance(s, Refusal):
                reason, refusal = "refused", s.why
                break
            rounds.append(PushRound(plan=plan, executed=k, stroke=s, predicted=plan.predicted_path[k - 1]))
            here = s.after
            positions.append(here)
            ends.append(len(actor.rollouts))
            if self.surprised(rounds[-1]):
                reason = "contradiction"
                break
        else:
            if np.linalg.norm((target - here)[:2]) <= tolerance:
                reason = "arrived"
        return PushOutcome(object=obj, effector=effector, goal=target, positions=np.array(positions),
                           rounds=tuple(rounds), tolerance=float(tolerance), reason=reason, refused=refusal,
                           rollouts=tuple(actor.rollouts), round_ends=tuple(ends))


def _first_stroke(plan: PushPlan, units: float) -> tuple[np.ndarray, np.ndarray]:
    """The rows of a plan's virtual trajectory for one stroke: one direction, at most ``units`` unit forces."""
    vt = plan.virtual_trajectory
    steps = np.diff(vt, axis=0)
    u = steps[0] / np.linalg.norm(steps[0])
    same = np.flatnonzero(steps @ u < np.linalg.norm(steps, axis=1) * (1 - 1e-6))
    end = int(same[0]) + 1 if same.size else len(vt)
    end = min(end, int(np.searchsorted(plan.units(), units + 1e-9)))
    return vt[:end], u
