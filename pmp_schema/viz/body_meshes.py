"""A body's visual meshes as meshcat objects, and where each one sits at a joint configuration.

Each mesh file (.dae, .stl, .obj) is read whole: every sub-mesh of a multi-material COLLADA file is
kept, with its diffuse colour. Normals are averaged over faces that meet at less than 30 deg (the
iCub's files carry per-face normals on their shells, which look faceted). COLLADA files declared
``Y_UP`` (the iCub's) hold Y-up vertices that Pinocchio places as they are; they get +90 deg about x,
as a Y-up-aware loader would apply. Meshes travel to the browser as indexed, quantised triangles
(:class:`~pmp_schema.viz.mesh_geometry.PackedMesh`).
"""

from __future__ import annotations

import functools
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import coal
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
import trimesh

from pmp_schema.robots.body import Body
from pmp_schema.viz.mesh_geometry import PackedMesh

#: Colour of meshes whose description gives none or black (black vanishes against a dark ground).
DEFAULT_COLOR = (0.78, 0.79, 0.82)

_Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class Piece:
    """One single-material geometry of a visual part.

    Attributes:
        geometry: the meshcat geometry, in the part's frame (m).
        color: RGB in [0, 1].

    """

    geometry: mg.Geometry
    color: tuple[float, float, float]


@dataclass(frozen=True)
class VisualPart:
    """One visual geometry object of a body, ready to draw.

    Attributes:
        name: the geometry object's name (unique in the body).
        pieces: its single-material geometries (one for a primitive, one per material for a mesh file),
            largest first.
        offset: 4x4 transform from the geometry object's placement to the drawn vertices.

    """

    name: str
    pieces: tuple[Piece, ...]
    offset: np.ndarray

    @property
    def color(self) -> tuple[float, float, float]:
        """The colour of the part's largest piece (RGB in [0, 1])."""
        return self.pieces[0].color


@functools.cache
def _declared_y_up(mesh_path: str) -> bool:
    path = Path(mesh_path)
    if path.suffix.lower() != ".dae" or not path.is_file():
        return False
    with path.open("rb") as f:
        head = f.read(8192).decode("utf-8", errors="ignore")
    match = re.search(r"<up_axis>\s*(\w+)\s*</up_axis>", head)
    return bool(match) and match.group(1).upper() == "Y_UP"


def _visual_color(visual: object) -> tuple[float, float, float] | None:
    material = getattr(visual, "material", None)
    rgba = getattr(material, "main_color", None) if material is not None else getattr(visual, "main_color", None)
    if rgba is None:
        return None
    rgb = tuple(float(c) / 255.0 for c in np.asarray(rgba)[:3])
    return rgb if max(rgb) >= 0.05 else None  # type: ignore[return-value]


def _smooth(mesh: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    merged = trimesh.Trimesh(mesh.vertices, mesh.faces, process=True)
    # smooth_shaded splits vertices at creases above 30 deg and averages normals within each region.
    shaded = merged.smooth_shaded if len(merged.faces) else merged
    return np.asarray(shaded.vertices), np.asarray(shaded.faces), np.asarray(shaded.vertex_normals)


@functools.cache
def _file_meshes(mesh_path: str) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray, tuple | None], ...]:
    """(vertices, faces, vertex normals, colour or None) of every sub-mesh of a mesh file, in file units."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = trimesh.load(mesh_path, force="scene", process=False)
    out = []
    for node in scene.graph.nodes_geometry:
        transform, name = scene.graph[node]
        mesh = scene.geometry[name]
        if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
            continue
        color = _visual_color(mesh.visual)
        mesh = mesh.copy()
        mesh.apply_transform(transform)
        out.append((*_smooth(mesh), color))
    return tuple(out)


def _mesh_pieces(go: pin.GeometryObject, fallback: tuple[float, float, float]) -> tuple[Piece, ...]:
    scale = np.asarray(go.meshScale, dtype=float)
    try:
        meshes = _file_meshes(go.meshPath)
    except (OSError, ValueError, KeyError, ImportError) as exc:
        warnings.warn(f"reading {go.meshPath!r} failed ({exc}); drawing its triangles as loaded", stacklevel=3)
        meshes = ()
    if not meshes:
        shape = go.geometry
        faces = np.array([list(shape.tri_indices(k)) for k in range(shape.num_tris)], dtype=np.int64)
        # The collision library already applied meshScale to the triangles it loaded.
        vertices, faces, normals = _smooth(trimesh.Trimesh(np.asarray(shape.vertices()), faces, process=False))
        meshes, scale = ((vertices, faces, normals, None),), np.ones(3)
    pieces = [Piece(PackedMesh(v * scale, f, n / scale), color or fallback) for v, f, n, color in meshes]
    return tuple(sorted(pieces, key=lambda p: -p.geometry.n_vertices))


def _primitive(shape: coal.ShapeBase) -> tuple[mg.Geometry, np.ndarray] | None:
    eye = np.eye(4)
    if isinstance(shape, coal.Box):
        return mg.Box(tuple(float(v) for v in 2.0 * np.asarray(shape.halfSide))), eye
    if isinstance(shape, coal.Sphere):
        return mg.Sphere(float(shape.radius)), eye
    if isinstance(shape, coal.Cylinder | coal.Capsule):
        # meshcat's cylinder runs along y; ours along z. A capsule is drawn as its cylinder plus caps.
        turn = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])
        length = 2.0 * float(shape.halfLength)
        if isinstance(shape, coal.Capsule):
            from pmp_schema.viz.markers import capsule_mesh

            return capsule_mesh(length, float(shape.radius)), eye
        return mg.Cylinder(length, float(shape.radius)), turn
    return None


def _parts_of(geom_model: pin.GeometryModel) -> tuple[VisualPart, ...]:
    parts = []
    for go in geom_model.geometryObjects:
        shape = go.geometry
        rgb = tuple(float(c) for c in np.asarray(go.meshColor, dtype=float)[:3])
        given = rgb if max(rgb) >= 0.05 else None
        if isinstance(shape, coal.BVHModelBase):
            pieces = _mesh_pieces(go, given or DEFAULT_COLOR)
            if given is not None:  # the description's own colour overrides the file's
                pieces = tuple(Piece(p.geometry, given) for p in pieces)
            offset = _Y_UP_TO_Z_UP if _declared_y_up(go.meshPath) else np.eye(4)
        else:
            found = _primitive(shape)
            if found is None:
                warnings.warn(f"cannot draw visual {go.name!r} ({type(shape).__name__})", stacklevel=3)
                continue
            geometry, offset = found
            offset = offset @ np.diag([*np.asarray(go.meshScale, dtype=float), 1.0])
            pieces = (Piece(geometry, given or DEFAULT_COLOR),)
        parts.append(VisualPart(go.name, pieces, offset))
    return tuple(parts)


_PARTS: dict[int, tuple[pin.GeometryModel, tuple[VisualPart, ...]]] = {}


def visual_parts(body: Body) -> list[VisualPart]:
    """The body's visual geometry as meshcat geometries; parts that cannot be drawn are skipped.

    Geometries are read once per body and shared by every page drawn of it.

    Raises:
        RobotLoadError: the body's meshes cannot be loaded.

    """
    geom_model = body.visual_model
    if geom_model is None:
        return []
    cached = _PARTS.get(id(geom_model))
    if cached is None or cached[0] is not geom_model:
        # The model is kept with its parts, so that its id cannot be reused while the entry lives.
        cached = _PARTS[id(geom_model)] = (geom_model, _parts_of(geom_model))
    return list(cached[1])


class PartPoser:
    """World transforms of a body's visual parts at joint configurations."""

    def __init__(self, body: Body, parts: list[VisualPart]) -> None:
        self._body = body
        self._geom_model = body.visual_model
        self._geom_data = pin.GeometryData(self._geom_model) if self._geom_model is not None else None
        self._index = {p.name: self._geom_model.getGeometryId(p.name) for p in parts} if parts else {}
        self._offset = {p.name: p.offset for p in parts}

    def poses(self, q: np.ndarray, *, moving_only: bool = False) -> dict[str, np.ndarray]:
        """Part name -> 4x4 transform in the root frame (m) at configuration ``q`` (rad or m).

        Args:
            q: joint configuration (rad or m).
            moving_only: leave out the parts fixed to the root (an iCub's locked legs).

        """
        if not self._index:
            return {}
        model, data = self._body.model, self._body.data
        pin.forwardKinematics(model, data, np.asarray(q, dtype=float))
        pin.updateGeometryPlacements(model, data, self._geom_model, self._geom_data)
        geoms = self._geom_model.geometryObjects
        return {name: self._geom_data.oMg[i].homogeneous @ self._offset[name] for name, i in self._index.items()
                if not (moving_only and geoms[i].parentJoint == 0)}
