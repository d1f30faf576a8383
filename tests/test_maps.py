"""Reachability maps: every point agrees with an independent reach; files, slices, figures and pages."""

import base64
import json
import re
import zlib

import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from hypothesis import given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema import maps
from pmp_schema.errors import CorruptStateError, InvalidParameterError, MissingPathError, UnknownFrameError

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@pytest.fixture(scope="module")
def arm(icub) -> pmp.BodySchema:
    return pmp.BodySchema(icub, effectors=["r_hand"])


def _box(centre, half: float) -> np.ndarray:
    c = np.asarray(centre)
    return np.stack([c - half, c + half], axis=1)


@pytest.fixture(scope="module")
def bounds(arm) -> np.ndarray:
    # 3 x 3 x 3 points around the hand at home, out to 20 cm: some reached, some not
    return _box(arm.forward(arm.body.neutral())["r_hand"], 0.2)


@pytest.fixture(scope="module")
def small_map(arm, bounds) -> maps.ReachabilityMap:
    return maps.reachability(arm, "r_hand", bounds=bounds, resolution=0.2)


def _manipulability(body, frames, q) -> float:
    model, data = body.model, body.model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    out = []
    for f in frames:
        jp = pin.getFrameJacobian(model, data, model.getFrameId(f), LWA)[:3]
        out.append(np.sqrt(max(0.0, np.linalg.det(jp @ jp.T))))
    return min(out)


def _assert_agrees_with_reach(schema, m: maps.ReachabilityMap) -> None:
    body = schema.body
    for i, p in enumerate(m.points):
        r = schema.reach({e: p + m.offsets[k] for k, e in enumerate(m.effectors)})
        inside = bool(np.all(r.q >= body.lower - 1e-9) and np.all(r.q <= body.upper + 1e-9))
        assert m.reached[i] == (r.reached and inside)
        assert m.residual[i] == pytest.approx(r.residual, abs=1e-12)
        assert m.manipulability[i] == pytest.approx(_manipulability(body, m.effectors, r.q_final), rel=1e-9,
                                                    abs=1e-15)


def test_every_point_agrees_with_an_independent_reach(arm, small_map) -> None:
    assert len(small_map) == 27 and small_map.grid.shape == (3, 3, 3)
    assert 0 < small_map.reachable_fraction < 1
    _assert_agrees_with_reach(arm, small_map)
    assert np.all(small_map.limit_margin[small_map.reached] >= -1e-9)


def test_bimanual_map_reaches_pairs_of_targets(icub_schema) -> None:
    home = icub_schema.forward(icub_schema.body.neutral())
    centre = 0.5 * (home["r_hand"] + home["l_hand"])
    m = maps.reachability(icub_schema, ("r_hand", "l_hand"), bounds=_box(centre, 0.1), resolution=0.2,
                          separation=home["r_hand"] - home["l_hand"])
    np.testing.assert_allclose(m.offsets[0] - m.offsets[1], home["r_hand"] - home["l_hand"])
    _assert_agrees_with_reach(icub_schema, m)
    assert m.reached.any()


def test_tool_map_reaches_further_than_the_hand(icub) -> None:
    held = pmp.BodySchema(icub, effectors=["r_hand"])
    tip = held.attach_tool("r_hand", pmp.robots.tool("stick"))
    bare = pmp.BodySchema(icub, effectors=["r_hand"])
    tip_home = held.forward(icub.neutral())[tip]
    bounds = _box(tip_home, 0.1)
    with_stick = maps.reachability(held, tip, bounds=bounds, resolution=0.1)
    without = maps.reachability(bare, "r_hand", bounds=bounds, resolution=0.1)
    assert with_stick.reached.sum() > without.reached.sum()
    _assert_agrees_with_reach(held, with_stick)


def test_orientation_goal_joins_the_verdict(arm, small_map, bounds) -> None:
    r_home = arm.body.frame_placement(arm.body.neutral(), "r_hand").rotation
    upside_down = r_home @ pin.exp3(np.array([np.pi, 0.0, 0.0]))
    m = maps.reachability(arm, "r_hand", bounds=bounds, resolution=0.2, orientation=upside_down)
    for i in np.flatnonzero(m.reached)[:5]:
        r = arm.reach({"r_hand": m.points[i]}, fields=[pmp.fields.Orientation("r_hand", rotation=upside_down)])
        assert r.reached and r.angle_error["r_hand"] < np.deg2rad(3)
    assert m.reached.sum() <= small_map.reached.sum()


def test_save_and_load_round_trip(small_map, tmp_path) -> None:
    path = small_map.save(tmp_path / "arm")
    assert path.suffix == ".npz"
    back = maps.ReachabilityMap.load(path)
    assert back.effectors == small_map.effectors and back.grid.shape == small_map.grid.shape
    for a in ("reached", "residual", "manipulability", "limit_margin", "points"):
        np.testing.assert_array_equal(getattr(back, a), getattr(small_map, a))
    assert back.summary() == small_map.summary()


def test_corrupt_files_are_refused(small_map, tmp_path) -> None:
    path = small_map.save(tmp_path / "arm.npz")
    truncated = tmp_path / "cut.npz"
    truncated.write_bytes(path.read_bytes()[:200])
    with pytest.raises(CorruptStateError, match="cut.npz"):
        maps.ReachabilityMap.load(truncated)
    with pytest.raises(MissingPathError, match="missing.npz"):
        maps.ReachabilityMap.load(tmp_path / "missing.npz")
    with np.load(path) as f:
        arrays = {k: f[k] for k in f.files}
    np.savez(tmp_path / "short.npz", **{**arrays, "residual": arrays["residual"][:-1]})
    with pytest.raises(CorruptStateError, match="checksum mismatch"):
        maps.ReachabilityMap.load(tmp_path / "short.npz")
    np.savez(tmp_path / "other.npz", origin=arrays["origin"])
    with pytest.raises(CorruptStateError, match="lacks"):
        maps.ReachabilityMap.load(tmp_path / "other.npz")
    np.savez(tmp_path / "format.npz", **{**arrays, "header": np.array(str(arrays["header"]).replace("/2", "/9"))})
    with pytest.raises(CorruptStateError, match="format"):
        maps.ReachabilityMap.load(tmp_path / "format.npz")


def test_slice_is_the_nearest_layer(small_map) -> None:
    zs = small_map.grid.axes[2]
    layer = small_map.slice(zs[1] + 0.04)
    assert layer.z == pytest.approx(zs[1]) and layer.reached.shape == (3, 3)
    on_layer = np.isclose(small_map.points[:, 2], zs[1])
    assert layer.reached.sum() == small_map.reached[on_layer].sum()
    np.testing.assert_array_equal(layer.residual.ravel(), small_map.residual[on_layer])
    with pytest.raises(InvalidParameterError, match="outside"):
        small_map.slice(zs[-1] + 1.0)


def test_plot_and_page_are_written(arm, small_map, tmp_path) -> None:
    png = small_map.plot(tmp_path / "arm.png", heights=2)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    with pytest.raises(InvalidParameterError, match="quantity"):
        small_map.plot(tmp_path / "x.png", quantity="speed")
    page = small_map.page(arm.body, tmp_path / "arm.html")
    html = page.read_text()
    assert "MeshCat" in html and f"{100 * small_map.reachable_fraction:.1f} %" in html
    data = json.loads(re.search(r"^var pmp = (\{.*\});$", html, re.M).group(1).replace("<\\/", "</"))
    raw = zlib.decompress(base64.b64decode(data["commands"]))
    commands, offset = [], 0
    for n in data["sizes"]:
        commands.append(umsgpack.unpackb(raw[offset:offset + n]))
        offset += n
    (command,) = [c for c in commands if c["type"] == "set_object" and c["path"].endswith("reachability_map")]
    cloud = command["object"]["geometries"][0]["data"]["attributes"]["position"]
    positions = np.frombuffer(cloud["array"].data, dtype=np.float32).reshape(-1, 3)
    np.testing.assert_allclose(positions, small_map.points[small_map.reached], atol=1e-6)
    with pytest.raises(InvalidParameterError, match="effector"):
        small_map.page(pmp.robots.example_robot("ur5"), tmp_path / "ur5.html")


def test_workers_give_the_same_map(arm, small_map, bounds) -> None:
    m = maps.reachability(arm, "r_hand", bounds=bounds, resolution=0.2,
                          workers=2, chunk_size=5)
    for a in ("reached", "residual", "manipulability", "limit_margin"):
        np.testing.assert_array_equal(getattr(m, a), getattr(small_map, a))


def test_this_process_stands_in_for_workers_that_are_starting(arm, small_map, bounds, monkeypatch) -> None:
    from pmp_schema.maps import backends

    backends.close_process_pools()  # new processes: a second or more each before their schemas are built
    here = []

    def counted(schema: pmp.BodySchema, spec: object, points: np.ndarray) -> object:
        here.append(len(points))
        return evaluate(schema, spec, points)

    evaluate = backends.evaluate_chunk
    monkeypatch.setattr(backends, "evaluate_chunk", counted)
    m = maps.reachability(arm, "r_hand", bounds=bounds, resolution=0.2, workers=2, chunk_size=2)
    assert 0 < sum(here) <= len(m)  # some chunks (all, for a map this small) were evaluated here
    for a in ("reached", "residual", "manipulability", "limit_margin"):
        np.testing.assert_array_equal(getattr(m, a), getattr(small_map, a))


def test_a_schema_that_cannot_be_rebuilt_is_refused_for_workers(icub) -> None:
    stiff = pmp.BodySchema(icub, effectors=["r_hand"], admittance={"waist": 0.1})
    with pytest.raises(InvalidParameterError, match="recipe"):
        maps.recipe_of(stiff)
    recipe = maps.SchemaRecipe(robot="icub", effectors=("r_hand",), admittance={"waist": 0.1})
    assert maps.recipe_of(stiff, recipe) is recipe
    whole = pmp.BodySchema(pmp.robots.icub(upper_body=False), effectors=["r_hand"])
    assert maps.recipe_of(whole).upper_body is False


def test_bad_arguments_are_named(arm) -> None:
    with pytest.raises(UnknownFrameError, match="r_hnd"):
        maps.reachability(arm, "r_hnd")
    with pytest.raises(InvalidParameterError, match="resolution"):
        maps.reachability(arm, "r_hand", resolution=0.0)
    with pytest.raises(InvalidParameterError, match="bounds"):
        maps.reachability(arm, "r_hand", bounds=[(0, 1), (0, 1)])
    with pytest.raises(InvalidParameterError, match="exceeds"):
        maps.reachability(arm, "r_hand", bounds=[(0, 10), (0, 10), (0, 10)], resolution=0.01)
    with pytest.raises(InvalidParameterError, match="rotation"):
        maps.reachability(arm, "r_hand", bounds=[(0, 0), (0, 0), (0, 0)], orientation=np.ones((3, 3)))
    with pytest.raises(InvalidParameterError, match="backend"):
        maps.reachability(arm, "r_hand", backend="dask")
    with pytest.raises(InvalidParameterError, match="workers"):
        maps.reachability(arm, "r_hand", workers=0)
    with pytest.raises(InvalidParameterError, match="pair"):
        maps.reachability(arm, "r_hand", separation=(0, 0.1, 0))


def test_public_names_stay_functions_once_their_modules_load(small_map) -> None:
    import pmp_schema.maps.mapping  # noqa: F401

    assert callable(pmp.maps.reachability) and callable(maps.grid) and isinstance(maps.ReachabilityMap, type)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(0, 0.5)), min_size=3, max_size=3), st.floats(0.05, 0.3))
def test_grid_covers_its_box_at_its_resolution(box, resolution) -> None:
    bounds = [(lo, lo + width) for lo, width in box]
    g = maps.grid(bounds, resolution)
    pts = g.points()
    assert len(pts) == np.prod(g.shape)
    lo, hi = np.array(bounds).T
    assert np.all(pts >= lo - 1e-12) and np.all(pts <= hi + 1e-9)
    assert np.all(hi - pts.max(axis=0) < resolution)  # the far side is covered to within one step
    for axis in g.axes:
        assert np.allclose(np.diff(axis), resolution)
