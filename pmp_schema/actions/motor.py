"""Overt action: one effector of the body schema driving the same-named effector of the world.

Every movement is first relaxed in the body schema; the world's force-limited effector is then driven
along the rollout's effector path, or, in a world with the robot's body, the body's joint servos track
the rollout's q(t), so what happens on the table is what the body schema planned.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pmp_schema.actions import looking
from pmp_schema.concepts import Percept
from pmp_schema.errors import InvalidParameterError, UnknownEffectorError
from pmp_schema.network.contributions import Orientation, Posture
from pmp_schema.network.rollout import Rollout
from pmp_schema.robots import checks as body_checks
from pmp_schema.robots.hand_depth import sparing
from pmp_schema.schema import OVERT, BodySchema
from pmp_schema.world import Execution, MoveResult, Tabletop
from pmp_schema.world.scene import object_obstacle

#: Speed of transit movements between pushes (m/s) and their shortest duration (s).
TRANSIT_SPEED = 0.25
MIN_DURATION = 0.4


@dataclass(frozen=True)
class Refusal:
    """A movement the world was not asked to do: imagination judged it failed (no overt action for a covert one).

    Attributes:
        why: what the covert movement did, in words (which effector missed its target and by how much,
            or what its geometry went into).
        rollout: the covert rollout that was judged, or None when no movement was relaxed (a point
            the body schema cannot reach, checked before anything moved).

    """

    why: str
    rollout: Rollout | None = None


#: Largest move (m) of an effector between two samples of a movement that may be done: a relaxation that
#: leaps further has jumped (measured on the iCub: a carry's moving attractor ended on its target after
#: its hand leapt 426.7 mm in one sample, the joints 1.75 rad; the servos then swept the hand and the
#: part it held through the table, 434 N). Sound movements step at most 60 mm (a contact row pressing a
#: start out of a keep-out's clearance); the servos follow those along their path, slower.
LEAP = 0.1


def leap(rollout: Rollout) -> tuple[str, float]:
    """The effector that moves furthest between two samples of a rollout, and how far (m)."""
    steps = {e: float(np.max(np.linalg.norm(np.diff(x, axis=0), axis=1))) if len(x) > 1 else 0.0
             for e, x in rollout.x.items()}
    return max(steps.items(), key=lambda kv: kv[1], default=("", 0.0))


def judged_failed(rollout: Rollout, *, tolerance: float | None = None, angle_tolerance: float | None = None) -> str:
    """Why imagination judges a covert movement failed, in words; empty when it succeeded (then it may be done).

    A rollout whose effector leaps more than :data:`LEAP` between two samples has failed whatever its
    end. Otherwise the verdict is the rollout's own (:attr:`Rollout.reached`: every effector within its
    tolerance, and, with a collision field, its geometry out of what the field keeps it from), or, with
    ``tolerance``, the same with the residual the action needs (m; a hand coming down to touch a
    part need only come within the grasp's touching distance); ``angle_tolerance``: the wrist goal's
    own (rad; default the rollout's).
    """
    turn = rollout.angle_tolerance if angle_tolerance is None else float(angle_tolerance)
    tol = rollout.tolerance if tolerance is None else max(float(tolerance), rollout.tolerance)
    missed = [f"{e} ended {1000 * err:.1f} mm from its target" for e, err in rollout.error.items() if err > tol]
    missed += [f"{e} ended {angle:.3f} rad off its wrist goal" for e, angle in rollout.angle_error.items()
               if angle > turn]
    if rollout.collision_free is False and rollout.min_distance is not None:
        missed.append(f"its geometry went {-1000 * rollout.min_distance:.1f} mm into what it was kept out of")
    who, far = leap(rollout)
    leapt = far > LEAP
    if leapt:
        missed.append(f"{who} leapt {1000 * far:.1f} mm between two samples")
    elif rollout.reached or (tolerance is not None and not missed and rollout.collision_free is not False):
        return ""
    return "imagination judged the movement failed: " + ("; ".join(missed) or rollout.summary())


@dataclass(frozen=True)
class ActorState:
    """Where an actor's body and the world's servo target were, to go back to with the world's snapshot."""

    q: np.ndarray
    target: np.ndarray
    synced: bool
    along: np.ndarray | None


class Actor:
    """Couples one effector of a body schema to the world's effector of the same name.

    Args:
        world: the tabletop.
        schema: the body schema; ``effector`` must be one of its effectors.
        effector: the effector (a hand, or a tool tip) that acts.
        q0: the body's configuration at the start (default: its home posture). In a world with the
            robot's own body the actor starts where the robot stands (its servos' targets), whatever
            ``q0`` says: a body cannot start anywhere else; ``q0`` (default: where it stands) is then
            the rest posture that every reach of the actor is pulled towards, as imagination's reaches
            start from it. Pulled towards wherever each movement started, the body drifts approach
            after approach (measured on the iCub in a push of five strokes: its torso's roll and yaw
            and the left elbow at their limits, and the next stroke no longer followed).
        clearance: height above the tallest object at which the effector travels between pushes (m).
        handling: the objects this actor acts on; in a world with the robot's own body, every other
            object (where it is seen at each movement) is kept out of every link, as the table is.
        beside: objects that no link but the acting hand (or the tool it holds) may touch, handled or
            not (the object pushed, the one a carried part goes into): kept out of every other link, as
            the table is.

    Raises:
        UnknownEffectorError: the effector is not in the schema or not in the world.

    """

    def __init__(
        self,
        world: Tabletop,
        schema: BodySchema,
        effector: str,
        *,
        q0: np.ndarray | None = None,
        clearance: float = 0.05,
        handling: Sequence[str] = (),
        beside: Sequence[str] = (),
    ) -> None:
        check_effector(world, schema, effector)
        self.world, self.schema, self.effector = world, schema, effector
        self.embodied = world.robot is not None
        given = q0
        if self.embodied:
            q0 = world.q_command
        elif q0 is None:
            q0 = schema.body.neutral()
        self.q = np.array(q0, dtype=float)
        #: The posture reaches of the robot's body are pulled towards (None: each reach's own start).
        self.rest = None
        if self.embodied:
            self.rest = self.q.copy() if given is None else body_checks.configuration(schema.body, given)
        self._target = world.effector_position(effector)
        # The robot's hand is where its body is; a floating effector has to be brought there first.
        self._synced = self.embodied
        self.transit_height = world.table.height + looking.tallest(world) + clearance
        self.rollouts: list[Rollout] = []
        #: Fields added to every movement of the actor (e.g. a wrist pose kept while carrying).
        self.fields: list = []
        #: What every movement of the robot's own body keeps its links out of besides the objects not
        #: handled: the table top, every link but the acting hand's (the floating effectors have no links).
        self.keep_out: list = [sparing(world.table.obstacle(), schema.body, effector)] if self.embodied else []
        self.handling = tuple(handling)
        self.beside = tuple(beside)
        #: Direction of the last stroke (unit (3,)), or None after a transit.
        self.along: np.ndarray | None = None

    @property
    def hand(self) -> np.ndarray:
        """The effector's position in the body schema (m); after any move, also the world's servo target."""
        return self.schema.forward(self.q)[self.effector]

    def state(self) -> ActorState:
        """The actor's state, to :meth:`restore` together with a world snapshot taken at the same time."""
        return ActorState(self.q.copy(), self._target.copy(), self._synced, self.along)

    def restore(self, state: ActorState) -> None:
        """Go back to a state from :meth:`state` (restore the world's snapshot of the same moment too)."""
        self.q, self._target, self._synced = state.q.copy(), state.target.copy(), state.synced
        self.along = state.along

    def kept_out(self) -> list:
        """What the next movement keeps every link out of: :attr:`keep_out` and the objects not handled, as seen now."""
        if not self.embodied or not self.keep_out:
            return list(self.keep_out)
        seen = looking.look(self.world)
        shapes = {n: object_obstacle(p.position, p.extents, yaw=p.yaw or 0.0) for n, p in seen.items()
                  if (n not in self.handling or n in self.beside) and p.extents is not None}
        return [*self.keep_out, *(sparing(o, self.schema.body, self.effector) if n in self.beside else o
                                  for n, o in shapes.items())]

    def can_reach(self, point: np.ndarray) -> bool:
        """Whether the body schema reaches a point from the current posture (covert, nothing moves)."""
        return bool(self.schema.reach({self.effector: np.asarray(point, float)}, q0=self.q,
                                      fields=self.kept_out()).reached)

    def reach(self, point: np.ndarray, *, duration: float | None = None, hold: float = 0.0,
              tolerance: float | None = None, at_rest: bool = True, retries: int | None = None) -> bool:
        """Reach a point overtly: relax the body schema, then drive the world's effector along its path.

        ``at_rest``: pull the posture towards :attr:`rest` (transit between pushes); without it the reach
        is the body schema's plain point attractor, as imagination reaches (the movement of a held part).
        ``retries``: the body schema's (:meth:`~pmp_schema.schema.BodySchema.reach`); 0 relaxes with
        the actor's fields as they are (a wrist goal's retries begin with a relaxation of their own).

        Returns:
            Whether the body schema reached the point; if not, nothing moved (:meth:`drive`).

        """
        point = np.asarray(point, dtype=float)
        if duration is None:
            duration = max(MIN_DURATION, float(np.linalg.norm(point - self.hand)) / TRANSIT_SPEED)
        r = self.schema.reach({self.effector: point}, q0=self.q, duration=duration, settings=OVERT,
                              fields=[*self.kept_out(), *self.fields, *(self._at_rest() if at_rest else [])],
                              retries=retries)
        return not isinstance(self.drive(r, duration=duration, hold=hold, tolerance=tolerance), Refusal)

    def _at_rest(self) -> list:
        """The pull of a reach towards :attr:`rest` (the schema's posture stiffness), for the robot's body."""
        if self.rest is None or self.schema.posture_stiffness == 0:
            return []
        return [Posture(q_ref=self.rest, stiffness=self.schema.posture_stiffness)]

    def follow(self, path: np.ndarray, *, duration: float, hold: float = 0.0,
               tolerance: float | None = None) -> MoveResult | Execution | Refusal:
        """Follow a path (N, 3) (m) as a moving attractor of the body schema, and do it in the world.

        Returns:
            What the world did, or the :class:`Refusal` when imagination judged the movement failed
            (nothing moved: :meth:`drive`).
        """
        return self.drive(self.relaxed(path, duration=duration), duration=duration, hold=hold, tolerance=tolerance)

    def relaxed(self, path: np.ndarray, *, duration: float) -> Rollout:
        """The body schema's covert movement along a path (N, 3) (m) from the actor's posture: :meth:`follow`'s."""
        return self.schema.follow({self.effector: np.asarray(path, dtype=float)}, q0=self.q, duration=duration,
                                  fields=[*self.kept_out(), *self.fields])

    def approach(self, point: np.ndarray, *, along: np.ndarray | None = None) -> bool:
        """Go to a point next to the table by way of the transit height: up, across, down.

        When the last stroke went along the same direction ``along`` and the point lies ahead on its
        line (the object was pushed on along it), the effector goes there straight instead.

        Returns:
            False when the body schema cannot reach the point (checked before anything moves).

        """
        point = np.asarray(point, dtype=float)
        if along is not None and self.along is not None and float(along @ self.along) > 0.999:
            ahead = point - self.hand
            lateral = ahead - (ahead @ along) * along
            if ahead @ along > -1e-3 and float(np.linalg.norm(lateral)) < 5e-3:
                return self.reach(point)
        above = np.array([point[0], point[1], max(point[2], self.transit_height)])
        if not (self.can_reach(point) and self.can_reach(above)):
            return False
        self.along = None
        here = self.hand
        if here[2] < self.transit_height - 1e-3:
            lift = np.array([here[0], here[1], self.transit_height])
            if not self.reach(lift):
                return False
        return self.reach(above) and self.reach(point)

    def drive(self, rollout: Rollout, *, duration: float, hold: float = 0.0,
              tolerance: float | None = None) -> MoveResult | Execution | Refusal:
        """Do a movement of the body schema from the actor's posture (:meth:`relaxed`) in the world.

        A movement that imagination judged failed (:func:`judged_failed`) is not done: the world is not
        touched, the actor stays where it is, and the :class:`Refusal` says why. The body would
        otherwise be driven along a path that the body schema itself could not follow. ``tolerance``:
        the residual the movement's action needs (m; default the rollout's own).
        """
        turns = [f.tolerance for f in self.fields if isinstance(f, Orientation) and f.tolerance is not None]
        why = judged_failed(rollout, tolerance=tolerance, angle_tolerance=max(turns, default=None))
        if why:
            return Refusal(why=why, rollout=rollout)
        path = rollout.x[self.effector]
        if not self._synced:
            self._bring_to(path[0])
        if self.embodied:
            result: MoveResult | Execution = self.world.execute(rollout, hold=hold)
        else:
            result = self.world.move_effector(self.effector, path, duration=duration, hold=hold)
        self._target = np.asarray(result.target)
        self.q = rollout.q_final
        if self.embodied:  # the body schema goes on from where the body is (a contact may have held it back)
            self.world.stand()
            self.q = self.world.q_command
        self.rollouts.append(rollout)
        return result

    def _bring_to(self, point: np.ndarray) -> None:
        # The world's effector starts parked away from the body's hand: join them above the table first.
        up = max(self._target[2], point[2], self.transit_height)
        path = np.array([self._target, [*self._target[:2], up], [*point[:2], up], point])
        length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        self.world.move_effector(self.effector, path, duration=max(MIN_DURATION, length / TRANSIT_SPEED))
        self._target = np.asarray(point, dtype=float)
        self._synced = True


def check_effector(world: Tabletop, schema: BodySchema, effector: str) -> None:
    """Raise UnknownEffectorError unless both the schema and the world have the effector."""
    for known in (schema.effectors, world.effectors):
        if effector not in known:
            raise UnknownEffectorError(str(effector), known)


def contact_offset(percept: Percept, u: np.ndarray, *, radius: float) -> float:
    """Distance from an object's centre at which an effector moving along ``u`` first touches it (m).

    A sphere or an upright cylinder offers its radius in every direction; a box offers the support
    distance of its footprint (at its seen heading) along ``u``. All from what was perceived.

    Raises:
        InvalidParameterError: a percept without extents (nothing says how big the object is).

    """
    if percept.extents is None:
        raise InvalidParameterError(f"the percept of {percept.name!r} has no extents: its size was not seen")
    ext = percept.extents
    if percept.shape in ("sphere", "cylinder"):
        return ext[0] / 2 + radius
    yaw = percept.yaw or 0.0
    c, s = np.cos(yaw), np.sin(yaw)
    local = np.array([c * u[0] + s * u[1], -s * u[0] + c * u[1]])
    return float(abs(local[0]) * ext[0] / 2 + abs(local[1]) * ext[1] / 2) + radius


def settle(world: Tabletop, *, speed: float = 0.002, step: float = 0.25, longest: float = 4.0) -> None:
    """Let the world run until every object is slower than ``speed`` (m/s), at most ``longest`` (s)."""
    waited = 0.0
    while waited < longest and world.settle(step) > speed:
        waited += step


def path_length(path: Sequence[Sequence[float]]) -> float:
    """Length of a polyline (m)."""
    p = np.asarray(path, dtype=float)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0
