"""Pages show the links in collision red at the samples where they collide."""

from __future__ import annotations

from dataclasses import replace

import coal
import numpy as np
import pinocchio as pin
import pytest

import pmp_schema as pmp
from pmp_schema.network.engine.relaxation import collision_verdict
from pmp_schema.viz import collision_overlay, rollout_scene, timeline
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
    at_start = {c.links for c in panda.self_collisions(bad.q[0])}  # left out, as the verdict does
    touching = [{n for c in panda.self_collisions(q) if c.links not in at_start for n in c.links} for _, q in keys]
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


def _inside_box(body: pmp.robots.Body, q: np.ndarray, centre: np.ndarray, half: np.ndarray) -> set[str]:
    """Links whose collision geometry (on a moving joint) overlaps an axis-aligned box, asked of coal directly."""
    data = body.model.createData()
    pin.forwardKinematics(body.model, data, q)
    box, at = coal.Box(*(2 * half)), coal.Transform3s(np.eye(3), centre)
    out = set()
    for obj in body.collision_model.geometryObjects:
        if obj.parentJoint == 0:
            continue
        m = data.oMi[obj.parentJoint] * obj.placement
        if coal.collide(obj.geometry, coal.Transform3s(m.rotation, m.translation), box, at,
                        coal.CollisionRequest(), coal.CollisionResult()):
            out.add(str(body.model.frames[obj.parentFrame].name))
    return out


def test_a_wide_table_is_drawn_where_the_body_works_and_links_in_it_red(panda, movements, tmp_path) -> None:
    clean, _, _ = movements
    centre, half = np.array([0.0, 0.0, -0.05]), np.array([3.0, 3.0, 0.05])  # a 6 m table the arm stands on
    table = pmp.fields.Obstacle.box(centre, half, links="all")
    rng = np.random.default_rng(2)
    while not _inside_box(panda, q := panda.random_configuration(rng), centre, half):
        pass
    through = replace(clean, q=np.vstack([clean.q[:-1], q, clean.q[-1:]]),
                      t=np.append(clean.t[:-1], [clean.t[-1], clean.t[-1] + 0.5]))
    net = pmp.BodySchema(panda).network_for((panda.effectors[0],))
    bad = collision_verdict(net, [table], through)
    assert not bad.collision_free
    html = pmp.viz.animate(panda, bad, path=tmp_path / "table.html", obstacles=[table], fps=FPS)
    cmds = read_commands(html)
    (shape,) = [c["object"]["geometries"][0] for c in cmds
                if c["type"] == "set_object" and c["path"] == "/meshcat/scene/obstacle 1/shape"]
    extents = np.array([shape["width"], shape["height"], shape["depth"]])
    assert np.all(extents[:2] < 2.0) and extents[2] == pytest.approx(0.1)  # cut to the arm's reach, not 6 m
    (place,) = [c["matrix"] for c in cmds if c["type"] == "set_transform" and c["path"] == "/meshcat/scene/obstacle 1"]
    middle = np.asarray(place, dtype=float)[12:15]  # column-major 4 x 4
    hand = np.asarray(bad.x[panda.effectors[0]])
    assert np.all(np.abs(hand[:, :2] - middle[:2]) < extents[:2] / 2)  # still under every point the hand passed
    assert middle[2] == pytest.approx(centre[2])
    assert rollout_scene.CUT_LABEL in html
    keys = timeline.keyframes(timeline.segments(panda, [bad]), which="real", fps=FPS, rest=bad.q[0])
    at_start = {c.links for c in panda.self_collisions(bad.q[0])}
    expected = [_inside_box(panda, q, centre, half) - _inside_box(panda, bad.q[0], centre, half)
                | {n for c in panda.self_collisions(q) if c.links not in at_start for n in c.links} for _, q in keys]
    hits = collision_overlay.colliding_links(panda, keys, starts=[(0.0, bad.q[0])], obstacles=[table])
    assert any(expected) and hits == expected
