"""Baseline inverse-kinematics solvers that the body schema is measured against, on the same targets."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from scipy.optimize import least_squares

LWA = pin.LOCAL_WORLD_ALIGNED


class DampedLeastSquares:
    """Full-step damped least squares, lambda = 1e-6, iterates clipped to the joint limits."""

    name = "DLS"

    def __init__(self, model: pin.Model, frames: Sequence[str], joints: np.ndarray, *, lam: float = 1e-6,
                 max_iter: int = 100, tol: float = 1e-3) -> None:
        self.model, self.data = model, model.createData()
        self.fids = [model.getFrameId(f) for f in frames]
        self.joints = joints
        self.lam, self.max_iter, self.tol = lam, max_iter, tol
        self.lo, self.hi = model.lowerPositionLimit, model.upperPositionLimit

    def solve(self, q0: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, float]:
        """Iterate from q0 towards the stacked targets; return (q, largest residual in m)."""
        q = q0.copy()
        m = len(self.fids)
        for _ in range(self.max_iter):
            pin.computeJointJacobians(self.model, self.data, q)
            err = np.empty(3 * m)
            jac = np.empty((3 * m, len(self.joints)))
            for i, fid in enumerate(self.fids):
                err[3 * i : 3 * i + 3] = targets[i] - pin.updateFramePlacement(self.model, self.data, fid).translation
                jac[3 * i : 3 * i + 3] = pin.getFrameJacobian(self.model, self.data, fid, LWA)[:3, self.joints]
            res = np.linalg.norm(err.reshape(m, 3), axis=1).max()
            if res < self.tol:
                return q, float(res)
            dq = jac.T @ np.linalg.solve(jac @ jac.T + self.lam * np.eye(3 * m), err)
            q[self.joints] = np.clip(q[self.joints] + dq, self.lo[self.joints], self.hi[self.joints])
        pin.framesForwardKinematics(self.model, self.data, q)
        res = max(np.linalg.norm(targets[i] - self.data.oMf[f].translation) for i, f in enumerate(self.fids))
        return q, float(res)


class ScipyLeastSquares:
    """scipy.optimize.least_squares, trust-region reflective, with the joint limits as bounds."""

    name = "scipy"

    def __init__(self, model: pin.Model, frames: Sequence[str], joints: np.ndarray, *, tol: float = 1e-3) -> None:
        self.model, self.data = model, model.createData()
        self.fids = [model.getFrameId(f) for f in frames]
        self.joints, self.tol = joints, tol
        self.lo, self.hi = model.lowerPositionLimit[joints], model.upperPositionLimit[joints]

    def solve(self, q0: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, float]:
        """Least squares from q0; return (q, largest residual in m)."""
        q = q0.copy()

        def residual(z: np.ndarray) -> np.ndarray:
            q[self.joints] = z
            pin.framesForwardKinematics(self.model, self.data, q)
            return np.concatenate([self.data.oMf[f].translation - targets[i] for i, f in enumerate(self.fids)])

        def jacobian(z: np.ndarray) -> np.ndarray:
            q[self.joints] = z
            pin.computeJointJacobians(self.model, self.data, q)
            pin.updateFramePlacements(self.model, self.data)
            return np.vstack([pin.getFrameJacobian(self.model, self.data, f, LWA)[:3, self.joints] for f in self.fids])

        z0 = np.clip(q0[self.joints], self.lo, self.hi)
        sol = least_squares(residual, z0, jac=jacobian, bounds=(self.lo, self.hi), method="trf", xtol=1e-10,
                            ftol=1e-10, gtol=1e-10, max_nfev=200)
        q[self.joints] = sol.x
        res = np.linalg.norm(residual(sol.x).reshape(-1, 3), axis=1).max()
        return q.copy(), float(res)


class PinkPosition:
    """pink differential IK: FrameTask (position only) + ConfigurationLimit, solved with daqp."""

    name = "pink"

    def __init__(self, model: pin.Model, frames: Sequence[str], joints: np.ndarray, *, dt: float = 1.0,
                 max_iter: int = 100, tol: float = 1e-3, orientation_cost: float = 0.0) -> None:
        import pink
        from pink.limits import ConfigurationLimit
        from pink.tasks import FrameTask

        self.pink = pink
        locked = [model.names[j] for j in range(1, model.njoints) if model.joints[j].idx_q not in set(joints)]
        self.model = model
        self.reduced = model
        self.frames = list(frames)
        self.tasks = [FrameTask(f, position_cost=1.0, orientation_cost=orientation_cost) for f in frames]
        self.with_orientation = orientation_cost > 0
        self.limits = [ConfigurationLimit(model)]
        self.locked = locked
        self.joints = joints
        self.dt, self.max_iter, self.tol = dt, max_iter, tol

    def solve(self, q0: np.ndarray, targets: np.ndarray | Sequence[pin.SE3]) -> tuple[np.ndarray, float]:
        """Integrate pink's velocity from q0; return (q, largest position residual in m)."""
        pink = self.pink
        conf = pink.Configuration(self.model, self.model.createData(), q0.copy())
        for task, tgt in zip(self.tasks, targets, strict=True):
            goal = tgt if isinstance(tgt, pin.SE3) else pin.SE3(np.eye(3), np.asarray(tgt))
            task.set_target(goal)
        mask = np.zeros(self.model.nv, dtype=bool)
        mask[self.joints] = True
        res = np.inf
        for _ in range(self.max_iter):
            res = max(np.linalg.norm(t.compute_error(conf)[:3]) for t in self.tasks)
            if res < self.tol and (not self.with_orientation or all(
                np.linalg.norm(t.compute_error(conf)[3:]) < np.deg2rad(3) for t in self.tasks
            )):
                break
            v = pink.solve_ik(conf, self.tasks, self.dt, solver="daqp", limits=self.limits, damping=1e-12)
            v[~mask] = 0.0
            conf.integrate_inplace(v, self.dt)
        res = max(np.linalg.norm(t.compute_error(conf)[:3]) for t in self.tasks)
        return conf.q.copy(), float(res)


class NaiveExplicitPmp:
    """The PMP flow integrated the naive way: explicit Euler, 1 ms steps, isotropic stiffness, TBG gate.

    This is how the public DARWIN code relaxed the network (alpha slightly above 1, T = 1 s, about
    1000 iterations); it is the baseline the body schema's implicit relaxation improves on.
    """

    name = "naive PMP"

    def __init__(self, model: pin.Model, frames: Sequence[str], joints: np.ndarray, *, dt: float = 1e-3,
                 duration: float = 1.0, stiffness: float = 300.0, alpha: float = 1.01, tol: float = 1e-3) -> None:
        self.model, self.data = model, model.createData()
        self.fids = [model.getFrameId(f) for f in frames]
        self.joints, self.tol = joints, tol
        self.lo, self.hi = model.lowerPositionLimit[joints], model.upperPositionLimit[joints]
        t = np.arange(0.0, duration, dt)
        s = t / duration
        xi = s**3 * (10 - 15 * s + 6 * s**2)
        xi_dot = 30 * s**2 * (1 - s) ** 2 / duration
        self.gate = (dt * stiffness * xi_dot / (alpha - xi)).tolist()

    def solve(self, q0: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, float]:
        """Integrate q_dot = Gamma(t) J^T K (x_T - x) from q0; return (q, largest residual in m)."""
        q = q0.copy()
        target = targets.reshape(-1)
        for g in self.gate:
            pin.computeJointJacobians(self.model, self.data, q)
            x = np.concatenate([pin.updateFramePlacement(self.model, self.data, f).translation for f in self.fids])
            jac = np.vstack([pin.getFrameJacobian(self.model, self.data, f, LWA)[:3, self.joints] for f in self.fids])
            q[self.joints] = np.clip(q[self.joints] + g * (jac.T @ (target - x)), self.lo, self.hi)
        pin.framesForwardKinematics(self.model, self.data, q)
        res = max(np.linalg.norm(targets[i] - self.data.oMf[f].translation) for i, f in enumerate(self.fids))
        return q, float(res)
