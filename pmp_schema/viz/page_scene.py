"""Draw rollouts, a body, its ghost, targets and objects onto any meshcat visualizer (a page or a live server).

What is drawn is also described (:class:`SceneKey`): a legend entry per kind of thing shown and a label
per object, which a page overlays on the 3-D view and a live viewer prints.
"""

from __future__ import annotations

import colorsys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import meshcat
import meshcat.animation as ma
import meshcat.geometry as mg
import numpy as np

from pmp_schema.errors import InvalidParameterError, UnknownObjectError
from pmp_schema.network.rollout import Rollout
from pmp_schema.viz.body_meshes import PartPoser, VisualPart
from pmp_schema.viz.markers import Marker, marker_object, material, polyline

#: Opacity of the body that plays virtual (simulated, not executed) actions.
GHOST_OPACITY = 0.3
EFFECTOR_COLORS = ((0.85, 0.2, 0.15), (0.15, 0.35, 0.85), (0.1, 0.65, 0.3), (0.8, 0.55, 0.1))
_PATH_COLOR_MIX = 0.35  # effector paths: the effector's colour, lightened


@dataclass(frozen=True)
class LegendEntry:
    """One line of a page's legend.

    Attributes:
        label: what the mark means.
        color: RGB in [0, 1].
        style: "solid" (a body or object), "ghost" (translucent), "line" (a path), "dot" (a target).

    """

    label: str
    color: tuple[float, float, float]
    style: str


@dataclass
class SceneKey:
    """What a drawn scene shows: legend entries, and the label of each labelled node.

    Attributes:
        legend: the legend, in drawing order (no duplicates).
        labels: meshcat path of a node -> the text shown next to it.

    """

    legend: list[LegendEntry] = field(default_factory=list)
    labels: dict[str, str] = field(default_factory=dict)

    def add(self, label: str, color: Sequence[float], style: str) -> None:
        """Add a legend entry unless one with the same label is there."""
        if all(e.label != label for e in self.legend):
            self.legend.append(LegendEntry(label, tuple(float(c) for c in color[:3]), style))  # type: ignore[arg-type]


#: How pages and figures name robots whose descriptions name them in lower case.
DISPLAY_NAMES = {"icub": "iCub", "panda": "Panda", "ur5": "UR5", "ur10": "UR10", "talos": "TALOS"}


def display_name(robot: str) -> str:
    """A robot's name as a title writes it."""
    return DISPLAY_NAMES.get(robot, robot)


def safe(name: str) -> str:
    """A geometry or object name as one meshcat path element."""
    return name.replace("/", "_")


def phong(color: Sequence[float], opacity: float = 1.0) -> mg.MeshPhongMaterial:
    """A slightly glossy material of an RGB colour in [0, 1], as a robot's shell looks."""
    r, g, b = (int(round(255 * float(c))) for c in color[:3])
    return mg.MeshPhongMaterial(color=(r << 16) | (g << 8) | b, opacity=float(opacity), transparent=opacity < 1.0,
                                depthWrite=opacity >= 1.0, shininess=30)


def draw_body(vis: meshcat.Visualizer, parts: Sequence[VisualPart], *, opacity: float) -> None:
    """Every piece of every part, each under ``vis[part][p<k>]`` so that the part's node carries the pose."""
    for part in parts:
        for k, piece in enumerate(part.pieces):
            vis[safe(part.name)][f"p{k}"].set_object(mg.Mesh(piece.geometry, phong(piece.color, opacity)))


def key_body(anim: ma.Animation, vis: meshcat.Visualizer, poser: PartPoser,
             keys: Sequence[tuple[float, np.ndarray]], fps: float) -> None:
    """Keyframe each part's pose at (page time (s), q) keys."""
    for t, q in keys:
        with anim.at_frame(vis, t * fps) as frame:
            for name, pose in poser.poses(q).items():
                frame[safe(name)].set_transform(pose)


def key_visible(anim: ma.Animation, vis: meshcat.Visualizer, steps: Sequence[tuple[float, bool]],
                fps: float) -> None:
    """Keyframe a node's visibility at (page time (s), visible) steps."""
    for t, visible in steps:
        anim.at_frame(vis, t * fps).set_property("visible", "boolean", bool(visible))


def _lighten(color: Sequence[float], mix: float) -> tuple[float, float, float]:
    return tuple(float(c + (1.0 - c) * mix) for c in color)  # type: ignore[return-value]


def draw_rollout(vis: meshcat.Visualizer, rollout: Rollout, key: SceneKey, *, ghost: bool,
                 effectors: Sequence[str]) -> None:
    """A rollout's final target per effector (a sphere), effector paths and moving attractor (lines)."""
    opacity = GHOST_OPACITY + 0.2 if ghost else 0.9
    for e, x in rollout.x.items():
        color = EFFECTOR_COLORS[effectors.index(e) % len(EFFECTOR_COLORS)]
        target = np.asarray(rollout.target[e], dtype=float)
        geometry, pose = marker_object(Marker("sphere", target[-1], radius=0.015))
        vis[f"{safe(e)}/target"].set_object(geometry, material(color, opacity))
        vis[f"{safe(e)}/target"].set_transform(pose)
        key.add(f"{e}: target of the movement playing", color, "dot")
        path_color = _lighten(color, _PATH_COLOR_MIX)
        vis[f"{safe(e)}/path"].set_object(polyline(np.asarray(x), path_color))
        key.add(f"{e}: its path", path_color, "line")
        if np.max(np.linalg.norm(target - target[-1], axis=1)) > 1e-3:
            vis[f"{safe(e)}/virtual_trajectory"].set_object(polyline(target, _lighten(color, 0.7), width=3.0))
            key.add("an effector's moving attractor (virtual trajectory; palest line)", _lighten(color, 0.7), "line")


def distinct_colors(shapes: Mapping[str, Marker]) -> dict[str, Marker]:
    """The shapes, each object that repeats an earlier one's colour turned in hue until it differs."""
    out: dict[str, Marker] = {}
    used: list[tuple[float, ...]] = []
    for label, m in shapes.items():
        color = tuple(m.color)
        h, light, s = colorsys.rgb_to_hls(*color)
        for step in range(1, 7):
            if all(np.linalg.norm(np.subtract(color, u)) >= 0.3 for u in used):
                break
            color = colorsys.hls_to_rgb((h + 0.14 * step) % 1.0, min(max(light, 0.35), 0.65), max(s, 0.5))
        used.append(color)
        out[label] = Marker(m.kind, m.centre, radius=m.radius, extents=m.extents, length=m.length, axis=m.axis,
                            yaw=m.yaw, color=color, opacity=m.opacity, label=m.label)
    return out


def draw_shapes(vis: meshcat.Visualizer, anim: ma.Animation, shapes: Mapping[str, Marker],
                tracks: Mapping[str, tuple[Sequence[float], Sequence[Sequence[float]]]], fps: float,
                key: SceneKey) -> None:
    """World objects and markers, each at ``vis[label]``, moved along their tracks (page time (s), m)."""
    unknown = [n for n in tracks if n not in shapes]
    if unknown:
        raise UnknownObjectError(unknown[0], shapes)
    for label, marker in shapes.items():
        geometry, pose = marker_object(marker)
        node = vis[safe(label)]
        # The shape sits in its own node's frame, so that a track can move the node alone.
        node["shape"].set_object(geometry, material(marker.color, marker.opacity))
        local = pose.copy()
        local[:3, 3] = 0.0
        node["shape"].set_transform(local)
        place = np.eye(4)
        place[:3, 3] = pose[:3, 3]
        node.set_transform(place)
        key.add(label, marker.color, "solid" if marker.opacity >= 0.99 else "ghost")
        if label != "table":
            key.labels[node.path.lower()] = label
    for label, (times, positions) in tracks.items():
        t = np.asarray(times, dtype=float)
        p = np.asarray(positions, dtype=float)
        if t.ndim != 1 or p.shape != (t.size, 3) or t.size == 0 or not np.all(np.isfinite(p)):
            raise InvalidParameterError(f"object track {label!r} needs times (N,) and positions (N, 3), "
                                        f"got {t.shape} and {p.shape}")
        for ti, pi in zip(t, p, strict=True):
            place = np.eye(4)
            place[:3, 3] = pi
            anim.at_frame(vis[safe(label)], float(ti) * fps).set_transform(place)


def extend_clips(anim: ma.Animation, end_frame: float) -> None:
    """Make every clip last the whole page, so that seeking and clamping agree across clips."""
    for clip in anim.clips.values():
        for track in clip.tracks.values():
            if track.frames and track.frames[-1] < end_frame:
                track.set_property(end_frame, track.values[-1])


GhostDrawer = Callable[[meshcat.Visualizer, Sequence[VisualPart]], None]
