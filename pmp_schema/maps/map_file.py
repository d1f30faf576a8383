"""The .npz file of a reachability map: written atomically with a checksum, read back trusting nothing.

The file holds a JSON header (format, effectors, grid shape and resolution, how the map was made),
the grid's origin, the effectors' offsets and the four per-point arrays, and a SHA-256 checksum over
all of them. Reading checks the sizes the zip archive declares before anything is decompressed, turns
every failure of the readers (zip, zlib, numpy, JSON) into :class:`CorruptStateError`, compares the
checksum, and then validates the content itself, since a file can be edited and its checksum
recomputed: shapes that fit the grid, finite numbers, ranges.
"""

from __future__ import annotations

import hashlib
import json
import math
import numbers
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pmp_schema.errors import CorruptStateError
from pmp_schema.files import atomic_write, input_file, output_file
from pmp_schema.maps.grids import MAX_POINTS, Grid

if TYPE_CHECKING:
    from pmp_schema.maps.reachability_map import ReachabilityMap

#: Version 2 added the checksum; maps of version 1 are made again (``pmp-schema map``).
FORMAT = "pmp_schema.reachability_map/2"
ARRAYS = ("reached", "residual", "manipulability", "limit_margin")
#: Largest uncompressed size of a map file (bytes): a map of MAX_POINTS points takes 165 MB.
MAX_BYTES = 1 << 30


def _checksum(header: str, arrays: dict[str, np.ndarray]) -> str:
    digest = hashlib.sha256(header.encode("utf-8"))
    for key in sorted(arrays):
        a = np.ascontiguousarray(arrays[key])
        digest.update(f"{key} {a.dtype.str} {a.shape}".encode("ascii"))
        digest.update(a.tobytes())
    return digest.hexdigest()


def save(m: ReachabilityMap, path: object) -> Path:
    """Write ``m`` to ``path`` (".npz" added if missing) atomically; returns the path written.

    Raises:
        MissingPathError: the directory does not exist.
        InvalidParameterError, InvalidTypeError: the path is a directory, not writable, or not a path.

    """
    p = output_file(path, "the map", suffix=".npz")
    header = json.dumps({"format": FORMAT, "effectors": list(m.effectors), "shape": list(m.grid.shape),
                         "resolution": m.grid.resolution, "meta": m.meta})
    arrays = {"origin": np.asarray(m.grid.origin, dtype=float), "offsets": np.asarray(m.offsets, dtype=float),
              **{a: np.asarray(getattr(m, a)) for a in ARRAYS}}
    payload = {**arrays, "header": np.array(header), "checksum": np.array(_checksum(header, arrays))}
    return atomic_write(p, lambda f: np.savez_compressed(f, **payload))


def load(path: object) -> tuple[Grid, tuple[str, ...], np.ndarray, dict[str, np.ndarray], dict]:
    """Read a map file: its grid, effectors, offsets, per-point arrays and meta.

    Raises:
        MissingPathError: no file at ``path``.
        CorruptStateError: truncated, not a map file, of another format, failing its checksum, or
            holding content no map has (shapes that do not fit the grid, NaN, out-of-range values).

    """
    p = input_file(path, "reachability map")
    try:
        data = _read(p)
    except CorruptStateError:
        raise
    except Exception as exc:  # zipfile, zlib, numpy and the OS raise many kinds on damaged files
        raise CorruptStateError(f"cannot read a reachability map from {str(p)!r}: {type(exc).__name__}: "
                                f"{exc}") from None
    missing = [k for k in ("header", "checksum", "origin", "offsets", *ARRAYS) if k not in data]
    if missing:
        raise CorruptStateError(f"{str(p)!r} is not a reachability map of format {FORMAT!r}: it lacks {missing}")
    text, checksum = str(data.pop("header")), str(data.pop("checksum"))
    try:
        header = json.loads(text)
    except ValueError as exc:
        raise CorruptStateError(f"{str(p)!r} has an unreadable map header: {exc}") from None
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        fmt = header.get("format") if isinstance(header, dict) else header
        raise CorruptStateError(f"{str(p)!r} is of format {fmt!r}, not {FORMAT!r}")
    if _checksum(text, data) != checksum:
        raise CorruptStateError(f"checksum mismatch in {str(p)!r}: the file was altered or damaged")
    try:
        return _validated(header, data)
    except CorruptStateError as exc:
        raise CorruptStateError(f"inconsistent map in {str(p)!r}: {exc}") from None


def _read(p: Path) -> dict[str, np.ndarray]:
    with zipfile.ZipFile(p) as zf:
        size = sum(i.file_size for i in zf.infolist())
    if size > MAX_BYTES:
        raise CorruptStateError(f"{str(p)!r} would unpack to {size} bytes, over the limit of {MAX_BYTES}")
    with np.load(p, allow_pickle=False) as f:
        return {k: f[k] for k in f.files}


def _integer(value: object, what: str, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not low <= value <= high:
        raise CorruptStateError(f"{what} = {value!r} is not an integer in [{low}, {high}]")
    return int(value)


def _floats(data: dict[str, np.ndarray], key: str, shape: tuple[int, ...], *, nan: bool = False,
            low: float = -math.inf, high: float = math.inf) -> np.ndarray:
    a = data[key]
    if a.dtype.kind != "f" or a.shape != shape:
        raise CorruptStateError(f"{key} must be floats of shape {shape}, got {a.dtype} {a.shape}")
    values = a[~np.isnan(a)] if nan else a
    if not np.all(np.isfinite(values)) or np.any(values < low) or np.any(values > high):
        raise CorruptStateError(f"{key} must be finite{' or NaN' if nan else ''} in [{low:g}, {high:g}]")
    return np.asarray(a, dtype=float)


def _validated(header: dict, data: dict[str, np.ndarray]) -> tuple[Grid, tuple[str, ...], np.ndarray,
                                                                    dict[str, np.ndarray], dict]:
    effectors, shape, resolution, meta = (header.get(k) for k in ("effectors", "shape", "resolution", "meta"))
    if not isinstance(effectors, list) or len(effectors) not in (1, 2) \
            or not all(isinstance(e, str) and e for e in effectors) or len(set(effectors)) != len(effectors):
        raise CorruptStateError(f"effectors must be one or two distinct names, got {effectors!r}")
    if not isinstance(shape, list) or len(shape) != 3:
        raise CorruptStateError(f"the grid's shape must be three point counts, got {shape!r}")
    dims = tuple(_integer(s, "a grid dimension", 1, MAX_POINTS) for s in shape)
    n = _integer(math.prod(dims), f"the grid's point count {dims}", 1, MAX_POINTS)  # exact: Python integers
    if isinstance(resolution, bool) or not isinstance(resolution, int | float) or not math.isfinite(resolution) \
            or resolution <= 0:
        raise CorruptStateError(f"resolution must be a positive distance (m), got {resolution!r}")
    if not isinstance(meta, dict):
        raise CorruptStateError(f"meta must be a mapping, got {meta!r}")
    origin = _floats(data, "origin", (3,))
    offsets = _floats(data, "offsets", (len(effectors), 3))
    if data["reached"].dtype != bool or data["reached"].shape != (n,):
        raise CorruptStateError(f"reached must be booleans of shape ({n},), got {data['reached'].dtype} "
                                f"{data['reached'].shape}")
    arrays = {"reached": np.asarray(data["reached"]), "residual": _floats(data, "residual", (n,), low=0.0),
              "manipulability": _floats(data, "manipulability", (n,), low=0.0),
              # at most 0.5 (mid-range), NaN where nothing moved; below 0 outside the limits
              "limit_margin": _floats(data, "limit_margin", (n,), nan=True, high=0.5 + 1e-9)}
    grid = Grid(origin, float(resolution), dims)  # type: ignore[arg-type]
    return grid, tuple(effectors), offsets, arrays, meta
