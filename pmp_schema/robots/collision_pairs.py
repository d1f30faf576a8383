"""Which pairs of a body's links are checked for self-collision: the SRDF's and sampling's disabled pairs.

Geometry objects carried by the same joint never move against each other and are never paired.
Of the other pairs, four kinds are left out, as MoveIt's setup assistant does:

- "adjacent": objects on a joint and on the nearest joint above it that carries geometry, the links
  that one joint (or a chain of joints between links without geometry) connects: their meshes meet
  at the joint, and its limits, not a field, keep them apart;
- "srdf": the ``disable_collisions`` entries of the SRDF that ships beside the URDF (example-robot-data's
  ``srdf/`` folders), where there is one;
- "always": pairs in contact in at least :data:`ALWAYS` of the sampled configurations (adjacent links
  whose meshes overlap at the joint: no motion can separate them, so checking them says nothing);
- "never": pairs in contact in none of the samples (links the joints keep apart).

Sampling draws ``samples`` configurations uniform inside the joint limits (seeded) and checks every
pair exactly with coal. The outcome is cached on disk, keyed by a hash of the URDF's and SRDF's
contents, the joints and their limits, the geometry objects and the sampling's settings, in
:func:`cache_dir` (written atomically).
"""

from __future__ import annotations

import hashlib
import json
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
import pinocchio as pin

from pmp_schema.errors import RobotLoadError
from pmp_schema.files import atomic_write
from pmp_schema.robots.collisions import Collider, link_name


class Body(Protocol):
    """What the sampling reads of a body (:class:`pmp_schema.robots.Body` has it)."""

    model: pin.Model
    source: Path | None
    joint_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray

    def random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        """A configuration uniform inside the joint limits."""

#: Fraction of the samples in contact above which a pair counts as always in contact (MoveIt's default).
ALWAYS = 0.95
SAMPLES = 1000
SEED = 0
_VERSION = 2


@dataclass(frozen=True)
class CollisionPairs:
    """The pairs of geometry objects checked for self-collision, and those left out with why.

    Attributes:
        active: (P, 2) indices of the geometry objects checked against each other.
        disabled: link pair -> why it is not checked ("adjacent", "srdf", "always" or "never").
        samples: configurations sampled.
        seed: the sampling's seed.
        srdf: the SRDF read, or None.

    """

    active: np.ndarray
    disabled: dict[tuple[str, str], str]
    samples: int
    seed: int
    srdf: str | None

    def counts(self) -> dict[str, int]:
        """Number of link pairs disabled for each reason."""
        out = {"adjacent": 0, "srdf": 0, "always": 0, "never": 0}
        for why in self.disabled.values():
            out[why] += 1
        return out

    def summary(self) -> str:
        """One line: pairs checked, pairs disabled by reason, the sampling."""
        c = self.counts()
        src = Path(self.srdf).name if self.srdf else "no SRDF"
        return (f"{len(self.active)} geometry pairs checked; disabled link pairs: {c['adjacent']} adjacent, "
                f"{c['srdf']} from {src}, "
                f"{c['always']} always and {c['never']} never in contact in {self.samples} samples (seed {self.seed})")


def cache_dir() -> Path:
    """Where computed pairs are kept: ``$PMP_SCHEMA_CACHE``, else ``$XDG_CACHE_HOME/pmp_schema`` (~/.cache)."""
    explicit = os.environ.get("PMP_SCHEMA_CACHE")
    if explicit:
        return Path(explicit)
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "pmp_schema"


def find_srdf(urdf: Path | None) -> Path | None:
    """The SRDF beside a URDF: ``../srdf/`` or its own folder, the file named as the URDF (or a prefix of its name)."""
    if urdf is None:
        return None
    found = [p for d in (urdf.parent.parent / "srdf", urdf.parent) if d.is_dir() for p in d.glob("*.srdf")]
    stem = urdf.stem
    exact = [p for p in found if p.stem == stem]
    if exact:
        return exact[0]
    prefixes = sorted((p for p in found if stem.startswith(p.stem + "_")), key=lambda p: -len(p.stem))
    return prefixes[0] if prefixes else None


def srdf_disabled(path: Path) -> set[frozenset[str]]:
    """The link pairs of an SRDF's ``disable_collisions`` entries."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise RobotLoadError(f"cannot read SRDF {str(path)!r}: {exc}") from exc
    return {frozenset((e.get("link1", ""), e.get("link2", ""))) for e in root.iter("disable_collisions")}


def candidate_pairs(geom: pin.GeometryModel) -> np.ndarray:
    """Every pair of geometry objects carried by different joints, (P, 2)."""
    joints = [o.parentJoint for o in geom.geometryObjects]
    pairs = [(i, j) for i in range(geom.ngeoms) for j in range(i + 1, geom.ngeoms) if joints[i] != joints[j]]
    return np.array(pairs, dtype=int).reshape(-1, 2)


def contact_counts(body: Body, geom: pin.GeometryModel, pairs: np.ndarray, samples: int, seed: int) -> np.ndarray:
    """In how many of ``samples`` seeded uniform configurations each pair is in collision (coal, exact)."""
    collider = Collider(body.model, geom, pairs)
    rng = np.random.default_rng(seed)
    hits = np.zeros(len(pairs), dtype=int)
    for _ in range(samples):
        hits[collider.colliding(body.random_configuration(rng))] += 1
    return hits


def _carrying_parents(model: pin.Model, carrying: set[int]) -> dict[int, int]:
    """Joint -> the nearest joint above it that carries geometry (0, the root, if none)."""
    out = {}
    for j in carrying:
        up = model.parents[j] if j > 0 else 0
        while up > 0 and up not in carrying:
            up = model.parents[up]
        out[j] = up
    return out


def _key(body: Body, geom: pin.GeometryModel, srdf: Path | None, samples: int, seed: int) -> str:
    h = hashlib.sha256(f"v{_VERSION} {samples} {seed} {ALWAYS}".encode())
    for path in (body.source, srdf):
        h.update(path.read_bytes() if path is not None and path.is_file() else b"-")
    h.update(" ".join(body.joint_names).encode())
    h.update(np.round(np.concatenate([body.lower, body.upper]), 9).tobytes())
    for o in geom.geometryObjects:
        h.update(f"{o.name} {o.parentJoint} {type(o.geometry).__name__}".encode())
        h.update(np.round(o.placement.homogeneous, 9).tobytes())
    return h.hexdigest()[:32]


def write_cache(path: Path, text: str) -> None:
    """Keeps ``text`` at ``path`` in the cache, atomically; a cache that cannot be written is left as it is.

    What is cached can be computed again (a read-only home only costs the computing): the file is
    written all or nothing, not flushed to the disk.
    """
    data = text.encode()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, lambda f: f.write(data), durable=False)
    except OSError:
        pass


def _from_json(text: str, n_geoms: int, srdf: Path | None) -> CollisionPairs | None:
    try:
        saved = json.loads(text)
        active = np.array(saved["active"], dtype=int).reshape(-1, 2)
        disabled = {(str(a), str(b)): str(why) for a, b, why in saved["disabled"]}
        samples, seed = int(saved["samples"]), int(saved["seed"])
    except (ValueError, KeyError, TypeError):
        return None
    if active.size and (active.min() < 0 or active.max() >= n_geoms):
        return None
    return CollisionPairs(active, disabled, samples, seed, str(srdf) if srdf else None)


def compute(body: Body, geom: pin.GeometryModel, *, samples: int = SAMPLES, seed: int = SEED,
            cache: bool = True) -> CollisionPairs:
    """The pairs of ``body``'s geometry ``geom`` to check, from its SRDF and ``samples`` seeded configurations.

    Args:
        body: the body.
        geom: its collision geometry.
        samples: configurations to sample.
        seed: the sampling's seed.
        cache: read and write the on-disk cache (:func:`cache_dir`).

    """
    srdf = find_srdf(body.source)
    path = cache_dir() / "collision_pairs" / f"{_key(body, geom, srdf, samples, seed)}.json"
    if cache and path.is_file():
        hit = _from_json(path.read_text(), geom.ngeoms, srdf)
        if hit is not None:
            return hit
    names = [link_name(body.model, o) for o in geom.geometryObjects]
    listed = srdf_disabled(srdf) if srdf is not None else set()
    pairs = candidate_pairs(geom)
    joints = [o.parentJoint for o in geom.geometryObjects]
    above = _carrying_parents(body.model, set(joints))
    why: dict[int, str] = {}
    for k, (i, j) in enumerate(pairs.tolist()):
        if above[joints[i]] == joints[j] or above[joints[j]] == joints[i]:
            why[k] = "adjacent"
        elif frozenset((names[i], names[j])) in listed:
            why[k] = "srdf"
    rest = np.array([k for k in range(len(pairs)) if k not in why], dtype=int)
    hits = contact_counts(body, geom, pairs[rest], samples, seed) if samples > 0 else np.zeros(len(rest), int)
    for k, n in zip(rest.tolist(), hits.tolist(), strict=True):
        if samples > 0 and n >= ALWAYS * samples:
            why[k] = "always"
        elif samples > 0 and n == 0:
            why[k] = "never"
    active = np.array([p for k, p in enumerate(pairs.tolist()) if k not in why], dtype=int).reshape(-1, 2)
    disabled: dict[tuple[str, str], str] = {}
    for k, reason in sorted(why.items()):
        i, j = pairs[k]
        disabled.setdefault((names[i], names[j]), reason)
    out = CollisionPairs(active, disabled, samples, seed, str(srdf) if srdf else None)
    if cache:
        text = json.dumps({"active": active.tolist(), "samples": samples, "seed": seed,
                           "disabled": [[a, b, r] for (a, b), r in disabled.items()]})
        write_cache(path, text)
    return out
