"""A self-contained meshcat page of rollouts played one after the other, with targets, paths and objects."""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import meshcat
import meshcat.animation as ma
import numpy as np

from pmp_schema.errors import InvalidParameterError, UnknownObjectError
from pmp_schema.network.rollout import Rollout
from pmp_schema.robots.body import Body
from pmp_schema.viz import timeline
from pmp_schema.viz.body_meshes import PartPoser, VisualPart, visual_parts
from pmp_schema.viz.markers import Marker, marker_object, material, polyline, world_markers
from pmp_schema.viz.static_window import StaticWindow

if TYPE_CHECKING:
    from pmp_schema.world import Tabletop

#: Opacity of the body that plays virtual (simulated, not executed) actions.
GHOST_OPACITY = 0.3
_EFFECTOR_COLORS = ((0.85, 0.2, 0.15), (0.15, 0.35, 0.85), (0.1, 0.65, 0.3), (0.8, 0.55, 0.1))
_PATH_COLOR_MIX = 0.35  # effector paths: the effector's colour, lightened
_CAMERA_FOV = np.radians(75.0)  # meshcat's default camera


def _safe(name: str) -> str:
    return name.replace("/", "_")


def _draw_body(vis: meshcat.Visualizer, parts: Sequence[VisualPart], *, opacity: float) -> None:
    for part in parts:
        vis[_safe(part.name)].set_object(part.geometry, material(part.color, opacity))


def _key_body(anim: ma.Animation, vis: meshcat.Visualizer, poser: PartPoser,
              keys: Sequence[tuple[float, np.ndarray]], fps: float) -> None:
    for t, q in keys:
        with anim.at_frame(vis, t * fps) as frame:
            for name, pose in poser.poses(q).items():
                frame[_safe(name)].set_transform(pose)


def _key_visible(anim: ma.Animation, vis: meshcat.Visualizer, steps: Sequence[tuple[float, bool]],
                 fps: float) -> None:
    for t, visible in steps:
        anim.at_frame(vis, t * fps).set_property("visible", "boolean", bool(visible))


def _lighten(color: Sequence[float], mix: float) -> tuple[float, float, float]:
    return tuple(float(c + (1.0 - c) * mix) for c in color)  # type: ignore[return-value]


def _draw_rollout(vis: meshcat.Visualizer, rollout: Rollout, *, ghost: bool, effectors: Sequence[str]) -> None:
    opacity = GHOST_OPACITY if ghost else 0.8
    for e, x in rollout.x.items():
        color = _EFFECTOR_COLORS[effectors.index(e) % len(_EFFECTOR_COLORS)]
        target = np.asarray(rollout.target[e], dtype=float)
        geometry, pose = marker_object(Marker("sphere", target[-1], radius=0.015))
        vis[f"{_safe(e)}/target"].set_object(geometry, material(color, opacity))
        vis[f"{_safe(e)}/target"].set_transform(pose)
        vis[f"{_safe(e)}/path"].set_object(polyline(np.asarray(x), _lighten(color, _PATH_COLOR_MIX)))
        if np.max(np.linalg.norm(target - target[-1], axis=1)) > 1e-3:
            vis[f"{_safe(e)}/virtual_trajectory"].set_object(polyline(target, _lighten(color, 0.7), width=3.0))


def _draw_shapes(vis: meshcat.Visualizer, anim: ma.Animation, shapes: Mapping[str, Marker],
                 tracks: Mapping[str, tuple[Sequence[float], Sequence[Sequence[float]]]], fps: float) -> None:
    unknown = [n for n in tracks if n not in shapes]
    if unknown:
        raise UnknownObjectError(unknown[0], shapes)
    for label, marker in shapes.items():
        geometry, pose = marker_object(marker)
        node = vis[_safe(label)]
        # The shape sits in its own node's frame, so that a track can move the node alone.
        node["shape"].set_object(geometry, material(marker.color, marker.opacity))
        local = pose.copy()
        local[:3, 3] = 0.0
        node["shape"].set_transform(local)
        place = np.eye(4)
        place[:3, 3] = pose[:3, 3]
        node.set_transform(place)
    for label, (times, positions) in tracks.items():
        t = np.asarray(times, dtype=float)
        p = np.asarray(positions, dtype=float)
        if t.ndim != 1 or p.shape != (t.size, 3) or t.size == 0 or not np.all(np.isfinite(p)):
            raise InvalidParameterError(f"object track {label!r} needs times (N,) and positions (N, 3), "
                                        f"got {t.shape} and {p.shape}")
        for ti, pi in zip(t, p, strict=True):
            place = np.eye(4)
            place[:3, 3] = pi
            anim.at_frame(vis[_safe(label)], float(ti) * fps).set_transform(place)


def _frame_workspace(vis: meshcat.Visualizer, points: np.ndarray, *, front: np.ndarray, floor: float) -> None:
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (lo + hi)
    radius = max(0.25, 0.5 * float(np.linalg.norm(hi - lo)))
    side = np.array([-front[1], front[0], 0.0])
    view = front + 0.5 * side + np.array([0.0, 0.0, 0.65])
    offset = view / np.linalg.norm(view) * 1.3 * radius / np.tan(_CAMERA_FOV / 2)
    # Orbit controls turn about the world origin, so the scene moves to put the workspace there.
    shift = np.eye(4)
    shift[:3, 3] = -centre
    vis.set_transform(shift)
    grid = np.eye(4)
    grid[2, 3] = floor - centre[2]
    vis["/Grid"].set_transform(grid)
    vis["/Axes"].set_property("visible", False)
    # The camera's parent is rotated +90 deg about x (meshcat's Y-up camera in a Z-up world).
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [float(offset[0]), float(offset[2]), float(-offset[1])])


def _front(rollouts: Sequence[Rollout]) -> np.ndarray:
    ends = np.array([np.asarray(r.target[e])[-1] for r in rollouts for e in r.target])
    xy = ends[:, :2].mean(axis=0) if len(ends) else np.zeros(2)
    if np.linalg.norm(xy) < 1e-6:
        xy = np.array([1.0, 0.0])
    return np.array([*(xy / np.linalg.norm(xy)), 0.0])


def _extend_clips(anim: ma.Animation, end_frame: float) -> None:
    # Every clip lasts the whole page, so that seeking and clamping agree across clips.
    for clip in anim.clips.values():
        for track in clip.tracks.values():
            if track.frames and track.frames[-1] < end_frame:
                track.set_property(end_frame, track.values[-1])


def animate(
    body: Body,
    rollouts: Rollout | Sequence[Rollout],
    *,
    path: str | Path | None = None,
    world: Tabletop | None = None,
    markers: Sequence[Marker] = (),
    ghost: Collection[int] | None = None,
    object_tracks: Mapping[str, tuple[Sequence[float], Sequence[Sequence[float]]]] | None = None,
    fps: float = 30.0,
    pause: float = 0.5,
    title: str | None = None,
) -> str:
    """Write a self-contained meshcat page that plays rollouts one after the other.

    Each rollout's joint angles are keyframed at its own sample times (resampled at ``fps``), rollout
    k starting at :func:`~pmp_schema.viz.timeline.sequence_starts` (its predecessors' durations plus
    ``pause`` each). Every rollout shows its final target per effector (a sphere), its effector paths
    (lines) and, where the attractor moved, its virtual trajectory; they appear when the rollout starts.
    Rollouts listed in ``ghost`` are virtual actions: a translucent copy of the body plays them while
    the solid body holds still. Append ``#t=1.5`` (or ``#t=end``) to the page's URL to open it paused
    at that time (s) of the page's clock.

    Args:
        body: the body the rollouts moved.
        rollouts: one rollout or several, in playing order.
        path: where to write the page; nothing is written if ``None``.
        world: a tabletop whose table and objects are drawn at their current positions.
        markers: extra shapes (obstacles, goals); a marker's label names it for ``object_tracks``.
        ghost: indices into ``rollouts`` of the virtual actions.
        object_tracks: label of a world object or marker -> (times on the page's clock (s), positions
            (N x 3, m)) along which it moves.
        fps: keyframes per second of movement.
        pause: still time between two rollouts (s).
        title: the page's title.

    Returns:
        The page's HTML.

    Raises:
        InvalidParameterError: no rollouts, a bad ghost index, fps or pause, or a malformed track.
        UnknownObjectError: a track names neither a world object nor a marker label.

    """
    rollouts = [rollouts] if isinstance(rollouts, Rollout) else list(rollouts)
    if not rollouts:
        raise InvalidParameterError("animate needs at least one rollout")
    if not (np.isfinite(fps) and fps > 0) or not (np.isfinite(pause) and pause >= 0):
        raise InvalidParameterError(f"fps must be > 0 and pause >= 0 (s), got {fps!r} and {pause!r}")
    segs = timeline.segments(body, rollouts, ghost=set(ghost or ()), pause=pause)
    vis = meshcat.Visualizer(window=StaticWindow(title or f"{body.name}: {len(rollouts)} rollout(s)"))
    anim = ma.Animation(default_framerate=fps)
    parts = visual_parts(body)
    poser = PartPoser(body, parts)
    real = [s for s in segs if not s.ghost]
    rest = (real or segs)[0].q[0]
    _draw_body(vis["robot"], parts, opacity=1.0)
    keys = timeline.keyframes(segs, which="real", fps=fps, rest=rest)
    for name, pose in poser.poses(keys[0][1]).items():
        vis["robot"][_safe(name)].set_transform(pose)
    _key_body(anim, vis["robot"], poser, keys, fps)
    if len(real) < len(segs):
        _draw_body(vis["ghost"], parts, opacity=GHOST_OPACITY)
        vis["ghost"].set_property("visible", False)
        _key_body(anim, vis["ghost"], poser, timeline.keyframes(segs, which="ghost", fps=fps, rest=rest), fps)
        _key_visible(anim, vis["ghost"], timeline.ghost_visibility(segs), fps)
    effectors = list(dict.fromkeys(e for r in rollouts for e in r.x))
    for seg, r in zip(segs, rollouts, strict=True):
        node = vis["rollouts"][str(seg.index)]
        _draw_rollout(node, r, ghost=seg.ghost, effectors=effectors)
        if seg.start > 0:
            node.set_property("visible", False)
            _key_visible(anim, node, [(0.0, False), (seg.start, True)], fps)
    shapes = world_markers(world) if world is not None else {}
    shapes |= {m.label or f"marker_{i}": m for i, m in enumerate(markers)}
    _draw_shapes(vis["scene"], anim, shapes, object_tracks or {}, fps)
    points = [np.asarray(r.x[e]) for r in rollouts for e in r.x]
    points += [np.asarray(r.target[e])[-1:] for r in rollouts for e in r.target]
    points += [np.array([m.centre]) for label, m in shapes.items() if label != "table"]
    origins = np.array([p[:3, 3] for q in (rest, *(s.q[-1] for s in segs))
                        for p in poser.poses(q, moving_only=True).values()])
    if len(origins):
        points.append(origins)
    lowest = [p[2, 3] for p in poser.poses(rest).values()] or [float(np.vstack(points)[:, 2].min())]
    floor = float(min(lowest)) - 0.05
    _frame_workspace(vis, np.vstack(points), front=_front(rollouts), floor=floor)
    _extend_clips(anim, segs[-1].end * fps)
    vis.set_animation(anim, play=True, repetitions=1)
    html = vis.static_html()
    if path is not None:
        Path(path).write_text(html, encoding="utf-8")
    return html
