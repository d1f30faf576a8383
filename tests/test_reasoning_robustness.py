"""Robustness over random layouts: a push makes the assembly feasible, or no plan exists."""

import numpy as np
import pytest

from pmp_schema.reasoning import Agent, Assemble
from pmp_schema.world import Tabletop, catalog

pytestmark = pytest.mark.slow


def layouts(seed, face_box, body_box, n=20):
    rng = np.random.default_rng(seed)
    return [(tuple(rng.uniform(*face_box[i]) for i in range(2)), tuple(rng.uniform(*body_box[i]) for i in range(2)))
            for _ in range(n)]


def run(schema, learnt, face, body):
    w = Tabletop(objects=[catalog("face", position=face), catalog("body", position=body)])
    out = Agent(schema, *learnt, w).achieve(Assemble("face", into="body"))
    d = float(np.linalg.norm(w.site_position("face/screw") - w.site_position("body/hole")))
    return out, d


def test_when_a_push_makes_the_assembly_feasible_it_succeeds_in_the_world(icub_schema, learnt):
    # Face within the right hand's reach; body on the left, out of it, within the left hand's reach.
    cases = layouts(1, ((-0.30, -0.22), (0.10, 0.20)), ((-0.31, -0.24), (-0.31, -0.25)))
    results = [run(icub_schema, learnt, f, b) for f, b in cases]
    pushed = [out.pushed and out.virtual_actions[1].feasible is False for out, _ in results]
    assert sum(pushed) >= 18  # the layouts do need the push
    ok = [out.success and d < 0.01 for out, d in results]
    assert sum(ok) >= 18, [(c, o.reason) for c, (o, _), k in zip(cases, results, ok, strict=True) if not k]


def test_when_no_plan_exists_it_never_claims_success(icub_schema, learnt):
    # Body far on the left and far forward: beyond the left arm too.
    cases = layouts(2, ((-0.30, -0.22), (0.10, 0.20)), ((-0.47, -0.43), (-0.37, -0.32)))
    for face, body in cases:
        out, d = run(icub_schema, learnt, face, body)
        assert not out.success
        assert out.real_actions == () and out.reason
