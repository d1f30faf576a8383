"""Files the package writes: where they may go, checked before any work, and written atomically.

Every writer (saved maps and concept states, figures, pages) checks its path with
:func:`output_file` before it computes anything, then writes through :func:`atomic_write`: to a
temporary file in the target's own directory, flushed to the disk, then moved over the target with
``os.replace``. A write that fails part-way (a full disk, a file-size limit, an exception of the
writer) leaves the previous file as it was; the target keeps its file mode; the temporaries a killed
process left behind are removed by the next write to the same path.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

from pmp_schema.errors import InvalidParameterError, InvalidTypeError, MissingPathError


def output_file(value: object, what: str, *, suffix: str | None = None) -> Path:
    """The file a writer will write, checked before the work: a name in an existing, writable directory.

    Args:
        value: the path the caller gave (a string or a PathLike).
        what: what is written, for messages ("the map", "the figure").
        suffix: added when the name lacks it (e.g. ".npz").

    Raises:
        InvalidTypeError: not a path.
        InvalidParameterError: empty, a directory, or a name without a stem (".", "dir/").
        MissingPathError: the directory does not exist.

    """
    if not isinstance(value, str | os.PathLike) or not str(value).strip():
        raise InvalidTypeError(f"the path of {what} must be a file name, got {value!r}")
    text = os.fspath(value)
    p = Path(text)
    if text.endswith(("/", os.sep)) or p.name in ("", ".", "..") or p.is_dir():
        raise InvalidParameterError(f"the path of {what} must name a file, got the directory {text!r}")
    if suffix is not None and p.suffix != suffix:
        p = p.with_name(p.name + suffix)
        if p.is_dir():
            raise InvalidParameterError(f"the path of {what} must name a file, got the directory {str(p)!r}")
    folder = p.parent
    if not folder.is_dir():
        raise MissingPathError(f"cannot write {what} to {str(p)!r}: no directory {str(folder)!r}")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InvalidParameterError(f"cannot write {what} to {str(p)!r}: the directory {str(folder)!r} "
                                    "is not writable")
    return p


def input_file(value: object, what: str) -> Path:
    """A file to read: a path to an existing file (not a directory).

    Raises:
        InvalidTypeError: not a path.
        MissingPathError: nothing there (also a FileNotFoundError).
        InvalidParameterError: a directory.

    """
    if not isinstance(value, str | os.PathLike) or not str(value).strip():
        raise InvalidTypeError(f"the path of {what} must be a file name, got {value!r}")
    p = Path(value)
    if not p.exists():
        raise MissingPathError(f"no {what} at {str(p)!r}")
    if p.is_dir():
        raise InvalidParameterError(f"the path of {what} must name a file, got the directory {str(p)!r}")
    return p


def output_directory(value: object, what: str, *, create: bool = True) -> Path:
    """A directory to write into, checked before the work (the CLI's ``--out``), and created if missing.

    Args:
        value: the directory.
        what: its name in messages ("--out").
        create: False: only check that it exists and is writable, or could be created where the
            nearest existing parent is a writable directory.

    Raises:
        InvalidTypeError: not a path, or empty ("" would silently mean the current directory).
        InvalidParameterError: a file is in the way, or the directory cannot be created or written.

    """
    if not isinstance(value, str | os.PathLike) or not str(value).strip():
        raise InvalidTypeError(f"{what} must name a directory, got {value!r}")
    out = Path(value)
    for parent in (out, *out.parents):
        if parent.exists() and not parent.is_dir():
            raise InvalidParameterError(f"{what} {str(out)!r}: {str(parent)!r} is a file, not a directory")
    if not create:
        nearest = next(p for p in (out, *out.parents, Path(".")) if p.exists())
        if not os.access(nearest, os.W_OK | os.X_OK):
            raise InvalidParameterError(f"{what} {str(out)!r} cannot be written: {str(nearest)!r} is not writable")
        return out
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InvalidParameterError(f"{what} {str(out)!r} cannot be created: {exc.strerror}") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise InvalidParameterError(f"{what} {str(out)!r} is not writable")
    return out


def temporary_path(path: Path, *, suffix: str = "") -> Path:
    """A fresh temporary next to ``path``, named with this process's id so that a later write knows its owner.

    ``suffix`` ends the name, for writers that choose a format by it (Chromium's screenshots).
    """
    return path.parent / f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp{suffix}"


def remove_stale(path: Path) -> None:
    """Delete temporaries of ``path`` whose writing process no longer runs (it was killed mid-write)."""
    for tmp in path.parent.glob(f".{path.name}.*.tmp*"):
        pid = tmp.name.removeprefix(f".{path.name}.").split(".")[0]
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            tmp.unlink(missing_ok=True)
        except (PermissionError, OverflowError):  # alive under another user, or no valid pid at all
            continue


def _sync_directory(folder: Path) -> None:
    """Flush the directory entry of a replaced file (where the platform can open directories)."""
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def atomic_write(path: str | os.PathLike, write: Callable[[BinaryIO], None], *, durable: bool = True) -> Path:
    """Write a file by ``write(binary file object)``, all or nothing.

    Args:
        path: the target; check it first with :func:`output_file`.
        write: writes the whole content into the file object it is given.
        durable: flush the file and its directory entry to the disk before returning. Without it the
            write is still atomic for every reader, but may be lost if the machine (not the process)
            dies: for marks that are cheap to make again, such as the compiler's queue.

    Returns:
        The path written.

    Raises:
        OSError: the file system refused a step (a full disk, a file-size limit); so does any
            exception of ``write`` pass through. Either way the previous file at ``path`` is left
            intact and the temporary removed.

    """
    path = Path(path)
    remove_stale(path)
    mode = path.stat().st_mode & 0o7777 if path.is_file() else None
    tmp = temporary_path(path)
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # the umask applies, as to any new file
        with os.fdopen(fd, "wb") as f:
            write(f)
            if durable:
                f.flush()
                os.fsync(f.fileno())
        if mode is not None:
            os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    if durable:
        _sync_directory(path.parent)
    return path


def figure_file(value: object) -> Path:
    """:func:`output_file` for a figure: a name without a suffix gets ".png", as matplotlib would add."""
    named = isinstance(value, str | os.PathLike) and bool(Path(value).suffix)
    return output_file(value, "the figure", suffix=None if named else ".png")


def write_figure(fig: object, path: str | os.PathLike, *, dpi: float) -> Path:
    """Save a matplotlib figure atomically, in the format its suffix names (see :func:`figure_file`)."""
    p = figure_file(path)
    return atomic_write(p, lambda f: fig.savefig(f, format=p.suffix[1:], dpi=dpi))  # type: ignore[attr-defined]
