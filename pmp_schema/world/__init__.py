"""The physics where overt actions happen: a MuJoCo tabletop built in code from object descriptions.

Imports mujoco, numpy, the :class:`~pmp_schema.concepts.percept.Percept` dataclass, and the body and
rollout types for a world with the robot's own body (``Tabletop(objects, robot=body)``).

    world = Tabletop([catalog("cube", color=(1, 0, 0), position=(-0.28, 0.0))], seed=0)
    world.perceive()["cube"].position            # root frame (m); in front of the iCub is -x
    start = world.object_position("cube") + [0.075, 0, 0]   # 3 cm behind the cube, pushing towards -x
    world.move_effector("r_hand", [start + [0, 0, 0.08], start], duration=1.0)
    r = world.move_effector("r_hand", [start, start - [0.08, 0, 0]], duration=1.0, hold=0.5)
    r.displacement("cube")                       # about 5 cm along -x

With the robot's own body instead of the floating hands (its root frame is the world's):

    body = pmp.robots.icub(); schema = pmp.BodySchema(body)
    world = Tabletop([catalog("cube", position=(-0.28, 0.0))], robot=body)
    r = schema.reach({"r_hand": [-0.25, 0.1, 0.0]}, q0=world.q_command, duration=1.0, settings=OVERT)
    ex = world.execute(r, hold=0.2)   # .q (executed), .hands, .contacts, .tracking_error
    ex.hand_deviation("r_hand")       # executed against imagined hand path (m)

A unit push (3 cm approach, 5 cm attempted movement past the contact, 1 s, then a 0.5 s hold)
moves the ball about 6.4 cm (8.3 cm if done in 0.5 s), the cube 5.0 cm and the 5 kg box 1.1 cm.
The hold matters for heavy objects: a compliant effector keeps pressing until its servo force
balances the friction, which takes about half a second for the box (under 0.1 cm without a hold).
"""

from pmp_schema.world.catalog import KINDS, ObjectSpec, catalog
from pmp_schema.world.effector import EffectorDrive, MoveResult
from pmp_schema.world.execution import Contact, Execution
from pmp_schema.world.robot_model import JointServo
from pmp_schema.world.scene import Table, build_mjcf
from pmp_schema.world.state import WorldSnapshot
from pmp_schema.world.tabletop import Tabletop

__all__ = [
    "KINDS", "Contact", "EffectorDrive", "Execution", "JointServo", "MoveResult", "ObjectSpec", "Table", "Tabletop",
    "WorldSnapshot", "build_mjcf", "catalog",
]
