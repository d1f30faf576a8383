"""Exact copies of a world's state, for honest "nothing changed" checks and for imagined copies."""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from pmp_schema.errors import InvalidParameterError

# Positions, velocities, servo targets, active welds and the solver's warm start: enough for the next
# step to be bit-identical to the one the original world would have taken.
_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION


@dataclass(frozen=True)
class WorldSnapshot:
    """An exact copy of a world's physical state; arrays are read-only.

    Attributes:
        state: MuJoCo's integration state (positions, velocities, controls, active welds, warm start).
        weld_poses: the welds' relative poses (they are set when a grasp engages).
        rng_state: the perception noise generator's state.

    """

    state: np.ndarray
    weld_poses: np.ndarray
    rng_state: dict[str, Any]


def take(model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> WorldSnapshot:
    """Copy a world's state into a :class:`WorldSnapshot`."""
    state = np.zeros(mujoco.mj_stateSize(model, _SPEC))
    mujoco.mj_getState(model, data, state, _SPEC)
    welds = model.eq_data.copy()
    state.setflags(write=False)
    welds.setflags(write=False)
    return WorldSnapshot(state=state, weld_poses=welds, rng_state=copy.deepcopy(rng.bit_generator.state))


def put(model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator, snap: WorldSnapshot) -> None:
    """Write a snapshot back into a world of the same layout.

    Raises:
        InvalidParameterError: the snapshot is not one, or comes from a world with another layout.

    """
    if (not isinstance(snap, WorldSnapshot) or snap.state.shape != (mujoco.mj_stateSize(model, _SPEC),)
            or snap.weld_poses.shape != model.eq_data.shape):
        raise InvalidParameterError("snapshot does not belong to a world with this layout")
    mujoco.mj_setState(model, data, snap.state, _SPEC)
    model.eq_data[:] = snap.weld_poses
    rng.bit_generator.state = copy.deepcopy(snap.rng_state)
    mujoco.mj_forward(model, data)
