"""The floating effectors: one force-limited sphere per hand on three slide joints, driven along a path."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import mujoco
import numpy as np

from pmp_schema.world.effector import (
    MoveResult,
    as_path,
    check_duration,
    check_steps,
    effector_contacts,
    sample_path,
)
from pmp_schema.world.scene import AXES, EFFECTOR_PREFIX


class FloatingDrive:
    """The floating effectors' joints, servos and spheres in one MuJoCo model; runs their moves.

    Args:
        model: the compiled scene.
        radii: effector name -> radius of its contact sphere (m).
        parks: effector name -> its parking position (m).

    """

    def __init__(self, model: mujoco.MjModel, radii: Mapping[str, float], parks: Mapping[str, np.ndarray]) -> None:
        m = model
        self.radii, self.parks = dict(radii), dict(parks)
        self.geom = {n: m.geom(EFFECTOR_PREFIX + n).id for n in radii}
        self.qadr = {n: np.array([m.jnt_qposadr[m.joint(f"{EFFECTOR_PREFIX}{n}/{a}").id] for a in AXES])
                     for n in radii}
        self.pos_act = {n: np.array([m.actuator(f"{EFFECTOR_PREFIX}{n}/{a}").id for a in AXES]) for n in radii}
        self.vel_act = {n: np.array([m.actuator(f"{EFFECTOR_PREFIX}{n}/{a}/velocity").id for a in AXES])
                        for n in radii}

    def park_all(self, data: mujoco.MjData) -> None:
        """Put every effector at its parking spot, its servo holding it there."""
        for n, park in self.parks.items():
            data.qpos[self.qadr[n]] = park
            data.ctrl[self.pos_act[n]] = park

    def rest(self, data: mujoco.MjData) -> None:
        """Hold every effector still at its current target."""
        for n in self.radii:
            data.ctrl[self.vel_act[n]] = 0.0

    def move(self, model: mujoco.MjModel, data: mujoco.MjData, name: str, path: Any, *, duration: float,
             hold: float, geom_object: Mapping[int, str], bodies: Mapping[str, int]) -> MoveResult:
        """Drive one effector's servo target along a path (see :meth:`Tabletop.move_effector`)."""
        waypoints = as_path(path, start=data.ctrl[self.pos_act[name]])
        duration = check_duration(duration)
        hold = check_duration(hold, what="hold", allow_zero=True)
        dt = float(model.opt.timestep)
        check_steps(duration + hold, dt, what="duration + hold")
        targets, velocities = sample_path(waypoints, duration=duration, timestep=dt)
        start = {n: data.xpos[b].copy() for n, b in bodies.items()}
        touched: set[str] = set()
        peak = {"error": 0.0, "force": 0.0}
        for k in range(targets.shape[0]):
            self._step(model, data, name, targets[k], velocities[k], geom_object, touched, peak)
        for _ in range(round(hold / dt)):
            self._step(model, data, name, targets[-1], np.zeros(3), geom_object, touched, peak)
        data.ctrl[self.vel_act[name]] = 0.0
        # After mj_step the body poses lag the integrated state by one step; bring them up to date so
        # that what is read here equals what a restored snapshot reports. Forward does not alter the state.
        mujoco.mj_forward(model, data)
        return MoveResult(
            final_position=tuple(data.qpos[self.qadr[name]].tolist()),
            target=tuple(targets[-1].tolist()),
            max_tracking_error=peak["error"],
            max_contact_force=peak["force"],
            touched=tuple(n for n in bodies if n in touched),
            displacements={n: tuple((data.xpos[b] - start[n]).tolist()) for n, b in bodies.items()},
        )

    def park_path(self, data: mujoco.MjData, name: str) -> np.ndarray:
        """Straight up to the parking height from the current target, then across to the parking spot (m)."""
        here = data.ctrl[self.pos_act[name]].copy()
        park = self.parks[name]
        above = np.array([here[0], here[1], max(park[2], here[2])])
        return np.vstack([here, above, park])

    def _step(self, model: mujoco.MjModel, data: mujoco.MjData, name: str, target: np.ndarray,
              velocity: np.ndarray, geom_object: Mapping[int, str], touched: set[str],
              peak: dict[str, float]) -> None:
        data.ctrl[self.pos_act[name]] = target
        data.ctrl[self.vel_act[name]] = velocity
        mujoco.mj_step(model, data)
        err = data.qpos[self.qadr[name]] - data.ctrl[self.pos_act[name]]
        peak["error"] = max(peak["error"], float(np.sqrt(err @ err)))
        peak["force"] = max(peak["force"], effector_contacts(model, data, self.geom[name], geom_object, touched))
