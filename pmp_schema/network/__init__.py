"""The body schema network: work units, links, branching nodes, contributions, TBG, relaxation engine.

Knows nothing of robots' names, concepts, worlds or pictures: numpy, Pinocchio and numba (compiled
kernels of the engine) only.
"""

from pmp_schema.network.assembly import LinkContribution, Network, assemble
from pmp_schema.network.branching import AssignmentNode, SumNode
from pmp_schema.network.contributions import (
    BoundContribution,
    Contribution,
    FieldContext,
    JointRange,
    JointVelocity,
    Obstacle,
    Orientation,
    PointAttractor,
    Posture,
    Task,
    TorqueField,
    VirtualTrajectory,
)
from pmp_schema.network.engine import relax
from pmp_schema.network.links import Admittance, JacobianLink, Stiffness
from pmp_schema.network.rollout import Rollout
from pmp_schema.network.settings import RelaxationSettings
from pmp_schema.network.shape import MovementShape, movement_shape, shape_of
from pmp_schema.network.tbg import Gate, TimeBaseGenerator
from pmp_schema.network.work_unit import UnitKind, WorkUnit

__all__ = [
    "Admittance", "AssignmentNode", "Contribution", "FieldContext", "Gate", "JacobianLink", "JointRange",
    "JointVelocity", "LinkContribution", "MovementShape", "Network", "Obstacle", "Orientation", "PointAttractor",
    "Posture", "RelaxationSettings", "Rollout", "Stiffness", "SumNode",
    "BoundContribution", "Task", "TimeBaseGenerator",
    "TorqueField", "UnitKind", "VirtualTrajectory", "WorkUnit", "assemble", "movement_shape", "relax", "shape_of",
]
