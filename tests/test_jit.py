"""The kernels' two paths and their cache: the plain Python path against the compiled one, the folder, the messages.

The suite runs the compiled kernels (conftest: ``PMP_SCHEMA_KERNELS=compiled``); ``uncompiled()``
runs the same plans through the kernels' Python functions, which serve the first calls on a fresh
installation. The two agree to 1e-12 (bit for bit on the machines measured).
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import pmp_schema as pmp
from pmp_schema import jit
from pmp_schema.jit import cache, kernel
from pmp_schema.jit.kinds import kinds, numba_types

ROOT = Path(__file__).resolve().parents[1]
TOLERANCE = 1e-12  # m, rad, N m, N: the Python path's answers against the compiled path's


def _assert_same(a: object, b: object, path: str = "") -> None:
    """Recursive comparison of two answers: arrays and floats to TOLERANCE, everything else equal."""
    if isinstance(a, np.ndarray) or isinstance(a, float):
        np.testing.assert_allclose(a, b, rtol=0, atol=TOLERANCE, err_msg=path)
    elif dataclasses.is_dataclass(a) and not isinstance(a, type):
        for f in dataclasses.fields(a):
            _assert_same(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}")
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _assert_same(a[k], b[k], f"{path}[{k!r}]")
    elif isinstance(a, list | tuple):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _assert_same(x, y, f"{path}[{i}]")
    else:
        assert a == b, path


def _rollout(r: pmp.Rollout) -> dict:
    return {"t": r.t, "q": r.q, "x": dict(r.x), "tau": r.tau, "force": dict(r.force), "reached": r.reached,
            "error": dict(r.error)}


def _batch(b: object) -> dict:
    return {"q": b.q_final, "reached": b.reached, "residual": b.residual, "margin": b.limit_margin}


def _map(m: object) -> dict:
    return {k: getattr(m, k) for k in ("reached", "residual", "manipulability", "limit_margin")}


REACHABLE, FAR = [-0.30, 0.12, -0.02], [0.5, 0.5, 0.5]
WALL = pmp.fields.Obstacle.sphere([-0.27, 0.15, 0.0], 0.03)
CASES = {
    "covert reach": (lambda s: _rollout(s.reach({"r_hand": REACHABLE}))),
    "covert reach out of reach (retries)": (lambda s: _rollout(s.reach({"r_hand": FAR}))),
    "covert reach with a wrist pose (poses in the compiled loop)": (lambda s: _rollout(s.reach(
        {"r_hand": REACHABLE}, fields=[pmp.fields.Orientation("r_hand", axis=[0, 0, 1], direction=[0, -1, 0])]))),
    "bimanual reach": (lambda s: _rollout(s.reach({"r_hand": REACHABLE, "l_hand": [-0.28, -0.16, 0.05]}))),
    "overt reach": (lambda s: _rollout(s.reach({"r_hand": REACHABLE}, mode="overt"))),
    "overt reach round an obstacle (Python loop)": (
        lambda s: _rollout(s.reach({"r_hand": REACHABLE}, mode="overt", fields=[WALL]))),
    "batch": (lambda s: _batch(s.reach_many(
        {"r_hand": np.array([REACHABLE, FAR, [-0.25, 0.15, 0.05]]),
         "l_hand": np.array([[-0.28, -0.16, 0.05], [-0.3, -0.1, 0.0], FAR])}))),
    "map chunk": (lambda s: _map(pmp.maps.reachability(s, "r_hand", bounds=((-0.36, -0.2), (0.04, 0.2), (-0.08, 0.08)),
                                                       resolution=0.08))),
}


@pytest.mark.parametrize("case", list(CASES))
def test_the_python_path_answers_as_the_compiled_one(icub_schema, case) -> None:
    compiled = CASES[case](icub_schema)
    with jit.uncompiled():
        python = CASES[case](icub_schema)
    _assert_same(python, compiled, case)


def test_a_perception_in_python_equals_the_compiled_one() -> None:
    from pmp_schema.concepts import ConceptNetwork, Percept, size_from_extents

    def perceive() -> object:
        cn = ConceptNetwork(seed=0)
        rng = np.random.default_rng(0)
        for i in range(8):
            cn.teach(Percept(color=tuple(rng.choice([0.0, 0.5, 1.0], 3)), shape=f"s{i % 3}",
                             size=size_from_extents((0.03 * (1 + i % 3), 0.04, 0.05))), ["w" + "abcdefgh"[i]])
        return cn.perceive(Percept(color=(0.5, 0.5, 0.0), shape="s1", size=size_from_extents((0.06, 0.04, 0.05))),
                           learn=False)

    compiled = perceive()
    with jit.uncompiled():
        python = perceive()
    _assert_same(vars(python), vars(compiled))


@kernel(inline=True)
def _inner(x: float) -> float:  # pragma: no cover - compiled, or counted through a stand-in
    return 2.0 * x


@kernel
def _outer(x: float) -> float:  # pragma: no cover
    return _inner(x) + 1.0


def test_a_kernel_called_in_python_runs_its_callees_in_python(monkeypatch) -> None:
    assert _outer(1.5) == 4.0  # compiled: numba types and inlines the Kernel it calls
    assert _outer.fast is not None
    calls = []

    def counted(x: float) -> float:
        calls.append(x)
        return 2.0 * x

    monkeypatch.setattr(_inner, "py_func", counted)
    assert _outer(1.5) == 4.0 and calls == []  # the compiled code does not come back to Python
    with jit.uncompiled():
        assert _outer(1.5) == 4.0
    assert calls == [1.5]  # the whole chain ran in Python


arrays = hnp.arrays(st.sampled_from([np.float64, np.int64, np.bool_, np.uint64]),
                    hnp.array_shapes(min_dims=0, max_dims=3, min_side=1, max_side=3))


@st.composite
def arguments(draw: st.DrawFn) -> object:
    a = draw(arrays)
    if a.ndim >= 2 and draw(st.booleans()):
        a = np.asfortranarray(a)
    if a.ndim >= 1 and a.shape[-1] > 1 and draw(st.booleans()):
        a = a[..., ::2]  # neither C nor F
    if draw(st.booleans()):
        a.setflags(write=False)
    return a


scalars = st.one_of(st.booleans(), st.integers(-5, 5), st.floats(allow_nan=False), st.just(np.float64(1.5)),
                    st.just(np.int64(3)), st.just(None))
values = st.recursive(st.one_of(arguments(), scalars), lambda inner: st.tuples(inner, inner), max_leaves=4)


@settings(max_examples=80, deadline=None)
@given(st.lists(values, min_size=1, max_size=4))
def test_the_kinds_give_the_types_numba_gives_the_arguments(args) -> None:
    assert numba_types(kinds(tuple(args))) == tuple(numba.typeof(a) for a in args)


@kernel
def _wave(a: np.ndarray, w: float) -> np.ndarray:  # pragma: no cover - compiled, or built ahead of time
    out = np.empty_like(a)
    for i in range(a.shape[0]):
        out[i] = np.sin(w * a[i]) * a[i] ** 3 - np.sqrt(abs(a[i])) / (1.0 + w * w)
    return out


@pytest.fixture(scope="module")
def wave_built(tmp_path_factory) -> object:
    """``_wave`` for a writable C-ordered float array and a float, built into an extension (about 5 s)."""
    from pmp_schema.jit import aot

    found = kinds((np.zeros(3), 1.0))
    path = tmp_path_factory.mktemp("aot") / f"wave{aot.SUFFIX}"
    aot.build(_wave.dispatcher, numba_types(found), "wave", path)
    return found, aot.load("wave", path)


@settings(max_examples=40, deadline=None)
@given(hnp.arrays(np.float64, st.integers(0, 9), elements=st.floats(-1e3, 1e3)), st.floats(-10, 10))
def test_an_extension_built_ahead_of_time_answers_as_the_dispatcher_bit_for_bit(wave_built, a, w) -> None:
    _, built = wave_built
    np.testing.assert_array_equal(built(a, w), _wave.dispatcher(a, w))


def _counted_wave(wave_built) -> tuple[jit.Kernel, list]:
    """A new kernel of ``_wave`` served by the built extension, and the list of the extension's calls."""
    found, built = wave_built
    calls = []

    def counted(*args: object) -> np.ndarray:
        calls.append(args)
        return built(*args)

    wave = jit.Kernel(_wave.py_func, {})
    wave.aot[found] = counted
    return wave, calls


def test_a_kernel_calls_its_extension_only_with_the_kinds_it_was_built_for(wave_built) -> None:
    wave, calls = _counted_wave(wave_built)
    a = np.linspace(-2.0, 3.0, 8)
    np.testing.assert_array_equal(wave(a, 0.7), _wave.dispatcher(a, 0.7))
    assert len(calls) == 1 and wave.fast is None  # served by the extension, numba's dispatcher not loaded
    for other in (a[::2], a.astype(np.float32), np.array(a, copy=True).reshape(2, 4)[:, 0]):
        expected = _wave.py_func(other, 0.7)  # an extension would read a view's items at the wrong places
        np.testing.assert_allclose(wave(other, 0.7), expected, rtol=1e-6)
    assert len(calls) == 1  # other kinds went to numba's dispatcher (this suite's "compiled" mode)
    assert wave(a, 1) is not None and len(calls) == 1  # an int for the float: another kind too


def test_an_extension_that_does_not_load_is_named_and_left_to_numbas_cache(tmp_path, monkeypatch) -> None:
    from pmp_schema.jit import aot, background

    monkeypatch.setattr(background, "_folder", tmp_path)
    (background.queue() / f"broken{aot.SUFFIX}").write_bytes(b"not an extension")
    wave = jit.Kernel(_wave.py_func, {})
    with pytest.warns(RuntimeWarning, match=f"cannot load .*broken{aot.SUFFIX}.*numba's cache"):
        assert not background.load_built("broken", wave, kinds((np.zeros(3), 1.0)))
    assert wave.aot == {} and not background.load_built("broken", wave, kinds((np.zeros(3), 1.0)))  # once


def test_an_unwritable_cache_folder_is_named_and_replaced(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(numba.config, "CACHE_DIR", numba.config.CACHE_DIR)  # restored after the test
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    monkeypatch.setenv(cache.CACHE_ENV, str(blocker / "kernels"))
    with pytest.warns(cache.KernelCacheWarning, match="cannot write its compiled-kernel cache") as seen:
        folder = cache.choose_folder()
    message = str(seen[0].message)
    assert str(blocker / "kernels") in message and cache.CACHE_ENV in message
    assert folder != blocker / "kernels" and cache.writable(folder) is None
    assert os.environ[cache.CACHE_ENV] == str(folder) == numba.config.CACHE_DIR  # numba and child processes
    shutil.rmtree(folder)


def test_a_change_to_any_kernel_module_or_what_it_imports_starts_a_new_cache_folder(tmp_path, monkeypatch) -> None:
    package = tmp_path / "pmp_schema"
    shutil.copytree(ROOT / "pmp_schema", package, ignore=shutil.ignore_patterns("__pycache__"))

    def version() -> str:
        monkeypatch.setattr(cache, "PACKAGE", package)
        monkeypatch.setattr(cache, "_version", [])
        return cache.sources_version()

    first = version()
    assert re.fullmatch(r"src-[0-9a-f]{12}", first) and version() == first  # the same sources, the same folder
    (package / "reasoning" / "agent.py").write_text("# no kernel reads this module\n", encoding="utf-8")
    assert version() == first
    settings = package / "network" / "settings.py"  # no kernel of its own; the compiled loop imports it
    settings.write_text(settings.read_text(encoding="utf-8") + "\n# changed\n", encoding="utf-8")
    second = version()
    assert second != first
    kernels = package / "network" / "engine" / "kernels.py"
    kernels.write_text(kernels.read_text(encoding="utf-8").replace("1e-6", "2e-6"), encoding="utf-8")
    assert version() not in (first, second)


def test_a_started_process_keeps_the_folder_it_is_given(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(numba.config, "CACHE_DIR", numba.config.CACHE_DIR)  # restored after the test
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path))
    folder = cache.choose_folder()
    assert folder == tmp_path / cache.sources_version()
    assert cache.choose_folder() == folder  # a child process reads the folder its parent chose, and keeps it


def test_a_kernel_pickles_as_the_function_it_is() -> None:
    import pickle

    from pmp_schema.network.engine import kernels

    assert pickle.loads(pickle.dumps(kernels.distance)) is kernels.distance


def test_an_unknown_mode_is_refused(monkeypatch) -> None:
    monkeypatch.setenv(jit.MODE_ENV, "fast")
    with pytest.raises(pmp.errors.InvalidParameterError, match="fast"):
        jit.mode()


FIRST_USE = textwrap.dedent("""
    import sys
    from pmp_schema import jit
    from pmp_schema.network.engine import kernels
    first = kernels.distance(3.0, 4.0, 12.0)  # the Python path: nothing is compiled yet
    assert kernels.distance.fast is None and not kernels.distance.aot
    assert jit.wait(timeout=300), "the background compiler did not finish"
    assert kernels.distance.aot and "numba" not in sys.modules  # its extension, loaded without numba
    later = kernels.distance(3.0, 4.0, 12.0)
    from pmp_schema.jit import handover
    assert handover._scheduled and kernels.distance.fast is None  # numba's dispatch comes later
    assert not jit.status().handed_over
    assert handover.hand_over([kernels.distance]) == 1 and kernels.distance.fast is not None
    assert jit.status().handed_over
    assert kernels.distance(3.0, 4.0, 12.0) == later and "numba" in sys.modules
    print(jit.cache_folder(), first, later)
""")


def _files(root: Path) -> set[Path]:
    return {p.relative_to(root) for p in root.rglob("*")}


def test_a_read_only_installation_compiles_into_the_user_cache_folder(tmp_path) -> None:
    site = tmp_path / "site"
    shutil.copytree(ROOT / "pmp_schema", site / "pmp_schema", ignore=shutil.ignore_patterns("__pycache__"))
    for p in [site, *site.rglob("*")]:
        p.chmod(p.stat().st_mode & ~0o222)  # read-only for anyone but root; the listing below checks root too
    before = _files(site)
    env = {k: v for k, v in os.environ.items() if k not in (cache.CACHE_ENV, jit.MODE_ENV)}
    env.update(PYTHONPATH=str(site), XDG_CACHE_HOME=str(tmp_path / "xdg"), HOME=str(tmp_path / "home"),
               PYTHONDONTWRITEBYTECODE="1")
    try:
        out = subprocess.run([sys.executable, "-c", FIRST_USE], env=env, capture_output=True, text=True, timeout=600,
                             check=False)
        assert out.returncode == 0, out.stderr
        folder, first, later = out.stdout.split()
        expected = Path(cache.user_folder().as_posix().replace(str(Path.home() / ".cache"), str(tmp_path / "xdg")))
        assert Path(folder) == expected / cache.sources_version()
        assert float(first) == float(later) == 13.0
        assert list(Path(folder).rglob("*.nbi")), "numba wrote no index into the user cache folder"
        assert list(Path(folder).rglob("*.so")), "no extension was built into the user cache folder"
        assert _files(site) == before  # nothing was written into the installation
    finally:
        for p in [site, *site.rglob("*")]:
            p.chmod(p.stat().st_mode | 0o200)


def test_the_local_map_processes_use_this_cache_folder(icub_schema) -> None:
    from pmp_schema.maps.backends import _process_pool
    from pmp_schema.maps.recipe import recipe_of

    pool = _process_pool(recipe_of(icub_schema), 1)
    assert pool.apply(jit.cache_folder) == jit.cache_folder()


FIRST_CALLS = textwrap.dedent("""
    import json, sys
    import numpy as np
    import pmp_schema as pmp
    from pmp_schema import jit
    from pmp_schema.jit import background

    def probe():  # in a Ray worker: a kernel, then what served it
        from pmp_schema.network.engine import kernels
        kernels.distance(3.0, 4.0, 12.0)
        jit.wait(timeout=900)
        return jit.status()

    backend = sys.argv[1]
    schema = pmp.BodySchema(pmp.robots.icub(), effectors=["r_hand"])
    m = pmp.maps.reachability(schema, "r_hand", bounds=((-0.36, -0.2), (0.04, 0.2), (-0.08, 0.08)),
                              resolution=0.08, backend=backend, workers=2 if backend == "local" else 1)
    batch = schema.reach_many(np.array([[-0.30, 0.12, -0.02], [0.5, 0.5, 0.5], [-0.25, 0.15, 0.05]]))
    assert jit.wait(timeout=900), "the compiled kernels were not loaded"
    if backend == "ray":
        import ray
        worker = ray.get(ray.remote(probe).remote())
        ray.shutdown()
    else:
        from pmp_schema.maps.backends import _process_pools
        pool = next(iter(_process_pools.values()))  # the probe's steps, in one worker (no function of a script's)
        p = "__import__('pmp_schema.network.engine.kernels')"
        worker = pool.apply(eval, (f"[{p}.network.engine.kernels.distance(3.0, 4.0, 12.0), {p}.jit.wait(900), "
                                   f"{p}.jit.status()][-1]",))
    print(json.dumps({"map": m.residual.tolist(), "reached": m.reached.tolist(), "batch": batch.residual.tolist(),
                      "spawns": background._state["started"], "here": jit.status(), "worker": worker}))
""")


def _until_compiled(folder: Path, timeout: float = 900.0) -> None:
    """Wait until the background compiler marked every request of ``folder``'s queue and stopped."""
    import fcntl
    import time

    queue, end = folder / "pmp_schema-requests", time.monotonic() + timeout
    while time.monotonic() < end:
        open_requests = [p for p in queue.glob("*.json") if not p.with_suffix(".done").exists()
                         and not p.with_suffix(".failed").exists()]
        with open(queue / "compiler.lock", "a") as fh:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                busy = True
            else:
                busy = False
                fcntl.flock(fh, fcntl.LOCK_UN)
        if not open_requests and not busy:
            return
        time.sleep(0.5)
    raise AssertionError(f"the background compiler did not finish {folder} in {timeout} s")


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["local", "ray"])
def test_a_filled_cache_serves_a_new_process_and_its_map_workers_without_compiling(tmp_path, backend) -> None:
    if backend == "ray":
        pytest.importorskip("ray", reason="Ray is not installed: pip install 'pmp_schema[cluster]'")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), PMP_SCHEMA_KERNELS="auto",
               PYTHONPATH=os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p))

    def run(mode: str = "auto") -> dict:
        out = subprocess.run([sys.executable, "-c", FIRST_CALLS, backend], env=dict(env, PMP_SCHEMA_KERNELS=mode),
                             capture_output=True, text=True, timeout=1800, check=False)
        assert out.returncode == 0, out.stderr
        return json.loads(out.stdout.splitlines()[-1])

    first = run()  # an empty cache: compiled in the background while the Python path answers
    assert first["spawns"] >= 1  # one, unless a request came after it had finished
    _until_compiled(tmp_path / "cache" / cache.sources_version())  # what the workers asked for too (not waited for)
    before = {p: p.stat().st_mtime_ns for p in (tmp_path / "cache").rglob("*") if p.is_file()}
    assert any(p.suffix == ".nbc" for p in before) and any(p.suffix == ".so" for p in before)
    again = run()  # a filled cache: the new process and its new workers load it
    after = {p: p.stat().st_mtime_ns for p in (tmp_path / "cache").rglob("*") if p.is_file()}
    assert after == before  # nobody compiled (numba saves what it compiles) nor asked for a compile
    assert again["spawns"] == 0
    for where in ("here", "worker"):  # the extensions served, from this folder, numba never imported
        folder, built, loaded, pending, numba, handed = again[where]
        assert folder == str(tmp_path / "cache" / cache.sources_version())  # this version's subfolder
        assert built >= 1 and pending == 0, where
        # numba's dispatchers load only when a process has run for handover.DELAY s (a loaded machine, Ray's
        # start): then from the cache, which nobody wrote to (after == before above)
        assert handed or (loaded == 0 and not numba), where
    compiled = run("compiled")  # numba's dispatchers, loaded from its cache: the reference
    for key in ("map", "batch"):
        np.testing.assert_allclose(again[key], compiled[key], rtol=0, atol=TOLERANCE, err_msg=key)
        np.testing.assert_allclose(first[key], compiled[key], rtol=0, atol=TOLERANCE, err_msg=key)
    assert again["reached"] == first["reached"] == compiled["reached"]


def test_a_direct_call_enters_the_compiled_code_and_answers_as_the_kernel(monkeypatch) -> None:
    call = jit.DirectCall(_outer)
    assert call(1.5) == _outer(1.5) == 4.0 and call.direct  # entered directly after its first compiled call
    assert call(2.5) == _outer.dispatcher(2.5) == 6.0
    calls = []

    def counted(x: float) -> float:
        calls.append(x)
        return 2.0 * x

    monkeypatch.setattr(_inner, "py_func", counted)
    assert call(1.5) == 4.0 and calls == []  # the compiled code, inlined callee and all
    with jit.uncompiled():
        assert call(1.5) == 4.0
    assert calls == [1.5]  # inside uncompiled(): the Python path, as the kernel's own call


def test_a_direct_call_enters_an_extension_built_ahead_of_time(wave_built) -> None:
    wave, calls = _counted_wave(wave_built)
    call, a = jit.DirectCall(wave), np.linspace(-2.0, 3.0, 8)
    for w in (0.7, 1.3, -2.0):
        np.testing.assert_array_equal(call(a, w), _wave.dispatcher(a, w))
    assert call.direct and len(calls) == 3 and wave.fast is None  # the extension's own function, no dispatcher
    assert wave.entry((a[::2], 0.7)) is None  # no entry for kinds it was not built for
