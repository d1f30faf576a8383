"""The wrist of a robot hand that carries a part to a hole: the pose it keeps from the grasp to the insertion.

A part welded to the hand turns with the wrist, and the screw must arrive pointing into the hole, so the
hand keeps the wrist pose it grasped with, turned about the vertical by what the hole's axis needs
(:attr:`~pmp_schema.reasoning.insertion.InsertionWaypoints.turn`). Held exactly (the orientation
field's own weight, 0.1 m/rad, and 3 degrees), that pose left Fig. 10's carry across the body no
posture within the joint limits (the hand 90.7 mm and 0.79 rad off); weighed 0.03 m/rad and allowed 10
degrees, the arm follows. Imagination carries with the same goal
(:meth:`~pmp_schema.reasoning.imagine.Simulator.carrying`): the bare body schema turned the wrist 24-73
degrees on that carry, which the hand does not.
"""

from __future__ import annotations

import numpy as np

from pmp_schema.network.contributions import Orientation
from pmp_schema.schema import BodySchema

#: Weight of the carried part's turn against the hand's position (m/rad): a radian weighs as 3 cm.
CARRY_LENGTH = 0.03
#: The turn of the carried part (rad) that still counts as the wrist's pose kept.
CARRY_TOLERANCE = float(np.deg2rad(10.0))


def grasp_wrist(schema: BodySchema, q: np.ndarray, effector: str, *, turn: float = 0.0) -> Orientation:
    """The wrist goal that keeps the pose the hand has at ``q`` (where it grasped the part), turned by ``turn``.

    ``turn`` (rad): about the vertical, counter-clockwise seen from above, so that the part's screw
    points into the hole (:attr:`~pmp_schema.reasoning.insertion.InsertionWaypoints.turn`).
    """
    c, s = np.cos(turn), np.sin(turn)
    vertical = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return Orientation(effector=effector, rotation=vertical @ schema.body.frame_placement(q, effector).rotation,
                       length=CARRY_LENGTH, tolerance=CARRY_TOLERANCE)
