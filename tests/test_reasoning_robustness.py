"""Robustness over random layouts: solvable ones are solved in the world, hopeless ones are never claimed."""

import numpy as np
import pytest
from reasoning_scenarios import world

import pmp_schema as pmp
from pmp_schema.reasoning import ASSEMBLED, Agent, Assemble

pytestmark = pytest.mark.slow

#: Boxes (x range, y range) (m) of the face and the body, per family; chosen from the hands' reach.
SOLVABLE = {
    # Fig. 10: the face beyond the left hand, the body beyond the right hand but within the left's push.
    "fig10": (((-0.30, -0.24), (0.29, 0.33)), ((-0.30, -0.26), (-0.30, -0.26)), 0.0, False),
    # Its mirror image, both objects turned by 180 degrees.
    "mirror": (((-0.30, -0.24), (-0.33, -0.29)), ((-0.30, -0.26), (0.26, 0.30)), np.pi, False),
    # Both within reach: no push needed.
    "direct": (((-0.30, -0.22), (0.05, 0.20)), ((-0.30, -0.24), (-0.10, 0.0)), 0.0, False),
    # The body beyond both hands, within the stick's.
    "stick": (((-0.28, -0.22), (0.10, 0.18)), ((-0.46, -0.44), (-0.27, -0.21)), 0.0, True),
}
#: Both objects beyond every hand (the stick cannot grasp the face, and the face does not afford push),
#: their footprints on the table (it ends at x = -0.5 m, y = +-0.4 m).
HOPELESS = (((-0.465, -0.45), (0.33, 0.355)), ((-0.465, -0.45), (-0.355, -0.33)))


def sample(rng, box):
    return tuple(float(rng.uniform(*box[i])) for i in range(2))


def attempt(schema, learnt, face, body, *, yaw=0.0, stick=False, noise=0.0, seed=0):
    # a default table top: the stick's tip joins the world when a hand picks the stick up
    w = world(face, body, yaw=yaw, noise=noise, seed=seed)
    tools = {"stick": pmp.robots.tool("stick")} if stick else None
    before = w.snapshot()
    out = Agent(schema, *learnt, w, tools=tools).achieve(Assemble("face", into="body"))
    d = float(np.linalg.norm(w.site_position("face/screw") - w.site_position("body/hole")))
    return out, d, w, before


def test_at_least_90_percent_of_40_solvable_layouts_are_solved_in_the_world(icub_schema, learnt):
    rng = np.random.default_rng(12)
    failures, solved = [], 0
    for family, (face_box, body_box, yaw, stick) in SOLVABLE.items():
        for _ in range(10):
            face, body = sample(rng, face_box), sample(rng, body_box)
            out, d, _, _ = attempt(icub_schema, learnt, face, body, yaw=yaw, stick=stick)
            assert out.success == (d <= ASSEMBLED)  # success is what the world shows
            if out.success:
                solved += 1
            else:
                failures.append((family, face, body, out.reason[:300]))
    print(f"solved {solved} of 40 solvable layouts")
    assert solved >= 36, failures


def test_with_5_mm_perception_noise_at_least_90_percent_of_40_solvable_layouts_are_solved(icub_schema, learnt):
    """Perception only: positions seen with 5 mm of noise per axis, sites estimated from what is seen."""
    rng = np.random.default_rng(21)
    failures, solved = [], 0
    for family, (face_box, body_box, yaw, stick) in SOLVABLE.items():
        for k in range(10):
            face, body = sample(rng, face_box), sample(rng, body_box)
            out, d, _, _ = attempt(icub_schema, learnt, face, body, yaw=yaw, stick=stick, noise=0.005, seed=k)
            assert out.success == (d <= ASSEMBLED)
            if out.success:
                solved += 1
            else:
                failures.append((family, face, body, out.reason[:300]))
    print(f"solved {solved} of 40 solvable layouts with 5 mm perception noise")
    assert solved >= 36, failures


def test_no_success_is_claimed_on_20_hopeless_layouts(icub_schema, learnt):
    rng = np.random.default_rng(13)
    for k in range(20):
        face, body = sample(rng, HOPELESS[0]), sample(rng, HOPELESS[1])
        out, d, w, before = attempt(icub_schema, learnt, face, body, stick=k % 2 == 1)
        assert not out.success and d > ASSEMBLED
        assert out.real_actions == () and out.reason.startswith("no plan found")
        np.testing.assert_array_equal(w.snapshot().state, before.state)
