"""Reachability maps: the body schema's map against damped least squares on the same grid, and scale-out.

One grid around the iCub's right arm (waist + right arm); every point is one reach from the home
posture. Printed, all from this run:
  - points per second of the PMP map (this process) and of DLS (lambda 1e-6, clipped to the
    limits, success = residual < 1 mm) on the same points, their ratio, and how often they agree;
  - the map with 1 and 2 local worker processes, and with 1 and 2 Ray actors (if Ray is installed):
    the first map (workers start and build their schemas) and the next one (workers kept), with
    the speed-up of 2 workers over 1 (identical maps are checked, not assumed);
  - the CPUs each map got (its reaches' processor time over its wall time) and the load average:
    on a shared machine they bound the speed-up that 2 workers can show.
Run:
    python benchmarks/bench_maps.py [--points 20000] [--no-ray]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from baselines import DampedLeastSquares

import pmp_schema as pmp
from pmp_schema import jit
from pmp_schema.maps.grids import workspace_bounds

jit.set_mode("compiled")  # steady-state speed: the kernels compiled in this process, not their first-use path


def _grid_for(schema: pmp.BodySchema, points: int) -> tuple[np.ndarray, float]:
    """Bounds around the arm's workspace and the resolution that puts about ``points`` points in it."""
    bounds = workspace_bounds(schema, ("r_hand",), np.zeros((1, 3)), resolution=0.01)
    volume = float(np.prod(bounds[:, 1] - bounds[:, 0]))
    return bounds, (volume / points) ** (1 / 3)


def _timed_map(schema: pmp.BodySchema, bounds: np.ndarray, res: float, **kw) -> tuple[pmp.maps.ReachabilityMap,
                                                                                      float]:
    t0 = time.perf_counter()
    m = pmp.maps.reachability(schema, "r_hand", bounds=bounds, resolution=res, **kw)
    return m, time.perf_counter() - t0


def _same(a: pmp.maps.ReachabilityMap, b: pmp.maps.ReachabilityMap) -> bool:
    return all(np.array_equal(getattr(a, k), getattr(b, k), equal_nan=True)
               for k in ("reached", "residual", "manipulability", "limit_margin"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=20000, help="about this many grid points")
    parser.add_argument("--no-ray", action="store_true", help="skip the Ray backend")
    args = parser.parse_args()
    body = pmp.robots.icub()
    schema = pmp.BodySchema(body, effectors=["r_hand"])
    bounds, res = _grid_for(schema, args.points)
    print(f"load average (1, 5, 15 min) at the start: {', '.join(f'{x:.2f}' for x in os.getloadavg())} "
          f"on {os.cpu_count()} CPUs")
    # load every compiled kernel (retries of unreachable points included) outside the timing
    pmp.maps.reachability(schema, "r_hand", bounds=bounds, resolution=0.3)

    serial, t_pmp = _timed_map(schema, bounds, res)
    points = serial.points
    n = len(points)
    dls = DampedLeastSquares(body.model, ["r_hand"], body.joint_indices(body.group_joints(["waist", "right_arm"])))
    q0 = body.neutral()
    t0 = time.perf_counter()
    dls_ok = np.array([dls.solve(q0, p[None])[1] < 1e-3 for p in points])
    t_dls = time.perf_counter() - t0
    agree = float(np.mean(dls_ok == serial.reached))
    print(f"iCub r_hand map: {n} points at {1000 * res:.1f} mm, bounds {np.round(bounds, 3).tolist()} m")
    print(f"  {'solver':<24} {'reachable':>9} {'points/s':>9} {'ratio to DLS':>13}")
    print(f"  {'PMP map (1 process)':<24} {100 * serial.reachable_fraction:>8.1f}% {n / t_pmp:>9.0f} "
          f"{t_dls / t_pmp:>13.2f}")
    print(f"  {'DLS':<24} {100 * dls_ok.mean():>8.1f}% {n / t_dls:>9.0f} {1.0:>13.2f}")
    print(f"  verdicts agree on {100 * agree:.1f} % of the points; PMP only: {int(np.sum(serial.reached & ~dls_ok))}, "
          f"DLS only: {int(np.sum(dls_ok & ~serial.reached))}")

    rows = [("local, 1 process", t_pmp, t_pmp, serial.meta["cpu_seconds"], True)]

    def twice(name: str, **kw) -> None:
        # the first map starts the workers (each builds its schema once); the second reuses them
        first, t_first = _timed_map(schema, bounds, res, **kw)
        second, t_second = _timed_map(schema, bounds, res, **kw)
        same = _same(first, serial) and _same(second, serial)
        rows.append((name, t_first, t_second, second.meta["cpu_seconds"], same))

    twice("local, 2 processes", workers=2)
    ray = None
    if not args.no_ray:
        try:
            import ray
        except ImportError:
            print("  (Ray not installed: pip install '.[cluster]')")
        else:
            try:  # the backend starts a local instance (every CPU of the machine) and keeps it for both rows
                twice("ray, 1 actor", backend="ray", workers=1)
                twice("ray, 2 actors", backend="ray", workers=2)
            finally:
                ray.shutdown()
    # the same serial map again: how much the machine's load drifted during the run
    again, t_again = _timed_map(schema, bounds, res)
    rows.append(("local, 1 process again", t_again, t_again, again.meta["cpu_seconds"], True))
    # CPUs used = the reaches' processor time over the map's wall time: what the workers got of the machine
    print(f"  {'backend':<24} {'first map s':>11} {'next map s':>10} {'points/s':>9} {'CPUs used':>9} "
          f"{'identical':>10}")
    for name, t_first, t_next, cpu, same in rows:
        print(f"  {name:<24} {t_first:>11.2f} {t_next:>10.2f} {n / t_next:>9.0f} {cpu / t_next:>9.2f} "
              f"{str(same):>10}")
    print(f"  local backend (1 process) / sequential DLS, reaches per second: {t_dls / t_pmp:.2f}x "
          f"({t_dls / t_again:.2f}x with the last serial map)")
    print(f"  next map, 2 processes / 1 process: {t_pmp / rows[1][2]:.2f}x "
          f"({t_again / rows[1][2]:.2f}x against the last serial map)")
    if len(rows) == 5:
        used = [r[3] / r[2] for r in rows[2:4]]
        print(f"  next map, 2 Ray actors / 1 Ray actor: {rows[2][2] / rows[3][2]:.2f}x (target >= 1.7x); the actors "
              f"got {used[1]:.2f} CPUs against {used[0]:.2f}, which bounds it at {used[1] / used[0]:.2f}x")
    print(f"  load average (1, 5, 15 min) at the end: {', '.join(f'{x:.2f}' for x in os.getloadavg())} "
          f"on {os.cpu_count()} CPUs")


if __name__ == "__main__":
    main()
