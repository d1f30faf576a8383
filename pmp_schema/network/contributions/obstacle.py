"""Obstacles: extrinsic fields that repel effectors and links, and keep them out of a shape."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from pmp_schema.errors import InvalidParameterError
from pmp_schema.network.contributions.base import FieldContext, Supply, TorqueField
from pmp_schema.network.contributions.goals import as_point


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
        links: further frames it repels (their origins), so that the body bends round it.
        stiffness: repulsion at the clearance surface (N), falling linearly to 0 at ``influence``.
        influence: width of the repulsive zone outside the clearance surface (m).

    """

    centre: np.ndarray = field(default_factory=lambda: np.zeros(3))
    radius: float = 0.05
    margin: float = 0.01
    end: np.ndarray | None = None
    half_extents: np.ndarray | None = None
    effectors: tuple[str, ...] | None = None
    links: tuple[str, ...] = ()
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
        p = np.asarray(point, dtype=float)
        if self.half_extents is not None:
            d = p - self.centre
            outside = np.abs(d) - self.half_extents
            if np.all(outside <= 0):  # inside: push out through the nearest face
                i = int(np.argmax(outside))
                n = np.zeros(3)
                n[i] = np.sign(d[i]) or 1.0
                return float(outside[i]) - self.margin, n
            nearest = self.centre + np.clip(d, -self.half_extents, self.half_extents)
            v = p - nearest
            dist = float(np.linalg.norm(v))
            return dist - self.margin, v / dist
        if self.end is not None:
            ab = self.end - self.centre
            s = float(np.clip((p - self.centre) @ ab / (ab @ ab), 0.0, 1.0))
            v = p - (self.centre + s * ab)
        else:
            v = p - self.centre
        dist = float(np.linalg.norm(v))
        n = v / dist if dist > 1e-12 else np.array([0.0, 0.0, 1.0])
        return dist - self.radius - self.margin, n

    def guarded(self, effectors: Sequence[str]) -> tuple[str, ...]:
        """The frames this obstacle keeps out, given the network's effectors."""
        return (*(effectors if self.effectors is None else self.effectors), *self.links)

    def bind(self, ctx: FieldContext) -> Supply:
        """The repulsion (a torque at every sample) and the hard contacts of the guarded frames."""
        frames = tuple(ctx.frame_id(f) for f in self.guarded(ctx.effectors))

        def torque(c: FieldContext) -> np.ndarray:
            return self._repulsion(c, frames)

        def contacts(c: FieldContext, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
            return self._contacts(c, frames, dq)

        return Supply(torque=torque if self.stiffness > 0 else None, contacts=contacts, frames=frames)

    def _repulsion(self, ctx: FieldContext, frames: tuple[int, ...]) -> np.ndarray:
        """Repulsive torque J_p^T F_rep (N m) summed over the guarded points within the influence zone."""
        tau = np.zeros_like(ctx.q)
        for fid in frames:
            d, n = self.clearance(ctx.position(fid))
            if d < self.influence:
                force = self.stiffness * min(1.0, (self.influence - d) / self.influence) * n
                tau += ctx.jacobian(fid)[:3].T @ force
        return tau

    def _contacts(self, ctx: FieldContext, frames: tuple[int, ...], dq: np.ndarray) -> tuple | None:
        """Rows n^T J_p for the guarded points that the step dq would bring inside the clearance surface."""
        rows, rhs = [], []
        for fid in frames:
            jp = ctx.jacobian(fid)[:3]
            p = ctx.position(fid)
            if self.clearance(p + jp @ dq)[0] < 0:
                d0, n0 = self.clearance(p)
                rows.append(n0 @ jp)
                rhs.append(max(-d0, 0.0))  # stop on the clearance surface (or push back onto it)
        return (np.array(rows), np.array(rhs)) if rows else None
