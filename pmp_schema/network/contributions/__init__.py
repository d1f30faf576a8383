"""Contributions: the goals, force fields and constraints that superpose in a relaxation."""

from pmp_schema.network.contributions.base import BoundContribution, Contribution, FieldContext, Task, TorqueField
from pmp_schema.network.contributions.collision import SelfCollision
from pmp_schema.network.contributions.goals import PointAttractor, VirtualTrajectory, as_point
from pmp_schema.network.contributions.intrinsic import JointRange, JointVelocity, Posture
from pmp_schema.network.contributions.obstacle import Obstacle
from pmp_schema.network.contributions.orientation import Orientation

__all__ = [
    "Contribution", "FieldContext", "JointRange", "JointVelocity", "Obstacle", "Orientation", "PointAttractor",
    "Posture", "SelfCollision", "BoundContribution", "Task", "TorqueField", "VirtualTrajectory", "as_point",
]
