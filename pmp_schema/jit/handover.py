"""numba's dispatchers take over from the extensions once a process has run for a while.

An ahead-of-time extension (:mod:`~pmp_schema.jit.aot`) loads in a millisecond, which is what a
new process's first calls need, but it cannot check its arguments' kinds, so every call looks them
up first; numba's dispatcher does that in C. Measured on the iCub arm's covert reach (one compiled
relaxation): 48 us a reach through the extension against 33 us through numba's dispatcher. A
process that is still computing :data:`DELAY` seconds after its first extension call therefore
imports numba in a background thread and loads, from numba's cache (which the background compiler
filled when it built the extensions), a dispatcher of every kernel that an extension serves; the
dispatcher serves its calls from then on, the extensions only kinds it lacks. Short runs never
import numba; a long one pays numba's import (about a second of CPU, shared with the caller's
thread) once.
"""

from __future__ import annotations

import threading
import warnings
from collections.abc import Iterable

from pmp_schema.jit.background import Kernel, new_dispatcher
from pmp_schema.jit.kinds import numba_types

#: Seconds after a process's first extension call at which numba's dispatchers are loaded.
DELAY = 10.0
_scheduled: list[threading.Timer] = []
_handed: list[int] = []  # kernels handed over, per hand-over


def handed_over() -> bool:
    """Whether numba's dispatchers have taken over from the extensions in this process."""
    return any(_handed)


def schedule(kernels: Iterable[Kernel]) -> None:
    """Hand the kernels over to numba's dispatchers :data:`DELAY` seconds from now (once per process)."""
    if not _scheduled:
        timer = threading.Timer(DELAY, hand_over, args=(kernels,))
        timer.daemon = True
        timer.name = "pmp_schema-handover"
        _scheduled.append(timer)
        timer.start()


def hand_over(kernels: Iterable[Kernel]) -> int:
    """Load a dispatcher for every kernel an extension serves, with the extensions' kinds; how many were loaded.

    A kernel whose dispatcher cannot be loaded (numba missing, its cache entry gone) stays with its
    extensions, and a warning says so.
    """
    count = 0
    for k in list(kernels):
        if k.fast is not None or not k.aot:
            continue
        try:
            fast = new_dispatcher(k)
            for kinds in list(k.aot):
                fast.compile(numba_types(kinds))  # from numba's cache: compiled there with the extension
            fast.disable_compile()
        except Exception as exc:  # noqa: BLE001 - the extensions go on serving: the answers are the same
            warnings.warn(f"pmp_schema: numba's dispatcher of {k.name} could not be loaded ({exc}); its "
                          "extensions go on serving it", RuntimeWarning, stacklevel=2)
            continue
        k.fast = fast
        count += 1
    _handed.append(count)
    return count
