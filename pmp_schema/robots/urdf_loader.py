"""Bodies from URDF files: any file, with joint groups and locked joints chosen by the caller."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import pinocchio as pin

from pmp_schema import validation
from pmp_schema.errors import InvalidConfigurationError, RobotLoadError, UnknownJointError
from pmp_schema.robots.body import Body


def _build(urdf: Path) -> pin.Model:
    try:
        return pin.buildModelFromUrdf(str(urdf))
    except (RuntimeError, ValueError) as exc:
        raise RobotLoadError(f"cannot parse URDF {str(urdf)!r}: {exc}") from exc


def from_urdf(
    path: str | Path,
    *,
    package_dirs: Sequence[str | Path] = (),
    groups: Mapping[str, Sequence[str]] | None = None,
    locked: Mapping[str, float] | Sequence[str] = (),
    effectors: Sequence[str] = (),
    home: Mapping[str, float] | None = None,
    name: str | None = None,
) -> Body:
    """Load a body from a URDF file.

    Args:
        path: the URDF file.
        package_dirs: directories that resolve ``package://`` mesh paths (meshes load on first use).
        groups: joint group name -> joint names. Without groups every moving joint forms one group
            named "chain".
        locked: joints fixed at a value (rad or m): a mapping, or names locked at 0 (or at mid-range
            when 0 is outside their limits). Locked joints disappear from the body's ``q``.
        effectors: frames offered as end effectors; default the last frame of the kinematic tree.
        home: default posture of some joints (others at 0, or mid-range where 0 is outside the limits).
        name: a label; default the file's stem.

    Returns:
        The body, with the locked joints baked into its model.

    Raises:
        RobotLoadError: the file is missing or not a valid URDF.
        UnknownJointError: a group, lock or home names a joint the URDF lacks.
        InvalidConfigurationError: a joint that cannot be described by one coordinate is not locked.

    """
    urdf = validation.file_path(path, "URDF")
    if not urdf.is_file():
        raise RobotLoadError(f"URDF file {str(urdf)!r} does not exist")
    full = _build(urdf)
    validation.loader_arguments(full, locked=locked, home=home, effectors=effectors, groups=groups)
    names = list(full.names)[1:]
    lock_values = dict(locked) if isinstance(locked, Mapping) else {j: None for j in locked}
    for joint in lock_values:
        if joint not in names:
            raise UnknownJointError(joint, names)
    q_ref = pin.neutral(full)
    lock_ids = []
    for joint, value in lock_values.items():
        jid = full.getJointId(joint)
        jm = full.joints[jid]
        lo, hi = full.lowerPositionLimit[jm.idx_q], full.upperPositionLimit[jm.idx_q]
        if value is None:
            value = 0.0 if lo <= 0.0 <= hi else 0.5 * (lo + hi)
        if jm.nq == 1:
            q_ref[jm.idx_q] = float(value)
        lock_ids.append(jid)
    unlocked_multi = [n for n in names if full.joints[full.getJointId(n)].nq != 1 and n not in lock_values]
    if unlocked_multi:
        raise InvalidConfigurationError(
            f"joints {unlocked_multi} of {urdf.name} have more than one coordinate; pass them in locked="
        )
    model = pin.buildReducedModel(full, lock_ids, q_ref) if lock_ids else full
    dirs = [str(Path(d)) for d in package_dirs]

    def load_visuals() -> pin.GeometryModel:
        full_model = _build(urdf)
        try:
            geom = pin.buildGeomFromUrdf(full_model, str(urdf), pin.GeometryType.VISUAL, package_dirs=dirs)
        except (RuntimeError, ValueError) as exc:
            raise RobotLoadError(f"cannot load the meshes of {str(urdf)!r}: {exc}") from exc
        if not lock_ids:
            return geom
        _, reduced = pin.buildReducedModel(full_model, geom, lock_ids, q_ref)
        return reduced

    moving = list(model.names)[1:]
    group_map = {k: tuple(v) for k, v in groups.items()} if groups else {"chain": tuple(moving)}
    if not effectors:
        effectors = (model.frames[model.nframes - 1].name,)
    home_q = None
    if home:
        body0 = Body(name or urdf.stem, model, None, group_map, tuple(effectors))
        home_q = body0.neutral()
        for joint, value in home.items():
            if joint not in moving:
                raise UnknownJointError(joint, moving)
            home_q[moving.index(joint)] = float(value)
    return Body(name or urdf.stem, model, load_visuals, group_map, tuple(effectors), home_q)


