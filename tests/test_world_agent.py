"""The agent acts through the iCub's own body: Fig. 10, its mirror, the stick and the crossed layouts (slow)."""

import re

import pytest

from pmp_schema.demos.assembly import run

#: Largest distance (mm) between an executed and an imagined hand path over a whole assembly.
DEVIATION = 30.0


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["fig10", "mirror", "stick", "crossed"])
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
