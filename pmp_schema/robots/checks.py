"""Checks of a body's arguments: configurations, effectors that joints drive, loader and tool arguments.

Each check raises a :class:`~pmp_schema.errors.PmpError` naming the argument and the bad value
before the value reaches Pinocchio, whose native code checks neither names nor sizes (the generic
checks are :mod:`pmp_schema.checks`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pinocchio as pin

from pmp_schema.checks import names, real
from pmp_schema.errors import (
    InvalidConfigurationError,
    InvalidTypeError,
    UndrivenEffectorError,
    UnknownJointError,
)
from pmp_schema.robots.tools import Tool


def configuration(body: object, q: object, what: str = "q") -> np.ndarray:
    """A joint configuration of ``body``: a finite float vector of size nq inside the joint limits.

    Raises:
        InvalidConfigurationError: not numbers, the wrong size, not finite or outside the limits.

    """
    try:
        arr = np.asarray(q, dtype=float)
    except (TypeError, ValueError):
        raise InvalidConfigurationError(f"{what} must be {body.nq} joint values, got {q!r}") from None
    if arr.shape != (body.nq,):
        raise InvalidConfigurationError(f"{what} must have shape ({body.nq},), got {arr.shape}: {q!r}")
    try:
        return body.check_configuration(arr)
    except InvalidConfigurationError as exc:  # the body's message says "q"
        raise InvalidConfigurationError(f"{what}: {exc}") from None


def driven(body: object, effectors: Sequence[str]) -> None:
    """Every effector is moved by some joint of ``body``.

    A frame whose parent is the universe (its chain locked, like the feet of the iCub's upper body),
    or one on the axis of the only joint that carries it, has a zero Jacobian: a goal on it would pull
    without moving anything and its force would grow without bound (to 1e5 N and more).

    Raises:
        InvalidConfigurationError: the body has no moving joint at all.
        UndrivenEffectorError: naming the effector no joint moves.

    """
    if body.nq == 0:
        raise InvalidConfigurationError(f"body {body.name!r} has no moving joint (all are locked)")
    model, data = body.model, body.model.createData()
    rng = np.random.default_rng(0)
    samples = [body.neutral(), *(body.random_configuration(rng) for _ in range(3))]
    moving = [f.name for f in model.frames if f.parentJoint > 0 and f.type == pin.FrameType.BODY][-3:]
    hint = f"; links the joints move include {', '.join(moving)}"
    for e in effectors:
        fid = body.frame_id(e)
        if model.frames[fid].parentJoint == 0:
            raise UndrivenEffectorError(
                f"effector {e!r} of body {body.name!r} is moved by no joint (its chain is locked or fixed){hint}")
        if all(np.abs(pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]).max() < 1e-9
               for q in samples):
            raise UndrivenEffectorError(
                f"effector {e!r} of body {body.name!r} does not move when its joints do (a zero Jacobian: it lies "
                f"on the axis of the joint that carries it){hint}")


def tool_arguments(effector: object, item: object, grip: object) -> None:
    """The arguments of :meth:`BodySchema.attach_tool`: an effector name, a Tool, a placement or None."""
    if not isinstance(effector, str):
        raise InvalidTypeError(f"effector must be a frame name, got {effector!r}")
    if not isinstance(item, Tool):
        raise InvalidTypeError(f"item must be a Tool (pmp.robots.tool(name)), got {item!r}")
    if grip is not None and not isinstance(grip, pin.SE3):
        raise InvalidTypeError(f"grip must be a pinocchio.SE3 placement or None, got {grip!r}")


def loader_arguments(model: object, *, locked: object, home: object, effectors: object, groups: object) -> None:
    """The arguments of :func:`~pmp_schema.robots.from_urdf`, against the full model.

    Args:
        model: the Pinocchio model of the whole URDF (nothing locked).
        locked: joint -> value (rad or m), or joint names.
        home: joint -> value, or None.
        effectors: frame names.
        groups: group name -> joint names, or None.

    Raises:
        InvalidTypeError: a bare string where names go, or values that are not numbers.
        UnknownJointError: a name the URDF lacks.
        InvalidConfigurationError: a locked value that is not finite or outside the joint's limits.

    """
    names(effectors, "effectors", allow_empty=True)
    joints = list(model.names)[1:]
    if groups is not None:
        if not isinstance(groups, Mapping):
            raise InvalidTypeError(f"groups must be a mapping group -> joint names, got {groups!r}")
        for g, members in groups.items():
            for joint in names(members, f"joints of group {g!r}"):
                if joint not in joints:
                    raise UnknownJointError(joint, joints)
    if isinstance(locked, Mapping):
        values = dict(locked)
        names(list(values), "locked", allow_empty=True)
    else:
        values = dict.fromkeys(names(locked, "locked", allow_empty=True))
    if home is not None and not isinstance(home, Mapping):
        raise InvalidTypeError(f"home must be a mapping joint -> value, got {home!r}")
    for what, mapping in (("locked", values), ("home", dict(home or {}))):
        for joint, value in mapping.items():
            if not isinstance(joint, str) or joint not in joints:
                raise UnknownJointError(joint, joints)
            if value is None and what == "locked":
                continue
            v = real(value, f"{what} value of {joint!r}", unit="rad or m")
            jm = model.joints[model.getJointId(joint)]
            if what == "locked" and jm.nq == 1:
                lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
                if not lo - 1e-9 <= v <= hi + 1e-9:
                    raise InvalidConfigurationError(
                        f"locked value of {joint!r} = {v:.6g} is outside its limits [{lo:.6g}, {hi:.6g}]")
