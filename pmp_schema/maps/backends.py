"""Where a map's chunks are evaluated: in this process, in local worker processes, or on Ray actors.

Every backend evaluates the same chunks with the same code and gathers them in grid order, so
their maps are identical. Workers never receive Pinocchio objects: each one builds its schema
from the map's recipe once and keeps it (and its compiled kernels) for every chunk it is sent.
"""

from __future__ import annotations

import atexit
import multiprocessing
import multiprocessing.pool
import os
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

import pmp_schema
from pmp_schema.errors import InvalidParameterError, PmpError
from pmp_schema.maps.recipe import SchemaRecipe
from pmp_schema.maps.work import ChunkResult, MapSpec, MapWorker, evaluate_chunk
from pmp_schema.schema import BodySchema

BACKENDS = ("local", "ray")
INSTALL_CLUSTER = "pip install 'pmp_schema[cluster]'"
Progress = Callable[[int], None]


class MissingExtraError(PmpError, ImportError):
    """An optional extra that a backend needs is not installed; the message names the install command."""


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
        # spawned, so that nothing of this process (threads, Pinocchio objects) is shared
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
                  progress: Progress) -> list[ChunkResult]:
    """Chunks spread over ``workers`` local processes, kept for the next map of the same recipe."""
    out: list[ChunkResult | None] = [None] * len(parts)
    pool = _process_pool(recipe, workers)
    for i, res in pool.imap_unordered(_evaluate_in_process, [(i, spec, p) for i, p in enumerate(parts)]):
        out[i] = res
        progress(len(parts[i]))
    return out  # type: ignore[return-value]


def _ray():  # noqa: ANN202 - the ray module, imported only when asked for
    try:
        import ray
    except ImportError as exc:
        raise MissingExtraError(f"backend='ray' needs Ray, the optional extra 'cluster': {INSTALL_CLUSTER}") from exc
    return ray


def _start_ray(ray, address: str | None, workers: int | None) -> None:  # noqa: ANN001
    if ray.is_initialized():
        return
    if address is not None:
        ray.init(address=address, log_to_driver=False)
        return
    # A local instance's workers import this very copy of pmp_schema, wherever it was imported from.
    package_root = str(Path(pmp_schema.__file__).resolve().parent.parent)
    path = os.pathsep.join(p for p in (package_root, os.environ.get("PYTHONPATH")) if p)
    ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False,
             runtime_env={"env_vars": {"PYTHONPATH": path}})


#: Ray actors kept between maps, by recipe: each built its schema once.
_actors: dict[tuple[str, str], list[object]] = {}


def _pool(ray, recipe: SchemaRecipe, n: int) -> list[object]:  # noqa: ANN001
    # the driver's node changes with every ray.init, so actors of a stopped instance are never probed
    key = (ray.get_runtime_context().get_node_id(), repr(recipe))
    kept = _actors.get(key, [])
    try:
        ray.get([a.ready.remote() for a in kept])
    except Exception:  # noqa: BLE001 - any failure of a probe means the actors are gone (e.g. ray.shutdown)
        kept = []
    if len(kept) < n:
        actor = ray.remote(num_cpus=1)(MapWorker)
        kept = kept + [actor.remote(recipe) for _ in range(n - len(kept))]
    _actors[key] = kept
    return kept[:n]


def run_ray(recipe: SchemaRecipe, spec: MapSpec, parts: Sequence[np.ndarray], workers: int | None,
            address: str | None, progress: Progress) -> list[ChunkResult]:
    """Chunks spread over Ray actors, one per worker; ``address`` joins a cluster, else a local instance starts.

    A Ray instance this starts keeps running for later maps, and so do the actors (one schema
    build per actor, not per map); ``ray.shutdown()`` stops both.
    """
    ray = _ray()
    _start_ray(ray, address, workers)
    n = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
    idle = list(_pool(ray, recipe, n))
    out: list[ChunkResult | None] = [None] * len(parts)
    pending: dict[object, object] = {}
    queue = list(enumerate(parts))
    while queue or pending:
        while idle and queue:
            i, p = queue.pop(0)
            a = idle.pop()
            pending[a.evaluate.remote(i, spec, p)] = a
        done, _ = ray.wait(list(pending), num_returns=1)
        for ref in done:
            idle.append(pending.pop(ref))
            i, res = ray.get(ref)
            out[i] = res
            progress(len(parts[i]))
    return out  # type: ignore[return-value]


def check_backend(backend: str, workers: int | None) -> None:
    """Raises InvalidParameterError for an unknown backend or a worker count below 1."""
    if backend not in BACKENDS:
        raise InvalidParameterError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise InvalidParameterError(f"workers must be a positive integer or None, got {workers!r}")
