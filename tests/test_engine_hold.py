"""The terminal hold settles residuals, stops where the joints leave no way down the error, and with contact rows
never leaps and never goes up the error (both loops of the engine alike)."""

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

import pmp_schema as pmp
from pmp_schema.modes import COVERT
from pmp_schema.network import Obstacle
from pmp_schema.network.engine import compiled, kernels
from pmp_schema.robots.hand_depth import sparing
from pmp_schema.world.scene import Table

#: A push stroke of the iCub's left hand across its body (a world's exploration, recorded, its end moved onto the
#: thin part): the table kept out of every link but the left hand, the part kept out of all; the hand ends behind
#: its path, and the hold's Gauss-Newton step along the contact rows would move a joint 1.4 rad.
START = np.array([0.5311564, 0.67705, 0.8485193, -0.928622, 0.2578284, 0.3207575, 0.0959932, -0.3243963, -0.2264766,
                  -0.2988721, -0.6848062, 0.5029092, 0.5189385, 0.3129138, -0.31054, -0.4805335, -0.2683348])
STROKE = np.array([[-0.2690364, 0.0924918, -0.0565393], [-0.3507, 0.286, -0.136]])


@pytest.fixture(scope="module")
def stroke():
    body = pmp.robots.icub()
    schema = pmp.BodySchema(body, effectors=["r_hand", "l_hand"])
    fields = [sparing(Table().obstacle(), body, "l_hand"),
              Obstacle.box((-0.27016, 0.30951, -0.1225), (0.03028, 0.03028, 0.0075), links="all", effectors=())]
    return schema, fields


def _follow(schema, fields, **settings):
    st = pmp.network.RelaxationSettings(steps=50, tracking_rate=500.0, **settings) if settings else None
    return schema.follow({"l_hand": STROKE}, q0=START, duration=0.5, fields=fields, settings=st)  # follow's own


def test_the_hold_with_contacts_moves_no_joint_further_than_its_bound(stroke, monkeypatch) -> None:
    schema, fields = stroke
    fast = _follow(schema, fields)
    assert not fast.reached  # the stroke is not followed: the flow ends behind its path, and says so
    at_t = float(_follow(schema, fields, terminal_iterations=0).error["l_hand"])  # where the hold began
    assert float(fast.error["l_hand"]) <= at_t  # the hold goes down the error or stays
    steps, bounded_into = [], kernels.bounded_into

    def recorded(q, new, limit):  # each of the Python loop's hold steps, as long as it is taken
        out = bounded_into(q, new, limit)
        steps.append((out, float(np.max(np.abs(new - q)))))
        return out

    monkeypatch.setattr(kernels, "bounded_into", recorded)
    monkeypatch.setattr(compiled, "loop_arrays", lambda *args: None)
    schema._prepared.clear()
    slow = _follow(schema, fields)
    np.testing.assert_array_equal(fast.t, slow.t)
    np.testing.assert_allclose(fast.q, slow.q, rtol=0, atol=1e-9)
    bound = kernels.GN_STEP
    assert any(long for long, _ in steps)  # the hold had a step to shorten
    assert max(size for _, size in steps) <= bound + 1e-12
    monkeypatch.setattr(kernels, "bounded_into", bounded_into)
    monkeypatch.setattr(kernels, "descends", lambda err, err_new: True)  # every shortened step taken
    schema._prepared.clear()
    assert float(_follow(schema, fields).error["l_hand"]) > at_t + 1e-3  # the shortened step leads off the path
    monkeypatch.setattr(kernels, "GN_STEP", np.inf)  # the Python loop's hold unbounded: the leap the bound stops
    schema._prepared.clear()
    leapt = _follow(schema, fields)
    assert float(np.max(np.abs(leapt.q[-1] - leapt.q[-2]))) > 5 * bound


def test_a_step_is_bounded_along_its_own_direction() -> None:
    q, new = np.zeros(3), np.array([0.5, -0.1, 0.05])
    assert kernels.bounded_into(q, new, 0.2)
    np.testing.assert_allclose(new, [0.2, -0.04, 0.02])
    short = np.array([0.1, 0.0, -0.2])
    assert not kernels.bounded_into(q, short, 0.2)
    np.testing.assert_array_equal(short, [0.1, 0.0, -0.2])


def _pressed_on_a_limit(schema, terminal_iterations: int) -> np.ndarray:
    """z1's hand towards the pose of its home posture with joint4 0.6 rad past its upper limit, no retries."""
    body = schema.body
    q = body.neutral()
    q[3] = body.upper[3] + 0.6
    data = body.model.createData()
    pin.framesForwardKinematics(body.model, data, q)
    settings = replace(COVERT, position_tolerance=1e-5, angle_tolerance=1e-5, terminal_iterations=terminal_iterations)
    r = schema.reach({"gripperMover": data.oMf[body.frame_id("gripperMover")].copy()}, settings=settings, retries=0)
    assert not r.reached and r.q_final[3] == body.upper[3]  # pressed on the limit, 2 cm and 0.48 rad short
    return r.q_final


def test_a_hold_that_no_longer_moves_down_the_error_stops_in_both_loops(monkeypatch) -> None:
    schema = pmp.BodySchema(pmp.robots.example_robot("z1"), effectors=["gripperMover"])
    fast = _pressed_on_a_limit(schema, 20)
    np.testing.assert_array_equal(fast, _pressed_on_a_limit(schema, 400))  # stopped by the stall, not the count
    monkeypatch.setattr(compiled, "loop_arrays", lambda *args: None)
    schema._prepared.clear()
    slow = _pressed_on_a_limit(schema, 20)  # the Python loop (Pinocchio's kinematics: round-off apart) stops too
    np.testing.assert_array_equal(slow, _pressed_on_a_limit(schema, 400))
    np.testing.assert_allclose(slow, fast, rtol=0, atol=1e-9)
    monkeypatch.setattr(kernels, "stalled", lambda *args: False)  # without the rule the hold creeps on
    creeping = [_pressed_on_a_limit(schema, t) for t in (20, 400)]
    assert not np.array_equal(creeping[0], creeping[1])
    assert float(np.max(np.abs(creeping[1] - fast))) < 1e-4  # by micro-radians: the verdict cannot change
