"""Packed meshes against the arrays they came from, and the live viewer on meshcat's own server."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.errors import InvalidParameterError
from pmp_schema.viz.mesh_geometry import PackedMesh


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.01, 2.0), st.floats(0.2, 5.0))
def test_packed_mesh_keeps_vertices_normals_and_faces(seed, size, stretch):
    rng = np.random.default_rng(seed)
    sphere = trimesh.creation.icosphere(subdivisions=2)
    vertices = sphere.vertices * size * np.array([1.0, stretch, 1.0 / stretch]) + rng.normal(size=3)
    normals = sphere.vertex_normals / np.array([1.0, stretch, 1.0 / stretch])  # inverse transpose of the stretch
    mesh = PackedMesh(vertices, sphere.faces, normals)
    extent = np.ptp(vertices, axis=0)
    # Each original corner is still where it was, to 16-bit steps of the mesh's box.
    drawn = mesh.vertices_m()[mesh.faces]
    assert np.all(np.abs(drawn - vertices[sphere.faces]) <= extent / 32767 + 1e-12)
    want = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    got = mesh.normals_unit()[mesh.faces]
    cosine = np.sum(got * want[sphere.faces], axis=2)
    assert cosine.min() > np.cos(np.radians(2.0))
    assert mesh.n_vertices == len(vertices)  # no two vertices of an icosphere coincide


def test_packed_mesh_merges_duplicate_corners_and_rejects_bad_arrays():
    box = trimesh.creation.box()
    corners = box.vertices[box.faces.reshape(-1)]  # one vertex per corner, the way pages used to send them
    normals = np.repeat(box.face_normals, 3, axis=0)
    mesh = PackedMesh(corners, np.arange(len(corners)).reshape(-1, 3), normals)
    assert mesh.n_vertices == 24  # 8 corners x 3 face directions: sharp edges stay sharp
    with pytest.raises(InvalidParameterError, match="vertices"):
        PackedMesh(np.zeros((3, 2)), [[0, 1, 2]], np.zeros((3, 2)))
    with pytest.raises(InvalidParameterError, match="index"):
        PackedMesh(np.zeros((3, 3)), [[0, 1, 3]], np.ones((3, 3)))


@pytest.fixture(scope="module")
def viewer():
    with pmp.viz.Viewer() as v:
        yield v


def _server_commands(viewer) -> list[dict]:
    """The commands the meshcat server holds, in its order (from its own page of the scene)."""
    import base64
    import re

    import umsgpack

    html = viewer.visualizer.static_html()
    return [umsgpack.unpackb(base64.b64decode(blob))
            for blob in re.findall(r'"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"', html)]


def _server_paths(viewer) -> set[str]:
    """The paths of the objects the meshcat server holds."""
    return {c["path"] for c in _server_commands(viewer) if c["type"] == "set_object"}


def test_viewer_shows_a_body_plays_rollouts_and_writes_the_page(viewer, tmp_path):
    assert viewer.url().startswith("http://127.0.0.1:")
    body = pmp.robots.example_robot("panda")
    schema = pmp.BodySchema(body, effectors=[body.effectors[0]])
    e = body.effectors[0]
    viewer.show(body)
    shown = _server_paths(viewer)
    assert sum(p.startswith("/meshcat/pmp/robot/") for p in shown) >= len(body.visual_model.geometryObjects)
    start = schema.forward(body.neutral())[e]
    r = schema.reach({e: start + np.array([0.05, 0.05, -0.05])}, mode="overt")
    key = viewer.play([r, r], ghost={0}, title="Panda reach")
    assert any("virtual action" in entry.label for entry in key.legend)
    html = viewer.page(tmp_path / "live.html")
    assert (tmp_path / "live.html").read_text(encoding="utf-8") == html
    assert "<h1>Panda reach</h1>" in html
    world = pmp.world.Tabletop([pmp.world.catalog("cube", position=(-0.3, 0.0))])
    viewer.show_world(world)
    assert {"/meshcat/pmp/scene/cube/shape", "/meshcat/pmp/rollouts/1/" + e + "/target"} <= _server_paths(viewer)
    assert any(p.startswith("/meshcat/pmp/ghost/") for p in _server_paths(viewer))
    norm = viewer.show_map(np.random.default_rng(0).uniform(-0.5, 0.5, (50, 3)), np.linspace(0, 1, 50))
    assert (norm.vmin, norm.vmax) == (0.0, 1.0)
    with pytest.raises(InvalidParameterError, match="map"):
        viewer.show_map(np.zeros((3, 2)), np.zeros(3))


def test_viewer_needs_a_body_to_play_and_a_play_to_write_a_page(viewer):
    viewer._body = viewer._last = None
    with pytest.raises(InvalidParameterError, match="play needs a body"):
        viewer.play([])
    with pytest.raises(InvalidParameterError, match="play"):
        viewer.page("nowhere.html")


def test_a_browser_on_the_viewers_server_sees_the_robot(viewer, tmp_path):
    from PIL import Image

    from pmp_schema.errors import BrowserError

    try:
        chromium = pmp.viz.browser.find_chromium()
    except BrowserError as exc:
        pytest.skip(str(exc))
    import subprocess

    def shot(name):
        out = tmp_path / f"{name}.png"
        subprocess.run([str(chromium), "--headless", "--no-sandbox", "--enable-unsafe-swiftshader", "--disable-gpu",
                        f"--user-data-dir={tmp_path / name}", "--virtual-time-budget=6000", f"--screenshot={out}",
                        "--window-size=640,480", viewer.url()], capture_output=True, timeout=120, check=True)
        return np.asarray(Image.open(out).convert("RGB")).astype(int)

    body = pmp.robots.icub()
    viewer.clear()
    empty = shot("empty")
    viewer.show(body)
    changed = 0.0
    for attempt in range(3):  # a loaded machine may take longer to stream the scene to the page
        with_robot = shot(f"robot{attempt}")
        changed = float(np.mean(np.abs(with_robot - empty).max(axis=2) > 30))
        if changed > 0.02:
            break
    assert changed > 0.02, f"the served view barely shows the robot ({changed:.4f} of the pixels)"


def _view_height_share(viewer, body) -> float:
    """The share of the view's height that the body's link frames span, seen from the served camera.

    Pinhole projection with meshcat's default vertical field of view (75 deg), the camera looking at the
    orbit target (the origin of the re-centred scene), z up; the body's frames from Pinocchio.
    """
    commands = _server_commands(viewer)
    camera = [c for c in commands if c["type"] == "set_property" and c["property"] == "position"
              and c["path"] == "/Cameras/default/rotated/<object>"]
    assert camera, "the camera was never placed: meshcat's default view, the body small in its middle"
    x3, y3, z3 = camera[-1]["value"]
    eye = np.array([x3, -z3, y3])  # the camera's frame is three.js's y-up one
    shift = [c for c in commands if c["type"] == "set_transform" and c["path"] == "/meshcat/pmp"]
    offset = np.array(shift[-1]["matrix"]).reshape(4, 4).T[:3, 3] if shift else np.zeros(3)
    points = np.array([body.frame_position(body.neutral(), f.name) for f in body.model.frames]) + offset
    view = -eye / np.linalg.norm(eye)
    up = np.array([0.0, 0.0, 1.0]) - view[2] * view
    up /= np.linalg.norm(up)
    rel = points - eye
    slope = (rel @ up) / (rel @ view)
    return float((slope.max() - slope.min()) / (2 * np.tan(np.radians(37.5))))


def test_the_viewer_frames_the_body_as_a_page_does(viewer):
    body = pmp.robots.icub()
    viewer.show(body)
    share = _view_height_share(viewer, body)
    # A page of the same body spans about half the view's height (its meshes a little more than its frames).
    assert 0.3 < share < 0.9, f"the body spans {share:.2f} of the view's height"
    viewer.clear()
    viewer.show(body, q=body.neutral())
    assert _view_height_share(viewer, body) == pytest.approx(share)


def test_playing_shows_the_pages_title_and_legend_over_the_view(viewer):
    from PIL import Image

    from pmp_schema.viz import hud

    body = pmp.robots.example_robot("panda")
    schema = pmp.BodySchema(body, effectors=[body.effectors[0]])
    e = body.effectors[0]
    r = schema.reach({e: schema.forward(body.neutral())[e] + np.array([0.05, 0.0, -0.05])}, mode="overt")
    key = viewer.play([r, r], body=body, ghost={0}, title="Panda: a reach")
    shown = _server_paths(viewer)
    assert {f"{hud.HUD}/title", f"{hud.HUD}/legend"} <= shown
    legend = np.asarray(hud.legend_image(key.legend).convert("RGB")).reshape(-1, 3).astype(int)
    for entry in key.legend:  # every entry's swatch is drawn in its colour
        rgb = np.round(255 * np.array(entry.color))
        if entry.style != "ghost":
            assert np.min(np.abs(legend - rgb).max(axis=1)) <= 2, entry.label
    short, long = hud.title_image("Panda"), hud.title_image("Panda: a reach, and a much longer title")
    assert long.width > short.width and long.height == short.height
    assert isinstance(short, Image.Image)
    viewer.clear()
    assert not any(p.startswith(hud.HUD) for p in _server_paths(viewer))
