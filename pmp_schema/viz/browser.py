"""Screenshots of pages in headless Chromium, to check that a page really renders."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from pmp_schema.errors import BrowserError
from pmp_schema.files import output_file, remove_stale, temporary_path

_CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")

# Software WebGL that works headless here; "--use-gl=swiftshader" instead gives a blank page.
_FLAGS = (
    "--headless", "--no-sandbox", "--enable-unsafe-swiftshader", "--disable-gpu", "--hide-scrollbars",
    "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
    "--disable-quic", "--mute-audio",
)


def find_chromium() -> Path:
    """The Chromium executable: ``$PMP_CHROMIUM``, ``/usr/bin/chromium`` or the first on ``PATH``.

    Raises:
        BrowserError: none was found (the message names where it looked).

    """
    env = os.environ.get("PMP_CHROMIUM")
    if env:
        if Path(env).is_file():
            return Path(env)
        raise BrowserError(f"chromium not found: PMP_CHROMIUM={env!r} is not a file")
    if Path("/usr/bin/chromium").is_file():
        return Path("/usr/bin/chromium")
    for name in _CANDIDATES:
        found = shutil.which(name)
        if found:
            return Path(found)
    raise BrowserError(f"chromium not found: no /usr/bin/chromium and none of {', '.join(_CANDIDATES)} on PATH "
                       "(Debian: apt-get install chromium)")


def screenshot(
    html_path: str | Path,
    png_path: str | Path,
    *,
    virtual_time_ms: int = 5000,
    size: tuple[int, int] = (800, 600),
    fragment: str = "",
    timeout: float = 90.0,
) -> Path:
    """Render a local HTML file in headless Chromium and save a PNG of the window.

    Args:
        html_path: the page.
        png_path: where to write the screenshot.
        virtual_time_ms: virtual time the page gets before the shot (ms); animations advance by it.
        size: window width and height (pixels).
        fragment: appended to the page's URL after "#", e.g. "t=1.5" to open a meshcat page of
            :func:`~pmp_schema.viz.animate` paused at 1.5 s.
        timeout: wall-clock limit for the browser (s).

    Returns:
        The PNG's path.

    Raises:
        BrowserError: Chromium is missing, exits with an error, times out or writes no image.
        FileNotFoundError: the page does not exist.
        MissingPathError: the folder of ``png_path`` does not exist (the previous image there is kept
            until the new one is whole).

    """
    out = output_file(png_path, "the screenshot").resolve()
    remove_stale(out)
    # Chromium writes the image itself: to a temporary beside it, moved over the target once whole
    tmp = temporary_path(out, suffix=out.suffix)
    try:
        done = _run(html_path, [f"--window-size={int(size[0])},{int(size[1])}", f"--screenshot={tmp}"],
                    virtual_time_ms=virtual_time_ms, fragment=fragment, timeout=timeout)
        if done.returncode != 0 or not tmp.is_file() or tmp.stat().st_size == 0:
            tail = "\n".join((done.stderr or "").strip().splitlines()[-5:])
            raise BrowserError(f"chromium failed to screenshot {Path(html_path).name} (exit {done.returncode}): "
                               f"{tail}")
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
    return out


def dom(html_path: str | Path, *, virtual_time_ms: int = 5000, fragment: str = "", timeout: float = 90.0) -> str:
    """The page's document after its scripts ran (headless Chromium's ``--dump-dom``).

    Args:
        html_path: the page.
        virtual_time_ms: virtual time the page gets before the dump (ms).
        fragment: appended to the page's URL after "#".
        timeout: wall-clock limit for the browser (s).

    Raises:
        BrowserError: Chromium is missing, exits with an error or times out.
        FileNotFoundError: the page does not exist.

    """
    done = _run(html_path, ["--dump-dom"], virtual_time_ms=virtual_time_ms, fragment=fragment, timeout=timeout)
    if done.returncode != 0 or not done.stdout:
        tail = "\n".join((done.stderr or "").strip().splitlines()[-5:])
        raise BrowserError(f"chromium failed to render {Path(html_path).name} (exit {done.returncode}): {tail}")
    return done.stdout


def _run(html_path: str | Path, extra: list[str], *, virtual_time_ms: int, fragment: str,
         timeout: float) -> subprocess.CompletedProcess:
    page = Path(html_path).resolve()
    if not page.is_file():
        raise FileNotFoundError(f"page {str(page)!r} does not exist")
    url = page.as_uri() + (f"#{fragment}" if fragment else "")
    with tempfile.TemporaryDirectory(prefix="pmp-chromium-") as profile:
        cmd = [str(find_chromium()), *_FLAGS, f"--user-data-dir={profile}",
               f"--virtual-time-budget={int(virtual_time_ms)}", *extra, url]
        try:
            return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False,
                                  stdin=subprocess.DEVNULL)
        except subprocess.TimeoutExpired as exc:
            raise BrowserError(f"chromium did not finish rendering {page.name} within {timeout:.0f} s") from exc
        except OSError as exc:
            raise BrowserError(f"cannot run chromium ({cmd[0]}): {exc}") from exc
