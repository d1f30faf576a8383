"""A body's kinematics compiled into arrays, for compiled code that must not call back into Python.

Pinocchio stays the source of the model and the reference: :func:`compile_kinematics` reads the
joint placements, joint axes and frame placements of a ``pin.Model`` into a
:class:`KinematicProgram`, whose compiled kernels (:mod:`pmp_schema.network.kinematics_kernels`)
give the same forward kinematics and frame Jacobians. It covers 1-DoF revolute and prismatic joints
about any axis (Pinocchio's RX/RY/RZ, PX/PY/PZ and the unaligned ones); a model with any other joint
is flagged ``supported=False`` (with one warning) and the program then computes through Pinocchio.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pmp_schema.errors import InvalidConfigurationError, UnknownFrameError
from pmp_schema.network.kinematics_kernels import (
    FIXED,
    PRISMATIC,
    REVOLUTE,
    kinematics,
)

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_warned: set[tuple[str, ...]] = set()


def _joint_code(joint: pin.JointModel) -> tuple[int, tuple[float, float, float]] | None:
    """(type code, unit axis) of a joint the kernels cover, None for any other."""
    name = joint.shortname()
    if name in ("JointModelRX", "JointModelRY", "JointModelRZ"):
        return REVOLUTE, _AXES[name[-1]]
    if name in ("JointModelPX", "JointModelPY", "JointModelPZ"):
        return PRISMATIC, _AXES[name[-1]]
    if name in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        axis = np.asarray(joint.extract().axis, dtype=float)
        code = REVOLUTE if "Revolute" in name else PRISMATIC
        return code, tuple(axis / np.linalg.norm(axis))
    return None


@dataclass
class KinematicWorkspace:
    """Arrays that one evaluation of a program writes into, allocated once for a set of frames.

    Attributes:
        frames: Pinocchio frame ids, in the order of the frame arrays.
        joints: the joints that carry those frames (their supports, ascending, root excluded): only
            these are placed, the other rows of the joint arrays stay as allocated.
        joint_rotation: (njoints, 3, 3) joint orientations in the root frame.
        joint_translation: (njoints, 3) joint origins in the root frame (m).
        frame_rotation: (nframes, 3, 3) the frames' orientations.
        frame_translation: (nframes, 3) the frames' origins (m).
        jacobian: (nframes, 6, nv) LOCAL_WORLD_ALIGNED frame Jacobians, position rows then rotation rows.

    """

    frames: np.ndarray
    joints: np.ndarray
    joint_rotation: np.ndarray
    joint_translation: np.ndarray
    frame_rotation: np.ndarray
    frame_translation: np.ndarray
    jacobian: np.ndarray


@dataclass(frozen=True)
class KinematicProgram:
    """The arrays of a compiled kinematic model (joint 0 is the root; frames are Pinocchio's).

    Attributes:
        model: the Pinocchio model it was compiled from (the reference, and the fallback).
        supported: every joint is one the kernels cover; otherwise evaluation goes through Pinocchio.
        unsupported: names of the joints the kernels do not cover, with their Pinocchio types.
        parents: (njoints,) parent joint index.
        types: (njoints,) FIXED, REVOLUTE or PRISMATIC.
        axes: (njoints, 3) unit joint axes in the joint frame.
        joint_rotation, joint_translation: (njoints, 3, 3), (njoints, 3) joint placements in the parent (m).
        idx_q, idx_v: (njoints,) index of each joint's coordinate in q and in the velocity.
        frame_joint: (nframes,) the joint that carries each frame.
        frame_rotation, frame_translation: (nframes, 3, 3), (nframes, 3) frame placements in that joint (m).

    """

    model: pin.Model
    supported: bool
    unsupported: tuple[str, ...]
    parents: np.ndarray
    types: np.ndarray
    axes: np.ndarray
    joint_rotation: np.ndarray
    joint_translation: np.ndarray
    idx_q: np.ndarray
    idx_v: np.ndarray
    frame_joint: np.ndarray
    frame_rotation: np.ndarray
    frame_translation: np.ndarray

    @property
    def arrays(self) -> tuple[np.ndarray, ...]:
        """The arrays the kernels take first, in the order of :func:`kinematics_kernels.kinematics`.

        parents, types, axes, joint_rotation, joint_translation, idx_q, idx_v, frame_joint,
        frame_rotation, frame_translation.
        """
        return (self.parents, self.types, self.axes, self.joint_rotation, self.joint_translation, self.idx_q,
                self.idx_v, self.frame_joint, self.frame_rotation, self.frame_translation)

    @property
    def njoints(self) -> int:
        """Number of joints, the root included."""
        return int(self.parents.shape[0])

    def frame_ids(self, frames: Sequence[str | int]) -> np.ndarray:
        """Pinocchio frame ids of frames given by name or id."""
        out = []
        for f in frames:
            if isinstance(f, str):
                if not self.model.existFrame(f):
                    raise UnknownFrameError(f, [fr.name for fr in self.model.frames])
                out.append(self.model.getFrameId(f))
            elif isinstance(f, int | np.integer) and 0 <= int(f) < self.model.nframes:
                out.append(int(f))
            else:
                raise UnknownFrameError(str(f), [fr.name for fr in self.model.frames])
        return np.array(out, dtype=np.int64)

    def workspace(self, frames: Sequence[str | int]) -> KinematicWorkspace:
        """Arrays for evaluating this program at the given frames (names or Pinocchio ids)."""
        ids = self.frame_ids(frames)
        n, m = self.njoints, len(ids)
        return KinematicWorkspace(ids, self.support(ids), np.zeros((n, 3, 3)), np.zeros((n, 3)), np.zeros((m, 3, 3)),
                                  np.zeros((m, 3)), np.zeros((m, 6, self.model.nv)))

    def support(self, frames: np.ndarray) -> np.ndarray:
        """The joints between the root and the given frames (ids), ascending, the root excluded."""
        joints: set[int] = set()
        for f in frames:
            j = int(self.frame_joint[f])
            while j > 0 and j not in joints:
                joints.add(j)
                j = int(self.parents[j])
        return np.array(sorted(joints), dtype=np.int64)

    def evaluate(self, q: np.ndarray, ws: KinematicWorkspace, *, jacobians: bool = True) -> KinematicWorkspace:
        """Forward kinematics of every joint and of the workspace's frames at q, and their Jacobians.

        Args:
            q: configuration (nq,), rad or m per coordinate.
            ws: the arrays to write into (see :meth:`workspace`).
            jacobians: also compute the frame Jacobians.

        Returns:
            ``ws``, filled (of the joints, only those carrying its frames).

        """
        q = np.ascontiguousarray(q, dtype=float)
        if q.shape != (self.model.nq,):
            raise InvalidConfigurationError(f"q must have shape ({self.model.nq},), got {q.shape}")
        if not self.supported:
            return self._evaluate_pinocchio(q, ws, jacobians)
        kinematics(*self.arrays, ws.joints, ws.frames, q, ws.joint_rotation, ws.joint_translation, ws.frame_rotation,
                   ws.frame_translation, ws.jacobian, jacobians)
        return ws

    def _evaluate_pinocchio(self, q: np.ndarray, ws: KinematicWorkspace, jacobians: bool) -> KinematicWorkspace:
        model = self.model
        data = model.createData()
        if jacobians:
            pin.computeJointJacobians(model, data, q)
        else:
            pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        for j in range(model.njoints):
            ws.joint_rotation[j] = data.oMi[j].rotation
            ws.joint_translation[j] = data.oMi[j].translation
        for k, f in enumerate(ws.frames.tolist()):
            ws.frame_rotation[k] = data.oMf[f].rotation
            ws.frame_translation[k] = data.oMf[f].translation
            if jacobians:
                ws.jacobian[k] = pin.getFrameJacobian(model, data, f, _LWA)
        return ws


_PROGRAMS: dict[int, tuple[pin.Model, KinematicProgram]] = {}


def program_for(model: pin.Model) -> KinematicProgram:
    """The model's program, compiled on first use and then kept (for the model's lifetime in the cache)."""
    entry = _PROGRAMS.get(id(model))
    if entry is None or entry[0] is not model:
        if len(_PROGRAMS) >= 256:  # bodies come and go in long sessions: the cache must not grow for ever
            _PROGRAMS.clear()
        entry = _PROGRAMS[id(model)] = (model, compile_kinematics(model))  # warns once if it falls back
    return entry[1]


def compile_kinematics(model: pin.Model) -> KinematicProgram:
    """Read a Pinocchio model into the arrays of a :class:`KinematicProgram`.

    A model with a joint the kernels do not cover (free flyer, spherical, planar, helical, mimic,
    unbounded revolute, ...) gives ``supported=False`` and one warning per set of such joints.
    """
    n = model.njoints
    parents = np.zeros(n, dtype=np.int64)
    types = np.full(n, FIXED, dtype=np.int64)
    axes = np.zeros((n, 3))
    idx_q = np.zeros(n, dtype=np.int64)
    idx_v = np.zeros(n, dtype=np.int64)
    rot = np.zeros((n, 3, 3))
    trans = np.zeros((n, 3))
    rot[0] = np.eye(3)
    unsupported = []
    for j in range(1, n):
        jm = model.joints[j]
        parents[j] = model.parents[j]
        rot[j] = model.jointPlacements[j].rotation
        trans[j] = model.jointPlacements[j].translation
        idx_q[j], idx_v[j] = jm.idx_q, jm.idx_v
        code = _joint_code(jm)
        if code is None:
            unsupported.append(f"{model.names[j]} ({jm.shortname()})")
        else:
            types[j], axes[j] = code[0], code[1]
    nf = model.nframes
    frame_joint = np.array([model.frames[f].parentJoint for f in range(nf)], dtype=np.int64)
    frame_rot = np.array([model.frames[f].placement.rotation for f in range(nf)]).reshape(nf, 3, 3)
    frame_trans = np.array([model.frames[f].placement.translation for f in range(nf)]).reshape(nf, 3)
    key = tuple(unsupported)
    if key and key not in _warned:
        _warned.add(key)
        warnings.warn(f"compiled kinematics do not cover joints {list(key)} of model {model.name!r}: "
                      "forward kinematics and Jacobians go through Pinocchio", RuntimeWarning, stacklevel=2)
    return KinematicProgram(model, not unsupported, key, parents, types, axes, rot, trans, idx_q, idx_v,
                            frame_joint, frame_rot, frame_trans)
