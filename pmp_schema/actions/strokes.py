"""One push stroke in the world: approach behind the object, drive the effector along a path, back off."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pmp_schema.actions.looking import look_at
from pmp_schema.actions.motor import Actor, Refusal, contact_offset, path_length, settle
from pmp_schema.actions.planning import UNIT_PUSH
from pmp_schema.network.rollout import Rollout
from pmp_schema.robots.body import Body
from pmp_schema.robots.hand_depth import hand_bottoms, hand_depth
from pmp_schema.world import MoveResult

#: Clearance (m) of a robot's pushing hand over the table: its geometry's lowest point this high above the top.
TABLE_CLEARANCE = 0.01
#: Relaxations of a stroke at most, each raised by how far its hand's geometry came below the clearance.
CLEARING_TRIES = 3
#: Points at most of a stroke resampled by :func:`evenly`.
MAX_POINTS = 200
#: Depth (m) below an object's top at which a stroke must run to push it rather than graze it (measured with
#: the iCub's stick on the 5 cm body: 13 mm below the top moved it 2.6 cm a unit push; 3 mm above, 0.0 cm).
PUSH_BELOW_TOP = 0.005


@dataclass(frozen=True)
class StrokeSettings:
    """How a push stroke is carried out.

    Attributes:
        gap: the effector starts this far from the object's surface (m).
        speed: effector speed along the stroke (m/s); a unit stroke (gap + 5 cm) takes 1 s at 0.08.
        hold: time the last target is held, so a heavy object gets the servo's full force (s).
        effector_radius: radius of the world effector's contact sphere (m).
        back_off: time to back off along the stroke afterwards (s).

    """

    gap: float = 0.03
    speed: float = 0.08
    hold: float = 0.5
    effector_radius: float = 0.02
    back_off: float = 0.5


@dataclass(frozen=True)
class Stroke:
    """What one stroke did.

    Attributes:
        before: the object's perceived position before (m, (3,)).
        after: its perceived position once it came to rest (m, (3,)).
        move: the world's report of the pushing movement itself.
        units: attempted effector movement past the contact (unit forces).

    """

    before: np.ndarray
    after: np.ndarray
    move: MoveResult
    units: float

    @property
    def displacement(self) -> float:
        """Distance the object moved on the table (m)."""
        return float(np.linalg.norm((self.after - self.before)[:2]))


def stroke_start(actor: Actor, name: str, centre: np.ndarray, u: np.ndarray, settings: StrokeSettings) -> np.ndarray:
    """The approach point: behind the object along ``u``, ``gap`` from its surface, at its centre's height."""
    offset = contact_offset(look_at(actor.world, name), u, radius=settings.effector_radius)
    return np.asarray(centre, dtype=float) - u * (offset + settings.gap)


def pushing_height(body: Body, effector: str, q: np.ndarray, table_height: float) -> float:
    """The lowest height (m) of a robot's pushing frame: its hand's geometry, in posture ``q``, clear of the top.

    A floating effector pushes at the object's centre height; a robot's hand reaches below its frame
    (:func:`~pmp_schema.robots.hand_depth.hand_depth`), so it pushes from at least this high.
    """
    return float(table_height + hand_depth(body, effector, q) + TABLE_CLEARANCE)


def descent_height(reach: Callable[[np.ndarray, np.ndarray], Rollout], body: Body, effector: str,
                   above: np.ndarray, spot: np.ndarray, q: np.ndarray, table_height: float) -> float:
    """The lowest height (m) of a robot's pushing frame where it comes down from ``above`` onto ``spot``.

    :func:`pushing_height` in the posture the hand has above the spot is where the descent starts:
    coming down the wrist turns and the hand may reach deeper (measured on the iCub's right hand
    coming down behind the body it pushes across the table in the mirror layout: 59.6 mm below its
    frame above the spot, 71.9 mm at it, 2.3 mm into the top). So the descent is relaxed to that
    height, raised by how far its hand's geometry came below :data:`TABLE_CLEARANCE` over the movement,
    and relaxed again, up to :data:`CLEARING_TRIES` times (as :func:`cleared` does along a stroke). The
    spot's own height is kept when it is higher.

    Args:
        reach: relaxes the body schema to a point (3,) (m) from a posture, and returns the rollout.
        body: the body.
        effector: the pushing frame.
        above: the point above the spot the hand comes down from (m, (3,)).
        spot: where it comes down (m, (3,)).
        q: the posture the reach above starts from.
        table_height: z of the top (m).

    Returns:
        The height; for a body without collision geometry on the hand, :func:`pushing_height`'s.
    """
    over = reach(np.asarray(above, dtype=float), q)
    floor = pushing_height(body, effector, over.q_final, table_height)
    for _ in range(CLEARING_TRIES - 1):
        height = max(float(spot[2]), floor)
        down = reach(np.array([spot[0], spot[1], height]), over.q_final)
        short = float(table_height + TABLE_CLEARANCE - np.min(hand_bottoms(body, effector, down.q)[1]))
        if not short > 1e-4:
            break
        floor = height + short
    return floor


def cleared(follow: Callable[[np.ndarray], Rollout], body: Body, effector: str, path: np.ndarray,
            table_height: float) -> tuple[np.ndarray, Rollout]:
    """A stroke raised until its hand's geometry stays :data:`TABLE_CLEARANCE` above the top over the whole movement.

    The height a stroke starts from (:func:`pushing_height`) holds for the posture it comes down in;
    along the stroke the wrist turns and the hand reaches deeper (measured on the iCub: 53 to 75 mm
    below its frame over a 30 cm push across the body), so the stroke is relaxed, lifted by the
    largest shortfall, and relaxed again, up to :data:`CLEARING_TRIES` times. The raised stroke starts
    where the original did, straight below its raised start, at the stroke's speed (:func:`evenly`):
    the hand comes down where it was planned to, then rises to the stroke's height (a path that
    started above the hand would count the lift as a tracking error). The samples of the lift are the
    approach's: only those past it are measured again.

    Args:
        follow: relaxes the body schema along a path (N, 3) (m), covertly, and returns the rollout
            (its duration for the path's length).
        body: the body.
        effector: the pushing frame.
        path: the stroke (m, (N, 3)).
        table_height: z of the top (m).

    Returns:
        The stroke as raised and its rollout (the last one relaxed).
    """
    stroke, lift = np.array(path, dtype=float), 0.0
    path, r = stroke, follow(stroke)
    for _ in range(CLEARING_TRIES - 1):
        after = r.t >= r.t[-1] * lift / max(path_length(path), 1e-12)  # the samples past the lift
        short = float(table_height + TABLE_CLEARANCE - np.min(hand_bottoms(body, effector, r.q[after])[1]))
        if not short > 1e-4:
            break
        lift += short
        path = evenly(np.vstack([stroke[:1], stroke + [0.0, 0.0, lift]]))
        r = follow(path)
    return path, r


def over_the_top(body: Body, effector: str, r: Rollout, top: float) -> float:
    """How far (m) a raised stroke's pushing geometry runs above the highest line that still pushes an object.

    A stroke that clears the table is raised (:func:`cleared`); a tool whose hand reaches below it may be
    raised until the tool runs over the object instead of pushing it. The pushing geometry is the
    tool's own for a tool tip, the hand's for a hand (:func:`~pmp_schema.robots.hand_depth.hand_bottoms`
    with ``own``); it pushes while its lowest point at the stroke's end runs :data:`PUSH_BELOW_TOP` below
    the object's top. Positive: it runs over it.

    Args:
        body: the body.
        effector: the pushing frame.
        r: the stroke's rollout.
        top: z of the object's top (m).
    """
    bottom = float(hand_bottoms(body, effector, r.q[-1:], own=True)[1][0])
    if not np.isfinite(bottom):  # no geometry: the frame pushes
        bottom = float(r.x[effector][-1, 2])
    return bottom - (top - PUSH_BELOW_TOP)


def evenly(path: np.ndarray) -> np.ndarray:
    """A polyline (N, 3) (m) resampled at equal arc lengths, no longer apart than its shortest segment.

    A moving attractor passes its points at equal times (:mod:`pmp_schema.network.paths`): evenly
    spaced, it moves at one speed along them.
    """
    path = np.asarray(path, dtype=float)
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(steps)])
    shortest = float(np.min(steps[steps > 1e-9])) if np.any(steps > 1e-9) else 1.0
    count = int(min(max(len(path), np.ceil(arc[-1] / shortest) + 1), MAX_POINTS))
    at = np.linspace(0.0, arc[-1], count)
    return np.stack([np.interp(at, arc, path[:, k]) for k in range(3)], axis=1)


def raised(path: np.ndarray, floor: float) -> np.ndarray:
    """A path (N, 3) (m) with every point at least at height ``floor`` (m)."""
    out = np.array(path, dtype=float)
    out[:, 2] = np.maximum(out[:, 2], floor)
    return out


def contact_path(actor: Actor, name: str, virtual: np.ndarray, u: np.ndarray,
                 settings: StrokeSettings) -> np.ndarray:
    """The effector's path for a virtual trajectory of the point of contact: the approach point, then VT.

    The virtual trajectory starts at the object's centre (Eq. 4); the effector's centre runs behind it by
    the contact offset along the initial direction ``u``.
    """
    offset = contact_offset(look_at(actor.world, name), u, radius=settings.effector_radius)
    start = stroke_start(actor, name, virtual[0], u, settings)
    return np.vstack([start, np.asarray(virtual, dtype=float) - u * offset])


def stroke(actor: Actor, name: str, path: np.ndarray, settings: StrokeSettings) -> Stroke | Refusal:
    """Push an object with the effector along ``path`` (its first point: the approach point), then back off.

    Returns:
        The stroke, or the :class:`~pmp_schema.actions.motor.Refusal` when the body schema cannot reach
        the approach point or imagination judged the stroke itself failed: the stroke is then not
        done (the hand stays at the approach point, the object untouched).

    """
    world = actor.world
    before = np.asarray(look_at(world, name).position)
    u = path[-1] - path[0]
    u = u / max(float(np.linalg.norm(u)), 1e-12)
    if actor.embodied:  # the hand's geometry clears the table, in the posture it comes down in
        above = np.array([*path[0][:2], max(path[0][2], actor.transit_height)])
        fields = actor.kept_out()

        def reach(p: np.ndarray, q0: np.ndarray) -> Rollout:
            return actor.schema.reach({actor.effector: p}, q0=q0, fields=fields)

        path = raised(path, descent_height(reach, actor.schema.body, actor.effector, above, path[0], actor.q,
                                           world.table.height))
    if not actor.approach(path[0], along=u):
        return Refusal(why=f"the body schema cannot reach the approach point {np.round(path[0], 3).tolist()} "
                           f"behind {name}")
    length = path_length(path)

    def duration_of(p: np.ndarray) -> float:  # s, at the stroke's speed
        return max(path_length(p) / settings.speed, 0.1)

    if actor.embodied:  # along the whole stroke, not only where it comes down
        path, r = cleared(lambda p: actor.relaxed(p, duration=duration_of(p)), actor.schema.body, actor.effector,
                          path, world.table.height)
        seen = look_at(world, name)
        over = over_the_top(actor.schema.body, actor.effector, r, seen.position[2] + seen.extents[2] / 2)
        if over > 0:  # the hand's geometry lifted the stroke over the object: it would not push it
            return Refusal(why=f"clearing the table lifts the stroke {1000 * over:.1f} mm over the highest line that "
                               f"pushes {name}", rollout=r)
        move = actor.drive(r, duration=r.duration, hold=settings.hold)
    else:
        move = actor.follow(path, duration=duration_of(path), hold=settings.hold)
    if isinstance(move, Refusal):
        return move
    back = np.array([path[-1], path[0]])
    # A back-off imagination judges failed is not done either; the next approach starts from the stroke's end.
    actor.follow(back, duration=settings.back_off)
    actor.along = u
    settle(world)
    after = np.asarray(look_at(world, name).position)
    return Stroke(before=before, after=after, move=move, units=max(0.0, length - settings.gap) / UNIT_PUSH)


def unit_stroke(actor: Actor, name: str, u: np.ndarray, settings: StrokeSettings) -> Stroke | Refusal:
    """One unit force along ``u``: from the approach point, ``gap`` to the contact and 5 cm past it."""
    centre = np.asarray(look_at(actor.world, name).position)
    start = stroke_start(actor, name, centre, u, settings)
    return stroke(actor, name, np.array([start, start + u * (settings.gap + UNIT_PUSH)]), settings)
