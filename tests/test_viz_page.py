"""Meshcat pages: self-contained HTML of iCub rollouts, and what headless Chromium makes of them."""

from __future__ import annotations

import base64
import re

import numpy as np
import pytest
import umsgpack
from PIL import Image

import pmp_schema as pmp
from pmp_schema.errors import BrowserError, InvalidParameterError, UnknownObjectError


@pytest.fixture(scope="module")
def icub() -> pmp.robots.Body:
    return pmp.robots.icub()


@pytest.fixture(scope="module")
def reach(icub) -> pmp.Rollout:
    schema = pmp.BodySchema(icub, effectors=["r_hand"])
    start = schema.forward(icub.neutral())["r_hand"]
    # Forward, to the robot's left and up: a clearly visible 17 cm reach.
    r = schema.reach({"r_hand": start + np.array([-0.10, -0.10, 0.10])}, duration=1.0, mode="overt")
    assert r.reached
    return r


@pytest.fixture(scope="module")
def page(icub, reach, tmp_path_factory):
    path = tmp_path_factory.mktemp("page") / "reach.html"
    html = pmp.viz.animate(icub, reach, path=path, title="iCub reach")
    return path, html


def _commands(html: str) -> list[dict]:
    block = re.search(r"var pmpCommands = \[(.*?)\];", html, re.S).group(1)
    return [umsgpack.unpackb(base64.b64decode(s)) for s in re.findall(r'"([A-Za-z0-9+/=]+)"', block)]


def test_page_is_self_contained(page):
    path, html = page
    assert path.read_text(encoding="utf-8") == html
    assert "MeshCat.Viewer" in html
    assert len(html) > 800_000  # the inlined meshcat bundle alone is about 850 kB
    assert not re.search(r"<script[^>]+src\s*=", html, re.I)
    assert not re.search(r"""(src|href)\s*=\s*["']?https?:""", html, re.I)
    assert "<title>iCub reach</title>" in html


def test_page_draws_triangles_keyframes_target_and_camera(page, reach):
    cmds = _commands(page[1])
    objects = {c["path"]: c for c in cmds if c["type"] == "set_object"}
    robot = [p for p in objects if p.startswith("/meshcat/robot/")]
    assert len(robot) == 28
    # Triangles sent inline, not mesh files that meshcat would mis-load.
    assert all(objects[p]["object"]["geometries"][0]["type"] == "BufferGeometry" for p in robot)
    assert "/meshcat/rollouts/0/r_hand/target" in objects
    assert "/meshcat/rollouts/0/r_hand/path" in objects
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    hand = [a for a in anim["animations"] if a["path"] == "/meshcat/robot/r_hand_0"][0]
    keys = hand["clip"]["tracks"][0]["keys"]
    assert len(keys) >= 30 and keys[-1]["time"] / hand["clip"]["fps"] == pytest.approx(reach.duration)
    cam = [c for c in cmds if c["type"] == "set_property" and c["path"] == "/Cameras/default/rotated/<object>"]
    assert cam and cam[0]["property"] == "position"


def test_ghosts_markers_world_and_object_tracks(icub, reach):
    world = pmp.world.Tabletop([pmp.world.catalog("cube", position=(-0.30, 0.0))])
    obstacle = pmp.viz.Marker("sphere", (-0.30, 0.10, 0.10), radius=0.04, label="obstacle")
    start = pmp.viz.sequence_starts([reach, reach])[1]
    cube = world.object_position("cube")
    track = ([start, start + 1.0], [cube, cube + [-0.05, 0, 0]])
    html = pmp.viz.animate(icub, [reach, reach], world=world, markers=[obstacle], ghost={0},
                           object_tracks={"cube": track})
    cmds = _commands(html)
    paths = {c["path"] for c in cmds if c["type"] == "set_object"}
    assert {"/meshcat/scene/table/shape", "/meshcat/scene/cube/shape", "/meshcat/scene/obstacle/shape"} <= paths
    assert any(p.startswith("/meshcat/ghost/") for p in paths)
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    by_path = {a["path"]: a["clip"] for a in anim["animations"]}
    visible = [t for t in by_path["/meshcat/ghost"]["tracks"] if t["name"] == ".visible"][0]
    assert [k["value"] for k in visible["keys"]][:3] == [True, False, False]  # shown while it plays only
    assert "/meshcat/scene/cube" in by_path
    ghost_material = [c for c in cmds if c["path"] == "/meshcat/ghost/r_hand_0"][0]["object"]["materials"][0]
    assert ghost_material["opacity"] == pytest.approx(pmp.viz.meshcat_page.GHOST_OPACITY)


def test_animate_rejects_bad_arguments(icub, reach):
    with pytest.raises(InvalidParameterError, match="ghost"):
        pmp.viz.animate(icub, [reach], ghost={3})
    with pytest.raises(InvalidParameterError, match="at least one"):
        pmp.viz.animate(icub, [])
    with pytest.raises(UnknownObjectError, match="ufo"):
        pmp.viz.animate(icub, reach, object_tracks={"ufo": ([0.0], [[0, 0, 0]])})
    with pytest.raises(InvalidParameterError, match="sphere"):
        pmp.viz.Marker("sphere", (0, 0, 0))


def _robot_fraction(img: np.ndarray) -> float:
    """Fraction of pixels that are not meshcat's blue background (the grey robot, markers)."""
    rgb = img[24:].astype(int)  # below the controls bar
    return float(np.mean(rgb[..., 2] - rgb[..., 0] < 40))


def test_page_renders_in_chromium_and_the_robot_moves(page, tmp_path):
    try:
        pmp.viz.browser.find_chromium()
    except BrowserError as exc:
        pytest.skip(str(exc))  # the message starts "chromium not found: ..."
    path, _ = page
    shots = [pmp.viz.browser.screenshot(path, tmp_path / f"{name}.png", fragment=f"t={t}", size=(640, 480))
             for name, t in (("start", "0"), ("end", "end"))]
    start, end = (np.asarray(Image.open(s).convert("RGB")) for s in shots)
    assert start.shape == (480, 640, 3)
    drawn = [_robot_fraction(start), _robot_fraction(end)]
    assert min(drawn) > 0.08, f"robot barely drawn: non-background fractions {drawn}"
    changed = float(np.mean(np.abs(start.astype(int) - end.astype(int)).max(axis=2) > 40))
    assert changed > 0.01, f"the robot did not move between the shots ({changed:.4f} of the pixels changed)"


def test_screenshot_names_a_missing_browser_or_page(page, tmp_path, monkeypatch):
    with pytest.raises(FileNotFoundError, match="nowhere.html"):
        pmp.viz.browser.screenshot(tmp_path / "nowhere.html", tmp_path / "x.png")
    monkeypatch.setenv("PMP_CHROMIUM", str(tmp_path / "no-such-chromium"))
    with pytest.raises(BrowserError, match="chromium not found"):
        pmp.viz.browser.screenshot(page[0], tmp_path / "x.png")
