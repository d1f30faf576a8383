"""The hulls' separation bounds: each shape's support points cover it, the verdict's raised bounds stay below coal."""

from __future__ import annotations

import coal
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pmp_schema as pmp
from pmp_schema.robots import hull_support
from pmp_schema.robots.collision_check import SphereBounds


def _support(shape: object, n: np.ndarray) -> float:
    """The shape's own support max(n . x) over its points x (m), written from its definition."""
    if isinstance(shape, coal.Box):
        return float(np.abs(n) @ np.asarray(shape.halfSide))
    if isinstance(shape, coal.Sphere):
        return shape.radius
    radial = float(np.hypot(n[0], n[1]))
    if isinstance(shape, coal.Capsule):
        return abs(n[2]) * shape.halfLength + shape.radius
    if isinstance(shape, coal.Cylinder):
        return abs(n[2]) * shape.halfLength + shape.radius * radial
    return max(n[2] * shape.halfLength, -n[2] * shape.halfLength + shape.radius * radial)  # a cone


SHAPES = st.sampled_from(["box", "sphere", "capsule", "cylinder", "cone"])


@settings(max_examples=60, deadline=None)
@given(kind=SHAPES, size=st.tuples(*[st.floats(0.005, 0.3)] * 3),
       axis=st.tuples(*[st.floats(-1.0, 1.0)] * 3).filter(lambda v: np.linalg.norm(v) > 1e-3))
def test_a_shapes_points_and_pad_cover_it_in_every_direction(kind: str, size: tuple, axis: tuple) -> None:
    """Along any axis the points (plus the pad) reach at least as far as the shape, and at most 2 % farther."""
    r, length = size[0], 2 * size[1]
    shape = {"box": lambda: coal.Box(*(2 * np.array(size))), "sphere": lambda: coal.Sphere(r),
             "capsule": lambda: coal.Capsule(r, length), "cylinder": lambda: coal.Cylinder(r, length),
             "cone": lambda: coal.Cone(r, length)}[kind]()
    n = np.asarray(axis) / np.linalg.norm(axis)
    points, pad = hull_support.shape_points(shape)
    reach, own = float(np.max(points @ n)) + pad, _support(shape, n)
    assert reach >= own - 1e-12
    assert reach <= own + 0.02 * max(size) + 1e-12


@pytest.fixture(scope="module", params=["xarm", "kinova"])
def body(request: pytest.FixtureRequest) -> pmp.robots.Body:
    return pmp.robots.example_robot(request.param)


@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_raised_bounds_stay_below_coals_distances(body: pmp.robots.Body, seed: int) -> None:
    """Every pair's raised bound is at most coal's exact distance, at least the spheres' bound, and often higher.

    A pair in contact has a bound <= 0 (coal's depth of two meshes is their deepest triangles', not
    a distance the hulls bound).
    """
    bounds = SphereBounds(body.model, body.volume, body.collider)
    rng = np.random.default_rng(seed)
    qs = np.array([body.random_configuration(rng) for _ in range(6)])
    spheres = bounds.self_bounds(bounds.centres(qs))
    raised, least = bounds.movement(qs, within=np.inf)
    exact = np.empty_like(raised)
    for n, q in enumerate(qs):
        body.collider.pose(q)
        exact[n] = [body.collider.pair_distance(k) for k in range(bounds.n_pairs)]
    apart = exact >= 0.0
    assert np.all(raised[apart] <= exact[apart] + 1e-9)
    assert np.all(raised[~apart] <= 0.0)
    assert np.all(raised >= spheres)
    assert least == pytest.approx(raised.min())
    assert np.mean(raised > spheres + 1e-3) > 0.3  # the hulls' axis is tighter than the spheres for many pairs
    unraised, _ = bounds.movement(qs)  # nothing below -inf: the spheres' bounds
    np.testing.assert_array_equal(unraised, spheres)
