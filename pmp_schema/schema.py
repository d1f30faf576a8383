"""BodySchema: a body's PMP network, assembled on the fly for the effectors a task needs."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import pinocchio as pin

from pmp_schema.batch import Batch, reach_many
from pmp_schema.errors import InvalidParameterError, InvalidTargetError, UnknownFrameError
from pmp_schema.network import Network, assemble
from pmp_schema.network.fields import (
    JointRange,
    PointAttractor,
    Posture,
    TorqueField,
    VirtualTrajectory,
    as_point,
)
from pmp_schema.network.links import Stiffness
from pmp_schema.network.orientation import Orientation
from pmp_schema.network.relaxation import relax
from pmp_schema.network.rollout import Rollout
from pmp_schema.network.settings import RelaxationSettings
from pmp_schema.robots.body import Body
from pmp_schema.robots.tools import Tool, attach

#: Covert (fast, for feasibility and reasoning) and overt (faithful bell-shaped movement) settings.
COVERT = RelaxationSettings(steps=3, nonlinearity=0.5)
OVERT = RelaxationSettings(steps=100, fade_intrinsic=True)
_MODES = {"covert": COVERT, "overt": OVERT}
#: Fallback relaxations when a covert one misses its target: a finer grid with a pull to mid-range
#: (away from the joint limits, where a far reach from the home posture stalls), then the
#: isotropic spring, whose curved path goes round what blocks the straight one.
_RETRIES = (
    (RelaxationSettings(steps=10), "mid", 1.0),
    (RelaxationSettings(steps=30, stiffness=Stiffness(k=10.0, normalised=False)), "mid", 1.0),
    (OVERT, "start", 0.5),
)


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

    """

    def __init__(
        self,
        body: Body,
        effectors: Sequence[str] | None = None,
        *,
        admittance: Mapping[str, float] | None = None,
        posture_stiffness: float = 0.5,
    ) -> None:
        self.body = body
        self._effectors = tuple(effectors if effectors is not None else body.effectors)
        for e in self._effectors:
            body.frame_id(e)
        self._admittance = dict(admittance or {})
        unknown = [g for g in self._admittance if g not in body.groups]
        if unknown:
            raise InvalidParameterError(f"admittance names unknown joint groups {unknown}; groups: {list(body.groups)}")
        if not np.isfinite(posture_stiffness) or posture_stiffness < 0:
            raise InvalidParameterError(f"posture_stiffness must be >= 0, got {posture_stiffness!r}")
        self.posture_stiffness = float(posture_stiffness)
        self._networks: dict[tuple[str, ...], Any] = {}
        self._bare: dict[str, Body] = {}
        self._default_fields: list[TorqueField] = [JointRange()]
        self.network = self.network_for(self._effectors)

    @property
    def effectors(self) -> tuple[str, ...]:
        """The effectors goals may couple to."""
        return self._effectors

    def network_for(self, effectors: Sequence[str]) -> Network:
        """The network coupling just these effectors (assembled once, then cached)."""
        key = tuple(effectors)
        for e in key:
            if e not in self._effectors:
                raise UnknownFrameError(e, self._effectors)
        if key not in self._networks:
            net = assemble(self.body.model, key, groups=self.body.groups)
            # an admittance for a group outside this network's chains does not apply to it
            adm = {u: a for u, a in self._admittance.items() if u in net.joint_units}
            self._networks[key] = assemble(self.body.model, key, groups=self.body.groups, admittance=adm) if adm \
                else net
        return self._networks[key]

    def attach_tool(self, effector: str, item: Tool, *, grip: pin.SE3 | None = None) -> str:
        """Extend the body with a tool held at ``effector``; goals can then couple to its tip.

        Re-assembles the network: the tip becomes an effector whose Jacobian link includes the
        tool's offset (it is a frame carried by the hand's joint).

        Returns:
            The tip effector's name, ``<effector>_<tool>_tip``.

        """
        if effector not in self._effectors:
            raise UnknownFrameError(effector, self._effectors)
        body, tip = attach(self.body, effector, item, grip=grip)
        self._bare.setdefault(tip, self.body)
        self._rebuild(body, (*self._effectors, tip))
        return tip

    def detach_tool(self, tip: str) -> None:
        """Remove a tool attached with :meth:`attach_tool`, restoring the body as it was before it."""
        if tip not in self._bare:
            raise UnknownFrameError(tip, list(self._bare))
        body = self._bare.pop(tip)
        self._rebuild(body, tuple(e for e in self._effectors if body.model.existFrame(e)))

    def _rebuild(self, body: Body, effectors: tuple[str, ...]) -> None:
        self.body = body
        self._effectors = effectors
        self._networks = {}
        self.network = self.network_for(self._effectors)

    def forward(self, q: object) -> dict[str, np.ndarray]:
        """Every effector's position at q (m): the forward model without motion."""
        arr = self.body.check_configuration(q)
        model, data = self.body.model, self.body.data
        pin.framesForwardKinematics(model, data, arr)
        return {e: np.array(data.oMf[self.body.frame_id(e)].translation) for e in self._effectors}

    def _start(self, q0: object | None) -> np.ndarray:
        return self.body.neutral() if q0 is None else self.body.check_configuration(q0)

    def _fields(self, fields: Sequence[object], start: np.ndarray) -> list[TorqueField]:
        defaults = list(self._default_fields)
        if self.posture_stiffness > 0:
            defaults.append(Posture(start, stiffness=self.posture_stiffness))
        if not fields:
            return defaults
        for f in fields:
            if not isinstance(f, TorqueField | Orientation):
                raise InvalidParameterError(f"fields must be force fields (pmp.fields), got {f!r}")
            if isinstance(f, Orientation) and f.effector not in self._effectors:
                raise UnknownFrameError(f.effector, self._effectors)
        out = [f for f in fields if isinstance(f, TorqueField)]
        out += [d for d in defaults if not any(isinstance(f, type(d)) for f in out)]
        return out

    def _checked_targets(self, targets: Mapping[str, object], what: str) -> dict[str, object]:
        if not isinstance(targets, Mapping) or not targets:
            raise InvalidTargetError(f"{what} must be a non-empty mapping effector -> goal, got {targets!r}")
        for e in targets:
            if e not in self._effectors:
                raise UnknownFrameError(str(e), [*self._effectors, *(f.name for f in self.body.model.frames)])
        return dict(targets)

    def reach(
        self,
        targets: Mapping[str, object],
        q0: object | None = None,
        duration: float = 1.0,
        fields: Sequence[TorqueField] = (),
        *,
        mode: str = "covert",
        settings: RelaxationSettings | None = None,
        retries: int = 3,
    ) -> Rollout:
        """Reach point targets with one or several effectors at once.

        Args:
            targets: effector -> target position in the root frame (m).
            q0: start configuration (default: the body's home posture).
            duration: movement time T (s); the rollout ends at T.
            fields: torque fields superposed on the goals (posture and joint range are added unless
                given).
            mode: "covert" (default): a few TBG steps, fast, for feasibility and reasoning; "overt":
                100 samples of the straight, bell-shaped minimum-jerk movement, for execution and
                pictures. Both end at ``duration`` and reach the same targets.
            settings: integration settings, overriding ``mode``.
            retries: up to 3 relaxations with other settings when a target is missed: a finer grid
                with a pull to mid-range, the isotropic spring, the overt grid; every one starts at
                q0, so the rollout stays one movement, and the closest one is returned.

        Returns:
            The rollout; ``reached=False`` with the residual when a target is out of reach.

        """
        goals = [PointAttractor(e, as_point(p, what=f"target of {e!r}")) for e, p in self._checked_targets(
            targets, "targets").items()]
        if mode not in _MODES:
            raise InvalidParameterError(f"mode must be 'covert' or 'overt', got {mode!r}")
        return self._relax(goals, q0, duration, fields, settings or _MODES[mode], retries)

    def reach_many(self, targets: object, q0: object | None = None, duration: float = 1.0,
                   fields: Sequence[TorqueField] = (), *, mode: str = "covert", rollouts: bool = False) -> Batch:
        """Reach N targets (an (N, 3) array, or effector -> (N, 3) arrays): see :func:`pmp_schema.batch.reach_many`."""
        return reach_many(self, targets, q0, duration, fields, mode=mode, rollouts=rollouts)

    def follow(
        self,
        paths: Mapping[str, np.ndarray | Callable[[float], object]],
        q0: object | None = None,
        duration: float = 2.0,
        fields: Sequence[TorqueField] = (),
        *,
        settings: RelaxationSettings | None = None,
    ) -> Rollout:
        """Follow moving attractors: each effector is pulled along its path over ``duration``.

        Args:
            paths: effector -> an (N, 3) array of points (m), traversed at uniform speed, or a function
                of time t in [0, duration] (s) returning a position (m).
            q0: start configuration (default: the body's home posture).
            duration: time to traverse the paths (s).
            fields: torque fields superposed on the goals.
            settings: integration settings; default one sample per 10 ms, a stiff tracking spring.

        """
        checked = self._checked_targets(paths, "paths")
        goals = [VirtualTrajectory(e, p, duration) for e, p in checked.items()]
        steps = max(10, int(round(duration / 0.01)))
        st = settings or RelaxationSettings(steps=steps, tracking_rate=500.0)
        return self._relax(goals, q0, duration, fields, st, retries=0)

    def _relax(
        self, goals: list[Any], q0: object | None, duration: float, fields: Sequence[TorqueField],
        settings: RelaxationSettings, retries: int,
    ) -> Rollout:
        if not np.isfinite(duration) or duration <= 0:
            raise InvalidParameterError(f"duration must be a positive number of seconds, got {duration!r}")
        start = self._start(q0)
        net = self.network_for([g.effector for g in goals])
        all_fields = self._fields(fields, start)
        goals = goals + [f for f in fields if isinstance(f, Orientation)]
        best = relax(net, goals, start, duration=duration, fields=all_fields, settings=settings)
        attempts = 1
        for base, reference, pull in _RETRIES[:retries]:
            if best.reached:
                break
            attempts += 1
            st = replace(base, tolerance=settings.tolerance, steps=max(base.steps, settings.steps))
            posture = Posture(None if reference == "mid" else start, stiffness=pull)
            fl = [f for f in all_fields if not isinstance(f, Posture)] + [posture]
            r = relax(net, goals, start, duration=duration, fields=fl, settings=st)
            if r.residual < best.residual:
                best = r
        if attempts > 1:
            best = replace(best, attempts=attempts)
        return best

    def __repr__(self) -> str:
        return f"BodySchema({self.body.name!r}, effectors={list(self._effectors)})"
