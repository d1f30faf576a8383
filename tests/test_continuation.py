"""A missed reach with SelfCollision continued from where its closest attempt stopped, or last was clear."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ICUB_ARMS_OUT, posture
from hypothesis import given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema import attempts, continuation
from pmp_schema.continuation import CONTINUED

#: A collision-free posture of the iCub's waist and arms whose hands' positions every attempt from the start
#: misses, the margin 0 as well (the closest stops 10 mm short with the root link by the chest).
POSTURE = {"torso_pitch": -0.2837, "torso_roll": 0.3798, "torso_yaw": -0.5215, "l_shoulder_pitch": -0.6498,
           "l_shoulder_roll": 2.5438, "l_shoulder_yaw": 0.2248, "l_elbow": 0.783, "l_wrist_prosup": 0.6279,
           "l_wrist_pitch": -0.5352, "l_wrist_yaw": -0.1657, "r_shoulder_pitch": -0.6405, "r_shoulder_roll": 0.8832,
           "r_shoulder_yaw": 0.5221, "r_elbow": 0.1789, "r_wrist_prosup": -0.8261, "r_wrist_pitch": -0.8448,
           "r_wrist_yaw": -0.2145}


def test_a_reach_stopped_short_is_continued_from_where_it_stopped(icub: pmp.robots.Body, monkeypatch) -> None:
    schema = pmp.BodySchema(icub, effectors=["r_hand", "l_hand"])
    target = posture(icub, POSTURE)
    assert icub.self_collisions(target) == []
    start = posture(icub, ICUB_ARMS_OUT)
    goals = schema.forward(target)
    field = pmp.fields.SelfCollision(margin=0.01)
    with monkeypatch.context() as m:
        m.setattr(continuation, "continues", lambda *args, **kwargs: False)
        stopped = schema.reach(goals, q0=start, fields=[field])
    assert not stopped.reached and stopped.collision_free and CONTINUED not in stopped.changed
    r = schema.reach(goals, q0=start, fields=[field])
    assert r.reached and r.collision_free and CONTINUED in r.changed and r.attempts > stopped.attempts
    assert r.duration == pytest.approx(2 * stopped.duration) and np.all(np.diff(r.t) > 0)
    np.testing.assert_array_equal(r.q[0], start)
    assert min([c.distance for q in r.q for c in icub.distances(q)]) >= 0.0  # every sample and pair, exact (coal)
    assert all([r.error[e] <= 1e-3 for e in goals])
    for k in range(len(r.t)):  # both movements' effectors where their postures put them, the join's too
        for e, x in schema.forward(r.q[k]).items():
            np.testing.assert_allclose(r.x[e][k], x, atol=1e-9)
    assert r.tau.shape == r.q.shape and all([len(r.force[e]) == len(r.t) for e in goals])


def test_only_movements_that_follow_on_are_joined(icub: pmp.robots.Body) -> None:
    schema = pmp.BodySchema(icub, effectors=["r_hand"])
    start = icub.neutral()
    goal = {"r_hand": schema.forward(start)["r_hand"] + np.array([0.0, 0.0, 0.03])}
    first = schema.reach(goal, q0=start)
    with pytest.raises(ValueError, match="does not start where"):
        continuation.joined(first, first)
    then = schema.reach(goal, q0=first.q_final)
    both = continuation.joined(first, then)
    assert len(both.t) == len(first.t) + len(then.t) - 1 and both.collision_free is None
    np.testing.assert_array_equal(both.q[len(first.t) - 1], first.q_final)
    assert both.error == then.error and both.attempts == first.attempts + then.attempts


def test_a_miss_is_continued_only_near_with_a_self_collision_field_and_while_each_gets_closer(
        icub: pmp.robots.Body) -> None:
    schema = pmp.BodySchema(icub, effectors=["r_hand"])
    start = icub.neutral()
    far = schema.reach({"r_hand": schema.forward(start)["r_hand"] + np.array([0.0, 0.0, 0.05])}, q0=start, retries=0)
    assert far.reached
    field = [pmp.fields.SelfCollision()]

    def miss(residual: float, collision_free: bool | None = True):
        return far.updated(error={"r_hand": residual}, reached=False, collision_free=collision_free)

    assert continuation.continues(field, miss(0.05), np.inf)
    assert not continuation.continues([], miss(0.05), np.inf)  # no self-collision field: nothing holds it
    assert continuation.continues(field, miss(0.05, False), np.inf)  # its closest collided: from its last clear sample
    assert not continuation.continues(field, miss(0.05, None), np.inf)
    assert not continuation.continues(field, miss(continuation.WITHIN), np.inf)
    assert continuation.continues(field, miss(0.05), 0.05 / continuation.PROGRESS + 1e-9)
    assert not continuation.continues(field, miss(0.05), 0.05)  # a continuation that got no closer
    assert not continuation.continues(field, far.updated(collision_free=True), np.inf)  # reached


#: A posture whose hands' positions the first continuation misses too, closer than the reach it continued.
TWICE = {"torso_pitch": 0.4207, "torso_roll": -0.0905, "torso_yaw": 0.6268, "l_shoulder_pitch": -0.0857,
         "l_shoulder_roll": 2.7527, "l_shoulder_yaw": -0.6148, "l_elbow": 0.3631, "l_wrist_prosup": -0.1535,
         "l_wrist_pitch": -0.09, "l_wrist_yaw": -0.3597, "r_shoulder_pitch": -1.2171, "r_shoulder_roll": 1.0393,
         "r_shoulder_yaw": 1.3353, "r_elbow": 1.3816, "r_wrist_prosup": -0.3566, "r_wrist_pitch": -0.7563,
         "r_wrist_yaw": -0.3504}


def test_a_continuation_that_got_closer_is_continued_in_turn(icub: pmp.robots.Body, monkeypatch) -> None:
    schema = pmp.BodySchema(icub, effectors=["r_hand", "l_hand"])
    start = posture(icub, ICUB_ARMS_OUT)
    goals = schema.forward(posture(icub, TWICE))
    field = pmp.fields.SelfCollision(margin=0.01)
    with monkeypatch.context() as m:
        m.setattr(continuation, "CONTINUATIONS", 1)
        once = pmp.BodySchema(icub, effectors=["r_hand", "l_hand"]).reach(goals, q0=start, fields=[field])
    assert not once.reached and CONTINUED not in once.changed
    r = schema.reach(goals, q0=start, fields=[field])
    assert r.reached and r.collision_free and r.changed.count(CONTINUED) == 2
    assert r.duration == pytest.approx(3 * once.duration)  # three movements of the reach's duration each
    assert min([c.distance for q in r.q for c in icub.distances(q)]) >= 0.0
    assert schema.reach(goals, q0=start, fields=[field], retries=0).changed == ()  # the caller's relaxation alone


#: A posture whose hands' positions every attempt reaches through the root link in the chest (its root link
#: 0.4 mm from the chest: to full precision).
THROUGH = {"torso_pitch": 0.08894953283714907, "torso_roll": -0.14111507953829971, "torso_yaw": 0.03737130734755545,
           "l_shoulder_pitch": -1.397053384719102, "l_shoulder_roll": 0.24313901681516775,
           "l_shoulder_yaw": 0.3331488933277711, "l_elbow": 1.1912420589884678, "l_wrist_prosup": 0.7519599906335812,
           "l_wrist_pitch": -1.1064120127569776, "l_wrist_yaw": 0.38966611430630677,
           "r_shoulder_pitch": -0.8684361789207904, "r_shoulder_roll": 0.8022634239344036,
           "r_shoulder_yaw": 1.4407993345856869, "r_elbow": 0.39396663602214554, "r_wrist_prosup": 0.6126726614828084,
           "r_wrist_pitch": -0.5256882643827575, "r_wrist_yaw": 0.3225645564046829}


def test_a_reach_through_the_body_is_continued_from_its_last_sample_clear_of_it(icub: pmp.robots.Body,
                                                                                monkeypatch) -> None:
    schema = pmp.BodySchema(icub, effectors=["r_hand", "l_hand"])
    start = posture(icub, ICUB_ARMS_OUT)
    goals = schema.forward(posture(icub, THROUGH))
    field = pmp.fields.SelfCollision(margin=0.01)
    with monkeypatch.context() as m:
        m.setattr(continuation, "continues", lambda *args, **kwargs: False)
        through = schema.reach(goals, q0=start, fields=[field])
    assert not through.reached and through.collision_free is False
    inside = [bool(icub.self_collisions(q)) for q in through.q]
    first = inside.index(True)  # exact, sample by sample
    r = schema.reach(goals, q0=start, fields=[field])
    assert r.reached and r.collision_free and CONTINUED in r.changed
    np.testing.assert_array_equal(r.q[:first], through.q[:first])  # the colliding attempt up to its last clear sample
    assert not np.array_equal(r.q[first], through.q[first])
    assert not any([icub.self_collisions(q) for q in r.q])
    assert r.duration == pytest.approx(through.t[first - 1] + through.duration)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-0.05, 0.05, allow_nan=False), min_size=1, max_size=40))
def test_the_clear_samples_are_those_before_the_first_collision(distances: list[float]) -> None:
    d = np.array([np.inf, *distances])  # per sample; the first one's contacts are left out
    q = np.arange(len(d), dtype=float)[:, None]

    def check(qs: np.ndarray) -> float:  # as the verdict's: the least distance over the samples
        return float(np.min(d[: len(qs)]))

    n, distance = continuation.clear_samples(check, q)
    colliding = np.flatnonzero(d < 0.0)
    expected = int(colliding[0]) if len(colliding) else len(d)
    assert n == expected and distance == np.min(d[:expected])


#: A posture whose hands' positions the first attempts miss by 12 cm, beyond the near misses' 10 cm.
FAR = {"torso_pitch": -0.3511944515107666, "torso_roll": -0.5932328735282446, "torso_yaw": 0.7172591335877605,
       "l_shoulder_pitch": -1.6553272205290634, "l_shoulder_roll": 1.1182380424659684,
       "l_shoulder_yaw": 1.1792491019538542, "l_elbow": 0.3577626703418738, "l_wrist_prosup": 0.3002154525015337,
       "l_wrist_pitch": -0.7813095635575765, "l_wrist_yaw": 0.3889649957263353,
       "r_shoulder_pitch": -0.10427474023477301, "r_shoulder_roll": 1.278327685636822,
       "r_shoulder_yaw": 1.6502013260949302, "r_elbow": 1.5726442903664921, "r_wrist_prosup": -0.43744354427618654,
       "r_wrist_pitch": -0.5482105193247865, "r_wrist_yaw": 0.36651147006171186}


def test_a_far_miss_its_body_holds_gets_every_attempt_and_one_out_of_reach_does_not(icub: pmp.robots.Body,
                                                                                   monkeypatch) -> None:
    schema = pmp.BodySchema(icub, effectors=["r_hand", "l_hand"])
    start = posture(icub, ICUB_ARMS_OUT)
    goals = schema.forward(posture(icub, FAR))
    field = pmp.fields.SelfCollision(margin=0.01)
    with monkeypatch.context() as m:
        m.setattr(attempts.PreparedReach, "_held", lambda *args: False)
        gated = pmp.BodySchema(icub, effectors=["r_hand", "l_hand"]).reach(goals, q0=start, fields=[field])
    assert not gated.reached and gated.residual > 0.1 and gated.attempts == 4  # the first and the three retries
    plain = schema.reach(goals, q0=start)
    assert plain.reached  # without the field: the target is within the body's reach
    r = schema.reach(goals, q0=start, fields=[field])
    assert r.reached and r.collision_free and r.attempts > gated.attempts
    assert not any([icub.self_collisions(q) for q in r.q])
    beyond = {e: p + np.array([1.0, 0.0, 0.0]) for e, p in goals.items()}  # a metre on: out of every posture's reach
    out = schema.reach(beyond, q0=start, fields=[field])
    assert not out.reached and out.attempts == 4 and out.residual > 0.5


def test_a_batch_keeping_continued_rollouts_counts_their_movements(icub: pmp.robots.Body) -> None:
    schema = pmp.BodySchema(icub, effectors=["r_hand"])
    hand = schema.forward(icub.neutral())["r_hand"]
    per_row = {}
    for fields in ([], [pmp.fields.SelfCollision()]):
        with pytest.raises(pmp.errors.LimitExceededError, match=r"x (\d+) =") as info:
            pmp.batch.reach_many(schema, {"r_hand": np.broadcast_to(hand, (10**6, 3))}, fields=fields,
                                 rollouts=True)
        per_row[len(fields)] = int(info.value.args[0].split(" x ")[1].split(" ")[0])
    assert per_row[1] == continuation.movements([pmp.fields.SelfCollision()]) * per_row[0]
    assert continuation.movements([pmp.fields.SelfCollision()]) == 1 + continuation.CONTINUATIONS
    assert continuation.movements([]) == 1


#: A posture whose hands' positions a continuation reaches only with every attempt (52 mm short with its first).
HELD = {"torso_pitch": 0.8142666643325647, "torso_roll": 0.3637897854663096, "torso_yaw": 0.9547344753393463,
        "l_shoulder_pitch": -1.062160729825803, "l_shoulder_roll": 1.9849155873860487,
        "l_shoulder_yaw": -0.14508016260818235, "l_elbow": 1.1494791144247831, "l_wrist_prosup": 0.45277637231798185,
        "l_wrist_pitch": -0.5807140082889777, "l_wrist_yaw": -0.11494857525277014,
        "r_shoulder_pitch": -0.5242447932534777, "r_shoulder_roll": 2.5582909530169986,
        "r_shoulder_yaw": -0.46514707442867953, "r_elbow": 1.1311528921871377, "r_wrist_prosup": 0.4586153617248421,
        "r_wrist_pitch": -0.05145968108833254, "r_wrist_yaw": -0.2247504043012575}


def test_a_continuation_of_a_reach_its_body_holds_gets_every_attempt(icub: pmp.robots.Body, monkeypatch) -> None:
    start = posture(icub, ICUB_ARMS_OUT)
    field = pmp.fields.SelfCollision(margin=0.01)
    schema = pmp.BodySchema(icub, effectors=["r_hand", "l_hand"])
    goals = schema.forward(posture(icub, HELD))
    with monkeypatch.context() as m:
        m.setattr(attempts.PreparedReach, "_held", lambda *args: False)  # every continuation its first attempt alone
        first_only = pmp.BodySchema(icub, effectors=["r_hand", "l_hand"]).reach(goals, q0=start, fields=[field])
    assert not first_only.reached and first_only.collision_free
    r = schema.reach(goals, q0=start, fields=[field])
    assert r.reached and r.collision_free and CONTINUED in r.changed
    assert not any([icub.self_collisions(q) for q in r.q])
