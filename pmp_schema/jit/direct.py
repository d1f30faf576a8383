"""A kernel called again and again with arguments of the same kinds: its compiled code entered directly.

numba's dispatcher finds the compiled version of a call from its arguments' types on every call; for
the covert reach's relaxation, whose arguments include tuples of arrays (the kinematic program, the
goals, the volume fields), that is 1.5 us of dispatch on a call of 15 us. A :class:`DirectCall`
finds the compiled function once, from the kinds of its first compiled call's arguments
(:meth:`~pmp_schema.jit.kernel.Kernel.entry`), and calls it directly from then on: numba's entry
point (the function its dispatcher calls once it has chosen), or the extension built ahead of time
(:mod:`~pmp_schema.jit.aot`). The machine code is the same, so the answers are bit for bit those of
the dispatcher. Neither checks what it is given beyond its item sizes, so a DirectCall is only for a
caller that passes arguments of the same kinds on every call: the prepared arrays of one plan, and
arrays it makes itself.

Inside :func:`~pmp_schema.jit.uncompiled` (and inside a kernel that runs in Python) the call runs
the kernel's Python function, as the kernel itself does there.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from pmp_schema.jit.kernel import _LOCAL, Kernel, in_python

#: Compiled calls after which a DirectCall that found no entry stops looking (then it calls the
#: kernel, dispatched, as before): numba chose a version of other types (a conversion), or the
#: kinds are of a value :mod:`~pmp_schema.jit.kinds` does not describe.
MAX_LOOKUPS = 3


class DirectCall:
    """The kernel's call, through its compiled entry once it is loaded for the first call's kinds.

    Args:
        kernel: the kernel; every call must pass arguments of the kinds of the first compiled one.

    """

    __slots__ = ("_entry", "_lookups", "kernel")

    def __init__(self, kernel: Kernel) -> None:
        self.kernel = kernel
        self._entry: Callable[..., Any] | None = None
        self._lookups = 0

    def __call__(self, *args: Any) -> Any:  # noqa: ANN401 - whatever the kernel returns
        """The kernel's answer for ``args`` (positional: the entry points take no keywords)."""
        entry = self._entry
        if entry is not None and not _LOCAL.python:  # (in_python(), without its frame: a covert reach pays it)
            return entry(*args)
        out = self.kernel(*args)
        if entry is None and self._lookups < MAX_LOOKUPS and self.kernel.loaded and not in_python():
            self._lookups += 1  # counted only once compiled code is loaded: a kernel still compiling keeps looking
            self._entry = self.kernel.entry(args)
        return out

    @property
    def direct(self) -> bool:
        """Whether the calls enter the compiled code directly (found after a compiled call)."""
        return self._entry is not None
