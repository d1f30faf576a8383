"""Concept small world: cost of perception as the learnt world grows, against a dense-matrix baseline.

One ``perceive`` relaxes Eqs. 1-2 in a compiled kernel over the hubs' sparse connections, until no
activity changes by more than ``Dynamics.tol`` in a step (the steps are printed). The baseline is what a
dense weight matrix of the same neurons would cost for one spreading of activity per map and hub (five
dense matrix-vector products, far fewer than a relaxation's steps); it is skipped where the dense matrix
would not fit in memory. Times are medians over the probes, after one warm-up call (compilation).
The taught world is dense on purpose: 47 colour and 5 size neurons shared by all objects, so every
percept reaches every object through colour and size similarity (about one in three probes at 1000
objects is ambiguous enough to switch to exploration, a second relaxation phase).
Run:  OPENBLAS_NUM_THREADS=1 python benchmarks/bench_concepts.py [--sizes 10,100,1000,10000]
(one BLAS thread: on a shared machine a threaded matrix-vector product only adds contention).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pmp_schema.concepts import ConceptNetwork, Percept, size_from_extents


def _percept(i: int) -> Percept:
    rgb = ((i * 37) % 101 / 100, (i * 53) % 101 / 100, (i * 71) % 101 / 100)
    return Percept(color=rgb, shape=f"shape{i}", size=size_from_extents((0.03 * 1.6 ** (i % 5), 0.05, 0.05)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="10,100,1000,10000")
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
        cn.perceive(probes[0], learn=False)  # compile, build the wiring
        times, steps = [], []
        for p in probes:
            t0 = time.perf_counter()
            s = cn.perceive(p, learn=False)
            times.append(time.perf_counter() - t0)
            steps.append(s.steps)
        sparse_ms = float(np.median(times)) * 1e3
        neurons = sum(cn.neurons.values())
        dense_ms = _dense_ms(neurons, args.repeats) if neurons <= 8000 else float("nan")
        rows.append((n, neurons, sparse_ms, dense_ms, float(np.median(steps))))
    print(f"{'objects':>8} {'neurons':>8} {'steps':>6} {'perceive ms':>12} {'dense baseline ms':>18} "
          f"{'ratio':>7} {'growth':>7}")
    for n, neurons, s, d, k in rows:
        print(f"{n:>8} {neurons:>8} {k:>6.0f} {s:>12.3f} {d:>18.3f} {s / d:>7.2f} {s / rows[0][2]:>7.2f}")


def _dense_ms(neurons: int, repeats: int) -> float:
    """Median time of five dense matrix-vector spreadings over ``neurons`` neurons (ms)."""
    dense = np.random.default_rng(1).random((neurons, neurons))
    v = np.random.default_rng(2).random(neurons)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(5):  # one spreading per map and hub
            v = dense @ v
            v /= np.max(v)
        times.append(time.perf_counter() - t0)
    return float(np.median(times)) * 1e3


if __name__ == "__main__":
    main()
