"""Links in collision drawn red at the samples where they collide.

A movement that a collision verdict judged (``Rollout.collision_free`` set) gets red copies of its
colliding links' meshes, posed with the body and shown only at the keyframes where those links are
in collision with another link or inside an obstacle that the page draws and that guards links
(coal, exact on the collision geometry). As in the verdict, the contacts of a movement's start
posture (the iCub's forearms on its chest at home) are left out: no movement undoes them at its
first sample, and ``pmp-schema check`` reports them.
"""

from __future__ import annotations

from collections.abc import Sequence

import meshcat
import meshcat.animation as ma
import numpy as np

from pmp_schema.network.contributions.obstacle import Obstacle
from pmp_schema.network.rollout import Rollout
from pmp_schema.robots.body import Body
from pmp_schema.robots.collision_check import obstacle_shape
from pmp_schema.viz import page_scene as ps
from pmp_schema.viz.body_meshes import PartPoser, Piece, VisualPart

RED = (0.9, 0.1, 0.1)
LABEL = "links in collision with the body or an obstacle shown (red)"


def colliding_links(body: Body, keys: Sequence[tuple[float, np.ndarray]], *,
                    starts: Sequence[tuple[float, np.ndarray]] = (),
                    obstacles: Sequence[Obstacle] = ()) -> list[set[str]]:
    """Per keyframe (page time (s), q), the links in collision: with another link, or inside an obstacle.

    Args:
        body: the body (with collision geometry).
        keys: the keyframes.
        starts: (page time (s), q) where each movement starts: the self-contacts of the latest start
            at or before a keyframe are left out there.
        obstacles: obstacles whose guarded links count when inside them.

    """
    collider = body.collider
    shapes = [(obstacle_shape(o), o.links) for o in obstacles if o.links]

    def touching(q: np.ndarray) -> set[tuple[int, int]]:  # (-1, pair) or (obstacle, geometry object)
        found = {(-1, k) for k in collider.colliding(q).tolist()}
        centres = collider.place(q)
        for o, ((shape, placement), links) in enumerate(shapes):
            shape.computeLocalAABB()  # bounding spheres apart: no contact, no exact query
            gap = np.linalg.norm(centres - placement.act(np.asarray(shape.aabb_center, dtype=float)), axis=1)
            near = gap - collider.radii - float(shape.aabb_radius) <= 0.0
            found |= {(o, g) for g, name in enumerate(collider.names) if near[g] and (links == "all" or name in links)
                      and collider.geom.geometryObjects[g].parentJoint > 0
                      and collider.object_distance(g, shape, placement) < 0}
        return found

    begun = sorted(starts, key=lambda s: s[0])
    at_start = [touching(np.asarray(q, dtype=float)) for _, q in begun]
    out = []
    for t, q in keys:
        before = [k for k, (ts, _) in enumerate(begun) if ts <= t + 1e-9]
        found = touching(np.asarray(q, dtype=float)) - (at_start[before[-1]] if before else set())
        out.append({n for o, k in found for n in (collider.links(k) if o < 0 else (collider.names[k],))})
    return out


def draw(vis: meshcat.Visualizer, anim: ma.Animation, body: Body, rollouts: Sequence[Rollout],
         keys: Sequence[tuple[float, np.ndarray]], parts: Sequence[VisualPart], poser: PartPoser,
         key: ps.SceneKey, fps: float, *, starts: Sequence[tuple[float, np.ndarray]] = (),
         obstacles: Sequence[Obstacle] = ()) -> int:
    """Red links at the keyframes where they collide, for movements that a collision verdict judged.

    Returns:
        The number of keyframes with a link in collision (0: nothing drawn).

    """
    if body.visual_model is None or not any(r.collision_free is not None for r in rollouts) or body.collider is None:
        return 0
    hits = colliding_links(body, keys, starts=starts, obstacles=obstacles)
    if not any(hits):
        return 0
    frames = body.model.frames
    link = {p.name: str(frames[body.visual_model.geometryObjects[body.visual_model.getGeometryId(p.name)]
                               .parentFrame].name) for p in parts}
    struck = set().union(*hits)
    red = [VisualPart(p.name, tuple(Piece(piece.geometry, RED) for piece in p.pieces), p.offset)
           for p in parts if link[p.name] in struck]
    ps.draw_body(vis, red, opacity=0.9)
    ps.key_body(anim, vis, poser, keys, fps)
    for part in red:
        node = vis[ps.safe(part.name)]
        shown = [link[part.name] in h for h in hits]
        node.set_property("visible", shown[0])
        steps = [(t, s) for k, ((t, _), s) in enumerate(zip(keys, shown, strict=True)) if k == 0 or s != shown[k - 1]]
        ps.key_visible(anim, node, steps, fps)
    key.add(LABEL, RED, "solid")
    return sum(bool(h) for h in hits)
