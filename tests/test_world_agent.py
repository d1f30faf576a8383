"""The agent acts through the iCub's own body: Fig. 10, its mirror, the stick and the crossed layouts (slow)."""

import re

import pytest

from pmp_schema.demos.assembly import run

#: Largest distance (mm) between an executed and an imagined hand path over a whole assembly.
DEVIATION = 30.0


@pytest.mark.slow
@pytest.mark.parametrize("scenario", [
    pytest.param("fig10", marks=pytest.mark.xfail(reason="measured: the world refuses the carry of the face down "
                                                         "beside the body (imagination: the right hand 84.4 mm "
                                                         "short and 0.54 rad off the wrist pose, torso roll at its "
                                                         "limit); the assembly stops there (hands within 29.3 mm)")),
    pytest.param("mirror", marks=pytest.mark.xfail(reason="measured: the carry and insertion with the left hand "
                                                          "execute 33.0-43.7 mm off their imagined paths; the screw "
                                                          "ends 28.6 mm from the hole (9.8 mm, SUCCESS, in a run "
                                                          "with the wrist judged at 0.01 rad)")),
    pytest.param("stick", marks=pytest.mark.xfail(reason="measured: the grasps of the face engage (the unwielded "
                                                        "stick no longer counts as the hand); the stick pushes the "
                                                        "body, but the left hand reaching across to the face (torso "
                                                        "yaw at its limit) comes down 11.2 mm short: refused")),
    pytest.param("crossed", marks=pytest.mark.xfail(reason="measured: the world refuses the left hand's carry of "
                                                           "the face over the body (imagination: 46.7 mm short with "
                                                           "the wrist pose kept); 34.8 mm off the imagined path, "
                                                           "SUCCESS, when failed movements were executed")),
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
