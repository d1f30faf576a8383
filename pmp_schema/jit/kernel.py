"""The ``kernel`` decorator: a numba function that answers at once, compiled or not.

A :class:`Kernel` is called like the ``numba.njit`` function it wraps, and numba sees it as that
function inside other kernels (it types it through ``_numba_type_`` and inlines it through
``targetoptions`` and ``py_func``). Called from Python, it runs

- ``"compiled"`` mode: the numba dispatcher, compiling in this process on first use (numba's way;
  also the mode of kernels defined in a script or a notebook, which another process cannot import);
- ``"python"`` mode: its plain Python function;
- ``"auto"`` mode (the default): the compiled code once it is loaded (an extension built ahead of
  time, :mod:`~pmp_schema.jit.aot`, looked up by the arguments' kinds; else numba's dispatcher from
  its cache), else the plain Python function, while a background process compiles it into the cache
  (:mod:`~pmp_schema.jit.background`).

A call that starts in Python stays in Python: the kernels it calls in turn (its ``py_func`` calls them
through their module globals, which are Kernels) run their Python functions too, so that one answer
never mixes the two paths. The Python functions are numba's own sources run by CPython and numpy:
the same operations in the same order; the tests compare both paths on the same plans.
"""

from __future__ import annotations

import functools
import inspect
import os
import sys
import threading
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import numpy as np

from pmp_schema.errors import InvalidParameterError
from pmp_schema.jit.cache import MODE_ENV
from pmp_schema.jit.kinds import kinds

#: The modes of every kernel (see :data:`~pmp_schema.jit.cache.MODE_ENV`).
MODES = ("auto", "compiled", "python")


class _NotLoaded(Exception):  # noqa: N818 - not an error: the compiled code for a call is not loaded
    """No compiled code is loaded for these arguments (an exception of its own: the kernel's may be any)."""


class _Local(threading.local):
    python = False  # inside a call that runs in Python: every kernel it calls does too


_LOCAL = _Local()
_CREATED: list[Kernel] = []  # every kernel of this process
_STARTED: list[bool] = []  # non-empty once a kernel was called in "auto" mode
_HANDING_OVER: list[bool] = []  # non-empty once an extension served a call (see pmp_schema.jit.handover)


def mode() -> str:
    """The kernels' mode, from :data:`MODE_ENV` (default "auto")."""
    value = os.environ.get(MODE_ENV, "auto") or "auto"
    if value not in MODES:
        raise InvalidParameterError(f"{MODE_ENV} must be one of {MODES}, got {value!r}")
    return value


def set_mode(value: str) -> None:
    """Set the kernels' mode for this process and the processes it starts (see :data:`MODE_ENV`)."""
    if value not in MODES:
        raise InvalidParameterError(f"the kernels' mode must be one of {MODES}, got {value!r}")
    os.environ[MODE_ENV] = value


@contextmanager
def uncompiled() -> Iterator[None]:
    """Every kernel called in this thread within the block runs its plain Python function."""
    before, _LOCAL.python = _LOCAL.python, True
    try:
        with np.errstate(all="ignore"):
            yield
    finally:
        _LOCAL.python = before


def in_python() -> bool:
    """Whether this thread is inside a call that runs in Python (:func:`uncompiled`, or a kernel's Python path)."""
    return _LOCAL.python


def _unmatched(exc: TypeError) -> bool:
    """The loaded compiled code has no version for the call's kinds of argument (numba's error)."""
    return str(exc).startswith("No matching definition")


class Kernel:
    """A numba function with a plain Python path (see the module docstring); made by :func:`kernel`."""

    def __init__(self, py_func: Callable, options: dict, *, waits: bool | Callable[..., bool] = False) -> None:
        functools.update_wrapper(self, py_func)
        self.py_func = py_func
        self.options = {"cache": True, **options}
        self.waits = waits  # called with arguments the cache holds compiled, it waits for their load
        self._dispatcher = None  # compiles on demand: typing inside other kernels, "compiled" mode
        self.fast = None  # compiled, loaded from the cache, compilation disabled ("auto" mode)
        self.aot: dict = {}  # argument kinds -> the function built ahead of time for them ("auto" mode)
        self.kinds: set = set()  # the argument kinds already asked of the background compiler
        _CREATED.append(self)
        if _STARTED:  # kernels imported after the first call: what the cache holds of them loads now
            from pmp_schema.jit.background import prefetch

            prefetch([self])

    @property
    def dispatcher(self):  # noqa: ANN201 - a numba Dispatcher, whose import this module avoids
        """The numba dispatcher (created on first use; numba is imported then)."""
        if self._dispatcher is None:
            from pmp_schema.jit.background import new_dispatcher

            self._dispatcher = new_dispatcher(self)
        return self._dispatcher

    @property
    def targetoptions(self) -> dict:
        """Numba's options of the dispatcher (read by numba's inliner)."""
        return self.dispatcher.targetoptions

    @property
    def _numba_type_(self):  # noqa: ANN202 - numba's typeof reads it: the kernel is its dispatcher there
        from numba.core import types

        return types.Dispatcher(self.dispatcher)

    @property
    def importable(self) -> bool:
        """The background compiler can import the kernel (not one of a script's or a notebook's own)."""
        module = sys.modules.get(self.__module__)
        return self.__module__ != "__main__" and getattr(module, "__file__", None) is not None

    @property
    def name(self) -> str:
        """module:qualname, as the background compiler finds it."""
        return f"{self.__module__}:{self.__qualname__}"

    @property
    def loaded(self) -> bool:
        """Some compiled code of the kernel is loaded in this process (for some kinds of arguments)."""
        return self.fast is not None or bool(self.aot)

    def entry(self, args: tuple) -> Callable | None:
        """The compiled function that serves arguments of exactly the kinds of ``args``, entered without dispatch.

        numba's entry point of the version compiled for their types, else the extension built for
        their kinds; None when neither is loaded. It checks nothing of what it is given beyond the
        item sizes: call it only with arguments of these kinds (:class:`~pmp_schema.jit.direct.DirectCall`).
        """
        found = kinds(args)
        if found is None:
            return None
        if self.fast is not None:
            from pmp_schema.jit.kinds import numba_types

            compiled = self.fast.overloads.get(numba_types(found))
            if compiled is not None:
                return compiled.entry_point
        return self.aot.get(found)

    def __reduce__(self) -> str:
        return self.__qualname__  # pickled by reference, as a function

    def __repr__(self) -> str:
        return f"<kernel {self.name}>"

    def __call__(self, *args, **kwargs):  # noqa: ANN002, ANN003, ANN204 - whatever the kernel takes
        """The kernel's answer: compiled when loaded (or in "compiled" mode), else from its Python function."""
        if not _LOCAL.python:
            fast = self.fast
            if fast is not None:  # as _fast, without its frame: a covert reach pays it per call
                try:
                    return fast(*args, **kwargs)
                except TypeError as exc:
                    if not _unmatched(exc):
                        raise
            try:
                return self._fast(args, kwargs, dispatched=fast is not None)
            except _NotLoaded:  # a kind of argument not compiled yet: asked for in _slow
                pass
        return self._slow(args, kwargs)

    def _fast(self, args: tuple, kwargs: dict, *, dispatched: bool = False):  # noqa: ANN202
        """The loaded compiled code's answer; _NotLoaded if it has none for these arguments.

        ``dispatched``: numba's dispatcher was tried already and had none.
        """
        fast = self.fast
        if fast is not None and not dispatched:
            try:
                return fast(*args, **kwargs)
            except TypeError as exc:
                if not _unmatched(exc):
                    raise
        if self.aot:
            bound = args if not kwargs else inspect.signature(self.py_func).bind(*args, **kwargs).args
            built = self.aot.get(kinds(bound))  # it checks no kinds itself: only ever called with its own
            if built is not None:
                if not _HANDING_OVER:  # a process that runs on gets numba's faster dispatch later
                    _HANDING_OVER.append(True)
                    from pmp_schema.jit.handover import schedule

                    schedule(_CREATED)
                return built(*bound)
        raise _NotLoaded(self.name)

    def _slow(self, args: tuple, kwargs: dict):  # noqa: ANN202
        if _LOCAL.python:
            return self.py_func(*args, **kwargs)
        current = mode()
        if current == "compiled" or not self.importable:
            self.fast = self.dispatcher  # numba's own dispatch from now on: it compiles what it lacks
            return self.fast(*args, **kwargs)
        if current == "auto":
            from pmp_schema.jit.background import loaded, prefetch, request

            bound = args if not kwargs else inspect.signature(self.py_func).bind(*args, **kwargs).args
            found = kinds(bound)
            try:
                if not _STARTED:  # the first call: a filled cache loads in the background from now on,
                    _STARTED.append(True)  # (not at import: the loading would slow the imports down)
                    prefetch(_CREATED)
                if found is not None and found not in self.kinds:
                    self.kinds.add(found)
                    request(self, found)
                    if found in self.aot:  # a filled cache's extension, loaded just now
                        return self._fast(args, kwargs)
                waits = self.waits(*args, **kwargs) if callable(self.waits) else self.waits
                if found is not None and waits and loaded(self, found):
                    return self._fast(args, kwargs)
            except _NotLoaded:  # its load failed (and said so): the Python path
                pass
            except OSError as exc:  # the queue in the cache folder: the answer does not depend on it
                warnings.warn(f"pmp_schema: cannot ask for {self.name} compiled ({exc}); it runs uncompiled",
                              RuntimeWarning, stacklevel=3)
        _LOCAL.python = True
        try:
            with np.errstate(all="ignore"):  # as compiled: numba's arithmetic wraps and overflows silently
                return self.py_func(*args, **kwargs)
        finally:
            _LOCAL.python = False


def kernel(func: Callable | None = None, /, *, inline: bool = False,
           waits: bool | Callable[..., bool] = False) -> Kernel | Callable[[Callable], Kernel]:
    """Make ``func`` a :class:`Kernel`: ``numba.njit(cache=True)``, with a plain Python path.

    Args:
        func: the function (nopython-compatible).
        inline: inline it into the kernels that call it (numba's ``inline="always"``).
        waits: for a kernel whose Python path can run long (a batch), True or a function of the
            call's arguments that says when: then, if the cache holds it compiled for the call's
            arguments, the call waits for the load (about a second, once per process) instead of
            running in Python; it still runs in Python while it is being compiled.

    """
    options = {"inline": "always"} if inline else {}

    def wrap(f: Callable) -> Kernel:
        return Kernel(f, options, waits=waits)

    return wrap if func is None else wrap(func)
