"""The raw exceptions and silent acceptances of bad input: each now a PmpError naming the argument, or a warning."""

import math
import os
import subprocess
import sys
import time

import numpy as np
import pytest

import pmp_schema as pmp
from pmp_schema.actions import PushingNetwork
from pmp_schema.concepts import ConceptNetwork, Percept
from pmp_schema.errors import (
    InvalidConfigurationError,
    InvalidParameterError,
    InvalidTargetError,
    InvalidTypeError,
    LimitExceededError,
    PmpError,
    UnknownJointError,
)
from pmp_schema.reasoning import Agent
from pmp_schema.world import Tabletop, catalog

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RED = Percept(color=(1, 0, 0), shape="cube", size=(0.05, 1.0, 0.0))


def chain(path, limits) -> str:
    """A URDF of a chain of revolute joints j0, j1, ... 5 cm apart, with these (lower, upper) limits."""
    inertia = '<inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/>' \
              '</inertial>'
    links = "".join(f'<link name="l{i}">{inertia}</link>' for i in range(len(limits) + 1))
    joints = "".join(f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
                     f'<origin xyz="0 0 0.05"/><axis xyz="{"0 1 0" if i % 2 else "1 0 0"}"/>'
                     f'<limit lower="{lo!r}" upper="{hi!r}" effort="1" velocity="1"/></joint>'
                     for i, (lo, hi) in enumerate(limits))
    path.write_text(f'<robot name="chain">{links}{joints}</robot>')
    return str(path)


@pytest.fixture(scope="module")
def concepts() -> ConceptNetwork:
    cn = ConceptNetwork(seed=0)
    cn.teach(RED, "red cube")
    return cn


@pytest.fixture(scope="module")
def world() -> Tabletop:
    return Tabletop([catalog("cube", position=(-0.3, 0.0))])


@pytest.fixture(scope="module")
def schema(icub) -> pmp.BodySchema:
    return pmp.BodySchema(icub, effectors=["r_hand", "l_hand"])


# -- bodies ---------------------------------------------------------------------------------------------------

def test_a_group_naming_an_unknown_joint_is_an_unknown_joint(tmp_path) -> None:
    with pytest.raises(UnknownJointError, match="'nope'"):
        pmp.robots.from_urdf(chain(tmp_path / "c.urdf", [(-1, 1)] * 3), groups={"g": ["j0", "nope"]})


@pytest.mark.parametrize("lo, hi", [(-1e308, 1e308), (-1.7e308, 1.7e308)])
def test_limits_whose_span_overflows_lock_the_joint_and_refuse_it_in_a_group(tmp_path, lo, hi) -> None:
    urdf = chain(tmp_path / "c.urdf", [(-1, 1), (lo, hi), (-1, 1)])
    body = pmp.robots.from_urdf(urdf)
    assert body.joint_names == ("j0", "j2") and body.locked == {"j1": "no range"}
    r = pmp.BodySchema(body).reach({body.effectors[0]: body.frame_position(body.neutral(), body.effectors[0])
                                    + [0.0, 0.02, 0.0]})
    assert np.all(np.isfinite(r.q))
    with pytest.raises(InvalidConfigurationError, match="no finite limits"):
        pmp.robots.from_urdf(urdf, groups={"all": ["j0", "j1", "j2"]})


def test_inverted_limits_lock_the_joint_with_a_warning_and_say_so_in_repr(tmp_path) -> None:
    with pytest.warns(UserWarning, match=r"\['j1'\] have a lower limit above the upper one"):
        body = pmp.robots.from_urdf(chain(tmp_path / "c.urdf", [(-1, 1), (1, -1), (-1, 1)]))
    assert body.locked == {"j1": "inverted limits"}
    assert "locked={inverted limits: j1}" in repr(body)


@pytest.mark.parametrize("value", ["no", 1, None])
def test_icub_upper_body_must_be_a_bool(value) -> None:
    with pytest.raises(InvalidTypeError, match="upper_body must be True or False"):
        pmp.robots.icub(upper_body=value)


# -- batches --------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("targets", [
    np.array([[0.1 + 1j, 0.0, 0.3]]),  # its imaginary part was dropped: "1/1 reached"
    np.array([[0.1 + 0j, 0.0, 0.3]]),  # complex even with no imaginary part
    np.array([["0.1", "0.0", "0.3"]]),  # text parsed as numbers
])
def test_reach_many_refuses_targets_that_are_not_real_numbers(icub, targets) -> None:
    arm = pmp.BodySchema(icub, effectors=["r_hand"])
    with pytest.raises(InvalidTargetError, match="real numbers"):
        pmp.batch.reach_many(arm, targets)


# -- concepts and pushing ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("call, error, message", [
    (lambda cn: cn.compare(cn.perceive(RED, learn=False), None), InvalidTypeError, "observed must be a State"),
    (lambda cn: cn.compare("state", cn.perceive(RED, learn=False)), InvalidTypeError, "expected must be a State"),
    (lambda cn: cn.perceive(None), InvalidTypeError, "percept must be a Percept"),
    (lambda cn: cn.perceive(Percept()), InvalidParameterError, "needs something to sense"),
    (lambda cn: cn.perceive(RED, b=1.5), LimitExceededError, "b must be <= 1"),
    (lambda cn: cn.perceive(RED, b="0.5"), InvalidTypeError, "b must be a number"),
    (lambda cn: cn.imagine("red", b="0.5"), InvalidTypeError, "b must be a number"),
    (lambda cn: cn.imagine("red", b=True), InvalidTypeError, "b must be a number"),
    (lambda cn: cn.imagine("red", b=math.nan), InvalidParameterError, "b must be finite"),
    (lambda cn: ConceptNetwork(seed=1.5), InvalidTypeError, "seed must be an integer"),
    (lambda cn: ConceptNetwork(seed=-1), InvalidParameterError, "seed must be >= 0"),
    (lambda cn: ConceptNetwork(threshold=True), InvalidTypeError, "threshold must be a number"),
    (lambda cn: ConceptNetwork(dynamics="fast"), InvalidTypeError, "dynamics must be a Dynamics"),
    (lambda cn: Percept(size=(0.1, 1.0, 5.0)), InvalidParameterError, r"orientation S3 .* \[0, pi/2\]"),
    (lambda cn: Percept(size=(0.1, 1.0, -0.1)), InvalidParameterError, r"orientation S3 .* \[0, pi/2\]"),
    (lambda cn: PushingNetwork(cn, floor=math.inf), InvalidParameterError, "floor must be finite"),
    (lambda cn: PushingNetwork(cn, floor=-1.0), InvalidParameterError, "floor must be >= 0"),
    (lambda cn: PushingNetwork(cn, contradiction=1.0), InvalidParameterError, r"contradiction must be in \(0, 1\)"),
    (lambda cn: PushingNetwork(None), InvalidTypeError, "concepts must be a ConceptNetwork"),
    (lambda cn: PushingNetwork(cn).mobility(None), InvalidTypeError, "percept must be a Percept"),
    (lambda cn: PushingNetwork(cn).neuron("cube"), InvalidTypeError, "percept must be a Percept"),
])
def test_bad_concept_and_pushing_arguments_are_named(concepts, call, error, message) -> None:
    with pytest.raises(error, match=message):
        call(concepts)


def test_an_orientation_at_the_ends_of_its_range_is_a_percept() -> None:
    assert Percept(size=(0.1, 1.0, 0.0)).size[2] == 0.0
    assert Percept(size=(0.1, 1.0, math.pi / 2)).size[2] == math.pi / 2


# -- the world -----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("build, message", [
    (lambda: catalog("cube", position=(-0.3, 0.0), mass=1e30), "MAX_MASS"),  # fell through the table
    (lambda: Tabletop(perception_noise=1e6), "perception_noise must be <= 0.1 m"),
])
def test_a_world_beyond_its_physics_is_refused(build, message) -> None:
    with pytest.raises(LimitExceededError, match=message):
        build()


def test_the_heaviest_object_stays_on_the_table() -> None:
    w = Tabletop([catalog("cube", position=(-0.3, 0.0), mass=catalog("cube").mass * 0 + 1000.0)])
    z = w.perceive()["cube"].position[2]
    w.settle(1.0)
    assert w.perceive()["cube"].position[2] == pytest.approx(z, abs=1e-4)


# -- the agent ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("change, message", [
    (dict(schema=None), "schema must be a BodySchema"),
    (dict(schema="icub"), "schema must be a BodySchema"),
    (dict(world=None), "world must be a Tabletop"),
    (dict(world="table"), "world must be a Tabletop"),
    (dict(concepts=None), "concepts must be a ConceptNetwork"),
    (dict(pushing="push"), "pushing must be a PushingNetwork"),
    (dict(actions=5), "actions must be an ActionHub"),
    (dict(limits="x"), "limits must be a pmp_schema.reasoning.Limits"),
    (dict(tools={5: "stick"}), "keyed by tool names"),
    (dict(tools={"stick": "a stick"}), "tool 'stick' must be a pmp.robots.Tool"),
    (dict(tools="stick"), "tools must be a mapping"),
    (dict(q0="home"), "q0 must be"),
    (dict(self_collision="yes"), "self_collision must be True or False"),
    (dict(self_collision=True, body_volume=False), "needs the body's volume in imagination"),
])
def test_agent_parts_of_the_wrong_type_are_named(schema, concepts, world, change, message) -> None:
    parts = dict(schema=schema, concepts=concepts, pushing=PushingNetwork(concepts), world=world) | change
    positional = [parts.pop(k) for k in ("schema", "concepts", "pushing", "world")]
    with pytest.raises(PmpError, match=message):
        Agent(*positional, **parts)


def test_an_agent_without_a_pushing_network_says_it_cannot_push(schema, concepts, world) -> None:
    with pytest.warns(UserWarning, match="cannot push"):
        agent = Agent(schema, concepts, None, world)
    assert agent.pushing is None


# -- viz arguments --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("call, message", [
    (lambda b, r: pmp.viz.animate(b, r, markers=[5]), r"markers\[0\] must be a pmp_schema.viz.Marker"),
    (lambda b, r: pmp.viz.animate(b, r, markers=5), "markers must be a list"),
    (lambda b, r: pmp.viz.animate(b, ["x"]), r"rollouts\[0\] must be a pmp_schema.Rollout"),
    (lambda b, r: pmp.viz.animate(b, "x"), "rollouts must be a Rollout or a list"),
    (lambda b, r: pmp.viz.animate(b, r, ghost=5), "ghost must be indices"),
    (lambda b, r: pmp.viz.animate(b, r, fps="30"), "fps must be a number"),
    (lambda b, r: pmp.viz.animate("body", r), "body must be a pmp_schema.robots.Body"),
    (lambda b, r: pmp.viz.plot_rollout(None, "x.png"), "rollout must be a pmp_schema.Rollout"),
])
def test_bad_viz_arguments_are_named_before_any_drawing(icub, call, message) -> None:
    arm = pmp.BodySchema(icub, effectors=["r_hand"])
    r = arm.reach({"r_hand": arm.forward(icub.neutral())["r_hand"] + 0.03})
    with pytest.raises(InvalidTypeError, match=message):
        call(icub, r)


# -- the command line -------------------------------------------------------------------------------------------

def _cli(*args, cwd):
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "pmp_schema.cli", *args], capture_output=True, text=True, timeout=300,
                       cwd=cwd, env={**os.environ, "PYTHONPATH": ROOT})
    return p, time.perf_counter() - t0


@pytest.mark.parametrize("args, message", [
    (("demo", "naming", "--seed", "-1"), "argument --seed: must be a non-negative integer, got '-1'"),
    (("map", "--robot", "ur5", "--out", "a_file"), "'a_file' is a file, not a directory"),
    (("map", "--robot", "ur5", "--out", "a_file/maps"), "'a_file' is a file, not a directory"),
    (("map", "--robot", "ur5", "--out", ""), "argument --out: must name a directory, got ''"),
    (("reach", "--target", "0", "0", "0", "--out", "a_file"), "'a_file' is a file, not a directory"),
    (("map", "--robot", "ur5", "--resolution", "1e-9", "--bounds", "0", "1", "0", "1", "0", "1"), "MAX_POINTS"),
    (("map", "--robot", "ur5", "--workers", "100000"), "exceed the"),
])
def test_the_cli_fails_in_one_line_before_the_work(tmp_path, args, message) -> None:
    (tmp_path / "a_file").write_text("not a directory")
    p, took = _cli(*args, cwd=tmp_path)
    assert p.returncode == 2, p.stderr
    assert message in p.stderr and "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert "reachability" not in p.stderr  # no map was started: no progress bar
    assert sorted(os.listdir(tmp_path)) == ["a_file"]  # nothing written, no directory made
    assert took < 120


@pytest.mark.parametrize("fault, code, line", [
    (RuntimeError("a bug"), 1, "pmp-schema: internal error: RuntimeError: a bug (please report it"),
    (KeyboardInterrupt(), 130, "pmp-schema: interrupted"),
])
def test_an_unexpected_failure_of_the_cli_is_one_line(tmp_path, monkeypatch, capsys, fault, code, line) -> None:
    from pmp_schema import cli

    def fail(args) -> int:
        raise fault

    monkeypatch.setattr(cli, "_check", fail)
    monkeypatch.delenv(cli.TRACEBACK_VARIABLE, raising=False)
    assert cli.main(["check", str(tmp_path / "robot.urdf")]) == code
    err = capsys.readouterr().err
    assert err.startswith(line) and len(err.strip().splitlines()) == 1
    monkeypatch.setenv(cli.TRACEBACK_VARIABLE, "1")
    if code == 1:  # asked for, the traceback comes back
        with pytest.raises(RuntimeError, match="a bug"):
            cli.main(["check", str(tmp_path / "robot.urdf")])
