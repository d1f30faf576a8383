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


def test_imagination_out_of_itself_rejects_the_chest_into_the_hips_and_keeps_what_is_clear(icub_schema) -> None:
    """With SelfCollision an imagined reach that needs the waist bent into the hips is rejected, with the pair."""
    body, table = icub_schema.body, Table()
    q0 = body.neutral()
    for joint in ("l_shoulder_roll", "r_shoulder_roll"):  # the arms out of the chest: a start out of itself
        q0[body.joint_names.index(joint)] = 0.8
    assert not body.self_collisions(q0)
    plain = Simulator(icub_schema, keep_out=table_obstacle(table), self_collision=False)
    itself = Simulator(icub_schema, keep_out=table_obstacle(table), self_collision=True)
    for offset in ((-0.168, 0.204, 0.154), (-0.352, 0.135, 0.146)):  # near, and far forward on the right
        low = np.array(offset) + [0.0, 0.0, table.height]
        without = plain.chain("r_hand", (low + [0.0, 0.0, 0.1], low), q0)
        assert without.feasible  # imagined without the body's own volume: a plan that goes into itself
        assert body.volume.check(np.vstack([r.q for r in without.rollouts]), (), True, 0.0) < -0.005
        kept = itself.chain("r_hand", (low + [0.0, 0.0, 0.1], low), q0)
        if offset[0] > -0.2:  # near: a posture out of itself gets there
            assert kept.feasible and kept.residual < 1e-3
            assert body.volume.check(np.vstack([r.q for r in kept.rollouts]), (), True, 0.0) >= 0.0
        else:  # far: only with the chest in the hips (150 restarts found no posture clear of both)
            assert not kept.feasible
            assert kept.collision.startswith("root_link") and kept.collision.endswith("into chest"), kept.collision


def test_a_rejection_out_of_itself_names_a_new_contact_not_the_starts(icub_schema) -> None:
    """From the iCub's home (its forearms in its chest) the reason is the pair the reach would go into."""
    body, table = icub_schema.body, Table()
    q0 = body.neutral()
    at_home = {c.links for c in body.self_collisions(q0)}
    assert ("chest", "r_forearm") in at_home
    low = np.array([-0.258, 0.304, 0.132 + table.height])  # the home's left forearm in the torso is deepest
    kept = Simulator(icub_schema, keep_out=table_obstacle(table), self_collision=True).chain(
        "r_hand", (low + [0.0, 0.0, 0.1], low), q0)
    assert not kept.feasible
    pair = tuple(kept.collision.split(" mm into ")[0].split()[:1] + kept.collision.split(" mm into ")[1:])
    assert pair not in at_home and pair[::-1] not in at_home, kept.collision
