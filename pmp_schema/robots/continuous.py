"""Continuous joints as revolute joints over a bounded range, so that every joint is one coordinate.

A URDF ``continuous`` joint turns without end; Pinocchio gives it two coordinates (cos, sin) and one
velocity. The body schema moves one bounded coordinate per joint, and its joint-range field keeps
each joint inside limits, so a continuous joint is loaded as a revolute joint over a stated range:
one full turn centred on zero by default. Every orientation of the joint is inside that range; only
a path that crosses the half-turn must go the long way round.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import pinocchio as pin

from pmp_schema.errors import InvalidParameterError, RobotLoadError

#: Default range of a continuous joint (rad): one full turn centred on zero.
FULL_TURN: tuple[float, float] = (-math.pi, math.pi)


def check_range(span: tuple[float, float]) -> tuple[float, float]:
    """Validate a continuous-joint range ``(lower, upper)`` in rad.

    Raises:
        InvalidParameterError: not two finite numbers with lower < upper.

    """
    try:
        lo, hi = (float(v) for v in span)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(f"continuous_range must be (lower, upper) in rad, got {span!r}") from exc
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise InvalidParameterError(f"continuous_range must be finite with lower < upper, got {span!r}")
    return lo, hi


def bounded_urdf(urdf: Path, span: tuple[float, float]) -> tuple[str, tuple[str, ...]]:
    """The URDF text with every continuous joint rewritten as a revolute joint over ``span``.

    A revolute joint without limits (no ``<limit>``, or one without ``lower`` and ``upper``, which
    URDF would read as the empty range [0, 0]) is taken for a continuous one.

    Args:
        urdf: the URDF file.
        span: (lower, upper) of the rewritten joints (rad).

    Returns:
        The rewritten text and the names of the joints that were continuous (or revolute
        without limits), in file order.

    Raises:
        RobotLoadError: the file is not XML with a ``<robot>`` root.

    """
    try:
        root = ET.parse(urdf).getroot()
    except (ET.ParseError, OSError) as exc:
        raise RobotLoadError(f"cannot parse URDF {str(urdf)!r}: {exc}") from exc
    if root.tag != "robot":
        raise RobotLoadError(f"cannot parse URDF {str(urdf)!r}: the root element is <{root.tag}>, not <robot>")
    names = []
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        unbounded = limit is None or (limit.get("lower") is None and limit.get("upper") is None)
        if joint.get("type") != "continuous" and not (joint.get("type") == "revolute" and unbounded):
            continue
        joint.set("type", "revolute")
        if limit is None:
            limit = ET.SubElement(joint, "limit")
        limit.set("lower", repr(span[0]))
        limit.set("upper", repr(span[1]))
        # URDF requires effort and velocity on a revolute limit; keep the file's, else state none.
        limit.set("effort", limit.get("effort", "0"))
        limit.set("velocity", limit.get("velocity", "0"))
        names.append(str(joint.get("name")))
    return ET.tostring(root, encoding="unicode"), tuple(names)


def build_model(urdf: Path, span: tuple[float, float]) -> tuple[pin.Model, tuple[str, ...]]:
    """The Pinocchio model of ``urdf`` with its continuous joints bounded to ``span`` (rad).

    Joint and frame order are those of ``pin.buildModelFromUrdf`` on the original file, so geometry
    built against the original model fits this one.

    Raises:
        RobotLoadError: the file is not a valid URDF.

    """
    text, continuous = bounded_urdf(urdf, span)
    try:
        return pin.buildModelFromXML(text), continuous
    except (RuntimeError, ValueError) as exc:
        raise RobotLoadError(f"cannot parse URDF {str(urdf)!r}: {exc}") from exc
