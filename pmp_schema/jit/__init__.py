"""Compiled kernels that answer on first use (see :mod:`pmp_schema.jit.kernel` and :mod:`~pmp_schema.jit.background`).

Every numba function of the package is a :func:`kernel`. On a machine whose cache holds no compiled
kernels yet, the first calls run the kernels' plain Python functions while a background process
compiles them into the user cache folder (:mod:`~pmp_schema.jit.cache`), once per installation and
machine, both into numba's cache and into extension modules built ahead of time
(:mod:`~pmp_schema.jit.aot`); later processes load the extensions from there in a millisecond,
without numba (:func:`status` says what serves the kernels). ``PMP_SCHEMA_KERNELS=compiled`` compiles in the
calling process instead (numba's way), ``=python`` never compiles.

A new kernel is a module-level function of an importable module, decorated ``@kernel`` where numba
would have ``@njit(cache=True)``, ``@kernel(inline=True)`` for ``inline="always"`` and
``@kernel(waits=True)`` for a batch whose Python path runs long. Every numba function that a kernel
calls must be a kernel too: a plain ``njit`` function called from a kernel's Python path would
compile in the calling process. A caller that calls one kernel again and again with arguments of the
same kinds (a prepared plan's relaxation) wraps it in a :class:`DirectCall`, which enters the
compiled code without numba's dispatch.
"""

import sys
from typing import NamedTuple

from pmp_schema.jit.cache import CACHE_ENV, MODE_ENV, KernelCacheWarning
from pmp_schema.jit.direct import DirectCall
from pmp_schema.jit.kernel import MODES, Kernel, kernel, mode, set_mode, uncompiled


class Status(NamedTuple):
    """What serves this process's kernels (see :func:`status`)."""

    folder: str  #: the cache folder
    built: int  #: signatures served by extensions built ahead of time (:mod:`~pmp_schema.jit.aot`)
    loaded: int  #: signatures served by numba dispatchers (loaded from numba's cache, or compiled here)
    pending: int  #: signatures asked for and not loaded yet: their kernels run in Python meanwhile
    numba: bool  #: numba is imported in this process
    handed_over: bool  #: numba's dispatchers took over from the extensions (:mod:`~pmp_schema.jit.handover`)


def status() -> Status:
    """What serves this process's kernels: how many signatures are compiled, and how, and how many pending."""
    from pmp_schema.jit.background import pending
    from pmp_schema.jit.handover import handed_over
    from pmp_schema.jit.kernel import _CREATED

    built = sum(len(k.aot) for k in _CREATED)
    loaded = sum(len(k.fast.signatures) for k in _CREATED if k.fast is not None)
    return Status(cache_folder(), built, loaded, pending(), "numba" in sys.modules, handed_over())


def wait(timeout: float | None = None) -> bool:
    """Block until every kernel asked for so far is compiled and loaded; False if ``timeout`` (s) ran out.

    For a long job on a fresh installation: the compiled kernels are worth waiting for there.
    """
    from pmp_schema.jit.background import wait as _wait

    return _wait(timeout)


def cache_folder() -> str:
    """The folder the compiled kernels are kept in (``NUMBA_CACHE_DIR``, else the user cache folder)."""
    from pmp_schema.jit.background import folder

    return str(folder())


__all__ = ["CACHE_ENV", "MODES", "MODE_ENV", "DirectCall", "Kernel", "KernelCacheWarning", "Status", "cache_folder",
           "kernel", "mode", "set_mode", "status", "uncompiled", "wait"]
