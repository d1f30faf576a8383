"""Collisions: reaches with SelfCollision against the plain reach of the same targets, and the iCub over its table.

Targets are the effectors' positions in configurations drawn uniform inside the limits and free of
self-collision (exact, coal). Each robot reaches them from a collision-free start twice: plainly,
and with ``pmp.fields.SelfCollision(margin=0.01)``. Every sample of every movement is checked
exactly on the URDF's collision geometry. Printed per robot: targets reached, final postures and
samples in self-collision, and the cost of a reach (median ms) with the ratio to the plain reach.

Then the iCub's hands reach points 1, 3 and 5 cm above the table with the table as an obstacle on
every link (``Obstacle.box(..., links="all")``, 5 mm margin): reached, and the deepest any link goes
into the table (exact), against the plain reach of the same points. A point that neither reach gets
to clear of the table is searched independently (``clearance_search.py``: SLSQP over the arm and
waist, checked exactly) and counted unreachable, not missed, when no posture is found.
Run:
    python benchmarks/bench_collisions.py [--n 100] [--cases panda,ur5,kinova,xarm,z1,icub_bimanual] [--table 20]

Measured (100 targets, one run, compiled kernels, a loaded 2-core machine): SelfCollision against
the plain reach of the same targets; cost ratio of the totals (mean) and of the medians.

    case           plain: reached finals/samples in | SelfCollision: reached finals/samples in  mean  median
    panda                  100 %      1 /  29       |                100 %      0 / 0             4.0x   2.2x
    ur5                    100 %      3 /  58       |                100 %      0 / 0             3.8x   3.1x
    kinova                 100 %      8 /  80       |                100 %      0 / 0             6.8x   2.9x
    xarm                   100 %      1 / 147       |                 99 %      0 / 0             7.0x   2.4x
    z1                     100 %      2 / 158       |                100 %      0 / 0             2.7x   2.6x
    iCub bimanual          100 %     77 / 428       |                 98 %      0 / 0          1019x   211x

The iCub's row is after the round with margin 0 (:func:`pmp_schema.recalibration.without_margin`)
and the continuation from where the closest attempt stopped (:mod:`pmp_schema.continuation`): 88 %
before them; the xarm 99 -> 100 % with them (its one miss continued; medians 2.6, 2.9, 2.9, 2.3, 2.5x, means
2.7-11x in that run), the other arms as they were. The iCub's one colliding reach (every attempt through
the root link in the chest, 60 samples) is continued from its last sample clear of it and reaches; a
miss that the reach without the field gets to gets every attempt, its continuations' too (held by the
body): 97 -> 98 %.
Another run of the same arms: medians 2.6, 3.0, 2.8, 2.5 and 2.5x (the medians move by some 0.3-0.5x
between runs on this machine). Before the verdict's bounds were raised to the hulls' separation
along the nearest spheres' axis (:mod:`pmp_schema.robots.hull_support`), the medians were 2.6,
3.1, 3.2, 3.7 and 2.5x (2.7, 2.8, 3.2, 4.5 and 1.5x in another run): the xarm's verdict had asked
coal for 24 hull distances a reach (2411 in 100 reaches, 16-58 mm apart, 30 us each), 97 % of which
the separation resolves before coal. The means are dominated by the few reaches that retry: a
retry of 100 steps with the field costs 0.7-1 ms against some 0.1 ms plain (kinova: 26 of 100
reaches retried, 53 of their 66 ms). Before the terminal hold with contacts shortened its long steps
instead of ending at them (``network/engine/relaxation.py:_hold``), 35 of the xarm's
100 reaches with the field had needed a retry (10 of the plain reaches; 9 after); the iCub reached 82-83 %.
The iCub
bimanual reaches with the field reached 40 % of 30 targets (1 final posture, 62 samples in
collision) before each link pair's spheres had their measured slack
(:mod:`pmp_schema.robots.sphere_slack`): its spheres measured its arms and hips 30-50 mm closer to
its chest than coal did, and the field with a 10 mm margin held them 40-60 mm off. With the slack, 60
% of those 30; with the recalibrated retries (:mod:`pmp_schema.recalibration`), 83 % of 100, 0.5 s
per reach on average; with the hold's shortened steps, 88 %. Its misses (at 83 %): 13 of the 17 end
1-62 mm short after the recalibrated rounds, with
the right shoulder's link and upper arm inside the field's margin (their clearance, set by the
shoulder's joints, is under 10 mm in 76 % of the arm's configurations and 1.4 mm at the start); 3
end 117-257 mm short (not recalibrated: beyond 10 cm); 1 reaches its target through a collision
that every attempt had (its best is the closest of colliding attempts: its 60 samples in
collision). The verdict's hulls are the meshes' convex hulls: the meshes' triangles taken as a
convex shape had let 4 of 30 iCub reaches end collision-free by the verdict and in collision by
coal. The spheres are centred inside their links (k-means clusters of a grid in each object's
hull): centred on the surface they had reached 30-80 mm out of the kinova's and the iCub's links.
A reach with the field runs through the prepared plan's one compiled call (as the plain reach does)
with its verdict's sphere bounds in one more; the volume kernels skip far link pairs whole; the
verdict asks coal's distance before its collision query. A step through a contact whose interval
can no longer be halved is halved in length (``volume_kernels.SHORTENINGS``).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from clearance_search import ClearanceSearch

import pmp_schema as pmp

CASES = {
    "panda": ("panda", ["panda_hand_tcp"], ["arm"]),
    "ur5": ("ur5", ["tool0"], ["arm"]),
    "kinova": ("kinova", ["j2s6s200_end_effector"], ["arm"]),
    "xarm": ("xarm", ["link_eef"], ["arm"]),
    "z1": ("z1", ["gripperMover"], ["arm"]),
    "icub_bimanual": ("icub", ["r_hand", "l_hand"], ["waist", "left_arm", "right_arm"]),
}
#: The iCub's home has its forearms in its chest (22 mm on the right); arms further out are clear.
ICUB_START = {"l_shoulder_roll": 0.8, "r_shoulder_roll": 0.8}
TABLE_TOP = -0.13


def start_of(body: pmp.robots.Body) -> np.ndarray:
    """Home, with the iCub's arms out of its chest."""
    q = body.neutral()
    if body.name == "icub":
        for joint, value in ICUB_START.items():
            q[body.joint_names.index(joint)] = value
    if body.self_collisions(q):
        raise SystemExit(f"{body.name}: the start posture is in self-collision: {body.self_collisions(q)}")
    return q


def _run(schema: pmp.BodySchema, targets: list[dict], q0: np.ndarray, fields: list) -> dict:
    body = schema.body
    reached, finals, samples, times = [], 0, 0, []
    for target in targets:
        t0 = time.perf_counter()
        r = schema.reach(target, q0=q0, fields=fields)
        times.append(time.perf_counter() - t0)
        inside = [len(body.collider.colliding(q)) > 0 for q in r.q]  # exact, whatever the field saw
        finals += int(inside[-1])
        samples += int(np.sum(inside))
        reached.append(r.reached)
    return {"reached": float(np.mean(reached)), "finals": finals, "samples": samples,
            "median_ms": 1e3 * float(np.median(times)), "total_s": float(np.sum(times))}


def run_case(case: str, n: int, *, seed: int = 0) -> tuple[dict, dict]:
    """The plain and the self-collision-free reaches of n collision-free targets."""
    robot, effectors, groups = CASES[case]
    body = pmp.robots.example_robot(robot)
    schema = pmp.BodySchema(body, effectors=effectors)
    rng = np.random.default_rng(seed)
    joints = body.group_joints(groups)
    targets = [schema.forward(body.random_configuration(rng, joints=joints, collision_free=True)) for _ in range(n)]
    q0 = start_of(body)
    for fields in ([], [pmp.fields.SelfCollision()]):  # pairs, spheres and kernels loaded for both
        schema.reach(targets[0], q0=q0, fields=fields)
    pmp.jit.wait()  # the compiled kernels are measured, not their first use
    plain = _run(schema, targets, q0, [])
    kept = _run(schema, targets, q0, [pmp.fields.SelfCollision(margin=0.01)])
    return plain, kept


def table_case(n: int, height: float, *, seed: int = 0) -> dict:
    """The iCub's hands to points ``height`` (m) above the table top, the table kept out of every link.

    A point that neither reach gets to with no link inside the table is searched for a posture that
    does (:class:`~clearance_search.ClearanceSearch`, independent of the body schema): where none is
    found it is counted unreachable, not a miss. Returns per reach its count reached with no link
    inside and its deepest link (m, <= 0), and the unreachable points with the best clearance found.
    """
    body = pmp.robots.icub()
    schema = pmp.BodySchema(body, effectors=["r_hand", "l_hand"])
    table = pmp.fields.Obstacle.box((-0.30, 0.0, TABLE_TOP - 0.025), (0.20, 0.40, 0.025), links="all", margin=0.005,
                                    effectors=())
    rng = np.random.default_rng(seed)
    q0 = start_of(body)
    searches = {side: ClearanceSearch(body, table, body.group_joints(["waist", f"{side}_arm"]), restarts=12)
                for side in ("right", "left")}
    out = {"plain": [0, 0.0], "table": [0, 0.0], "unreachable": [0, -np.inf]}
    for k in range(n):
        hand = ("r_hand", "l_hand")[k % 2]
        side = 1.0 if hand == "r_hand" else -1.0
        point = np.array([rng.uniform(-0.34, -0.18), side * rng.uniform(0.0, 0.28), TABLE_TOP + height])
        clear = False
        for label, fields in (("plain", []), ("table", [table])):
            r = schema.reach({hand: point}, q0=q0, fields=fields)
            deepest = min(0.0, float(body.volume.check(r.q, (table,), False)))
            out[label][0] += int(r.reached and deepest >= 0.0)
            out[label][1] = min(out[label][1], deepest)
            clear = clear or (r.reached and deepest >= 0.0)
        if not clear:  # from the start and random postures, not from the reaches': the same whatever they did
            best = searches["right" if side > 0 else "left"].best(hand, point, [q0], np.random.default_rng(k))
            if best.clearance < 0.0:
                out["unreachable"][0] += 1
                out["unreachable"][1] = max(out["unreachable"][1], best.clearance)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100)
    parser.add_argument("--table", type=int, default=20, help="points above the table")
    parser.add_argument("--cases", default=",".join(CASES))
    args = parser.parse_args()
    cases = [c for c in args.cases.split(",") if c]
    if cases:
        print(f"{'case':15s} {'field':15s} {'reached':>8s} {'finals in':>9s} {'samples in':>10s} "
              f"{'median ms':>9s} {'cost ratio':>10s} {'median ratio':>12s}")
    for case in cases:
        plain, kept = run_case(case, args.n)
        for label, row in (("plain", plain), ("SelfCollision", kept)):
            ratio, median = row["total_s"] / plain["total_s"], row["median_ms"] / plain["median_ms"]
            print(f"{case:15s} {label:15s} {100 * row['reached']:7.1f}% {row['finals']:9d} {row['samples']:10d} "
                  f"{row['median_ms']:9.2f} {ratio:9.1f}x {median:11.1f}x")
    for height in (0.01, 0.03, 0.05) if args.table else ():
        t = table_case(args.table, height)
        unreachable, best = t.pop("unreachable")
        possible = args.table - unreachable
        for label, (ok, deepest) in t.items():
            print(f"iCub hands {100 * height:.0f} cm above the table, {label:5s}: {ok}/{possible} reachable points "
                  f"reached with no link inside it; deepest link {abs(1e3 * deepest):.1f} mm inside")
        if unreachable:
            print(f"iCub hands {100 * height:.0f} cm above the table: {unreachable}/{args.table} unreachable, no "
                  f"posture found with the hand on the point and no link in the table (best found: "
                  f"{-1e3 * best:.1f} mm inside)")


if __name__ == "__main__":
    main()
