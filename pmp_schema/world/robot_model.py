"""A body's MJCF: its links, inertias, limits and collision geometry from its Pinocchio model, with joint servos.

The MuJoCo body tree is the Pinocchio model's joint tree one to one: body ``robot/<joint>`` sits at the
joint's placement in its parent's frame and carries the joint, the link's mass and inertia (locked joints
are already baked into the model, so their links' inertias are merged into the moving parent and their
geometry rides on it at the locked value) and the collision geometry of :attr:`Body.collision_model`:
meshes become MuJoCo meshes from the same vertices (MuJoCo collides with their convex hulls), boxes,
spheres, cylinders and capsules stay primitives. The robot's root frame is the world's frame.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from xml.sax.saxutils import quoteattr

import coal
import numpy as np
import pinocchio as pin

from pmp_schema import checks
from pmp_schema.errors import RobotLoadError
from pmp_schema.robots.body import Body
from pmp_schema.robots.tools import Tool, attach
from pmp_schema.world.scene import Table, attr

#: Name prefixes of the robot's MuJoCo bodies, joints, geoms, sites and actuators.
ROBOT_PREFIX = "robot/"
#: Collision bits: robot geoms collide with the table and the objects, never with each other (the body
#: schema's own fields keep the body clear of itself); table and objects collide with everything.
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 2, 1
SCENE_CONTYPE, SCENE_CONAFFINITY = 1, 3
#: Bits of a tool in a hand that does not wield it: they match nothing, but are not zero, which would
#: make MuJoCo's compiler leave the geom out of collision detection for good.
UNWIELDED_BITS = (8, 0)


@dataclass(frozen=True)
class JointServo:
    """The position servo of every moving joint, with gravity compensation.

    Each joint ``i`` is driven by ``tau_i = kp_i (q*_i - q_i) + kv_i (dq*_i - dq_i)``, clamped to the
    joint's force limit, where ``q*`` and ``dq*`` are the tracked rollout's angle and velocity. The
    gains put every joint at the same bandwidth whatever its load: ``kp_i = m_i (2 pi f)^2`` and
    ``kv_i = 2 zeta m_i (2 pi f)``, with ``m_i`` the diagonal of the joint-space inertia at the home
    posture plus the armature. Gravity is compensated exactly and outside the force limit (MuJoCo's
    ``gravcomp`` on every link), as a robot's controller does from its model; the servo carries the
    accelerations, held objects and contacts. The URDF's joint damping and friction are not modelled.

    Attributes:
        frequency: servo bandwidth f (Hz); 8 Hz tracks a 1 s reach within about a milliradian.
        damping_ratio: zeta, 1 for a critically damped joint.
        armature: rotor inertia added to every joint (kg m^2, or kg for a prismatic joint).
        force_limit: largest servo torque (N m, or N) of joints whose URDF gives no effort limit;
            the others use their URDF limit.

    """

    frequency: float = 8.0
    damping_ratio: float = 1.0
    armature: float = 0.01
    force_limit: float = 100.0

    def __post_init__(self) -> None:
        for label in ("frequency", "damping_ratio", "armature", "force_limit"):
            checks.real(getattr(self, label), f"joint servo {label}", low=0.0, open_low=True)

    def gains(self, body: Body) -> tuple[np.ndarray, np.ndarray]:
        """(kp, kv) per joint (N m/rad, N m s/rad) from the joint-space inertia at the home posture."""
        mass = np.diag(pin.crba(body.model, body.model.createData(), body.neutral())).copy() + self.armature
        omega = 2 * math.pi * self.frequency
        return mass * omega**2, 2 * self.damping_ratio * omega * mass

    def force_limits(self, body: Body) -> np.ndarray:
        """Largest servo effort per joint (N m or N): the URDF's where it gives one, else :attr:`force_limit`."""
        urdf = np.asarray(body.model.effortLimit, dtype=float)
        return np.where(np.isfinite(urdf) & (urdf > 0), urdf, self.force_limit)


@dataclass(frozen=True)
class RobotMjcf:
    """The robot's share of the scene's MJCF.

    Attributes:
        assets: the ``<asset>`` children (meshes).
        bodies: the ``<worldbody>`` children (static geometry on the root, then the link tree).
        actuators: the ``<actuator>`` children: a position and a velocity servo per joint.
        links: MuJoCo geom name -> the link (URDF frame) it belongs to.
        hand_bodies: effector -> MuJoCo body that carries its frame (what a grasp welds to).
        tools: tool tip effector (``<hand>_<tool>_tip``) -> the MuJoCo geoms of that tool in that hand,
            built without collisions until the hand wields it.
        through_table: links whose geometry, on the fixed root (locked joints only), crosses the table
            top: built colliding with nothing (no table stands through a robot's thigh).

    """

    assets: str
    bodies: str
    actuators: str
    links: dict[str, str]
    hand_bodies: dict[str, str]
    tools: dict[str, list[str]] = field(default_factory=dict)
    through_table: tuple[str, ...] = ()


def _crosses(obj: pin.GeometryObject, table: Table) -> bool:
    """Whether a collision object on the fixed root crosses the table top (its footprint on the top)."""
    g = obj.geometry
    if not isinstance(g, coal.BVHModelBase | coal.ConvexBase):
        return False
    local = np.asarray(g.vertices() if isinstance(g, coal.BVHModelBase) else g.points(), dtype=float)
    p = local @ obj.placement.rotation.T + obj.placement.translation
    (x0, x1), (y0, y1) = table.x_range, table.y_range
    on = (p[:, 0] >= x0) & (p[:, 0] <= x1) & (p[:, 1] >= y0) & (p[:, 1] <= y1)
    return bool(on.any() and p[on, 2].max() > table.height and p[:, 2].min() < table.height)


def body_name(joint: str) -> str:
    """MuJoCo name of the body (and joint, and servos) of a Pinocchio joint."""
    return ROBOT_PREFIX + joint


def site_name(frame: str) -> str:
    """MuJoCo name of the site at an effector frame."""
    return f"{ROBOT_PREFIX}site/{frame}"


def _pose(m: pin.SE3) -> str:
    q = pin.Quaternion(m.rotation).coeffs()  # x, y, z, w
    return f"pos={attr(m.translation)} quat={attr([q[3], q[0], q[1], q[2]])}"


def _axis(model: pin.Model, j: int) -> tuple[str, np.ndarray]:
    """(MuJoCo joint type, axis in the joint frame) from the joint's motion subspace."""
    jm = model.joints[j]
    jd = jm.createData()
    jm.calc(jd, np.zeros(model.nq))
    s = np.asarray(jd.S).ravel()  # linear part, then angular part
    linear, angular = s[:3], s[3:]
    if np.linalg.norm(angular) > 1e-9 and np.linalg.norm(linear) < 1e-9:
        return "hinge", angular / np.linalg.norm(angular)
    if np.linalg.norm(linear) > 1e-9 and np.linalg.norm(angular) < 1e-9:
        return "slide", linear / np.linalg.norm(linear)
    raise RobotLoadError(f"joint {model.names[j]!r} is neither revolute nor prismatic; MuJoCo cannot servo it")


def _geom(obj: pin.GeometryObject, name: str, mesh: str,
          bits: tuple[int, int] = (ROBOT_CONTYPE, ROBOT_CONAFFINITY)) -> tuple[str, str]:
    """(asset, geom) MJCF of one collision object, or raise for a shape MuJoCo has no counterpart for."""
    g = obj.geometry
    attrs = f'contype="{bits[0]}" conaffinity="{bits[1]}" group="3" rgba="0.8 0.6 0.5 0.4"'
    pose = _pose(obj.placement)
    if isinstance(g, coal.BVHModelBase | coal.ConvexBase):
        points = np.asarray(g.vertices() if isinstance(g, coal.BVHModelBase) else g.points(), dtype=float)
        if points.shape[0] < 4:
            raise RobotLoadError(f"collision mesh {obj.name!r} has {points.shape[0]} vertices; a hull needs 4")
        asset = f'<mesh name={quoteattr(mesh)} vertex={attr(points.ravel())}/>'
        return asset, f'<geom name={quoteattr(name)} type="mesh" mesh={quoteattr(mesh)} {pose} {attrs}/>'
    if isinstance(g, coal.Box):
        shape = f'type="box" size={attr(g.halfSide)}'
    elif isinstance(g, coal.Sphere):
        shape = f'type="sphere" size={attr(g.radius)}'
    elif isinstance(g, coal.Cylinder):
        shape = f'type="cylinder" size={attr([g.radius, g.halfLength])}'
    elif isinstance(g, coal.Capsule):
        shape = f'type="capsule" size={attr([g.radius, g.halfLength])}'
    else:
        raise RobotLoadError(f"collision object {obj.name!r} is a {type(g).__name__}, which the world cannot build")
    return "", f'<geom name={quoteattr(name)} {shape} {pose} {attrs}/>'


def _tool_parts(body: Body, tools: Sequence[Tool]) -> list[tuple[str, pin.Frame, list[pin.GeometryObject]]]:
    """(tip, tip frame, the tool's shapes placed on the hand's joint) for every tool in every gripping hand."""
    out = []
    for hand in body.effectors:
        if hand not in body.grips:
            continue
        for item in tools:
            armed, tip = attach(body, hand, item)
            frame = armed.model.frames[armed.frame_id(tip)]
            joint_from_grip = frame.placement * item.tip.inverse()
            shapes = []
            for g in item.visuals:
                placed = pin.GeometryObject(g)
                placed.name = f"{hand}_{item.name}"
                placed.placement = joint_from_grip * g.placement
                shapes.append(placed)
            out.append((tip, frame, shapes))
    return out


def robot_mjcf(body: Body, servo: JointServo, tools: Sequence[Tool] = (), *, table: Table | None = None) -> RobotMjcf:
    """The MJCF of a body, its collision geometry (:attr:`Body.collision_model`) and its joint servos.

    Every hand with a grip (:attr:`Body.grips`) gets each tool's shapes (from its description) and a
    site at its tip, the tool's geoms colliding with nothing until the hand wields it. Geometry that
    no joint moves and that crosses the ``table`` top (example-robot-data's iCub has its left thigh's
    mesh turned up through it, in front of the waist) collides with nothing: see ``through_table``.

    Raises:
        RobotLoadError: the body has no collision geometry, or a joint or shape MuJoCo cannot build.

    """
    model, collision = body.model, body.collision_model
    if collision is None:
        raise RobotLoadError(f"body {body.name!r} has no collision geometry (load it from a URDF)")
    assets: list[str] = []
    geoms: dict[int, list[str]] = {}
    links: dict[str, str] = {}
    through: list[str] = []
    for k, obj in enumerate(collision.geometryObjects):
        link = model.frames[obj.parentFrame].name if obj.parentFrame < len(model.frames) else obj.name
        name = f"{ROBOT_PREFIX}{link}/{k}"
        crosses = table is not None and obj.parentJoint == 0 and _crosses(obj, table)
        through += [link] if crosses else []
        asset, geom = _geom(obj, name, f"{ROBOT_PREFIX}mesh/{k}",
                            bits=UNWIELDED_BITS if crosses else (ROBOT_CONTYPE, ROBOT_CONAFFINITY))
        assets += [asset] if asset else []
        geoms.setdefault(int(obj.parentJoint), []).append(geom)
        links[name] = link
    sites: dict[int, list[str]] = {}
    hands = {}
    frames = [(e, model.frames[body.frame_id(e)]) for e in body.effectors]
    held: dict[str, list[str]] = {}
    for tip, frame, shapes in _tool_parts(body, tools):
        frames.append((tip, frame))
        held[tip] = []
        for obj in shapes:
            k = len(links)
            name = f"{ROBOT_PREFIX}{obj.name}/{k}"
            _, geom = _geom(obj, name, f"{ROBOT_PREFIX}mesh/{k}", bits=UNWIELDED_BITS)
            geoms.setdefault(int(frame.parentJoint), []).append(geom)
            links[name] = obj.name
            held[tip].append(name)
    for name, f in frames:
        sites.setdefault(int(f.parentJoint), []).append(
            f'<site name={quoteattr(site_name(name))} {_pose(f.placement)} size="0.005"/>')
        hands[name] = body_name(model.names[f.parentJoint]) if f.parentJoint > 0 else "world"
    kp, kv = servo.gains(body)
    limits = servo.force_limits(body)
    children: dict[int, list[int]] = {}
    for j in range(1, model.njoints):
        children.setdefault(int(model.parents[j]), []).append(j)

    def tree(j: int, depth: int) -> str:
        pad = "  " * depth
        kind, axis = _axis(model, j)
        i = j - 1  # every moving joint has one coordinate, in tree order
        inertia = model.inertias[j]
        full = inertia.inertia
        lines = [
            f'{pad}<body name={quoteattr(body_name(model.names[j]))} {_pose(model.jointPlacements[j])} '
            f'gravcomp="1">',
            f'{pad}  <joint name={quoteattr(body_name(model.names[j]))} type="{kind}" axis={attr(axis)} '
            f'range={attr([body.lower[i], body.upper[i]])} armature={attr(servo.armature)} '
            f'actuatorfrcrange={attr([-limits[i], limits[i]])}/>',
            f'{pad}  <inertial pos={attr(inertia.lever)} mass={attr(inertia.mass)} '
            f'fullinertia={attr([full[0, 0], full[1, 1], full[2, 2], full[0, 1], full[0, 2], full[1, 2]])}/>',
            *(f"{pad}  {g}" for g in geoms.get(j, [])),
            *(f"{pad}  {s}" for s in sites.get(j, [])),
            *(tree(c, depth + 1) for c in children.get(j, [])),
            f"{pad}</body>",
        ]
        return "\n".join(lines)

    bodies = "\n".join([*(f"    {g}" for g in geoms.get(0, [])), *(f"    {s}" for s in sites.get(0, [])),
                        *(tree(c, 2) for c in children.get(0, []))])
    actuators = "\n".join(
        f'    <position name={quoteattr(body_name(n))} joint={quoteattr(body_name(n))} '
        f'kp={attr(kp[i])}/>\n'
        f'    <velocity name={quoteattr(body_name(n) + "/velocity")} joint={quoteattr(body_name(n))} '
        f'kv={attr(kv[i])}/>'
        for i, n in enumerate(body.joint_names))
    return RobotMjcf(assets="\n".join(f"    {a}" for a in assets), bodies=bodies, actuators=actuators,
                     links=links, hand_bodies=hands, tools=held, through_table=tuple(dict.fromkeys(through)))
