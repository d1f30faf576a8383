"""Bodies of the robots that example-robot-data ships, the iCub of the paper first among them."""

from __future__ import annotations

import functools
import importlib.metadata
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from pmp_schema.errors import RobotLoadError, UnknownRobotError
from pmp_schema.robots.body import Body
from pmp_schema.robots.urdf_loader import from_urdf


@functools.cache
def robots_dir() -> Path:
    """The ``share/example-robot-data/robots`` directory of the installed example-robot-data.

    Version 6 ships data only, so the directory is found from the distribution's file list.

    Raises:
        RobotLoadError: example-robot-data is not installed or holds no robots directory.

    """
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise RobotLoadError("example-robot-data is not installed (pip install example-robot-data)") from exc
    for f in dist.files or ():
        parts = f.parts
        for i in range(len(parts) - 2):
            if parts[i : i + 3] == ("share", "example-robot-data", "robots"):
                root = Path(str(dist.locate_file(Path(*parts[: i + 3]))))
                if root.is_dir():
                    return root
    raise RobotLoadError("example-robot-data is installed but has no share/example-robot-data/robots")


@dataclass(frozen=True)
class _Spec:
    urdf: str
    groups: dict[str, tuple[str, ...]]
    effectors: tuple[str, ...]
    locked: tuple[str, ...] = ()
    home: dict[str, float] = field(default_factory=dict)


def _arm(prefix: str, n: int, suffix: str = "") -> tuple[str, ...]:
    return tuple(f"{prefix}{i}{suffix}" for i in range(1, n + 1))


_ICUB_ARM = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_prosup", "wrist_pitch", "wrist_yaw")
_ICUB_LEG = ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")
# Arms forward and elbows bent, the posture from which the paper's reaches start (Fig. 5c).
_ICUB_HOME = {
    **{f"{s}_shoulder_pitch": -0.5 for s in "lr"}, **{f"{s}_shoulder_roll": 0.4 for s in "lr"},
    **{f"{s}_elbow": 0.9 for s in "lr"},
}

def _ur(model: str) -> _Spec:
    """A Universal Robots arm ("ur3", "ur5", "ur10"): six joints, effector tool0, elbow up."""
    return _Spec(
        f"ur_description/urdf/{model}_robot.urdf",
        {"arm": ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                 "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")},
        ("tool0", "ee_link"),
        home={"shoulder_lift_joint": -1.2, "elbow_joint": 1.2},
    )


_SPECS: dict[str, _Spec] = {
    "panda": _Spec(
        "panda_description/urdf/panda.urdf", {"arm": _arm("panda_joint", 7)}, ("panda_hand_tcp", "panda_hand"),
        locked=("panda_finger_joint1", "panda_finger_joint2"),
        home={"panda_joint4": -1.5, "panda_joint6": 1.5},
    ),
    **{name: _ur(model) for name, model in (("ur", "ur5"), ("ur3", "ur3"), ("ur5", "ur5"), ("ur10", "ur10"))},
    "talos": _Spec(
        "talos_data/robots/talos_reduced.urdf",
        {"torso": ("torso_1_joint", "torso_2_joint"), "left_arm": _arm("arm_left_", 7, "_joint"),
         "right_arm": _arm("arm_right_", 7, "_joint")},
        ("gripper_left_base_link", "gripper_right_base_link"),
        locked=(*_arm("leg_left_", 6, "_joint"), *_arm("leg_right_", 6, "_joint"),
                "gripper_left_joint", "gripper_right_joint", "head_1_joint", "head_2_joint"),
        home={"arm_left_4_joint": -1.0, "arm_right_4_joint": -1.0},
    ),
}


def _load(name: str, spec: _Spec) -> Body:
    root = robots_dir()
    return from_urdf(
        root / spec.urdf, package_dirs=[root.parent.parent, root.parent], groups=spec.groups,
        locked=spec.locked, effectors=spec.effectors, home=spec.home or None, name=name,
    )


def icub(upper_body: bool = True) -> Body:
    """The iCub humanoid of example-robot-data.

    Args:
        upper_body: lock legs and neck, leaving the 17-DoF left arm - waist - right arm body of the
            paper's Fig. 5b. Otherwise every joint moves, with groups for legs and neck too.

    Returns:
        A body with groups ``waist``, ``left_arm``, ``right_arm`` (and ``left_leg``, ``right_leg``,
        ``neck`` for the whole body) and effectors ``l_hand``, ``r_hand``. Root frame as the URDF
        defines it: x backward, y to the robot's right, z up (in front of the robot is x < 0).

    """
    groups = {
        "waist": ("torso_pitch", "torso_roll", "torso_yaw"),
        "left_arm": tuple(f"l_{j}" for j in _ICUB_ARM),
        "right_arm": tuple(f"r_{j}" for j in _ICUB_ARM),
    }
    legs_neck = (*(f"l_{j}" for j in _ICUB_LEG), *(f"r_{j}" for j in _ICUB_LEG), "neck_pitch", "neck_roll", "neck_yaw")
    if upper_body:
        locked: tuple[str, ...] = legs_neck
    else:
        locked = ()
        groups |= {"left_leg": tuple(f"l_{j}" for j in _ICUB_LEG), "right_leg": tuple(f"r_{j}" for j in _ICUB_LEG),
                   "neck": ("neck_pitch", "neck_roll", "neck_yaw")}
    spec = _Spec("icub_description/robots/icub.urdf", groups, ("r_hand", "l_hand"), locked, _ICUB_HOME)
    body = _load("icub", spec)
    # A tool is held in the palm, the "<hand>_dh_frame" of the URDF, 6 cm beyond the wrist.
    for hand in ("r_hand", "l_hand"):
        palm = body.model.frames[body.frame_id(f"{hand}_dh_frame")].placement
        body.grips[hand] = body.model.frames[body.frame_id(hand)].placement.actInv(palm)
    return body


def _folders() -> dict[str, Path]:
    """Robot name -> its folder in example-robot-data (``<name>_description`` or ``<name>_data``)."""
    out = {}
    for p in robots_dir().iterdir():
        if p.is_dir() and any(p.glob("**/*.urdf")):
            out[p.name.removesuffix("_description").removesuffix("_data")] = p
    return out


def _find_urdf(name: str) -> Path | None:
    folder = _folders().get(name)
    if folder is None:
        return None
    urdfs = sorted(folder.glob("**/*.urdf"), key=lambda p: (p.stem != name, name not in p.stem, len(p.stem), p.name))
    return urdfs[0] if urdfs else None


def _movable(path: Path) -> tuple[list[str], list[str]]:
    """The joints of a URDF a body can move as one bounded coordinate, and the others (wheels, free)."""
    try:
        model = pin.buildModelFromUrdf(str(path))
    except (RuntimeError, ValueError) as exc:
        raise RobotLoadError(f"cannot parse URDF {str(path)!r}: {exc}") from exc
    keep, lock = [], []
    for j in range(1, model.njoints):
        jm, name = model.joints[j], model.names[j]
        bounded = jm.nq == 1 and np.isfinite(model.lowerPositionLimit[jm.idx_q]) and np.isfinite(
            model.upperPositionLimit[jm.idx_q]) and model.upperPositionLimit[jm.idx_q] > model.lowerPositionLimit[
            jm.idx_q]
        (keep if bounded else lock).append(name)
    return keep, lock


def available_robots() -> list[str]:
    """Names accepted by :func:`example_robot`: the curated ones and every robot folder with a URDF."""
    return sorted(set(_folders()) | set(_SPECS) | {"icub"})


def example_robot(name: str) -> Body:
    """Any robot that example-robot-data ships, by name ("panda", "ur5", "talos", "icub", ...).

    Curated robots get named groups, locked grippers/legs and a home posture. Any other robot is
    loaded from the URDF of its folder (the one named after it where there is one) with one group of
    all its joints; joints that cannot be moved as one bounded coordinate (continuous joints, wheels)
    are locked at 0, and the effector is the last frame of the tree.

    Raises:
        UnknownRobotError: no such robot in example-robot-data (the message names the closest).
        RobotLoadError: the robot has no joint a body schema could move.

    """
    if not isinstance(name, str):
        raise UnknownRobotError(name, available_robots())
    if name == "icub":
        return icub()
    if name in _SPECS:
        return _load(name, _SPECS[name])
    urdf = _find_urdf(name)
    if urdf is None:
        raise UnknownRobotError(name, available_robots())
    keep, lock = _movable(urdf)
    if not keep:
        raise RobotLoadError(f"robot {name!r} has no bounded joint to move (locked would be: {lock})")
    return _load(name, _Spec(str(urdf.relative_to(robots_dir())), {"chain": tuple(keep)}, (), tuple(lock)))
