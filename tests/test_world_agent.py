"""The agent acts through the iCub's own body: Fig. 10, its mirror, the stick and the crossed layouts (slow)."""

import re

import pytest

from pmp_schema.demos.assembly import run

#: Largest distance (mm) between an executed and an imagined hand path over a whole assembly.
DEVIATION = 30.0


@pytest.mark.slow
@pytest.mark.parametrize("scenario", [
    pytest.param("fig10", marks=pytest.mark.xfail(reason="measured: the carry of the face from a posture with the "
                                                         "torso rolled -0.54 rad does not follow its path: near T "
                                                         "the steps with the table's contact rows leap 1.4-2.8 rad, "
                                                         "and the world executes the failed rollout (hands 490 mm "
                                                         "off, screw 309 mm from the hole)")),
    pytest.param("mirror", marks=pytest.mark.xfail(reason="measured: SUCCESS, screw 9.3 mm from the hole, but the "
                                                          "insertion with the left hand executed 55.3 mm off its "
                                                          "imagined path")),
    pytest.param("stick", marks=pytest.mark.xfail(reason="measured: the exploratory grasp of the face with the "
                                                        "right hand does not engage; the face is then judged not "
                                                        "graspable and no plan is found")),
    pytest.param("crossed", marks=pytest.mark.xfail(reason="measured: SUCCESS, screw 0.9 mm from the hole, no "
                                                           "contact imagination did not predict, but the push with "
                                                           "the stick's tip executed 34.8 mm off its imagined path")),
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
