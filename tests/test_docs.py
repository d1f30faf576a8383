"""The documentation site and the release: a page per public module, no public name undocumented, one version."""

from __future__ import annotations

import importlib.metadata
import importlib.util
import os
import pkgutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import pmp_schema

ROOT = Path(__file__).resolve().parents[1]


def _hook(name: str):
    spec = importlib.util.spec_from_file_location(f"docs_hook_{name}", ROOT / "docs" / "hooks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _walk(path: Path, prefix: str) -> list[str]:
    """Public modules found by pkgutil (no imports), to compare with the site's own enumeration."""
    found = [prefix]
    for info in pkgutil.iter_modules([str(path)]):
        if info.name.startswith("_"):
            continue
        name = f"{prefix}.{info.name}"
        found += _walk(path / info.name, name) if info.ispkg else [name]
    return found


def test_the_version_is_the_distributions_and_written_once():
    assert pmp_schema.__version__ == importlib.metadata.version("pmp_schema")
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    assert "version" not in project["project"] and "version" in project["project"]["dynamic"]
    assert project["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "pmp_schema._version.__version__"}


def test_the_site_lists_every_module_pkgutil_finds():
    api = _hook("api_pages")
    assert api.public_modules(ROOT / "pmp_schema") == sorted(_walk(ROOT / "pmp_schema", "pmp_schema"))


def test_a_public_name_without_a_docstring_is_reported():
    import ast

    api = _hook("api_pages")
    source = '''"""A module."""
def documented():
    """Yes."""
def bare():
    pass
def _private():
    pass
class Thing:
    """A class."""
    def method(self):
        pass
    def _hidden(self):
        pass
'''
    assert api.undocumented(ast.parse(source)) == ["bare", "Thing.method"]
    assert api.undocumented(ast.parse("x = 1\n")) == ["(module)"]


def _site(tmp_path: Path) -> Path:
    """The built site: ``PMP_DOCS_SITE`` (CI builds it once), else a build without demos into tmp_path."""
    given = os.environ.get("PMP_DOCS_SITE")
    if given:
        return Path(given)
    pytest.importorskip("mkdocs", reason="mkdocs is not installed: pip install '.[docs]' to build the site")
    pytest.importorskip("mkdocstrings_handlers.python", reason="mkdocstrings-python is not installed")
    site = tmp_path / "site"
    env = {**os.environ, "PMP_DOCS_QUICK": "1", "NO_MKDOCS_2_WARNING": "1"}
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(site)], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=1800)
    assert done.returncode == 0, done.stderr[-3000:]
    return site


@pytest.mark.slow
def test_the_built_site_has_a_page_for_every_public_module(tmp_path):
    site = _site(tmp_path)
    modules = _walk(ROOT / "pmp_schema", "pmp_schema")
    missing = [m for m in modules if not (site / "api" / m / "index.html").is_file()]
    assert not missing, f"no API page for {missing}"
    page = (site / "api" / "pmp_schema.schema" / "index.html").read_text(encoding="utf-8")
    assert 'id="pmp_schema.schema.BodySchema.reach"' in page  # the docstrings were rendered, not just the titles
    index = (site / "api" / "index.html").read_text(encoding="utf-8")
    assert all(f"{m}/" in index for m in modules)
    for guide in ("getting-started", "paper-to-code", "fidelity", "gallery", "quickstart", "changelog"):
        assert (site / guide / "index.html").is_file(), guide
