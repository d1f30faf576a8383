"""Files: every save atomic (a failed save leaves the previous file loadable), every load trusts nothing."""

import json
import os
import stat
import subprocess
import sys
import textwrap
import zipfile

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema import maps
from pmp_schema.concepts import ConceptNetwork, Percept
from pmp_schema.errors import CorruptStateError, InvalidParameterError, InvalidTypeError, MissingPathError
from pmp_schema.files import atomic_write
from pmp_schema.maps import map_file

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def arm() -> pmp.BodySchema:
    return pmp.BodySchema(pmp.robots.example_robot("ur5"))


@pytest.fixture(scope="module")
def small_map(arm) -> maps.ReachabilityMap:
    e = arm.effectors[0]
    c = arm.forward(arm.body.neutral())[e]
    return maps.reachability(arm, e, bounds=np.stack([c - 0.1, c + 0.1], axis=1), resolution=0.1)


def _concepts() -> ConceptNetwork:
    cn = ConceptNetwork(seed=3)
    cn.teach(Percept(color=(1, 0, 0), shape="cube", size=(0.05, 1.0, 0.0)), "red cube")
    return cn


def _same_map(a: maps.ReachabilityMap, b: maps.ReachabilityMap) -> None:
    assert a.effectors == b.effectors and a.grid.shape == b.grid.shape and a.meta == b.meta
    for k in ("reached", "residual", "manipulability", "limit_margin", "points", "offsets"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))


# -- a save that fails part-way leaves the previous file ------------------------------------------------------

_FAILING_SAVE = textwrap.dedent("""
    import resource, signal, sys
    import pmp_schema as pmp
    from pmp_schema import maps
    from pmp_schema.concepts import ConceptNetwork
    kind, source, target = sys.argv[1:4]
    if kind == "concepts":
        thing = ConceptNetwork.load(source)
    else:
        thing = maps.ReachabilityMap.load(source)
        body = pmp.robots.example_robot("ur5")
    save = {"map": lambda: thing.save(target), "concepts": lambda: thing.save(target),
            "figure": lambda: thing.plot(target), "page": lambda: thing.page(body, target)}[kind]
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit raises EFBIG instead of killing
    resource.setrlimit(resource.RLIMIT_FSIZE, (512, 512))
    try:
        save()
    except OSError as exc:
        print("failed:", exc.strerror)
        sys.exit(0)
    sys.exit("the save did not fail")
""")


@pytest.mark.parametrize("kind, suffix", [("map", ".npz"), ("concepts", ".npz"), ("figure", ".png"),
                                          ("page", ".html")])
def test_a_save_cut_by_the_file_size_limit_leaves_the_previous_file_loadable(kind, suffix, small_map, arm,
                                                                             tmp_path) -> None:
    target = tmp_path / f"target{suffix}"
    if kind == "concepts":
        source = tmp_path / "other.npz"
        _concepts().save(source)
        ConceptNetwork(seed=9).save(target)  # the previous file: another network
    else:
        source = small_map.save(tmp_path / "other.npz")
        previous = maps.reachability(arm, arm.effectors[0], bounds=small_map.grid.points()[[0, -1]].T,
                                     resolution=0.2)
        {"map": lambda: previous.save(target), "figure": lambda: previous.plot(target),
         "page": lambda: previous.page(arm.body, target)}[kind]()
    before = target.read_bytes()
    p = subprocess.run([sys.executable, "-c", _FAILING_SAVE, kind, str(source), str(target)], capture_output=True,
                       text=True, timeout=300, env={**os.environ, "PYTHONPATH": ROOT})
    assert p.returncode == 0, p.stderr[-2000:]
    assert "failed: File too large" in p.stdout
    assert target.read_bytes() == before
    assert sorted(f.name for f in tmp_path.iterdir()) == sorted(["other.npz", target.name])  # no temporary left
    if kind == "map":
        _same_map(maps.ReachabilityMap.load(target), previous)
    elif kind == "concepts":
        assert ConceptNetwork.load(target).seed == 9


@pytest.mark.parametrize("durable", [True, False])
def test_a_writer_that_raises_part_way_leaves_the_previous_file(tmp_path, small_map, durable) -> None:
    target = small_map.save(tmp_path / "m.npz")
    before = target.read_bytes()

    def half_then_fail(f) -> None:
        f.write(before[: len(before) // 2])
        raise RuntimeError("the disk went away")

    with pytest.raises(RuntimeError, match="disk went away"):
        atomic_write(target, half_then_fail, durable=durable)
    assert target.read_bytes() == before and os.listdir(tmp_path) == ["m.npz"]
    _same_map(maps.ReachabilityMap.load(target), small_map)


def test_a_save_keeps_the_mode_of_the_file_it_replaces(tmp_path, small_map) -> None:
    target = small_map.save(tmp_path / "m.npz")
    os.chmod(target, 0o640)
    small_map.save(target)
    assert stat.S_IMODE(target.stat().st_mode) == 0o640


# -- where a file may go, checked before the work --------------------------------------------------------------

def _writers(small_map, arm, rollout):
    return {
        "map.save": lambda p: small_map.save(p),
        "map.plot": lambda p: small_map.plot(p),
        "map.page": lambda p: small_map.page(arm.body, p),
        "ConceptNetwork.save": lambda p: ConceptNetwork().save(p),
        "animate": lambda p: pmp.viz.animate(arm.body, rollout, path=p),
        "plot_rollout": lambda p: pmp.viz.plot_rollout(rollout, p),
    }


WRITERS = ["map.save", "map.plot", "map.page", "ConceptNetwork.save", "animate", "plot_rollout"]


@pytest.fixture(scope="module")
def rollout(arm):
    e = arm.effectors[0]
    return arm.reach({e: arm.forward(arm.body.neutral())[e] + 0.05})


@pytest.mark.parametrize("writer", WRITERS)
@pytest.mark.parametrize("where, error, message", [
    ("missing/x.out", MissingPathError, "no directory"),
    ("a_directory", InvalidParameterError, "must name a file, got the directory"),
    (".", InvalidParameterError, "must name a file, got the directory"),
    ("", InvalidTypeError, "must be a file name"),
    ("locked/x.out", InvalidParameterError, "is not writable"),
    (5, InvalidTypeError, "must be a file name"),
])
def test_a_path_that_cannot_be_written_is_refused_and_nothing_is_written(writer, where, error, message, small_map,
                                                                         arm, rollout, tmp_path, monkeypatch):
    if where == "locked/x.out" and os.geteuid() == 0:
        pytest.skip("root writes into read-only directories")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a_directory").mkdir()
    (tmp_path / "locked").mkdir(mode=0o500)
    with pytest.raises(error, match=message):
        _writers(small_map, arm, rollout)[writer](where)
    assert sorted(os.listdir(tmp_path)) == ["a_directory", "locked"] and not os.listdir("a_directory")


def test_a_page_to_a_missing_folder_is_refused_before_the_page_is_drawn(arm, rollout, tmp_path) -> None:
    # an fps far over the keyframe limit would fail while drawing: the path is refused first
    with pytest.raises(MissingPathError):
        pmp.viz.animate(arm.body, rollout, path=tmp_path / "nope" / "p.html", fps=1e9)


# -- what a load reads is validated --------------------------------------------------------------------------

def _arrays(path) -> dict:
    with np.load(path) as f:
        return {k: f[k] for k in f.files}


def _rewrite(path, header: dict, arrays: dict) -> None:
    """A map file with this header and these arrays, its checksum recomputed: only validation can refuse it."""
    text = json.dumps(header)
    body = {k: v for k, v in arrays.items() if k not in ("header", "checksum")}
    np.savez(path, header=np.array(text), checksum=np.array(map_file._checksum(text, body)), **body)


def _header(arrays: dict) -> dict:
    return json.loads(str(arrays["header"]))


CRAFTED = {
    "negative shape": (lambda h, a: h.update(shape=[-1, -1, 1]), "grid dimension"),
    "shape of two": (lambda h, a: h.update(shape=[27, 1]), "three point counts"),
    "shape of floats": (lambda h, a: h.update(shape=[3.0, 3, 3]), "grid dimension"),
    "shape over the limit": (lambda h, a: h.update(shape=[10**6, 10**6, 10**6]), "point count"),
    "shape that wraps int64": (lambda h, a: h.update(shape=[2**32, 2**32, 1]), "grid dimension"),
    "infinite resolution": (lambda h, a: h.update(resolution=float("inf")), "resolution"),
    "zero resolution": (lambda h, a: h.update(resolution=0.0), "resolution"),
    "resolution as text": (lambda h, a: h.update(resolution="0.1"), "resolution"),
    "no effectors": (lambda h, a: h.update(effectors=[]), "effectors"),
    "effector not a name": (lambda h, a: h.update(effectors=[5]), "effectors"),
    "meta not a mapping": (lambda h, a: h.update(meta=[1]), "meta"),
    "NaN origin": (lambda h, a: a.update(origin=np.array([np.nan, 0.0, 0.0])), "origin"),
    "origin of two": (lambda h, a: a.update(origin=np.zeros(2)), "origin"),
    "NaN residual": (lambda h, a: a["residual"].__setitem__(0, np.nan), "residual"),
    "negative residual": (lambda h, a: a["residual"].__setitem__(0, -1.0), "residual"),
    "infinite manipulability": (lambda h, a: a["manipulability"].__setitem__(0, np.inf), "manipulability"),
    "limit margin over one half": (lambda h, a: a["limit_margin"].__setitem__(0, 0.9), "limit_margin"),
    "reached as floats": (lambda h, a: a.update(reached=a["reached"].astype(float)), "reached"),
    "residual too short": (lambda h, a: a.update(residual=a["residual"][:-1]), "residual"),
    "offsets of another pair": (lambda h, a: a.update(offsets=np.zeros((2, 3))), "offsets"),
    "offsets as text": (lambda h, a: a.update(offsets=np.array(["a", "b", "c"])), "offsets"),
}


@pytest.mark.parametrize("case", sorted(CRAFTED))
def test_a_crafted_map_with_a_valid_checksum_is_refused(case, small_map, tmp_path) -> None:
    arrays = _arrays(small_map.save(tmp_path / "good.npz"))
    header = _header(arrays)
    edit, message = CRAFTED[case]
    edit(header, arrays)
    _rewrite(tmp_path / "bad.npz", header, arrays)
    with pytest.raises(CorruptStateError, match=message):
        maps.ReachabilityMap.load(tmp_path / "bad.npz")


def test_the_unedited_rewrite_loads(small_map, tmp_path) -> None:
    """The crafted files above differ from a loadable one only by their edit."""
    arrays = _arrays(small_map.save(tmp_path / "good.npz"))
    _rewrite(tmp_path / "same.npz", _header(arrays), arrays)
    _same_map(maps.ReachabilityMap.load(tmp_path / "same.npz"), small_map)


@pytest.mark.parametrize("damage, message", [
    ("edited array", "checksum mismatch"),
    ("no checksum", "lacks"),
    ("version 1", "format"),
    ("header not JSON", "unreadable map header"),
    ("zip bomb", "would unpack"),
    ("not a zip", "cannot read"),
    ("empty", "cannot read"),
])
def test_damaged_map_files_are_refused(damage, message, small_map, tmp_path) -> None:
    good = small_map.save(tmp_path / "good.npz")
    arrays = _arrays(good)
    bad = tmp_path / "bad.npz"
    if damage == "edited array":
        arrays["residual"][0] += 1e-3
        np.savez(bad, **arrays)
    elif damage == "no checksum":
        np.savez(bad, **{k: v for k, v in arrays.items() if k != "checksum"})
    elif damage == "version 1":
        np.savez(bad, **{**arrays, "header": np.array(str(arrays["header"]).replace("map/2", "map/1"))})
    elif damage == "header not JSON":
        np.savez(bad, **{**arrays, "header": np.array("{not json")})
    elif damage == "zip bomb":
        with zipfile.ZipFile(bad, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.writestr("header.npy", b"\0" * (map_file.MAX_BYTES + 1))
    elif damage == "not a zip":
        bad.write_bytes(b"PK\x03\x04 not really a zip archive")
    else:
        bad.write_bytes(b"")
    with pytest.raises(CorruptStateError, match=message):
        maps.ReachabilityMap.load(bad)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(bit=st.integers(min_value=0))
def test_a_single_bit_flip_of_a_map_file_loads_the_same_map_or_is_corrupt(small_map, tmp_path, bit) -> None:
    data = bytearray(small_map.save(tmp_path / "good.npz").read_bytes())
    bit %= 8 * len(data)
    data[bit // 8] ^= 1 << (bit % 8)
    (tmp_path / "flip.npz").write_bytes(bytes(data))
    try:
        back = maps.ReachabilityMap.load(tmp_path / "flip.npz")
    except CorruptStateError:
        return
    _same_map(back, small_map)  # a flip in what nothing reads (a zip timestamp): the very same map


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(bit=st.integers(min_value=0))
def test_a_single_bit_flip_of_a_concept_state_loads_the_same_state_or_is_corrupt(tmp_path, bit) -> None:
    path = tmp_path / "cn.npz"
    if not path.exists():
        _concepts().save(path)
    data = bytearray(path.read_bytes())
    bit %= 8 * len(data)
    data[bit // 8] ^= 1 << (bit % 8)
    (tmp_path / "flip.npz").write_bytes(bytes(data))
    try:
        back = ConceptNetwork.load(tmp_path / "flip.npz")
    except CorruptStateError:
        return
    original = ConceptNetwork.load(path)
    for m in original.maps:
        np.testing.assert_array_equal(back.maps[m].weights, original.maps[m].weights)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(reached=st.lists(st.booleans(), min_size=8, max_size=8),
       residual=st.lists(st.floats(0.0, 10.0), min_size=8, max_size=8),
       margin=st.lists(st.one_of(st.just(float("nan")), st.floats(-1.0, 0.5)), min_size=8, max_size=8),
       origin=st.tuples(*[st.floats(-5.0, 5.0)] * 3), resolution=st.floats(1e-3, 1.0),
       meta=st.dictionaries(st.text(max_size=5), st.one_of(st.integers(), st.text(max_size=5), st.none()),
                            max_size=3))
def test_any_map_saved_loads_back_equal(tmp_path, reached, residual, margin, origin, resolution, meta) -> None:
    grid = maps.grids.Grid(np.array(origin), resolution, (2, 2, 2))
    m = maps.ReachabilityMap(grid, ("hand",), np.zeros((1, 3)), np.array(reached), np.array(residual),
                             np.array(residual) * 0.1, np.array(margin), meta)
    back = maps.ReachabilityMap.load(m.save(tmp_path / "m"))
    _same_map(back, m)
    np.testing.assert_array_equal(back.grid.origin, m.grid.origin)
    assert back.grid.resolution == m.grid.resolution


def test_a_screenshot_that_fails_leaves_the_previous_image(small_map, arm, tmp_path) -> None:
    from pmp_schema.errors import BrowserError

    try:
        pmp.viz.browser.find_chromium()
    except BrowserError as exc:
        pytest.skip(str(exc))
    page = small_map.page(arm.body, tmp_path / "map.html")
    shot = pmp.viz.browser.screenshot(page, tmp_path / "shot.png", size=(320, 240), virtual_time_ms=500)
    before = shot.read_bytes()
    with pytest.raises(BrowserError, match="within"):  # killed before it wrote anything whole
        pmp.viz.browser.screenshot(page, shot, size=(320, 240), timeout=0.05)
    assert shot.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["map.html", "shot.png"]  # no temporary left
