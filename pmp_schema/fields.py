"""Every force field of the body schema, in one namespace (``pmp.fields``).

Goals: :class:`PointAttractor`, :class:`VirtualTrajectory`, :class:`Orientation`. Intrinsic fields:
:class:`Posture`, :class:`JointRange`, :class:`JointVelocity`. Extrinsic constraints:
:class:`Obstacle` (sphere, capsule, box).
They superpose: pass any mix in ``fields=`` of :meth:`BodySchema.reach` and :meth:`BodySchema.follow`.
"""

from pmp_schema.network.fields import (
    JointRange,
    JointVelocity,
    PointAttractor,
    Posture,
    TorqueField,
    VirtualTrajectory,
)
from pmp_schema.network.obstacles import Obstacle
from pmp_schema.network.orientation import Orientation

__all__ = [
    "JointRange", "JointVelocity", "Obstacle", "Orientation", "PointAttractor", "Posture", "TorqueField",
    "VirtualTrajectory",
]
