"""Full 6-D poses: the body schema's pose goals against TRAC-IK and pink, on the same poses, in one run.

Poses are the effector's placement at configurations drawn uniformly inside the joint limits of
its chain; every solve starts from the body's home posture. A solve succeeds when its final
configuration, checked with Pinocchio's forward kinematics (not the solver's own verdict), puts the
effector within 1e-5 m and 1e-5 rad (the angle of R_T R^T) of the pose, every joint inside its
limits. Baselines:

- TRAC-IK (its C++ solver through ``pytracik``): Speed mode, epsilon 1e-5, 5 ms timeout, its
  joint limits set from Pinocchio's (KDL reads example-robot-data's panda limits as zeros);
- pink: a FrameTask on position and orientation with ConfigurationLimit, on the first poses.

Times are wall time per solve (median) and process CPU time per solve (mean; TRAC-IK runs two
threads, so its CPU time is what one core spends per pose). reach_many is timed on its second call
over the poses: the first binds each attempt's plan (kept by the schema), as TRAC-IK's solver is
built before its timing. Run:
    python benchmarks/bench_pose.py [--n 500] [--pink-n 50] [--cases panda,ur5,kinova,xarm,z1,icub_arm]

Measured (200 poses each, one run on a loaded 2-core machine; covert pose reaches start with
``modes.POSE_FIRST``, then the pose retries of ``modes.POSE_RETRIES`` after the first, with their
Gauss-Newton steps damped by the error, ``modes.POSE_LEVENBERG``; the terminal hold ends where the
joints on their limits leave it no way down the error, ``kernels.STALL``; reach_many's rows share one
compiled workspace): PMP 99.5 / 99.5 / 100 / 100 / 99.5 / 100 % on panda, ur5, kinova, xarm, z1 and
the iCub arm by the independent check (TRAC-IK 87.0 / 95.0 / 96.5 / 91.5 / 95.5 / 83.0 %, pink on the
first 50: 92 / 90 / 76 / 88 / 76 / 90 %); the sequential reach's median 1.62 / 1.99 / 1.72 / 3.15 /
2.43 / 5.61x faster than TRAC-IK's; reach_many's throughput per core 12.0 / 15.2 / 11.9 / 29.6 / 15.3 /
33.1x TRAC-IK's (its CPU per pose 0.089 / 0.063 / 0.056 / 0.035 / 0.059 / 0.034 ms in that run, where
the previous run had measured z1's at 0.146 ms, 8.2x). TRAC-IK's own CPU per pose varies from run to
run with the load, 0.6-1.8 ms (0.67-1.12 ms in that run).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import replace
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

import pmp_schema as pmp
from pmp_schema import jit
from pmp_schema.modes import COVERT
from pmp_schema.robots.example_robots import robots_dir
from pmp_schema.robots.specs import SPECS

jit.set_mode("compiled")  # steady-state speed: the kernels compiled in this process, not their first-use path

#: case -> (robot, effector, groups of the effector's chain, URDF below example-robot-data's robots dir)
CASES = {
    "panda": ("panda", "panda_hand_tcp", ["arm"]),
    "ur5": ("ur5", "tool0", ["arm"]),
    "kinova": ("kinova", "j2s6s200_end_effector", ["arm"]),
    "xarm": ("xarm", "link_eef", ["arm"]),
    "z1": ("z1", "gripperMover", ["arm"]),
    "icub_arm": ("icub", "r_hand", ["waist", "right_arm"]),
}
POSITION_TOL, ANGLE_TOL = 1e-5, 1e-5  # m, rad
SETTINGS = replace(COVERT, position_tolerance=POSITION_TOL, angle_tolerance=ANGLE_TOL)


def _urdf(robot: str) -> tuple[str, str]:
    """The robot's URDF text and its root link."""
    path = robots_dir() / ("icub_description/robots/icub.urdf" if robot == "icub" else SPECS[robot].urdf)
    tree = ElementTree.parse(path)
    children = {c.get("link") for c in tree.iter("child")}
    root = next(link.get("name") for link in tree.getroot().iter("link") if link.get("name") not in children)
    return path.read_text(), root


class Checker:
    """The independent verdict: Pinocchio's forward kinematics of a solver's answer against the pose."""

    def __init__(self, body: pmp.Body, effector: str) -> None:
        self.body, self.effector = body, effector

    def errors(self, q: np.ndarray, pose: pin.SE3) -> tuple[float, float]:
        """(distance (m), angle (rad, scipy's)) of the effector at q from the pose."""
        final = self.body.frame_placement(q, self.effector)
        angle = Rotation.from_matrix(pose.rotation @ final.rotation.T).magnitude()
        return float(np.linalg.norm(final.translation - pose.translation)), float(angle)

    def good(self, q: np.ndarray, pose: pin.SE3) -> bool:
        """Within both tolerances, every joint inside its limits."""
        dist, angle = self.errors(q, pose)
        inside = bool(np.all(q >= self.body.lower - 1e-12) and np.all(q <= self.body.upper + 1e-12))
        return dist < POSITION_TOL and angle < ANGLE_TOL and inside


class TracIk:
    """TRAC-IK through pytracik, on the chain from the URDF's root link to the effector."""

    name = "TRAC-IK (Speed, 5 ms)"

    def __init__(self, body: pmp.Body, robot: str, effector: str) -> None:
        import pytracik

        self.lib, self.body, self.verdicts = pytracik, body, []
        model = body.model
        text, root = _urdf(robot)
        joint = model.frames[body.frame_id(effector)].parentJoint
        chain = [j for j in model.supports[joint] if j > 0]
        self.columns = np.array([model.joints[j].idx_q for j in chain])
        # the tip: the link that the effector's joint moves (beyond it, joints locked in the body are
        # fixed: the effector is a constant offset from it)
        parent = model.getFrameId(model.names[joint], pin.FrameType.JOINT)
        tip = next(f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentFrame == parent)
        q = body.neutral()
        self.offset = body.frame_placement(q, tip).actInv(body.frame_placement(q, effector))
        fd, err = os.dup(2), os.open(os.devnull, os.O_WRONLY)
        os.dup2(err, 2)  # KDL complains on stderr about root links with an inertia
        try:
            self.solver = pytracik.TRAC_IK(root, tip, text, 0.005, 1e-5, pytracik.Speed)
        finally:
            os.dup2(fd, 2)
            os.close(fd)
            os.close(err)
        if pytracik.get_num_joints(self.solver) != len(chain):
            raise RuntimeError(f"TRAC-IK's chain has {pytracik.get_num_joints(self.solver)} joints, ours {len(chain)}")
        pytracik.set_joint_limits(self.solver, body.lower[self.columns].tolist(), body.upper[self.columns].tolist())

    def solve(self, q0: np.ndarray, pose: pin.SE3) -> np.ndarray:
        """The configuration TRAC-IK returns (q0 where it fails)."""
        tip = pose * self.offset.inverse()
        x, y, z, w = pin.Quaternion(tip.rotation).coeffs()
        out = self.lib.ik(self.solver, q0[self.columns], *tip.translation, x, y, z, w)
        q = q0.copy()
        self.verdicts.append(out[0] >= 0)
        if out[0] >= 0:
            q[self.columns] = out[1:]
        return q


class PinkPose:
    """pink: FrameTask (position and orientation) with ConfigurationLimit, daqp, until both tolerances hold."""

    name = "pink (FrameTask)"

    def __init__(self, body: pmp.Body, effector: str, joints: np.ndarray, *, max_iter: int = 200) -> None:
        import pink
        from pink.limits import ConfigurationLimit
        from pink.tasks import FrameTask

        self.pink, self.body, self.max_iter = pink, body, max_iter
        self.task = FrameTask(effector, position_cost=1.0, orientation_cost=1.0)
        self.limits = [ConfigurationLimit(body.model)]
        self.mask = np.zeros(body.model.nv, dtype=bool)
        self.mask[joints] = True

    def solve(self, q0: np.ndarray, pose: pin.SE3) -> np.ndarray:
        """Integrate pink's velocity from q0 (1 s steps) until the pose is within the tolerances."""
        from pink.exceptions import NoSolutionFound, NotWithinConfigurationLimits

        conf = self.pink.Configuration(self.body.model, self.body.model.createData(), q0.copy())
        self.task.set_target(pose)
        for _ in range(self.max_iter):
            e = self.task.compute_error(conf)
            if np.linalg.norm(e[:3]) < POSITION_TOL and np.linalg.norm(e[3:]) < ANGLE_TOL:
                break
            try:
                v = self.pink.solve_ik(conf, [self.task], 1.0, solver="daqp", limits=self.limits, damping=1e-12)
            except (NotWithinConfigurationLimits, NoSolutionFound):  # pink stops: a miss unless already there
                break
            v[~self.mask] = 0.0
            conf.integrate_inplace(v, 1.0)
        return conf.q.copy()


def _row(name: str, ok: list[bool], wall: list[float], cpu: float) -> dict:
    t = 1e3 * np.array(wall)
    return {"name": name, "success": float(np.mean(ok)), "median": float(np.median(t)),
            "p95": float(np.percentile(t, 95)), "cpu": 1e3 * cpu / len(wall), "n": len(wall)}


def _timed(solve, poses: list[pin.SE3], check: Checker) -> tuple[list[bool], list[float], float]:
    ok, wall = [], []
    cpu = time.process_time()
    for pose in poses:
        t0 = time.perf_counter()
        q = solve(pose)
        wall.append(time.perf_counter() - t0)
        ok.append(check.good(q, pose))
    return ok, wall, time.process_time() - cpu


def run_case(case: str, n: int, *, pink_n: int, seed: int = 0) -> list[dict]:
    """The n poses of one case solved by the body schema (reach, reach_many), TRAC-IK and pink."""
    robot, effector, groups = CASES[case]
    body = pmp.robots.icub() if robot == "icub" else pmp.robots.example_robot(robot)
    schema = pmp.BodySchema(body, effectors=[effector])
    chain = body.group_joints(groups)
    rng = np.random.default_rng(seed)
    poses = [body.frame_placement(body.random_configuration(rng, joints=chain), effector) for _ in range(n)]
    q0, check = body.neutral(), Checker(body, effector)
    rows = []

    schema.reach({effector: poses[0]}, q0=q0, settings=SETTINGS)  # loads the compiled kernels
    attempts = []

    def reach(pose: pin.SE3) -> np.ndarray:
        r = schema.reach({effector: pose}, q0=q0, settings=SETTINGS)
        attempts.append(r.attempts)
        return r.q_final

    rows.append(_row("PMP reach", *_timed(reach, poses, check)))
    rows[-1]["retried"] = float(np.mean(np.array(attempts) > 1))
    stacked = np.array([p.homogeneous for p in poses])
    schema.reach_many(stacked, q0=q0, settings=SETTINGS)  # binds each attempt's plan once, as TRAC-IK's is built
    cpu, t0 = time.process_time(), time.perf_counter()
    batch = schema.reach_many(stacked, q0=q0, settings=SETTINGS)
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu
    ok = [check.good(q, p) for q, p in zip(batch.q_final, poses, strict=True)]
    rows.append(_row("PMP reach_many", ok, [wall / n] * n, cpu) | {"batched": True})

    tracik = TracIk(body, robot, effector)
    rows.append(_row(tracik.name, *_timed(lambda p: tracik.solve(q0, p), poses, check)))
    rows[-1]["own"] = float(np.mean(tracik.verdicts))
    if pink_n <= 0:  # pink left out (--pink-n 0)
        return rows
    try:
        pink = PinkPose(body, effector, body.joint_indices(chain))
    except ImportError:
        print("  (pink not installed: pip install '.[bench]')")
    else:
        rows.append(_row(f"{pink.name}, {pink_n} poses", *_timed(lambda p: pink.solve(q0, p), poses[:pink_n], check)))
    return rows


def _print(case: str, rows: list[dict]) -> dict:
    base = next(r for r in rows if r["name"].startswith("TRAC-IK"))
    print(f"\n{case}: {rows[0]['n']} poses at {POSITION_TOL:g} m and {ANGLE_TOL:g} rad, from home")
    print(f"  {'solver':<26} {'success':>8} {'median ms':>10} {'p95 ms':>8} {'CPU ms':>8} "
          f"{'TRAC-IK/solver median':>22} {'TRAC-IK/solver CPU':>19}")
    for row in rows:
        extra = f"  (retried {100 * row['retried']:.1f} %)" if "retried" in row else ""
        extra += f"  (its own verdict: {100 * row['own']:.1f} %)" if "own" in row else ""
        median = "" if row.get("batched") else f"{base['median'] / row['median']:>22.2f}"
        print(f"  {row['name']:<26} {100 * row['success']:>7.1f}% {row['median']:>10.3f} {row['p95']:>8.3f} "
              f"{row['cpu']:>8.3f} {median:>22} {base['cpu'] / row['cpu']:>19.2f}{extra}")
    return {"case": case, "success": rows[0]["success"], "batch_success": rows[1]["success"],
            "median_ratio": base["median"] / rows[0]["median"], "throughput_ratio": base["cpu"] / rows[1]["cpu"]}


def main(argv: list[str] | None = None) -> None:
    """Run the cases and print one table each, then the targets' summary."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=500)
    parser.add_argument("--pink-n", type=int, default=50)
    parser.add_argument("--cases", default=",".join(CASES))
    args = parser.parse_args(argv)
    summary = [_print(c, run_case(c, args.n, pink_n=args.pink_n)) for c in args.cases.split(",")]
    print("\ntargets: success >= 99.5 %, median no slower than TRAC-IK's, reach_many >= 10x its throughput per core")
    for s in summary:
        print(f"  {s['case']:<10} reach {100 * s['success']:6.2f} %  reach_many {100 * s['batch_success']:6.2f} %  "
              f"TRAC-IK/PMP median {s['median_ratio']:6.2f}x  throughput per core {s['throughput_ratio']:6.1f}x")


if __name__ == "__main__":
    sys.exit(main())
