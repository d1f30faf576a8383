"""MJCF generation: the tabletop scene as a MuJoCo XML string, built from object and effector descriptions."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING
from xml.sax.saxutils import quoteattr

import numpy as np

from pmp_schema.errors import InvalidParameterError
from pmp_schema.network.contributions import Obstacle
from pmp_schema.world.catalog import FIXING_HEIGHT, SCREW_LENGTH, SCREW_RADIUS, ObjectSpec
from pmp_schema.world.effector import EffectorDrive

if TYPE_CHECKING:
    from pmp_schema.world.robot_model import RobotMjcf


@dataclass(frozen=True)
class Table:
    """The table, in the robot's root frame.

    Attributes:
        height: z of the table's top surface (m).
        x_range: (x_min, x_max) of the top (m); in front of the iCub is negative x.
        y_range: (y_min, y_max) of the top (m); the iCub's right is positive y.
        thickness: thickness of the top (m).

    """

    height: float = -0.13
    x_range: tuple[float, float] = (-0.50, -0.10)
    y_range: tuple[float, float] = (-0.40, 0.40)
    thickness: float = 0.03

    def __post_init__(self) -> None:
        if not (isinstance(self.height, int | float) and math.isfinite(self.height)):
            raise InvalidParameterError(f"table height must be finite (m), got {self.height!r}")
        for label, rng in (("table x range", self.x_range), ("table y range", self.y_range)):
            try:
                r = np.asarray(rng, dtype=float)
            except (TypeError, ValueError):
                r = np.full(3, np.nan)
            if r.shape != (2,) or not np.all(np.isfinite(r)) or r[1] <= r[0]:
                raise InvalidParameterError(f"{label} must be (min, max) with min < max (m), got {rng!r}")
        if not (math.isfinite(self.thickness) and self.thickness > 0):
            raise InvalidParameterError(f"table thickness must be positive (m), got {self.thickness!r}")
        object.__setattr__(self, "height", float(self.height))
        object.__setattr__(self, "x_range", tuple(float(v) for v in self.x_range))
        object.__setattr__(self, "y_range", tuple(float(v) for v in self.y_range))

    def contains(self, xy: Sequence[float], *, margin: float = 0.0) -> bool:
        """Whether the point (x, y) (m) lies on the top, at least ``margin`` (m) inside its edges."""
        x, y = float(xy[0]), float(xy[1])
        return (self.x_range[0] + margin <= x <= self.x_range[1] - margin
                and self.y_range[0] + margin <= y <= self.y_range[1] - margin)

    def obstacle(self, *, depth: float = 0.05, margin: float = 0.005) -> Obstacle:
        """The top as an obstacle that every link of a body keeps out of (``Obstacle.box(..., links="all")``).

        Args:
            depth: how deep under the top the box goes (m); deeper than any step of a relaxation.
            margin: clearance every link keeps from the top (m).

        """
        (x0, x1), (y0, y1) = self.x_range, self.y_range
        centre = (0.5 * (x0 + x1), 0.5 * (y0 + y1), self.height - 0.5 * depth)
        half = (0.5 * (x1 - x0), 0.5 * (y1 - y0), 0.5 * depth)
        return Obstacle.box(centre, half, links="all", margin=margin, effectors=())


def object_obstacle(centre: Sequence[float], extents: Sequence[float], *, yaw: float = 0.0,
                    margin: float = 0.005) -> Obstacle:
    """An object as a box every link of a body keeps out of: its footprint's axis-aligned bounds at ``yaw``.

    Args:
        centre: the object's centre (m).
        extents: its full extents along its own axes (m).
        yaw: its heading about the vertical (rad).
        margin: clearance every link keeps from it (m).

    """
    ex, ey, ez = (0.5 * float(e) for e in extents)
    c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
    return Obstacle.box(centre, (c * ex + s * ey, s * ex + c * ey, ez), links="all", margin=margin, effectors=())


#: Name prefixes that keep the objects', effectors' and grasps' MuJoCo names apart.
OBJECT_PREFIX = "object/"
EFFECTOR_PREFIX = "effector/"
AXES = ("x", "y", "z")
#: Collision bits of the table and the objects: they collide with each other, the floating effectors
#: (contype 1) and a robot's links (contype 2, which do not collide with one another).
SCENE_BITS = 'contype="1" conaffinity="3"'


def weld_name(effector: str, obj: str) -> str:
    """MuJoCo name of the (inactive until grasped) weld between an effector and an object."""
    return f"grasp/{effector}/{obj}"


def attr(values: Sequence[float] | float) -> str:
    """A quoted MJCF attribute of numbers, at nine significant digits."""
    if isinstance(values, int | float):
        values = [values]
    return quoteattr(" ".join(f"{float(v):.9g}" for v in values))


def _rgba(color: Sequence[float]) -> str:
    return attr([*color, 1.0])


def _object_xml(spec: ObjectSpec, table: Table) -> str:
    ex, ey, ez = spec.extents
    z = table.height + spec.half_height
    common = (f'friction={attr(spec.friction)} condim="{spec.condim}" priority="1" {SCENE_BITS} '
              f'rgba={_rgba(spec.color)}')
    name = quoteattr(spec.name)
    geoms: list[str] = []
    if spec.kind == "ball":
        geoms.append(f'<geom name={name} type="sphere" size={attr(ex / 2)} mass={attr(spec.mass)} {common}/>')
    elif spec.kind == "cylinder":
        geoms.append(f'<geom name={name} type="cylinder" size={attr([ex / 2, ez / 2])} '
                     f'mass={attr(spec.mass)} {common}/>')
    else:
        plate_mass = spec.mass * (0.9 if spec.kind == "face" else 1.0)
        geoms.append(f'<geom name={name} type="box" size={attr([ex / 2, ey / 2, ez / 2])} '
                     f'mass={attr(plate_mass)} {common}/>')
    if spec.kind == "face":
        # The screw sticks out of the plate's +y side at the plate's mid-height.
        centre = [0.0, ey / 2 + SCREW_LENGTH / 2, FIXING_HEIGHT - ez / 2]
        geoms.append(f'<geom name={quoteattr(spec.name + "/screw")} type="cylinder" '
                     f'size={attr([SCREW_RADIUS, SCREW_LENGTH / 2])} pos={attr(centre)} '
                     f'zaxis="0 1 0" mass={attr(spec.mass * 0.1)} {common}/>')
        tip = [0.0, ey / 2 + SCREW_LENGTH, FIXING_HEIGHT - ez / 2]
        geoms.append(f'<site name={quoteattr(spec.name + "/screw")} pos={attr(tip)} size="0.003"/>')
    elif spec.kind == "body":
        # The hole is a named site on the -y side (no bore geometry): assembled = screw tip at the hole.
        mouth = [0.0, -ey / 2, FIXING_HEIGHT - ez / 2]
        geoms.append(f'<site name={quoteattr(spec.name + "/hole")} pos={attr(mouth)} size="0.004" '
                     f'rgba="0.1 0.1 0.1 1"/>')
    body = quoteattr(OBJECT_PREFIX + spec.name)
    inner = "\n      ".join(geoms)
    return (f'    <body name={body} pos={attr([*spec.position, z])} euler={attr([0, 0, spec.yaw])}>\n'
            f'      <freejoint name={body}/>\n      {inner}\n    </body>')


def _effector_xml(name: str, radius: float, drive: EffectorDrive) -> str:
    # The body sits at the origin so that the slide joints' positions are the sphere's root-frame position.
    joints = "\n      ".join(
        f'<joint name={quoteattr(f"{EFFECTOR_PREFIX}{name}/{a}")} type="slide" axis={attr(np.eye(3)[i])} '
        f'actuatorfrcrange={attr([-drive.force_limit, drive.force_limit])}/>'
        for i, a in enumerate(AXES)
    )
    return (f'    <body name={quoteattr(EFFECTOR_PREFIX + name)} gravcomp="1">\n'
            f'      {joints}\n'
            f'      <geom name={quoteattr(EFFECTOR_PREFIX + name)} type="sphere" size={attr(radius)} '
            f'mass={attr(drive.mass)} friction="0.3 0.005 0.0001" rgba="0.9 0.75 0.6 1"/>\n'
            f'    </body>')


def build_mjcf(
    objects: Sequence[ObjectSpec],
    effectors: Mapping[str, float],
    *,
    table: Table,
    drive: EffectorDrive,
    timestep: float = 0.002,
    robot: RobotMjcf | None = None,
) -> str:
    """Write the scene's MJCF: table, free objects, force-limited effectors, one inactive weld per pair.

    Args:
        objects: the objects; names must be unique.
        effectors: effector name -> radius of its contact sphere (m).
        table: the table.
        drive: the effectors' servo parameters.
        timestep: physics time step (s).
        robot: a robot's bodies, meshes and servos (from :func:`~pmp_schema.world.robot_model.robot_mjcf`);
            its hands get a weld to every object, like the effectors.

    Returns:
        The MJCF document as a string.

    """
    table_centre = [sum(table.x_range) / 2, sum(table.y_range) / 2, table.height - table.thickness / 2]
    table_half = [(table.x_range[1] - table.x_range[0]) / 2, (table.y_range[1] - table.y_range[0]) / 2,
                  table.thickness / 2]
    bodies = "\n".join(_object_xml(s, table) for s in objects)
    hands = "\n".join(_effector_xml(n, r, drive) for n, r in effectors.items())
    # Per axis, a position servo plus a velocity servo fed the target's velocity; the joint's
    # actuatorfrcrange clamps their sum, so the force limit holds for the whole servo effort.
    actuators = "\n".join(
        f'    <position name={quoteattr(f"{EFFECTOR_PREFIX}{n}/{a}")} '
        f'joint={quoteattr(f"{EFFECTOR_PREFIX}{n}/{a}")} kp={attr(drive.stiffness)}/>\n'
        f'    <velocity name={quoteattr(f"{EFFECTOR_PREFIX}{n}/{a}/velocity")} '
        f'joint={quoteattr(f"{EFFECTOR_PREFIX}{n}/{a}")} kv={attr(drive.damping)}/>'
        for n in effectors for a in AXES
    )
    holders = {n: EFFECTOR_PREFIX + n for n in effectors} | (robot.hand_bodies if robot is not None else {})
    welds = "\n".join(
        f'    <weld name={quoteattr(weld_name(n, s.name))} body1={quoteattr(b)} '
        f'body2={quoteattr(OBJECT_PREFIX + s.name)} active="false"/>'
        for n, b in holders.items() for s in objects
    )
    sensors = ""
    if robot is not None:
        actuators = "\n".join(a for a in (actuators, robot.actuators) if a)
        hands = "\n".join(h for h in (hands, robot.bodies) if h)
        # One contact sensor per robot geom and thing it may touch: MuJoCo finds the contacts and their
        # net force in its own step, so that an execution reads them as one array per step.
        targets = [("geom2", "table"), *(("body2", OBJECT_PREFIX + s.name) for s in objects)]
        sensors = "\n".join(
            f'    <contact geom1={quoteattr(g)} {kind}={quoteattr(target)} data="found force" reduce="netforce" '
            f'num="1"/>' for g in robot.links for kind, target in targets)
    assets = f"  <asset>\n{robot.assets}\n  </asset>\n" if robot is not None and robot.assets else ""
    return f"""<mujoco model="pmp_tabletop">
  <compiler angle="radian" autolimits="true" balanceinertia="true" boundmass="1e-4" boundinertia="1e-8"/>
  <option timestep={attr(timestep)} integrator="implicitfast" cone="elliptic"/>
  <visual><global offwidth="640" offheight="480"/></visual>
{assets}  <worldbody>
    <light pos="0 0 1.5" dir="0 0 -1" directional="true"/>
    <geom name="table" type="box" pos={attr(table_centre)} size={attr(table_half)}
          friction="0.1 0.001 0.00001" {SCENE_BITS} rgba="0.55 0.45 0.35 1"/>
{bodies}
{hands}
  </worldbody>
  <actuator>
{actuators}
  </actuator>
  <equality>
{welds}
  </equality>
  <sensor>
{sensors}
  </sensor>
</mujoco>
"""
