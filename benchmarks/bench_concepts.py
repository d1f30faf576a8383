"""Concept small world: cost of perception as the learnt world grows, against a dense-matrix baseline.

One ``perceive`` relaxes Eqs. 1-2 in a compiled kernel over the hubs' sparse connections: explicit Euler
steps of ``Dynamics.dt``, stopping at the first step in which no activity changes by more than
``Dynamics.tol`` (after at least ``min_duration``), at most ``duration / dt`` steps; the median number of
steps (all phases of a perception) and the share of perceptions that switched to exploration are printed.
Every loop visits only the neurons a stimulus reaches, and a map of binary codes (shape) is compared by
popcount, so the cost grows with what a stimulus reaches rather than with what was taught.
The baseline is what a dense weight matrix of the same neurons would cost for one spreading of activity
per map and hub (five dense matrix-vector products, far fewer than a relaxation's steps); it is skipped
where the dense matrix would not fit in memory. Times are CPU time (``time.process_time``: the machine
may be shared) per call, medians over the probes, after one warm-up call (compilation).
The taught world is dense on purpose: 46 colour, 4 magnitude (S1) and 5 proportion (S2) neurons shared
by all objects, so every percept reaches every object through colour and size similarity (one probe in
six to eight at 1000 objects and more is ambiguous enough in colour to switch to exploration, a second
relaxation phase; the share is printed).
Run (from the repository root):
  OPENBLAS_NUM_THREADS=1 PYTHONPATH=. python benchmarks/bench_concepts.py [--sizes 10,100,1000,10000]
(one BLAS thread: on a shared machine a threaded matrix-vector product only adds contention).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pmp_schema import jit
from pmp_schema.concepts import ConceptNetwork, Percept, size_from_extents

jit.set_mode("compiled")  # steady-state speed: the kernels compiled in this process, not their first-use path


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
        times, steps, exploring = [], [], 0
        for p in probes:
            t0 = time.process_time()
            s = cn.perceive(p, learn=False)
            times.append(time.process_time() - t0)
            steps.append(s.steps)
            exploring += s.exploring
        sparse_ms = float(np.median(times)) * 1e3
        neurons = sum(cn.neurons.values())
        dense_ms = _dense_ms(neurons, args.repeats) if neurons <= 8000 else float("nan")
        rows.append((n, neurons, sparse_ms, dense_ms, float(np.median(steps)), exploring / len(probes)))
    d = cn.dynamics
    print(f"relaxation: Euler dt = {d.dt}, stop when max |change| < {d.tol} per step after >= "
          f"{round(d.min_duration / d.dt)} steps, at most {round(d.duration / d.dt)} steps per phase")
    print(f"{'objects':>8} {'neurons':>8} {'steps':>6} {'explore':>8} {'perceive ms':>12} "
          f"{'dense baseline ms':>18} {'ratio':>7} {'growth':>7}")
    for n, neurons, s, dense, k, e in rows:
        print(f"{n:>8} {neurons:>8} {k:>6.0f} {e:>8.0%} {s:>12.3f} {dense:>18.3f} {s / dense:>7.2f} "
              f"{s / rows[0][2]:>7.2f}")


def _dense_ms(neurons: int, repeats: int) -> float:
    """Median time of five dense matrix-vector spreadings over ``neurons`` neurons (ms)."""
    dense = np.random.default_rng(1).random((neurons, neurons))
    v = np.random.default_rng(2).random(neurons)
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        for _ in range(5):  # one spreading per map and hub
            v = dense @ v
            v /= np.max(v)
        times.append(time.process_time() - t0)
    return float(np.median(times)) * 1e3


if __name__ == "__main__":
    main()
