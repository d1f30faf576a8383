"""The Ray backend of maps: chunks on Ray actors, each of which builds its schema once and keeps it.

``ray.init()`` starts a local instance unless an address joins an existing cluster. An address is
probed first, with a timeout: Ray itself retries an address where no head answers for many minutes.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pmp_schema import jit
from pmp_schema.errors import ClusterConnectionError, InvalidParameterError, LimitExceededError, MissingExtraError
from pmp_schema.jit import CACHE_ENV
from pmp_schema.maps.backends import Progress, available_cpus
from pmp_schema.maps.recipe import SchemaRecipe
from pmp_schema.maps.work import ChunkResult, MapSpec, MapWorker

#: How long joining a cluster may take before its address counts as unreachable (s).
CONNECT_TIMEOUT = 60.0
#: A driver that joins the cluster at argv[1] and leaves.
_PROBE = "import sys, ray; ray.init(address=sys.argv[1], log_to_driver=False); ray.shutdown()"


def _ray():  # noqa: ANN202 - the ray module, imported only when asked for
    try:
        import ray
    except ImportError as exc:
        raise MissingExtraError("backend='ray'", extra="cluster", module="ray") from exc
    return ray


def host_port(address: str) -> tuple[str, int] | None:
    """Host and port of a ``host:port`` or ``ray://host:port`` address; None for ``auto`` (found by Ray).

    Raises:
        InvalidParameterError: any other form.

    """
    if not isinstance(address, str):
        raise InvalidParameterError(f"a Ray address is a string ('host:port', 'ray://host:port' or 'auto'), "
                                    f"got {address!r}")
    if address == "auto":
        return None
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not (sep and host and port.isdigit() and 0 < int(port) < 65536):
        raise InvalidParameterError(f"a Ray address is 'host:port', 'ray://host:port' or 'auto', got {address!r}")
    return host.strip("[]"), int(port)


def check_reachable(address: str, *, timeout: float = CONNECT_TIMEOUT) -> None:
    """Raises ClusterConnectionError unless a Ray driver joins the cluster at ``address`` within ``timeout`` (s).

    A refused or unroutable address fails at once. Anything else that accepts connections there
    (a proxy, another service) Ray would retry for many minutes, so a driver in a child process
    tries to join, and is killed when the time is up.
    """
    target = host_port(address)
    if target is not None:
        try:
            socket.create_connection(target, timeout=min(timeout, 5.0)).close()
        except OSError as exc:
            raise ClusterConnectionError(f"no Ray cluster answers at {address!r} (nothing accepts connections: "
                                         f"{exc.strerror or exc}); start one with `ray start --head` or check "
                                         "the address") from None
    try:
        subprocess.run([sys.executable, "-c", _PROBE, address], capture_output=True, text=True, timeout=timeout,
                       check=True)
    except subprocess.TimeoutExpired:
        raise ClusterConnectionError(f"no Ray cluster answers at {address!r} (a Ray driver could not join it "
                                     f"within {timeout:g} s); check the address and that a head runs there") from None
    except subprocess.CalledProcessError as exc:
        last = (exc.stderr.strip().splitlines() or ["no message"])[-1]
        raise ClusterConnectionError(f"no Ray cluster answers at {address!r} (joining failed: {last})") from None


def _start_ray(ray, address: str | None, workers: int | None) -> None:  # noqa: ANN001
    if ray.is_initialized():
        return
    if address is not None:
        check_reachable(address)
        try:
            ray.init(address=address, log_to_driver=False)
        except ConnectionError as exc:
            raise ClusterConnectionError(f"cannot join the Ray cluster at {address!r}: {exc}") from None
        return
    # A local instance's workers import this very copy of pmp_schema, wherever it was imported from,
    # and load its compiled kernels from this process's cache folder.
    package_root = str(Path(__file__).resolve().parents[2])  # the directory that holds pmp_schema/
    path = os.pathsep.join(p for p in (package_root, os.environ.get("PYTHONPATH")) if p)
    # every CPU of the machine, and never fewer than asked for: a later map with more workers
    # would otherwise wait forever for actors that the instance has no CPU for
    ray.init(num_cpus=None if workers is None else max(workers, available_cpus()), include_dashboard=False,
             log_to_driver=False, runtime_env={"env_vars": {"PYTHONPATH": path, CACHE_ENV: jit.cache_folder()}})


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


def connect(address: str | None, workers: int | None) -> int:
    """Join the cluster at ``address``, or start a local instance, unless Ray runs already; the actors to use.

    A Ray instance this starts keeps running for later maps, and so do the actors (one schema
    build per actor, not per map); ``ray.shutdown()`` stops both. An instance already initialised
    in this process is used as it is.

    Returns:
        ``workers``, or every CPU of the cluster if None.

    Raises:
        MissingExtraError: Ray is not installed.
        ClusterConnectionError: nothing answers at ``address``.
        LimitExceededError: more workers than the cluster has CPUs.

    """
    ray = _ray()
    _start_ray(ray, address, workers)
    cpus = int(ray.cluster_resources().get("CPU", 0))
    if workers is not None and workers > cpus:
        # an actor takes one CPU: the ones beyond the cluster's would wait forever, and their chunks too
        raise LimitExceededError(f"workers={workers} Ray actors need {workers} CPUs; the cluster has {cpus} "
                                 "(the limit)")
    return workers or max(1, cpus)


def run_ray(recipe: SchemaRecipe, spec: MapSpec, parts: Sequence[np.ndarray], workers: int,
            progress: Progress) -> list[ChunkResult]:
    """Chunks spread over ``workers`` Ray actors of the instance that :func:`connect` joined or started."""
    ray = _ray()
    idle = list(_pool(ray, recipe, workers))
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
