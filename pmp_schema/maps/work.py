"""One chunk of a map: covert reaches to grid points, and what each one says about the body there."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from pmp_schema.batch import reach_many
from pmp_schema.network.contributions import Contribution, Orientation
from pmp_schema.network.kinematics import compile_kinematics
from pmp_schema.schema import BodySchema

#: A movement counts as inside the limits down to this margin (fraction of a joint's range): rounding.
MARGIN_TOLERANCE = 1e-9


@dataclass(frozen=True)
class MapSpec:
    """What every worker of one map does with a grid point p: effector e reaches p + offsets[e].

    Attributes:
        effectors: the effectors that reach together.
        offsets: (E, 3) offset of each effector's target from the grid point (m).
        rotations: (E, 3, 3) target orientations, or None for position only.
        duration: movement time (s).
        mode: "covert" or "overt".
        q0: the start configuration of every reach (rad or m).
        fields: collision fields of every reach (``SelfCollision``, obstacles on the links): a point
            counts as reached only if the movement is collision free.

    """

    effectors: tuple[str, ...]
    offsets: np.ndarray
    rotations: np.ndarray | None
    duration: float
    mode: str
    q0: np.ndarray
    fields: tuple[Contribution, ...] = ()


@dataclass(frozen=True)
class ChunkResult:
    """Per grid point: reached, residual (m), manipulability (m^3) and joint-limit margin (fraction of range).

    ``cpu_seconds`` is the processor time the chunk took where it was evaluated (s): summed over a
    map and set against its wall time, it tells how much of the workers' CPUs the map got.
    """

    reached: np.ndarray
    residual: np.ndarray
    manipulability: np.ndarray
    limit_margin: np.ndarray
    cpu_seconds: float = 0.0


def manipulability(schema: BodySchema, effectors: tuple[str, ...], qs: np.ndarray) -> np.ndarray:
    """Yoshikawa's index sqrt(det(J J^T)) of each effector's position Jacobian, the smallest over effectors.

    Args:
        schema: the body schema.
        effectors: the effectors.
        qs: (N, nq) configurations.

    Returns:
        (N,) manipulability (m^3 per rad^3 for revolute chains): 0 at a singular configuration.

    """
    prog = compile_kinematics(schema.body.model)
    ws = prog.workspace(list(effectors))
    out = np.empty(qs.shape[0])
    for i, q in enumerate(qs):
        prog.evaluate(q, ws)
        jp = ws.jacobian[:, :3, :]
        dets = np.linalg.det(jp @ jp.transpose(0, 2, 1))
        out[i] = float(np.sqrt(max(0.0, float(dets.min()))))
    return out


def evaluate_chunk(schema: BodySchema, spec: MapSpec, points: np.ndarray) -> ChunkResult:
    """Reach every point of a chunk from ``spec.q0``; joint limits must hold at every sample."""
    t0 = time.process_time()
    targets = {e: points + spec.offsets[i] for i, e in enumerate(spec.effectors)}
    fields = list(spec.fields) + ([] if spec.rotations is None else [
        Orientation(e, rotation=spec.rotations[i]) for i, e in enumerate(spec.effectors)])
    batch = reach_many(schema, targets, q0=spec.q0, duration=spec.duration, fields=fields, mode=spec.mode)
    margin = batch.limit_margin
    inside = np.isnan(margin) | (margin >= -MARGIN_TOLERANCE)
    return ChunkResult(batch.reached & inside, batch.residual, manipulability(schema, spec.effectors, batch.q_final),
                       margin, time.process_time() - t0)


class MapWorker:
    """A worker of maps in another process: builds its schema from the recipe once, then evaluates chunks.

    The schema (and its compiled kernels) is kept for every later chunk, of this map or the next.

    Args:
        recipe: how to build the schema (a :class:`~pmp_schema.maps.recipe.SchemaRecipe`).

    """

    def __init__(self, recipe: object) -> None:
        self.schema = recipe.build()  # type: ignore[attr-defined]

    def ready(self) -> bool:
        """True: the worker answers (a liveness probe for a pool of remote workers)."""
        return True

    def evaluate(self, index: int, spec: MapSpec, points: np.ndarray) -> tuple[int, ChunkResult]:
        """The chunk's index and its result."""
        return index, evaluate_chunk(self.schema, spec, points)
