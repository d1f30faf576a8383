"""When a step through the volume fields' contacts is halved, and when it is pressed back (both loops decide alike)."""

from __future__ import annotations

import numpy as np
import pytest

import pmp_schema as pmp
from pmp_schema.network.engine import compiled
from pmp_schema.network.engine.volume_kernels import through_contact


@pytest.mark.parametrize(("start", "end", "halved"), [
    (-np.inf, 0.5e-3, False),  # micrometres to a millimetre inside after a long step: pressed back
    (-np.inf, 2e-3, True),  # through the contact: halved
    (3e-3, 3.5e-3, False),  # already inside (a projection fell short) and no deeper than that allows
    (3e-3, 4.5e-3, True),
])
def test_a_step_is_halved_only_when_it_ends_a_millimetre_deeper_than_it_started(start: float, end: float,
                                                                             halved: bool) -> None:
    """From outside, the surface counts as the start; from inside, the start's own depth does."""
    assert through_contact(start, end) is halved


def test_an_icub_reach_with_self_collision_runs_compiled_as_the_python_loop_runs_it(monkeypatch) -> None:
    """Both arms among many link pairs (its rows, drops, halvings and pressings back): the two loops agree."""
    body = pmp.robots.icub()
    schema = pmp.BodySchema(body, effectors=["r_hand", "l_hand"])
    q0 = body.neutral()
    q0[body.joint_names.index("l_shoulder_roll")] = q0[body.joint_names.index("r_shoulder_roll")] = 0.8
    rng = np.random.default_rng(1)
    joints = body.group_joints(["waist", "left_arm", "right_arm"])
    targets = [schema.forward(body.random_configuration(rng, joints=joints, collision_free=True)) for _ in range(2)]
    fields = [pmp.fields.SelfCollision()]
    fast = [schema.reach(t, q0=q0, fields=fields, retries=0) for t in targets]
    monkeypatch.setattr(compiled, "loop_arrays", lambda *args: None)
    slow = [schema.reach(t, q0=q0, fields=fields, retries=0) for t in targets]
    plain = [schema.reach(t, q0=q0, retries=0) for t in targets]
    for a, b, p in zip(fast, slow, plain, strict=True):
        assert a.q.shape != p.q.shape or float(np.max(np.abs(a.q - p.q))) > 1e-3  # the field acted on both
        assert a.reached == b.reached and a.collision_free == b.collision_free
        np.testing.assert_array_equal(a.t, b.t)
        np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-6)
