"""Reaching: the body schema's covert relaxation against named IK baselines, on the same targets.

The body schema runs one reach at a time (``reach``) and all the targets in one ``reach_many``
call (batched: the same relaxations, each row's verdict equal to its reach's).

Targets are reachable by construction (q uniform inside the limits, target = the effector's
position there; q free of self-collision where the body has collision geometry, checked exactly);
every solve starts from the body's home posture. Success = final error < 1 mm with
every joint inside its limits at every sample (the baselines clip to the limits, so only the error
decides for them). Run:
    python benchmarks/bench_reach.py [--n 1000] [--cases icub_arm,icub_bimanual,panda,ur5,...,icub_pose]
    python benchmarks/bench_reach.py --lean --n 300 --cases icub_arm,icub_bimanual,panda,ur5   (reach / a row)
The --lean mode times a sequential reach against a reach_many row on the same targets (CPU, best of
20 rounds); measured on a loaded machine, six runs: iCub arm 1.77-1.97x, both arms 1.45-1.47x,
panda 1.93-1.99x, ur5 1.65-1.75x (2.21x, 1.71x, 2.35x, 1.95x before the compiled call handed over
one array and its verdict, the rollout's samples became views and the workspaces one buffer each).
Cases: the iCub (one arm, both arms, wrist pose), panda, ur5 and every other curated arm of
example-robot-data (kinova, z1, xarm, so_arm, tiago, g1, baxter and pr2, one arm and both arms).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin
from baselines import DampedLeastSquares, NaiveExplicitPmp, PinkPosition, ScipyLeastSquares

import pmp_schema as pmp
from pmp_schema import jit
from pmp_schema.robots import sampling

jit.set_mode("compiled")  # steady-state speed: the kernels compiled in this process, not their first-use path

try:
    from pink.exceptions import NotWithinConfigurationLimits

    PINK_LIMIT_ERRORS: tuple[type[Exception], ...] = (NotWithinConfigurationLimits,)
except ImportError:
    PINK_LIMIT_ERRORS = ()

CASES = {
    "icub_arm": ("icub", ["r_hand"], ["waist", "right_arm"]),
    "icub_bimanual": ("icub", ["r_hand", "l_hand"], ["waist", "left_arm", "right_arm"]),
    "panda": ("panda", ["panda_hand_tcp"], ["arm"]),
    "ur5": ("ur5", ["tool0"], ["arm"]),
    "talos_arm": ("talos", ["gripper_right_base_link"], ["torso", "right_arm"]),
    "kinova": ("kinova", ["j2s6s200_end_effector"], ["arm"]),
    "z1": ("z1", ["gripperMover"], ["arm"]),
    "xarm": ("xarm", ["link_eef"], ["arm"]),
    "so_arm": ("so_arm", ["gripper_frame_link"], ["arm"]),
    "tiago": ("tiago", ["hand_tool_link"], ["torso", "arm"]),
    "g1_arm": ("g1", ["right_rubber_hand"], ["waist", "right_arm"]),
    "baxter_arm": ("baxter", ["right_gripper"], ["right_arm"]),
    "baxter_bimanual": ("baxter", ["left_gripper", "right_gripper"], ["left_arm", "right_arm"]),
    "pr2_arm": ("pr2", ["r_gripper_tool_frame"], ["torso", "right_arm"]),
    "pr2_bimanual": ("pr2", ["l_gripper_tool_frame", "r_gripper_tool_frame"], ["torso", "left_arm", "right_arm"]),
}


def _stats(name: str, ok: list[bool], times: list[float], cpu: float | None = None) -> dict:
    """Success, median and p95 wall time (ms), and the mean process CPU time per solve (ms) if measured."""
    t = np.array(times) * 1e3
    return {"name": name, "success": float(np.mean(ok)), "median": float(np.median(t)),
            "p95": float(np.percentile(t, 95)), "cpu": None if cpu is None else 1e3 * cpu / len(times)}


def _batch_row(schema, effectors: list[str], targets: list[np.ndarray], q0: np.ndarray) -> dict:
    """The same targets in one ``reach_many`` call: its wall and CPU time per reach (ms)."""
    stacked = {e: np.array([t[k] for t in targets]) for k, e in enumerate(effectors)}
    schema.reach_many({e: v[:2] for e, v in stacked.items()}, q0=q0)  # loads the compiled kernels
    cpu, t0 = time.process_time(), time.perf_counter()
    batch = schema.reach_many(stacked, q0=q0)
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu
    inside = ~(batch.limit_margin < -1e-12)  # NaN (no joint moved) is inside
    row = _stats("PMP batched (reach_many)", list(batch.reached & inside), [wall / len(batch)] * len(batch), cpu)
    row["batched"] = True
    return row


def _paper_row(schema, body, effectors: list[str], targets: list[np.ndarray], q0: np.ndarray) -> dict:
    """The paper's Eq. 3 literally (mode="paper": constant K, 4000 steps) on the first targets."""
    ok, times = [], []
    for tgt in targets:
        t0 = time.perf_counter()
        r = schema.reach(dict(zip(effectors, tgt, strict=True)), q0=q0, mode="paper")
        times.append(time.perf_counter() - t0)
        inside = bool(np.all(r.q >= body.lower - 1e-12) and np.all(r.q <= body.upper + 1e-12))
        ok.append(r.reached and inside)
    return _stats(f"PMP paper mode ({len(targets)} targets)", ok, times)


def _configurations(body, groups: list[str], n: int, seed: int) -> tuple[list[np.ndarray], str]:
    """n configurations drawn in the groups' joints (home elsewhere), free of self-collision with geometry.

    Returns them and a line saying how many draws the collision-free ones took (the pairs checked
    are those the drawn joints move against each other).
    """
    rng = np.random.default_rng(seed)
    if body.collider is None:
        return [body.random_configuration(rng, joints=body.group_joints(groups)) for _ in range(n)], \
            f"targets: {n} draws (no collision geometry)"
    idx = body.joint_indices(body.group_joints(groups))
    draws = [sampling.collision_free(body, body.collider, rng, idx) for _ in range(n)]
    total = sum(d.draws for d in draws)
    note = (f"targets from collision-free configurations: {total} draws for {n} ({100 * n / total:.1f} % free; "
            f"{draws[0].checked} of {len(body.collider.pairs)} checked pairs moved by the drawn joints)")
    return [d.q for d in draws], note


def run_case(case: str, n: int, *, seed: int = 0, naive_n: int = 200, paper_n: int = 50) -> list[dict]:
    """Solve n targets with the body schema and every baseline; return one stats row per solver."""
    robot, effectors, groups = CASES[case]
    body = pmp.robots.example_robot(robot)
    schema = pmp.BodySchema(body, effectors=effectors)
    joints = body.joint_indices(body.group_joints(groups))
    qs, note = _configurations(body, groups, n, seed)
    targets = [np.array([schema.forward(q)[e] for e in effectors]) for q in qs]
    q0 = body.neutral()
    rows = []

    ok, times, attempts = [], [], []
    schema.reach(dict(zip(effectors, targets[0], strict=True)), q0=q0)  # loads the compiled kernels
    cpu = time.process_time()  # CPU time as well: on a shared machine wall time counts the neighbours
    for tgt in targets:
        t0 = time.perf_counter()
        r = schema.reach(dict(zip(effectors, tgt, strict=True)), q0=q0)
        times.append(time.perf_counter() - t0)
        inside = bool(np.all(r.q >= body.lower - 1e-12) and np.all(r.q <= body.upper + 1e-12))
        ok.append(r.reached and inside and abs(r.t[-1] - 1.0) < 1e-12)
        attempts.append(r.attempts)
    row = _stats("PMP body schema", ok, times, time.process_time() - cpu)
    row["retried"] = float(np.mean(np.array(attempts) > 1))
    row["note"] = note
    rows.append(row)
    rows.append(_batch_row(schema, effectors, targets, q0))
    if paper_n:
        rows.append(_paper_row(schema, body, effectors, targets[:paper_n], q0))

    solvers = [DampedLeastSquares(body.model, effectors, joints), ScipyLeastSquares(body.model, effectors, joints)]
    try:
        solvers.append(PinkPosition(body.model, effectors, joints))
    except ImportError:
        print("  (pink not installed: pip install '.[bench]')")
    for solver in solvers:
        ok, times = [], []
        try:  # a first call that sets up caches is not timed, as for the body schema
            solver.solve(q0, targets[0])
        except PINK_LIMIT_ERRORS:
            pass
        cpu = time.process_time()
        for tgt in targets:
            t0 = time.perf_counter()
            try:
                _, res = solver.solve(q0, tgt)
            except PINK_LIMIT_ERRORS:  # pink stops on a limit overshot by round-off: a miss
                res = np.inf
            times.append(time.perf_counter() - t0)
            ok.append(res < 1e-3)
        rows.append(_stats(solver.name, ok, times, time.process_time() - cpu))
    if naive_n <= 0:  # the naive baseline left out (--naive 0)
        return rows
    naive = NaiveExplicitPmp(body.model, effectors, joints)
    ok, times = [], []
    for tgt in targets[:naive_n]:
        t0 = time.perf_counter()
        _, res = naive.solve(q0, tgt)
        times.append(time.perf_counter() - t0)
        ok.append(res < 1e-3)
    rows.append(_stats(f"{naive.name} ({min(naive_n, n)} targets)", ok, times))
    return rows


def run_pose_case(n: int, *, seed: int = 1) -> list[dict]:
    """Full wrist poses of the iCub's right hand (position and rotation): PMP against pink."""
    body = pmp.robots.icub()
    schema = pmp.BodySchema(body, effectors=["r_hand"])
    groups = ["waist", "right_arm"]
    joints = body.joint_indices(body.group_joints(groups))
    qs, note = _configurations(body, groups, n, seed)
    poses = [body.frame_placement(q, "r_hand") for q in qs]
    q0 = body.neutral()

    def good(q: np.ndarray, pose: pin.SE3) -> bool:
        final = body.frame_placement(q, "r_hand")
        angle = np.linalg.norm(pin.log3(pose.rotation @ final.rotation.T))
        return bool(np.linalg.norm(final.translation - pose.translation) < 1e-3 and angle < np.deg2rad(3))

    rows = []
    ok, times = [], []
    for pose in poses:
        t0 = time.perf_counter()
        r = schema.reach({"r_hand": pose.translation}, q0=q0,
                         fields=[pmp.fields.Orientation("r_hand", rotation=pose.rotation)])
        times.append(time.perf_counter() - t0)
        inside = bool(np.all(r.q >= body.lower - 1e-12) and np.all(r.q <= body.upper + 1e-12))
        ok.append(good(r.q_final, pose) and inside)
    rows.append(_stats("PMP body schema", ok, times))
    rows[0]["note"] = note
    try:
        solver = PinkPosition(body.model, ["r_hand"], joints, orientation_cost=0.1)
    except ImportError:
        return rows
    ok, times = [], []
    for pose in poses:
        t0 = time.perf_counter()
        q, _ = solver.solve(q0, [pose])
        times.append(time.perf_counter() - t0)
        ok.append(good(q, pose))
    rows.append(_stats("pink (orientation cost)", ok, times))
    return rows


def run_lean(case: str, n: int, *, seed: int = 0, rounds: int = 20) -> None:
    """A sequential ``reach`` against a ``reach_many`` row on the same targets: CPU time, best of ``rounds``.

    Each round times every target reached one by one, then all of them in one ``reach_many``; the
    best round of each counts (CPU time: the neighbours of a shared machine slow both, unevenly).
    """
    robot, effectors, groups = CASES[case]
    body = pmp.robots.example_robot(robot)
    schema = pmp.BodySchema(body, effectors=effectors)
    rng = np.random.default_rng(seed)
    targets = [schema.forward(body.random_configuration(rng, joints=body.group_joints(groups))) for _ in range(n)]
    targets = [{e: t[e] for e in effectors} for t in targets]
    stacked = {e: np.array([t[e] for t in targets]) for e in effectors}
    q0 = body.neutral()
    first = schema.reach(targets[0], q0=q0)
    _ = first.tau, first.force  # loads the compiled kernels of the lazy trajectories too
    schema.reach_many({e: v[:2] for e, v in stacked.items()}, q0=q0)
    seq, row, med = [], [], []
    for _ in range(rounds):
        times = []
        cpu = time.process_time()
        for tgt in targets:
            t0 = time.perf_counter()
            r = schema.reach(tgt, q0=q0)
            times.append(time.perf_counter() - t0)
        seq.append((time.process_time() - cpu) / n)
        med.append(float(np.median(times)))
        cpu = time.process_time()
        batch = schema.reach_many(stacked, q0=q0)
        row.append((time.process_time() - cpu) / n)
    same = r.reached == batch.reached[-1] and np.array_equal(r.q_final, batch.q_final[-1])
    print(f"\n{case} ({robot}, effectors {effectors}, {n} targets): a sequential reach against a reach_many row")
    print(f"  sequential reach: {1e6 * min(seq):.1f} us CPU per reach (best of {rounds} rounds; median wall "
          f"{1e6 * min(med):.1f} us)")
    print(f"  reach_many row:   {1e6 * min(row):.1f} us CPU per row")
    print(f"  ratio sequential / row: {min(seq) / min(row):.2f} (CPU); median wall / row CPU {min(med) / min(row):.2f};"
          f" last target's verdict and q_final equal: {same}")


def _print(title: str, rows: list[dict]) -> None:
    pmp_row = rows[0]
    print(f"\n{title}")
    if "note" in pmp_row:
        print(f"  {pmp_row['note']}")
    print(f"  {'solver':<28} {'success':>8} {'median ms':>10} {'p95 ms':>8} {'median ratio PMP/solver':>24}"
          f" {'CPU ms':>7} {'CPU ratio':>9}")
    for row in rows:
        ratio = pmp_row["median"] / row["median"]
        extra = f"  (retried {100 * row['retried']:.1f} %)" if "retried" in row else ""
        cpu = "" if row.get("cpu") is None else f" {row['cpu']:>7.3f} {pmp_row['cpu'] / row['cpu']:>9.2f}"
        print(f"  {row['name']:<28} {100 * row['success']:>7.1f}% {row['median']:>10.3f} {row['p95']:>8.3f}"
              f" {ratio:>24.2f}{cpu}{extra}")
    batched = next((r for r in rows if r.get("batched")), None)
    dls = next((r for r in rows if r["name"] == "DLS"), None)
    if batched and dls:  # reaches per second per core: CPU time, as DLS's BLAS uses more than one core
        print(f"  batched throughput: {1e3 / batched['cpu']:.0f} reaches/s per core = "
              f"{dls['cpu'] / batched['cpu']:.1f}x sequential DLS ({1e3 / dls['cpu']:.0f}/s per core), "
              f"{dls['median'] / batched['median']:.1f}x on wall time")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000)
    parser.add_argument("--cases", default=",".join([*CASES, "icub_pose"]))
    parser.add_argument("--naive", type=int, default=200, help="targets for the slow naive baseline")
    parser.add_argument("--paper", type=int, default=50, help="targets for the slow paper mode (0: skip it)")
    parser.add_argument("--lean", action="store_true", help="only the sequential reach / reach_many row ratio")
    args = parser.parse_args()
    for case in args.cases.split(","):
        if args.lean:
            if case != "icub_pose":
                run_lean(case, args.n)
            continue
        if case == "icub_pose":
            _print(f"icub_pose (r_hand position and rotation, {args.n} poses; success: 1 mm and 3 deg)",
                   run_pose_case(args.n))
            continue
        rows = run_case(case, args.n, naive_n=args.naive, paper_n=args.paper)
        _print(f"{case} ({CASES[case][0]}, effectors {CASES[case][1]}, {args.n} targets)", rows)


if __name__ == "__main__":
    main()
