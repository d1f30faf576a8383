"""Where the carrying hand must go to insert a face's screw into a body's hole: waypoints from geometry."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pmp_schema.errors import InvalidParameterError
from pmp_schema.robots.body import Body
from pmp_schema.robots.hand_depth import hand_reach

#: Radius of the hand's contact sphere (m): the hand grasps the face touching its top.
HAND_RADIUS = 0.02
#: Clearance (m) of a carried part over the other objects.
CLEARANCE = 0.02
#: Run-up (m) of the slide into the hole along the screw's axis.
RUN_UP = 0.03
#: Height (m) of the approach above the grasp point.
APPROACH = 0.05
#: Height (m) at which the held part slides over the table: enough not to scrape it.
SKIM = 0.0015


@dataclass(frozen=True)
class InsertionWaypoints:
    """The hand's targets for picking a part up and inserting its screw (m, (3,) each, root frame).

    Attributes:
        above: above the grasp point, where the hand comes down from.
        grasp: the hand touching the part's top, at its centre.
        lift: straight above the grasp, at the carrying height.
        over: above the pre-insertion point, at the carrying height.
        pre: the part resting at table height, its screw ``RUN_UP`` short of the hole.
        insert: the screw's tip at the hole's mouth.
        offset: screw tip minus hand centre while the part is held (m), the part turned by ``turn``.
        turn: how far (rad, about the vertical, counter-clockwise seen from above) the hand must turn
            the part so that its screw points into the hole; 0 when the part is slid as it lies.

    """

    above: np.ndarray
    grasp: np.ndarray
    lift: np.ndarray
    over: np.ndarray
    pre: np.ndarray
    insert: np.ndarray
    offset: np.ndarray
    turn: float = 0.0

    @property
    def pick(self) -> tuple[np.ndarray, np.ndarray]:
        """The picking targets, in order."""
        return self.above, self.grasp

    @property
    def carry(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The carrying and inserting targets, in order."""
        return self.lift, self.over, self.pre, self.insert


#: Room (m) left between a robot hand's geometry and the object the part goes into, when the screw is in.
HAND_CLEARANCE = 0.01
#: How far (m) inside the part's top edge the hand's frame stays when it grasps off the centre.
EDGE = 0.01


def grasp_point(centre: np.ndarray, extents: tuple[float, float, float], *,
                hand_radius: float = HAND_RADIUS, shift: np.ndarray | None = None) -> np.ndarray:
    """Hand centre that touches a resting part's top at its centre, or ``shift`` (m, (2,)) off it (m, (3,))."""
    g = np.asarray(centre, dtype=float) + [0.0, 0.0, extents[2] / 2 + hand_radius]
    if shift is not None:
        g[:2] += np.asarray(shift, dtype=float)[:2]
    return g


def grasp_shift(reach: float, *, centre: np.ndarray, extents: tuple[float, float, float],
                screw: np.ndarray) -> np.ndarray:
    """Where (m, (2,), from the top's centre) a robot hand grasps a part so that it stays clear of the hole's object.

    When the screw is in, the object the part goes into begins at the screw's tip: a hand that reaches
    ``reach`` (m, :func:`~pmp_schema.robots.hand_depth.hand_reach`) from its frame towards the screw
    would touch it (and push it away) unless it grasps that much further back, :data:`HAND_CLEARANCE`
    to spare; never further than :data:`EDGE` inside the top's edge.
    """
    axis = np.asarray(screw, dtype=float)[:2] - np.asarray(centre, dtype=float)[:2]
    tip = float(np.linalg.norm(axis))
    axis = axis / max(tip, 1e-9)
    back = min(max(reach + HAND_CLEARANCE - tip, 0.0), max(min(extents[:2]) / 2 - EDGE, 0.0))
    return -back * axis


def clear_grasp(body: Body, hand: str, q: np.ndarray, *, centre: np.ndarray, extents: tuple[float, float, float],
                screw: np.ndarray) -> np.ndarray:
    """:func:`grasp_shift` for a robot's hand in the posture ``q`` it has above the part (m, (2,))."""
    axis = np.asarray(screw, dtype=float)[:2] - np.asarray(centre, dtype=float)[:2]
    reach = hand_reach(body, hand, q, np.array([axis[0], axis[1], 0.0]))
    return grasp_shift(reach, centre=centre, extents=extents, screw=screw)


def hole_axis(hole: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """The horizontal direction (unit (3,), z = 0) into a hole in an object's side: from its mouth to the centre.

    Raises:
        InvalidParameterError: a hole that is not beside the centre (a mouth over or under it).
    """
    d = np.asarray(centre, dtype=float)[:2] - np.asarray(hole, dtype=float)[:2]
    n = float(np.linalg.norm(d))
    if not n > 1e-6:
        raise InvalidParameterError(f"a hole at {np.round(hole, 4).tolist()} is not in the side of an object "
                                    f"centred at {np.round(centre, 4).tolist()}")
    return np.array([d[0] / n, d[1] / n, 0.0])


def _turned(v: np.ndarray, angle: float) -> np.ndarray:
    """``v`` turned by ``angle`` (rad) about the vertical."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


def waypoints(
    *,
    part_centre: np.ndarray,
    part_extents: tuple[float, float, float],
    screw: np.ndarray,
    hole: np.ndarray,
    tallest: float,
    offset: np.ndarray | None = None,
    grasp: np.ndarray | None = None,
    hand_radius: float = HAND_RADIUS,
    into: np.ndarray | None = None,
    shift: np.ndarray | None = None,
) -> InsertionWaypoints:
    """The hand's waypoints for grasping a part and inserting its screw into a hole.

    The part is put down beside the hole, its screw pointing at it, and slid along the screw's axis
    (the horizontal direction from the part's centre to the screw's tip; the catalog's face has it
    along +y, or along -y when turned by 180 degrees). With ``into`` the hand turns the part about the
    vertical (:attr:`InsertionWaypoints.turn`) until its screw points along ``into`` and slides it
    along that: a hole whose object was turned (a push turns what it pushes) is entered along its own
    axis, not across it.

    Args:
        part_centre: the part's centre (m).
        part_extents: its full extents (m).
        screw: the screw's tip (m) where the part rests now.
        hole: the hole's mouth (m).
        tallest: z of the highest top the carried part must clear (m).
        offset: screw tip minus hand centre as measured on the held part (m); predicted from the
            geometry when ``None``.
        grasp: where the hand grasps (m); the top's centre when ``None``.
        hand_radius: the hand's contact-sphere radius (m).
        into: the direction into the hole (:func:`hole_axis`), for a hand that can turn the part;
            ``None``: the part keeps its heading (a floating hand).
        shift: where the hand grasps, from the top's centre (m, (2,); :func:`grasp_shift`); at the
            centre when ``None``.

    """
    g = grasp_point(part_centre, part_extents, hand_radius=hand_radius, shift=shift) if grasp is None \
        else np.asarray(grasp)
    off = np.asarray(screw, dtype=float) - g if offset is None else np.asarray(offset, dtype=float)
    axis = np.asarray(screw, dtype=float)[:2] - np.asarray(part_centre, dtype=float)[:2]
    axis = axis / max(float(np.linalg.norm(axis)), 1e-9)
    turn = 0.0
    if into is not None:
        d = np.asarray(into, dtype=float)[:2]
        turn = float(np.arctan2(axis[0] * d[1] - axis[1] * d[0], axis @ d))
        off, axis = _turned(off, turn), d / float(np.linalg.norm(d))
    insert = np.asarray(hole, dtype=float) - off + [0.0, 0.0, SKIM]
    pre = insert - RUN_UP * np.array([axis[0], axis[1], 0.0])
    # The held part's bottom hangs below the hand by its height plus the hand's radius.
    carry_z = max(tallest + CLEARANCE + part_extents[2] + hand_radius, g[2] + APPROACH)
    return InsertionWaypoints(
        above=g + [0.0, 0.0, APPROACH],
        grasp=g,
        lift=np.array([g[0], g[1], carry_z]),
        over=np.array([pre[0], pre[1], carry_z]),
        pre=pre,
        insert=insert,
        offset=off,
        turn=turn,
    )


def min_jerk(start: np.ndarray, goal: np.ndarray, samples: int = 50) -> np.ndarray:
    """A straight minimum-jerk path from start to goal (m, (samples, 3)): a moving attractor."""
    s = np.linspace(0.0, 1.0, samples)
    s = 10 * s**3 - 15 * s**4 + 6 * s**5
    return np.asarray(start, dtype=float) + s[:, None] * (np.asarray(goal, dtype=float) - start)
