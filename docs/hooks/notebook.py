"""MkDocs hook: ``examples/quickstart.ipynb``, executed at build time, as the page ``quickstart.ipynb``.

The notebook runs with nbclient in a temporary directory (the files it writes stay there) and
mkdocs-jupyter renders the executed copy. A live viewer's inline view points at a meshcat server on
the building machine, so that output is left out of the page (its text remains).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import nbformat
from mkdocs.config.defaults import MkDocsConfig
from mkdocs.exceptions import PluginError
from mkdocs.plugins import event_priority, get_plugin_logger
from mkdocs.structure.files import File, Files

NOTEBOOK = Path("examples") / "quickstart.ipynb"
log = get_plugin_logger("notebook")


def _without_live_views(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    for cell in nb.cells:
        for output in cell.get("outputs", []):
            html = output.get("data", {}).get("text/html", "")
            if "127.0.0.1" in html or "localhost" in html:
                del output["data"]["text/html"]
    return nb


def _executed(source: Path, root: Path) -> Path:
    from nbclient import NotebookClient

    nb = nbformat.read(source, as_version=4)
    work = Path(tempfile.mkdtemp(prefix="pmp-docs-notebook-"))
    log.info(f"executing {source.name} in {work}")
    paths = os.environ.get("PYTHONPATH", "").split(os.pathsep)
    if str(root) not in paths:  # the kernel (a subprocess) imports this checkout
        os.environ["PYTHONPATH"] = os.pathsep.join([str(root), *paths])
    try:
        NotebookClient(nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(work)}}).execute()
    except Exception as exc:  # any cell's failure fails the build, naming it
        raise PluginError(f"{source} failed to execute: {exc}") from exc
    out = work / "site-notebook" / source.name
    out.parent.mkdir()
    nbformat.write(_without_live_views(nb), out)
    return out


@event_priority(100)  # before mkdocs-jupyter's own on_files, which turns .ipynb files into pages
def on_files(files: Files, config: MkDocsConfig) -> Files:
    """Add the notebook (executed unless ``PMP_DOCS_QUICK=1``) as ``quickstart.ipynb``."""
    root = Path(config.config_file_path).parent
    source = root / NOTEBOOK
    path = source if os.environ.get("PMP_DOCS_QUICK", "") == "1" else _executed(source, root)
    # A file with a source directory, not a generated one: mkdocs-jupyter's wrapper reads it through src_dir.
    files.append(File(source.name, src_dir=str(path.parent), dest_dir=config.site_dir,
                      use_directory_urls=config.use_directory_urls))
    return files
