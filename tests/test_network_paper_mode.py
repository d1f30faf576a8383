"""Paper mode integrates the paper's Eq. 3 literally: checked against scipy's Radau on the same right-hand side.

The reference flow is written here from Pinocchio alone, the TBG's gate included: q_dot = A (Gamma(t) J^T K
(x_T - x) + tau_range(q)), with the joint range's barrier torque, and the joint stops as the projection of
the flow onto the box of the limits: a joint on a limit that the flow pushes outwards stays there (with a
diagonal A and K = k I, a stopped joint leaves the others' velocities as they are, which is what the
engine's stops do when c1 = 1, the isotropic spring's value). Cases in which the range acts are kept,
and both a one-arm and the bimanual network are compared.
"""

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import pmp_schema as pmp
from pmp_schema.schema import PAPER_RANGE, PAPER_STIFFNESS

CASES = {"arm": (["r_hand"], ["waist", "right_arm"]), "bimanual": (["r_hand", "l_hand"], ["waist", "right_arm",
                                                                                             "left_arm"])}


@pytest.fixture(scope="module")
def body() -> pmp.robots.Body:
    return pmp.robots.icub()


@pytest.fixture(scope="module")
def schemas(body) -> dict[str, pmp.BodySchema]:
    return {name: pmp.BodySchema(body, effectors=effs) for name, (effs, _) in CASES.items()}


def _gamma(t: float, duration: float = 1.0) -> float:
    """The TBG's gate for alpha = 1: xi_dot / (1 - xi), xi = 10 s^3 - 15 s^4 + 6 s^5, s = t / T.

    Written without the cancellation of 1 - xi near T: 1 - xi = (1 - s)^3 (1 + 3 s + 6 s^2) and
    xi_dot = 30 s^2 (1 - s)^2 / T, so Gamma = 30 s^2 / (T (1 - s) (1 + 3 s + 6 s^2)).
    """
    s = min(max(t / duration, 0.0), 1.0)
    return 30.0 * s**2 / (duration * (1.0 - s) * (1.0 + 3.0 * s + 6.0 * s**2))


def _eq3(body, schema, targets: dict[str, np.ndarray]):
    """The right-hand side of the projected flow (see the module's docstring)."""
    model, data = body.model, body.model.createData()
    frames = {e: model.getFrameId(e) for e in targets}
    a = schema.network.admittance_full
    m, k = PAPER_RANGE.margin, PAPER_RANGE.stiffness
    lo, hi = body.lower, body.upper

    def rhs(t: float, q: np.ndarray) -> np.ndarray:
        q = np.clip(q, lo, hi)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        tau = k * (np.maximum(lo + m - q, 0.0) - np.maximum(q - (hi - m), 0.0))
        for e, fid in frames.items():
            jac = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
            tau = tau + _gamma(t) * jac.T @ (PAPER_STIFFNESS * (targets[e] - data.oMf[fid].translation))
        dq = a * tau
        dq[((q >= hi) & (dq > 0)) | ((q <= lo) & (dq < 0))] = 0.0  # the stops: no motion out of the box
        return dq

    return rhs


#: Seed of targets whose paper-mode flow presses joints onto their stops (bimanual) and into the barrier.
RANGE_SEED = 0


def _targets(body, schema, case: str, seed: int) -> dict[str, np.ndarray]:
    effectors, groups = CASES[case]
    x = schema.forward(body.random_configuration(np.random.default_rng(seed), joints=body.group_joints(groups)))
    return {e: x[e] for e in effectors}


@pytest.mark.parametrize("case", list(CASES))
@settings(max_examples=3, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
@example(seed=RANGE_SEED)
def test_paper_mode_follows_the_ode_solver_at_every_sample(body, schemas, case: str, seed: int) -> None:
    schema = schemas[case]
    targets = _targets(body, schema, case, seed)
    q0 = body.neutral()
    r = schema.reach(targets, q0=q0, mode="paper")
    # no solver steps onto t = T, where the gate is infinite: every sample before it is compared; an
    # explicit Runge-Kutta pair, as the stops make the right-hand side discontinuous (Radau takes 40x longer)
    sol = solve_ivp(_eq3(body, schema, targets), (0.0, r.t[-2]), q0, method="RK45", rtol=1e-8, atol=1e-10,
                    t_eval=r.t[:-1])
    assert sol.success
    qs = np.clip(sol.y.T, body.lower, body.upper)
    for e in targets:
        ref = np.array([body.frame_position(q, e) for q in qs])
        assert np.max(np.linalg.norm(ref - r.x[e][:-1], axis=1)) < 0.5e-3
    np.testing.assert_allclose(r.gate[:-1], [_gamma(t) for t in r.t[:-1]], rtol=1e-12)


def test_the_comparison_covers_flows_that_the_range_acts_on(body, schemas) -> None:
    """The example always compared presses joints onto their stops and into the barrier zone."""
    targets = _targets(body, schemas["bimanual"], "bimanual", RANGE_SEED)
    r = schemas["bimanual"].reach(targets, mode="paper")
    on_stop = np.isclose(r.q, body.lower, rtol=0, atol=1e-12) | np.isclose(r.q, body.upper, rtol=0, atol=1e-12)
    in_barrier = (r.q < body.lower + PAPER_RANGE.margin) | (r.q > body.upper - PAPER_RANGE.margin)
    moving = schemas["bimanual"].network.moving
    assert on_stop[:, moving].any() and in_barrier[:, moving].any()


def test_paper_mode_is_the_curved_isotropic_flow_the_default_straightens(body, schemas) -> None:
    """Eq. 3's constant stiffness curves the path and peaks early; the normalised default does not."""
    schema = schemas["arm"]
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
