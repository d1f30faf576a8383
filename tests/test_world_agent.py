"""The agent acts through the iCub's own body: Fig. 10, its mirror, the stick and the crossed layouts (slow)."""

import re

import pytest

from pmp_schema.demos.assembly import run

#: Largest distance (mm) between an executed and an imagined hand path over a whole assembly.
DEVIATION = 30.0


@pytest.mark.slow
@pytest.mark.parametrize("scenario", [
    "fig10",
    "mirror",
    "stick",
    pytest.param("crossed", marks=pytest.mark.xfail(reason="measured: the stick in the left hand pushes the body "
                                                           "to (-0.454, +0.070), 5.6 cm past its goal; a second "
                                                           "push with the stick moves it 0.3 cm where 3.2 cm was "
                                                           "predicted, and after exploring it again with the stick "
                                                           "(strokes that touch the body there without moving it) "
                                                           "the body affords push 0.25: no push is tried, and "
                                                           "neither hand assembles there: no plan; hands within "
                                                           "20.6 mm over 195 executions (it succeeded in the one "
                                                           "run with the spheres centred inside the links)")),
])
def test_the_layouts_succeed_through_the_icubs_body(tmp_path, scenario):
    text = "\n".join(run(tmp_path, scenario=scenario, robot=True))
    assert "SUCCESS" in text, text
    # Imagination kept every link but the acting hand off the table: the body never lays a link on it.
    body = re.search(r"the robot's body: hands within ([0-9.]+) mm of the imagined paths over (\d+) executions; "
                     r"(\d+) contacts imagination did not predict(.*)", text)
    assert body is not None, text
    assert float(body.group(1)) < DEVIATION and int(body.group(2)) >= 8
    assert not re.search(r"(chest|torso_1|forearm|upper_arm) on table", body.group(4)), body.group(0)
    distance = float(re.search(r"screw tip to hole in the world: ([0-9.]+) mm", text).group(1))
    assert distance < 10.0
