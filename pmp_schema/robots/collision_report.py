"""What ``pmp-schema check`` says of a body's collision geometry.

The geometry (objects, the links that carry them, the spheres fitted to them), the pairs of links
left out of self-collision checks by reason, and the home posture's contacts. A contact at home is
named with two depths: the shortest translation that separates the two meshes
(:mod:`~pmp_schema.robots.penetration`) and coal's contact depth (that of one pair of triangles),
and with how often the pair touches over seeded samples: a checked pair is one that neither always
nor never touches, so its contact at home is a true contact of the meshes, not a pair that the
sampling should have left out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pmp_schema.errors import PmpError
from pmp_schema.robots import collision_pairs, penetration
from pmp_schema.robots.collisions import Collider

#: Samples over which the rate of contact of a pair in collision at home is counted.
RATE_SAMPLES = 200


@dataclass(frozen=True)
class HomeContact:
    """A pair of links in collision at the home posture.

    Attributes:
        links: the two links.
        separation: the shortest translation (m) that separates their meshes (the penetration depth).
        coal_depth: coal's contact depth (m): one pair of triangles' overlap, for meshes.
        rate: fraction of :data:`RATE_SAMPLES` seeded configurations in which the pair touches.

    """

    links: tuple[str, str]
    separation: float
    coal_depth: float
    rate: float

    def line(self) -> str:
        """The contact as the report prints it."""
        return (f"{self.links[0]}-{self.links[1]} {1e3 * self.separation:.1f} mm deep (shortest shift that "
                f"separates the meshes; coal's contact depth {1e3 * self.coal_depth:.1f} mm), touching in "
                f"{100 * self.rate:.0f} % of {RATE_SAMPLES} samples")


def home_contacts(body: object, *, seed: int = 0) -> list[HomeContact]:
    """The checked pairs in collision at the body's home posture, deepest first."""
    collider = body.collider
    if collider is None:
        return []
    home = body.neutral()
    hits = collider.colliding(home).tolist()
    if not hits:
        return []
    coal_depth = {c.links: c.depth for c in collider.contacts(home)}
    collider.place(home)
    placed, objects = collider.gdata.oMg, collider.geom.geometryObjects
    rates = collision_pairs.contact_counts(body, collider.geom, collider.pairs[hits], RATE_SAMPLES, seed)
    out = []
    for k, n in zip(hits, rates.tolist(), strict=True):
        i, j = collider.pairs[k].tolist()
        shift = penetration.separation(objects[i].geometry, placed[i], objects[j].geometry, placed[j])
        out.append(HomeContact(collider.links(k), shift, coal_depth.get(collider.links(k), 0.0), n / RATE_SAMPLES))
    return sorted(out, key=lambda c: -c.separation)


def lines(body: object, *, most: int = 8) -> list[str]:
    """The collision geometry's lines: objects, links and spheres, disabled pairs by reason, the home's contacts."""
    try:
        geom = body.collision_model
    except PmpError as exc:
        return [f"collision geometry: cannot load ({exc})"]
    if geom is None or geom.ngeoms == 0:
        return ["collision geometry: none (no field can keep this body out of itself)"]
    kinds: dict[str, int] = {}
    for o in geom.geometryObjects:
        kinds[type(o.geometry).__name__] = kinds.get(type(o.geometry).__name__, 0) + 1
    pairs = body.collision_pairs
    volume = body.volume
    carried = len(volume.links) if volume is not None else 0
    per_link = np.bincount(volume.link, minlength=carried) if volume is not None else np.zeros(1, int)
    out = [f"collision geometry: {geom.ngeoms} objects ({', '.join(f'{n} {k}' for k, n in kinds.items())}) "
           f"on {carried} of {sum(f.type == pin.FrameType.BODY for f in body.model.frames)} links",
           f"  fitted spheres: {len(volume.radius) if volume is not None else 0} "
           f"({per_link.min()}-{per_link.max()} per link)",
           f"  {pairs.summary()}"]
    for reason in ("adjacent", "srdf", "always", "never"):
        named = [f"{a}-{b}" for (a, b), why in pairs.disabled.items() if why == reason]
        if named:
            more = f", ... ({len(named)} pairs)" if len(named) > most else ""
            out.append(f"  disabled ({reason}, {len(named)}): {', '.join(named[:most])}{more}")
    out += _left_out_at_home(body, geom, pairs.disabled)
    home = home_contacts(body)
    if not home:
        return [*out, "  home posture: collision free (checked pairs)"]
    out.append(f"  home posture in collision ({len(home)} checked pairs: true contacts of the meshes):")
    return out + [f"    {c.line()}" for c in home]


def _left_out_at_home(body: object, geom: object, disabled: dict[tuple[str, str], str]) -> list[str]:
    """The disabled pairs (other than adjacent ones) in contact at home: what the left-out pairs hide there."""
    collider = Collider(body.model, geom, collision_pairs.candidate_pairs(geom))
    hidden = [(collider.links(k), disabled[collider.links(k)]) for k in collider.colliding(body.neutral()).tolist()
              if disabled.get(collider.links(k), "adjacent") != "adjacent"]
    if not hidden:
        return []
    named = ", ".join(f"{a}-{b} ({why})" for (a, b), why in hidden)
    return [f"  home contacts of pairs left out (not checked): {named}"]
