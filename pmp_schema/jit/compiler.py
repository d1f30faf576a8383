"""The compiler process: every request of a queue compiled into numba's cache and into an extension.

``python -m pmp_schema.jit QUEUE`` runs :func:`compile_queue`; :mod:`pmp_schema.jit.background`
writes the requests, starts this process and loads what it marks done.
"""

from __future__ import annotations

import importlib
import json
import os
import traceback
from pathlib import Path

from pmp_schema.jit import aot
from pmp_schema.jit.background import fcntl, write_mark
from pmp_schema.jit.kinds import from_lists, numba_types

#: How much lower the compiler's priority is than its caller's (``os.nice``): the first calls it
#: serves in Python meanwhile get the CPU first.
NICENESS = 10


def compile_queue(q: Path) -> int:
    """The compiler process: compile every request of the queue not yet marked, oldest first; 0 when done."""
    if hasattr(os, "nice"):
        os.nice(NICENESS)
    with open(q / "compiler.lock", "a") as lock:
        if fcntl is not None:
            fcntl.flock(lock, fcntl.LOCK_EX)  # one compiler per folder; the next one finds the work done
        write_mark(q / "compiler.pid", str(os.getpid()))  # which process compiles (for a look, or to stop it)
        tried: set[Path] = set()
        while True:
            todo = [p for p in q.glob("*.json") if p not in tried and not p.with_suffix(".done").exists()
                    and not p.with_suffix(".failed").exists()]
            if not todo:
                return 0
            for path in sorted(todo, key=lambda p: p.stat().st_mtime_ns):
                tried.add(path)
                try:
                    req = json.loads(path.read_text())
                    module, qualname = req["kernel"].split(":")
                    obj = importlib.import_module(module)
                    for part in qualname.split("."):
                        obj = getattr(obj, part)
                    argtypes = numba_types(from_lists(req["kinds"]))
                    obj.dispatcher.compile(argtypes)
                except Exception:  # noqa: BLE001 - recorded for the process that asked
                    write_mark(path.with_suffix(".failed"), traceback.format_exc())
                    continue
                try:  # before the mark: a process that finds it done loads the extension
                    aot.build(obj.dispatcher, argtypes, path.stem, path.with_suffix(aot.SUFFIX))
                except Exception:  # noqa: BLE001 - numba's cache serves this signature instead
                    write_mark(path.with_suffix(".unbuilt"), traceback.format_exc())
                write_mark(path.with_suffix(".done"), req["kernel"])
