"""What a world with the robot's own body adds to the tabletop: its posture, servo targets and executions."""

from __future__ import annotations

from collections import deque

import mujoco
import numpy as np

from pmp_schema.errors import InvalidParameterError
from pmp_schema.network.rollout import Rollout
from pmp_schema.world.execution import Execution, RobotDrive
from pmp_schema.world.robot_model import ROBOT_CONAFFINITY, ROBOT_CONTYPE, UNWIELDED_BITS

#: How many of the robot's executions a world keeps (each holds its q(t) and hand paths).
EXECUTION_LOG = 64


class Embodied:
    """The robot's part of :class:`~pmp_schema.world.Tabletop` (a mixin: the tabletop builds the model)."""

    model: mujoco.MjModel
    data: mujoco.MjData
    _arm: RobotDrive | None
    _body: dict[str, int]

    def _start_log(self) -> None:
        #: The robot's last executions (at most :data:`EXECUTION_LOG`), and how many there were in all.
        self.execution_log: deque[Execution] = deque(maxlen=EXECUTION_LOG)
        self.execution_count = 0
        #: robot hand -> the tool it wields (a snapshot does not record it: restoring leaves it as it is).
        self.wielded: dict[str, str] = {}

    @property
    def q(self) -> np.ndarray:
        """The robot's joint angles now (rad or m, in its body's joint order).

        Raises:
            InvalidParameterError: the world has no robot.

        """
        return self.data.qpos[self._robot().qadr].copy()

    @property
    def q_command(self) -> np.ndarray:
        """The robot's servo targets now (rad or m): where the next rollout starts."""
        return self.data.ctrl[self._robot().pos_act].copy()

    def stand(self) -> None:
        """Let the servos take the posture the body is in as their targets: the next rollout starts where it is.

        A body held back by a contact is not where its last rollout ended; planning on from there would
        have the servos jump back at full force.
        """
        arm = self._robot()
        # within the joint limits, which MuJoCo's soft limits let the body pass by a hair
        self.data.ctrl[arm.pos_act] = np.clip(self.data.qpos[arm.qadr], arm.body.lower, arm.body.upper)
        self.data.ctrl[arm.vel_act] = 0.0

    @property
    def hand_links(self) -> dict[str, set[str]]:
        """Robot effector -> the links (URDF frames) whose collision geometry moves with it."""
        return {e: set(v) for e, v in self._robot().hand_links.items()}

    def hand_depth(self, effector: str) -> float:
        """How far the collision geometry of a robot effector's link reaches below the effector frame now (m).

        What the hand's contact-sphere radius is to a floating effector: a hand that must touch a top
        from above holds its frame this high over it (posture-dependent: measured at the current one).
        """
        arm = self._robot()
        if effector not in arm.sites:
            raise InvalidParameterError(f"{effector!r} is not an effector of the robot; it has {list(arm.sites)}")
        m, d = self.model, self.data
        low = [_lowest(m, d, g) for g in arm.touching(effector, self.wielded)]
        return float(d.site_xpos[arm.sites[effector]][2] - min(low)) if low else 0.0

    def wield(self, hand: str, tool: str) -> str:
        """Put a tool (one of the world's ``tools``) in a robot hand: its geometry collides from now on.

        Returns:
            The tip effector, ``<hand>_<tool>_tip`` (an effector of the world all along).

        Raises:
            InvalidParameterError: no such tool in that hand, or the hand already wields one.

        """
        arm = self._robot()
        tip = f"{hand}_{tool}_tip"
        if tip not in arm.tool_geoms:
            raise InvalidParameterError(f"no {tool!r} in robot hand {hand!r}; tool tips: {list(arm.tool_geoms)}")
        if hand in self.wielded:
            raise InvalidParameterError(f"hand {hand!r} already wields the {self.wielded[hand]!r}")
        self.model.geom_contype[arm.tool_geoms[tip]] = ROBOT_CONTYPE
        self.model.geom_conaffinity[arm.tool_geoms[tip]] = ROBOT_CONAFFINITY
        self.wielded[hand] = tool
        return tip

    def unwield(self, hand: str) -> str | None:
        """Take a hand's tool away (its geometry collides with nothing again); returns the tool, or ``None``."""
        arm = self._robot()
        tool = self.wielded.pop(hand, None)
        if tool is not None:
            geoms = arm.tool_geoms[f"{hand}_{tool}_tip"]
            self.model.geom_contype[geoms], self.model.geom_conaffinity[geoms] = UNWIELDED_BITS
        return tool

    def _robot(self) -> RobotDrive:
        if self._arm is None:
            raise InvalidParameterError("this world has floating effectors, no robot; build it with robot=body")
        return self._arm

    def execute(self, rollout: Rollout, *, hold: float = 0.0) -> Execution:
        """Track a rollout's q(t) with the robot's joint servos, then hold its last sample.

        Args:
            rollout: a rollout of this world's robot's body schema, starting at :attr:`q_command`.
            hold: time to hold the last sample afterwards (s), >= 0.

        Returns:
            The :class:`Execution`: executed q(t), the hands' paths beside the imagined ones, the contacts
            (which link touched what, when, how hard) and the tracking error.

        Raises:
            InvalidParameterError: no robot in this world, or a rollout of another body.
            InvalidConfigurationError: the rollout starts away from the servos' targets.

        """
        out = self._robot().execute(self.model, self.data, rollout, hold=hold, bodies=self._body)
        self.execution_log.append(out)
        self.execution_count += 1
        return out


def _lowest(model: mujoco.MjModel, data: mujoco.MjData, geom: int) -> float:
    """The lowest z of a geom now (m): its mesh's vertices, or its bounding box."""
    rot, pos = data.geom_xmat[geom].reshape(3, 3), data.geom_xpos[geom]
    mesh = int(model.geom_dataid[geom])
    if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_MESH and mesh >= 0:
        first, count = int(model.mesh_vertadr[mesh]), int(model.mesh_vertnum[mesh])
        return float(np.min(model.mesh_vert[first:first + count] @ rot[2] + pos[2]))
    half = model.geom_aabb[geom][3:]
    return float(pos[2] - np.abs(rot[2]) @ half)
