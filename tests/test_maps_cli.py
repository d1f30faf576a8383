"""`pmp-schema map`, run as a user would: a subprocess, a progress bar, a one-line summary and three files."""

import os
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pmp_schema
from pmp_schema.maps import ReachabilityMap

ROOT = str(Path(pmp_schema.__file__).resolve().parent.parent)


def _run(*args: str, cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": ROOT}  # this copy of the package, not another one installed
    return subprocess.run([sys.executable, "-m", "pmp_schema.cli", "map", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout, env=env)


def test_map_writes_npz_figure_and_page_with_a_summary(tmp_path: Path) -> None:
    out = tmp_path / "maps"
    p = _run("--robot", "icub", "--effector", "r_hand", "--resolution", "0.1",
             "--bounds", "-0.4", "-0.2", "0.0", "0.2", "-0.1", "0.1", "--out", str(out), cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    summary = p.stdout.splitlines()[0]
    assert summary.startswith("r_hand map of icub: 27 points at 100 mm,") and "% reachable in" in summary
    assert "reachability" in p.stderr and "27/27" in p.stderr  # the progress bar, done
    m = ReachabilityMap.load(out / "icub_r_hand_map.npz")
    assert len(m) == 27 and f"{100 * m.reachable_fraction:.1f} %" in summary
    np.testing.assert_allclose(m.points.min(axis=0), [-0.4, 0.0, -0.1])
    assert (out / "icub_r_hand_map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "<html" in (out / "icub_r_hand_map.html").read_text()[:2000].lower()


def test_bimanual_and_tool_maps_from_the_command_line(tmp_path: Path) -> None:
    p = _run("--effector", "r_hand", "l_hand", "--resolution", "0.2", "--bounds", "-0.3", "-0.3", "0", "0",
             "0", "0", "--out", str(tmp_path), cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("r_hand+l_hand map of icub: 1 points")
    p = _run("--tool", "stick", "--resolution", "0.2", "--bounds", "-0.6", "-0.6", "0.2", "0.2", "0", "0",
             "--out", str(tmp_path), cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("r_hand_stick_tip map of icub + stick at r_hand: 1 points")


@pytest.mark.parametrize(("args", "message"), [
    (("--effector", "r_hnd", "--bounds", "0", "0", "0", "0", "0", "0"), "r_hnd"),
    (("--resolution", "-1"), "resolution"),
    (("--robot", "icubb"), "icub"),
    (("--workers", "0"), "argument --workers: must be a positive integer, got '0'"),
    (("--workers", "-3"), "got '-3'"),
    (("--workers", "two"), "got 'two'"),
    (("--ray", "headnode"), "a Ray address is 'host:port', 'ray://host:port' or 'auto', got 'headnode'"),
])
def test_bad_input_is_one_line_and_exit_code_2(tmp_path: Path, args, message) -> None:
    p = _run(*args, "--out", str(tmp_path), cwd=tmp_path)
    assert p.returncode == 2 and message in p.stderr and "Traceback" not in p.stderr


def test_an_unreachable_ray_address_fails_at_once_naming_it(tmp_path: Path) -> None:
    pytest.importorskip("ray", reason="Ray is not installed: pip install 'pmp_schema[cluster]'")
    with socket.socket() as s:  # a port that nothing listens on once this socket is closed
        s.bind(("127.0.0.1", 0))
        address = f"127.0.0.1:{s.getsockname()[1]}"
    # Ray alone retries an unreachable address for many minutes: the timeout fails a hang
    p = _run("--bounds", "0", "0", "0", "0", "0", "0", "--ray", address, "--out", str(tmp_path), cwd=tmp_path,
             timeout=120)
    assert p.returncode == 2, p.stderr
    assert f"no Ray cluster answers at '{address}'" in p.stderr and "ray start --head" in p.stderr
    assert "Traceback" not in p.stderr and not list(tmp_path.iterdir())


def test_ray_missing_is_one_line_naming_the_install_command(tmp_path: Path, monkeypatch, capsys) -> None:
    from pmp_schema.cli import main

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray now raises ImportError, as when it is absent
    code = main(["map", "--bounds", "0", "0", "0", "0", "0", "0", "--ray", "--out", str(tmp_path / "m")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert "backend='ray' needs ray" in err and "pip install 'pmp_schema[cluster]'" in err
