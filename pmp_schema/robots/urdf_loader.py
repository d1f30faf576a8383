"""Bodies from URDF files: any file, with joint groups, locked joints and effectors found or chosen."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Literal

import pinocchio as pin

from pmp_schema import checks
from pmp_schema.errors import (
    InvalidConfigurationError,
    InvalidParameterError,
    InvalidTypeError,
    RobotLoadError,
    UnknownJointError,
)
from pmp_schema.robots import checks as body_checks
from pmp_schema.robots import discovery
from pmp_schema.robots.body import Body
from pmp_schema.robots.continuous import FULL_TURN, build_model, check_range


def _build(urdf: Path) -> pin.Model:
    try:
        return pin.buildModelFromUrdf(str(urdf))
    except (RuntimeError, ValueError) as exc:
        raise RobotLoadError(f"cannot parse URDF {str(urdf)!r}: {exc}") from exc


def _locks(
    full: pin.Model, locked: Mapping[str, float] | Sequence[str], grouped: set[str],
) -> tuple[dict[str, float | None], dict[str, str]]:
    """Joint -> lock value (None: 0, or mid-range) and joint -> why, the defaults first."""
    names = list(full.names)[1:]
    requested = dict(locked) if isinstance(locked, Mapping) else dict.fromkeys(locked)
    for joint in requested:
        if joint not in names:
            raise UnknownJointError(joint, names)
        if joint in grouped:
            raise InvalidParameterError(f"joint {joint!r} is both locked and named in a group")
    why = {j: role for j, role in discovery.default_locks(full).items() if j not in grouped}
    values: dict[str, float | None] = dict.fromkeys(why)
    values.update(requested)
    why.update({j: "requested" for j in requested if j not in why})
    unmovable = [j for j in grouped if discovery.joint_role(full, full.getJointId(j)) == "base"]
    if unmovable:
        raise InvalidConfigurationError(
            f"joints {unmovable} have more than one coordinate (floating or planar); they cannot be in a group"
        )
    return values, why


def from_urdf(
    path: str | Path,
    *,
    package_dirs: Sequence[str | Path] = (),
    groups: Mapping[str, Sequence[str]] | Literal["auto"] = "auto",
    locked: Mapping[str, float] | Sequence[str] = (),
    effectors: Sequence[str] | Literal["auto"] = "auto",
    home: Mapping[str, float] | None = None,
    name: str | None = None,
    continuous_range: tuple[float, float] = FULL_TURN,
) -> Body:
    """Load a body from a URDF file.

    Fingers, grippers, heads and sensor mounts, wheels, floating or planar bases and joints without
    a range are locked by default (at 0, or mid-range where 0 is outside their limits); a joint named
    in ``groups`` moves all the same. ``repr(body)`` and ``body.locked`` say what was locked and why.

    Args:
        path: the URDF file.
        package_dirs: directories that resolve ``package://`` mesh paths (meshes load on first use).
        groups: joint group name -> joint names; "auto" splits the moving joints into chains at
            the branch points of the tree (one group "chain" for a serial arm).
        locked: joints to lock besides the default ones: a mapping to values (rad or m), or names
            locked at 0 (or at mid-range when 0 is outside their limits). A mapping also sets the
            value of a joint locked by default (an open gripper). Locked joints leave ``q``.
        effectors: frames offered as end effectors; "auto" takes the best
            :meth:`Body.effector_candidates` frame at each end of the moving tree.
        home: default posture of some joints (others at 0, or mid-range where 0 is outside the limits).
        name: a label; default the file's stem.
        continuous_range: (lower, upper) over which continuous joints move as revolute joints (rad);
            default one full turn centred on zero.

    Returns:
        The body, with the locked joints baked into its model.

    Raises:
        RobotLoadError: the file is missing or not a valid URDF.
        UnknownJointError: a group, lock or home names a joint the URDF lacks.
        InvalidParameterError: groups or effectors of the wrong kind, a joint both locked and in a
            group, or a continuous range that is not an interval.
        InvalidConfigurationError: a group names a floating or planar joint.

    """
    urdf = checks.file_path(path, "URDF")
    if not urdf.is_file():
        raise RobotLoadError(f"URDF file {str(urdf)!r} does not exist")
    if groups != "auto" and not isinstance(groups, Mapping):
        raise InvalidTypeError(f"groups must be 'auto' or a mapping of group name to joint names, got {groups!r}")
    if effectors != "auto" and (isinstance(effectors, str) or not effectors):
        raise InvalidTypeError(f"effectors must be 'auto' or a non-empty list of frame names, got {effectors!r}")
    full, continuous = build_model(urdf, check_range(continuous_range))
    body_checks.loader_arguments(full, locked=locked, home=home, effectors=() if effectors == "auto" else effectors,
                                groups=None if groups == "auto" else groups)
    grouped = {j for js in groups.values() for j in js} if groups != "auto" else set()
    lock_values, why = _locks(full, locked, grouped)
    inverted = [j for j, role in why.items() if role == "inverted limits"]
    if inverted:
        warnings.warn(f"{urdf.name}: joints {inverted} have a lower limit above the upper one; they are locked "
                      "(see repr(body) and body.locked): fix their <limit> in the URDF to move them",
                      UserWarning, stacklevel=2)
    q_ref = pin.neutral(full)
    lock_ids = []
    for joint, value in lock_values.items():
        jid = full.getJointId(joint)
        jm = full.joints[jid]
        if jm.nq == 1:
            lo, hi = full.lowerPositionLimit[jm.idx_q], full.upperPositionLimit[jm.idx_q]
            q_ref[jm.idx_q] = (0.0 if lo <= 0.0 <= hi else 0.5 * (lo + hi)) if value is None else float(value)
        lock_ids.append(jid)
    try:
        model = pin.buildReducedModel(full, sorted(lock_ids), q_ref) if lock_ids else full
    except (RuntimeError, ValueError) as exc:
        raise RobotLoadError(f"cannot lock joints {list(lock_values)} of {urdf.name}: {exc}") from exc
    dirs = [str(Path(d)) for d in package_dirs]

    def loader(kind: pin.GeometryType, what: str) -> Callable[[], pin.GeometryModel]:
        def load() -> pin.GeometryModel:
            # The original file's model has the same joint and frame order as the bounded one.
            try:
                geom = pin.buildGeomFromUrdf(_build(urdf), str(urdf), kind, package_dirs=dirs)
            except (RuntimeError, ValueError) as exc:
                raise RobotLoadError(f"cannot load the {what} of {str(urdf)!r}: {exc}") from exc
            if not lock_ids:
                return geom
            _, reduced = pin.buildReducedModel(full, geom, sorted(lock_ids), q_ref)
            return reduced

        return load

    load_visuals = loader(pin.GeometryType.VISUAL, "meshes")
    load_collisions = loader(pin.GeometryType.COLLISION, "collision geometry")

    moving = list(model.names)[1:]
    group_map = {k: tuple(v) for k, v in groups.items()} if groups != "auto" else discovery.default_groups(model)
    if effectors == "auto":
        effectors = discovery.default_effectors(model) or tuple(discovery.effector_candidates(model)[:1])
    label = name or urdf.stem
    kept = tuple(j for j in continuous if j in moving)
    body = Body(label, model, load_visuals, group_map, tuple(effectors), continuous=kept, locked=why,
                collision_loader=load_collisions, source=urdf)
    if not home:
        return body
    home_q = body.neutral()
    for joint, value in home.items():
        if joint not in moving:
            raise UnknownJointError(joint, moving)
        home_q[moving.index(joint)] = float(value)
    return Body(label, model, load_visuals, group_map, tuple(effectors), home_q, continuous=kept, locked=why,
                collision_loader=load_collisions, source=urdf)
