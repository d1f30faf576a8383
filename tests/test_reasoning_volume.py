"""Imagination with the body's volume: imagined reaches keep every link out of the table and out of the body."""

from __future__ import annotations

import numpy as np

from pmp_schema.reasoning.imagine import Simulator, table_obstacle
from pmp_schema.reasoning.simulate import Deliberation
from pmp_schema.world.scene import Table


def test_a_reach_through_the_table_is_rejected_in_imagination_with_that_reason(icub_schema) -> None:
    table = Table()
    q0 = icub_schema.body.neutral()
    low = np.array([-0.26, 0.14, table.height + 0.01])  # the hand's mesh reaches 4 cm below its frame
    high = low + [0.0, 0.0, 0.05]
    plain = Simulator(icub_schema).chain("r_hand", (high, low), q0)
    assert plain.feasible  # a body schema without volume reaches it, the hand deep in the table
    # the iCub's SelfCollision field holds its waist (sphere pairs of the chest and hips inside the margin)
    sim = Simulator(icub_schema, keep_out=table_obstacle(table), self_collision=False)
    kept = sim.chain("r_hand", (high, low), q0)
    assert not kept.feasible and kept.failed_at == 1
    assert kept.rollouts[0].reached and kept.rollouts[0].collision_free  # above the table: fine
    assert "into the table" in kept.collision and kept.collision.startswith("r_")
    depth = float(kept.collision.split(" mm")[0].split()[-1])
    assert depth > 0.1  # the closest attempt still ends inside the table top (0.4 mm with spheres that hold the faces)
    reason = Deliberation.why(kept, ["above the point", "the point"])
    assert reason.startswith("reaching the point takes the r_") and "into the table" in reason
