"""Entry points driven with arbitrary values: only PmpError escapes, and every result is sound.

reach_many, maps.reachability, PushingNetwork.identify, Agent(..., tools=), viz.Viewer and the
command line's map and check. Every address tried is a loopback one.
"""

import math
import socket

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema import batch, cli, maps
from pmp_schema.errors import PmpError
from pmp_schema.reasoning import Agent
from pmp_schema.world import Tabletop

SETTINGS = settings(max_examples=40, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
any_float = st.floats(allow_nan=True, allow_infinity=True)
junk = st.one_of(st.none(), st.booleans(), st.text(max_size=4), st.integers(-10, 10), any_float,
                 st.lists(st.integers(), max_size=3), st.dictionaries(st.text(max_size=2), st.integers(), max_size=2))


@pytest.fixture(scope="module")
def arm() -> pmp.BodySchema:
    return pmp.BodySchema(pmp.robots.example_robot("ur5"))


@pytest.fixture(scope="module")
def hand(arm) -> np.ndarray:
    return arm.forward(arm.body.neutral())[arm.effectors[0]]


# -- reach_many -------------------------------------------------------------------------------------------

def _rows(hand):
    near = st.lists(st.tuples(*[st.floats(-0.3, 0.3)] * 3), min_size=1, max_size=6).map(lambda d: hand + np.array(d))
    odd = st.one_of(
        st.lists(st.tuples(any_float, any_float, any_float), min_size=1, max_size=3).map(np.array),
        st.lists(st.floats(-1, 1), max_size=4).map(np.array),  # (N,) not (N, 3)
        st.just(np.zeros((0, 3))), st.just(np.array([[0.1 + 1j, 0.0, 0.3]])), junk)
    return st.one_of(near, odd)


@SETTINGS
@given(data=st.data())
def test_reach_many_raises_only_pmp_errors_and_its_batches_are_sound(arm, hand, data) -> None:
    targets = data.draw(_rows(hand))
    duration = data.draw(st.one_of(st.floats(1e-3, 2.0), st.sampled_from([0.0, -1.0, math.nan, 1e9]), junk))
    mode = data.draw(st.sampled_from(["covert", "overt", "paper", "fast", 3]))
    e = arm.effectors[0]
    try:
        b = batch.reach_many(arm, {e: targets}, duration=duration, mode=mode)
    except PmpError as exc:
        event(f"refused: {type(exc).__name__}")
        return
    event("reached" if b.reached.all() else "a batch")
    n = len(np.asarray(targets))
    assert len(b) == n and b.q_final.shape == (n, arm.body.nq)
    assert np.all(b.q_final >= arm.body.lower - 1e-9) and np.all(b.q_final <= arm.body.upper + 1e-9)
    assert np.all(np.isfinite(b.error[e])) and np.all(b.error[e] >= 0)
    assert np.all(b.residual[b.reached] <= 1e-3)  # reached means within the tolerance (1 mm)
    assert np.all(b.attempts >= 1)


# -- maps.reachability ------------------------------------------------------------------------------------

@SETTINGS
@given(data=st.data())
def test_reachability_raises_only_pmp_errors_and_its_maps_fit_their_grids(arm, hand, data) -> None:
    half = data.draw(st.floats(0.0, 0.15))
    box = st.lists(st.floats(-1, 1), min_size=6, max_size=6).map(lambda v: np.reshape(v, (3, 2)))
    bounds = data.draw(st.one_of(st.just(np.stack([hand - half, hand + half], axis=1)), box, junk))
    resolution = data.draw(st.one_of(st.floats(0.06, 0.5), st.floats(1e-300, 1e-3),
                                     st.sampled_from([0.0, -0.1, math.inf, math.nan, True]), junk))
    workers = data.draw(st.one_of(st.none(), st.just(1), st.integers(-2, 10**6), junk))
    backend = data.draw(st.sampled_from(["local", "local", "cloud", None]))
    effector = data.draw(st.sampled_from([arm.effectors[0], "no_hand", (arm.effectors[0],) * 2, 5]))
    try:
        m = maps.reachability(arm, effector, bounds=bounds, resolution=resolution, workers=workers, backend=backend,
                              progress=False)
    except PmpError as exc:
        event(f"refused: {type(exc).__name__}")
        return
    event("a map")
    assert len(m) == math.prod(m.grid.shape) <= maps.grids.MAX_POINTS
    assert m.points.shape == (len(m), 3) and m.reached.dtype == bool
    assert np.all(np.isfinite(m.residual)) and np.all(m.residual[m.reached] <= 1e-3)


# -- PushingNetwork.identify -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def pushing(learnt):
    return learnt[1]


@SETTINGS
@given(displacement=st.one_of(st.floats(0.0, 0.2), any_float, junk),
       among=st.one_of(st.none(), st.lists(st.one_of(
           st.builds(pmp.concepts.Percept, color=st.tuples(*[st.floats(0, 1)] * 3),
                     shape=st.sampled_from(["cube", "cylinder", "body", "torus"])), junk), max_size=3), junk))
def test_identify_raises_only_pmp_errors_and_ranks_probabilities(pushing, displacement, among) -> None:
    try:
        ranked = pushing.identify(displacement, among)
    except PmpError as exc:
        event(f"refused: {type(exc).__name__}")
        return
    event("ranked")
    probs = [r.probability for r in ranked]
    assert probs == sorted(probs, reverse=True)
    assert all(0.0 <= p <= 1.0 for p in probs) and math.isclose(sum(probs), 1.0, abs_tol=1e-9)


# -- Agent(..., tools=) ----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def table() -> Tabletop:
    return Tabletop([pmp.world.catalog("cube", position=(-0.3, 0.0))])


@SETTINGS
@given(tools=st.one_of(st.none(), junk, st.dictionaries(
    st.one_of(st.sampled_from(["stick", "rake", ""]), st.integers(0, 3)),
    st.one_of(st.just("stick"), st.none(), st.integers(), st.just(pmp.robots.tool("stick"))), max_size=3)))
def test_agent_tools_are_a_mapping_of_names_to_tools_or_a_named_error(icub_schema, learnt, table, tools) -> None:
    concepts, net = learnt
    try:
        agent = Agent(icub_schema, concepts, net, table, tools=tools)
    except PmpError as exc:
        assert "tool" in str(exc)
        event("refused")
        return
    event("an agent")
    assert agent.tools == dict(tools or {})
    assert all(isinstance(k, str) and k and isinstance(v, pmp.robots.Tool) for k, v in agent.tools.items())


# -- viz.Viewer ----------------------------------------------------------------------------------------------

def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]  # free once closed: nothing listens there


@settings(max_examples=25, deadline=None)
@given(url=st.one_of(st.text(max_size=12), st.integers(), st.none().map(lambda _: f"tcp://127.0.0.1:{_closed_port()}"),
                     st.integers(-5, 70000).map(lambda p: f"tcp://127.0.0.1:{p}"), st.just("tcp://[::1]:1")),
       timeout=st.one_of(st.floats(0.05, 0.3), st.sampled_from([0.0, -1.0, math.inf, math.nan, 1e9]), junk))
def test_viewer_at_any_address_connects_or_names_what_is_wrong(url, timeout) -> None:
    try:
        v = pmp.viz.Viewer(zmq_url=url, timeout=timeout)
    except PmpError as exc:
        event(f"refused: {type(exc).__name__}")
        return
    try:  # a meshcat server did answer at that loopback address
        assert v.url().startswith("http") and v.server is None
    finally:
        v.close()


# -- the command line: map and check ---------------------------------------------------------------------

def _run_cli(argv, capsys) -> tuple[int, str]:
    try:
        code = cli.main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    return code, capsys.readouterr().err


@settings(max_examples=20, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(resolution=st.sampled_from(["0.1", "0.25", "1e-9", "0", "-1", "nan", "inf", "x"]),
       bounds=st.one_of(st.none(), st.lists(st.sampled_from(["-0.1", "0", "0.1", "0.2", "nan", "a"]), min_size=6,
                                            max_size=6)),
       workers=st.sampled_from([None, "1", "0", "-3", "two", "100000"]),
       effector=st.sampled_from([None, "tool0", "nope"]),
       out=st.sampled_from(["maps", "", "a_file", "a_file/sub"]))
def test_cli_map_exits_with_a_line_never_a_traceback(tmp_path_factory, capsys, resolution, bounds, workers, effector,
                                                      out) -> None:
    where = tmp_path_factory.mktemp("cli")
    (where / "a_file").write_text("not a directory")
    argv = ["map", "--robot", "ur5", "--resolution", resolution, "--out", str(where / out) if out else ""]
    argv += ["--bounds", *bounds] if bounds is not None else ["--bounds", "0.3", "0.4", "0", "0.1", "0.3", "0.4"]
    argv += ["--workers", workers] if workers is not None else []
    argv += ["--effector", effector] if effector is not None else []
    code, err = _run_cli(argv, capsys)
    event(f"exit {code}")
    assert code in (0, 2), err
    if code == 0:
        written = sorted(p.suffix for p in (where / out).iterdir())
        assert written == [".html", ".npz", ".png"]
    else:
        assert "error:" in err and "Traceback" not in err
        assert not (where / "maps").exists()  # nothing made before the error


URDF_TEXTS = st.one_of(
    st.text(max_size=40),
    st.just('<robot name="r"><link name="a"/></robot>'),  # no joint at all
    st.just('<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/>'
            '<child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
            '</robot>'),
    st.just('<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/>'
            '<child link="b"/><axis xyz="0 0 1"/><limit lower="1" upper="-1" effort="1" velocity="1"/></joint>'
            '</robot>'),
    st.just('<robot name="r"><link name="a"/><joint name="j" type="revolute"><parent link="a"/>'),  # cut short
)


@settings(max_examples=20, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(text=URDF_TEXTS, samples=st.sampled_from(["1", "3", "0", "-2", "many"]),
       effector=st.sampled_from([None, "b", "nope"]))
def test_cli_check_exits_with_a_report_or_a_line_never_a_traceback(tmp_path_factory, capsys, text, samples,
                                                                    effector) -> None:
    urdf = tmp_path_factory.mktemp("urdf") / "r.urdf"
    urdf.write_text(text)
    argv = ["check", str(urdf), "--samples", samples] + (["--effector", effector] if effector else [])
    code, err = _run_cli(argv, capsys)
    event(f"exit {code}")
    assert code in (0, 1, 2), err
    assert "Traceback" not in err and "internal error" not in err
    if code == 2:
        assert "error:" in err and len(err.strip().splitlines()) == 1
