"""Overt reaching: bell-shaped and straight movements, against plain DLS on the same targets.

Targets are reachable by construction (q uniform inside the limits of the arm's joints, target =
the effector's position there); every reach starts from the body's home posture. Printed per case,
all from this run:
  - reached: final error < 1 mm with every joint inside its limits at every sample;
  - bell-shaped and straight: :func:`pmp_schema.network.shape.movement_shape` (hand speed over its
    peak within 0.1 rms of the minimum-jerk profile, path within 5 % of its chord);
  - median wall time of ``schema.reach(..., mode="overt")`` and of DLS, and their ratio;
  - with ``--breakdown``: why the movements that are not bell-shaped and straight fail (speed, path
    or both; a joint at its limit; a retry's relaxation; a one-interval speed spike; where in the
    movement the speed misfits most; the chord).
Run:
    python benchmarks/bench_overt.py [--n 300] [--cases icub_arm,panda] [--breakdown]
        [--steps 100 --nonlinearity 0 --max-splits 12]  (another overt grid: the trade-off of shape and time)
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from dataclasses import replace

import numpy as np
from baselines import DampedLeastSquares

import pmp_schema as pmp
from pmp_schema import jit
from pmp_schema.network.settings import RelaxationSettings
from pmp_schema.network.shape import MovementShape, minimum_jerk_speed, movement_shape
from pmp_schema.schema import OVERT

jit.set_mode("compiled")  # steady-state speed: the kernels compiled in this process, not their first-use path

CASES = {
    "icub_arm": ("icub", "r_hand", ["waist", "right_arm"]),
    "panda": ("panda", "panda_hand_tcp", ["arm"]),
}
SPIKE = 1.3  # an interval this many times faster than both its neighbours is a spike


def _targets(schema: pmp.BodySchema, body: pmp.robots.Body, effector: str, groups: list[str], n: int,
             seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    joints = body.group_joints(groups)
    return [schema.forward(body.random_configuration(rng, joints=joints))[effector] for _ in range(n)]


def _why(r: pmp.Rollout, shape: MovementShape, body: pmp.robots.Body, effector: str) -> list[tuple[str, str]]:
    """(question, answer) pairs for one failing movement, for the breakdown."""
    part = "speed and path" if not (shape.bell_shaped or shape.straight) else "speed" if not shape.bell_shaped \
        else "path"
    moved = np.ptp(r.q, axis=0) > 0
    at_limit = ((r.q <= body.lower + 1e-9) | (r.q >= body.upper - 1e-9))[:, moved]
    v = r.speed(effector)
    neighbours = np.maximum(np.r_[0.0, v[:-1]], np.r_[v[1:], 0.0])
    spikes = np.flatnonzero(v > SPIKE * neighbours)
    stops = np.flatnonzero((at_limit[1:] & ~at_limit[:-1]).any(axis=1))  # intervals in which a joint stops
    if not spikes.size:
        spike = "no"
    elif np.isin(spikes, stops).any():
        spike = "yes, in the interval where a joint stops at its limit"
    else:
        spike = "yes, elsewhere" + (" (the last interval: the terminal hold)" if spikes[-1] == len(v) - 1 else "")
    s = 0.5 * (r.t[1:] + r.t[:-1]) / r.t[-1]
    worst = s[np.argmax(np.abs(v / v.max() - minimum_jerk_speed(s)))]
    return [("fails on", part),
            ("a joint at its limit", "yes" if at_limit.any() else "no"),
            ("relaxation returned", r.changed[0].split(" (")[0] if r.changed else "the first"),
            (f"one-interval speed spike (> {SPIKE} x its neighbours)", spike),
            ("worst speed misfit", "start (s < 0.2)" if worst < 0.2 else "end (s > 0.8)" if worst > 0.8
             else "mid-movement"),
            ("chord", "< 0.1 m" if shape.chord < 0.1 else ">= 0.1 m")]


def run_case(case: str, n: int, *, seed: int = 0, settings: RelaxationSettings | None = None) -> dict:
    """Overt reaches and DLS solves of the same n targets: success, shape and timing.

    ``settings`` replaces the overt mode's grid (default: ``pmp_schema.schema.OVERT``).
    """
    robot, effector, groups = CASES[case]
    body = pmp.robots.example_robot(robot)
    schema = pmp.BodySchema(body, effectors=[effector])
    targets = _targets(schema, body, effector, groups, n, seed)
    q0 = body.neutral()
    schema.reach({effector: targets[0]}, q0=q0, mode="overt", settings=settings)  # loads the compiled kernels
    reached, shaped, times, why, chords = [], [], [], Counter(), []
    for tgt in targets:
        t0 = time.perf_counter()
        r = schema.reach({effector: tgt}, q0=q0, mode="overt", settings=settings)
        times.append(time.perf_counter() - t0)
        inside = bool(np.all(r.q >= body.lower - 1e-12) and np.all(r.q <= body.upper + 1e-12))
        reached.append(r.reached and inside)
        shape = movement_shape(r, effector)
        shaped.append(shape.ok)
        if not shape.ok:
            why.update(_why(r, shape, body, effector))
            chords.append(shape.chord)
    dls = DampedLeastSquares(body.model, [effector], body.joint_indices(body.group_joints(groups)))
    dls.solve(q0, np.array([targets[0]]))
    dls_ok, dls_times = [], []
    for tgt in targets:
        t0 = time.perf_counter()
        _, res = dls.solve(q0, np.array([tgt]))
        dls_times.append(time.perf_counter() - t0)
        dls_ok.append(res < 1e-3)
    row = {"reached": float(np.mean(reached)), "shaped": float(np.mean(shaped)),
           "median": 1e3 * float(np.median(times)), "dls_median": 1e3 * float(np.median(dls_times)),
           "dls_success": float(np.mean(dls_ok)), "failures": int(n - sum(shaped)), "why": why,
           "chords": chords}
    row["ratio"] = row["median"] / row["dls_median"]
    return row


def _print(case: str, n: int, row: dict, breakdown: bool) -> None:
    robot, effector, _ = CASES[case]
    print(f"\n{case} ({robot}, {effector}, {n} targets, mode=\"overt\")")
    print(f"  reached {100 * row['reached']:.1f} %, bell-shaped and straight {100 * row['shaped']:.1f} %, "
          f"median {row['median']:.3f} ms")
    print(f"  DLS: success {100 * row['dls_success']:.1f} %, median {row['dls_median']:.3f} ms; "
          f"overt / DLS median = {row['ratio']:.2f}x")
    if breakdown and row["failures"]:
        print(f"  the {row['failures']} movements that are not bell-shaped and straight:")
        questions = dict.fromkeys(q for q, _ in row["why"])
        for question in questions:
            answers = ", ".join(f"{a}: {c}" for (q, a), c in row["why"].most_common() if q == question)
            print(f"    {question}: {answers}")
        print(f"    chord (m): median {np.median(row['chords']):.3f}, range {min(row['chords']):.3f}-"
              f"{max(row['chords']):.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=300)
    parser.add_argument("--cases", default=",".join(CASES))
    parser.add_argument("--breakdown", action="store_true", help="why the movements that fail the criterion fail")
    parser.add_argument("--steps", type=int, default=OVERT.steps, help="TBG intervals of the overt grid")
    parser.add_argument("--nonlinearity", type=float, default=OVERT.nonlinearity, help="step control (0: off)")
    parser.add_argument("--max-splits", type=int, default=OVERT.max_splits, help="halvings allowed by step control")
    args = parser.parse_args()
    settings = replace(OVERT, steps=args.steps, nonlinearity=args.nonlinearity, max_splits=args.max_splits)
    print(f"overt grid: {settings.steps} steps, step control {settings.nonlinearity} (at most {settings.max_splits}"
          f" halvings){'' if settings == OVERT else ' (not the default OVERT settings)'}")
    for case in args.cases.split(","):
        _print(case, args.n, run_case(case, args.n, settings=settings), args.breakdown)


if __name__ == "__main__":
    main()
