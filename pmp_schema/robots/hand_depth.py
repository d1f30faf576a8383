"""How far a hand's collision geometry reaches below its effector frame: where the frame stays above a top.

A floating effector is a sphere about its frame; a robot's hand is not. A hand that must touch a
top from above (a grasp), or push an object resting on the table without scraping it, holds its
frame this far above the surface. The depth depends on the posture (the wrist turns the hand); it
is the same geometry the world's hand collides with (``Tabletop.hand_depth`` measures it there).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np
import pinocchio as pin

from pmp_schema.errors import InvalidParameterError
from pmp_schema.network.contributions import Obstacle
from pmp_schema.robots.body import Body
from pmp_schema.robots.collisions import link_name


def _points(shape: object) -> np.ndarray:
    """A shape's mesh vertices, or the corners of its bounding box (m, in its own frame)."""
    if hasattr(shape, "vertices"):
        return np.asarray(shape.vertices(), dtype=float).reshape(-1, 3)
    shape.computeLocalAABB()
    lo, hi = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def hand_depth(body: Body, frame: str, q: np.ndarray) -> float:
    """How far the collision geometry carried by a frame's joint reaches below the frame at ``q`` (m, >= 0).

    Args:
        body: the body.
        frame: an effector frame (a hand, or a tool tip carried by the hand's joint).
        q: the configuration (rad or m).

    Returns:
        The depth; 0 for a body without collision geometry on that joint.

    Raises:
        UnknownFrameError: no such frame.
        InvalidParameterError: a configuration of the wrong size.

    """
    q = np.asarray(q, dtype=float)
    if q.shape != (body.nq,):
        raise InvalidParameterError(f"q must have {body.nq} values, got shape {q.shape}")
    frames, bottom = hand_bottoms(body, frame, q[None])
    return max(float(frames[0] - bottom[0]), 0.0) if np.isfinite(bottom[0]) else 0.0


def hand_bottoms(body: Body, frame: str, qs: np.ndarray, *, own: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Per configuration of ``qs`` (N, nq): the frame's height and the lowest point of its joint's geometry (m).

    The lowest point is +inf for a body without collision geometry on that joint. With ``own``, only
    the geometry hung on the frame itself counts when there is any: a tool's shapes hang on its tip
    (:func:`~pmp_schema.robots.tools.attach`), and the tool, not the hand holding it, is what pushes.

    Raises:
        UnknownFrameError: no such frame.
        InvalidParameterError: configurations of the wrong size.

    """
    fid = body.frame_id(frame)
    qs = np.asarray(qs, dtype=float)
    if qs.ndim != 2 or qs.shape[1] != body.nq:
        raise InvalidParameterError(f"configurations must be (N, {body.nq}), got shape {qs.shape}")
    geom = body.collision_model
    joint = body.model.frames[fid].parentJoint
    objects = [o for o in (geom.geometryObjects if geom is not None else ()) if o.parentJoint == joint]
    if own and any(o.parentFrame == fid for o in objects):
        objects = [o for o in objects if o.parentFrame == fid]
    points = [(o.placement, _points(o.geometry)) for o in objects]
    data = body.model.createData()
    frames, bottom = np.empty(len(qs)), np.full(len(qs), np.inf)
    for i, q in enumerate(qs):
        pin.framesForwardKinematics(body.model, data, q)
        frames[i] = data.oMf[fid].translation[2]
        for placement, local in points:
            m = data.oMi[joint] * placement
            bottom[i] = min(bottom[i], float(np.min(local @ m.rotation[2] + m.translation[2])))
    return frames, bottom


def hand_reach(body: Body, frame: str, q: np.ndarray, direction: np.ndarray) -> float:
    """How far the collision geometry carried by a frame's joint reaches from the frame along a direction at ``q``.

    Args:
        body: the body.
        frame: an effector frame (a hand).
        q: the configuration (rad or m).
        direction: the direction (3-vector, root frame; normalised here).

    Returns:
        The largest projection (m) of the geometry's vertices, relative to the frame's origin, on the
        direction; 0 for a body without collision geometry on that joint.

    Raises:
        UnknownFrameError: no such frame.
        InvalidParameterError: a configuration of the wrong size, or a zero direction.

    """
    q = np.asarray(q, dtype=float)
    if q.shape != (body.nq,):
        raise InvalidParameterError(f"q must have {body.nq} values, got shape {q.shape}")
    d = np.asarray(direction, dtype=float)
    if d.shape != (3,) or not float(np.linalg.norm(d)) > 0:
        raise InvalidParameterError(f"direction must be a non-zero 3-vector, got {direction!r}")
    d = d / float(np.linalg.norm(d))
    fid = body.frame_id(frame)
    joint = body.model.frames[fid].parentJoint
    geom = body.collision_model
    data = body.model.createData()
    pin.framesForwardKinematics(body.model, data, q)
    origin, reach = data.oMf[fid].translation, 0.0
    for o in (geom.geometryObjects if geom is not None else ()):
        if o.parentJoint == joint:
            m = data.oMi[joint] * o.placement
            reach = max(reach, float(np.max((_points(o.geometry) @ m.rotation.T + m.translation - origin) @ d)))
    return reach


def hand_links(body: Body, frame: str) -> tuple[str, ...]:
    """The links whose collision geometry a frame's joint carries: the hand that acts when the frame does."""
    joint = body.model.frames[body.frame_id(frame)].parentJoint
    geom = body.collision_model
    objects = geom.geometryObjects if geom is not None else ()
    return tuple(dict.fromkeys(link_name(body.model, o) for o in objects if o.parentJoint == joint))


def sparing(obstacle: Obstacle, body: Body, frame: str | Sequence[str]) -> Obstacle:
    """An obstacle on every link (``links="all"``) with the acting hand (or hands) left out; any other as it is.

    The acting hand touches what it handles, and its height over a top is set by its targets
    (:func:`hand_depth`); every other link keeps out. The fitted spheres of a hand bulge beyond its
    mesh (2.3 cm below the iCub's at home), which would keep it from ever touching a thin part's top.
    """
    volume = body.volume
    if obstacle.links != "all" or volume is None:
        return obstacle
    hand = {n for f in ([frame] if isinstance(frame, str) else frame) for n in hand_links(body, f)}
    return replace(obstacle, links=tuple(n for n in volume.links if n not in hand))
