"""A self-contained meshcat page of rollouts played one after the other, with targets, paths and objects."""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import meshcat
import meshcat.geometry as mg
import numpy as np

from pmp_schema.checks import finite_vector
from pmp_schema.errors import InvalidParameterError, InvalidTypeError
from pmp_schema.files import atomic_write, output_file
from pmp_schema.network.contributions.obstacle import Obstacle
from pmp_schema.network.rollout import Rollout
from pmp_schema.robots.body import Body
from pmp_schema.viz import page_scene, rollout_scene
from pmp_schema.viz.body_meshes import VisualPart
from pmp_schema.viz.markers import Marker
from pmp_schema.viz.page_scene import GHOST_OPACITY
from pmp_schema.viz.static_window import StaticWindow

if TYPE_CHECKING:
    from pmp_schema.world import Tabletop

__all__ = ["GHOST_OPACITY", "animate", "page_title"]


def page_title(body: Body, rollouts: Sequence[Rollout], title: str | None = None) -> str:
    """The title a page (and the live viewer playing the same rollouts) shows: ``title``, or the body's name."""
    return title or f"{body.name}: {len(rollouts)} rollout(s)"


def _cloned_ghost(window: StaticWindow, robot: meshcat.Visualizer) -> page_scene.GhostDrawer:
    def draw(vis: meshcat.Visualizer, parts: Sequence[VisualPart]) -> None:
        for part in parts:
            for k in range(len(part.pieces)):
                name = f"{page_scene.safe(part.name)}/p{k}"
                window.clone(robot[name].path.lower(), vis[name].path.lower(), GHOST_OPACITY)
    return draw


def _three(p: np.ndarray) -> list[float]:
    # meshcat's camera lives in a frame turned +90 deg about x (three.js is y-up).
    return [float(p[0]), float(p[2]), float(-p[1])]


def _inset(window: StaticWindow, framing: rollout_scene.Framing, close_up: tuple[Sequence[float], float]) -> None:
    centre = finite_vector(close_up[0], 3, "close-up centre")
    radius = float(close_up[1])
    if not (np.isfinite(radius) and radius > 0):
        raise InvalidParameterError(f"close-up radius must be > 0 (m), got {close_up[1]!r}")
    # From in front of the region (away from the robot's root, where the arms come from) and above.
    away = np.array([*centre[:2], 0.0])
    away = away / np.linalg.norm(away) if np.linalg.norm(away) > 1e-6 else np.array([-1.0, 0.0, 0.0])
    view = away + np.array([0.0, 0.0, 0.35])
    view /= np.linalg.norm(view)
    shifted = centre - framing.centre
    window.inset = {"position": _three(shifted + view * 1.2 * radius / np.tan(np.radians(37.5))),
                    "target": _three(shifted), "fade": ["/meshcat/robot", "/meshcat/ghost"]}


def animate(
    body: Body,
    rollouts: Rollout | Sequence[Rollout],
    *,
    path: str | Path | None = None,
    world: Tabletop | None = None,
    markers: Sequence[Marker] = (),
    obstacles: Sequence[Obstacle] = (),
    ghost: Collection[int] | None = None,
    object_tracks: Mapping[str, tuple[Sequence[float], Sequence[Sequence[float]]]] | None = None,
    fps: float = 30.0,
    pause: float = 0.5,
    title: str | None = None,
    close_up: tuple[Sequence[float], float] | None = None,
    close_up_caption: str = "close-up",
    clouds: Mapping[str, tuple[np.ndarray, np.ndarray, float]] | None = None,
) -> str:
    """Write a self-contained meshcat page that plays rollouts one after the other.

    Each rollout's joint angles are keyframed at its own sample times (resampled at ``fps``), rollout
    k starting at :func:`~pmp_schema.viz.timeline.sequence_starts` (its predecessors' durations plus
    ``pause`` each). While a rollout plays, the page shows its final target per effector (a sphere),
    its effector paths (lines) and, where the attractor moved, its virtual trajectory. Rollouts listed
    in ``ghost`` are virtual actions: a translucent copy of the body plays them while the solid body
    holds still. The page has a title, a legend of every colour and mark, the page's clock, meshcat's
    animation controls (play, pause, scrub) opened, labels next to objects and a camera that frames the
    whole robot and scene. Append ``#t=1.5`` (or ``#t=end``) to the page's URL to open it paused at that
    time (s) of the page's clock.

    Args:
        body: the body the rollouts moved.
        rollouts: one rollout or several, in playing order.
        path: where to write the page; nothing is written if ``None``.
        world: a tabletop whose table and objects are drawn at their current positions.
        markers: extra shapes (obstacles, goals); a marker's label names it for ``object_tracks``.
        obstacles: obstacle fields the movements were given (:class:`~pmp_schema.fields.Obstacle`), drawn
            as "obstacle 1", ...; a box wider than where the body works (a table) is drawn cut to it.
        ghost: indices into ``rollouts`` of the virtual actions.
        object_tracks: label of a world object or marker -> (times on the page's clock (s), positions
            (N x 3, m)) along which it moves.
        fps: keyframes per second of movement.
        pause: still time between two rollouts (s).
        title: the page's title.
        close_up: (centre (m, root frame), radius (m)) of a region shown in an inset view, e.g. an insertion.
        close_up_caption: the inset's caption.
        clouds: name -> (points (N x 3, m), colours (N x 3, RGB in [0, 1]), point size (m)): point
            clouds drawn still, e.g. a reachability map.

    Returns:
        The page's HTML.

    Raises:
        InvalidParameterError: no rollouts, a bad ghost index, fps, pause or close-up, or a malformed track.
        InvalidTypeError: rollouts, markers or ghost indices of the wrong type.
        LimitExceededError: more keyframes (fps x the page's duration) than ``MAX_FRAMES``.
        MissingPathError: the folder of ``path`` does not exist (checked before any work).
        UnknownObjectError: a track names neither a world object nor a marker label.

    """
    out = None if path is None else output_file(path, "the page")  # before any work
    rollouts = [rollouts] if isinstance(rollouts, Rollout) else listed_rollouts(rollouts)
    window = StaticWindow()
    vis = meshcat.Visualizer(window=window)
    drawn = rollout_scene.draw(vis, body, rollouts, world=world, markers=markers, obstacles=obstacles,
                               ghost=ghost or (),
                               object_tracks=object_tracks, fps=fps, pause=pause,
                               ghost_drawer=_cloned_ghost(window, vis["robot"]))
    window.title = page_title(body, rollouts, title)  # once the body is known to be one
    window.legend = drawn.key.legend
    window.labels = list(drawn.key.labels.items())
    window.duration = drawn.duration
    if close_up is not None:
        _inset(window, drawn.framing, close_up)
        window.inset_caption = close_up_caption
    for name, (points, colors, size) in (clouds or {}).items():
        vis["pmp"]["clouds"][page_scene.safe(name)].set_object(mg.PointCloud(
            np.asarray(points, dtype=np.float32).T, np.asarray(colors, dtype=np.float32).T, size=float(size)))
    vis.set_animation(drawn.animation, play=True, repetitions=1)
    html = vis.static_html()
    if out is not None:
        atomic_write(out, lambda f: f.write(html.encode("utf-8")))
    return html


def listed_rollouts(rollouts: object) -> list[object]:
    """Rollouts as a list (their types are checked by the drawing), or InvalidTypeError for a non-sequence."""
    if isinstance(rollouts, str | bytes) or not isinstance(rollouts, Sequence):
        raise InvalidTypeError(f"rollouts must be a Rollout or a list of them, got {rollouts!r}")
    return list(rollouts)
