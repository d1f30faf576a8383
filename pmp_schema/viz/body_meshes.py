"""A body's visual meshes as meshcat objects, and where each one sits at a joint configuration.

The triangles come from the collision library's copy of each mesh (Pinocchio loaded it already), so
every sub-mesh of a multi-material .dae is kept, and no mesh file is handed to the browser. COLLADA
files declared ``Y_UP`` (the iCub's) hold Y-up vertices that nobody rotates on the way to a Z-up
scene; they get +90 deg about x, as a Y-up-aware loader would apply.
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

from pmp_schema.robots.body import Body

#: Colour of meshes whose description gives none or black (black vanishes against a dark ground).
DEFAULT_COLOR = (0.78, 0.79, 0.82)

_Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class VisualPart:
    """One visual geometry of a body, ready to draw.

    Attributes:
        name: the geometry object's name (unique in the body).
        geometry: the meshcat geometry (triangles in the part's own frame, m).
        color: RGB in [0, 1].
        offset: 4x4 transform from the geometry object's placement to the drawn vertices.

    """

    name: str
    geometry: mg.Geometry
    color: tuple[float, float, float]
    offset: np.ndarray


@functools.cache
def _declared_y_up(mesh_path: str) -> bool:
    path = Path(mesh_path)
    if path.suffix.lower() != ".dae" or not path.is_file():
        return False
    with path.open("rb") as f:
        head = f.read(8192).decode("utf-8", errors="ignore")
    match = re.search(r"<up_axis>\s*(\w+)\s*</up_axis>", head)
    return bool(match) and match.group(1).upper() == "Y_UP"


def _triangles(mesh: coal.BVHModelBase) -> mg.TriangularMeshGeometry:
    vertices = np.asarray(mesh.vertices(), dtype=np.float32)
    faces = np.empty((mesh.num_tris, 3), dtype=np.uint32)
    for k in range(mesh.num_tris):
        tri = mesh.tri_indices(k)
        faces[k] = (tri[0], tri[1], tri[2])
    # One vertex per corner: the browser's vertex normals are then face normals. Shared corners get
    # normals averaged across the meshes' sharp edges and inconsistent windings, which look crumpled.
    corners = vertices[faces.reshape(-1)]
    return mg.TriangularMeshGeometry(corners, np.arange(len(corners), dtype=np.uint32).reshape(-1, 3))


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


def visual_parts(body: Body) -> list[VisualPart]:
    """The body's visual geometry as meshcat geometries; parts that cannot be drawn are skipped.

    Raises:
        RobotLoadError: the body's meshes cannot be loaded.

    """
    geom_model = body.visual_model
    if geom_model is None:
        return []
    parts = []
    for go in geom_model.geometryObjects:
        shape = go.geometry
        scale = np.diag([*np.asarray(go.meshScale, dtype=float), 1.0])
        if isinstance(shape, coal.BVHModelBase):
            geometry, offset = _triangles(shape), np.eye(4)
            if _declared_y_up(go.meshPath):
                offset = _Y_UP_TO_Z_UP
            # The collision library already applied meshScale to the triangles it loaded.
            scale = np.eye(4)
        else:
            found = _primitive(shape)
            if found is None:
                warnings.warn(f"cannot draw visual {go.name!r} ({type(shape).__name__})", stacklevel=2)
                continue
            geometry, offset = found
        rgb = tuple(float(c) for c in np.asarray(go.meshColor, dtype=float)[:3])
        color = DEFAULT_COLOR if max(rgb) < 0.05 else rgb
        parts.append(VisualPart(go.name, geometry, color, offset @ scale))
    return parts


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
