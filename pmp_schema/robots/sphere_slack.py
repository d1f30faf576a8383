"""How much closer two links' spheres measure than the links themselves do: a measured correction per link pair.

The spheres of :mod:`~pmp_schema.robots.collision_spheres` cover their links, so the gap of two
links' spheres is less than the gap of the links. On box-like links by far: on the iCub's chest,
head and thighs the spheres reach 60-106 mm out of the mesh, and a pair of them measured 30-50 mm
(median) closer than coal measured the meshes, so a self-collision field with a 10 mm margin held
the arms 40-60 mm from the chest, and in 40 of 40 of the iCub's collision-free configurations some
pair of moving links was inside that margin.

The *slack* of a pair of geometry objects is the least by which their spheres' gap fell short of
their exact distance (coal) over seeded configurations uniform inside the joint limits in which the
objects were apart and within :data:`NEAR` of each other: where contact is decided. The field adds it
to the pair's spheres' gap (as a smaller margin): still no more than the exact distance at every
sample it was measured on. A pair near in fewer than :data:`FEWEST` samples keeps the spheres as
they are (slack 0). Measured on the iCub, calibrated on 200 configurations and tested on 200 others
(collision-free): the spheres' gap fell short of the exact one by 15 mm (median) instead of 38 mm,
it exceeded it at 1.1 % of the near samples and never by more than 5 mm (the field's margin is 10
mm); the verdict is exact whatever the field saw.

The slacks are cached on disk beside the collision pairs, keyed by the URDF, the joints, the spheres
and the sampling's settings (written atomically).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from pmp_schema.network.contributions.volume import Volume
from pmp_schema.robots.collision_check import SphereBounds
from pmp_schema.robots.collision_pairs import Body, cache_dir, write_cache
from pmp_schema.robots.collisions import Collider

#: m: a sample measures a pair whose exact distance is below this (and not negative).
NEAR = 0.05
#: A pair measured at fewer samples keeps its spheres uncorrected.
FEWEST = 5
SAMPLES = 300
#: Postures whose slack :meth:`Calibration.at` keeps.
KEPT = 16
SEED = 1
_VERSION = 1


def sphere_gaps(volume: Volume, centres: np.ndarray, owners: np.ndarray, n_pairs: int) -> np.ndarray:
    """(N, pairs) per configuration the least gap (m) of each object pair's spheres (inf: no spheres).

    Args:
        volume: the spheres and their pairs.
        centres: (N, S, 3) the spheres' centres at N configurations (m).
        owners: (K,) per sphere pair of ``volume.pairs``, the index of its object pair.
        n_pairs: the number of object pairs.
    """
    a, b = volume.pairs[:, 0], volume.pairs[:, 1]
    gap = np.linalg.norm(centres[:, a] - centres[:, b], axis=2) - volume.radius[a] - volume.radius[b]
    out = np.full((len(centres), n_pairs), np.inf)
    for n in range(len(centres)):
        np.minimum.at(out[n], owners, gap[n])
    return out


class Calibration:
    """The slack of a body's sphere pairs: measured over seeded configurations, or at one configuration.

    Args:
        body: the body (its model, joint limits and URDF).
        volume: its spheres, with their owners and pairs.
        collider: the exact collider of the body's active pairs.

    """

    def __init__(self, body: Body, volume: Volume, collider: Collider) -> None:
        self.body, self.volume, self.collider = body, volume, collider
        index = {(int(i), int(j)): k for k, (i, j) in enumerate(collider.pairs.tolist())}
        #: per sphere pair of ``volume.pairs``: the index of its objects' pair in ``collider.pairs``
        self.owners = np.array([index[(int(a), int(b))] for a, b in volume.owner[volume.pairs].tolist()],
                               dtype=int)
        self._spheres = SphereBounds(body.model, volume, collider)
        self._at: dict[bytes, np.ndarray] = {}

    def gaps(self, qs: np.ndarray) -> np.ndarray:
        """(N, object pairs) the least gap (m) of each object pair's spheres at the configurations (N, nq)."""
        qs = np.ascontiguousarray(qs, dtype=float).reshape(len(qs), -1)
        return sphere_gaps(self.volume, self._spheres.centres(qs), self.owners, len(self.collider.pairs))

    def _shortfalls(self, q: np.ndarray, spheres: np.ndarray) -> dict[int, float]:
        """Per object pair apart and within :data:`NEAR` at q: its exact distance less its spheres' gap (m)."""
        out = {}
        for k in np.flatnonzero(self.collider.bounds(q) < NEAR).tolist():
            exact = self.collider.pair_distance(k)
            if 0.0 <= exact < NEAR:
                out[k] = exact - spheres[k]
        return out

    def measure(self, *, samples: int = SAMPLES, seed: int = SEED) -> np.ndarray:
        """Per object pair of ``collider.pairs``: its slack (m, >= 0), from ``samples`` seeded configurations."""
        rng = np.random.default_rng(seed)
        qs = np.array([self.body.random_configuration(rng) for _ in range(samples)]).reshape(samples, -1)
        spheres = self.gaps(qs)
        least, count = np.full(len(self.collider.pairs), np.inf), np.zeros(len(self.collider.pairs), dtype=int)
        for n, q in enumerate(qs):
            for k, shortfall in self._shortfalls(q, spheres[n]).items():
                least[k] = min(least[k], shortfall)
                count[k] += 1
        return np.where(count >= FEWEST, np.maximum(least, 0.0), 0.0)

    def at(self, q: np.ndarray) -> np.ndarray:
        """Per sphere pair: its objects' slack (m) at the one configuration q (nq,), 0 where they are not near.

        The last :data:`KEPT` postures' are kept (read-only): each attempt of a recalibrated reach
        binds its field at the same postures.
        """
        q = np.asarray(q, dtype=float)
        key = q.tobytes()
        if key not in self._at:
            out = np.zeros(len(self.collider.pairs))
            for k, shortfall in self._shortfalls(q, self.gaps(q[None])[0]).items():
                out[k] = max(shortfall, 0.0)
            if len(self._at) >= KEPT:
                self._at.pop(next(iter(self._at)))
            self._at[key] = out[self.owners]
            self._at[key].flags.writeable = False
        return self._at[key]

    def table(self, *, samples: int = SAMPLES, seed: int = SEED, cache: bool = True) -> np.ndarray:
        """Per sphere pair of ``volume.pairs``: its objects' slack (m), measured or read from the on-disk cache.

        Args:
            samples: configurations to sample.
            seed: the sampling's seed.
            cache: read and write the on-disk cache.
        """
        key = _key(self.body, self.volume, self.collider, samples, seed)
        path = cache_dir() / "sphere_slack" / f"{key}.json"
        slack = _read(path, len(self.collider.pairs)) if cache else None
        if slack is None:
            slack = self.measure(samples=samples, seed=seed)
            if cache:
                write_cache(path, json.dumps({"slack": slack.tolist()}))
        return slack[self.owners]


def _key(body: Body, volume: Volume, collider: Collider, samples: int, seed: int) -> str:
    h = hashlib.sha256(f"v{_VERSION} {samples} {seed} {NEAR} {FEWEST}".encode())
    h.update(body.source.read_bytes() if body.source is not None and body.source.is_file() else b"-")
    h.update(" ".join(body.joint_names).encode())
    h.update(np.round(np.concatenate([body.lower, body.upper]), 9).tobytes())
    for array in (volume.joint, volume.owner, collider.pairs):
        h.update(np.ascontiguousarray(array, dtype=np.int64).tobytes())
    h.update(np.round(np.concatenate([volume.centre.ravel(), volume.radius]), 9).tobytes())
    return h.hexdigest()[:32]


def _read(path: Path, n_pairs: int) -> np.ndarray | None:
    try:
        slack = np.array(json.loads(path.read_text())["slack"], dtype=float)
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return slack if slack.shape == (n_pairs,) and np.all(np.isfinite(slack)) and np.all(slack >= 0) else None

