"""Meshcat pages: self-contained HTML of iCub rollouts, and what headless Chromium makes of them."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from PIL import Image

import pmp_schema as pmp
from pmp_schema.errors import BrowserError, InvalidParameterError, UnknownObjectError
from pmp_schema.viz.page_scene import GHOST_OPACITY
from pmp_schema.viz.static_window import read_commands

MB = 1_000_000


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


def _data(html: str) -> dict:
    return json.loads(re.search(r"^var pmp = (\{.*\});$", html, re.M).group(1).replace("<\\/", "</"))


def _commands(html: str) -> list[dict]:
    return read_commands(html)


def _array(attribute: dict) -> np.ndarray:
    dtype = {"Int16Array": np.int16, "Int8Array": np.int8, "Uint16Array": np.uint16, "Uint32Array": np.uint32}
    return np.frombuffer(attribute["array"].data, dtype=dtype[attribute["type"]])


def test_page_is_self_contained_and_small(page):
    path, html = page
    assert path.read_text(encoding="utf-8") == html
    assert "MeshCat.Viewer" in html
    assert not re.search(r"<script[^>]+src\s*=", html, re.I)
    assert not re.search(r"""(src|href)\s*=\s*["']?https?:""", html, re.I)
    assert "<title>iCub reach</title>" in html and "<h1>iCub reach</h1>" in html
    assert len(html.encode()) <= 2 * MB, f"reach page of {len(html) / MB:.2f} MB"


def test_meshes_are_indexed_with_vertex_normals_and_the_files_colours(page):
    cmds = _commands(page[1])
    robot = [c for c in cmds if c["type"] == "set_object" and c["path"].startswith("/meshcat/robot/")]
    parts = {c["path"].split("/")[3] for c in robot}
    assert len(parts) == 28
    n_faces = n_shared = n_all = 0
    for c in robot:
        (geometry,) = c["object"]["geometries"]
        attributes = geometry["data"]["attributes"]
        assert set(attributes) == {"position", "normal"}
        n_vertices = len(_array(attributes["position"])) // 3
        assert len(_array(attributes["normal"])) == 3 * n_vertices
        index = _array(geometry["data"]["index"])
        assert index.max() < n_vertices
        n_faces += len(index) // 3
        n_shared += int(np.sum(np.bincount(index, minlength=n_vertices) >= 2))
        n_all += n_vertices
    # One vertex per corner (per-face shading) gives 1/3 face per vertex and no vertex in two faces.
    assert n_faces / n_all > 0.5 and n_shared / n_all > 0.5, (n_faces, n_shared, n_all)
    colors = {c["object"]["materials"][0]["color"] for c in robot}
    chest = int(round(0.4224001 * 255)) << 16 | int(round(0.5056 * 255)) << 8 | int(round(0.64 * 255))
    assert chest in colors  # icub_chest.dae's diffuse colour, not a uniform grey
    assert len(colors) >= 3


def test_y_up_collada_is_turned_to_z_up(icub):
    # Turned, the thighs stand upright, the chest sits over the hips (x = 0) and the head on the chest.
    from pmp_schema.viz.body_meshes import PartPoser, visual_parts

    parts = {p.name: p for p in visual_parts(icub)}
    poses = PartPoser(icub, list(parts.values())).poses(icub.neutral())

    def world_vertices(name):
        v = np.vstack([piece.geometry.vertices_m() for piece in parts[name].pieces])
        return v @ poses[name][:3, :3].T + poses[name][:3, 3]

    head, chest, thigh = world_vertices("head_0"), world_vertices("chest_0"), world_vertices("l_upper_leg_0")
    assert np.ptp(thigh[:, 2]) > 1.5 * np.ptp(thigh[:, 0])
    assert chest[:, 0].min() < 0.0 < chest[:, 0].max()
    assert head[:, 2].min() > chest[:, 2].min() + 0.1 and head[:, 2].max() > chest[:, 2].max()


def test_page_keys_the_body_the_target_and_the_camera(page, reach):
    cmds = _commands(page[1])
    objects = {c["path"] for c in cmds if c["type"] == "set_object"}
    assert "/meshcat/rollouts/0/r_hand/target" in objects
    assert "/meshcat/rollouts/0/r_hand/path" in objects
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    hand = [a for a in anim["animations"] if a["path"] == "/meshcat/robot/r_hand_0"][0]
    keys = hand["clip"]["tracks"][0]["keys"]
    assert len(keys) >= 30 and keys[-1]["time"] / hand["clip"]["fps"] == pytest.approx(reach.duration)
    cam = [c for c in cmds if c["type"] == "set_property" and c["path"] == "/Cameras/default/rotated/<object>"]
    assert cam and cam[0]["property"] == "position"
    data = _data(page[1])
    assert data["duration"] == pytest.approx(reach.duration)
    legend = re.findall(r'<span class="pmp-swatch (\w+)"[^>]*></span>([^<]+)</div>', page[1])
    assert ("dot", "r_hand: target of the movement playing") in legend
    assert any(style == "solid" and "executed" in label for style, label in legend)


def test_ghosts_share_the_meshes_markers_world_and_object_tracks(icub, reach, page):
    world = pmp.world.Tabletop([pmp.world.catalog("cube", position=(-0.30, 0.0)),
                                pmp.world.catalog("face", position=(-0.25, 0.15)),
                                pmp.world.catalog("body", position=(-0.28, -0.2))])
    obstacle = pmp.viz.Marker("sphere", (-0.30, 0.10, 0.10), radius=0.04, label="obstacle")
    start = pmp.viz.sequence_starts([reach, reach])[1]
    cube = world.object_position("cube")
    track = ([start, start + 1.0], [cube, cube + [-0.05, 0, 0]])
    html = pmp.viz.animate(icub, [reach, reach], world=world, markers=[obstacle], ghost={0},
                           object_tracks={"cube": track})
    cmds = _commands(html)
    paths = {c["path"] for c in cmds if c["type"] == "set_object"}
    assert {"/meshcat/scene/table/shape", "/meshcat/scene/cube/shape", "/meshcat/scene/obstacle/shape"} <= paths
    # Each mesh is stored once: the ghost's are copies the page makes, at the ghost's opacity.
    assert not any(p.startswith("/meshcat/ghost/") for p in paths)
    clones = _data(html)["clones"]
    robot = {p for p in paths if p.startswith("/meshcat/robot/")}
    assert {src for src, _, _ in clones} == robot
    assert all(dst == src.replace("/robot/", "/ghost/") and op == GHOST_OPACITY for src, dst, op in clones)
    assert len(html) < 1.1 * len(page[1]) + 200_000
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    by_path = {a["path"]: a["clip"] for a in anim["animations"]}
    visible = [t for t in by_path["/meshcat/ghost"]["tracks"] if t["name"] == ".visible"][0]
    assert [k["value"] for k in visible["keys"]][:3] == [True, False, False]  # shown while it plays only
    assert "/meshcat/scene/cube" in by_path
    # The face and the body are both blue in the world; the page draws them apart and labels them.
    colors = {c["path"]: c["object"]["materials"][0]["color"] for c in cmds if c["type"] == "set_object"}
    assert colors["/meshcat/scene/face/shape"] != colors["/meshcat/scene/body/shape"]
    assert {"/meshcat/scene/face", "/meshcat/scene/body", "/meshcat/scene/obstacle"} <= set(
        p for p, _ in _data(html)["labels"])


def test_animate_rejects_bad_arguments(icub, reach):
    with pytest.raises(InvalidParameterError, match="ghost"):
        pmp.viz.animate(icub, [reach], ghost={3})
    with pytest.raises(InvalidParameterError, match="at least one"):
        pmp.viz.animate(icub, [])
    with pytest.raises(UnknownObjectError, match="ufo"):
        pmp.viz.animate(icub, reach, object_tracks={"ufo": ([0.0], [[0, 0, 0]])})
    with pytest.raises(InvalidParameterError, match="close-up radius"):
        pmp.viz.animate(icub, reach, close_up=((0, 0, 0), -1.0))
    with pytest.raises(InvalidParameterError, match="sphere"):
        pmp.viz.Marker("sphere", (0, 0, 0))


def _chromium():
    try:
        pmp.viz.browser.find_chromium()
    except BrowserError as exc:
        pytest.skip(str(exc))  # the message starts "chromium not found: ..."


def _robot_box(path, tmp_path, t: str) -> tuple[np.ndarray, tuple[int, int, int, int]]:
    """The screenshot at page time t, and the box of the pixels that change when the robot is hidden."""
    shots = [pmp.viz.browser.screenshot(path, tmp_path / f"{t}{hide}.png", fragment=f"t={t}{hide}", size=(640, 480))
             for hide in ("", "&hide=robot")]
    with_robot, without = (np.asarray(Image.open(s).convert("RGB")).astype(int) for s in shots)
    mask = np.abs(with_robot - without).max(axis=2) > 30
    assert mask.mean() > 0.02, f"robot barely drawn at t={t}: {mask.mean():.4f} of the pixels"
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    return mask, (rows[0], rows[-1], cols[0], cols[-1])


def test_chromium_shows_the_whole_robot_at_both_ends_and_it_moves(page, tmp_path):
    _chromium()
    path, _ = page
    masks = []
    for t in ("0", "end"):
        mask, (top, bottom, left, right) = _robot_box(path, tmp_path, t)
        h, w = mask.shape
        # Inside the frame with a margin: the head and hands are not cut off.
        assert top > 0.03 * h and bottom < 0.97 * h and left > 0.03 * w and right < 0.97 * w, (t, top, bottom,
                                                                                                left, right)
        masks.append(mask)
    moved = float(np.mean(masks[0] != masks[1]))
    assert moved > 0.005, f"the robot did not move between the shots ({moved:.4f} of the pixels changed)"


def test_chromium_runs_the_page_script_title_legend_and_clock(page):
    _chromium()
    dom = pmp.viz.browser.dom(page[0], fragment="t=end")
    assert "<title>iCub reach [ready]</title>" in dom
    assert re.search(r'<div id="pmp-time">t = 1\.00 s of 1\.00 s</div>', dom)
    assert "r_hand: its path" in dom and "executed movement" in dom


def test_screenshot_names_a_missing_browser_or_page(page, tmp_path, monkeypatch):
    with pytest.raises(FileNotFoundError, match="nowhere.html"):
        pmp.viz.browser.screenshot(tmp_path / "nowhere.html", tmp_path / "x.png")
    monkeypatch.setenv("PMP_CHROMIUM", str(tmp_path / "no-such-chromium"))
    with pytest.raises(BrowserError, match="chromium not found"):
        pmp.viz.browser.screenshot(page[0], tmp_path / "x.png")
