"""Every force field of the body schema, in one namespace (``pmp.fields``).

Goals: :class:`PointAttractor`, :class:`VirtualTrajectory`, :class:`Orientation`. Intrinsic fields:
:class:`Posture`, :class:`JointRange`, :class:`JointVelocity`. Extrinsic constraints:
:class:`Obstacle` (sphere, capsule, box; on effectors, frames or every link's geometry) and
:class:`SelfCollision` (the body's links kept out of each other).
They superpose: pass any mix in ``fields=`` of :meth:`BodySchema.reach` and :meth:`BodySchema.follow`.
A field of your own subclasses :class:`Contribution` (or :class:`TorqueField` for a joint torque) and
says in ``bind`` what it supplies (:class:`BoundContribution`): see ``examples/custom_field.py``.
"""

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
    SelfCollision,
    Task,
    TorqueField,
    VirtualTrajectory,
)

__all__ = [
    "Contribution", "FieldContext", "JointRange", "JointVelocity", "Obstacle", "Orientation", "PointAttractor",
    "Posture", "SelfCollision", "BoundContribution", "Task", "TorqueField", "VirtualTrajectory",
]
