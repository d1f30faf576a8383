"""MkDocs hook: the gallery's figures and meshcat pages, made at build time by ``pmp-schema demo all``.

The demos run once per build process into a temporary directory (a few minutes), unless
``PMP_DOCS_DEMOS`` names a directory that already holds ``pmp-schema demo all --out DIR``'s output.
``PMP_DOCS_QUICK=1`` builds without demos and without executing the notebook (the gallery says so).
Nothing the demos write is committed: the files go straight into the built site.
"""

from __future__ import annotations

import os
import posixpath
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from mkdocs.config.defaults import MkDocsConfig
from mkdocs.exceptions import PluginError
from mkdocs.plugins import get_plugin_logger
from mkdocs.structure.files import File, Files
from mkdocs.structure.pages import Page

DEMOS = ("reach", "bimanual", "naming", "push", "assembly")
PLACEHOLDER = re.compile(r"<!-- gallery: (\w+) -->")
log = get_plugin_logger("gallery")
_run: dict[str, Path | str] = {}  # one demo run per process (mkdocs serve rebuilds often)


def quick() -> bool:
    """Whether this build skips the demos and the notebook's execution."""
    return os.environ.get("PMP_DOCS_QUICK", "") == "1"


def _demos(root: Path) -> tuple[Path, str]:
    """The directory of the demos' output and what the command printed."""
    given = os.environ.get("PMP_DOCS_DEMOS")
    if given:
        out = Path(given)
        missing = [d for d in DEMOS if not (out / d).is_dir()]
        if missing:
            raise PluginError(f"PMP_DOCS_DEMOS={given!r} has no output of the demos {missing}: "
                              f"run `pmp-schema demo all --out {given}` first")
        return out, ""
    if "out" not in _run:
        out = Path(tempfile.mkdtemp(prefix="pmp-docs-demos-"))
        log.info(f"running `pmp-schema demo all --out {out}` (a few minutes)")
        env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")])}
        done = subprocess.run([sys.executable, "-m", "pmp_schema.cli", "demo", "all", "--out", str(out)],
                              cwd=out, env=env, capture_output=True, text=True, timeout=3600)
        if done.returncode != 0:
            raise PluginError(f"`pmp-schema demo all` failed ({done.returncode}):\n{done.stdout}\n{done.stderr}")
        _run.update(out=out, printed=done.stdout)
    return Path(_run["out"]), str(_run["printed"])


def on_files(files: Files, config: MkDocsConfig) -> Files:
    """Add every figure and page the demos wrote, under ``gallery/<demo>/``."""
    if quick():
        return files
    out, _ = _demos(Path(config.config_file_path).parent)
    for demo in DEMOS:
        for path in sorted((out / demo).rglob("*")):
            if path.suffix in (".png", ".html"):
                uri = f"gallery/{demo}/{path.relative_to(out / demo).as_posix()}"
                files.append(File.generated(config, uri, abs_src_path=str(path)))
    return files


def _section(demo: str, page: Page, files: Files, printed: str) -> str:
    ours = sorted((f for f in files if f.src_uri.startswith(f"gallery/{demo}/")), key=lambda f: f.src_uri)
    if not ours:
        raise PluginError(f"the demo {demo!r} wrote no figure or page")
    base = posixpath.dirname(page.url) or "."
    lines = []
    said = re.search(rf"\] {demo} \.\.\.\n(.*?)(?=\n\[\d|\Z)", printed, re.S)
    if said:
        lines += ["What it printed:", "", "```text", said.group(1).rstrip(), "```", ""]
    for f in ours:
        name = posixpath.basename(f.src_uri)
        if f.src_uri.endswith(".png"):
            lines += [f"![{name}]({f.src_uri})", "", f"*{name}*", ""]  # relative to gallery.md
    for f in ours:
        if f.src_uri.endswith(".html"):
            src = posixpath.relpath(f.url, base)
            name = posixpath.basename(f.src_uri)
            lines += [f'<iframe src="{src}" width="100%" height="520" loading="lazy" title="{name}"></iframe>', "",
                      f"[`{name}` on a page of its own]({f.src_uri})", ""]
    return "\n".join(lines)


def on_page_markdown(markdown: str, page: Page, config: MkDocsConfig, files: Files) -> str:
    """Replace each ``<!-- gallery: demo -->`` of the gallery page by that demo's figures and pages."""
    if not PLACEHOLDER.search(markdown):
        return markdown
    if quick():
        note = ('!!! note "Built without the demos"\n'
                '    `PMP_DOCS_QUICK=1`: run `mkdocs build` without it to see them.\n')
        return PLACEHOLDER.sub(note, markdown)
    _, printed = _demos(Path(config.config_file_path).parent)
    return PLACEHOLDER.sub(lambda m: _section(m.group(1), page, files, printed), markdown)
