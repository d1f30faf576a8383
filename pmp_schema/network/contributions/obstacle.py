"""Obstacles: extrinsic fields that repel effectors and links, and keep them out of a shape."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from pmp_schema.errors import InvalidParameterError
from pmp_schema.network.contributions.base import BoundContribution, FieldContext, TorqueField
from pmp_schema.network.contributions.goals import as_point
from pmp_schema.network.contributions.volume import (
    BOX,
    CAPSULE,
    LEVER,
    SPHERE,
    Items,
    deepest_rows,
    frame_spheres,
    moved,
    place_points,
    point_rows,
    point_torque,
    ramp,
)


def _positive(value: float, what: str, *, zero_ok: bool = False) -> float:
    if not np.isfinite(value) or value < 0 or (value == 0 and not zero_ok):
        raise InvalidParameterError(f"{what} must be {'>=' if zero_ok else '>'} 0, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Obstacle(TorqueField):
    """A sphere, capsule or box that effectors (and optionally named links) keep out of.

    Two parts, both superposed on the goals: a repulsive force on every guarded point within
    ``influence`` of the clearance surface (so that the path bends early), and, in the relaxation,
    a hard contact: a step that would bring a guarded point closer than ``radius + margin`` (or the
    box plus margin) gets a constraint row that stops it on the clearance surface, where it slides.

    Construct with :meth:`sphere`, :meth:`capsule` or :meth:`box`, or directly as a sphere.

    Attributes:
        centre: sphere or box centre (m), root frame.
        radius: sphere or capsule radius (m); 0 for a box.
        margin: extra clearance (m).
        end: the capsule's second end point (m), or None.
        half_extents: the box's half sizes (m), or None.
        effectors: the effector frames it repels; None means every effector of the network.
        links: links whose geometry it keeps out, "all" for the whole body: their spheres (the body's
            :class:`~pmp_schema.network.contributions.volume.Volume`) when the network has them; a
            name without spheres is a frame whose origin it keeps out.
        stiffness: repulsion at the clearance surface (N), falling linearly to 0 at ``influence``.
        influence: width of the repulsive zone outside the clearance surface (m).

    """

    centre: np.ndarray = field(default_factory=lambda: np.zeros(3))
    radius: float = 0.05
    margin: float = 0.01
    end: np.ndarray | None = None
    half_extents: np.ndarray | None = None
    effectors: tuple[str, ...] | None = None
    links: tuple[str, ...] | str = ()
    stiffness: float = 2.0
    influence: float = 0.05

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", as_point(self.centre, what="obstacle centre"))
        if self.end is not None:
            object.__setattr__(self, "end", as_point(self.end, what="capsule end"))
        if self.half_extents is not None:
            h = as_point(self.half_extents, what="box half extents")
            if np.any(h <= 0):
                raise InvalidParameterError(f"box half extents must be > 0 m, got {h.tolist()}")
            object.__setattr__(self, "half_extents", h)
        _positive(self.radius, "obstacle radius", zero_ok=self.half_extents is not None)
        _positive(self.margin, "obstacle margin", zero_ok=True)
        _positive(self.stiffness, "obstacle stiffness", zero_ok=True)
        _positive(self.influence, "obstacle influence")
        if self.effectors is not None:
            object.__setattr__(self, "effectors", tuple(self.effectors))
        if self.links != "all":
            if isinstance(self.links, str):
                raise InvalidParameterError(f"obstacle links must be 'all' or a tuple of names, got {self.links!r}")
            object.__setattr__(self, "links", tuple(self.links))

    @classmethod
    def sphere(cls, centre: Sequence[float], radius: float, **kwargs: object) -> Obstacle:
        """A sphere of ``radius`` (m) at ``centre`` (m)."""
        return cls(centre=np.asarray(centre, dtype=float), radius=radius, **kwargs)

    @classmethod
    def capsule(cls, a: Sequence[float], b: Sequence[float], radius: float, **kwargs: object) -> Obstacle:
        """A capsule: the segment a-b (m) swept by a sphere of ``radius`` (m)."""
        return cls(centre=np.asarray(a, dtype=float), end=np.asarray(b, dtype=float), radius=radius, **kwargs)

    @classmethod
    def box(cls, centre: Sequence[float], half_extents: Sequence[float], **kwargs: object) -> Obstacle:
        """An axis-aligned box of ``half_extents`` (m) about ``centre`` (m)."""
        return cls(centre=np.asarray(centre, dtype=float), radius=0.0,
                   half_extents=np.asarray(half_extents, dtype=float), **kwargs)

    @property
    def kind(self) -> str:
        """"sphere", "capsule" or "box"."""
        return "box" if self.half_extents is not None else "capsule" if self.end is not None else "sphere"

    def clearance(self, point: np.ndarray) -> tuple[float, np.ndarray]:
        """Signed distance (m) from the clearance surface (shape + margin) and the outward normal."""
        d, n = self.clearances(np.asarray(point, dtype=float)[None])
        return float(d[0]), n[0]

    def clearances(self, points: np.ndarray, radii: np.ndarray | float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Signed distances (m) of points, or of spheres of ``radii`` (m), from the clearance surface; the normals."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        if self.half_extents is not None:
            d = p - self.centre
            outside = np.abs(d) - self.half_extents
            nearest = self.centre + np.clip(d, -self.half_extents, self.half_extents)
            v = p - nearest
            dist = np.linalg.norm(v, axis=1)
            n = v / np.maximum(dist, 1e-300)[:, None]
            inside = np.all(outside <= 0, axis=1)
            if inside.any():  # inside: pushed out through the nearest face
                face = np.argmax(outside[inside], axis=1)
                n_in = np.zeros((int(inside.sum()), 3))
                sign = np.sign(d[inside, face])
                n_in[np.arange(len(face)), face] = np.where(sign == 0, 1.0, sign)
                n[inside] = n_in
                dist[inside] = outside[inside, face]
            return dist - self.margin - radii, n
        if self.end is not None:
            ab = self.end - self.centre
            s = np.clip((p - self.centre) @ ab / (ab @ ab), 0.0, 1.0)
            v = p - (self.centre + s[:, None] * ab)
        else:
            v = p - self.centre
        dist = np.linalg.norm(v, axis=1)
        n = np.where(dist[:, None] > 1e-12, v / np.maximum(dist, 1e-12)[:, None], np.array([0.0, 0.0, 1.0]))
        return dist - self.radius - self.margin - radii, n

    def guarded(self, effectors: Sequence[str]) -> tuple[str, ...]:
        """The frames whose origins this obstacle keeps out, given the network's effectors (links without spheres)."""
        return (*(effectors if self.effectors is None else self.effectors),
                *(() if self.links == "all" else self.links))

    def bind(self, ctx: FieldContext) -> BoundContribution:
        """The repulsion (a torque at every sample) and the hard contacts of the guarded points and spheres.

        A guarded frame is a sphere of radius 0 at its origin; each frame, and each link's spheres,
        is one group: the step gets at most one row per group, its deepest predicted sphere.
        """
        volume = getattr(ctx, "volume", None)
        if self.links == "all" and volume is None:
            raise InvalidParameterError("Obstacle links='all' needs the body's collision geometry, and this "
                                        "network has none")
        volume = None if volume is None else volume.shapes
        spheres = np.zeros(0, dtype=int) if volume is None or not self.links else volume.spheres_of(self.links)
        covered = set() if volume is None or self.links == "all" else {
            volume.links[i] for i in np.unique(volume.link[volume.spheres_of(self.links)])}
        names = [f for f in self.guarded(ctx.effectors) if f not in covered or f in ctx.effectors]
        joint, centre, radius = frame_spheres(ctx.model, tuple(ctx.frame_id(f) for f in names))
        first = 0 if volume is None else len(volume.links)
        group = np.arange(first, first + len(names))
        if len(spheres):
            joint, centre = np.concatenate([joint, volume.joint[spheres]]), np.vstack([centre, volume.centre[spheres]])
            radius, group = np.concatenate([radius, volume.radius[spheres]]), np.concatenate([group,
                                                                                             volume.link[spheres]])
        moving = np.zeros(ctx.model.nq, dtype=bool)
        moving[ctx.columns] = True
        free = moved(ctx.model, joint, moving)  # what no joint of the network moves, it cannot keep out
        points = _Spheres(joint[free], centre[free], radius[free], np.unique(group[free], return_inverse=True)[1])
        if not len(points.joints):
            return BoundContribution()
        pin.forwardKinematics(ctx.model, ctx.data, ctx.q)
        points.floor = np.minimum(points.gaps(self, ctx)[0], 0.0)  # inside at the start: held no deeper

        def torque(c: FieldContext) -> np.ndarray:
            return self._repulsion(c, points)

        def contacts(c: FieldContext, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
            return points.rows(self, c, dq)

        return BoundContribution(torque=torque if self.stiffness > 0 else None, contacts=contacts,
                                 volume=points.items(self))

    def shape_row(self) -> np.ndarray:
        """The shape as the compiled loop reads it: kind, centre, end or half extents, radius (m)."""
        kind = {"sphere": SPHERE, "capsule": CAPSULE, "box": BOX}[self.kind]
        other = self.half_extents if self.half_extents is not None else self.centre if self.end is None else self.end
        return np.array([kind, *self.centre, *other, self.radius], dtype=float)

    def _repulsion(self, ctx: FieldContext, spheres: _Spheres) -> np.ndarray:
        """Repulsive torque J_p^T F_rep (N m) summed over the guarded points within the influence zone."""
        d, n, p = spheres.gaps(self, ctx)
        near = d < self.influence
        if not near.any():
            return np.zeros_like(ctx.q)
        f = ramp(d[near], self.stiffness, self.influence)[:, None] * n[near]
        return point_torque(ctx.model, ctx.data, spheres.joints[near], p[near], f)


class _Spheres:
    """The guarded spheres (frames: radius 0) of an obstacle, each in a group, evaluated at the context's sample."""

    def __init__(self, joints: np.ndarray, centre: np.ndarray, radii: np.ndarray, group: np.ndarray) -> None:
        self.joints, self.centre, self.radii, self.group = joints, centre, radii, group
        self.floor = np.zeros(len(joints))

    def items(self, obstacle: Obstacle) -> Items:
        """These spheres against the obstacle's shape, for the compiled loop."""
        s = len(self.joints)
        items = np.stack([np.arange(s), np.full(s, -1), np.zeros(s, dtype=int), self.group], axis=1)
        params = np.stack([np.full(s, obstacle.margin), np.full(s, obstacle.stiffness), np.full(s, obstacle.influence),
                           self.floor, np.full(s, LEVER)], axis=1)
        return Items(self.joints, self.centre, self.radii, items, params, obstacle.shape_row()[None])

    def gaps(self, obstacle: Obstacle, ctx: FieldContext) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per sphere: its gap to the clearance surface (m), the outward normal, its witness point (m)."""
        c = place_points(ctx.data, self.joints, self.centre)
        d, n = obstacle.clearances(c, self.radii)
        return d, n, c - self.radii[:, None] * n

    def rows(self, obstacle: Obstacle, ctx: FieldContext, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """One row per group: its sphere that the step dq would bring deepest inside the clearance surface."""
        d, n, p = self.gaps(obstacle, ctx)
        d = d - self.floor
        near = np.flatnonzero(d < LEVER * float(np.abs(dq).sum()) + 1e-9)
        if not len(near):
            return None
        rows = point_rows(ctx.model, ctx.data, self.joints[near], p[near], n[near])
        return deepest_rows(rows, d[near], rows @ dq + d[near], self.group[near])
