"""The pmp-schema command, run as a user would: a subprocess."""

import os
import subprocess
import sys
from pathlib import Path

import pytest


def _run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    # this checkout's package, not whichever one is installed
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    return subprocess.run([sys.executable, "-m", "pmp_schema.cli", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300, env=env)


def test_reach_prints_its_verdict_and_writes_page_and_figure(tmp_path: Path) -> None:
    out = tmp_path / "out"
    p = _run("reach", "--robot", "icub", "--effector", "r_hand", "--target", "-0.3", "0.15", "-0.05",
             "--out", str(out), cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("reached: r_hand residual")
    page, figure = out / "icub_r_hand_reach.html", out / "icub_r_hand_reach.png"
    assert page.stat().st_size > 100_000 and "<html" in page.read_text()[:2000].lower()
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and figure.stat().st_size > 20_000


def test_reach_with_the_stick_reaches_beyond_the_hand(tmp_path: Path) -> None:
    p = _run("reach", "--target", "-0.64", "0.21", "0.05", "--tool", "stick", "--out", str(tmp_path), cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("reached: r_hand_stick_tip")


def test_unreachable_target_is_a_verdict_not_an_error(tmp_path: Path) -> None:
    p = _run("reach", "--target", "-2", "0", "0", "--out", str(tmp_path), cwd=tmp_path)
    assert p.returncode == 0 and p.stdout.startswith("NOT reached")


@pytest.mark.parametrize("args", [
    ("reach", "--target", "1", "2"),
    ("reach", "--target", "a", "b", "c"),
    ("reach", "--target", "nan", "0", "0"),
    ("reach", "--effector", "r_hnd", "--target", "0", "0", "0"),
    ("reach", "--robot", "pandaa", "--target", "0", "0", "0"),
    ("reach", "--target", "0", "0", "0", "--duration", "-1"),
    ("demo", "dance"),
    ("fly",),
])
def test_bad_arguments_give_one_line_and_exit_code_2(tmp_path: Path, args) -> None:
    p = _run(*args, "--out", str(tmp_path), cwd=tmp_path) if args[0] == "reach" else _run(*args, cwd=tmp_path)
    assert p.returncode == 2
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "error" in lines[0] and "Traceback" not in p.stderr


def test_demo_runs_a_scenario_and_writes_its_figures(tmp_path: Path) -> None:
    p = _run("demo", "naming", "--out", str(tmp_path), cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "[1/1] naming" in p.stdout and "partial cue" in p.stdout.lower()
    pngs = list((tmp_path / "naming").glob("*.png"))
    assert len(pngs) >= 5 and all(f.stat().st_size > 10_000 for f in pngs)


@pytest.mark.parametrize("out", ["", "a_file", "a_file/sub", "ro/sub"])
def test_a_bad_out_is_refused_before_anything_is_computed(tmp_path: Path, out: str) -> None:
    (tmp_path / "a_file").write_text("not a directory")
    (tmp_path / "ro").mkdir(mode=0o500)
    if out.startswith("ro") and os.access(tmp_path / "ro", os.W_OK):
        pytest.skip("this user writes anywhere (root): no unwritable directory to try")
    for command in (("reach", "--target", "-0.3", "0.15", "-0.05"), ("demo", "naming")):
        p = _run(*command, "--out", out, cwd=tmp_path)
        lines = [line for line in p.stderr.splitlines() if line.strip()]
        assert p.returncode == 2 and len(lines) == 1 and "--out" in lines[0], p.stderr
        assert p.stdout == ""  # nothing was computed: no verdict, no progress line
    assert sorted(f.name for f in tmp_path.iterdir()) == ["a_file", "ro"]
