"""Overt execution by the robot's own body: joint servos track a rollout's q(t); what the body did and touched."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np

from pmp_schema.errors import InvalidConfigurationError, InvalidParameterError
from pmp_schema.network.rollout import Rollout
from pmp_schema.robots.body import Body
from pmp_schema.world.effector import check_duration, check_steps, sample_trajectory
from pmp_schema.world.robot_model import RobotMjcf, body_name, site_name
from pmp_schema.world.scene import OBJECT_PREFIX

#: Largest jump (rad or m, any joint) between the servos' current target and a rollout's first sample.
START_TOLERANCE = 0.02
#: Fastest (rad/s, or m/s) the servos are commanded to move a joint: a rollout's interval that moves one
#: faster is stretched in time to this speed, its path kept (:func:`retimed`).
MAX_JOINT_SPEED = 3.0


def retimed(t: np.ndarray, q: np.ndarray, *, speed: float = MAX_JOINT_SPEED) -> np.ndarray:
    """A rollout's sample times (s), each interval stretched so that no joint moves faster than ``speed``.

    A relaxation may move the body a long way in one sample: a contact row that presses a start inside a
    keep-out's clearance out onto it in its first step, the terminal hold's Gauss-Newton steps folded
    into its last (measured on the iCub: the hands 20-60 mm in 10-18 ms, a joint 0.33 rad). No servo
    follows that; the body would lag the path by as much. Intervals within ``speed`` keep their time.
    """
    t, q = np.asarray(t, dtype=float), np.asarray(q, dtype=float)
    need = np.max(np.abs(np.diff(q, axis=0)), axis=1) / float(speed)
    return np.concatenate([t[:1], t[0] + np.cumsum(np.maximum(np.diff(t), need))])


@dataclass(frozen=True)
class Contact:
    """One link touching one thing during an execution.

    Attributes:
        link: the robot's link (URDF frame name) that touched.
        other: what it touched: an object's name, or "table".
        start: first time the two were in contact (s, from the execution's start).
        end: last time (s).
        peak_force: largest net contact force between them at one step (N; the sum over the link's
            collision geoms of each one's net force, friction included).

    """

    link: str
    other: str
    start: float
    end: float
    peak_force: float


@dataclass(frozen=True)
class Execution:
    """What the robot's body did when it tracked a rollout.

    Attributes:
        t: times of the recorded states (s, from the execution's start, one per physics step; the hold
            comes last).
        q: the executed joint angles (steps x joints, rad or m).
        q_command: the servos' targets at those steps (the rollout's q(t), then its end held).
        hands: effector -> its frame's executed path (steps x 3, m, root frame).
        imagined: effector -> the rollout's path at the same times (steps x 3, m).
        contacts: every link that touched the table or an object, in order of first touch.
        tracking_error: largest joint error |q - q_command| over the execution (rad or m).
        displacements: object name -> displacement of its centre over the execution (m, (3,) each).
        target: the rollout's last position of its first effector (m).
        rollout: the rollout that was executed.

    """

    t: np.ndarray
    q: np.ndarray
    q_command: np.ndarray
    hands: dict[str, np.ndarray]
    imagined: dict[str, np.ndarray]
    contacts: tuple[Contact, ...]
    tracking_error: float
    displacements: dict[str, tuple[float, float, float]]
    target: tuple[float, float, float]
    rollout: Rollout

    def hand_deviation(self, effector: str) -> float:
        """Largest distance between the executed and the imagined path of one effector (m)."""
        return float(np.max(np.linalg.norm(self.hands[effector] - self.imagined[effector], axis=1)))

    def as_rollout(self) -> Rollout:
        """The execution as a rollout, for pictures: the executed q(t) and hand paths, the imagined paths as targets."""
        n = len(self.t)
        zeros = np.zeros((n, self.q.shape[1]))
        return dataclasses.replace(
            self.rollout, t=self.t.copy(), q=self.q.copy(), x={e: self.hands[e].copy() for e in self.imagined},
            target={e: p.copy() for e, p in self.imagined.items()}, q_final=self.q[-1].copy(), tau=zeros,
            tau_intrinsic=zeros.copy(), force={e: np.zeros((n, 3)) for e in self.imagined}, gate=np.zeros(n))

    def summary(self, links: Mapping[str, set[str]]) -> str:
        """One line: how far each moving effector strayed from its imagined path (mm), and any unforeseen contact.

        Args:
            links: effector -> the links that carry it (:attr:`Tabletop.hand_links`).

        """
        paths = ", ".join(f"{e} within {1000 * self.hand_deviation(e):.1f} mm of its imagined path"
                          for e in self.imagined)
        odd = [f"{c.link} on {c.other} at {c.start:.2f}-{c.end:.2f} s ({c.peak_force:.1f} N)"
               for c in self.unexpected(links)]
        return f"{paths}; joints within {self.tracking_error:.4f} rad" + (
            f"; contacts imagination did not predict: {', '.join(odd)}" if odd else "")

    @property
    def touched(self) -> tuple[str, ...]:
        """Objects (not the table) that some link touched, in order of first touch."""
        return tuple(dict.fromkeys(c.other for c in self.contacts if c.other != "table"))

    def unexpected(self, links: Mapping[str, set[str]]) -> tuple[Contact, ...]:
        """Contacts that imagination did not predict: any but the moving effectors' hands touching objects.

        Args:
            links: effector -> the links that carry it (:attr:`Tabletop.hand_links`); a hand touching the
                object it pushes or grasps is what the action means, its touching the table or any other
                link's contact is not.

        """
        hands = set().union(*(links.get(e, set()) for e in self.imagined))
        return tuple(c for c in self.contacts if c.link not in hands or c.other == "table")


def _index(ids: list[int]) -> slice | np.ndarray:
    """A slice where the ids are consecutive (reading and writing MuJoCo's arrays by a slice is cheaper)."""
    if ids and ids == list(range(ids[0], ids[0] + len(ids))):
        return slice(ids[0], ids[0] + len(ids))
    return np.array(ids, dtype=int)


class RobotDrive:
    """The robot's joints, servos, hand sites and link geoms in one MuJoCo model; runs executions.

    Args:
        model: the compiled scene.
        body: the body the scene was built from.
        mjcf: the robot's share of the scene (its geoms' links and hands' bodies).

    """

    def __init__(self, model: mujoco.MjModel, body: Body, mjcf: RobotMjcf) -> None:
        self.body = body
        joints = [model.joint(body_name(n)).id for n in body.joint_names]
        self.qadr = _index([model.jnt_qposadr[j] for j in joints])
        self.dofadr = _index([model.jnt_dofadr[j] for j in joints])
        self.pos_act = _index([model.actuator(body_name(n)).id for n in body.joint_names])
        self.vel_act = _index([model.actuator(body_name(n) + "/velocity").id for n in body.joint_names])
        self.sites = {e: model.site(site_name(e)).id for e in mjcf.hand_bodies}
        self.geom_link = {model.geom(g).id: link for g, link in mjcf.links.items()}
        # The contact sensors of the scene (one per robot geom and table or object), in model order.
        contact = [i for i in range(model.nsensor) if model.sensor_type[i] == mujoco.mjtSensor.mjSENS_CONTACT]
        self.sensors = _index([int(model.sensor_adr[i]) + k for i in contact for k in range(4)])
        pairs = [(self.geom_link[int(model.sensor_objid[i])], _other(model, i)) for i in contact]
        #: (link, other) of each touching pair, and which sensors add to each.
        self.pairs = list(dict.fromkeys(pairs))
        self.pair_of = np.array([self.pairs.index(p) for p in pairs], dtype=int)
        self.hand_body = {e: model.body(b).id for e, b in mjcf.hand_bodies.items()}
        carried = {e: [g for g in self.geom_link if model.geom_bodyid[g] == b] for e, b in self.hand_body.items()}
        #: tool tip effector -> the geoms of that tool in that hand (colliding only while it is wielded).
        self.tool_geoms = {tip: [model.geom(g).id for g in gs] for tip, gs in mjcf.tools.items()}
        #: effector -> the collision geoms of the link that carries it (what touches, grasps and pushes):
        #: a hand's own, not those of the tools lying in it unwielded (:meth:`touching` adds a wielded
        #: one); a tool tip's, its tool's and its hand's.
        tools = {g for gs in self.tool_geoms.values() for g in gs}
        self.hand_geoms = {e: [g for g in gs if g not in tools or g in self.tool_geoms.get(e, ())]
                           for e, gs in carried.items()}
        #: effector -> the links (URDF frames) whose geometry moves with it, the tools in its hand too.
        self.hand_links = {e: {self.geom_link[g] for g in gs} for e, gs in carried.items()}

    def touching(self, effector: str, wielded: Mapping[str, str]) -> list[int]:
        """The geoms of an effector that touch things now: :attr:`hand_geoms`, and the tool its hand wields."""
        tool = wielded.get(effector)
        return self.hand_geoms[effector] + (self.tool_geoms[f"{effector}_{tool}_tip"] if tool is not None else [])

    def hold(self, data: mujoco.MjData, q: np.ndarray) -> None:
        """Put the robot at rest at ``q`` with its servos holding it there."""
        data.qpos[self.qadr] = q
        data.qvel[self.dofadr] = 0.0
        data.ctrl[self.pos_act] = q
        data.ctrl[self.vel_act] = 0.0

    def check(self, rollout: Rollout, data: mujoco.MjData) -> None:
        """Refuse a rollout of another body, or one that starts away from where the servos hold the body.

        Raises:
            InvalidParameterError: not a Rollout, another body's joints, fewer than 2 samples, or
                non-finite values.
            InvalidConfigurationError: a sample outside the joint limits, or a first sample more than
                :data:`START_TOLERANCE` from the servos' targets (the servos would jump there at full force).

        """
        if not isinstance(rollout, Rollout):
            raise InvalidParameterError(f"execute() needs a Rollout of the body schema, got {rollout!r}")
        if tuple(rollout.joint_names) != self.body.joint_names:
            raise InvalidParameterError(
                f"the rollout moves joints {list(rollout.joint_names)[:4]}... of another body; this world's "
                f"robot {self.body.name!r} has joints {list(self.body.joint_names)[:4]}...")
        missing = [e for e in rollout.x if e not in self.sites]
        if missing:
            raise InvalidParameterError(f"the rollout moves effectors {missing} that robot {self.body.name!r} "
                                        f"lacks; it has {list(self.sites)}")
        q, t = np.asarray(rollout.q, dtype=float), np.asarray(rollout.t, dtype=float)
        if t.ndim != 1 or t.shape[0] < 2 or q.shape != (t.shape[0], self.body.nq) or not np.all(np.diff(t) >= 0):
            raise InvalidParameterError(f"the rollout needs at least 2 samples at increasing times with one joint "
                                        f"vector each, got t {t.shape} and q {q.shape}")
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(t))):
            raise InvalidParameterError("the rollout has non-finite joint angles or times")
        outside = (q < self.body.lower - 1e-9) | (q > self.body.upper + 1e-9)
        if np.any(outside):
            k, i = (int(v[0]) for v in np.nonzero(outside))
            raise InvalidConfigurationError(
                f"the rollout takes {self.body.joint_names[i]} to {q[k, i]:.4f} at sample {k}, outside its limits "
                f"[{self.body.lower[i]:.4f}, {self.body.upper[i]:.4f}]")
        jump = np.abs(rollout.q[0] - data.ctrl[self.pos_act])
        if float(jump.max()) > START_TOLERANCE:
            i = int(np.argmax(jump))
            raise InvalidConfigurationError(
                f"the rollout starts with {self.body.joint_names[i]} at {rollout.q[0][i]:.4f}, "
                f"{jump[i]:.4f} from the servo's target {data.ctrl[self.pos_act][i]:.4f} (tolerance "
                f"{START_TOLERANCE}); start it from world.q_command")

    def execute(self, model: mujoco.MjModel, data: mujoco.MjData, rollout: Rollout, *, hold: float,
                bodies: Mapping[str, int]) -> Execution:
        """Track a rollout's q(t) with the servos, then hold its last sample for ``hold`` seconds.

        The rollout is followed along its path, in its time where no joint moves faster than
        :data:`MAX_JOINT_SPEED`, stretched where one would (:func:`retimed`); the imagined paths of the
        execution are on the same clock.
        """
        self.check(rollout, data)
        hold = check_duration(hold, what="hold", allow_zero=True)
        dt = float(model.opt.timestep)
        t = retimed(rollout.t, rollout.q)
        check_steps(float(t[-1] - t[0]) + hold, dt, what="rollout duration + hold")
        targets, velocities = sample_trajectory(t, rollout.q, timestep=dt)
        xs = {e: sample_trajectory(t, rollout.x[e], timestep=dt)[0] for e in rollout.x}
        n_hold = round(hold / dt)
        targets = np.vstack([targets, np.repeat(targets[-1:], n_hold, axis=0)])
        velocities = np.vstack([velocities, np.zeros((n_hold, velocities.shape[1]))])
        for e in xs:
            xs[e] = np.vstack([xs[e], np.repeat(xs[e][-1:], n_hold, axis=0)])
        start = {n: data.xpos[b].copy() for n, b in bodies.items()}
        steps = targets.shape[0]
        # Step k starts from the state at t_k = k dt, whose poses and contacts mj_step computes first:
        # that state is what is recorded, beside the servos' target at t_k (the previous step's).
        command = np.vstack([data.ctrl[self.pos_act][None, :], targets[:-1]])
        xs = {e: np.vstack([rollout.x[e][:1], x[:-1]]) for e, x in xs.items()}
        q = np.empty_like(targets)
        order = sorted(self.sites, key=self.sites.__getitem__)
        sites = _index(sorted(self.sites.values()))  # one slice when the hands' sites are consecutive
        paths = np.empty((steps, len(order), 3))
        sensed = np.empty((steps, 4 * self.pair_of.size))
        for k in range(steps):
            q[k] = data.qpos[self.qadr]
            data.ctrl[self.pos_act] = targets[k]
            data.ctrl[self.vel_act] = velocities[k]
            mujoco.mj_step(model, data)
            paths[k] = data.site_xpos[sites]
            sensed[k] = data.sensordata[self.sensors]
        hands = {e: paths[:, order.index(e)] for e in self.sites}
        data.ctrl[self.vel_act] = 0.0
        mujoco.mj_forward(model, data)
        contacts = self._contacts(sensed.reshape(steps, -1, 4), dt)
        return Execution(
            t=dt * np.arange(steps), q=q, q_command=command, hands=hands, imagined=xs, contacts=contacts,
            tracking_error=float(np.max(np.abs(q - command))),
            displacements={n: tuple((data.xpos[b] - start[n]).tolist()) for n, b in bodies.items()},
            target=tuple(np.asarray(rollout.x[next(iter(rollout.x))][-1], dtype=float).tolist()),
            rollout=rollout,
        )

    def _contacts(self, sensed: np.ndarray, dt: float) -> tuple[Contact, ...]:
        """The link contacts of an execution from its contact sensors (steps x sensors x [found, force])."""
        force = np.where(sensed[:, :, 0] > 0, np.linalg.norm(sensed[:, :, 1:], axis=2), 0.0)
        touching = np.zeros((force.shape[0], len(self.pairs)), dtype=bool)
        total = np.zeros((force.shape[0], len(self.pairs)))
        np.logical_or.at(touching.T, self.pair_of, (sensed[:, :, 0] > 0).T)
        np.add.at(total.T, self.pair_of, force.T)
        out = []
        for j in np.flatnonzero(touching.any(axis=0)):
            steps = np.flatnonzero(touching[:, j])
            out.append((int(steps[0]), Contact(*self.pairs[j], start=float(steps[0] * dt), end=float(steps[-1] * dt),
                                               peak_force=float(total[:, j].max()))))
        return tuple(c for _, c in sorted(out, key=lambda item: item[0]))


def _other(model: mujoco.MjModel, sensor: int) -> str:
    """What a contact sensor's second side is: "table", or the object's name."""
    ref = int(model.sensor_refid[sensor])
    if model.sensor_reftype[sensor] == mujoco.mjtObj.mjOBJ_BODY:
        return model.body(ref).name.removeprefix(OBJECT_PREFIX)
    return model.geom(ref).name
