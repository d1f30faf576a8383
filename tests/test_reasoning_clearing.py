"""Who is in a push's way: a third object where the pushing hand must come down, by its seen footprint."""

import numpy as np
import pytest
from reasoning_scenarios import FIG10_FACE, copies, world

from pmp_schema.reasoning import Agent
from pmp_schema.reasoning.imagine import Simulator
from pmp_schema.reasoning.imagine_push import HAND_ROOM
from pmp_schema.reasoning.simulate import Deliberation
from pmp_schema.world import catalog

BODY = (-0.28, -0.22)
#: Where the body goes: towards the face, so the hand comes down on its -y side, about 8 cm behind it.
TARGET = np.array([-0.28, -0.13])


@pytest.fixture(scope="module")
def networks(learnt, tmp_path_factory):
    return copies(learnt, tmp_path_factory.mktemp("clearing") / "concepts.json")


def _blocker(icub_schema, networks, crate_y, yaw):
    concepts, pushing = networks
    crate = catalog("body", name="crate", color=(1.0, 0.0, 0.0), position=(BODY[0], crate_y), yaw=yaw)
    w = world(FIG10_FACE, BODY, others=[crate])
    think = Deliberation(Simulator(icub_schema), Agent(icub_schema, concepts, pushing, w).observe(), w, pushing)
    im = think.memory.imagined()
    return think.pushes.hand_blocker("body", TARGET, im), think, im


@pytest.mark.parametrize(("crate_y", "yaw", "blocks"), [
    (-0.345, 0.0, True),             # its near face 1.5 cm into the hand's sphere
    (-0.356, 0.0, False),            # its near face just clear of the hand's sphere and its room
    (-0.356, np.pi / 4, True),       # the same place turned by 45 degrees: its corner reaches the hand
])
def test_an_object_blocks_the_hand_where_its_seen_footprint_meets_the_hands_sphere(icub_schema, networks,
                                                                                  crate_y, yaw, blocks):
    blocked, think, im = _blocker(icub_schema, networks, crate_y, yaw)
    assert (blocked is not None) == blocks
    if blocks:
        assert blocked.blocker == "crate" and blocked.spot[1] < BODY[1] - 0.05 and blocked.overlap > 0
        reach, push = think.pushes.simulate("l_hand", "body", TARGET, im, icub_schema.body.neutral(), "test")
        assert push is None and not reach.feasible and "taken by crate" in reach.why
        assert reach.residual == pytest.approx(blocked.overlap)


def test_the_hand_room_is_the_margin_of_the_verdict(icub_schema, networks):
    # the near face 1 mm inside the sphere plus its room: blocked; 1 mm outside: not
    concepts, pushing = networks
    blocked, _, _ = _blocker(icub_schema, networks, -0.345, 0.0)
    edge = blocked.spot[1] - (pushing.strokes.effector_radius + HAND_ROOM)  # the sphere's reach, with room
    inside, _, _ = _blocker(icub_schema, networks, edge - 0.03 + 0.001, 0.0)
    outside, _, _ = _blocker(icub_schema, networks, edge - 0.03 - 0.001, 0.0)
    assert inside is not None and outside is None
