"""Compiled kinematics against Pinocchio called from Python, on the same configurations.

What one relaxation step needs: the effectors' positions and their LOCAL_WORLD_ALIGNED Jacobians.
Three ways, timed per configuration:
  - Pinocchio from Python: computeJointJacobians, updateFramePlacement, getFrameJacobian per effector
    (the call sequence of the relaxation and of the DLS baseline);
  - the compiled program through its Python method (one Python call into the compiled kernels);
  - the three compiled kernels called from a compiled loop (what a compiled relaxation step does; calling
    them one by one is faster there than through their one-call wrapper ``kinematics``).
Run:
    python benchmarks/bench_kinematics.py [--n 20000] [--robots icub,panda,talos]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin
from numba import njit

import pmp_schema as pmp
from pmp_schema import jit
from pmp_schema.network.kinematics import compile_kinematics
from pmp_schema.network.kinematics_kernels import frame_forward_kinematics, frame_jacobians, joint_forward_kinematics

jit.set_mode("compiled")  # steady-state speed: the kernels compiled in this process, not their first-use path

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@njit(cache=True)
def _compiled_loop(arrays, joints, frames, qs, jr, jt, fr, ft, jac) -> float:  # noqa: ANN001
    parents, types, axes, jrot, jtrans, idx_q, idx_v, fjoint, frot, ftrans = arrays
    acc = 0.0
    for s in range(qs.shape[0]):
        joint_forward_kinematics(parents, types, axes, jrot, jtrans, idx_q, joints, qs[s], jr, jt)
        frame_forward_kinematics(fjoint, frot, ftrans, frames, jr, jt, fr, ft)
        frame_jacobians(parents, types, axes, idx_v, fjoint, frames, jr, jt, ft, jac)
        acc += ft[0, 0] + jac[0, 0, 0]
    return acc


def run(robot: str, n: int, seed: int = 0) -> dict[str, float]:
    """Microseconds per configuration for each way, on n random configurations of the robot."""
    body = pmp.robots.example_robot(robot)
    effectors = list(body.effectors)
    model, data = body.model, body.model.createData()
    fids = [model.getFrameId(e) for e in effectors]
    rng = np.random.default_rng(seed)
    qs = np.array([body.random_configuration(rng) for _ in range(n)])
    prog = compile_kinematics(model)
    ws = prog.workspace(effectors)
    arrays = prog.arrays
    _compiled_loop(arrays, ws.joints, ws.frames, qs[:2], ws.joint_rotation, ws.joint_translation, ws.frame_rotation,
                   ws.frame_translation, ws.jacobian)
    prog.evaluate(qs[0], ws)

    t0 = time.perf_counter()
    for q in qs:
        pin.computeJointJacobians(model, data, q)
        for f in fids:
            pin.updateFramePlacement(model, data, f)
            pin.getFrameJacobian(model, data, f, LWA)
    t_pin = time.perf_counter() - t0
    t0 = time.perf_counter()
    for q in qs:
        prog.evaluate(q, ws)
    t_method = time.perf_counter() - t0
    t0 = time.perf_counter()
    _compiled_loop(arrays, ws.joints, ws.frames, qs, ws.joint_rotation, ws.joint_translation, ws.frame_rotation,
                   ws.frame_translation, ws.jacobian)
    t_loop = time.perf_counter() - t0
    return {"pin": 1e6 * t_pin / n, "method": 1e6 * t_method / n, "loop": 1e6 * t_loop / n,
            "nq": body.nq, "frames": len(fids)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=20000)
    parser.add_argument("--robots", default="icub,panda,ur5,talos")
    args = parser.parse_args()
    print(f"{'robot':<8} {'nq':>3} {'frames':>6} {'pinocchio us':>13} {'program us':>11} {'compiled us':>12} "
          f"{'pin/program':>12} {'pin/compiled':>13}")
    for robot in args.robots.split(","):
        r = run(robot, args.n)
        print(f"{robot:<8} {r['nq']:>3} {r['frames']:>6} {r['pin']:>13.2f} {r['method']:>11.2f} {r['loop']:>12.2f} "
              f"{r['pin'] / r['method']:>12.2f} {r['pin'] / r['loop']:>13.2f}")


if __name__ == "__main__":
    main()
