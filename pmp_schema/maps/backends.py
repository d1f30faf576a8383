"""Where a map's chunks are evaluated: in this process or in local worker processes (Ray: ``ray_backend``).

Every backend evaluates the same chunks with the same code and gathers them in grid order, so
their maps are identical. Workers never receive Pinocchio objects: each one builds its schema
from the map's recipe once and keeps it (and its compiled kernels) for every chunk it is sent.
"""

from __future__ import annotations

import atexit
import multiprocessing
import multiprocessing.pool
import os
import sys
from collections.abc import Callable, Sequence

import numpy as np

from pmp_schema import jit
from pmp_schema.errors import InvalidParameterError, LimitExceededError
from pmp_schema.maps.recipe import SchemaRecipe
from pmp_schema.maps.work import ChunkResult, MapSpec, MapWorker, evaluate_chunk
from pmp_schema.schema import BodySchema

BACKENDS = ("local", "ray")
Progress = Callable[[int], None]


def chunks(points: np.ndarray, size: int) -> list[np.ndarray]:
    """Consecutive chunks of at most ``size`` points, in grid order."""
    return [points[i : i + size] for i in range(0, len(points), size)]


def run_serial(schema: BodySchema, spec: MapSpec, parts: Sequence[np.ndarray], progress: Progress) -> list[ChunkResult]:
    """Every chunk in this process, with the schema itself."""
    out = []
    for p in parts:
        out.append(evaluate_chunk(schema, spec, p))
        progress(len(p))
    return out


_worker: MapWorker | None = None


def _init_process(recipe: SchemaRecipe) -> None:
    global _worker  # noqa: PLW0603 - one worker per process, built once by the pool's initializer
    _worker = MapWorker(recipe)


def _evaluate_in_process(job: tuple[int, MapSpec, np.ndarray]) -> tuple[int, ChunkResult]:
    assert _worker is not None
    return _worker.evaluate(*job)


#: Local process pools kept between maps, by recipe and size: each process built its schema once.
_process_pools: dict[tuple[str, int], multiprocessing.pool.Pool] = {}


def _process_pool(recipe: SchemaRecipe, workers: int) -> multiprocessing.pool.Pool:
    key = (repr(recipe), workers)
    if key not in _process_pools:
        # spawned, so that nothing of this process (threads, Pinocchio objects) is shared; the
        # processes inherit the cache folder of the compiled kernels (set in the environment)
        jit.cache_folder()
        ctx = multiprocessing.get_context("spawn")
        _process_pools[key] = ctx.Pool(workers, initializer=_init_process, initargs=(recipe,))
    return _process_pools[key]


def close_process_pools() -> None:
    """Stop the worker processes kept for later maps (also done at exit)."""
    while _process_pools:
        _, pool = _process_pools.popitem()
        pool.terminate()
        pool.join()


atexit.register(close_process_pools)


def run_processes(recipe: SchemaRecipe, spec: MapSpec, parts: Sequence[np.ndarray], workers: int,
                  progress: Progress, *, schema: BodySchema | None = None) -> list[ChunkResult]:
    """Chunks spread over ``workers`` local processes, kept for the next map of the same recipe.

    A new pool's processes take a second or more each to start and build their schemas: until all
    of them are up, this process stands in for the missing ones with ``schema`` (if given),
    evaluating chunks from the end of the grid, then those handed out last, so that a small map is
    done before they are. The chunks are the same and gathered in grid order: the map is the same.
    """
    out: list[ChunkResult | None] = [None] * len(parts)
    pool = _process_pool(recipe, workers)
    todo = list(range(len(parts)))
    running: dict[int, multiprocessing.pool.AsyncResult] = {}
    up: set[int] = set()  # the processes that answered a probe: their initializer (the schema) is done
    probes = [pool.apply_async(os.getpid) for _ in range(workers)]
    probes[0].wait(0.05)  # a pool kept from an earlier map answers at once
    while todo or running:
        for probe in [p for p in probes if p.ready()]:
            probes.remove(probe)
            up.add(probe.get())
            if len(up) < workers:
                probes.append(pool.apply_async(os.getpid))  # one process may answer several probes
        for i in [i for i, r in running.items() if r.ready()]:
            _, out[i] = running.pop(i).get()
            progress(len(parts[i]))
        while todo and len(running) < 2 * len(up):  # two each: none waits for the next chunk
            i = todo.pop(0)
            running[i] = pool.apply_async(_evaluate_in_process, ((i, spec, parts[i]),))
        if schema is not None and len(up) < workers and (todo or running):
            # the last chunk not handed out, else the last one handed out to a process that has just
            # started (its answer, the same, is not waited for)
            i = todo.pop() if todo else max(running)
            running.pop(i, None)
            out[i] = evaluate_chunk(schema, spec, parts[i])
            progress(len(parts[i]))
        elif running or probes:
            next(iter(running.values()), probes[0] if probes else None).wait(0.01)
    return out  # type: ignore[return-value]


def available_cpus() -> int:
    """CPUs this process may run on (its affinity, where the platform has one)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def check_backend(backend: str, workers: int | None, address: str | None = None) -> None:
    """Refuse an unknown backend, a misplaced address, or a worker count below 1 or beyond the CPUs.

    Local processes, and the actors of a local Ray instance, are at most the CPUs available here
    (more would only wait for each other, each holding a schema); a cluster's CPUs are counted when
    it is joined (:func:`pmp_schema.maps.ray_backend.connect`).

    Raises:
        InvalidParameterError: an unknown backend, a worker count below 1 or a misplaced address.
        LimitExceededError: more local workers than CPUs available.

    """
    if backend not in BACKENDS:
        raise InvalidParameterError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise InvalidParameterError(f"workers must be a positive integer or None, got {workers!r}")
    cpus = available_cpus()
    ray = sys.modules.get("ray")
    joined = backend == "ray" and (address is not None or (ray is not None and ray.is_initialized()))
    if workers is not None and workers > cpus and not joined:
        where = "local processes" if backend == "local" else "actors of a local Ray instance"
        raise LimitExceededError(f"workers={workers} {where} exceed the {cpus} CPUs available (the limit)")
    if address is not None:
        if backend != "ray":
            raise InvalidParameterError(f"address={address!r} is a Ray cluster's: it needs backend='ray'")
        from pmp_schema.maps.ray_backend import host_port

        host_port(address)
