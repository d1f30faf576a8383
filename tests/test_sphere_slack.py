"""The spheres' measured slack per link pair: what it corrects on configurations it was not measured on, its cache."""

from __future__ import annotations

import json

import numpy as np

import pmp_schema as pmp
from pmp_schema.robots import sphere_slack


def _calibration(body: pmp.robots.Body) -> sphere_slack.Calibration:
    return sphere_slack.Calibration(body, body.volume, body.collider)


def _near_samples(body: pmp.robots.Body, seed: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """At n fresh configurations: per near sample (pair apart and within NEAR) the exact distance, the
    spheres' least gap, and the pair's index in the collider's pairs."""
    collider = body.collider
    rng = np.random.default_rng(seed)
    qs = np.array([body.random_configuration(rng) for _ in range(n)])
    raw = _calibration(body).gaps(qs)
    exact, gap, pair = [], [], []
    for n, q in enumerate(qs):
        for k in np.flatnonzero(collider.bounds(q) < sphere_slack.NEAR).tolist():
            d = collider.pair_distance(k)
            if 0.0 <= d < sphere_slack.NEAR:
                exact.append(d)
                gap.append(raw[n, k])
                pair.append(k)
    return np.array(exact), np.array(gap), np.array(pair)


def test_the_slack_brings_the_spheres_gap_near_the_links_distance_elsewhere(icub: pmp.robots.Body) -> None:
    """On configurations it was not measured on, a pair's spheres' gap plus its slack is within the
    field's margin (10 mm) of the exact distance or below it, and half as far below it as the raw gap."""
    calibration = _calibration(icub)
    per_pair = calibration.measure()
    assert np.array_equal(icub.volume.slack, per_pair[calibration.owners])  # what the body's fields read
    exact, gap, pair = _near_samples(icub, seed=12345, n=60)
    assert len(exact) > 200
    corrected = gap + per_pair[pair]
    assert np.all(corrected - exact < 0.01)
    assert np.median(exact - corrected) < 0.5 * np.median(exact - gap)
    assert np.all(per_pair >= 0.0) and np.median(per_pair[np.unique(pair)]) > 0.005


def test_slacks_are_cached_by_content_and_a_bad_file_is_recomputed(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("PMP_SCHEMA_CACHE", str(tmp_path))
    body = pmp.robots.example_robot("kinova")
    calibration = _calibration(body)  # the body's volume measured with the default samples, and kept
    kept = set((tmp_path / "sphere_slack").glob("*.json"))
    first = calibration.table(samples=60)
    files = list(set((tmp_path / "sphere_slack").glob("*.json")) - kept)
    assert len(kept) == 1 and len(files) == 1 and first.shape == (len(body.volume.pairs),) and first.max() > 0.0
    saved = json.loads(files[0].read_text())
    files[0].write_text(json.dumps({"slack": [0.5 * s for s in saved["slack"]]}))  # read, not recomputed
    assert np.allclose(calibration.table(samples=60), 0.5 * first)
    files[0].write_text("{not json")
    assert np.array_equal(calibration.table(samples=60), first)
    files[0].write_text(json.dumps({"slack": [-1.0] * len(saved["slack"])}))  # not a slack: measured again
    assert np.array_equal(calibration.table(samples=60), first)
    calibration.table(samples=60, seed=7)
    assert len(list((tmp_path / "sphere_slack").glob("*.json"))) == 3


def test_the_slack_at_a_posture_is_the_exact_distance_less_the_spheres_gap_there(icub: pmp.robots.Body) -> None:
    """At one posture: each near pair's slack makes its spheres' least gap its links' exact distance (coal)."""
    calibration = _calibration(icub)
    q = icub.random_configuration(np.random.default_rng(3), collision_free=True)
    at = calibration.at(q)
    per_pair = np.zeros(len(icub.collider.pairs))
    np.maximum.at(per_pair, calibration.owners, at)
    gaps = calibration.gaps(q[None])[0]
    near = [c for c in icub.distances(q) if 0.0 <= c.distance < sphere_slack.NEAR]
    assert near
    pairs = icub.collider.pairs.tolist()
    names = icub.collider.names
    for c in near:
        ks = [k for k, (i, j) in enumerate(pairs) if (names[i], names[j]) == c.links]
        assert any([abs(gaps[k] + per_pair[k] - c.distance) < 1e-9 for k in ks]), c.links
    assert np.all(at >= 0.0) and np.count_nonzero(at) > 0
