"""Simple shapes drawn next to a body: targets, obstacles, the table and the objects on it."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import meshcat.geometry as mg
import numpy as np

from pmp_schema.checks import finite_vector
from pmp_schema.errors import InvalidParameterError

if TYPE_CHECKING:
    from pmp_schema.network.contributions import Obstacle
    from pmp_schema.world import ObjectSpec, Tabletop

#: Marker kinds :class:`Marker` accepts.
MARKER_KINDS = ("sphere", "box", "capsule", "cylinder")


@dataclass(frozen=True)
class Marker:
    """A shape to draw, in the body's root frame.

    Attributes:
        kind: "sphere", "box", "capsule" or "cylinder".
        centre: centre (m).
        radius: radius of a sphere, capsule or cylinder (m).
        extents: full extents of a box along its own x, y, z (m).
        length: length of a capsule's or cylinder's axis segment, caps excluded (m).
        axis: direction of a capsule's or cylinder's axis (any length, not zero).
        yaw: rotation of a box about the vertical axis (rad).
        color: RGB in [0, 1].
        opacity: 1 opaque, 0 invisible.
        label: an optional name; markers of the same label replace one another.

    """

    kind: str
    centre: Sequence[float]
    radius: float = 0.0
    extents: Sequence[float] = (0.0, 0.0, 0.0)
    length: float = 0.0
    axis: Sequence[float] = (0.0, 0.0, 1.0)
    yaw: float = 0.0
    color: Sequence[float] = (0.9, 0.3, 0.2)
    opacity: float = 0.6
    label: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in MARKER_KINDS:
            raise InvalidParameterError(f"unknown marker kind {self.kind!r}; known: {', '.join(MARKER_KINDS)}")
        centre = finite_vector(self.centre, 3, "marker centre")
        object.__setattr__(self, "centre", tuple(centre))
        object.__setattr__(self, "color", tuple(finite_vector(self.color, 3, "marker color")))
        object.__setattr__(self, "extents", tuple(finite_vector(self.extents, 3, "marker extents")))
        axis = finite_vector(self.axis, 3, "marker axis")
        if np.linalg.norm(axis) == 0:
            raise InvalidParameterError("marker axis must not be zero")
        object.__setattr__(self, "axis", tuple(axis / np.linalg.norm(axis)))
        if self.kind == "box" and min(self.extents) <= 0:
            raise InvalidParameterError(f"a box marker needs positive extents (m), got {self.extents}")
        if self.kind != "box" and not (math.isfinite(self.radius) and self.radius > 0):
            raise InvalidParameterError(f"a {self.kind} marker needs a positive radius (m), got {self.radius!r}")
        if self.kind in ("capsule", "cylinder") and not (math.isfinite(self.length) and self.length >= 0):
            raise InvalidParameterError(f"a {self.kind} marker needs a length >= 0 (m), got {self.length!r}")
        if not 0.0 <= self.opacity <= 1.0:
            raise InvalidParameterError(f"marker opacity must be in [0, 1], got {self.opacity!r}")


def obstacle_marker(obstacle: Obstacle, *, label: str = "obstacle", color: Sequence[float] = (0.55, 0.55, 0.6),
                    opacity: float = 0.5) -> Marker:
    """The marker of an obstacle field (:class:`~pmp_schema.fields.Obstacle`): its sphere, capsule or box (m)."""
    c = np.asarray(obstacle.centre, dtype=float)
    style = dict(color=color, opacity=opacity, label=label)
    if obstacle.kind == "box":
        return Marker("box", c, extents=tuple(2.0 * np.asarray(obstacle.half_extents)), **style)
    if obstacle.kind == "capsule":
        axis = np.asarray(obstacle.end, dtype=float) - c
        return Marker("capsule", c + axis / 2, radius=obstacle.radius, length=float(np.linalg.norm(axis)),
                      axis=axis if np.linalg.norm(axis) > 0 else (0, 0, 1), **style)
    return Marker("sphere", c, radius=obstacle.radius, **style)


def cut_to(marker: Marker, lo: Sequence[float], hi: Sequence[float]) -> Marker:
    """A box marker (upright, yaw 0) cut to the axis-aligned region [lo, hi] (m); other markers as they are.

    Where a table or a wall is much wider than the reach of the body, the page draws the part where
    the body works. A box that fits, or lies wholly outside the region, is returned as it is.
    """
    if marker.kind != "box" or marker.yaw != 0.0:
        return marker
    c, half = np.asarray(marker.centre), 0.5 * np.asarray(marker.extents)
    a, b = np.maximum(c - half, lo), np.minimum(c + half, hi)
    if np.any(b <= a) or (np.allclose(a, c - half) and np.allclose(b, c + half)):
        return marker
    return Marker("box", 0.5 * (a + b), extents=tuple(b - a), color=marker.color, opacity=marker.opacity,
                  label=marker.label)


def material(color: Sequence[float], opacity: float = 1.0) -> mg.MeshLambertMaterial:
    """A matte material of an RGB colour in [0, 1]."""
    r, g, b = (int(round(255 * float(c))) for c in color[:3])
    return mg.MeshLambertMaterial(color=(r << 16) | (g << 8) | b, opacity=float(opacity),
                                  transparent=opacity < 1.0, depthWrite=opacity >= 1.0)


def capsule_mesh(length: float, radius: float, *, segments: int = 24, rings: int = 8) -> mg.TriangularMeshGeometry:
    """A capsule along z, centred on the origin: a cylinder of ``length`` with hemispherical caps (m)."""
    phi = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    theta = np.linspace(0.0, np.pi / 2, rings + 1)
    rows = []
    for sign in (-1.0, 1.0):
        thetas = theta[::-1] if sign < 0 else theta
        for th in thetas:
            z = sign * (length / 2 + radius * np.sin(th))
            rows.append(np.stack([radius * np.cos(th) * np.cos(phi), radius * np.cos(th) * np.sin(phi),
                                  np.full(segments, z)], axis=1))
    vertices = np.concatenate(rows)
    faces = []
    for r in range(len(rows) - 1):
        for s in range(segments):
            a, b = r * segments + s, r * segments + (s + 1) % segments
            c, d = a + segments, b + segments
            faces += [(a, b, d), (a, d, c)]
    return mg.TriangularMeshGeometry(vertices.astype(np.float32), np.array(faces, dtype=np.uint32))


def _rotation_z_to(axis: np.ndarray) -> np.ndarray:
    z = np.array([0.0, 0.0, 1.0])
    v = np.cross(z, axis)
    c = float(np.dot(z, axis))
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + c)


def marker_object(marker: Marker) -> tuple[mg.Geometry, np.ndarray]:
    """The meshcat geometry of a marker and its 4x4 placement in the root frame (m)."""
    pose = np.eye(4)
    pose[:3, 3] = marker.centre
    if marker.kind == "sphere":
        return mg.Sphere(marker.radius), pose
    if marker.kind == "box":
        c, s = math.cos(marker.yaw), math.sin(marker.yaw)
        pose[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
        return mg.Box(tuple(marker.extents)), pose
    pose[:3, :3] = _rotation_z_to(np.asarray(marker.axis))
    if marker.kind == "capsule":
        return capsule_mesh(marker.length, marker.radius), pose
    # meshcat's cylinder runs along its y axis.
    pose[:3, :3] = pose[:3, :3] @ np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
    return mg.Cylinder(marker.length, marker.radius), pose


def polyline(points: np.ndarray, color: Sequence[float], *, width: float = 2.0) -> mg.Line:
    """A line through ``points`` (N x 3, m)."""
    r, g, b = (int(round(255 * float(c))) for c in color[:3])
    pts = np.asarray(points, dtype=np.float32).T
    return mg.Line(mg.PointsGeometry(pts), mg.LineBasicMaterial(color=(r << 16) | (g << 8) | b, linewidth=width))


def object_marker(spec: ObjectSpec, position: Sequence[float]) -> Marker:
    """The marker of a table-top object (a world's ``ObjectSpec``) centred at ``position`` (m)."""
    ex, ey, ez = spec.extents
    color, name = spec.color, spec.name
    if spec.kind == "ball":
        return Marker("sphere", position, radius=ex / 2, color=color, opacity=1.0, label=name)
    if spec.kind == "cylinder":
        return Marker("cylinder", position, radius=ex / 2, length=ez, color=color, opacity=1.0, label=name)
    return Marker("box", position, extents=(ex, ey, ez), yaw=spec.yaw,
                  color=color, opacity=1.0, label=name)


def world_markers(world: Tabletop) -> dict[str, Marker]:
    """A tabletop world's table (label "table") and objects (labelled by name) at their current positions."""
    table = world.table
    (x0, x1), (y0, y1) = table.x_range, table.y_range
    out = {"table": Marker("box", ((x0 + x1) / 2, (y0 + y1) / 2, table.height - table.thickness / 2),
                           extents=(x1 - x0, y1 - y0, table.thickness), color=(0.62, 0.47, 0.32),
                           opacity=1.0, label="table")}
    for name in world.objects:
        out[name] = object_marker(world.spec(name), world.object_position(name))
    return out
