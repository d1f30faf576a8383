"""Indexed triangles with vertex normals, quantised for the browser: a meshcat geometry a third the size.

Positions travel as 16-bit integers over the mesh's bounding box (a 20 cm part: 3 um steps), normals as
8-bit integers (0.5 deg steps), both as WebGL's normalised attributes; the object's matrix maps them back
to metres. Corners that agree after quantisation are one vertex, so shading is the normals', not the faces'.
"""

from __future__ import annotations

from typing import Any

import meshcat.geometry as mg
import numpy as np
import umsgpack

from pmp_schema.errors import InvalidParameterError

_INT16 = 32767
_INT8 = 127
_EXT = {np.dtype(np.int8): ("Int8Array", 0x11), np.dtype(np.int16): ("Int16Array", 0x13),
        np.dtype(np.uint16): ("Uint16Array", 0x14), np.dtype(np.uint32): ("Uint32Array", 0x16)}


def _attribute(array: np.ndarray, *, normalized: bool) -> dict[str, Any]:
    name, code = _EXT[array.dtype]
    return {"itemSize": int(array.shape[1]) if array.ndim == 2 else 1, "type": name,
            "array": umsgpack.Ext(code, np.ascontiguousarray(array).tobytes()), "normalized": normalized}


class PackedMesh(mg.Geometry):
    """A triangle mesh with per-vertex normals, quantised.

    Args:
        vertices: (N, 3) positions (m).
        faces: (M, 3) vertex indices, counter-clockwise seen from outside.
        normals: (N, 3) vertex normals (any length, not zero).

    Raises:
        InvalidParameterError: shapes that do not match, non-finite values or indices out of range.

    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray) -> None:
        super().__init__()
        v = np.asarray(vertices, dtype=float)
        f = np.asarray(faces)
        n = np.asarray(normals, dtype=float)
        if v.ndim != 2 or v.shape[1] != 3 or n.shape != v.shape or f.ndim != 2 or f.shape[1] != 3:
            raise InvalidParameterError(f"a mesh needs vertices (N, 3), normals (N, 3) and faces (M, 3), "
                                        f"got {v.shape}, {n.shape} and {f.shape}")
        if not (np.all(np.isfinite(v)) and np.all(np.isfinite(n))) or (f.size and (f.min() < 0 or f.max() >= len(v))):
            raise InvalidParameterError("mesh vertices and normals must be finite and faces index the vertices")
        lo, hi = (v.min(axis=0), v.max(axis=0)) if len(v) else (np.zeros(3), np.zeros(3))
        self.centre = 0.5 * (lo + hi)
        self.half = np.maximum(0.5 * (hi - lo), 1e-9)
        pos = np.round((v - self.centre) / self.half * _INT16).astype(np.int16)
        # The object's matrix scales by `half`; three.js turns normals by its inverse transpose, so the
        # stored normal is the true one scaled by `half` (then renormalised).
        scaled = n * self.half
        length = np.linalg.norm(scaled, axis=1, keepdims=True)
        nrm = np.round(np.divide(scaled, length, out=np.zeros_like(scaled), where=length > 0) * _INT8).astype(np.int8)
        keys = np.concatenate([pos.view(np.uint8).reshape(len(v), 6), nrm.view(np.uint8).reshape(len(v), 3)], axis=1)
        unique, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
        self.positions = pos[first]
        self.normals = nrm[first]
        self.faces = inverse.reshape(-1)[f].astype(np.uint16 if len(unique) <= 65535 else np.uint32)

    @property
    def n_vertices(self) -> int:
        """Number of distinct vertices sent."""
        return len(self.positions)

    def vertices_m(self) -> np.ndarray:
        """The vertices as the browser draws them (m): dequantised, (N, 3)."""
        return self.positions.astype(float) / _INT16 * self.half + self.centre

    def normals_unit(self) -> np.ndarray:
        """The browser's unit normals in the mesh's frame, after the object's scaling, (N, 3)."""
        n = self.normals.astype(float) / _INT8 / self.half
        return n / np.linalg.norm(n, axis=1, keepdims=True).clip(1e-12)

    def intrinsic_transform(self) -> np.ndarray:
        """The object's matrix, transposed: meshcat writes it row by row and three.js reads it by columns."""
        m = np.diag([*self.half, 1.0])
        m[:3, 3] = self.centre
        return m.T

    def lower(self, object_data: Any) -> dict[str, Any]:
        """The three.js BufferGeometry JSON of the mesh."""
        return {
            "uuid": self.uuid,
            "type": "BufferGeometry",
            "data": {
                "attributes": {"position": _attribute(self.positions, normalized=True),
                               "normal": _attribute(self.normals, normalized=True)},
                "index": _attribute(self.faces.reshape(-1), normalized=False),
            },
        }
