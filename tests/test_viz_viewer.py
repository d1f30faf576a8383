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


def _server_paths(viewer) -> set[str]:
    """The paths of the objects the meshcat server holds (from its own page of the scene)."""
    import base64
    import re

    import umsgpack

    html = viewer.visualizer.static_html()
    paths = set()
    for blob in re.findall(r'"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"', html):
        command = umsgpack.unpackb(base64.b64decode(blob))
        if command["type"] == "set_object":
            paths.add(command["path"])
    return paths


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
