"""Obstacles: extrinsic fields that repel effectors and links, and keep them out of a shape."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from pmp_schema.errors import InvalidParameterError
from pmp_schema.network.fields import FieldContext, TorqueField, as_point

_LWA = pin.LOCAL_WORLD_ALIGNED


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

    def torque(self, ctx: FieldContext) -> np.ndarray:
        """Repulsive torque J_p^T F_rep (N m) summed over the guarded points within the influence zone."""
        model, data = ctx.model, ctx.data
        tau = np.zeros_like(ctx.q)
        for frame in self.guarded(ctx.effectors):
            fid = model.getFrameId(frame)
            p = data.oMf[fid].translation
            d, n = self.clearance(p)
            if d < self.influence:
                force = self.stiffness * min(1.0, (self.influence - d) / self.influence) * n
                tau += pin.getFrameJacobian(model, data, fid, _LWA)[:3].T @ force
        return tau
