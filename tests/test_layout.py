"""The card's layout: the descriptions the package ships live in the top-level urdf/ and go into the wheel."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import pmp_schema as pmp
from pmp_schema.robots.tools import urdf_dir

ROOT = Path(__file__).resolve().parents[1]


def test_the_stick_is_read_from_the_top_level_urdf_folder_in_a_checkout() -> None:
    assert (ROOT / "urdf" / "tools" / "stick.urdf").is_file()
    assert not (ROOT / "pmp_schema" / "urdf" / "tools").exists()
    assert urdf_dir() == ROOT / "urdf"
    assert pmp.robots.tool("stick").urdf == ROOT / "urdf" / "tools" / "stick.urdf"


def test_the_wheel_carries_the_urdf_folder_inside_the_package(tmp_path: Path) -> None:
    pytest.importorskip("setuptools", reason="building the package's layout needs setuptools")
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "setup.py", "README.md"):
        shutil.copy(ROOT / name, src / name)
    for name in ("pmp_schema", "urdf"):
        shutil.copytree(ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__"))
    # build_py lays out exactly what the wheel holds (bdist_wheel packs its output) and needs no network
    p = subprocess.run([sys.executable, "setup.py", "-q", "build_py", "--build-lib", str(tmp_path / "lib")],
                       capture_output=True, text=True, timeout=300, cwd=src)
    assert p.returncode == 0, p.stderr
    lib = tmp_path / "lib"
    files = {f.relative_to(lib).as_posix() for f in lib.rglob("*") if f.is_file()}
    assert "pmp_schema/urdf/tools/stick.urdf" in files
    assert "pmp_schema/py.typed" in files and "pmp_schema/robots/tools.py" in files
    assert not any(f.startswith("urdf/") for f in files)  # no top-level "urdf" package in site-packages
    p = subprocess.run([sys.executable, "-c", "import pmp_schema as pmp; t = pmp.robots.tool('stick'); "
                        "print(t.urdf, round(t.length, 3))"], capture_output=True, text=True, timeout=300,
                       cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(lib)})
    assert p.returncode == 0, p.stderr
    path, length = p.stdout.split()
    assert Path(path) == lib / "pmp_schema" / "urdf" / "tools" / "stick.urdf" and float(length) > 0.1
