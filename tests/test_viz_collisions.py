"""Pages show the links in collision red at the samples where they collide."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import pmp_schema as pmp
from pmp_schema.network.engine.engine import collision_verdict
from pmp_schema.viz import collision_overlay, timeline
from pmp_schema.viz.static_window import read_commands

FPS = 30.0


@pytest.fixture(scope="module")
def panda() -> pmp.robots.Body:
    return pmp.robots.example_robot("panda")


@pytest.fixture(scope="module")
def movements(panda):
    """A clean reach, and the same reach passing through a self-colliding posture before its end."""
    schema = pmp.BodySchema(panda)
    effector = panda.effectors[0]
    rng = np.random.default_rng(7)
    while not panda.self_collisions(q := panda.random_configuration(rng)):
        pass
    r = schema.reach({effector: schema.forward(panda.neutral())[effector] + 0.05})
    net = schema.network_for((effector,))
    clean = collision_verdict(net, [pmp.fields.SelfCollision()], r)
    through = replace(r, q=np.vstack([r.q[:-1], q, r.q[-1:]]), t=np.append(r.t[:-1], [r.t[-1], r.t[-1] + 0.5]))
    bad = collision_verdict(net, [pmp.fields.SelfCollision()], through)
    assert clean.collision_free and not bad.collision_free
    return clean, bad, q


def test_colliding_links_are_those_of_the_contacts(panda, movements) -> None:
    clean, _, q = movements
    hits = collision_overlay.colliding_links(panda, [(0.0, clean.q[0]), (1.0, q)])
    assert hits[0] == set() and hits[1] == {n for c in panda.self_collisions(q) for n in c.links}


def _visible_at(keys: list[dict], frame: float) -> bool:
    """A visibility track's value at a frame: the last step at or before it."""
    return bool([k["value"] for k in keys if k["time"] <= frame + 1e-6][-1])


def test_red_links_are_shown_at_the_keyframes_where_they_collide_only(panda, movements, tmp_path) -> None:
    clean, bad, _ = movements
    cmds = read_commands(pmp.viz.animate(panda, bad, path=tmp_path / "bad.html", title="collision", fps=FPS))
    red = {}
    for c in cmds:
        if c["type"] == "set_object" and c["path"].startswith("/meshcat/collisions/"):
            color = c["object"]["materials"][0]["color"]
            red[c["path"].split("/")[3]] = ((color >> 16) & 255, (color >> 8) & 255, color & 255)
    assert red and all(r > 200 and g < 50 and b < 50 for r, g, b in red.values())
    # the links each red part belongs to, read from the visual geometry (not from the overlay)
    visual = panda.visual_model
    link = {o.name.replace("/", "_"): str(panda.model.frames[o.parentFrame].name) for o in visual.geometryObjects}
    keys = timeline.keyframes(timeline.segments(panda, [bad]), which="real", fps=FPS, rest=bad.q[0])
    touching = [{n for c in panda.self_collisions(q) for n in c.links} for _, q in keys]
    assert {link[p] for p in red} == set().union(*touching)
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    tracks = {a["path"]: a["clip"]["tracks"] for a in anim["animations"]}
    shown_anywhere = 0
    for part in red:
        (visible,) = [t["keys"] for t in tracks[f"/meshcat/collisions/{part}"] if t["name"] == ".visible"]
        shown = [_visible_at(visible, t * FPS) for t, _ in keys]
        assert shown == [link[part] in hit for hit in touching], part
        shown_anywhere += any(shown) and not all(shown)
    assert shown_anywhere  # shown at some keyframes, hidden at others
    plain = read_commands(pmp.viz.animate(panda, clean, path=tmp_path / "clean.html", title="clean"))
    assert not any(c["path"].startswith("/meshcat/collisions/") for c in plain if c["type"] == "set_object")
