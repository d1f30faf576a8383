"""Reachability maps of a body schema: one covert reach per grid point, on one core or many."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from pmp_schema import checks
from pmp_schema.checks import finite_vector
from pmp_schema.errors import InvalidParameterError, UnknownFrameError
from pmp_schema.maps.backends import chunks, run_processes, run_serial
from pmp_schema.maps.grids import checked_resolution, grid, workspace_bounds
from pmp_schema.maps.reachability_map import ReachabilityMap
from pmp_schema.maps.recipe import SchemaRecipe, recipe_of
from pmp_schema.maps.work import MapSpec
from pmp_schema.modes import MODES
from pmp_schema.network import checks as network_checks
from pmp_schema.network.contributions import Obstacle, SelfCollision
from pmp_schema.progress import progress_bar
from pmp_schema.schema import BodySchema

#: Grids above which a map shows a progress bar unless told not to, by mode: some 30 s of reaches on one
#: core (measured on the iCub's arm, warm, 2 loaded cores: 0.6 ms a covert point, 0.8 ms an overt one,
#: 109 ms a paper one).
LONG_MAP = {"covert": 50_000, "overt": 40_000, "paper": 300}
#: Default separation of a pair of targets (m): hands 10 cm apart along the root's y axis.
DEFAULT_SEPARATION = (0.0, 0.1, 0.0)


def _effectors(schema: BodySchema, effector: str | Sequence[str]) -> tuple[str, ...]:
    names = (effector,) if isinstance(effector, str) else checks.names(effector, "effector")
    if len(names) not in (1, 2) or len(set(names)) != len(names):
        raise InvalidParameterError(f"a map is of one effector or a pair of two, got {effector!r}")
    for e in names:
        if e not in schema.effectors:
            raise UnknownFrameError(str(e), schema.effectors)
    return names


def _offsets(effectors: tuple[str, ...], separation: object | None) -> np.ndarray:
    if len(effectors) == 1:
        if separation is not None:
            raise InvalidParameterError("separation is for a pair of effectors (a bimanual map)")
        return np.zeros((1, 3))
    s = finite_vector(DEFAULT_SEPARATION if separation is None else separation, 3, "separation")
    return np.stack([s / 2, -s / 2])


def _rotations(effectors: tuple[str, ...], orientation: object | None) -> np.ndarray | None:
    if orientation is None:
        return None
    given = orientation if isinstance(orientation, Mapping) else {e: orientation for e in effectors}
    unknown = [e for e in given if e not in effectors]
    if unknown or len(given) != len(effectors):
        raise InvalidParameterError(f"orientation needs one rotation per effector of the map {list(effectors)}, "
                                    f"got keys {list(given)}")
    out = []
    for e in effectors:
        r = np.asarray(given[e], dtype=float)
        if r.shape != (3, 3) or not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
            raise InvalidParameterError(f"orientation of {e!r} must be a 3 x 3 rotation matrix, got {given[e]!r}")
        out.append(r)
    return np.array(out)


def _collision_fields(self_collision: object, obstacles: object) -> tuple:
    if not isinstance(self_collision, bool):
        raise InvalidParameterError(f"self_collision must be True or False, got {self_collision!r}")
    if isinstance(obstacles, Obstacle) or not all(isinstance(o, Obstacle) for o in obstacles):
        raise InvalidParameterError(f"obstacles must be a sequence of pmp.fields.Obstacle, got {obstacles!r}")
    return (*([SelfCollision()] if self_collision else []), *obstacles)


def reachability(
    schema: BodySchema,
    effector: str | Sequence[str],
    bounds: object | None = None,
    resolution: float = 0.02,
    orientation: object | None = None,
    backend: str = "local",
    workers: int | None = None,
    *,
    separation: object | None = None,
    q0: object | None = None,
    duration: float = 1.0,
    mode: str = "covert",
    address: str | None = None,
    recipe: SchemaRecipe | None = None,
    chunk_size: int | None = None,
    progress: bool | Callable[[int], None] | None = None,
    self_collision: bool = False,
    obstacles: Sequence[Obstacle] = (),
) -> ReachabilityMap:
    """Map where the body reaches: one reach per point of a grid, each from the same start.

    A point counts as reached when every effector ends within the tolerance of its target (and of
    its orientation, if given) with every joint inside its limits at every sample of the movement.

    Args:
        schema: the body schema (with a tool attached, its tip maps the tool's reach).
        effector: the effector, or a pair for a bimanual map: the pair's targets are the grid point
            plus and minus half of ``separation``.
        bounds: ((xmin, xmax), (ymin, ymax), (zmin, zmax)) in m; default a box around what the
            effectors reach in random configurations.
        resolution: grid spacing (m).
        orientation: a 3 x 3 target rotation for every effector, or effector -> rotation; None for
            position only.
        backend: "local" (this process, or ``workers`` processes) or "ray".
        workers: processes or Ray actors; None: this process for "local", every CPU of the cluster
            for "ray".
        separation: the pair's first target minus its second (m); default 10 cm along y.
        q0: start configuration of every reach (default: home).
        duration: movement time of each reach (s).
        mode: "covert" or "overt".
        address: a Ray cluster to join (``host:port``, ``ray://host:port`` or ``auto``), probed
            first with a timeout; default a local instance.
        recipe: how workers rebuild the schema; default inferred from the robot's name and tools.
        chunk_size: points per chunk sent to a worker.
        progress: show a progress bar (tqdm), or a function called with each chunk's point count;
            None (the default): a bar when the grid has more than :data:`LONG_MAP` points of the mode.
        self_collision: reach with :class:`~pmp_schema.fields.SelfCollision`; a point counts as
            reached only if no sample of its movement puts the body's geometry inside itself.
        obstacles: environment obstacles (:class:`~pmp_schema.fields.Obstacle`, e.g. the table as a
            box with ``links="all"``) every reach keeps out of; with links, a point counts as reached
            only if no sample puts those links' geometry inside them.

    Returns:
        The map.

    """
    from pmp_schema.maps.backends import check_backend

    t0 = time.perf_counter()
    check_backend(backend, workers, address)
    if not isinstance(mode, str) or mode not in MODES:
        raise InvalidParameterError(f"mode must be one of {sorted(MODES)}, got {mode!r}")
    duration = network_checks.duration(duration)
    effectors = _effectors(schema, effector)
    offsets = _offsets(effectors, separation)
    rotations = _rotations(effectors, orientation)
    start = schema.body.neutral() if q0 is None else schema.body.check_configuration(q0)
    if bounds is None:
        bounds = workspace_bounds(schema, effectors, offsets, resolution=checked_resolution(resolution))
    g = grid(bounds, resolution)
    fields = _collision_fields(self_collision, obstacles)
    spec = MapSpec(effectors, offsets, rotations, float(duration), mode, start, fields)
    points = g.points()
    parallel = backend == "ray" or (workers or 1) > 1
    if chunk_size is not None and (not isinstance(chunk_size, int) or chunk_size < 1):
        raise InvalidParameterError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    rebuilt = recipe_of(schema, recipe) if parallel else recipe
    if backend == "ray":  # joined or started before any progress is shown: its errors come first
        from pmp_schema.maps import ray_backend

        workers = ray_backend.connect(address, workers)
    # several chunks per worker keep them all busy to the end; small chunks keep the bar moving
    size = chunk_size or (max(1, min(256, math.ceil(len(points) / (4 * (workers or 2))))) if parallel else 256)
    parts = chunks(points, size)
    step, close = progress_bar(progress, len(points), unit="pt", desc="reachability", auto_above=LONG_MAP[mode])
    try:
        if backend == "ray":
            results = ray_backend.run_ray(rebuilt, spec, parts, int(workers), step)  # type: ignore[arg-type]
        elif parallel:
            results = run_processes(rebuilt, spec, parts, int(workers), step,  # type: ignore[arg-type]
                                    schema=schema)
        else:
            results = run_serial(schema, spec, parts, step)
    finally:
        close()
    meta = {"body": rebuilt.describe() if rebuilt is not None else schema.body.name, "duration": float(duration),
            "mode": mode, "orientation": None if rotations is None else rotations.tolist(), "backend": backend,
            "workers": workers, "q0": start.tolist(), "seconds": time.perf_counter() - t0,
            "cpu_seconds": sum(r.cpu_seconds for r in results), "self_collision": bool(self_collision),
            "obstacles": len(obstacles)}
    return ReachabilityMap(g, effectors, offsets, *(np.concatenate([getattr(r, a) for r in results])
                                                    for a in ("reached", "residual", "manipulability",
                                                              "limit_margin")), meta)
