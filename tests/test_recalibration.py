"""A missed reach with SelfCollision, tried again with its spheres' slack measured where it stopped."""

from __future__ import annotations

import numpy as np
import pytest

import pmp_schema as pmp
from pmp_schema import attempts
from pmp_schema.recalibration import WHAT

#: A collision-free posture of the iCub's waist and arms whose hands' positions the calibrated spheres
#: alone miss (their relaxations end 5-21 mm short, the arms against a chest they do not touch).
POSTURE = {"torso_pitch": -0.0891, "torso_roll": -0.1928, "torso_yaw": 0.969, "l_shoulder_pitch": -1.4564,
           "l_shoulder_roll": 1.8313, "l_shoulder_yaw": -0.1043, "l_elbow": 0.8069, "l_wrist_prosup": -0.7368,
           "l_wrist_pitch": -0.1465, "l_wrist_yaw": 0.3049, "r_shoulder_pitch": -0.3343, "r_shoulder_roll": 0.9223,
           "r_shoulder_yaw": 0.648, "r_elbow": 0.6462, "r_wrist_prosup": 0.8367, "r_wrist_pitch": -0.5753,
           "r_wrist_yaw": 0.2778}


def _posture(body: pmp.robots.Body, values: dict[str, float]) -> np.ndarray:
    q = body.neutral()
    for name, value in values.items():
        q[body.joint_names.index(name)] = value
    return q


def test_a_reach_held_by_conservative_spheres_is_recalibrated_and_reaches(icub: pmp.robots.Body,
                                                                          monkeypatch) -> None:
    schema = pmp.BodySchema(icub, effectors=["r_hand", "l_hand"])
    target = _posture(icub, POSTURE)
    assert icub.self_collisions(target) == []
    start = _posture(icub, {"l_shoulder_roll": 0.8, "r_shoulder_roll": 0.8})  # the arms out of the chest
    goals = schema.forward(target)
    field = pmp.fields.SelfCollision(margin=0.01)
    with monkeypatch.context() as m:
        m.setattr(attempts, "RECALIBRATIONS", 0)
        plain = schema.reach(goals, q0=start, fields=[field])
    assert not plain.reached and plain.residual > 0.005
    r = schema.reach(goals, q0=start, fields=[field])
    assert r.reached and r.collision_free and WHAT in r.changed and r.attempts > plain.attempts
    assert all([icub.self_collisions(q) == [] for q in r.q])  # every sample, exact (coal)
    assert all([r.error[e] <= 1e-3 for e in goals])


def test_calibration_postures_are_checked(icub: pmp.robots.Body) -> None:
    with pytest.raises(pmp.errors.InvalidParameterError, match="calibrated_at"):
        pmp.fields.SelfCollision(calibrated_at="home")
    with pytest.raises(pmp.errors.InvalidParameterError, match=r"calibrated_at\[1\]"):
        pmp.fields.SelfCollision(calibrated_at=(icub.neutral(), [0.0, np.nan]))
    field = pmp.fields.SelfCollision(calibrated_at=(icub.neutral()[:3],))
    assert hash(field) == hash(pmp.fields.SelfCollision(calibrated_at=[tuple(icub.neutral()[:3])]))
    schema = pmp.BodySchema(icub, effectors=["r_hand"])
    with pytest.raises(pmp.errors.InvalidParameterError, match=r"calibrated_at\[0\]"):
        schema.reach({"r_hand": schema.forward(icub.neutral())["r_hand"]}, fields=[field])
