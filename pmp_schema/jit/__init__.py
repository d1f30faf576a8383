"""Compiled kernels that answer on first use (see :mod:`pmp_schema.jit.kernel` and :mod:`~pmp_schema.jit.background`).

Every numba function of the package is a :func:`kernel`. On a machine whose cache holds no compiled
kernels yet, the first calls run the kernels' plain Python functions while a background process
compiles them into the user cache folder (:mod:`~pmp_schema.jit.cache`), once per installation and
machine; later processes load them from there. ``PMP_SCHEMA_KERNELS=compiled`` compiles in the
calling process instead (numba's way), ``=python`` never compiles.

A new kernel is a module-level function of an importable module, decorated ``@kernel`` where numba
would have ``@njit(cache=True)``, ``@kernel(inline=True)`` for ``inline="always"`` and
``@kernel(waits=True)`` for a batch whose Python path runs long. Every numba function that a kernel
calls must be a kernel too: a plain ``njit`` function called from a kernel's Python path would
compile in the calling process.
"""

from pmp_schema.jit.cache import CACHE_ENV, MODE_ENV, KernelCacheWarning
from pmp_schema.jit.kernel import MODES, Kernel, kernel, mode, set_mode, uncompiled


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


__all__ = ["CACHE_ENV", "MODES", "MODE_ENV", "Kernel", "KernelCacheWarning", "cache_folder", "kernel", "mode",
           "set_mode", "uncompiled", "wait"]
