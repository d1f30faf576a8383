"""The body schema network: work units, links, branching nodes, force fields, TBG, relaxation.

Knows nothing of robots' names, concepts, worlds or pictures: numpy, Pinocchio, scipy's LAPACK and numba
(compiled kernels of the lean relaxation) only.
"""

from pmp_schema.network.assembly import LinkContribution, Network, assemble
from pmp_schema.network.branching import AssignmentNode, SumNode
from pmp_schema.network.fields import JointRange, PointAttractor, Posture, TorqueField, VirtualTrajectory
from pmp_schema.network.links import Admittance, JacobianLink, Stiffness
from pmp_schema.network.obstacles import Obstacle
from pmp_schema.network.orientation import Orientation
from pmp_schema.network.relaxation import relax
from pmp_schema.network.rollout import Rollout
from pmp_schema.network.settings import RelaxationSettings
from pmp_schema.network.tbg import TimeBaseGenerator
from pmp_schema.network.work_unit import UnitKind, WorkUnit

__all__ = [
    "Admittance", "AssignmentNode", "JacobianLink", "JointRange", "LinkContribution", "Network", "Obstacle",
    "Orientation", "PointAttractor",
    "Posture", "RelaxationSettings", "Rollout", "Stiffness", "SumNode", "TimeBaseGenerator", "TorqueField",
    "UnitKind", "VirtualTrajectory", "WorkUnit", "assemble", "relax",
]
