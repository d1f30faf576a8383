"""Paper mode integrates the paper's Eq. 3 literally: checked against scipy's Radau on the same right-hand side."""

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import pmp_schema as pmp
from pmp_schema.network import TimeBaseGenerator
from pmp_schema.schema import PAPER_RANGE, PAPER_STIFFNESS


@pytest.fixture(scope="module")
def arm():
    body = pmp.robots.icub()
    return body, pmp.BodySchema(body, effectors=["r_hand"])


def _eq3(body, schema, target: np.ndarray):
    """q_dot = Gamma(t) A J^T K (x_T - x) + A tau_range(q), written here from Pinocchio alone."""
    model, data = body.model, body.model.createData()
    fid = model.getFrameId("r_hand")
    a = schema.network.admittance_full
    tbg = TimeBaseGenerator(1.0)
    m, k = PAPER_RANGE.margin, PAPER_RANGE.stiffness

    def rhs(t: float, q: np.ndarray) -> np.ndarray:
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        jac = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
        force = PAPER_STIFFNESS * (target - data.oMf[fid].translation)
        barrier = k * (np.maximum(body.lower + m - q, 0.0) - np.maximum(q - (body.upper - m), 0.0))
        return a * (float(tbg.gamma(t)) * jac.T @ force + barrier)

    return rhs


@settings(max_examples=4, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_paper_mode_follows_the_ode_solver_at_every_sample(arm, seed: int) -> None:
    body, schema = arm
    rng = np.random.default_rng(seed)
    target = schema.forward(body.random_configuration(rng, joints=body.group_joints(["waist", "right_arm"])))["r_hand"]
    q0 = body.neutral()
    r = schema.reach({"r_hand": target}, q0=q0, mode="paper")
    # Radau cannot step onto t = T, where the gate is infinite: every sample before it is compared
    sol = solve_ivp(_eq3(body, schema, target), (0.0, r.t[-2]), q0, method="Radau", rtol=1e-9, atol=1e-12,
                    t_eval=r.t[:-1])
    assert sol.success
    # where the exact flow presses through the barrier, paper mode's stops hold the joint: another flow
    assume(np.all(sol.y.T >= body.lower - 1e-9) and np.all(sol.y.T <= body.upper + 1e-9))
    x = np.array([body.frame_position(q, "r_hand") for q in sol.y.T])
    assert np.max(np.linalg.norm(x - r.x["r_hand"][:-1], axis=1)) < 0.5e-3
    np.testing.assert_allclose(r.gate[:-1], TimeBaseGenerator(1.0).gamma(r.t[:-1]))


def test_paper_mode_is_the_curved_isotropic_flow_the_default_straightens(arm) -> None:
    """Eq. 3's constant stiffness curves the path and peaks early; the normalised default does not."""
    body, schema = arm
    start = schema.forward(body.neutral())["r_hand"]
    target = start + np.array([0.05, 0.12, 0.10])
    paper = schema.reach({"r_hand": target}, mode="paper")
    overt = schema.reach({"r_hand": target}, mode="overt")
    assert paper.reached and overt.reached

    def deviation(r) -> float:  # largest distance from the chord, as a fraction of its length
        chord = target - start
        rel = r.x["r_hand"] - start
        along = rel @ chord / (chord @ chord)
        return float(np.max(np.linalg.norm(rel - np.outer(along, chord), axis=1)) / np.linalg.norm(chord))

    def peak(r) -> float:  # time of the largest hand speed (s), before the terminal hold's last sample
        return float(r.t[np.argmax(r.speed("r_hand")[:-1])])

    assert deviation(overt) < 0.02 < 0.05 < deviation(paper)
    assert abs(peak(overt) - 0.5) < 0.05 and peak(paper) < 0.45
