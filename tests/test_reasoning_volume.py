"""Imagination with the body's volume: imagined reaches keep every link out of the table."""

from __future__ import annotations

import numpy as np

from pmp_schema.reasoning.imagine import Simulator, table_obstacle
from pmp_schema.reasoning.simulate import Deliberation
from pmp_schema.robots.collision_check import deepest_contact
from pmp_schema.world.scene import Table


def _deepest(schema, chain, table):
    return min(deepest_contact(schema.body.collider, q, table_obstacle(table), self_collision=False)
               for r in chain.rollouts for q in r.q)


def test_a_far_low_reach_keeps_the_chest_and_forearm_out_of_the_table_in_imagination(icub_schema) -> None:
    table = Table()
    q0 = icub_schema.body.neutral()
    # Far out on the right, low: the forearm slopes down to the hand.
    low = np.array([-0.30, 0.355, table.height + 0.07])
    high = low + [0.0, 0.0, 0.10]
    plain = Simulator(icub_schema).chain("r_hand", (high, low), q0)
    assert plain.feasible  # a body schema without volume reaches it, another link in the table
    depth, what = _deepest(icub_schema, plain, table)
    assert depth < -0.01 and what.startswith("r_forearm"), what
    # the iCub's SelfCollision field holds its waist (sphere pairs of the chest and hips inside the margin)
    kept = Simulator(icub_schema, keep_out=table_obstacle(table), self_collision=False).chain("r_hand", (high, low), q0)
    assert kept.feasible and kept.residual < 1e-3
    assert _deepest(icub_schema, kept, table)[0] >= -1e-3  # no link in the table, the hand checked exactly
    # 2.5 cm further out only the forearm through the table gets there: rejected, with that reason
    farther = Simulator(icub_schema, keep_out=table_obstacle(table), self_collision=False).chain(
        "r_hand", (high + [0.0, 0.025, 0.0], low + [0.0, 0.025, 0.0]), q0)
    assert not farther.feasible and farther.collision.startswith("r_forearm") and "into the table" in farther.collision


def test_a_reach_through_the_table_is_rejected_in_imagination_with_that_reason(icub_schema) -> None:
    table = Table()
    q0 = icub_schema.body.neutral()
    low = np.array([-0.26, 0.14, table.height - 0.02])  # under the top: no hand gets there
    high = low + [0.0, 0.0, 0.12]
    assert Simulator(icub_schema).chain("r_hand", (high, low), q0).feasible
    sim = Simulator(icub_schema, keep_out=table_obstacle(table), self_collision=False)
    kept = sim.chain("r_hand", (high, low), q0)
    assert not kept.feasible and kept.failed_at == 1
    assert kept.rollouts[0].reached and kept.rollouts[0].collision_free  # above the table: fine
    assert "into the table" in kept.collision and kept.collision.startswith("r_")
    depth = float(kept.collision.split(" mm")[0].split()[-1])
    assert depth > 0.5  # the hand checked exactly: well inside the top
    reason = Deliberation.why(kept, ["above the point", "the point"])
    assert reason.startswith("reaching the point takes the r_") and "into the table" in reason
