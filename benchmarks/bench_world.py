"""Real-time factor of the tabletop: simulated time of a 5 cm push over the wall time it takes.

And the world with the iCub's own body (17 moving joints, 2 ms step): an overt reach executed by the
joint servos, against bare mj_step of the same model in the same run (the bookkeeping's price).

Run: python benchmarks/bench_world.py
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

import pmp_schema as pmp
from pmp_schema import jit
from pmp_schema.schema import OVERT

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


def robot_execution(objects: list, *, repeats: int = 5) -> dict[str, tuple[float, float]]:
    """(simulated s, best wall s) of the iCub executing a 2 s overt reach: free, and pressing on the table."""
    body = pmp.robots.icub()
    schema = pmp.BodySchema(body, effectors=["r_hand", "l_hand"])
    world = pmp.world.Tabletop(objects, robot=body)
    free = schema.reach({"r_hand": world.effector_position("r_hand") + [-0.05, 0.0, 0.05]}, q0=world.q_command,
                        duration=2.0, settings=OVERT)
    axis = body.grips["r_hand"].translation / np.linalg.norm(body.grips["r_hand"].translation)
    up = pmp.fields.Orientation(effector="r_hand", axis=axis, direction=np.array([0.0, 0.0, 1.0]))
    pressing = schema.reach({"r_hand": np.array([-0.25, 0.15, -0.06])}, q0=world.q_command, duration=2.0,
                            settings=OVERT, fields=[up])
    out = {}
    for label, rollout in (("free reach", free), ("forearm on the table", pressing)):
        best, simulated = float("inf"), 0.0
        for _ in range(repeats):
            w = world.copy()
            w0 = time.perf_counter()
            ex = w.execute(rollout)
            best = min(best, time.perf_counter() - w0)
            simulated = float(ex.t[-1])
        out[label] = (simulated, best)
    bare = world.copy()
    steps = round(2.0 / bare.timestep)
    best = float("inf")
    for _ in range(repeats):
        w0 = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(bare.model, bare.data)
        best = min(best, time.perf_counter() - w0)
    out["bare mj_step (baseline)"] = (2.0, best)
    t0 = time.perf_counter()
    for _ in range(3):
        pmp.world.Tabletop(objects, robot=body)
    out["build"] = (0.0, (time.perf_counter() - t0) / 3)
    return out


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
    fig10 = [pmp.world.catalog("face", position=(-0.27, 0.31)), pmp.world.catalog("body", position=(-0.28, -0.28))]
    for title, objects in (("the Fig. 10 layout (face and body)", fig10),
                           ("all six catalog objects", [pmp.world.catalog(k) for k in pmp.world.KINDS])):
        print(f"{title} and the iCub's body (17 moving joints, 28 collision hulls), timestep 2 ms")
        runs = robot_execution(objects)
        build = runs.pop("build")[1]
        _, bare = runs["bare mj_step (baseline)"]
        for label, (sim, wall) in runs.items():
            print(f"  {label:24s}: {sim:.2f} s simulated in {wall * 1e3:6.1f} ms -> real-time factor "
                  f"{sim / wall:5.1f}x ({wall / bare:4.2f}x the bare steps' wall time)")
        print(f"  building the robot's scene (MJCF + compile + 0.2 s settle): {build * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
