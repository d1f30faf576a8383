"""Saving and loading a learnt concept network: one .npz file, checksummed, written atomically.

The file holds the sensory weights of every map as arrays and everything else (settings, labels, map
topology, hub bindings, the random generator's state) as one JSON document, plus a SHA-256 checksum
over all of it. It is written to a temporary file in the same directory and moved over the target with
``os.replace``, so a crash mid-write leaves the previous file intact.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from pmp_schema.concepts.dynamics import Dynamics
from pmp_schema.concepts.network import ConceptNetwork
from pmp_schema.errors import CorruptStateError

FORMAT = "pmp_schema.concepts.ConceptNetwork"
VERSION = 1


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
        path: target file (conventionally ``*.npz``); its directory must exist.

    """
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "settings": {
            "seed": cn.seed,
            "threshold": cn.threshold,
            "b_rest": cn.b_rest,
            "b_imagine": cn.b_imagine,
            "b_explore": cn.b_explore,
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
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez(f, **payload)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load(path: Path) -> ConceptNetwork:
    """Read a network saved by :func:`save`.

    Raises:
        FileNotFoundError: if there is no file at ``path``.
        CorruptStateError: if the file is truncated, corrupt, of another format or version, or fails
            its checksum.

    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no saved concept network at {str(path)!r}")
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
        text = str(data.pop("meta"))
        checksum = str(data.pop("checksum"))
        meta = json.loads(text)
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as e:
        raise CorruptStateError(f"cannot read concept state {str(path)!r}: {e}") from e
    if not isinstance(meta, dict) or meta.get("format") != FORMAT or meta.get("version") != VERSION:
        raise CorruptStateError(f"{str(path)!r} is not a version-{VERSION} concept state")
    if _checksum(text, data) != checksum:
        raise CorruptStateError(f"checksum mismatch in {str(path)!r}: the file was altered or damaged")
    try:
        return _build(meta, data)
    except (KeyError, TypeError, ValueError, IndexError) as e:
        raise CorruptStateError(f"inconsistent concept state in {str(path)!r}: {e}") from e


def _build(meta: dict, data: dict[str, np.ndarray]) -> ConceptNetwork:
    st = meta["settings"]
    cn = ConceptNetwork(
        st["seed"],
        dynamics=Dynamics(**st["dynamics"]),
        threshold=st["threshold"],
        b_rest=st["b_rest"],
        b_imagine=st["b_imagine"],
        b_explore=st.get("b_explore", 0.5),  # files written before b_explore existed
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
