"""The contribution protocol: what a goal, field or constraint supplies to a relaxation.

Every goal, force field and constraint of the body schema is a :class:`Contribution`. Before a
relaxation the engine binds each one to the network (:meth:`Contribution.bind`) and gets back a
:class:`BoundContribution`: some task rows (an elastic pull on an effector frame, timed by the TBG), a joint
torque (linear in q, or called at every sample), hard rows (obstacle contacts), and admittance limits
(joint range stops, joint speed). The engine folds the supplies; it never asks what class a
contribution is, so a new field is one new class anywhere, with a ``bind`` method.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from pmp_schema.errors import UnknownFrameError
from pmp_schema.network.rotations import POSITION

if TYPE_CHECKING:
    from pmp_schema.network.contributions.volume import Items

#: Frame name -> index per model: a name lookup walks every frame, and every relaxation binds its goals by name.
_FRAME_IDS: dict[tuple[int, str], tuple[pin.Model, int]] = {}


class FieldContext:
    """What a field may read at one sample (one object per relaxation, updated per sample).

    Attributes:
        q: the configuration (rad).
        t: time (s).
        model: the Pinocchio model; ``data`` holds the joint Jacobians at ``q`` and the placements
            of every frame the supplies named in ``frames``.
        data: the Pinocchio data of this relaxation (one per relaxation and thread).
        lower: joint lower limits (rad).
        upper: joint upper limits (rad).
        columns: indices of the joints the network moves.
        effectors: the network's effector frames.

    """

    __slots__ = ("_volume", "columns", "data", "effectors", "lower", "model", "q", "t", "upper")

    def __init__(
        self, q: np.ndarray, t: float, model: pin.Model, data: pin.Data, lower: np.ndarray, upper: np.ndarray,
        columns: np.ndarray, effectors: tuple[str, ...] = (), volume: Callable[[], object] | None = None,
    ) -> None:
        self.q, self.t, self.model, self.data = q, t, model, data
        self.lower, self.upper, self.columns, self.effectors = lower, upper, columns, effectors
        self._volume = volume

    @property
    def volume(self) -> object | None:
        """The body's volume (:class:`~pmp_schema.network.contributions.volume.Volume`), built on first use.

        None for a network without collision geometry. ``data`` holds the joint placements and Jacobians.
        """
        return None if self._volume is None else self._volume()

    def frame_id(self, name: str) -> int:
        """The Pinocchio index of a frame, or :class:`UnknownFrameError` naming the closest frames."""
        key = (id(self.model), name) if isinstance(name, str) else None
        hit = _FRAME_IDS.get(key) if key is not None else None
        if hit is not None and hit[0] is self.model:  # a frame's index never changes once it exists
            return hit[1]
        if key is None or not self.model.existFrame(name):
            raise UnknownFrameError(name, [f.name for f in self.model.frames])
        if len(_FRAME_IDS) > 1024:
            _FRAME_IDS.clear()
        index = _FRAME_IDS[key] = (self.model, int(self.model.getFrameId(name)))
        return index[1]

    def position(self, frame: int) -> np.ndarray:
        """Position of a frame named in the supply's ``frames`` (m), at the current sample."""
        return self.data.oMf[frame].translation

    def jacobian(self, frame: int) -> np.ndarray:
        """The 6 x nq frame Jacobian (LOCAL_WORLD_ALIGNED: linear rows, then angular) at the current sample."""
        # reshaped: Pinocchio returns a one-joint model's Jacobian as a flat 6-vector
        return pin.getFrameJacobian(self.model, self.data, frame, pin.LOCAL_WORLD_ALIGNED).reshape(6, self.model.nq)


@dataclass(frozen=True)
class Task:
    """Three task rows on one frame: an elastic pull through its position or angular Jacobian.

    Attributes:
        effector: the effector (an effector unit of the network) the rows belong to.
        frame: its Pinocchio frame index.
        angular: rows from the angular part of the frame Jacobian (a wrist pose) instead of the linear.
        weight: scale of the rows and of their error (m per unit error; 1 for positions, the lever
            length in m/rad for an orientation).
        target: a fixed target position (m): the common case, evaluated without calling Python code.
        error: otherwise, ``error(t, position, rotation)`` -> the unweighted error (m or rad) at time t.
        reference: for a position task, ``reference(t)`` -> the attractor position (m), recorded in
            the rollout's ``target``.
        tolerance: final error (m or rad) below which the task counts as done; None for the
            relaxation's (``position_tolerance`` or ``angle_tolerance``).
        goal_kind: for an angular task with a fixed goal, ``ROTATION``
            or ``AXIS`` of :mod:`~pmp_schema.network.rotations` (its error is then computed without
            calling Python code, by :func:`~pmp_schema.network.rotations.goal_error_into`); else
            POSITION.
        goal: the (3, 3) goal of that kind: the target rotation, or rows (axis, direction, 0).
        path: for a moving attractor along points, the (N, 3) points (m), traversed at uniform speed
            over ``path_duration`` (s) (:func:`pmp_schema.network.paths.point_at_into`; its error
            is then computed without calling Python code).
        path_duration: see ``path``.

    """

    effector: str
    frame: int
    angular: bool = False
    weight: float = 1.0
    target: np.ndarray | None = None
    error: Callable[[float, np.ndarray, np.ndarray], np.ndarray] | None = None
    reference: Callable[[float], np.ndarray] | None = None
    tolerance: float | None = None
    goal_kind: int = POSITION
    goal: np.ndarray | None = None
    path: np.ndarray | None = None
    path_duration: float = 1.0


Contacts = Callable[[FieldContext, np.ndarray], tuple[np.ndarray, np.ndarray] | None]


@dataclass(frozen=True)
class BoundContribution:
    """What one contribution supplies to a relaxation (all parts optional).

    Attributes:
        tasks: task rows (goals).
        linear: (b, k) of an intrinsic torque tau = b - k q (N m), folded into the step.
        torque: an intrinsic torque called at every sample, ``torque(ctx)`` -> (nq,) (N m).
        contacts: hard rows, ``contacts(ctx, dq)`` -> (C, d) for the points a step dq would bring
            where they must not go: the step then moves C dq = d exactly (m).
        frames: frames whose placements ``torque`` and ``contacts`` read from ``ctx.data``.
        stops: joints stop at their limits (with admittance 0 for the rest of the step).
        speed: the largest joint speeds (rad/s, one per joint): a step that is faster has the
            network's admittance lowered uniformly; it also turns off the terminal hold, which
            moves in no time.
        volume: the same ``torque`` and ``contacts`` as arrays of spheres and items
            (:class:`~pmp_schema.network.contributions.volume.Items`), which the compiled loop
            evaluates without calling Python; None for a field that is Python only.

    """

    tasks: tuple[Task, ...] = ()
    linear: tuple[np.ndarray, np.ndarray] | None = None
    torque: Callable[[FieldContext], np.ndarray] | None = None
    contacts: Contacts | None = None
    frames: tuple[int, ...] = ()
    stops: bool = False
    speed: np.ndarray | None = None
    volume: Items | None = None


def linear_torque(b: np.ndarray, k: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The intrinsic torque b - k q (N m) of linear fields at q (one configuration, or one per row).

    The compiled step computes it joint by joint in its loop
    (:func:`~pmp_schema.network.engine.kernels.limited_step`); the tests compare the two steps.
    """
    return b - k * q


class Contribution:
    """Base of every goal, force field and constraint of the body schema."""

    def bind(self, ctx: FieldContext) -> BoundContribution:
        """What this contribution supplies to a relaxation of the network that ``ctx`` describes.

        Called once per relaxation, with ``ctx.q`` the start configuration. Names (frames, joints)
        are checked here, so that a bad one is a clear error before anything is computed.
        """
        raise NotImplementedError(f"{type(self).__name__} must define bind()")


class TorqueField(Contribution):
    """Base of the fields that add a joint torque (N m) at the current posture.

    A subclass defines :meth:`torque` (called at every sample) and, if its torque is linear in q,
    :meth:`linear` (then summed once per relaxation instead).
    """

    @property
    def is_null(self) -> bool:
        """True when the field adds no torque anywhere (the relaxation then skips it)."""
        return False

    def linear(self, ctx: FieldContext) -> tuple[np.ndarray, np.ndarray] | None:
        """(b, k) when the torque is b - k * q with constant b and diagonal k, else None."""
        return None

    def torque(self, ctx: FieldContext) -> np.ndarray:
        """Torque on every body joint (N m), shape (nq,)."""
        raise NotImplementedError(f"{type(self).__name__} must define torque()")

    def bind(self, ctx: FieldContext) -> BoundContribution:
        """A linear torque if the field declares one, else a torque called at every sample."""
        if self.is_null:
            return BoundContribution()
        lin = self.linear(ctx)
        return BoundContribution(linear=lin) if lin is not None else BoundContribution(torque=self.torque)
