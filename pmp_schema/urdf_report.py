"""What ``pmp-schema check URDF`` reports: whether a URDF makes a sound body, and what a user should know about it.

It loads the file with Pinocchio and with yourdfpy, compares their forward kinematics and checks
the Jacobians at random configurations, and lists the joints (limits, locked, continuous), the
meshes that cannot be found, the links without mass, the effector's workspace radius and the
collision geometry: its objects, the pairs of links left out of self-collision checks and why, and
the pairs in collision at the home posture.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from pmp_schema.errors import PmpError, UndrivenEffectorError
from pmp_schema.kinematics_check import Comparison, compare_jacobians, compare_with_urdf, load_yourdfpy
from pmp_schema.robots import checks as body_checks
from pmp_schema.robots import collision_report

#: Agreement required between Pinocchio and yourdfpy (m and rad), and of Jacobians with differences.
FK_TOLERANCE = 1e-6
JACOBIAN_TOLERANCE = 1e-5


@dataclass
class UrdfReport:
    """The outcome of a check: findings, failures and the numbers behind them.

    Attributes:
        urdf: the file checked.
        joints: one line per joint: name, type, limits, and whether the body moves it.
        locked: joints the body cannot move as one bounded coordinate (locked at 0).
        continuous: the continuous joints among them.
        missing_meshes: mesh files referenced by the URDF that do not resolve.
        massless: links without an inertial or with zero mass.
        effector: the effector frame.
        workspace_radius: largest distance (m) from the effector's first moving joint to the effector.
        fk: Pinocchio against yourdfpy; jacobian: Jacobians against finite differences.
        collisions: lines on the collision geometry: objects, pairs checked and disabled (by reason),
            the pairs in collision at home (reported, not failures: a body without geometry still reaches).
        loads: whether the file makes a body at all (parses, has a joint that moves, names are unique).
        failures: what makes the check fail (exit code 1); empty when it passes. Missing meshes and
            mass-less links are reported, not failures: kinematics needs neither.

    """

    urdf: Path
    joints: list[str] = field(default_factory=list)
    locked: list[str] = field(default_factory=list)
    continuous: list[str] = field(default_factory=list)
    missing_meshes: list[str] = field(default_factory=list)
    massless: list[str] = field(default_factory=list)
    effector: str = ""
    workspace_radius: float = float("nan")
    fk: Comparison | None = None
    jacobian: Comparison | None = None
    loads: bool = False
    failures: list[str] = field(default_factory=list)
    collisions: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when nothing failed."""
        return not self.failures

    def lines(self) -> list[str]:
        """The report as readable lines."""
        out = [f"URDF {self.urdf}", f"joints ({len(self.joints)}):", *(f"  {j}" for j in self.joints)]
        out.append(f"locked (not one bounded coordinate): {', '.join(self.locked) or 'none'}")
        out.append(f"continuous joints: {', '.join(self.continuous) or 'none'}")
        out.append(f"missing meshes: {', '.join(self.missing_meshes) or 'none'}")
        out.append(f"links without mass: {', '.join(self.massless) or 'none'}")
        if self.effector:
            out.append(f"effector {self.effector}: workspace radius {self.workspace_radius:.3f} m")
        if self.fk is not None:
            out.append(f"forward kinematics, Pinocchio vs yourdfpy ({self.fk.frames} links x {self.fk.samples} "
                       f"configurations): max {self.fk.position_error:.2e} m, {self.fk.rotation_error:.2e} rad")
        if self.jacobian is not None:
            out.append(f"Jacobians vs finite differences ({self.jacobian.samples} configurations): max "
                       f"{self.jacobian.position_error:.2e} linear, {self.jacobian.rotation_error:.2e} angular")
        out += self.collisions
        out += [f"FAIL: {f}" for f in self.failures] or ["OK"]
        return out


def _resolve(filename: str, urdf: Path, package_dirs: Sequence[Path]) -> bool:
    """Whether a mesh reference resolves: package:// against the package directories, else the URDF's folder."""
    if filename.startswith("package://"):
        rest = filename.removeprefix("package://")
        pkg_free = rest.split("/", 1)[1] if "/" in rest else rest
        return any((d / rest).is_file() or (d / pkg_free).is_file() for d in package_dirs)
    path = Path(filename.removeprefix("file://"))
    return (path if path.is_absolute() else urdf.parent / path).is_file()


def _describe(model: pin.Model, report: UrdfReport) -> None:
    for j in range(1, model.njoints):
        jm, name = model.joints[j], model.names[j]
        lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
        bounded = jm.nq == 1 and np.isfinite(lo) and np.isfinite(hi) and hi > lo
        kind = jm.shortname().removeprefix("JointModel")
        if jm.nq == 2 and jm.nv == 1:
            report.continuous.append(name)
        if not bounded:
            report.locked.append(name)
        limits = f"[{lo:.4g}, {hi:.4g}]" if jm.nq == 1 else "unbounded"
        report.joints.append(f"{name}: {kind} {limits}{'' if bounded else ' (locked at 0)'}")


def _deepest(body: object) -> str:
    """The last frame of the tree that the joints move (the last frame may be a sensor on the base).

    Raises:
        UndrivenEffectorError: no frame moves (every one is fixed or on the axis of its joint).

    """
    for frame in reversed(body.model.frames):
        try:
            body_checks.driven(body, [frame.name])
            return frame.name
        except (UndrivenEffectorError, ValueError):  # ValueError: a name that two frames share
            continue
    raise UndrivenEffectorError(f"no frame of body {body.name!r} moves when its joints do")


def _workspace_radius(body: object, effector: str, samples: int, seed: int) -> float:
    model, data = body.model, body.model.createData()
    fid = body.frame_id(effector)
    chain = [j for j in model.supports[model.frames[fid].parentJoint] if j > 0]
    rng = np.random.default_rng(seed)
    radius = 0.0
    for _ in range(samples):
        pin.framesForwardKinematics(model, data, body.random_configuration(rng))
        base = data.oMi[chain[0]].translation
        radius = max(radius, float(np.linalg.norm(data.oMf[fid].translation - base)))
    return radius


def check_urdf(
    urdf: str | Path, *, package_dirs: Sequence[str | Path] = (), effector: str | None = None,
    samples: int = 20, seed: int = 0,
) -> UrdfReport:
    """Check a URDF as a body schema would use it.

    Args:
        urdf: the file.
        package_dirs: directories that resolve ``package://`` mesh paths.
        effector: the effector frame (default: the last frame of the tree that a joint moves).
        samples: random configurations for the comparisons (the workspace uses 50 times as many).
        seed: seed of the draws.

    Returns:
        The report; ``report.ok`` is False when the file does not make a body (``report.loads``),
        the effector is unknown or no joint moves it, the two parsers disagree or a Jacobian is wrong.

    """
    from pmp_schema.robots.urdf_loader import from_urdf

    path = Path(urdf)
    report = UrdfReport(path)
    dirs = [Path(d) for d in package_dirs]
    if not path.is_file():
        report.failures.append(f"not a body: the file {str(path)!r} does not exist")
        return report
    try:
        model = pin.buildModelFromUrdf(str(path))
        ref = load_yourdfpy(path)
    except (RuntimeError, ValueError, PmpError) as exc:
        report.failures.append(f"not a body: {exc}")
        return report
    _describe(model, report)
    for name, link in ref.link_map.items():
        if link.inertial is None or not link.inertial.mass:
            report.massless.append(name)
        for geom in (*link.visuals, *link.collisions):
            mesh = geom.geometry.mesh if geom.geometry is not None else None
            if mesh is not None and not _resolve(mesh.filename, path, dirs):
                report.missing_meshes.append(mesh.filename)
    report.missing_meshes = sorted(set(report.missing_meshes))
    try:
        body = from_urdf(path, package_dirs=dirs, locked=report.locked)
        body_checks.driven(body, ())
        deepest = None if effector else _deepest(body)
    except (PmpError, ValueError) as exc:  # Pinocchio's ValueError: two frames of one name and type
        report.failures.append(f"not a body: {exc}")
        return report
    report.loads = True
    try:
        body = from_urdf(path, package_dirs=dirs, locked=report.locked, effectors=[effector or deepest])
        report.effector = body.effectors[0]
        body_checks.driven(body, body.effectors)
    except PmpError as exc:
        report.failures.append(str(exc))
        return report
    report.workspace_radius = _workspace_radius(body, report.effector, 50 * samples, seed)
    report.collisions = collision_report.lines(body)
    report.fk = compare_with_urdf(body, path, samples=samples, seed=seed)
    if max(report.fk.position_error, report.fk.rotation_error) > FK_TOLERANCE:
        report.failures.append(f"Pinocchio and yourdfpy place {report.fk.frame} differently (by "
                               f"{report.fk.position_error:.3g} m, {report.fk.rotation_error:.3g} rad)")
    report.jacobian = compare_jacobians(body, samples=max(1, samples // 4), seed=seed)
    if max(report.jacobian.position_error, report.jacobian.rotation_error) > JACOBIAN_TOLERANCE:
        report.failures.append(f"the Jacobian of {report.jacobian.frame} disagrees with finite differences")
    return report
