"""The demos' pages as a reader opens them: size bounds, title, legend, labels, and the robot in frame."""

from __future__ import annotations

import re

import numpy as np
import pytest
from PIL import Image

import pmp_schema as pmp
from pmp_schema.errors import BrowserError

MB = 1_000_000


def _in_frame(page, tmp_path, t: str) -> None:
    shots = [pmp.viz.browser.screenshot(page, tmp_path / f"{page.stem}{t}{hide}.png", fragment=f"t={t}{hide}",
                                        size=(800, 600)) for hide in ("", "&hide=robot,ghost")]
    a, b = (np.asarray(Image.open(s).convert("RGB")).astype(int) for s in shots)
    mask = np.abs(a - b).max(axis=2) > 30
    # the assembly page frames the table, both parts and every path: its robot covers 2.0-2.2 % of
    # the 800 x 600 view (measured); one out of frame or not drawn covers next to nothing
    assert mask.mean() > 0.015, f"{page.name} at t={t}: robot barely drawn"
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    h, w = mask.shape
    assert rows[0] > 0.03 * h and rows[-1] < 0.97 * h and cols[0] > 0.03 * w and cols[-1] < 0.97 * w, (
        page.name, t, rows[0], rows[-1], cols[0], cols[-1])


@pytest.mark.slow
def test_push_and_assembly_pages(tmp_path):
    from pmp_schema.demos import assembly, push

    lines = push.run(tmp_path / "push") + assembly.run(tmp_path / "assembly")
    pages = {"push": tmp_path / "push" / "icub_push_cube.html", "assembly": tmp_path / "assembly" / "assembly.html"}
    assert all(any(str(p) in line for line in lines) for p in pages.values())  # the demos say what they wrote
    assert pages["push"].stat().st_size <= 3 * MB
    assert pages["assembly"].stat().st_size <= 4 * MB
    try:
        pmp.viz.browser.find_chromium()
    except BrowserError as exc:
        pytest.skip(str(exc))
    for name, page in pages.items():
        dom = pmp.viz.browser.dom(page, fragment="t=end")
        assert re.search(r"<title>iCub: [^<]+ \[ready\]</title>", dom), name
        assert 'class="pmp-swatch' in dom
        labels = set(re.findall(r'class="pmp-label"[^>]*>([^<]+)<', dom))
        assert labels >= ({"cube", "goal of the push"} if name == "push" else {"face", "body"}), labels
        for t in ("0", "end"):
            _in_frame(page, tmp_path, t)
    assert 'id="pmp-inset"' in pages["assembly"].read_text(encoding="utf-8")
