"""Where the compiled kernels are kept: a user cache folder, once per installation and per machine.

numba caches next to the sources by default, which fails for a read-only site-packages; the kernels
go to the user's cache folder instead (``platformdirs``: ``~/.cache/pmp_schema/kernels`` on Linux,
or under ``$XDG_CACHE_HOME``), unless ``NUMBA_CACHE_DIR`` names another. numba reads that variable
when it is imported, and a user may import numba before this package: the folder is therefore also
set in ``numba.config`` when numba is already loaded, and in the environment, so that the
processes this one starts (the background compiler, local map workers, a local Ray instance) use
the same folder. numba keys every entry by the source file and the machine's CPU, so one folder
serves several installations and machines.

numba keys an entry by its own file only: a kernel that calls or inlines a kernel of another
module, or reads a constant imported from one, would be served stale after that module changed.
The folder therefore has one subfolder per version of the kernels' sources
(:func:`sources_version`: the modules that define kernels and the package modules they import),
and a change to any of them starts a new one. Older subfolders are left for the installations that
still use them.
"""

from __future__ import annotations

import hashlib
import os
import re
import sys
import tempfile
import warnings
from pathlib import Path

#: The environment variable that names the cache folder (numba's own).
CACHE_ENV = "NUMBA_CACHE_DIR"
#: The environment variable that sets the kernels' mode ("auto", "compiled" or "python"), read by
#: :mod:`~pmp_schema.jit.kernel` and passed to the background compiler.
MODE_ENV = "PMP_SCHEMA_KERNELS"


#: The package's root folder, whose modules :func:`sources_version` reads.
PACKAGE = Path(__file__).resolve().parents[1]
_IMPORT = re.compile(r"^\s*from (pmp_schema(?:\.\w+)*) import", re.MULTILINE)
_version: list[str] = []


def sources_version() -> str:
    """A digest of the kernels' sources: every module defining a kernel, and the package modules it imports.

    Read once per process (about 2 ms); the name of the cache subfolder (``src-`` and 12 hex digits).
    """
    if not _version:
        texts = {p: p.read_bytes() for p in sorted(PACKAGE.rglob("*.py"))}
        used = {p for p, text in texts.items() if b"@kernel" in text}
        for p in list(used):
            for name in _IMPORT.findall(texts[p].decode("utf-8", "replace")):
                module = PACKAGE.parent.joinpath(*name.split("."))
                used.update(m for m in (module.with_suffix(".py"), module / "__init__.py") if m in texts)
        digest = hashlib.sha1()
        for p in sorted(used):
            digest.update(str(p.relative_to(PACKAGE)).encode() + b"\0" + texts[p] + b"\0")
        _version.append(f"src-{digest.hexdigest()[:12]}")
    return _version[0]


class KernelCacheWarning(UserWarning):
    """The kernel cache folder cannot be written: the kernels are compiled again in every process."""


def user_folder() -> Path:
    """The user cache folder of the compiled kernels (platformdirs, else ``$XDG_CACHE_HOME`` or ``~/.cache``)."""
    try:
        import platformdirs
    except ImportError:  # pragma: no cover - platformdirs comes with pip's own dependencies nearly everywhere
        root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "pmp_schema"
    else:
        root = Path(platformdirs.user_cache_dir("pmp_schema", appauthor=False))
    return root / "kernels"


def writable(folder: Path) -> OSError | None:
    """None if ``folder`` exists (created if need be) and a file can be written in it, else the error."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
    except OSError as exc:
        return exc
    return None


def choose_folder() -> Path:
    """The cache folder of this process, checked writable; set for numba and for child processes.

    A folder that cannot be written is reported once (:class:`KernelCacheWarning`, naming it and the
    fix) and replaced by a temporary folder of this process: the kernels still compile once here,
    in the background, but again in every new process.
    """
    given = os.environ.get(CACHE_ENV)
    folder = Path(given).expanduser() if given else user_folder()
    if folder.name != sources_version():  # not set already by the process that started this one
        folder = folder / sources_version()
    error = writable(folder)
    if error is not None:
        fallback = Path(tempfile.mkdtemp(prefix="pmp_schema-kernels-"))
        warnings.warn(
            f"pmp_schema cannot write its compiled-kernel cache in {str(folder)!r} ({error.strerror or error}); "
            f"the kernels are compiled into {str(fallback)!r} for this process only, and again in every new "
            f"process. Set {CACHE_ENV} to a writable folder to compile them once.",
            KernelCacheWarning, stacklevel=3)
        folder = fallback
    os.environ[CACHE_ENV] = str(folder)
    numba = sys.modules.get("numba")
    if numba is not None:  # imported before this package: it read the variable already
        numba.config.CACHE_DIR = str(folder)
    return folder
