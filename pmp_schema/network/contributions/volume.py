"""The body's volume as the network sees it: spheres carried by joints, and the forces and rows at their points.

The network knows nothing of meshes or URDFs: whoever assembles it (the body schema) hands it a
:class:`Volume`, arrays of spheres in their joints' frames that cover the body's collision geometry,
the sphere pairs that must not touch, and a callable that checks a movement exactly. The fields that
keep the body's volume out of itself or out of a shape (:class:`~pmp_schema.fields.SelfCollision`,
:class:`~pmp_schema.fields.Obstacle` with ``links``) read it from their context at bind.

A point p carried by joint j moves with v = v_j + w_j x (p - o_j), so a force F at p is the joint
torque J_v^T F + J_w^T ((p - o_j) x F) and a row n^T v is n^T J_v + ((p - o_j) x n)^T J_w, with J
the joint's LOCAL_WORLD_ALIGNED Jacobian (linear rows, then angular).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

_LWA = pin.LOCAL_WORLD_ALIGNED
#: Shape kinds of an :class:`Items`' ``shapes[:, 0]``.
SPHERE, CAPSULE, BOX = 0, 1, 2


@dataclass(frozen=True)
class Volume:
    """Spheres that cover a body's collision geometry, carried by its joints.

    Attributes:
        joint: (S,) the Pinocchio joint that carries each sphere (0: the fixed root).
        centre: (S, 3) each sphere's centre in its joint's frame (m).
        radius: (S,) radii (m).
        link: (S,) index in ``links`` of the link each sphere covers.
        links: link names.
        pairs: (K, 2) sphere pairs that must not touch (on link pairs checked for self-collision).
        check: ``check(qs, obstacles, self_collision, within)`` -> the smallest signed distance (m) of
            the exact geometry over the configurations, to itself (if asked) and to the obstacles'
            shapes, exact below ``within`` (m), else a lower bound of it (>= ``within``); None: not checked.
        owner: (S,) the geometry object each sphere covers (its index in the collision model).
        pad: per geometry object, how far (m) its surface may reach out of its spheres (measured).
        fine: the same geometry with a plate's spheres no wider than its thickness (no pairs, no
            check): what the obstacles' fields keep out of their shapes; None: these spheres.
        slack: (K,) per pair, how much less than the geometry's its spheres' gap is at least (m,
            measured where the links come close; :mod:`pmp_schema.robots.sphere_slack`): the
            self-collision field adds it to the pair's gap. None: 0.
        slack_at: ``slack_at(q)`` -> (K,) each pair's slack measured at the one configuration q (m;
            0 where the pair's links are not near): what a reach that stopped at q recalibrates
            its field with. None: not measurable.

    """

    joint: np.ndarray
    centre: np.ndarray
    radius: np.ndarray
    link: np.ndarray
    links: tuple[str, ...]
    pairs: np.ndarray
    check: Callable[..., float] | None = None
    owner: np.ndarray | None = None
    pad: np.ndarray | None = None
    fine: Volume | None = None
    slack: np.ndarray | None = None
    slack_at: Callable[[np.ndarray], np.ndarray] | None = None

    @property
    def shapes(self) -> Volume:
        """The spheres kept out of obstacles' shapes: the finer set where there is one."""
        return self if self.fine is None else self.fine

    def spheres_of(self, names: tuple[str, ...] | str) -> np.ndarray:
        """Indices of the spheres on the named links ("all": every sphere)."""
        if names == "all":
            return np.arange(len(self.radius))
        wanted = [i for i, n in enumerate(self.links) if n in names]
        return np.flatnonzero(np.isin(self.link, wanted))


def moved(model: pin.Model, joints: np.ndarray, moving: np.ndarray) -> np.ndarray:
    """Per joint index in ``joints``: whether a joint with ``moving`` set (by q index) carries it."""
    out = np.zeros(len(joints), dtype=bool)
    for n, j in enumerate(joints.tolist()):
        while j > 0:
            if moving[model.joints[j].idx_q]:
                out[n] = True
                break
            j = model.parents[j]
    return out


@dataclass(frozen=True)
class Items:
    """A volume field's part of the relaxation as arrays: its spheres and its items, for the compiled loop.

    The layout of :mod:`pmp_schema.network.engine.volume_kernels` for one field: its spheres (local
    indices), its items (a, b or -1, shape or -1, group), their parameters (margin m, stiffness N,
    influence m, floor m, lever m/rad) and its shapes; the Python loop evaluates the same items
    with Pinocchio (the field's own ``torque`` and ``contacts``), the tests compare the two.
    """

    joint: np.ndarray
    centre: np.ndarray
    radius: np.ndarray
    items: np.ndarray
    params: np.ndarray
    shapes: np.ndarray


def frame_spheres(model: pin.Model, frames: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frames' origins as spheres of radius 0: the joint carrying each, its place in the joint's frame (m), radii."""
    joint = np.array([model.frames[f].parentJoint for f in frames], dtype=int)
    centre = np.array([model.frames[f].placement.translation for f in frames]).reshape(-1, 3)
    return joint, centre, np.zeros(len(frames))


def place_points(data: pin.Data, joints: np.ndarray, local: np.ndarray) -> np.ndarray:
    """World positions (m) of points fixed in their joints' frames (``local``, m); ``data`` holds the placements."""
    if not len(joints):
        return np.zeros((0, 3))
    top = int(joints.max()) + 1
    rot = np.array([data.oMi[j].rotation for j in range(top)])
    pos = np.array([data.oMi[j].translation for j in range(top)])
    return np.einsum("sij,sj->si", rot[joints], local) + pos[joints]


def centres(volume: Volume, data: pin.Data, spheres: np.ndarray) -> np.ndarray:
    """World positions of the chosen spheres' centres (m); ``data`` holds the joint placements."""
    return place_points(data, volume.joint[spheres], volume.centre[spheres])


def point_torque(model: pin.Model, data: pin.Data, joints: np.ndarray, points: np.ndarray,
                 forces: np.ndarray) -> np.ndarray:
    """Joint torque (N m) of forces (N) at points (m) carried by joints; ``data`` holds the joint Jacobians."""
    tau = np.zeros(model.nv)
    for j in np.unique(joints).tolist():
        if j == 0:
            continue
        at = joints == j
        arm = points[at] - data.oMi[j].translation
        jac = pin.getJointJacobian(model, data, j, _LWA).reshape(6, model.nv)
        tau += jac[:3].T @ forces[at].sum(axis=0) + jac[3:].T @ np.cross(arm, forces[at]).sum(axis=0)
    return tau


def point_rows(model: pin.Model, data: pin.Data, joints: np.ndarray, points: np.ndarray,
               normals: np.ndarray) -> np.ndarray:
    """Rows n^T J_p (one per point, nv columns): a point's speed along its normal per joint speed."""
    rows = np.zeros((len(points), model.nv))
    for j in np.unique(joints).tolist():
        if j == 0:
            continue
        at = joints == j
        jac = pin.getJointJacobian(model, data, j, _LWA).reshape(6, model.nv)
        arm = points[at] - data.oMi[j].translation
        rows[at] = normals[at] @ jac[:3] + np.cross(arm, normals[at]) @ jac[3:]
    return rows


#: Largest lever (m) of a joint's motion at a point of the body: a step dq moves a point at most this
#: times |dq|_1, so only the pairs that close enough are predicted (the step's end is checked anyway).
LEVER = 1.0


def ramp(gap: np.ndarray, stiffness: float, influence: float) -> np.ndarray:
    """Repulsion (N) at a gap (m) from the clearance surface: ``stiffness`` on it and inside, 0 at ``influence``."""
    return stiffness * np.clip((influence - gap) / influence, 0.0, 1.0)


def deepest_rows(rows: np.ndarray, gap: np.ndarray, predicted: np.ndarray,
                 group: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The hard rows of the items predicted inside their clearance: per group its deepest, in the items' order.

    Args:
        rows: (K, nv) each item's row n^T (J_a - J_b).
        gap: (K,) each item's gap to its floor (m).
        predicted: (K,) that gap after the step, to first order (m).
        group: (K,) each item's group (a link pair, a link, a frame).

    Returns:
        The rows and their right-hand sides, the gaps to the floor (m): the step ends on it. None
        when no item is predicted inside.
    """
    keep: dict[int, int] = {}
    for k in np.flatnonzero(predicted < 0).tolist():
        g = int(group[k])
        if g not in keep or predicted[k] < predicted[keep[g]]:
            keep[g] = k
    if not keep:
        return None
    at = np.array(sorted(keep.values()))
    return rows[at], -gap[at]
