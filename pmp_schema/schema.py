"""BodySchema: a body's PMP network, assembled on the fly for the effectors a task needs."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from pmp_schema import arguments, checks, poses
from pmp_schema.attempts import PreparedReach, relax_attempts
from pmp_schema.batch import Batch, reach_many
from pmp_schema.errors import InvalidParameterError, InvalidTargetError, UnknownFrameError
from pmp_schema.modes import (  # noqa: F401  (re-exported: the modes and retries are the schema's)
    COVERT,
    DEFAULT_RANGE,
    MODES,
    OVERT,
    PAPER,
    PAPER_RANGE,
    PAPER_STIFFNESS,
    POSE_RETRIES,
    RANDOM_RESTARTS,
    RESTART_WITHIN,
    RETRIES,
    Retry,
    default_retries,
    reach_attempts,
    retries_for,
)
from pmp_schema.network import Network, assemble
from pmp_schema.network.contributions import (
    Contribution,
    VirtualTrajectory,
)
from pmp_schema.network.contributions.goals import is_point
from pmp_schema.network.rollout import Rollout
from pmp_schema.network.settings import RelaxationSettings
from pmp_schema.robots import checks as body_checks
from pmp_schema.robots.body import Body
from pmp_schema.robots.tools import Tool, attach

#: Prepared reaches a schema keeps (each holds a plan per attempt run): more distinct starts, fields
#: or settings than this start the cache afresh.
PREPARED_REACHES = 64
_FLOAT = np.dtype(float)


def _volume_of(body: Body) -> Callable[[], object] | None:
    """What the collision fields of a body's networks read, built on their first use (None: no geometry)."""
    return None if body.collision_loader is None else (lambda: body.volume)


class BodySchema:
    """The body schema of a body: reach, follow and forward-simulate with the PMP network.

    Args:
        body: the body.
        effectors: the effector frames that goals may couple to (default: the body's effectors).
        admittance: joint group -> admittance (rad/s per N m); default 1 for every group.
        posture_stiffness: null-space pull towards the posture a movement starts from (N m/rad): it
            keeps the redundant joints where they were instead of letting them drift; 0 disables it.

    Raises:
        UnknownFrameError: an effector is not a frame of the body.
        UndrivenEffectorError: an effector that no moving joint drives (e.g. on a locked chain).
        InvalidConfigurationError: a body whose joints are all locked.
        InvalidParameterError: an admittance or stiffness out of range (InvalidTypeError: wrong type).

    """

    def __init__(
        self,
        body: Body,
        effectors: Sequence[str] | None = None,
        *,
        admittance: Mapping[str, float] | None = None,
        posture_stiffness: float = 0.5,
    ) -> None:
        effectors, admittance, posture_stiffness = arguments.schema_arguments(
            body, effectors, admittance, posture_stiffness)
        self.body = body
        self._effectors = effectors  # checked: frames of the body, driven, distinct
        self._admittance = admittance  # checked: known groups, positive
        self._posture_stiffness = posture_stiffness
        self._networks: dict[tuple[str, ...], Any] = {}
        self._prepared: dict[tuple, PreparedReach] = {}
        self._by_arguments: dict[tuple, tuple[PreparedReach, tuple, object]] = {}
        self._bare: dict[str, Body] = {}
        self.network = self.network_for(self._effectors)

    @property
    def effectors(self) -> tuple[str, ...]:
        """The effectors goals may couple to."""
        return self._effectors

    @property
    def posture_stiffness(self) -> float:
        """The null-space pull towards the posture a movement starts from (N m/rad; 0: none)."""
        return self._posture_stiffness

    @posture_stiffness.setter
    def posture_stiffness(self, value: float) -> None:
        """Set the pull (N m/rad, >= 0, checked); reaches bind plans with the new value from then on."""
        self._posture_stiffness = checks.real(value, "posture_stiffness", low=0.0, unit="N m/rad")

    def network_for(self, effectors: Sequence[str]) -> Network:
        """The network coupling just these effectors (assembled once, then cached)."""
        found = self._networks.get(effectors) if type(effectors) is tuple else None
        if found is not None:
            return found
        key = checks.names(effectors, "effectors")
        for e in key:
            if e not in self._effectors:
                raise UnknownFrameError(e, self._effectors)
        if key not in self._networks:
            net = assemble(self.body.model, key, groups=self.body.groups)
            # an admittance for a group outside this network's chains does not apply to it
            adm = {u: a for u, a in self._admittance.items() if u in net.joint_units}
            self._networks[key] = assemble(self.body.model, key, groups=self.body.groups, admittance=adm) if adm \
                else net
            self._networks[key].volume = _volume_of(self.body)
        return self._networks[key]

    def attach_tool(self, effector: str, item: Tool, *, grip: pin.SE3 | None = None) -> str:
        """Extend the body with a tool held at ``effector``; goals can then couple to its tip.

        Re-assembles the network: the tip becomes an effector whose Jacobian link includes the
        tool's offset (it is a frame carried by the hand's joint).

        Returns:
            The tip effector's name, ``<effector>_<tool>_tip``.

        """
        body_checks.tool_arguments(effector, item, grip)
        if effector not in self._effectors:
            raise UnknownFrameError(effector, self._effectors)
        body, tip = attach(self.body, effector, item, grip=grip)
        self._bare.setdefault(tip, self.body)
        self._rebuild(body, (*self._effectors, tip))
        return tip

    def detach_tool(self, tip: str) -> None:
        """Remove a tool attached with :meth:`attach_tool`, restoring the body as it was before it."""
        if not isinstance(tip, str) or tip not in self._bare:
            raise UnknownFrameError(tip, list(self._bare))
        body = self._bare.pop(tip)
        self._rebuild(body, tuple(e for e in self._effectors if body.model.existFrame(e)))

    def _rebuild(self, body: Body, effectors: tuple[str, ...]) -> None:
        self.body = body
        self._effectors = effectors
        self._networks, self._prepared, self._by_arguments = {}, {}, {}
        self.network = self.network_for(self._effectors)

    def forward(self, q: object) -> dict[str, np.ndarray]:
        """Every effector's position at q (m): the forward model without motion."""
        arr = body_checks.configuration(self.body, q)
        model, data = self.body.model, self.body.data
        pin.framesForwardKinematics(model, data, arr)
        return {e: np.array(data.oMf[self.body.frame_id(e)].translation) for e in self._effectors}

    def _start(self, q0: object | None) -> np.ndarray:
        """The start configuration; the public entry points have checked q0 already (the caller's array, not a copy)."""
        return self.body.neutral() if q0 is None else np.asarray(q0, dtype=float)

    def _checked_targets(self, targets: Mapping[str, object], what: str) -> dict[str, object]:
        if not (type(targets) is dict or isinstance(targets, Mapping)) or not targets:
            raise InvalidTargetError(f"{what} must be a non-empty mapping effector -> goal, got {targets!r}")
        for e in targets:
            if not isinstance(e, str) or e not in self._effectors:
                raise UnknownFrameError(str(e), [*self._effectors, *(f.name for f in self.body.model.frames)])
        return targets if type(targets) is dict else dict(targets)

    def _split_targets(self, targets: Mapping[str, object],
                       ) -> tuple[tuple[str, ...], list[np.ndarray], list[object | None] | None]:
        """A reach's targets: the effectors, their positions (m, checked) and rotations (None: no pose at all)."""
        positions, rotations = [], None
        for i, (e, value) in enumerate(self._checked_targets(targets, "targets").items()):
            position, rotation = poses.parts(e, value)  # a rotation is checked by its wrist goal
            positions.append(position)
            if rotation is not None:
                rotations = rotations or [None] * len(targets)
                rotations[i] = rotation
        return tuple(targets), positions, rotations  # a dict keeps its keys' order

    def reach(
        self,
        targets: Mapping[str, object],
        q0: object | None = None,
        duration: float = 1.0,
        fields: Sequence[Contribution] = (),
        *,
        mode: str = "covert",
        settings: RelaxationSettings | None = None,
        retries: int | None = None,
        engine: str = "default",
    ) -> Rollout:
        """Reach point or pose targets with one or several effectors at once.

        Args:
            targets: effector -> its target in the root frame: a position (m), or a full pose (a
                ``pin.SE3``, a ``(position, rotation)`` pair or a 4 x 4 homogeneous matrix), which
                adds a wrist goal on the rotation (``angle_error`` in the rollout, reached within the
                settings' ``angle_tolerance``; :mod:`pmp_schema.poses`).
            q0: start configuration (default: the body's home posture).
            duration: movement time T (s); the rollout ends at T.
            fields: force fields superposed on the goals (the mode's joint range and posture pull are
                added unless a field of the same kind is given).
            mode: "covert" (default): a few TBG steps, fast, for feasibility and reasoning; "overt":
                100 samples of the straight, bell-shaped minimum-jerk movement (normalised stiffness),
                for execution and pictures; "paper": the paper's Eq. 3 literally, a constant isotropic
                stiffness of ``PAPER_STIFFNESS`` N/m, 4000 TBG steps, the joint range as a barrier torque
                and no posture pull (curved paths, an early speed peak; checked against an ODE solver).
            settings: integration settings, overriding the mode's.
            retries: how many fallback relaxations to run after the first when a target is missed
                (:func:`~pmp_schema.modes.reach_attempts`): the first N of :data:`RETRIES` (of
                :data:`POSE_RETRIES`, short relaxations and restarts, for a full target rotation). A
                covert pose reach with retries runs :data:`~pmp_schema.modes.POSE_FIRST` first, the
                first pose retry on the caller's grid, instead of the caller's relaxation; its
                fallbacks are then the pose retries after the first (up to ``len(POSE_RETRIES) - 1``),
                so ``retries=N`` runs POSE_FIRST and ``POSE_RETRIES[1:N + 1]``. Each starts at q0,
                changes only what it names (``r.changed``), and the closest rollout (the least
                distance and angle in tolerances: :func:`~pmp_schema.closest.shortfall`) is returned;
                ``r.attempts`` counts the first and the retries run. Default all, and 0 in paper mode
                (a retry is no longer Eq. 3). The pulls to drawn postures of a point goal run only for
                a miss within ``RESTART_WITHIN`` (0.1 m); those of a pose for every miss.
            engine: "default", or "reference" to walk the graph node by node (slow; for checking).

        Returns:
            The rollout; ``reached=False`` with the residual when a target is out of reach.

        Raises:
            InvalidTargetError: a target that is not a finite 3-vector or pose (a rotation that is not
                orthonormal, a 4x4 whose last row is not 0 0 0 1); UnknownFrameError: an unknown
                effector or obstacle frame; InvalidConfigurationError: a bad q0; InvalidParameterError
                (LimitExceededError, InvalidTypeError): a duration, field, setting or retry count out of
                range or of the wrong type, sizes beyond :data:`~pmp_schema.network.checks.MAX_SAMPLES`.

        """
        key = self._arguments_key(targets, q0, duration, fields, mode, settings, retries, engine)
        kept = self._by_arguments.get(key) if key is not None else None
        if kept is not None and (points := self._points(targets)) is not None:  # these arguments checked before
            prepared = kept[0]
            first = prepared.first
            if first is None:
                return prepared.relax(points=points)
            r = first(points, prepared.start)  # the common case: one compiled call (PreparedReach.relax's first)
            return r if r.reached else prepared.relax(points=points, tried=r)
        if not isinstance(mode, str) or mode not in MODES:
            raise InvalidParameterError(f"mode must be one of {sorted(MODES)}, got {mode!r}")
        arguments.relax_arguments(self, q0=q0, duration_s=duration, fields=fields, settings_=settings,
                                  retries=0 if retries is None else retries)
        effectors, positions, rotations = self._split_targets(targets)
        if rotations is None:  # points: no goal objects unless an attempt needs them
            n = default_retries(fields, mode=mode) if retries is None else retries
            prepared = self.prepared(effectors, self._start(q0), fields, settings or MODES[mode], float(duration),
                                     retries=int(n), mode=mode, engine=engine)
            if key is not None:
                self._keep_arguments(key, prepared, fields, settings)
            return prepared.relax(points=positions)
        goals = [g for e, p, r in zip(effectors, positions, rotations, strict=True) for g in poses.goals_of(e, p, r)]
        n = default_retries(fields, mode=mode, poses=True) if retries is None else retries
        prepared = self.prepared(effectors, self._start(q0), fields, settings or MODES[mode], float(duration),
                                 retries=int(n), mode=mode, engine=engine, poses=True)
        return prepared.relax(goals)

    def _arguments_key(self, targets: object, q0: object, duration: object, fields: object, mode: object,
                       settings: object, retries: object, engine: object) -> tuple | None:
        """A reach's arguments but its targets' values, as given: the key of a reach whose arguments were checked.

        None unless each has a type whose equal values check alike (a dict of targets, a float
        duration, a tuple of fields, a float start array or None, an int or None for the retries):
        the start by its bytes, the fields and settings by identity (:meth:`_keep_arguments` keeps
        them alive, so their ids name them), the effectors in the targets' order.
        """
        if not (type(targets) is dict and type(duration) is float and type(fields) is tuple and type(mode) is str
                and type(engine) is str and (retries is None or type(retries) is int)):
            return None
        if q0 is None:
            start = None
        elif type(q0) is np.ndarray and q0.dtype is _FLOAT and q0.ndim == 1:
            start = q0.tobytes()
        else:
            return None
        return (tuple(targets), start, duration, tuple([id(f) for f in fields]) if fields else (), mode, id(settings),
                retries, engine, self._posture_stiffness)

    def _keep_arguments(self, key: tuple, prepared: PreparedReach, fields: tuple, settings: object) -> None:
        """Keep the prepared reach of checked arguments under their :meth:`_arguments_key` (hashable fields only)."""
        try:
            hash(fields)  # as :meth:`prepared`: a field that is not hashable could change in place
        except TypeError:
            return
        if len(self._by_arguments) >= PREPARED_REACHES:
            self._by_arguments.clear()
        self._by_arguments[key] = (prepared, fields, settings)  # the fields and settings alive: their ids stay theirs

    def _points(self, targets: dict) -> list[np.ndarray] | None:
        """The checked positions (m) of targets that are all points (None if one is a pose), effectors known."""
        out = []
        for e, value in targets.items():
            if is_point(value):  # the common case, without the calls of poses.parts
                out.append(value)
                continue
            position, rotation = poses.parts(e, value)
            if rotation is not None:
                return None
            out.append(position)
        return out

    def reach_many(self, targets: object, q0: object | None = None, duration: float = 1.0,
                   fields: Sequence[Contribution] = (), *, mode: str = "covert", rollouts: bool = False,
                   settings: RelaxationSettings | None = None) -> Batch:
        """Reach N targets or poses (an (N, 3) or (N, 4, 4) array, a list of SE3, or effector -> such).

        See :func:`pmp_schema.batch.reach_many`.
        """
        return reach_many(self, targets, q0, duration, fields, mode=mode, rollouts=rollouts, settings=settings)

    def follow(
        self,
        paths: Mapping[str, np.ndarray | Callable[[float], object]],
        q0: object | None = None,
        duration: float = 2.0,
        fields: Sequence[Contribution] = (),
        *,
        settings: RelaxationSettings | None = None,
        engine: str = "default",
    ) -> Rollout:
        """Follow moving attractors: each effector is pulled along its path over ``duration``.

        Args:
            paths: effector -> an (N, 3) array of points (m), traversed at uniform speed, or a function
                of time t in [0, duration] (s) returning a position (m).
            q0: start configuration (default: the body's home posture).
            duration: time to traverse the paths (s).
            fields: force fields superposed on the goals.
            settings: integration settings; default one sample per 10 ms, a stiff tracking spring.
            engine: "default", or "reference" to walk the graph node by node (slow; for checking).

        Raises:
            PmpError: as :meth:`reach`.
            LimitExceededError: the default grid would hold more than
                :data:`~pmp_schema.network.checks.MAX_SAMPLES` samples (duration over 200 s).

        """
        arguments.relax_arguments(self, q0=q0, duration_s=duration, fields=fields, settings_=settings)
        arguments.follow_samples(duration, settings)
        checked = self._checked_targets(paths, "paths")
        duration = float(duration)  # checked with the other arguments above
        goals = [VirtualTrajectory(e, p, duration) for e, p in checked.items()]
        steps = max(10, int(round(duration / 0.01)))
        st = settings or RelaxationSettings(steps=steps, tracking_rate=500.0)
        return self._relax(goals, q0, duration, fields, st, retries=0, mode="follow", engine=engine)

    def _relax(
        self, goals: list[Any], q0: object | None, duration: float, fields: Sequence[Contribution],
        settings: RelaxationSettings, *, retries: int, mode: str, engine: str,
    ) -> Rollout:
        net = self.network_for(tuple(dict.fromkeys([g.effector for g in goals])))  # a pose pulls its effector twice
        return relax_attempts(net, goals, self._start(q0), float(duration), fields, settings, retries=retries,
                              mode=mode, posture_stiffness=self.posture_stiffness, engine=engine)

    def prepared(self, effectors: tuple[str, ...], start: np.ndarray, fields: Sequence[Contribution],
                 settings: RelaxationSettings, duration: float, *, retries: int, mode: str,
                 engine: str = "default", poses: bool = False) -> PreparedReach:
        """The attempts of reaches by these effectors from ``start`` (arguments checked), bound once and kept.

        Kept per network, start, fields, settings, duration, retries, mode, engine, kind of goal
        (points, or poses: ``poses``) and posture stiffness: everything that changes a plan but its
        targets. Fields that are not hashable (a posture with its reference array, an obstacle)
        could change in place, so their reaches are bound anew each time. The kept start is a copy:
        a start changed in place is another start.
        """
        net = self.network_for(effectors)
        fields = tuple(fields)
        key = (effectors, start.tobytes(), fields, settings, duration, retries, mode, engine, poses,
               self._posture_stiffness)
        try:
            found = self._prepared.get(key)
        except TypeError:  # an unhashable field
            key, found = None, None
        if found is None or found.network is not net:
            found = PreparedReach(net, start.copy(), fields, settings, duration, retries=retries, mode=mode,
                                  posture_stiffness=self.posture_stiffness, engine=engine, poses=poses)
            if key is not None:
                if len(self._prepared) >= PREPARED_REACHES:
                    self._prepared.clear()
                self._prepared[key] = found
        return found

    def __repr__(self) -> str:
        return f"BodySchema({self.body.name!r}, effectors={list(self._effectors)})"
