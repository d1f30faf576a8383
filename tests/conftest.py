import pytest

import pmp_schema as pmp


@pytest.fixture(scope="session")
def icub() -> pmp.robots.Body:
    return pmp.robots.icub()


@pytest.fixture(scope="session")
def icub_schema(icub: pmp.robots.Body) -> pmp.BodySchema:
    return pmp.BodySchema(icub, effectors=["r_hand", "l_hand"])
