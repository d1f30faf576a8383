"""Where things go on the table: checks on the objects' layout, and the effectors' parking spots."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from pmp_schema.errors import InvalidParameterError, InvalidTypeError
from pmp_schema.robots.body import Body
from pmp_schema.robots.tools import Tool
from pmp_schema.world.catalog import SCREW_LENGTH, ObjectSpec
from pmp_schema.world.effector import WORKSPACE, EffectorDrive
from pmp_schema.world.robot_model import JointServo
from pmp_schema.world.scene import Table

#: Clearance (m) of a parked effector above the tallest object.
PARK_CLEARANCE = 0.10


def footprint(spec: ObjectSpec) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned (x, y) box around an object's footprint at its yaw (m): (lower corner, upper corner)."""
    ex, ey = spec.extents[0], spec.extents[1] + (SCREW_LENGTH if spec.kind == "face" else 0.0)
    c, s = abs(math.cos(spec.yaw)), abs(math.sin(spec.yaw))
    half = np.array([ex * c + ey * s, ex * s + ey * c]) / 2
    centre = np.asarray(spec.position)
    return centre - half, centre + half


def check_arguments(objects: object, seed: object, effectors: object, drive: object) -> None:
    """The types of :class:`Tabletop`'s arguments, before anything is built from them.

    Raises:
        InvalidTypeError: objects not a list of ObjectSpec, a seed that is not a non-negative integer,
            effectors not a mapping name -> radius, or a drive that is not an EffectorDrive.

    """
    if isinstance(objects, str | bytes | ObjectSpec | Mapping) or not isinstance(objects, Sequence):
        raise InvalidTypeError(f"objects must be a list of ObjectSpec (see world.catalog), got {objects!r}")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InvalidTypeError(f"seed must be a non-negative integer, got {seed!r}")
    if effectors is not None and not isinstance(effectors, Mapping):
        raise InvalidTypeError(f"effectors must be a mapping name -> contact radius (m), got {effectors!r}")
    if drive is not None and not isinstance(drive, EffectorDrive):
        raise InvalidTypeError(f"drive must be an EffectorDrive, got {drive!r}")


def check_robot(robot: object, servo: object, effectors: Mapping[str, float] | None,
                tools: object = ()) -> Body | None:
    """The robot and its servo, checked before anything is built from them; returns the robot.

    Raises:
        InvalidTypeError: a robot that is not a Body, or a servo that is not a JointServo.
        InvalidParameterError: a floating effector named like one of the robot's effectors, or tools
            that are not a list of Tool, or tools without a robot to hold them.

    """
    if robot is not None and not isinstance(robot, Body):
        raise InvalidTypeError(f"robot must be a pmp.robots.Body (e.g. pmp.robots.icub()), got {robot!r}")
    if servo is not None and not isinstance(servo, JointServo):
        raise InvalidTypeError(f"servo must be a JointServo, got {servo!r}")
    if isinstance(tools, str | Tool) or not isinstance(tools, Sequence) or not all(isinstance(t, Tool) for t in tools):
        raise InvalidParameterError(f"tools must be a list of pmp.robots.Tool, got {tools!r}")
    if tools and robot is None:
        raise InvalidParameterError("tools are held by the robot's hands: build the world with robot=body")
    clash = [e for e in (effectors or {}) if robot is not None and e in robot.effectors]
    if clash:
        raise InvalidParameterError(f"floating effectors {clash} have the names of the robot's own effectors")
    return robot


def check_layout(objects: Sequence[ObjectSpec], effectors: Mapping[str, float], table: Table) -> None:
    """Raise a clear error for anything the world cannot be built from.

    Objects need unique names, footprints wholly on the table (an overhanging object tips over the
    edge) that do not overlap (judged on axis-aligned boxes around them, so rotated objects need some
    room); effectors need names and a positive contact-sphere radius.

    Raises:
        InvalidParameterError: naming the offending object or effector.

    """
    seen: set[str] = set()
    for spec in objects:
        if not isinstance(spec, ObjectSpec):
            raise InvalidParameterError(f"objects must be ObjectSpec (see world.catalog), got {spec!r}")
        if spec.name in seen:
            raise InvalidParameterError(f"two objects are named {spec.name!r}; pass name=... to catalog()")
        seen.add(spec.name)
        if not table.contains(spec.position):
            raise InvalidParameterError(
                f"object {spec.name!r} at {spec.position} is off the table "
                f"(x in {table.x_range}, y in {table.y_range})"
            )
    boxes = [footprint(s) for s in objects]
    for spec, (low, high) in zip(objects, boxes, strict=True):
        if not (table.contains(low, margin=-1e-9) and table.contains(high, margin=-1e-9)):  # rounding
            raise InvalidParameterError(
                f"object {spec.name!r} at {spec.position} overhangs the table's edge: its footprint spans "
                f"x {low[0]:.3f}..{high[0]:.3f}, y {low[1]:.3f}..{high[1]:.3f} (table x in {table.x_range}, "
                f"y in {table.y_range})")
    for i, a in enumerate(objects):
        for j in range(i + 1, len(objects)):
            if np.all(boxes[i][0] < boxes[j][1]) and np.all(boxes[j][0] < boxes[i][1]):
                raise InvalidParameterError(f"objects {a.name!r} and {objects[j].name!r} overlap")
    for name, radius in effectors.items():
        if not isinstance(name, str) or not name.strip() or "/" in name:
            raise InvalidParameterError(f"effector name must be a non-empty name without '/', got {name!r}")
        if isinstance(radius, bool) or not (isinstance(radius, int | float) and math.isfinite(radius) and radius > 0):
            raise InvalidParameterError(f"effector {name!r} needs a contact radius > 0 (m), got {radius!r}")


def default_parks(
    effectors: Mapping[str, float],
    table: Table,
    objects: Sequence[ObjectSpec],
    parks: Mapping[str, Sequence[float]] | None,
) -> dict[str, np.ndarray]:
    """Parking positions (m): given ones, else spread along y above the table's edge nearest the robot.

    The first effector parks at the larger y (the iCub's right, for ``r_hand`` listed first), the
    height clears the tallest object by :data:`PARK_CLEARANCE`.

    Raises:
        InvalidParameterError: a given parking position that is not a finite 3-vector, or for an
            effector the world does not have.

    """
    parks = dict(parks or {})
    unknown = sorted(set(parks) - set(effectors))
    if unknown:
        raise InvalidParameterError(f"parking positions given for unknown effector(s) {unknown}")
    tallest = max((s.extents[2] for s in objects), default=0.0)
    z = table.height + max(0.25, tallest + PARK_CLEARANCE) + max(effectors.values(), default=0.0)
    n = len(effectors)
    y0, y1 = table.y_range
    out = {}
    for k, name in enumerate(effectors):
        if name in parks:
            p = np.asarray(parks[name], dtype=float)
            if p.shape != (3,) or not np.all(np.isfinite(p)) or np.any(np.abs(p) > WORKSPACE):
                raise InvalidParameterError(
                    f"parking position of {name!r} must be a finite 3-vector within {WORKSPACE:g} m, "
                    f"got {parks[name]!r}"
                )
            out[name] = p
        else:
            y = y1 - (k + 0.5) * (y1 - y0) / n
            out[name] = np.array([table.x_range[1], y, z])
    return out
