"""The tabletop world: a MuJoCo scene of objects and force-limited effectors, in the robot's root frame."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import mujoco
import numpy as np

from pmp_schema.checks import finite_vector
from pmp_schema.concepts.percept import Percept
from pmp_schema.errors import InvalidParameterError, LimitExceededError, UnknownEffectorError, UnknownObjectError
from pmp_schema.robots.body import Body
from pmp_schema.robots.tools import Tool
from pmp_schema.world import grasp as _grasp
from pmp_schema.world import rebuild as _rebuild
from pmp_schema.world import state as _state
from pmp_schema.world.catalog import ObjectSpec
from pmp_schema.world.effector import (
    EffectorDrive,
    MoveResult,
    check_duration,
    check_steps,
    check_timestep,
)
from pmp_schema.world.embodied import Embodied
from pmp_schema.world.execution import RobotDrive
from pmp_schema.world.floating import FloatingDrive
from pmp_schema.world.layout import check_arguments, check_layout, check_robot, default_parks
from pmp_schema.world.perception import percept_of
from pmp_schema.world.robot_model import JointServo, robot_mjcf
from pmp_schema.world.scene import OBJECT_PREFIX, Table, build_mjcf, weld_name
from pmp_schema.world.state import WorldSnapshot

#: Largest standard deviation of the perceived positions (m): beyond it a percept may lie off the table.
MAX_PERCEPTION_NOISE = 0.1


class Tabletop(Embodied):
    """A table with objects on it, and the robot's body or one floating force-limited effector per hand, in MuJoCo.

    Every position is in the robot's root frame (m): for the iCub, x points backward (in front of the
    robot is negative x), y to its right, z up. Floating effectors start parked above the table. With
    ``robot``, the body stands with its root frame at the world's origin, its effectors are its frames
    and it moves by :meth:`~pmp_schema.world.embodied.Embodied.execute` (see
    :mod:`pmp_schema.world.robot_model` for what is built).

    Args:
        objects: the objects (from :func:`catalog`); unique names, on the table, not overlapping.
        seed: seeds the perception noise; the physics itself is deterministic.
        effectors: effector name -> radius of its contact sphere (m).
        table_height: z of the table's top (m); -0.13 puts resting objects where the iCub's hands reach.
        table_x: (x_min, x_max) of the top (m).
        table_y: (y_min, y_max) of the top (m).
        drive: the effectors' servo (force limit, stiffness, damping, mass).
        parks: effector name -> parking position (m); default: spread above the table's near edge.
        viewpoint: the observer's eye for the percepts' orientation (m).
        perception_noise: standard deviation of the Gaussian noise on perceived positions (m), at most
            ``MAX_PERCEPTION_NOISE``.
        timestep: physics step (s).
        robot: the body that acts in the world (its Pinocchio model and collision geometry); ``None``
            (the default) for floating effectors. With a robot, ``effectors`` defaults to none.
        servo: the robot's joint servos (gains, force limits); see :class:`JointServo`.
        q0: the robot's posture at the start (default its home posture).
        tools: tools the robot's hands may wield (:meth:`~pmp_schema.world.embodied.Embodied.wield`); each
            gripping hand has each tool's tip as an effector (``<hand>_<tool>_tip``) and its geometry,
            colliding only while wielded.

    Raises:
        InvalidParameterError: a duplicate name, an object off the table or overlapping another,
            a non-positive radius, or any parameter out of range.
        RobotLoadError: the robot has no collision geometry, or geometry MuJoCo cannot build.

    """

    def __init__(
        self,
        objects: Sequence[ObjectSpec] = (),
        *,
        seed: int = 0,
        effectors: Mapping[str, float] | None = None,
        table_height: float = -0.13,
        table_x: tuple[float, float] = (-0.50, -0.10),
        table_y: tuple[float, float] = (-0.40, 0.40),
        drive: EffectorDrive | None = None,
        parks: Mapping[str, Sequence[float]] | None = None,
        viewpoint: Sequence[float] = (0.0, 0.0, 0.30),
        perception_noise: float = 0.0,
        timestep: float = 0.002,
        robot: Body | None = None,
        servo: JointServo | None = None,
        q0: Sequence[float] | None = None,
        tools: Sequence[Tool] = (),
    ) -> None:
        check_arguments(objects, seed, effectors, drive)
        self._init_args = dict(objects=tuple(objects), seed=seed, effectors=effectors,
                               table_height=table_height, table_x=table_x, table_y=table_y, drive=drive,
                               parks=parks, viewpoint=viewpoint, perception_noise=perception_noise,
                               timestep=timestep, robot=robot, servo=servo, q0=q0,
                               tools=tuple(tools))
        self.table = Table(height=table_height, x_range=table_x, y_range=table_y)
        self.drive = drive if drive is not None else EffectorDrive()
        self.robot = check_robot(robot, servo, effectors, tools)
        if effectors is None:
            effectors = {} if robot is not None else {"r_hand": 0.02, "l_hand": 0.02}
        effectors = dict(effectors)
        specs = tuple(objects)
        check_layout(specs, effectors, self.table)
        self._specs = {s.name: s for s in specs}
        self._radii = {n: float(r) for n, r in effectors.items()}
        parks = default_parks(self._radii, self.table, specs, parks)
        self.viewpoint = finite_vector(viewpoint, 3, "viewpoint (m)")
        self.perception_noise = check_duration(perception_noise, what="perception_noise", allow_zero=True,
                                               unit="metres")
        if self.perception_noise > MAX_PERCEPTION_NOISE:  # noise beyond the table would perceive objects off it
            raise LimitExceededError(f"perception_noise must be <= {MAX_PERCEPTION_NOISE:g} m (the limit), got "
                                     f"{perception_noise!r}")
        self.timestep = check_timestep(timestep)
        self._rng = np.random.default_rng(seed)
        self.servo = servo if servo is not None else JointServo()
        parts = robot_mjcf(robot, self.servo, tuple(tools), table=self.table) if robot is not None else None
        self.xml = build_mjcf(specs, self._radii, table=self.table, drive=self.drive, timestep=self.timestep,
                              robot=parts)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._body = {n: m.body(OBJECT_PREFIX + n).id for n in self._specs}
        self._hands = FloatingDrive(m, self._radii, parks)
        self._arm = RobotDrive(m, robot, parts) if robot is not None and parts is not None else None
        self._start_log()
        self._weld = {(e, o): m.equality(weld_name(e, o)).id for e in self.effectors for o in self._specs}
        self._geom_object = {g: n for n, b in self._body.items()
                             for g in range(m.body_geomadr[b], m.body_geomadr[b] + m.body_geomnum[b])}
        self._hands.park_all(self.data)
        if self._arm is not None:
            self._arm.hold(self.data, self._arm.body.check_configuration(robot.neutral() if q0 is None else q0))
        mujoco.mj_forward(m, self.data)
        self.settle(0.2)

    # ----------------------------------------------------------------------------------- names
    @property
    def objects(self) -> tuple[str, ...]:
        """The objects' names, in the order given."""
        return tuple(self._specs)

    @property
    def effectors(self) -> tuple[str, ...]:
        """The effectors' names: the floating ones in the order given, then the robot's."""
        return tuple(self._radii) + (tuple(self._arm.sites) if self._arm is not None else ())

    @property
    def time(self) -> float:
        """Simulated time since the world was built (s)."""
        return float(self.data.time)

    def spec(self, name: str) -> ObjectSpec:
        """Return the catalog description of one object."""
        return self._specs[self._object(name)]

    def _object(self, name: str) -> str:
        if not isinstance(name, str) or name not in self._specs:
            raise UnknownObjectError(str(name), self._specs)
        return name

    def _effector(self, name: str) -> str:
        if not isinstance(name, str) or name not in self.effectors:
            raise UnknownEffectorError(str(name), self.effectors)
        return name

    def _floating(self, name: str) -> str:
        if self._effector(name) not in self._radii:
            raise InvalidParameterError(f"effector {name!r} belongs to the robot: move it with execute(rollout)")
        return name

    # ------------------------------------------------------------------------------- sensing
    def object_position(self, name: str) -> np.ndarray:
        """Return the true centre of an object (m, (3,), root frame)."""
        return self.data.xpos[self._body[self._object(name)]].copy()

    def object_velocity(self, name: str) -> np.ndarray:
        """Linear velocity of an object's centre (m/s, (3,), root frame)."""
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_BODY,
                                 self._body[self._object(name)], vel, 0)
        return vel[3:].copy()

    def effector_position(self, name: str) -> np.ndarray:
        """Centre of an effector's contact sphere, or the robot's effector frame (m, (3,), root frame)."""
        if self._effector(name) not in self._radii:
            return self.data.site_xpos[self._robot().sites[name]].copy()
        return self.data.qpos[self._hands.qadr[name]].copy()

    def site_position(self, name: str) -> np.ndarray:
        """Position of a named site (m, (3,)): ``"<face>/screw"`` (screw tip), ``"<body>/hole"`` (hole mouth).

        Raises:
            UnknownObjectError: no such site.

        """
        sites = [self.model.site(i).name for i in range(self.model.nsite)]
        if not isinstance(name, str) or name not in sites:
            raise UnknownObjectError(str(name), sites)
        return self.data.site_xpos[self.model.site(name).id].copy()

    def perceive(self) -> dict[str, Percept]:
        """Every object's percept: catalog colour and shape, size as seen from the viewpoint, position.

        Returns:
            Object name -> :class:`Percept`; positions carry ``perception_noise`` (m) if it is set.

        """
        out = {}
        for name, spec in self._specs.items():
            b = self._body[name]
            pos = self.data.xpos[b].copy()
            if self.perception_noise > 0:
                pos = pos + self._rng.normal(0.0, self.perception_noise, 3)
            out[name] = percept_of(spec, self.data.xmat[b].reshape(3, 3), pos, viewpoint=self.viewpoint)
        return out

    # ------------------------------------------------------------------------------- acting
    def move_effector(self, name: str, path: Any, *, duration: float, hold: float = 0.0) -> MoveResult:
        """Drive an effector's servo target along a path; the force-limited effector follows as it can.

        Args:
            name: the effector.
            path: (N, 3) waypoints (m), evenly spaced in time; or one point (3,), reached on a straight
                line from the current target. The first waypoint is the servo's target at once: if it is
                far from the effector, the effector rushes there at full force, through whatever is in
                the way, so start paths at :meth:`effector_position` (or move there first).
            duration: time from the first waypoint to the last (s), > 0.
            hold: time to keep the last target afterwards (s), >= 0; an object pushed against
                resistance keeps moving until the servo's force balances it.

        Returns:
            A :class:`MoveResult` (displacements measured over the move and the hold).

        Raises:
            UnknownEffectorError, InvalidTargetError, InvalidParameterError: a bad name, path or duration,
                or a robot's effector (those move with :meth:`~pmp_schema.world.embodied.Embodied.execute`).

        """
        return self._hands.move(self.model, self.data, self._floating(name), path, duration=duration, hold=hold,
                                geom_object=self._geom_object, bodies=self._body)

    def park_effector(self, name: str, *, duration: float = 1.0) -> MoveResult:
        """Lift an effector straight up to its parking height, then move it to its parking spot.

        Going up first keeps a hand that has just pushed something from dragging it sideways. A grasped
        object is carried along; :meth:`release` it first to leave it on the table. Floating effectors only.
        """
        path = self._hands.park_path(self.data, self._floating(name))
        return self.move_effector(name, path, duration=check_duration(duration))

    def grasp(self, effector: str, obj: str, *, tolerance: float = _grasp.TOUCH_TOLERANCE) -> bool:
        """Weld an object to an effector in their current relative pose, if the effector touches it.

        Args:
            effector: the effector.
            obj: the object.
            tolerance: largest gap (m) that still counts as touching.

        Returns:
            Whether the weld engaged (``False``: the effector does not touch the object; nothing changed).
            An engaged weld carries light objects; the servo's force limit cannot lift the 5 kg box.

        Raises:
            InvalidParameterError: the effector already holds another object, or a bad tolerance.

        """
        self._effector(effector)
        self._object(obj)
        check_duration(tolerance, what="grasp tolerance", allow_zero=True, unit="metres")
        held = self.holding(effector)
        if held is not None and held != obj:
            raise InvalidParameterError(f"effector {effector!r} already holds {held!r}; release it first")
        if held == obj:
            return True
        mujoco.mj_forward(self.model, self.data)
        geoms = (self._arm.touching(effector, self.wielded) if effector not in self._radii
                 else [self._hands.geom[effector]])
        if min(_grasp.gap(self.model, self.data, g, self._body[obj]) for g in geoms) > tolerance:
            return False
        eq = self._weld[(effector, obj)]
        _grasp.set_weld_pose(self.model, self.data, eq)
        self.data.eq_active[eq] = 1
        self._sync_holds()
        return True

    def release(self, effector: str) -> str | None:
        """Open an effector's grasp; returns the name of the object it held, or ``None``."""
        held = self.holding(self._effector(effector))
        if held is not None:
            self.data.eq_active[self._weld[(effector, held)]] = 0
            self._sync_holds()
        return held

    def _sync_holds(self) -> None:
        """Objects in a robot's hand stop colliding with its links (see :data:`grasp.HELD_BITS`)."""
        active = self.data.eq_active
        held = {o for (e, o), eq in self._weld.items() if active[eq] and e not in self._radii}
        for name, body in self._body.items():
            _grasp.mark_held(self.model, body, name in held)

    def holding(self, effector: str) -> str | None:
        """Return the object an effector holds, or ``None``."""
        self._effector(effector)
        active = self.data.eq_active
        return next((o for (e, o), eq in self._weld.items() if e == effector and active[eq]), None)

    def settle(self, seconds: float = 1.0) -> float:
        """Let the scene run with every effector holding still; returns the fastest object's speed (m/s)."""
        self._hands.rest(self.data)
        if self._arm is not None:
            self.data.ctrl[self._arm.vel_act] = 0.0
        seconds = check_duration(seconds, what="seconds", allow_zero=True)
        check_steps(seconds, self.timestep, what="settle")
        for _ in range(round(seconds / self.timestep)):
            mujoco.mj_step(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)
        return max((float(np.linalg.norm(self.object_velocity(n))) for n in self._specs), default=0.0)

    # ------------------------------------------------------------------------------- state
    def snapshot(self) -> WorldSnapshot:
        """Copy the physical state exactly (positions, velocities, servo targets, grasps, warm start)."""
        return _state.take(self.model, self.data, self._rng)

    def restore(self, snap: WorldSnapshot) -> None:
        """Put the world back exactly in a snapshot's state (a snapshot of this world or of a copy of it)."""
        _state.put(self.model, self.data, self._rng, snap)
        self._sync_holds()

    def hold_tool(self, hand: str, tool: Tool) -> str:
        """Make a tool's tip in a hand an effector of this world, rebuilt with it if need be; returns the tip.

        See :func:`~pmp_schema.world.rebuild.add_tool_tip`.
        """
        return _rebuild.add_tool_tip(self, hand, tool)

    def copy(self) -> Tabletop:
        """Build an independent world in exactly this world's state (e.g. for imagining an action)."""
        twin = Tabletop(**self._init_args)
        twin.restore(self.snapshot())
        for hand, tool in self.wielded.items():
            twin.wield(hand, tool)
        return twin
