"""Concept small world: cost of perception as the learnt world grows, against a dense-matrix baseline.

The hubs store their connections as sparse matrices, so the time of one ``perceive`` should grow with
the number of connections (linear in the objects taught), not with the square of the neurons. The
baseline is what a dense weight matrix of the same neurons would cost for the same spreading of
activity (one dense matrix-vector product per map and hub, as many as ``perceive`` does).
Run:  python benchmarks/bench_concepts.py [--sizes 10,100,1000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pmp_schema.concepts import ConceptNetwork, Percept, size_from_extents


def _percept(i: int) -> Percept:
    rgb = ((i * 37) % 101 / 100, (i * 53) % 101 / 100, (i * 71) % 101 / 100)
    return Percept(color=rgb, shape=f"shape{i}", size=size_from_extents((0.03 + 0.0005 * i, 0.05, 0.05)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="10,100,1000")
    parser.add_argument("--repeats", type=int, default=50)
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    cn = ConceptNetwork(seed=0)
    taught = 0
    rows = []
    for n in sizes:
        while taught < n:
            cn.learn_object(_percept(taught))
            taught += 1
        probes = [_percept(i) for i in np.random.default_rng(0).integers(0, n, args.repeats)]
        t0 = time.perf_counter()
        for p in probes:
            cn.perceive(p, learn=False)
        sparse_ms = (time.perf_counter() - t0) / len(probes) * 1e3
        neurons = sum(cn.neurons.values())
        dense = np.random.default_rng(1).random((neurons, neurons))
        v = np.random.default_rng(2).random(neurons)
        t0 = time.perf_counter()
        for _ in range(args.repeats):
            for _ in range(5):  # one spreading per map and hub
                v = dense @ v
                v /= np.max(v)
        dense_ms = (time.perf_counter() - t0) / args.repeats * 1e3
        rows.append((n, neurons, sparse_ms, dense_ms))
    print(f"{'objects':>8} {'neurons':>8} {'perceive ms':>12} {'dense baseline ms':>18} {'ratio':>7} {'growth':>7}")
    for n, neurons, s, d in rows:
        print(f"{n:>8} {neurons:>8} {s:>12.2f} {d:>18.3f} {s / d:>7.2f} {s / rows[0][2]:>7.2f}")


if __name__ == "__main__":
    main()
