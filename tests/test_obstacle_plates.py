"""A plate's finer spheres: no wider than its thickness, covering it, and the hand they let turn flat over a table."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.robots.collision_spheres import MOST, PLATE, SLACK, object_spheres, random_surface

TABLE_TOP = -0.13


def _box_object(sides: tuple[float, float, float]) -> pin.GeometryObject:
    return pin.GeometryObject("part", 0, pin.SE3.Identity(), coal.Box(*sides))


@settings(max_examples=12, deadline=None)
@given(st.tuples(st.floats(0.03, 0.12), st.floats(0.03, 0.12), st.floats(0.005, 0.06)))
def test_a_plate_gets_spheres_no_wider_than_its_thickness_that_cover_it(sides: tuple[float, float, float]) -> None:
    coarse, fine = object_spheres(_box_object(sides), 0)
    ordered = sorted(sides, reverse=True)
    points = random_surface(coal.Box(*sides), np.random.default_rng(1))
    for centres, radii, pad in (coarse, fine):
        outside = np.min(np.linalg.norm(points[:, None] - centres[None], axis=2) - radii[None], axis=1)
        assert outside.max() <= pad  # the pad the exact verdict adds holds what the spheres leave out
    if ordered[2] < PLATE * ordered[1]:
        # (or the fit ran to MOST clusters; a cluster of the inside that no surface point is nearest gets no sphere)
        assert fine[1].max() <= SLACK * 0.5 * ordered[2] + 1e-12 or len(fine[1]) > 0.75 * MOST
        assert fine[1].max() < coarse[1].max()
    else:  # not a plate: the same spheres
        np.testing.assert_array_equal(fine[1], coarse[1])


@settings(max_examples=12, deadline=None)
@given(st.tuples(st.floats(0.03, 0.25), st.floats(0.03, 0.12), st.floats(0.03, 0.12)))
def test_the_spheres_of_a_link_are_centred_deep_inside_it(sides: tuple[float, float, float]) -> None:
    """A sphere reaches out of its object by its radius less its centre's depth: centred on the surface, by all of it.

    (Clusters of the surface points, the fit before, put centres on a box's faces: depth 0.)
    """
    half = 0.5 * np.asarray(sides)
    for centres, _, _ in object_spheres(_box_object(sides), 0):
        depth = np.min(half[None] - np.abs(centres), axis=1)
        assert depth.min() >= 0.25 * half.min()


@pytest.fixture(scope="module")
def icub() -> pmp.robots.Body:
    return pmp.robots.icub()


def test_the_obstacles_keep_the_finer_spheres_out_and_self_collision_the_coarser(icub: pmp.robots.Body) -> None:
    v = icub.volume
    hand = v.links.index("r_hand")
    assert np.sum(v.fine.link == hand) > np.sum(v.link == hand)
    assert v.fine.radius[v.fine.link == hand].max() < 0.5 * v.radius[v.link == hand].max()
    np.testing.assert_array_equal(v.shapes.radius, v.fine.radius)
    assert len(v.fine.pairs) == 0 and len(v.pairs) > 0


def test_the_icub_hand_turns_flat_to_reach_a_point_over_the_table_with_no_link_inside(icub: pmp.robots.Body) -> None:
    """A point 3 cm over the table top that the two 40 mm spheres of the hand kept 8.9 mm away from."""
    body = icub
    schema = pmp.BodySchema(body, effectors=["r_hand", "l_hand"])
    table = pmp.fields.Obstacle.box((-0.30, 0.0, TABLE_TOP - 0.025), (0.20, 0.40, 0.025), links="all", margin=0.005,
                                    effectors=())
    q0 = body.neutral()
    for joint in ("l_shoulder_roll", "r_shoulder_roll"):
        q0[body.joint_names.index(joint)] = 0.8
    point = np.array([-0.20189137242401814, 0.1516091416697457, TABLE_TOP + 0.03])
    r = schema.reach({"r_hand": point}, q0=q0, fields=[table])
    assert r.reached and r.collision_free
    assert float(body.volume.check(r.q, (table,), False)) >= 0.0  # exact: no link inside the table
