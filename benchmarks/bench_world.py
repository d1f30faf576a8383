"""Real-time factor of the tabletop: simulated time of a 5 cm push over the wall time it takes.

Run: python benchmarks/bench_world.py
"""

from __future__ import annotations

import time

import pmp_schema as pmp
from pmp_schema import jit

jit.set_mode("compiled")  # steady-state speed: the kernels compiled in this process, not their first-use path


def unit_push_time(kind: str, *, repeats: int = 5) -> tuple[float, float]:
    """Return (simulated s, best wall s) of one approach-push-hold move against ``kind``."""
    best = float("inf")
    simulated = 0.0
    for _ in range(repeats):
        world = pmp.world.Tabletop([pmp.world.catalog(k) for k in pmp.world.KINDS])
        spec = world.spec(kind)
        centre = world.object_position(kind)
        start = centre + [spec.extents[0] / 2 + 0.02 + 0.03, 0, 0]
        world.move_effector("r_hand", [start + [0, 0, 0.08], start], duration=1.0)
        t0, w0 = world.time, time.perf_counter()
        world.move_effector("r_hand", [start, start - [0.08, 0, 0]], duration=1.0, hold=0.5)
        best = min(best, time.perf_counter() - w0)
        simulated = world.time - t0
    return simulated, best


def settle_time(*, seconds: float = 2.0) -> tuple[float, float]:
    """Return (simulated s, wall s) of letting the full scene run with nothing moving."""
    world = pmp.world.Tabletop([pmp.world.catalog(k) for k in pmp.world.KINDS])
    w0 = time.perf_counter()
    world.settle(seconds)
    return seconds, time.perf_counter() - w0


def main() -> None:
    print("tabletop with all six catalog objects and two effectors, timestep 2 ms")
    for kind in ("ball", "cube", "heavy_box"):
        sim, wall = unit_push_time(kind)
        print(f"  5 cm push of the {kind:9s}: {sim:.2f} s simulated in {wall * 1e3:6.1f} ms "
              f"-> real-time factor {sim / wall:5.1f}x")
    sim, wall = settle_time()
    print(f"  settle (no contact bookkeeping): {sim:.2f} s simulated in {wall * 1e3:6.1f} ms "
          f"-> real-time factor {sim / wall:5.1f}x")
    t0 = time.perf_counter()
    for _ in range(10):
        pmp.world.Tabletop([pmp.world.catalog(k) for k in pmp.world.KINDS])
    print(f"  building the scene (MJCF + compile + 0.2 s settle): {(time.perf_counter() - t0) * 100:.1f} ms")


if __name__ == "__main__":
    main()
