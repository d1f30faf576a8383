"""An independent check of what the body can do near an obstacle: the largest clearance with a frame on a point.

Not the body schema: a nonlinear program (SLSQP, scipy) over the chosen joints that puts the frame
on the point (equality) and maximises the smallest clearance of every moving link's convex-hull
vertices from the obstacle's shape (exact for a link over a box's face, a bound elsewhere), from
the given starts and then random ones inside the limits. Each solution is checked exactly (coal,
``body.volume.check``), so a clearance >= 0 is a proof that the point can be reached clear of the
obstacle; no solution >= 0 after every start says that none was found (a local search, not a proof).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from scipy.optimize import minimize
from scipy.spatial import ConvexHull

import pmp_schema as pmp
from pmp_schema.network.contributions.volume import moved, place_points, point_rows

LWA = pin.LOCAL_WORLD_ALIGNED


class Clearance(NamedTuple):
    """The best posture found: its exact clearance from the obstacle (m; -inf: the frame never got on the point)."""

    clearance: float
    q: np.ndarray | None


class ClearanceSearch:
    """The largest clearance of the body from an obstacle with one frame held on a point, over some joints.

    Args:
        body: a body with collision geometry.
        obstacle: the obstacle (its shape; its margin is not asked for).
        joints: the joints the search moves (the others stay at the start's values).
        starts: tried first (the first also holds the other joints), then ``restarts`` random ones.

    """

    def __init__(self, body: pmp.robots.Body, obstacle: pmp.fields.Obstacle, joints: Sequence[str], *,
                 restarts: int = 8, max_iter: int = 200) -> None:
        self.body, self.obstacle, self.restarts, self.max_iter = body, obstacle, restarts, max_iter
        self.model, self.data = body.model, body.model.createData()
        self.idx = np.array([body.joint_names.index(j) for j in joints])
        self.lo, self.hi = self.model.lowerPositionLimit[self.idx], self.model.upperPositionLimit[self.idx]
        moving = np.zeros(self.model.nq, dtype=bool)
        moving[self.idx] = True
        joint, local = [], []
        for o in body.collision_model.geometryObjects:
            if not moved(self.model, np.array([o.parentJoint]), moving)[0]:
                continue
            v = np.asarray(o.geometry.vertices(), dtype=float)
            hull = v[ConvexHull(v).vertices]
            joint += [o.parentJoint] * len(hull)
            local.append(hull @ o.placement.rotation.T + o.placement.translation)
        self.joint, self.local = np.array(joint, dtype=int), np.vstack(local)

    def _gaps(self, q: np.ndarray, *, rows: bool) -> tuple[np.ndarray, np.ndarray | None]:
        pin.computeJointJacobians(self.model, self.data, q)
        p = place_points(self.data, self.joint, self.local)
        d, n = self.obstacle.clearances(p)
        d = d + self.obstacle.margin
        return d, (point_rows(self.model, self.data, self.joint, p, n)[:, self.idx] if rows else None)

    def best(self, frame: str, point: np.ndarray, starts: Sequence[np.ndarray], rng: np.random.Generator,
             *, enough: float = 0.0) -> Clearance:
        """The best posture over the starts (ending early at one with an exact clearance >= ``enough``, m)."""
        fid, base = self.body.frame_id(frame), np.asarray(starts[0], dtype=float)
        point = np.asarray(point, dtype=float)

        def full(y: np.ndarray) -> np.ndarray:
            q = base.copy()
            q[self.idx] = np.clip(y[:-1], self.lo, self.hi)
            return q

        def on_point(y: np.ndarray) -> np.ndarray:
            pin.framesForwardKinematics(self.model, self.data, full(y))
            return self.data.oMf[fid].translation - point

        def on_point_jac(y: np.ndarray) -> np.ndarray:
            q = full(y)
            pin.computeJointJacobians(self.model, self.data, q)
            pin.updateFramePlacements(self.model, self.data)
            jac = pin.getFrameJacobian(self.model, self.data, fid, LWA)[:3, self.idx]
            return np.hstack([jac, np.zeros((3, 1))])

        def clear(y: np.ndarray) -> np.ndarray:
            return self._gaps(full(y), rows=False)[0] - y[-1]

        def clear_jac(y: np.ndarray) -> np.ndarray:
            rows = self._gaps(full(y), rows=True)[1]
            return np.hstack([rows, -np.ones((len(rows), 1))])

        found = Clearance(-np.inf, None)
        tries = [np.asarray(s, dtype=float)[self.idx] for s in starts]
        tries += [rng.uniform(self.lo, self.hi) for _ in range(self.restarts)]
        for x0 in tries:
            y0 = np.r_[x0, float(np.min(self._gaps(full(np.r_[x0, 0.0]), rows=False)[0]))]
            r = minimize(lambda y: -y[-1], y0, jac=lambda y: np.r_[np.zeros(len(self.idx)), -1.0], method="SLSQP",
                         bounds=[*zip(self.lo, self.hi, strict=True), (-1.0, 1.0)],
                         constraints=[{"type": "eq", "fun": on_point, "jac": on_point_jac},
                                      {"type": "ineq", "fun": clear, "jac": clear_jac}],
                         options={"maxiter": self.max_iter})
            q = full(r.x)
            if np.linalg.norm(on_point(r.x)) > 1e-4:
                continue
            # the movement from the start: the check leaves out what touches at its first sample
            exact = float(self.body.volume.check(np.stack([base, q]), (self.obstacle,), False, 1.0))
            if exact > found.clearance:
                found = Clearance(exact, q)
            if exact >= enough:
                break
        return found
