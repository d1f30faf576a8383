"""A missed reach with SelfCollision, tried again with its spheres' slack measured where it stopped."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ICUB_ARMS_OUT, posture

import pmp_schema as pmp
from pmp_schema import attempts, continuation, recalibration
from pmp_schema.recalibration import LOWERED, WHAT

#: A collision-free posture of the iCub's waist and arms whose hands' positions the calibrated spheres
#: alone miss (their relaxations end 5-21 mm short, the arms against a chest they do not touch).
POSTURE = {"torso_pitch": -0.0891, "torso_roll": -0.1928, "torso_yaw": 0.969, "l_shoulder_pitch": -1.4564,
           "l_shoulder_roll": 1.8313, "l_shoulder_yaw": -0.1043, "l_elbow": 0.8069, "l_wrist_prosup": -0.7368,
           "l_wrist_pitch": -0.1465, "l_wrist_yaw": 0.3049, "r_shoulder_pitch": -0.3343, "r_shoulder_roll": 0.9223,
           "r_shoulder_yaw": 0.648, "r_elbow": 0.6462, "r_wrist_prosup": 0.8367, "r_wrist_pitch": -0.5753,
           "r_wrist_yaw": 0.2778}


def test_a_reach_held_by_conservative_spheres_is_recalibrated_and_reaches(icub: pmp.robots.Body,
                                                                          monkeypatch) -> None:
    schema = pmp.BodySchema(icub, effectors=["r_hand", "l_hand"])
    target = posture(icub, POSTURE)
    assert icub.self_collisions(target) == []
    start = posture(icub, ICUB_ARMS_OUT)  # the arms out of the chest
    goals = schema.forward(target)
    field = pmp.fields.SelfCollision(margin=0.01)
    with monkeypatch.context() as m:
        m.setattr(attempts, "RECALIBRATIONS", 0)
        m.setattr(recalibration, "lowers", lambda fields: False)  # nor the round with margin 0
        m.setattr(continuation, "continues", lambda *args, **kwargs: False)  # nor the continuation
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


#: A collision-free posture whose hands' positions every recalibrated round misses with a 10 mm margin
#: (the right shoulder's first link held against the upper arm, 2 mm apart, at the clearance it started with).
CLOSE_POSTURE = {"torso_pitch": 0.6071, "torso_roll": 0.1153, "torso_yaw": 0.8474, "l_shoulder_pitch": -0.8033,
                 "l_shoulder_roll": 2.0466, "l_shoulder_yaw": 1.3726, "l_elbow": 0.208, "l_wrist_prosup": -0.3178,
                 "l_wrist_pitch": 0.0637, "l_wrist_yaw": 0.3008, "r_shoulder_pitch": -1.5831,
                 "r_shoulder_roll": 1.2546, "r_shoulder_yaw": 0.8111, "r_elbow": 0.3828, "r_wrist_prosup": -0.749,
                 "r_wrist_pitch": -0.4695, "r_wrist_yaw": 0.354}


def test_a_reach_the_margin_holds_off_is_tried_with_margin_zero_and_judged_on_contact(icub: pmp.robots.Body,
                                                                                      monkeypatch) -> None:
    schema = pmp.BodySchema(icub, effectors=["r_hand", "l_hand"])
    target = posture(icub, CLOSE_POSTURE)
    assert icub.self_collisions(target) == []
    start = posture(icub, ICUB_ARMS_OUT)
    goals = schema.forward(target)
    field = pmp.fields.SelfCollision(margin=0.01)
    with monkeypatch.context() as m:
        m.setattr(recalibration, "lowers", lambda fields: False)
        m.setattr(continuation, "continues", lambda *args, **kwargs: False)
        held = schema.reach(goals, q0=start, fields=[field])
    assert not held.reached and held.collision_free and LOWERED not in held.changed
    r = schema.reach(goals, q0=start, fields=[field])
    assert r.reached and r.collision_free and LOWERED in r.changed and r.attempts > held.attempts
    assert min([c.distance for q in r.q for c in icub.distances(q)]) >= 0.0  # every sample and pair, exact (coal)
    assert all([r.error[e] <= 1e-3 for e in goals])


def test_only_self_collision_fields_with_a_margin_are_lowered() -> None:
    kept, table = pmp.fields.SelfCollision(margin=0.02, stiffness=3.0), pmp.fields.Obstacle.box((0, 0, 0), (1, 1, 1))
    assert recalibration.lowers([table, kept]) and not recalibration.lowers([table])
    assert not recalibration.lowers([pmp.fields.SelfCollision(margin=0.0)])
    lowered = recalibration.without_margin([table, kept])
    assert lowered[0] is table and lowered[1] == pmp.fields.SelfCollision(margin=0.0, stiffness=3.0)
