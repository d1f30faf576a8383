import os

import numpy as np
import pytest

# The suite checks the compiled kernels: numba compiles them in the test process, as a user's
# PMP_SCHEMA_KERNELS=compiled would; the tests of pmp_schema.jit run the other modes on purpose.
os.environ.setdefault("PMP_SCHEMA_KERNELS", "compiled")

import pmp_schema as pmp  # noqa: E402


@pytest.fixture(scope="session")
def icub() -> pmp.robots.Body:
    return pmp.robots.icub()


@pytest.fixture(scope="module")
def learnt(icub_schema: pmp.BodySchema):
    """A concept network and a pushing network that has explored the body with the left hand (Fig. 8)."""
    from pmp_schema.actions import PushingNetwork
    from pmp_schema.concepts import ConceptNetwork
    from pmp_schema.world import Tabletop, catalog

    concepts = ConceptNetwork(seed=0)
    pushing = PushingNetwork(concepts)
    pushing.explore(Tabletop(objects=[catalog("body", position=(-0.28, -0.12))]), icub_schema, "body",
                    effector="l_hand")
    return concepts, pushing


@pytest.fixture(scope="session")
def icub_schema(icub: pmp.robots.Body) -> pmp.BodySchema:
    return pmp.BodySchema(icub, effectors=["r_hand", "l_hand"])


def assert_links_match_finite_differences(body: pmp.robots.Body, net, rng, *, samples: int = 5) -> None:
    """Every Jacobian link of ``net`` equals central differences of Pinocchio's FK, to 1e-6."""
    import numpy as np
    import pinocchio as pin

    model, data = body.model, body.model.createData()
    eps = 1e-6
    for _ in range(samples):
        q = body.random_configuration(rng)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        for link in net.links:
            jac = link.jacobian(model, data)
            frame = link.effector.name
            fd = np.empty_like(jac)
            for c, i in enumerate(link.joints.indices):
                dq = np.zeros(model.nq)
                dq[i] = eps
                fd[:, c] = (body.frame_position(q + dq, frame) - body.frame_position(q - dq, frame)) / (2 * eps)
            np.testing.assert_allclose(jac, fd, atol=1e-6)


#: The iCub's home with its arms out of its chest (at home its forearms are in it).
ICUB_ARMS_OUT = {"l_shoulder_roll": 0.8, "r_shoulder_roll": 0.8}


def posture(body: pmp.robots.Body, values: dict[str, float]) -> np.ndarray:
    """The body's home with the named joints at the given values (rad or m)."""
    q = body.neutral()
    for name, value in values.items():
        q[body.joint_names.index(name)] = value
    return q
