"""Layouts of the reasoning scenarios (m, robot root frame), shared by the reasoning tests."""

from pmp_schema.actions import PushingNetwork, PushingSOM
from pmp_schema.concepts import ConceptNetwork
from pmp_schema.world import Tabletop, catalog

#: The Fig. 10 layout: the face beyond the left hand's reach, the body beyond the right hand's.
FIG10_FACE = (-0.27, 0.31)
FIG10_BODY = (-0.28, -0.28)
#: Both within reach of the right hand.
FACE_NEAR = (-0.25, 0.15)
BODY_NEAR = (-0.27, -0.02)
#: Effectors of a world where either hand may hold the stick: its tip is an effector too.
WITH_STICK = {"r_hand": 0.02, "l_hand": 0.02, "r_hand_stick_tip": 0.02, "l_hand_stick_tip": 0.02}


def world(face_xy, body_xy, *, yaw=0.0, effectors=None, noise=0.0, seed=0, others=(), face_colour=None, **body):
    """A table with the face and the body (both turned by ``yaw``); ``body`` overrides the body's fields.

    ``noise`` is the perception noise (m), ``others`` more objects on the table.
    """
    return Tabletop(objects=[catalog("face", position=face_xy, yaw=yaw, color=face_colour),
                             catalog("body", position=body_xy, yaw=yaw, **body), *others],
                    effectors=effectors, perception_noise=noise, seed=seed)


def kinds(outcome):
    """(kind, effector, feasible) of every virtual action, in order."""
    return [(v.kind, v.effector, v.feasible) for v in outcome.virtual_actions]


def copies(learnt, path, **network):
    """Independent copies of the learnt concept and pushing networks (a test may teach or grow them)."""
    concepts, pushing = learnt
    concepts.save(path)
    cn = ConceptNetwork.load(path)
    net = PushingNetwork(cn, **network)
    net.som = PushingSOM.from_state(pushing.som.state())
    net.hub.restore(pushing.hub.state())
    return cn, net
