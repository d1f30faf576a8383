"""Rollouts played one after the other on a meshcat visualizer: the body, its ghost, targets, paths and objects.

The same drawing serves a static page (:func:`~pmp_schema.viz.animate`) and a live meshcat server
(:class:`~pmp_schema.viz.Viewer`).
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import meshcat
import meshcat.animation as ma
import numpy as np

from pmp_schema import checks
from pmp_schema.errors import InvalidParameterError, InvalidTypeError, LimitExceededError
from pmp_schema.network.contributions.obstacle import Obstacle
from pmp_schema.network.rollout import Rollout
from pmp_schema.robots.body import Body
from pmp_schema.viz import collision_overlay, timeline
from pmp_schema.viz import page_scene as ps
from pmp_schema.viz.body_meshes import PartPoser, VisualPart, visual_parts
from pmp_schema.viz.markers import Marker, cut_to, obstacle_marker, world_markers

if TYPE_CHECKING:
    from pmp_schema.world import Tabletop

_CAMERA_FOV = np.radians(75.0)  # meshcat's default camera, vertical
_ASPECT = 4.0 / 3.0  # the view the framing is fitted to (width / height)
ROBOT_LABEL = "executed movement (solid body)"
GHOST_LABEL = "virtual action: simulated, not executed (translucent body)"
CUT_LABEL = "table or box drawn where the body works (it is wider)"
#: How far beyond the body and its paths a wide box (a table) is drawn (m).
WORK_MARGIN = 0.15


def work_region(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where the body works: the box of ``points`` (N x 3, m; the body's meshes, paths, targets) and WORK_MARGIN."""
    return points.min(axis=0) - WORK_MARGIN, points.max(axis=0) + WORK_MARGIN


@dataclass(frozen=True)
class Framing:
    """A camera looking at a region of the scene, in the scene's coordinates (m, z up).

    Attributes:
        centre: the point looked at.
        position: the camera's position.

    """

    centre: np.ndarray
    position: np.ndarray


@dataclass(frozen=True)
class DrawnScene:
    """What :func:`draw` put on a visualizer.

    Attributes:
        animation: the keyframes (not yet sent).
        key: legend entries and labels.
        framing: the camera that frames the robot and the scene (before the scene is re-centred).
        duration: the page's clock at the last rollout's end (s).

    """

    animation: ma.Animation
    key: ps.SceneKey
    framing: Framing
    duration: float


def fit_camera(points: np.ndarray, *, front: np.ndarray, margin: float = 1.12) -> Framing:
    """A camera in front of, beside and above ``points`` (N x 3, m) that sees them all with ``margin``.

    The box of the points is projected on the view plane and the distance fitted to the narrower of the
    vertical field of view (75 deg) and the horizontal one at a 4:3 aspect.
    """
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (lo + hi)
    side = np.array([-front[1], front[0], 0.0])
    view = front + 0.45 * side + np.array([0.0, 0.0, 0.5])
    view /= np.linalg.norm(view)
    up = np.array([0.0, 0.0, 1.0]) - view[2] * view
    up /= np.linalg.norm(up)
    right = np.cross(up, view)
    rel = points - centre
    half_w, half_h = np.abs(rel @ right).max(), np.abs(rel @ up).max()
    depth = np.abs(rel @ view).max()
    tan_v = np.tan(_CAMERA_FOV / 2)
    distance = depth + margin * max(half_h / tan_v, half_w / (tan_v * _ASPECT), 0.2)
    return Framing(centre, centre + view * distance)


def place_camera(vis: meshcat.Visualizer, framing: Framing, *, floor: float) -> None:
    """Move the scene so that the framed centre sits where meshcat's orbit controls turn, and the camera."""
    shift = np.eye(4)
    shift[:3, 3] = -framing.centre
    vis.set_transform(shift)
    # meshcat's grid is 20 m wide in 0.5 m squares: a fifth of it is a 4 m floor in 10 cm squares.
    grid = np.diag([0.2, 0.2, 0.2, 1.0])
    grid[2, 3] = floor - framing.centre[2]
    vis["/Grid"].set_transform(grid)
    vis["/Axes"].set_property("visible", False)
    offset = framing.position - framing.centre
    # The camera's parent is rotated +90 deg about x (meshcat's Y-up camera in a Z-up world).
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [float(offset[0]), float(offset[2]), float(-offset[1])])


def front_of(points: np.ndarray) -> np.ndarray:
    """The horizontal direction the camera looks from: towards the mean of ``points`` (N x 3, m) seen from the root.

    Targets (or, with none, the effectors at rest) lie in front of a robot: the camera stands on their side.
    """
    xy = points[:, :2].mean(axis=0) if len(points) else np.zeros(2)
    if np.linalg.norm(xy) < 1e-6:
        xy = np.array([1.0, 0.0])
    return np.array([*(xy / np.linalg.norm(xy)), 0.0])


def _box_corners(part: VisualPart) -> np.ndarray:
    corners = []
    for piece in part.pieces:
        g = piece.geometry
        centre, half = (g.centre, g.half) if hasattr(g, "half") else (np.zeros(3), np.full(3, 0.05))
        signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
        corners.append(centre + signs * half)
    return np.vstack(corners)


def _body_points(parts: Sequence[VisualPart], poser: PartPoser, configurations: Sequence[np.ndarray]) -> np.ndarray:
    local = {p.name: _box_corners(p) for p in parts}
    out = []
    for q in configurations:
        for name, pose in poser.poses(q).items():
            out.append(local[name] @ pose[:3, :3].T + pose[:3, 3])
    return np.vstack(out) if out else np.zeros((0, 3))


def _draw_decorations(vis: meshcat.Visualizer, anim: ma.Animation, segs: Sequence[timeline.Segment],
                      rollouts: Sequence[Rollout], key: ps.SceneKey, fps: float) -> None:
    effectors = list(dict.fromkeys(e for r in rollouts for e in r.x))
    for k, (seg, r) in enumerate(zip(segs, rollouts, strict=True)):
        node = vis["rollouts"][str(seg.index)]
        ps.draw_rollout(node, r, key, ghost=seg.ghost, effectors=effectors)
        # Shown while the rollout plays (the last one to the end): one target at a time, not a crowd.
        steps = [(0.0, seg.start == 0)]
        if seg.start > 0:
            steps.append((seg.start, True))
        if k + 1 < len(segs):
            steps.append((segs[k + 1].start, False))
        node.set_property("visible", bool(steps[0][1]))
        if len(steps) > 1:
            ps.key_visible(anim, node, steps, fps)


#: Most keyframes a page holds (frames per second x the page's duration): about 50 MB of page at 30
#: parts of a body, or 5.5 minutes at 30 frames per second.
MAX_FRAMES = 10_000


def _checked(body: object, rollouts: Sequence[object], markers: object, ghost: Collection[int], fps: object,
             pause: object) -> list[timeline.Segment]:
    """The page's segments, once every argument is of its type and the keyframes are within MAX_FRAMES."""
    if not isinstance(body, Body):
        raise InvalidTypeError(f"body must be a pmp_schema.robots.Body, got {body!r}")
    if not rollouts:
        raise InvalidParameterError("animate needs at least one rollout")
    for i, r in enumerate(rollouts):
        if not isinstance(r, Rollout):
            raise InvalidTypeError(f"rollouts[{i}] must be a pmp_schema.Rollout, got {r!r}")
    if isinstance(markers, str | Marker) or not isinstance(markers, Sequence):
        raise InvalidTypeError(f"markers must be a list of pmp_schema.viz.Marker, got {markers!r}")
    for i, m in enumerate(markers):
        if not isinstance(m, Marker):
            raise InvalidTypeError(f"markers[{i}] must be a pmp_schema.viz.Marker, got {m!r}")
    if isinstance(ghost, str) or not isinstance(ghost, Collection) or \
            not all(isinstance(i, int) and not isinstance(i, bool) for i in ghost):
        raise InvalidTypeError(f"ghost must be indices of rollouts, got {ghost!r}")
    fps = checks.real(fps, "fps", low=0.0, open_low=True, unit="frames/s")
    pause = checks.real(pause, "pause", low=0.0, unit="s")
    segs = timeline.segments(body, rollouts, ghost=set(ghost), pause=pause)
    frames = segs[-1].end * fps  # a float: no integer to overflow
    if frames > MAX_FRAMES:
        raise LimitExceededError(f"a page of {segs[-1].end:.3g} s at fps={fps:g} would hold {frames:.3g} keyframes, "
                                 f"over the limit MAX_FRAMES = {MAX_FRAMES}: lower fps")
    return segs


def _check_obstacles(obstacles: object) -> None:
    if isinstance(obstacles, Obstacle) or not isinstance(obstacles, Sequence) or \
            not all(isinstance(o, Obstacle) for o in obstacles):
        raise InvalidTypeError(f"obstacles must be a list of pmp_schema.fields.Obstacle, got {obstacles!r}")


def frame(vis: meshcat.Visualizer, parts: Sequence[VisualPart], poser: PartPoser, rest: np.ndarray, *,
          points: Sequence[np.ndarray] = (), moved: Sequence[np.ndarray] = (), front: np.ndarray) -> Framing:
    """Fit the camera to the body at rest (and at the ``moved`` configurations) and ``points`` (m), and place it.

    The floor goes under the body's lowest mesh at rest (an iCub's soles, an arm's base). Pages and the
    live viewer frame their scenes with this one function.

    Returns:
        The camera's framing, before the scene is re-centred on it.

    """
    resting = _body_points(parts, poser, [rest])
    cloud = np.vstack([*points, resting, _body_points(parts, poser, list(moved))])
    framing = fit_camera(cloud, front=front)
    floor = float(resting[:, 2].min()) if len(resting) else float(cloud[:, 2].min())
    place_camera(vis, framing, floor=floor - 0.002)
    return framing


def draw(vis: meshcat.Visualizer, body: Body, rollouts: Sequence[Rollout], *, world: Tabletop | None = None,
         markers: Sequence[Marker] = (), obstacles: Sequence[Obstacle] = (), ghost: Collection[int] = (),
         object_tracks: Mapping[str, tuple[Sequence[float], Sequence[Sequence[float]]]] | None = None,
         fps: float = 30.0, pause: float = 0.5, ghost_drawer: ps.GhostDrawer | None = None) -> DrawnScene:
    """Draw and keyframe rollouts played one after the other (see :func:`~pmp_schema.viz.animate`).

    Args:
        vis: the visualizer to draw on (its root: everything goes under it).
        body: the body the rollouts moved.
        rollouts: in playing order.
        world: a tabletop whose table and objects are drawn at their current positions.
        markers: extra shapes.
        obstacles: obstacle fields (:class:`~pmp_schema.fields.Obstacle`) drawn as "obstacle 1", ...; a
            box wider than where the body works (a table) is drawn cut to it.
        ghost: indices of the virtual actions.
        object_tracks: label -> (page times (s), positions (N x 3, m)).
        fps: keyframes per second.
        pause: still time between rollouts (s).
        ghost_drawer: draws the translucent copy of the body; by default, its own meshes at ``GHOST_OPACITY``.

    Raises:
        InvalidParameterError: no rollouts, a bad ghost index, fps or pause, or a malformed track.
        UnknownObjectError: a track names neither a world object nor a marker label.

    """
    segs = _checked(body, rollouts, markers, ghost, fps, pause)
    _check_obstacles(obstacles)
    anim = ma.Animation(default_framerate=fps)
    key = ps.SceneKey()
    parts = visual_parts(body)
    poser = PartPoser(body, parts)
    real = [s for s in segs if not s.ghost]
    rest = (real or segs)[0].q[0]
    ps.draw_body(vis["robot"], parts, opacity=1.0)
    key.add(f"{ps.display_name(body.name)}: {ROBOT_LABEL}", parts[0].color if parts else (0.8, 0.8, 0.8), "solid")
    keys = timeline.keyframes(segs, which="real", fps=fps, rest=rest)
    for name, pose in poser.poses(keys[0][1]).items():
        vis["robot"][ps.safe(name)].set_transform(pose)
    ps.key_body(anim, vis["robot"], poser, keys, fps)
    collision_overlay.draw(vis["collisions"], anim, body, rollouts, keys, parts, poser, key, fps,
                           starts=[(s.start, s.q[0]) for s in real], obstacles=obstacles)
    if len(real) < len(segs):
        (ghost_drawer or (lambda v, p: ps.draw_body(v, p, opacity=ps.GHOST_OPACITY)))(vis["ghost"], parts)
        key.add(GHOST_LABEL, parts[0].color if parts else (0.8, 0.8, 0.8), "ghost")
        vis["ghost"].set_property("visible", False)
        ps.key_body(anim, vis["ghost"], poser, timeline.keyframes(segs, which="ghost", fps=fps, rest=rest), fps)
        ps.key_visible(anim, vis["ghost"], timeline.ghost_visibility(segs), fps)
    _draw_decorations(vis, anim, segs, rollouts, key, fps)
    points = [np.asarray(r.x[e]) for r in rollouts for e in r.x]
    ends = [np.asarray(r.target[e])[-1:] for r in rollouts for e in r.target]
    shapes = world_markers(world) if world is not None else {}
    shapes |= {m.label or f"marker {i + 1}": m for i, m in enumerate(markers)}
    shapes |= {f"obstacle {i + 1}": obstacle_marker(o, label=f"obstacle {i + 1}") for i, o in enumerate(obstacles)}
    sampled = [q for _, q in keys[:: max(1, len(keys) // 50)]]  # the body along its movements, not only at ends
    lo, hi = work_region(np.vstack([*points, *ends, _body_points(parts, poser, [rest, *(s.q[-1] for s in segs),
                                                                               *sampled])]))
    cut = {label: cut_to(m, lo, hi) for label, m in shapes.items()}
    ps.draw_shapes(vis["scene"], anim, ps.distinct_colors(cut), object_tracks or {}, fps, key)
    if any(cut[k] is not shapes[k] for k in shapes):
        key.add(CUT_LABEL, next(cut[k].color for k in shapes if cut[k] is not shapes[k]), "solid")
    points += [*ends, *(np.array([m.centre]) for m in shapes.values())]
    framing = frame(vis, parts, poser, rest, points=points, moved=[s.q[-1] for s in segs],
                    front=front_of(np.vstack(ends) if ends else np.zeros((0, 3))))
    ps.extend_clips(anim, segs[-1].end * fps)
    return DrawnScene(anim, key, framing, segs[-1].end)
