"""Bodies of the robots that example-robot-data ships, the iCub of the paper first among them."""

from __future__ import annotations

import functools
import importlib.metadata
from pathlib import Path

from pmp_schema.errors import InvalidTypeError, RobotLoadError, UnknownRobotError
from pmp_schema.robots.body import Body
from pmp_schema.robots.specs import ICUB_ARM, ICUB_HOME, ICUB_LEG, SPECS, Spec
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


def _load(name: str, spec: Spec) -> Body:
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
    if not isinstance(upper_body, bool):
        raise InvalidTypeError(f"upper_body must be True or False, got {upper_body!r}")
    groups = {
        "waist": ("torso_pitch", "torso_roll", "torso_yaw"),
        "left_arm": tuple(f"l_{j}" for j in ICUB_ARM),
        "right_arm": tuple(f"r_{j}" for j in ICUB_ARM),
    }
    legs_neck = (*(f"l_{j}" for j in ICUB_LEG), *(f"r_{j}" for j in ICUB_LEG), "neck_pitch", "neck_roll", "neck_yaw")
    if upper_body:
        locked: tuple[str, ...] = legs_neck
    else:
        locked = ()
        groups |= {"left_leg": tuple(f"l_{j}" for j in ICUB_LEG), "right_leg": tuple(f"r_{j}" for j in ICUB_LEG),
                   "neck": ("neck_pitch", "neck_roll", "neck_yaw")}
    spec = Spec("icub_description/robots/icub.urdf", groups, ("r_hand", "l_hand"), locked, ICUB_HOME)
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


def available_robots() -> list[str]:
    """Names accepted by :func:`example_robot`: the curated ones and every robot folder with a URDF."""
    return sorted(set(_folders()) | set(SPECS) | {"icub"})


def example_robot(name: str) -> Body:
    """Any robot that example-robot-data ships, by name ("panda", "ur5", "talos", "icub", ...).

    Curated robots (:data:`pmp_schema.robots.specs.SPECS` and the iCub) get named groups, effectors,
    locked legs and a home posture. Any other robot is loaded from the URDF of its folder (the one
    named after it where there is one) as :func:`from_urdf` finds it: fingers, heads, wheels and
    floating bases locked, chains split at the branch points, an effector at the end of each.

    Raises:
        UnknownRobotError: no such robot in example-robot-data (the message names the closest).
        RobotLoadError: the robot has no joint a body schema could move.

    """
    if not isinstance(name, str):
        raise UnknownRobotError(name, available_robots())
    if name == "icub":
        return icub()
    if name in SPECS:
        return _load(name, SPECS[name])
    urdf = _find_urdf(name)
    if urdf is None:
        raise UnknownRobotError(name, available_robots())
    root = robots_dir()
    body = from_urdf(urdf, package_dirs=[root.parent.parent, root.parent], name=name)
    if body.nq == 0 or not body.effectors:
        raise RobotLoadError(f"robot {name!r} has no joint a body schema could move (locked: {body.locked})")
    return body
