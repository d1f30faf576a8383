"""The wrist of a robot hand that carries a part to a hole: the pose it keeps from the grasp to the insertion.

A part welded to the hand turns with the wrist, and the screw must arrive pointing at the hole, so the
hand keeps the wrist pose it grasped with. Held exactly (the orientation field's own weight, 0.1 m/rad,
and 3 degrees), that pose leaves a carry across the body no posture within the joint limits (measured
in Fig. 10, the face grasped far out on the right: torso yaw and the right shoulder and wrist at their
limits, the hand 90.7 mm from the spot over the hole and 0.79 rad off the pose; in the mirror the left
hand 4.6 mm and 62 mrad off, short of the spot beside the hole). Weighed less and allowed a few degrees
more, the arm follows further (Fig. 10: the carry over the body is done, the one down beside it is still
refused, 84.4 mm short) and the part can still go in (the mirror: screw 9.8 mm from the hole in one run,
28.6 mm in another, its carry executed 33-44 mm off the imagined path).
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
