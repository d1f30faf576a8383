"""Where the carrying hand must go to insert a face's screw into a body's hole: waypoints from geometry."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
        offset: screw tip minus hand centre while the part is held (m).

    """

    above: np.ndarray
    grasp: np.ndarray
    lift: np.ndarray
    over: np.ndarray
    pre: np.ndarray
    insert: np.ndarray
    offset: np.ndarray

    @property
    def pick(self) -> tuple[np.ndarray, np.ndarray]:
        """The picking targets, in order."""
        return self.above, self.grasp

    @property
    def carry(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The carrying and inserting targets, in order."""
        return self.lift, self.over, self.pre, self.insert


def grasp_point(centre: np.ndarray, extents: tuple[float, float, float], *,
                hand_radius: float = HAND_RADIUS) -> np.ndarray:
    """Hand centre that touches a resting part's top at its centre (m, (3,))."""
    return np.asarray(centre, dtype=float) + [0.0, 0.0, extents[2] / 2 + hand_radius]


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
) -> InsertionWaypoints:
    """The hand's waypoints for grasping a part and inserting its screw into a hole.

    The part is put down beside the hole, its screw pointing at it, and slid along the screw's axis
    (the horizontal direction from the part's centre to the screw's tip; the catalog's face has it
    along +y, or along -y when turned by 180 degrees).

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

    """
    g = grasp_point(part_centre, part_extents, hand_radius=hand_radius) if grasp is None else np.asarray(grasp)
    off = np.asarray(screw, dtype=float) - g if offset is None else np.asarray(offset, dtype=float)
    insert = np.asarray(hole, dtype=float) - off + [0.0, 0.0, SKIM]
    axis = np.asarray(screw, dtype=float)[:2] - np.asarray(part_centre, dtype=float)[:2]
    axis = axis / max(float(np.linalg.norm(axis)), 1e-9)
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
    )


def min_jerk(start: np.ndarray, goal: np.ndarray, samples: int = 50) -> np.ndarray:
    """A straight minimum-jerk path from start to goal (m, (samples, 3)): a moving attractor."""
    s = np.linspace(0.0, 1.0, samples)
    s = 10 * s**3 - 15 * s**4 + 6 * s**5
    return np.asarray(start, dtype=float) + s[:, None] * (np.asarray(goal, dtype=float) - start)
