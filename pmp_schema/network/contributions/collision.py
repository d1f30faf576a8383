"""Self-collision: an extrinsic field that keeps the body's links out of each other.

The body's volume is spheres carried by its joints (:class:`~pmp_schema.network.contributions.volume.Volume`);
two spheres on links that must not touch repel each other at their witness points, the points of
each sphere nearest the other, through those points' Jacobians: the elastic field of an obstacle,
with the other link as the obstacle. In the relaxation a step that would bring a pair closer than
``margin`` gets a hard row that stops it there, one row per pair of links (its nearest spheres).
Pairs already closer at the movement's start (the iCub's home has its forearms in its chest) are
repelled, and held no closer than they start: a row to the clearance would demand the whole way
out in one step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pmp_schema import checks
from pmp_schema.errors import InvalidParameterError
from pmp_schema.network.contributions.base import BoundContribution, Contribution, FieldContext
from pmp_schema.network.contributions.volume import (
    LEVER,
    Items,
    Volume,
    centres,
    deepest_rows,
    moved,
    point_rows,
    point_torque,
    ramp,
)


def needs_volume(ctx: FieldContext, what: str) -> Volume:
    """The context's volume, or a clear error for a body without collision geometry."""
    volume = getattr(ctx, "volume", None)
    if volume is None:
        raise InvalidParameterError(f"{what} needs the body's collision geometry, and this network has none "
                                    "(a body loaded from a URDF with collision elements has it)")
    return volume


@dataclass(frozen=True)
class SelfCollision(Contribution):
    """Keeps every link of the body at least ``margin`` from every link it could hit.

    Attributes:
        margin: clearance kept between the links (m): between their spheres, whose gap each pair's
            measured slack corrects (:attr:`~pmp_schema.network.contributions.volume.Volume.slack`).
            What the field aims at, not what a reach is judged on (no contact, exact): a reach
            that misses with it is tried at last with margin 0 (:mod:`pmp_schema.recalibration`).
        stiffness: repulsion at the clearance (N), falling linearly to 0 at ``influence``.
        influence: width of the repulsive zone outside the clearance (m).
        calibrated_at: configurations (each nq values, rad or m) at which each pair's slack is
            measured again (exact, :attr:`~pmp_schema.network.contributions.volume.Volume.slack_at`),
            the largest kept: where an earlier reach stopped against a pair that its spheres measure
            closer than its links are (the retry of :mod:`pmp_schema.recalibration`).

    """

    margin: float = 0.01
    stiffness: float = 2.0
    influence: float = 0.03
    calibrated_at: tuple[tuple[float, ...], ...] = ()

    def __post_init__(self) -> None:
        for name, unit in (("margin", "m"), ("stiffness", "N"), ("influence", "m")):
            checks.real(getattr(self, name), f"SelfCollision {name}", low=0.0, open_low=name == "influence", unit=unit)
        if not isinstance(self.calibrated_at, (tuple, list)):
            raise InvalidParameterError(f"SelfCollision calibrated_at must be a sequence of configurations, got "
                                        f"{type(self.calibrated_at).__name__}")
        postures = tuple(tuple(checks.finite_vector(q, None, f"SelfCollision calibrated_at[{k}]").tolist())
                         for k, q in enumerate(self.calibrated_at))
        object.__setattr__(self, "calibrated_at", postures)  # hashable: its plans are kept like any field's

    def bind(self, ctx: FieldContext) -> BoundContribution:
        """The repulsion of the pairs near each other and their hard rows, on the pairs the network moves."""
        volume = needs_volume(ctx, "SelfCollision")
        moving = np.zeros(ctx.model.nq, dtype=bool)
        moving[ctx.columns] = True
        free = moved(ctx.model, volume.joint, moving)
        watched = free[volume.pairs[:, 0]] | free[volume.pairs[:, 1]]
        pairs = volume.pairs[watched]
        slack = self.slack(volume, ctx.model.nq)[watched]
        used = np.unique(pairs)
        index = np.full(len(volume.radius), -1)
        index[used] = np.arange(len(used))
        local = index[pairs]
        link_pair = volume.link[pairs[:, 0]] * len(volume.links) + volume.link[pairs[:, 1]]
        geometry = _Pairs(volume, used, local, np.unique(link_pair, return_inverse=True)[1], self.margin - slack)
        pin.forwardKinematics(ctx.model, ctx.data, ctx.q)
        geometry.floor = np.minimum(geometry.at(ctx)[0], 0.0)  # closer at the start: held no closer

        def torque(c: FieldContext) -> np.ndarray:
            gap, n, pa, pb, ja, jb = geometry.at(c)
            near = gap < self.influence
            if not near.any():
                return np.zeros(c.model.nv)
            f = ramp(gap[near], self.stiffness, self.influence)[:, None] * n[near]
            points = np.vstack([pa[near], pb[near]])
            return point_torque(c.model, c.data, np.concatenate([ja[near], jb[near]]), points, np.vstack([f, -f]))

        def contacts(c: FieldContext, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
            return geometry.rows(c, dq)

        return BoundContribution(torque=torque if self.stiffness > 0 else None, contacts=contacts,
                                 volume=geometry.items(self))

    def slack(self, volume: Volume, nq: int) -> np.ndarray:
        """Per sphere pair of the volume: its slack (m), the largest of the table's and those at ``calibrated_at``.

        Args:
            volume: the body's volume (its pairs, their slack, and how to measure it at a posture).
            nq: the body's number of joint positions (each of ``calibrated_at`` has as many).
        """
        slack = np.zeros(len(volume.pairs)) if volume.slack is None else volume.slack
        if self.calibrated_at and volume.slack_at is None:
            raise InvalidParameterError("SelfCollision calibrated_at needs a body whose pairs' slack can be "
                                        "measured (its exact collision geometry)")
        for k, q in enumerate(self.calibrated_at):
            q = checks.finite_vector(q, nq, f"SelfCollision calibrated_at[{k}]")
            slack = np.maximum(slack, volume.slack_at(q))
        return slack


class _Pairs:
    """The sphere pairs a self-collision field watches, evaluated at the context's sample.

    ``margin`` (m) per pair: the field's, less the pair's measured slack (the spheres' gap plus the
    slack is what the pair's geometry measures at least).
    """

    def __init__(self, volume: Volume, used: np.ndarray, local: np.ndarray, link_pair: np.ndarray,
                 margin: np.ndarray) -> None:
        self.volume, self.used, self.local, self.link_pair = volume, used, local, link_pair
        self.ra, self.rb = volume.radius[used][local[:, 0]], volume.radius[used][local[:, 1]]
        self.ja, self.jb = volume.joint[used][local[:, 0]], volume.joint[used][local[:, 1]]
        self.margin = margin
        self.floor = np.zeros(len(local))

    def at(self, ctx: FieldContext) -> tuple[np.ndarray, ...]:
        """Per pair: the gap to the clearance (m), the normal from b to a, the witness points, their joints."""
        c = centres(self.volume, ctx.data, self.used)
        ca, cb = c[self.local[:, 0]], c[self.local[:, 1]]
        v = ca - cb
        dist = np.linalg.norm(v, axis=1)
        n = np.where(dist[:, None] > 1e-12, v / np.maximum(dist, 1e-12)[:, None], np.array([0.0, 0.0, 1.0]))
        gap = dist - self.ra - self.rb - self.margin
        return gap, n, ca - self.ra[:, None] * n, cb + self.rb[:, None] * n, self.ja, self.jb

    def items(self, field: SelfCollision) -> Items:
        """The pairs as the compiled loop reads them (a pair's two spheres may both move: the lever is doubled)."""
        k = len(self.local)
        items = np.stack([self.local[:, 0], self.local[:, 1], np.full(k, -1), self.link_pair], axis=1)
        params = np.stack([self.margin, np.full(k, field.stiffness), np.full(k, field.influence),
                           self.floor, np.full(k, 2.0 * LEVER)], axis=1)
        v = self.volume
        return Items(v.joint[self.used], v.centre[self.used], v.radius[self.used], items, params, np.zeros((0, 8)))

    def rows(self, ctx: FieldContext, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Rows n^T (J_a - J_b) of the link pairs that the step dq would bring inside the clearance."""
        gap, n, pa, pb, ja, jb = self.at(ctx)
        gap = gap - self.floor
        near = np.flatnonzero(gap < 2.0 * LEVER * float(np.abs(dq).sum()) + 1e-9)
        if not len(near):
            return None
        rows = (point_rows(ctx.model, ctx.data, ja[near], pa[near], n[near])
                - point_rows(ctx.model, ctx.data, jb[near], pb[near], n[near]))
        return deepest_rows(rows, gap[near], gap[near] + rows @ dq, self.link_pair[near])
