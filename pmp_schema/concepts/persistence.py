"""Saving and loading a learnt concept network: one .npz file, checksummed, written atomically.

The file holds the sensory weights of every map as arrays and everything else (settings, labels, map
topology, hub bindings, the random generator's state) as one JSON document, plus a SHA-256 checksum
over all of it. It is written atomically (see :mod:`pmp_schema.files`): a crash mid-write leaves the
previous file intact.

Loading trusts nothing: any failure to read becomes :class:`CorruptStateError`, and the content is
validated after the checksum (a file can be edited and its checksum recomputed): finite weights and
parameters, neuron indices in range, consistent sizes.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import zipfile
from pathlib import Path

import numpy as np

from pmp_schema.concepts.dynamics import Dynamics
from pmp_schema.concepts.network import ConceptNetwork
from pmp_schema.errors import CorruptStateError
from pmp_schema.files import atomic_write, input_file, output_file

FORMAT = "pmp_schema.concepts.ConceptNetwork"
#: Version 2: size is two maps (magnitude, proportion); version-1 files had one size map.
VERSION = 2
#: Largest uncompressed size of a state file (bytes): a damaged or hostile file cannot exhaust memory.
MAX_BYTES = 1 << 30
#: Largest hub pool (neurons) a loaded state may declare.
MAX_NEURONS = 1_000_000


def _checksum(meta: str, arrays: dict[str, np.ndarray]) -> str:
    digest = hashlib.sha256(meta.encode("utf-8"))
    for key in sorted(arrays):
        a = np.ascontiguousarray(arrays[key], dtype=float)
        digest.update(key.encode("utf-8"))
        digest.update(str(a.shape).encode("ascii"))
        digest.update(a.tobytes())
    return digest.hexdigest()


def save(cn: ConceptNetwork, path: Path) -> None:
    """Write a network's learnt state to ``path`` atomically.

    Args:
        cn: the network.
        path: target file (conventionally ``*.npz``); its directory must exist. An existing file
            keeps its mode; a new one gets the usual mode (0666 less the umask).

    Raises:
        MissingPathError: the directory does not exist.
        InvalidParameterError: ``path`` is a directory or cannot be written.

    """
    path = output_file(path, "the concept state")
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "settings": {
            "seed": cn.seed,
            "threshold": cn.threshold,
            "b_rest": cn.b_rest,
            "b_imagine": cn.b_imagine,
            "b_explore": cn.b_explore,
            "b_return": cn.b_return,
            "b": cn.b,
            "dynamics": dataclasses.asdict(cn.dynamics),
        },
        "maps": {
            m: {
                "sigma": s.sigma,
                "grow_below": s.grow_below,
                "learning_rate": s.learning_rate,
                "labels": s.labels,
                "edges": sorted(s.edges),
            }
            for m, s in cn.maps.items()
        },
        "provincial": cn.provincial.state(),
        "connector": cn.connector.state(),
        "rng": cn.rng.bit_generator.state,
    }
    text = json.dumps(meta, sort_keys=True)
    arrays = {f"weights_{m}": np.asarray(s.weights, dtype=float) for m, s in cn.maps.items()}
    payload = {**arrays, "meta": np.array(text), "checksum": np.array(_checksum(text, arrays))}
    atomic_write(path, lambda f: np.savez(f, **payload))


def load(path: Path) -> ConceptNetwork:
    """Read a network saved by :func:`save`.

    Raises:
        MissingPathError: if there is no file at ``path`` (also a FileNotFoundError).
        CorruptStateError: if the file is truncated, corrupt, of another format or version, fails
            its checksum, or holds content no saved network has (indices out of range, NaN).

    """
    path = input_file(path, "saved concept network")
    try:
        data, text, checksum, meta = _read(path)
    except CorruptStateError:
        raise
    except Exception as e:  # numpy's and zipfile's readers raise many kinds on damaged headers
        raise CorruptStateError(f"cannot read concept state {str(path)!r}: {type(e).__name__}: {e}") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT or meta.get("version") != VERSION:
        raise CorruptStateError(f"{str(path)!r} is not a version-{VERSION} concept state")
    if _checksum(text, data) != checksum:
        raise CorruptStateError(f"checksum mismatch in {str(path)!r}: the file was altered or damaged")
    try:
        for hub in ("provincial", "connector"):  # before the pools are allocated
            _finite(meta[hub]["capacity"], f"hub {hub} capacity", 1, MAX_NEURONS)
        cn = _build(meta, data)
        _validate(cn)
    except CorruptStateError as e:
        raise CorruptStateError(f"inconsistent concept state in {str(path)!r}: {e}") from None
    except Exception as e:  # a field of the wrong type or shape anywhere in the document
        raise CorruptStateError(f"inconsistent concept state in {str(path)!r}: {type(e).__name__}: {e}") from None
    return cn


def _read(path: Path) -> tuple[dict[str, np.ndarray], str, str, dict]:
    with zipfile.ZipFile(path) as zf:
        size = sum(i.file_size for i in zf.infolist())
    if size > MAX_BYTES:
        raise CorruptStateError(f"{str(path)!r} would unpack to {size} bytes, over the limit of {MAX_BYTES}")
    with np.load(path, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    text = str(data.pop("meta"))
    checksum = str(data.pop("checksum"))
    meta = json.loads(text)
    return data, text, checksum, meta


def _build(meta: dict, data: dict[str, np.ndarray]) -> ConceptNetwork:
    st = meta["settings"]
    cn = ConceptNetwork(
        st["seed"],
        dynamics=Dynamics(**st["dynamics"]),
        threshold=st["threshold"],
        b_rest=st["b_rest"],
        b_imagine=st["b_imagine"],
        b_explore=st.get("b_explore", 0.5),  # files written before b_explore existed
        b_return=st.get("b_return", 0.5),  # and before b_return
    )
    cn.b = float(st["b"])
    for m, s in cn.maps.items():
        ms = meta["maps"][m]
        s.sigma, s.grow_below, s.learning_rate = ms["sigma"], ms["grow_below"], ms["learning_rate"]
        s.restore(data[f"weights_{m}"], ms["labels"], [tuple(e) for e in ms["edges"]])
    cn.provincial.restore(meta["provincial"])
    cn.connector.restore(meta["connector"])
    cn.rng.bit_generator.state = meta["rng"]
    return cn


def _finite(value: object, what: str, low: float, high: float) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value) \
            or not low <= value <= high:
        raise CorruptStateError(f"{what} = {value!r} is not a number in [{low:g}, {high:g}]")


def _validate(cn: ConceptNetwork) -> None:
    """Raise CorruptStateError unless the loaded network is one that :func:`save` could have written."""
    _finite(cn.b, "b", 0.0, 1.0)
    sizes = {}
    for m, s in cn.maps.items():
        w = s.weights
        if w.ndim != 2 or not np.all(np.isfinite(w)):
            raise CorruptStateError(f"map {m!r}: weights are not a finite matrix")
        _finite(s.sigma, f"map {m!r} sigma", 1e-12, math.inf)
        _finite(s.grow_below, f"map {m!r} grow_below", 1e-12, 1.0 - 1e-12)
        _finite(s.learning_rate, f"map {m!r} learning_rate", 1e-12, 1.0)
        n = w.shape[0]
        for a, b in s.edges:
            if not (0 <= a < n and 0 <= b < n) or a == b:
                raise CorruptStateError(f"map {m!r}: edge ({a}, {b}) outside its {n} neurons")
        if any(label is not None and not isinstance(label, str) for label in s.labels):
            raise CorruptStateError(f"map {m!r}: labels must be strings or null")
        sizes[m] = n
    for hub, sources in ((cn.provincial, sizes), (cn.connector, {cn.provincial.name: cn.provincial.capacity})):
        if not 1 <= hub.capacity <= MAX_NEURONS:
            raise CorruptStateError(f"hub {hub.name!r}: capacity {hub.capacity} outside [1, {MAX_NEURONS}]")
        listed = hub.state()["free"]
        free = set(listed)
        if len(free) != len(listed) or not all(0 <= k < hub.capacity for k in free) or free & set(hub.members):
            raise CorruptStateError(f"hub {hub.name!r}: free neurons out of range, repeated or bound")
        for k, members in hub.members.items():
            if not 0 <= k < hub.capacity:
                raise CorruptStateError(f"hub {hub.name!r}: neuron {k} outside its {hub.capacity}")
            for source, i in members:
                if source not in sources or not 0 <= i < sources[source]:
                    raise CorruptStateError(f"hub {hub.name!r}: neuron {k} binds {source}[{i}], which does not exist")
