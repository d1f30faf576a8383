"""The Ray backend gives the map of the local backend; without Ray the error names the install command."""

import sys

import numpy as np
import pytest

import pmp_schema as pmp
from pmp_schema import maps
from pmp_schema.errors import MissingExtraError


@pytest.fixture(scope="module")
def arm(icub) -> pmp.BodySchema:
    return pmp.BodySchema(icub, effectors=["r_hand"])


def test_missing_ray_names_the_install_command(arm, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray now raises ImportError, as when it is absent
    with pytest.raises(MissingExtraError, match=r"pip install 'pmp_schema\[cluster\]'") as info:
        maps.reachability(arm, "r_hand", bounds=[(0, 0), (0, 0), (0, 0)], backend="ray")
    assert isinstance(info.value, ImportError) and isinstance(info.value, pmp.errors.PmpError)
    assert info.value.extra == "cluster" and info.value.name == "ray"
    assert "pip install '.[cluster]'" in str(info.value)  # the README's form, in a checkout
    # the local backend needs no extra
    assert len(maps.reachability(arm, "r_hand", bounds=[(0, 0), (0, 0), (0, 0)])) == 1


def test_ray_with_one_then_two_workers_gives_the_local_map(icub) -> None:
    ray = pytest.importorskip("ray", reason="Ray is not installed: pip install 'pmp_schema[cluster]'")
    schema = pmp.BodySchema(icub, effectors=["r_hand"])
    tip = schema.attach_tool("r_hand", pmp.robots.tool("stick"))  # the recipe carries the tool too
    c = schema.forward(icub.neutral())[tip]
    bounds = np.stack([c - 0.15, c + 0.15], axis=1)
    local = maps.reachability(schema, tip, bounds=bounds, resolution=0.15)
    assert not ray.is_initialized()
    try:  # starts a local instance of every CPU (2 or more): one actor now, two for the next map
        remote = maps.reachability(schema, tip, bounds=bounds, resolution=0.15, backend="ray", workers=1,
                                   chunk_size=4)
        # an instance of 1 CPU would leave the next map's second actor waiting forever
        assert ray.cluster_resources()["CPU"] >= 2
        # the actor is kept: the next map, of other settings, reuses it beside a new one and must still agree
        again = maps.reachability(schema, tip, bounds=bounds, resolution=0.3, duration=2.0, backend="ray",
                                  workers=2, chunk_size=3)
    finally:
        ray.shutdown()
    assert local.reached.any()
    for a in ("reached", "residual", "manipulability", "limit_margin"):
        np.testing.assert_array_equal(getattr(remote, a), getattr(local, a))
    assert "stick" in remote.meta["body"]
    local_again = maps.reachability(schema, tip, bounds=bounds, resolution=0.3, duration=2.0)
    np.testing.assert_array_equal(again.residual, local_again.residual)


@pytest.mark.slow
def test_a_new_ray_instance_gets_new_actors(arm) -> None:
    ray = pytest.importorskip("ray", reason="Ray is not installed: pip install 'pmp_schema[cluster]'")
    c = arm.forward(arm.body.neutral())["r_hand"]
    bounds = np.stack([c - 0.1, c + 0.1], axis=1)
    local = maps.reachability(arm, "r_hand", bounds=bounds, resolution=0.2)
    for _ in range(2):  # the second instance must not wait on the first one's actors
        try:
            remote = maps.reachability(arm, "r_hand", bounds=bounds, resolution=0.2, backend="ray", workers=1)
        finally:
            ray.shutdown()
        np.testing.assert_array_equal(remote.residual, local.residual)
