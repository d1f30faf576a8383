"""Kinematics checks of a body against independent references: its URDF parsed by yourdfpy, finite differences.

Pinocchio builds the body's model (and bakes locked joints into it); yourdfpy parses the same URDF
on its own and composes the link transforms itself. Agreement at random configurations means the
body's forward model, locks included, is the URDF's. Jacobians are compared with central
differences of Pinocchio's own forward kinematics.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from pmp_schema.errors import RobotLoadError
from pmp_schema.robots.body import Body


@dataclass(frozen=True)
class Comparison:
    """The worst disagreement found at random configurations.

    Attributes:
        position_error: largest position difference (m) over frames and samples.
        rotation_error: largest rotation difference (rad), or the Jacobian's largest entry error.
        frame: the frame where the position (or Jacobian) error was largest.
        q: the body configuration of that sample (rad or m).
        frames: how many frames were compared per sample.
        samples: how many configurations were drawn.

    """

    position_error: float
    rotation_error: float
    frame: str
    q: np.ndarray
    frames: int
    samples: int


#: Sampling range of a joint whose limits are wider (rad or m): at 1e16 rad a finite difference means nothing.
SAMPLE_RANGE = 2 * np.pi


def draw(body: Body, rng: np.random.Generator, *, margin: float = 0.0) -> np.ndarray:
    """A configuration uniform inside the limits (shrunk by ``margin``, clipped to +-SAMPLE_RANGE)."""
    lo = np.maximum(body.lower + margin, -SAMPLE_RANGE)
    hi = np.minimum(body.upper - margin, SAMPLE_RANGE)
    return rng.uniform(np.minimum(lo, hi), np.maximum(lo, hi))


@contextlib.contextmanager
def _quiet_yourdfpy() -> Iterator[None]:
    """Silence yourdfpy's warning, at every configuration, about a mimic joint whose source is missing.

    It then assumes the source at 0, as :func:`_mimic_values` does.
    """
    logger = logging.getLogger("yourdfpy")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        yield
    finally:
        logger.setLevel(level)


def load_yourdfpy(urdf: str | Path) -> object:
    """The URDF parsed by yourdfpy, without meshes (they play no part in kinematics)."""
    import yourdfpy

    try:
        return yourdfpy.URDF.load(str(urdf), build_scene_graph=True, load_meshes=False,
                                  build_collision_scene_graph=False, load_collision_meshes=False)
    except Exception as exc:  # yourdfpy raises whatever its XML parser raises
        raise RobotLoadError(f"yourdfpy cannot parse {str(urdf)!r}: {exc}") from exc


def default_lock(lower: float, upper: float) -> float:
    """The value :func:`~pmp_schema.robots.from_urdf` locks a joint at when none is given: 0, or mid-range."""
    return 0.0 if lower <= 0.0 <= upper else 0.5 * (lower + upper)


def _joint_values(ref: object, body: Body, q: np.ndarray, locked: Mapping[str, float]) -> dict[str, float]:
    """URDF joint name -> value for yourdfpy: the body's q for moving joints, the lock for the others."""
    values = dict(zip(body.joint_names, q.tolist(), strict=True))
    for name, joint in ref.joint_map.items():
        if joint.type == "fixed" or name in values or joint.mimic is not None:
            continue
        if name in locked:
            values[name] = float(locked[name])
        elif joint.limit is not None and joint.limit.lower is not None and joint.limit.upper is not None \
                and joint.type != "continuous":
            values[name] = default_lock(joint.limit.lower, joint.limit.upper)
        else:
            values[name] = 0.0
    return values


def _mimic_values(ref: object, values: dict[str, float]) -> dict[str, float]:
    """Add the joints that mimic another (yourdfpy drives them itself; a Pinocchio body moves them freely)."""
    out = dict(values)
    for name, joint in ref.joint_map.items():
        m = joint.mimic
        if m is not None:
            out[name] = (m.multiplier if m.multiplier is not None else 1.0) * out.get(m.joint, 0.0) + (
                m.offset if m.offset is not None else 0.0)
    return out


def compare_with_urdf(
    body: Body, urdf: str | Path, *, samples: int = 20, seed: int = 0,
    locked: Mapping[str, float] | None = None,
) -> Comparison:
    """Every body frame named after a URDF link, placed by Pinocchio and by yourdfpy at random configurations.

    Args:
        body: the body (Pinocchio), possibly with locked joints baked in.
        urdf: the URDF it was loaded from.
        samples: configurations drawn uniformly inside the joint limits.
        seed: seed of the draw.
        locked: the values joints were locked at; by default those of :func:`~pmp_schema.robots.from_urdf` (0, or
            mid-range where 0 is outside the limits).

    Returns:
        The worst position (m) and rotation (rad) difference.

    """
    with _quiet_yourdfpy():
        return _compare_with_urdf(body, load_yourdfpy(urdf), samples, seed, locked or {}, str(urdf))


def _compare_with_urdf(body: Body, ref: object, samples: int, seed: int, locked: Mapping[str, float],
                       urdf: str) -> Comparison:
    actuated = set(ref.actuated_joint_names)
    links = [f.name for f in body.model.frames if f.type == pin.FrameType.BODY and f.name in ref.link_map]
    if not links:
        raise RobotLoadError(f"no frame of body {body.name!r} is a link of {urdf!r}")
    data, rng = body.model.createData(), np.random.default_rng(seed)
    worst = (-1.0, -1.0, links[0], body.neutral())
    for _ in range(samples):
        q = draw(body, rng)
        values = _mimic_values(ref, _joint_values(ref, body, q, locked))
        for i, name in enumerate(body.joint_names):  # a joint that mimics another follows it in both models
            q[i] = values[name]
        ref.update_cfg({j: v for j, v in values.items() if j in actuated})
        pin.framesForwardKinematics(body.model, data, q)
        for link in links:
            ours = data.oMf[body.model.getFrameId(link, pin.FrameType.BODY)]
            theirs = ref.get_transform(frame_to=link, frame_from=ref.base_link)
            dp = float(np.linalg.norm(ours.translation - theirs[:3, 3]))
            dr = float(np.linalg.norm(pin.log3(ours.rotation.T @ theirs[:3, :3])))
            if max(dp, dr) > max(worst[0], worst[1]):
                worst = (dp, dr, link, q.copy())
    return Comparison(max(worst[0], 0.0), max(worst[1], 0.0), worst[2], worst[3], len(links), samples)


def compare_jacobians(
    body: Body, frames: Sequence[str] | None = None, *, samples: int = 5, seed: int = 0, eps: float = 1e-6,
) -> Comparison:
    """Pinocchio's frame Jacobians (LOCAL_WORLD_ALIGNED) against central differences of its own placements.

    Args:
        body: the body.
        frames: the frames to check (default: the body's effectors).
        samples: random configurations inside the limits (at least ``eps`` inside them).
        seed: seed of the draw.
        eps: finite-difference step (rad or m).

    Returns:
        The worst linear (position_error, m/rad) and angular (rotation_error, rad/rad) Jacobian entry error.

    """
    names = tuple(body.effectors if frames is None else frames)
    ids = [body.frame_id(f) for f in names]  # validates the names
    model, data = body.model, body.model.createData()
    rng = np.random.default_rng(seed)
    worst = (-1.0, -1.0, names[0] if names else "", body.neutral())
    for _ in range(samples):
        q = draw(body, rng, margin=eps)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        jacs = [pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED) for fid in ids]
        plus, minus = [], []
        for i in range(model.nq):
            dq = np.zeros(model.nq)
            dq[i] = eps
            for q_, out in ((q + dq, plus), (q - dq, minus)):
                pin.framesForwardKinematics(model, data, q_)
                out.append([pin.SE3(data.oMf[fid]) for fid in ids])
        for k, name in enumerate(names):
            lin = np.column_stack([(plus[i][k].translation - minus[i][k].translation) / (2 * eps)
                                   for i in range(model.nq)])
            ang = np.column_stack([pin.log3(plus[i][k].rotation @ minus[i][k].rotation.T) / (2 * eps)
                                   for i in range(model.nq)])
            dl = float(np.max(np.abs(jacs[k][:3] - lin), initial=0.0))
            da = float(np.max(np.abs(jacs[k][3:] - ang), initial=0.0))
            if max(dl, da) > max(worst[0], worst[1]):
                worst = (dl, da, name, q.copy())
    return Comparison(max(worst[0], 0.0), max(worst[1], 0.0), worst[2], worst[3], len(names), samples)
