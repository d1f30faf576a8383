"""A robot's body: its Pinocchio model, joint groups, limits and effector frames."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from pmp_schema.errors import InvalidConfigurationError, UnknownFrameError, UnknownJointError
from pmp_schema.network.contributions.volume import Volume
from pmp_schema.pinocchio_data import thread_data
from pmp_schema.robots import collision_pairs, collision_spheres, discovery, sampling, sphere_slack
from pmp_schema.robots.collision_check import SphereBounds, movement_distance
from pmp_schema.robots.collision_pairs import CollisionPairs
from pmp_schema.robots.collisions import Clearance, Collider, Contact


@dataclass
class Body:
    """A kinematic body with named joint groups and effector frames.

    The model holds only the joints that move (locked joints are baked into it), every one with
    ``nq == nv == 1``, so that ``q`` indexes joints one to one.

    Attributes:
        name: a label for messages and pictures.
        model: the Pinocchio model (locked joints removed).
        visual_loader: builds the visual geometry on first use of :attr:`visual_model` (meshes are
            slow to load and only pictures need them); ``None`` for a body without visuals.
        groups: joint group name -> joint names, in model order (e.g. "waist", "right_arm").
        effectors: frame names offered as end effectors.
        home: the default posture (rad or m per joint), inside the limits.
        grips: effector -> placement of a held tool's grip frame in the effector frame.
        continuous: joints that the URDF declares continuous and that move here as revolute joints
            over a bounded range (see :mod:`pmp_schema.robots.continuous`); their limits are in
            ``lower`` and ``upper`` like any other joint's.
        locked: joint name -> why it is baked into the model at a fixed value ("finger", "head",
            "wheel", "base", "no range", "inverted limits", "requested").
        collision_loader: builds the collision geometry (the URDF's collision elements) on first use
            of :attr:`collision_model`; ``None`` for a body without a description to read them from.
        source: the URDF the body was loaded from (its SRDF and content key the collision pairs), or None.

    """

    name: str
    model: pin.Model
    visual_loader: Callable[[], pin.GeometryModel] | None = field(default=None, repr=False)
    groups: dict[str, tuple[str, ...]] = field(default_factory=dict)
    effectors: tuple[str, ...] = ()
    home: np.ndarray | None = None
    grips: dict[str, pin.SE3] = field(default_factory=dict)
    continuous: tuple[str, ...] = ()
    locked: dict[str, str] = field(default_factory=dict)
    collision_loader: Callable[[], pin.GeometryModel] | None = field(default=None, repr=False)
    source: Path | None = field(default=None, repr=False)

    @property
    def data(self) -> pin.Data:
        """This thread's Pinocchio data of the model (forward kinematics from several threads never mix)."""
        return thread_data(self.model)

    def __post_init__(self) -> None:
        bad = [self.model.names[j] for j in range(1, self.model.njoints) if self.model.joints[j].nq != 1]
        if bad or self.model.nq != self.model.nv:
            raise InvalidConfigurationError(
                f"body {self.name!r}: joints {bad} are not 1-DoF (nq != nv); lock them when loading"
            )
        self._visual_model: pin.GeometryModel | None = None
        self._collision_model: pin.GeometryModel | None = None
        self._collision_pairs: CollisionPairs | None = None
        self._collider: Collider | None = None
        self._volume: Volume | None = None
        self.joint_names: tuple[str, ...] = tuple(self.model.names[1:])
        self.lower = np.array(self.model.lowerPositionLimit, dtype=float)
        self.upper = np.array(self.model.upperPositionLimit, dtype=float)
        with np.errstate(over="ignore", invalid="ignore"):  # a span that overflows is refused, not warned of
            unbounded = ~np.isfinite(self.upper - self.lower) | (self.upper <= self.lower)
        if np.any(unbounded):
            names = [n for n, u in zip(self.joint_names, unbounded, strict=True) if u]
            raise InvalidConfigurationError(f"body {self.name!r}: joints {names} have no finite limits")
        for group, joints in self.groups.items():
            for joint in joints:
                if joint not in self.joint_names:
                    raise UnknownJointError(f"{group}/{joint}", self.joint_names)
        self._candidates: list[str] | None = None
        for frame in self.effectors:
            self.frame_id(frame)
        for joint in self.continuous:
            if joint not in self.joint_names:
                raise UnknownJointError(f"continuous/{joint}", self.joint_names)
        if self.home is None:
            self.home = np.clip(pin.neutral(self.model), self.lower, self.upper)
            outside = pin.neutral(self.model) != self.home
            self.home[outside] = 0.5 * (self.lower + self.upper)[outside]
        self.home = np.asarray(self.home, dtype=float)
        self.check_configuration(self.home)

    @property
    def visual_model(self) -> pin.GeometryModel | None:
        """Visual geometry (meshes), loaded on first use; ``None`` for a body without visuals."""
        if self._visual_model is None and self.visual_loader is not None:
            self._visual_model = self.visual_loader()
        return self._visual_model

    @property
    def collision_model(self) -> pin.GeometryModel | None:
        """Collision geometry (the URDF's collision elements), loaded on first use; ``None`` without a loader."""
        if self._collision_model is None and self.collision_loader is not None:
            self._collision_model = self.collision_loader()
        return self._collision_model

    @property
    def collision_pairs(self) -> CollisionPairs | None:
        """The pairs checked for self-collision and those left out (SRDF, sampling); None without geometry.

        Computed on first use (seeded sampling, cached on disk: see :mod:`pmp_schema.robots.collision_pairs`).
        """
        if self._collision_pairs is None and self.collision_model is not None:
            self._collision_pairs = collision_pairs.compute(self, self.collision_model)
        return self._collision_pairs

    @property
    def collider(self) -> Collider | None:
        """Exact queries (coal) on the active collision pairs; None for a body without collision geometry."""
        if self._collider is None and self.collision_pairs is not None:
            self._collider = Collider(self.model, self.collision_model, self.collision_pairs.active)
        return self._collider

    @property
    def volume(self) -> Volume | None:
        """Spheres fitted to the collision geometry, with the exact check of a movement; None without geometry.

        What the collision fields of its schema's networks read (:mod:`pmp_schema.robots.collision_spheres`),
        with each pair's measured slack (:mod:`pmp_schema.robots.sphere_slack`).
        """
        if self._volume is None and self.collider is not None and self.collision_model.ngeoms > 0:
            collider, bounds = self.collider, []

            def check(qs: np.ndarray, obstacles: tuple, self_collision: bool = True, within: float = 0.0) -> float:
                return movement_distance(collider, qs, obstacles, self_collision=self_collision, bounds=bounds[0],
                                         within=within)

            volume = collision_spheres.volume(self.model, self.collision_model, self.collision_pairs.active, check)
            calibration = sphere_slack.Calibration(self, volume, collider)
            self._volume = dataclasses.replace(volume, slack=calibration.table(), slack_at=calibration.at)
            bounds.append(SphereBounds(self.model, self._volume, collider))
        return self._volume

    def self_collisions(self, q: object) -> list[Contact]:
        """The link pairs in collision at q, deepest first (empty for a body without collision geometry)."""
        arr = self.check_configuration(q)
        return [] if self.collider is None else self.collider.contacts(arr)

    def distances(self, q: object) -> list[Clearance]:
        """Signed distance (m) and witness points of every active pair at q, nearest first."""
        arr = self.check_configuration(q)
        return [] if self.collider is None else self.collider.clearances(arr)

    @property
    def nq(self) -> int:
        """Number of joints that move."""
        return int(self.model.nq)

    def neutral(self) -> np.ndarray:
        """The default posture (a copy), inside the joint limits."""
        assert self.home is not None
        return self.home.copy()

    def frame_id(self, frame: str) -> int:
        """Pinocchio frame index of ``frame``.

        Raises:
            UnknownFrameError: the body has no frame of that name (the message names the closest).

        """
        if not isinstance(frame, str) or not self.model.existFrame(frame):
            candidates = self.effector_candidates()
            others = [f.name for f in self.model.frames[1:] if f.type != pin.FrameType.JOINT]
            err = UnknownFrameError(str(frame), [*candidates, *others])
            err.args = (f"{err.args[0]}; effector candidates: {', '.join(candidates[:6]) or 'none'}",)
            raise err
        return int(self.model.getFrameId(frame))

    def effector_candidates(self) -> list[str]:
        """Frames that could serve as effectors, best first.

        Leaf frames carried by a moving joint, ranked by the number of joints that move them, then
        without sensor words (camera, imu, ...), then by effector words (tcp, tool, ee, gripper,
        hand, ...); finger frames are left out.
        """
        if self._candidates is None:
            self._candidates = discovery.effector_candidates(self.model)
        return list(self._candidates)

    def joint_indices(self, joints: Sequence[str]) -> np.ndarray:
        """Indices in ``q`` of the named joints."""
        out = []
        for joint in joints:
            if joint not in self.joint_names:
                raise UnknownJointError(joint, self.joint_names)
            out.append(self.joint_names.index(joint))
        return np.array(out, dtype=int)

    def check_configuration(self, q: object, *, tol: float = 1e-9) -> np.ndarray:
        """Validate a joint configuration and return it as a float array.

        Raises:
            InvalidConfigurationError: wrong size, not finite, or outside the joint limits.

        """
        arr = np.asarray(q, dtype=float)
        if arr.shape != (self.nq,):
            raise InvalidConfigurationError(f"q must have shape ({self.nq},), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise InvalidConfigurationError(f"q must be finite, got {arr}")
        low = arr < self.lower - tol
        high = arr > self.upper + tol
        if np.any(low | high):
            i = int(np.flatnonzero(low | high)[0])
            raise InvalidConfigurationError(
                f"q[{i}] ({self.joint_names[i]}) = {arr[i]:.6g} is outside its limits "
                f"[{self.lower[i]:.6g}, {self.upper[i]:.6g}]"
            )
        return arr

    def frame_position(self, q: object, frame: str) -> np.ndarray:
        """Position of ``frame`` in the root frame at configuration ``q`` (m)."""
        fid = self.frame_id(frame)
        arr = self.check_configuration(q)
        pin.framesForwardKinematics(self.model, self.data, arr)
        return np.array(self.data.oMf[fid].translation)

    def frame_placement(self, q: object, frame: str) -> pin.SE3:
        """Placement (rotation and position) of ``frame`` in the root frame at ``q``."""
        fid = self.frame_id(frame)
        arr = self.check_configuration(q)
        pin.framesForwardKinematics(self.model, self.data, arr)
        return pin.SE3(self.data.oMf[fid])

    def random_configuration(self, rng: np.random.Generator, *, joints: Sequence[str] | None = None,
                             collision_free: bool = False) -> np.ndarray:
        """A configuration uniform inside the limits on ``joints`` (all if None), home elsewhere.

        With ``collision_free``, drawn again until no checked pair of links that the drawn joints move
        against each other is in collision (:func:`~pmp_schema.robots.sampling.collision_free`, which
        also counts the draws); a body without collision geometry takes the first draw.

        Raises:
            InvalidConfigurationError: no collision-free draw in 10000.

        """
        idx = np.arange(self.nq) if joints is None else self.joint_indices(joints)
        if collision_free and self.collider is not None:
            return sampling.collision_free(self, self.collider, rng, idx).q
        q = self.neutral()
        q[idx] = rng.uniform(self.lower[idx], self.upper[idx])
        return q

    def group_joints(self, groups: Sequence[str]) -> tuple[str, ...]:
        """Joint names of the given groups, in model order."""
        names: set[str] = set()
        for g in groups:
            if g not in self.groups:
                raise UnknownJointError(g, self.groups)
            names.update(self.groups[g])
        return tuple(n for n in self.joint_names if n in names)

    def with_groups(self, groups: Mapping[str, Sequence[str]]) -> Body:
        """A copy of this body with other joint groups (same model)."""
        return dataclasses.replace(self, groups={k: tuple(v) for k, v in groups.items()}, home=self.neutral(),
                                   grips=dict(self.grips), locked=dict(self.locked))

    def __repr__(self) -> str:
        groups = ", ".join(f"{k}({len(v)})" for k, v in self.groups.items())
        text = f"Body({self.name!r}, nq={self.nq}, groups=[{groups}], effectors={list(self.effectors)}"
        if self.continuous:
            text += f", continuous={list(self.continuous)}"
        if self.locked:
            by_role: dict[str, list[str]] = {}
            for joint, role in self.locked.items():
                by_role.setdefault(role, []).append(joint)
            shown = [f"{role}: {_names(joints)}" for role, joints in by_role.items()]
            text += ", locked={" + "; ".join(shown) + "}"
        return text + ")"


def _names(joints: list[str], most: int = 4) -> str:
    head = ", ".join(joints[:most])
    return head if len(joints) <= most else f"{head}, ... ({len(joints)} joints)"
