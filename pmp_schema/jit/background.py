"""The background compiler: kernels compiled once into the cache by another process, loaded from it here.

When a kernel is first called with a new kind of arguments in "auto" mode, it asks for that
signature here: a request file goes into the cache folder's queue, and a compiler process
(``python -m pmp_schema.jit``, one at a time per folder, under a file lock) compiles every request
into numba's cache and marks it done. A watcher thread of this process waits for the marks and
loads the compiled code. Meanwhile the kernel answers in plain Python. The compiler builds each
signature twice: into numba's cache (for the "compiled" mode, and for machines without a C compiler)
and into an extension module of its own (:mod:`~pmp_schema.jit.aot`), which loads in about a
millisecond without numba, in the calling thread: a request already marked done (a filled cache)
is compiled from its first call on. Where the extension could not be built, the watcher loads the
signature from numba's cache (numba's import and set-up, about a second, then a few milliseconds per
signature) into a dispatcher that cannot compile. A compiler that outlives its process keeps
filling the cache for the next one; it runs at a lower priority than the processes it serves.
"""

from __future__ import annotations

import hashlib
import json
import os
import socket
import subprocess
import sys
import threading
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

from pmp_schema.files import atomic_write
from pmp_schema.jit import aot
from pmp_schema.jit.cache import MODE_ENV, choose_folder
from pmp_schema.jit.kinds import numba_types


class Kernel(Protocol):
    """What the background compiler reads of a :class:`pmp_schema.jit.kernel.Kernel` (it sits below it)."""

    name: str
    py_func: Callable[..., Any]
    options: dict[str, Any]
    fast: Any
    aot: dict
    kinds: set

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: no lock, compilers may overlap (numba's saves are atomic)
    fcntl = None

#: Compiler processes started in a row without a request marked done (they died) before giving up.
MAX_SPAWNS = 3
_POLL = 0.05  # s between the watcher's looks at the queue

_folder: Path | None = None
_lock = threading.RLock()
_pending: dict[str, tuple[Kernel, tuple]] = {}
_loaded: dict[str, list[tuple]] = {}  # per kernel name, the kinds loaded into its fast dispatcher
_wanted: set[str] = set()  # requests a call waits for: loaded first
_unbuilt: set[str] = set()  # requests whose extension would not load here: numba's cache serves them
_state = {"thread": None, "child": None, "started": 0, "fruitless": 0}


def folder() -> Path:
    """This process's cache folder (chosen, and checked writable, on first use)."""
    global _folder  # noqa: PLW0603 - once per process
    with _lock:
        if _folder is None:
            _folder = choose_folder()
        return _folder


def queue() -> Path:
    """The folder of the compiler's requests and marks, inside the cache folder."""
    path = folder() / "pmp_schema-requests"
    path.mkdir(exist_ok=True)
    return path


def new_dispatcher(k: Kernel):  # noqa: ANN201 - a numba dispatcher
    """A new numba dispatcher of the kernel's Python function, caching in this process's folder."""
    folder()  # before numba is imported, or set in its config if it was
    import numba

    return numba.njit(**k.options)(k.py_func)


def digest(k: Kernel, kinds: tuple) -> str:
    """The request's name: the kernel, its argument kinds, its source's version, this machine and Python."""
    source = Path(sys.modules[k.__module__].__file__ or "")
    st = source.stat()
    key = [k.name, kinds, str(source), st.st_mtime_ns, st.st_size, socket.gethostname(), sys.version,
           sys.executable]
    return hashlib.sha1(json.dumps(key).encode()).hexdigest()


def write_mark(path: Path, text: str) -> None:
    """Write a request or a mark of the queue, atomically but not flushed to the disk.

    Atomic: the compiler never reads half a request, nor the watcher half a mark. Not flushed: a mark
    lost with the machine costs one compilation again.
    """
    atomic_write(path, lambda f: f.write(text.encode("utf-8")), durable=False)


def load_built(name: str, k: Kernel, kinds: tuple) -> bool:
    """Load the extension built for request ``name`` into the kernel, if there is one; True once loaded."""
    path = queue() / f"{name}{aot.SUFFIX}"
    if name in _unbuilt or not path.exists():
        return False
    try:
        with _lock:  # the watcher and a call may load the same one
            k.aot[kinds] = aot.load(name, path)
    except (ImportError, OSError) as exc:
        _unbuilt.add(name)
        warnings.warn(f"pmp_schema: cannot load {path} ({exc}); {k.name} loads from numba's cache instead",
                      RuntimeWarning, stacklevel=2)
        return False
    return True


def request(k: Kernel, kinds: tuple) -> None:
    """Ask for the kernel compiled for arguments of these kinds; it is loaded here once compiled.

    A filled cache's extension is loaded at once, in this thread; anything else in the watcher's.
    """
    name = digest(k, kinds)
    q = queue()
    done = (q / f"{name}.done").exists()
    if done and load_built(name, k, kinds):
        return
    if not done and not (q / f"{name}.json").exists():
        write_mark(q / f"{name}.json", json.dumps({"kernel": k.name, "kinds": kinds}))
    with _lock:
        _pending[name] = (k, kinds)
        thread = _state["thread"]
        if thread is None or not thread.is_alive():
            thread = _state["thread"] = threading.Thread(target=_watch, name="pmp_schema-kernels", daemon=True)
            thread.start()


_compiled_here: dict[str, list[tuple]] | None = None  # kernel name -> kinds the queue marks compiled


def prefetch(kernels: list[Kernel]) -> None:
    """Start loading what the cache holds for the kernels already (a filled cache), before they are called."""
    global _compiled_here  # noqa: PLW0603 - the queue is read once per process
    from pmp_schema.jit.kinds import from_lists

    with _lock:
        if _compiled_here is None:
            _compiled_here = {}
            for mark in queue().glob("*.done"):
                try:
                    req = json.loads(mark.with_suffix(".json").read_text())
                except (OSError, ValueError):
                    continue
                _compiled_here.setdefault(req["kernel"], []).append(from_lists(req["kinds"]))
    for k in list(kernels):
        for kinds in _compiled_here.get(k.name, ()):
            name = digest(k, kinds)
            if (kinds not in k.kinds and (queue() / f"{name}.done").exists()  # this version's
                    and not (queue() / f"{name}{aot.SUFFIX}").exists()):  # an extension loads on first use
                k.kinds.add(kinds)
                request(k, kinds)


#: Longest wait for the load of a kernel the cache holds compiled (s); it runs in Python after that.
LOAD_TIMEOUT = 60.0


def loaded(k: Kernel, kinds: tuple) -> bool:
    """Wait for the load of the kernel's compiled code for these kinds if the cache holds it; True once loaded."""
    name = digest(k, kinds)
    if not (queue() / f"{name}.done").exists():
        return False  # to be compiled: the Python path serves meanwhile
    if load_built(name, k, kinds):
        with _lock:
            _pending.pop(name, None)
        return True
    end = time.monotonic() + LOAD_TIMEOUT
    with _lock:
        if name in _pending:
            _wanted.add(name)
    while time.monotonic() < end:
        with _lock:
            if name not in _pending:
                return True
        time.sleep(_POLL / 5)
    return False


def pending() -> int:
    """How many requested signatures are not loaded yet."""
    with _lock:
        return len(_pending)


def wait(timeout: float | None = None) -> bool:
    """Block until every requested kernel is compiled and loaded; False if ``timeout`` (s) ran out first."""
    end = None if timeout is None else time.monotonic() + timeout
    while pending():
        if end is not None and time.monotonic() > end:
            return False
        time.sleep(_POLL)
    return True


def _watch() -> None:
    try:
        _watch_queue()
    except Exception as exc:  # noqa: BLE001 - the kernels go on in Python; nobody waits for a dead watcher
        warnings.warn(f"pmp_schema: the compiled kernels cannot be loaded ({exc!r}); they run uncompiled",
                      RuntimeWarning, stacklevel=2)
        with _lock:
            _pending.clear()
            _state["thread"] = None


def _watch_queue() -> None:
    while True:
        with _lock:
            items = dict(_pending)
            if not items:
                _state["thread"] = None
                return
        q = queue()
        done = {n: v for n, v in items.items() if (q / f"{n}.done").exists()}
        for n, (k, kinds) in list(done.items()):
            if load_built(n, k, kinds):
                del done[n]
                with _lock:
                    _pending.pop(n, None)
                    _wanted.discard(n)
        failed = {n: v for n, v in items.items() if (q / f"{n}.failed").exists()}
        if done:
            _state["fruitless"] = 0
            _load(done)
        for n, (k, _) in failed.items():
            reason = (q / f"{n}.failed").read_text(errors="replace").strip().splitlines()[-1:]
            _give_up(n, f"compiling {k.name} failed ({' '.join(reason)}); it runs uncompiled")
        with _lock:
            waiting = [n for n in _pending if n not in done and n not in failed]
        if waiting and not _compiler_busy():
            if _state["fruitless"] >= MAX_SPAWNS:
                for n in waiting:
                    _give_up(n, f"the kernel compiler stopped without compiling {_pending[n][0].name} "
                                f"(see {q / 'compiler.log'}); it runs uncompiled")
            else:
                _spawn()
        time.sleep(_POLL)


def _give_up(name: str, message: str) -> None:
    warnings.warn(f"pmp_schema: {message}", RuntimeWarning, stacklevel=2)
    with _lock:
        _pending.pop(name, None)


def _load(done: dict[str, tuple[Kernel, tuple]]) -> None:
    """Load the compiled signatures into a fresh dispatcher per kernel, which then serves its calls.

    A kernel that a call waits for (:func:`loaded`) goes first, even if the call came while the
    others load: the rest stay pending for the watcher's next look.
    """
    by_kernel: dict[str, tuple[Kernel, dict[str, tuple]]] = {}
    for n, (k, kinds) in done.items():
        by_kernel.setdefault(k.name, (k, {}))[1][n] = kinds
    while by_kernel:
        with _lock:
            name = next((m for m, (_, ns) in by_kernel.items() if _wanted.intersection(ns)), None)
            if name is None and _wanted.intersection(_pending):
                return  # a call waits for a kernel outside this batch
        k, names = by_kernel.pop(name or next(iter(by_kernel)))
        _loaded.setdefault(k.name, []).extend(names.values())
        try:
            fast = new_dispatcher(k)
            for kinds in _loaded[k.name]:
                fast.compile(numba_types(kinds))  # from the cache; compiles here only if the cache lost it
            fast.disable_compile()
        except Exception as exc:  # noqa: BLE001 - any failure leaves the kernel uncompiled, and says so
            warnings.warn(f"pmp_schema: loading the compiled {k.name} failed ({exc}); it runs uncompiled",
                          RuntimeWarning, stacklevel=2)
        else:
            k.fast = fast
        with _lock:
            for n in names:
                _pending.pop(n, None)
                _wanted.discard(n)


def _compiler_busy() -> bool:
    child = _state["child"]
    if child is not None and child.poll() is None:
        return True
    if fcntl is None:  # pragma: no cover
        return False
    with open(queue() / "compiler.lock", "a") as fh:  # held by a compiler of any process
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            return True
        fcntl.flock(fh, fcntl.LOCK_UN)
    return False


def _spawn() -> None:
    """Start a compiler process on the queue, detached: it finishes its work if this process ends."""
    q = queue()
    root = str(Path(__file__).resolve().parents[2])  # the compiler imports this very copy of the package
    env = dict(os.environ, **{MODE_ENV: "compiled"})
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    with open(q / "compiler.log", "ab") as log:
        _state["child"] = subprocess.Popen(  # noqa: S603 - this interpreter, this package's module
            [sys.executable, "-m", "pmp_schema.jit", str(q)], env=env, stdin=subprocess.DEVNULL,
            stdout=log, stderr=log, start_new_session=True)
    _state["started"] += 1
    _state["fruitless"] += 1


def stop() -> None:
    """Stop the compiler process this process started, if it runs (its finished work stays in the cache)."""
    child = _state["child"]
    if child is not None and child.poll() is None:
        child.terminate()
        child.wait()
