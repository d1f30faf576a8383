"""The quickstart notebook runs top to bottom in a fresh kernel, and says what it did."""

from __future__ import annotations

from pathlib import Path

import pytest

import pmp_schema

NOTEBOOK = Path(__file__).resolve().parents[1] / "examples" / "quickstart.ipynb"


@pytest.mark.slow
def test_quickstart_notebook_runs_and_its_outputs_say_what_happened(tmp_path, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    # The kernel imports the package under test, wherever it lives.
    monkeypatch.setenv("PYTHONPATH", str(Path(pmp_schema.__file__).resolve().parents[1]))
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbclient.NotebookClient(nb, kernel_name="python3", timeout=600,
                            resources={"metadata": {"path": str(tmp_path)}}).execute()
    text = []
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            assert out["output_type"] != "error", out
            text.append(out.get("text", "") + str(out.get("data", {}).get("text/plain", "")))
            html = out.get("data", {}).get("text/html")
            if html:
                text.append(html)
    joined = "\n".join(text)
    assert "reached: True | samples: 101" in joined
    assert "r_hand" in joined and "l_hand" in joined
    assert "http://127.0.0.1:" in joined
    assert "<iframe" in joined  # the viewer shown inline
    assert (tmp_path / "quickstart_bimanual.html").stat().st_size < 2_000_000
    assert "<h1>iCub: the stick&#x27;s tip reaches</h1>" in (tmp_path / "quickstart_stick.html").read_text()
    assert (tmp_path / "quickstart_bimanual.png").stat().st_size > 30_000
