"""Pages show the links in collision red at the samples where they collide."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

import pmp_schema as pmp
from pmp_schema.network.engine.engine import collision_verdict
from pmp_schema.viz import collision_overlay


def test_links_in_collision_are_drawn_red_only_where_they_collide(tmp_path) -> None:
    body = pmp.robots.example_robot("panda")
    schema = pmp.BodySchema(body)
    effector = body.effectors[0]
    rng = np.random.default_rng(7)
    while not body.self_collisions(q := body.random_configuration(rng)):
        pass
    r = schema.reach({effector: schema.forward(body.neutral())[effector] + 0.05})
    net = schema.network_for((effector,))
    clean = collision_verdict(net, [pmp.fields.SelfCollision()], r)
    through = replace(r, q=np.vstack([r.q[:-1], q, r.q[-1:]]), t=np.append(r.t[:-1], [r.t[-1], r.t[-1] + 0.5]))
    bad = collision_verdict(net, [pmp.fields.SelfCollision()], through)
    assert not bad.collision_free
    hits = collision_overlay.colliding_links(body, [(0.0, r.q[0]), (1.0, q)])
    assert hits[0] == set() and hits[1] == {n for c in body.self_collisions(q) for n in c.links}
    red = pmp.viz.animate(body, bad, path=tmp_path / "bad.html", title="collision")
    plain = pmp.viz.animate(body, clean, path=tmp_path / "clean.html", title="clean")
    assert collision_overlay.LABEL in red and collision_overlay.LABEL not in plain
