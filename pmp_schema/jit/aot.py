"""Kernels compiled ahead of time: one small extension module per kernel and kind of arguments.

Loading a kernel from numba's cache takes numba's import and its compiler's set-up first (about a
second of CPU in each new process, before the first compiled call; measured in
``benchmarks/bench_first_use.py``). The background compiler therefore also builds each compiled
signature into an extension module of its own (numba's ahead-of-time compiler, ``numba.pycc``,
from the same typed function: the same machine code, its answers bit for bit those of the
dispatcher), which a new process imports in about a millisecond without numba.

An extension function checks none of its arguments' kinds beyond their item size, so it is only
ever called with arguments of the kinds it was built for (:class:`pmp_schema.jit.kernel.Kernel`
looks it up by them). Building needs a C compiler and linker (numba's toolchain, through
setuptools); where there is none, the kernels load from numba's cache as before.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import os
import shutil
import sys
import tempfile
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

#: The name of the one function each extension exports.
EXPORT = "run"
#: The suffix of an extension in the compiler's queue (a name of this package's choosing: it is
#: loaded by path, not found on ``sys.path``).
SUFFIX = ".so"


def module_name(request: str) -> str:
    """The extension module's name for a request (its digest): a Python identifier, unique per request."""
    return f"pmp_schema_kernel_{request}"


def build(dispatcher: Any, argtypes: tuple, request: str, path: Path) -> None:  # noqa: ANN401 - numba's
    """Build the dispatcher's function for ``argtypes`` into the extension ``path`` (atomically).

    The dispatcher is compiled for ``argtypes`` first (loaded from numba's cache where it is
    there): its signature gives the return type the extension needs.

    Raises:
        Exception: whatever numba's compiler or the C toolchain raise (no compiler, a type the
            extension cannot box): the caller records it and the kernel loads from numba's cache.

    """
    dispatcher.compile(argtypes)
    signature = dispatcher.overloads[argtypes].signature
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numba.pycc's notice that it will move to a package of its own
        from numba.pycc import CC

        cc = CC(module_name(request))
    build_dir = Path(tempfile.mkdtemp(prefix=".build-", dir=path.parent))
    try:
        cc.output_dir = str(build_dir)
        cc.export(EXPORT, signature)(dispatcher.py_func)
        cc.compile()
        (built,) = build_dir.glob(f"{module_name(request)}*")
        os.replace(built, path)  # atomic: a loader never imports half an extension
    finally:
        shutil.rmtree(build_dir, ignore_errors=True)


def load(request: str, path: Path) -> Callable[..., Any]:
    """The function of the extension ``path`` built for ``request``.

    Raises:
        ImportError: the file is not an extension this interpreter can import.

    """
    name = module_name(request)
    module = sys.modules.get(name)
    if module is None:
        loader = importlib.machinery.ExtensionFileLoader(name, str(path))
        spec = importlib.util.spec_from_file_location(name, str(path), loader=loader)
        if spec is None:
            raise ImportError(f"{path} is not an extension module", path=str(path))
        module = importlib.util.module_from_spec(spec)
        loader.exec_module(module)
        sys.modules[name] = module
    return getattr(module, EXPORT)
