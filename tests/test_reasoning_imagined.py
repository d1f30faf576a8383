"""The imagined world and the insertion geometry: pure functions, no physics."""

import numpy as np
import pytest

from pmp_schema.errors import InvalidParameterError, InvalidTargetError, UnknownObjectError
from pmp_schema.reasoning import Assemble, ImaginedWorld, Push, Reach
from pmp_schema.reasoning.insertion import RUN_UP, min_jerk, waypoints


def test_moving_an_object_moves_its_sites_and_nothing_else():
    positions = {"body": np.array([-0.3, -0.3, -0.1]), "face": np.array([-0.25, 0.1, -0.12])}
    sites = {"body/hole": np.array([-0.3, -0.33, -0.12]), "face/screw": np.array([-0.25, 0.15, -0.12])}
    im = ImaginedWorld(positions=positions, sites=sites)
    after = im.moved("body", (-0.3, -0.1))
    np.testing.assert_allclose(after.position("body"), [-0.3, -0.1, -0.1])
    np.testing.assert_allclose(after.site("body/hole"), [-0.3, -0.13, -0.12])
    np.testing.assert_array_equal(after.site("face/screw"), im.site("face/screw"))
    np.testing.assert_array_equal(im.position("body"), [-0.3, -0.3, -0.1])  # the original is untouched
    with pytest.raises(UnknownObjectError):
        im.position("ball")


def test_insertion_puts_the_screw_tip_on_the_hole_after_a_run_up_along_y():
    wp = waypoints(part_centre=np.array([-0.25, 0.1, -0.1225]), part_extents=(0.06, 0.06, 0.015),
                   screw=np.array([-0.25, 0.15, -0.1225]), hole=np.array([-0.3, -0.1, -0.1225]), tallest=-0.08)
    np.testing.assert_allclose(wp.insert + wp.offset, [-0.3, -0.1, -0.1225 + 0.0015])
    np.testing.assert_allclose(wp.insert - wp.pre, [0, RUN_UP, 0])
    assert wp.lift[2] == wp.over[2] > -0.08 + 0.015  # the held face clears the body
    path = min_jerk(wp.pre, wp.insert)
    np.testing.assert_allclose(path[[0, -1]], [wp.pre, wp.insert])


def test_goals_check_their_arguments():
    with pytest.raises(InvalidParameterError):
        Assemble("face", into="face")
    with pytest.raises(InvalidTargetError):
        Push("body", to=(0.0, float("nan")))
    with pytest.raises(InvalidTargetError):
        Reach((1.0, 2.0))
    assert Reach((0, 0, 0)).target == (0.0, 0.0, 0.0)
