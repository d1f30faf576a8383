"""Links in collision drawn red at the samples where they collide.

A movement that a collision verdict judged (``Rollout.collision_free`` set) gets red copies of its
colliding links' meshes, posed with the body and shown only at the keyframes where those links are
in collision with another link (coal, exact on the collision geometry).
"""

from __future__ import annotations

from collections.abc import Sequence

import meshcat
import meshcat.animation as ma
import numpy as np

from pmp_schema.network.rollout import Rollout
from pmp_schema.robots.body import Body
from pmp_schema.viz import page_scene as ps
from pmp_schema.viz.body_meshes import PartPoser, Piece, VisualPart

RED = (0.9, 0.1, 0.1)
LABEL = "links in collision (red)"


def colliding_links(body: Body, keys: Sequence[tuple[float, np.ndarray]]) -> list[set[str]]:
    """Per keyframe, the links in self-collision."""
    return [{n for c in body.collider.contacts(np.asarray(q, dtype=float)) for n in c.links} for _, q in keys]


def draw(vis: meshcat.Visualizer, anim: ma.Animation, body: Body, rollouts: Sequence[Rollout],
         keys: Sequence[tuple[float, np.ndarray]], parts: Sequence[VisualPart], poser: PartPoser,
         key: ps.SceneKey, fps: float) -> int:
    """Red links at the keyframes where they collide, for movements that a collision verdict judged.

    Returns:
        The number of keyframes with a link in collision (0: nothing drawn).

    """
    if body.visual_model is None or not any(r.collision_free is not None for r in rollouts) or body.collider is None:
        return 0
    hits = colliding_links(body, keys)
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
