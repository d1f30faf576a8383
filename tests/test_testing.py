"""pmp_schema.testing and `pmp-schema check`: the kinematics checks a user runs on a URDF."""

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pmp_schema as pmp
from pmp_schema.robots import robots_dir
from pmp_schema.testing import assert_fk_matches_urdf, assert_jacobians_match_fd, assert_within_limits
from pmp_schema.urdf_report import check_urdf
from tests.test_validation import arm_urdf


@pytest.fixture()
def arm(tmp_path: Path) -> Path:
    path = tmp_path / "arm3.urdf"
    path.write_text(arm_urdf(3))
    return path


def test_fk_of_example_robots_matches_yourdfpy(icub) -> None:
    assert_fk_matches_urdf(icub, robots_dir() / "icub_description/robots/icub.urdf", samples=10)
    panda = pmp.robots.example_robot("panda")  # its second finger mimics the first
    assert_fk_matches_urdf(panda, robots_dir() / "panda_description/urdf/panda.urdf", samples=10)


def test_fk_check_fails_for_a_body_that_is_not_its_urdf(arm: Path, tmp_path: Path) -> None:
    body = pmp.robots.from_urdf(arm, effectors=["hand"])
    other = tmp_path / "other.urdf"  # the elbow 1 mm further out
    other.write_text(arm.read_text().replace('<origin xyz="0.3 0 0"/><axis', '<origin xyz="0.301 0 0"/><axis', 1))
    with pytest.raises(AssertionError, match="differs from the URDF by 0.001"):
        assert_fk_matches_urdf(body, other)


def test_fk_check_knows_the_locked_values(arm: Path) -> None:
    body = pmp.robots.from_urdf(arm, effectors=["hand"], locked={"j1": 0.7})
    with pytest.raises(AssertionError, match="differs"):
        assert_fk_matches_urdf(body, arm)  # by default the check assumes the loader's lock at 0
    assert_fk_matches_urdf(body, arm, locked={"j1": 0.7})


def test_jacobians_match_finite_differences_and_a_coarse_step_is_caught(icub) -> None:
    assert_jacobians_match_fd(icub, ["r_hand", "l_hand", "r_elbow_1"])
    with pytest.raises(AssertionError, match="finite differences"):
        assert_jacobians_match_fd(icub, eps=0.2)  # a 0.2 rad step is no derivative


def test_within_limits_accepts_a_reach_and_names_a_violation(icub_schema, icub) -> None:
    r = icub_schema.reach({"r_hand": [-0.30, 0.12, -0.02]}, mode="overt")
    assert_within_limits(r, icub)
    q = r.q.copy()
    q[40, 3] = icub.upper[3] + 0.01
    with pytest.raises(AssertionError, match=f"sample 40 .*{icub.joint_names[3]}"):
        assert_within_limits(dataclasses.replace(r, q=q), icub)
    q[40, 3] = np.nan
    with pytest.raises(AssertionError, match="not finite"):
        assert_within_limits(dataclasses.replace(r, q=q), icub)


def test_check_report_of_an_arm(arm: Path) -> None:
    r = check_urdf(arm)
    assert r.ok and r.loads and r.effector == "hand"
    assert r.fk.position_error < 1e-9 and r.jacobian.position_error < 1e-6
    # the arm's three 0.3 m links, from its first joint: the radius is their sum when stretched
    assert 0.85 < r.workspace_radius <= 0.9 + 1e-9
    assert r.massless == ["base", "hand"] and r.missing_meshes == []


def test_check_reports_missing_meshes_and_continuous_joints(tmp_path: Path) -> None:
    text = arm_urdf(3).replace('<link name="l0">', '<link name="l0"><visual><geometry><mesh filename="package://'
                               'nowhere/l0.stl"/></geometry></visual>', 1)
    text = text.replace('type="revolute"', 'type="continuous"', 1)
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    r = check_urdf(path)
    assert r.ok  # kinematics needs no meshes, and the continuous joint is locked
    assert r.missing_meshes == ["package://nowhere/l0.stl"] and r.continuous == ["j0"] and r.locked == ["j0"]


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    # this checkout's package, not whichever one is installed
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    return subprocess.run([sys.executable, "-m", "pmp_schema.cli", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300, env=env)


def test_check_command_exit_codes(arm: Path, tmp_path: Path) -> None:
    p = _cli("check", str(arm), cwd=tmp_path)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "Pinocchio vs yourdfpy" in p.stdout and p.stdout.strip().endswith("OK")
    p = _cli("check", str(arm), "--effector", "base", cwd=tmp_path)
    assert p.returncode == 1 and "moved by no joint" in p.stdout
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot")
    p = _cli("check", str(broken), cwd=tmp_path)
    assert p.returncode == 1 and "not a body" in p.stdout and "Traceback" not in p.stderr
    p = _cli("check", "--skip-unloadable", str(arm), str(broken), cwd=tmp_path)
    assert p.returncode == 0 and "1 passed, 1 make no body (skipped: broken.urdf), 0 failed" in p.stdout
    p = _cli("check", str(tmp_path / "missing.urdf"), cwd=tmp_path)
    assert p.returncode == 1 and "does not exist" in p.stdout
