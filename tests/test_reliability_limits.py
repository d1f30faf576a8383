"""Sizes: every size checked in exact integers before anything is allocated, its limit named; long work says so."""

import os
import sys

import numpy as np
import pytest

import pmp_schema as pmp
from pmp_schema import batch, maps
from pmp_schema.arguments import MAX_JOINTS
from pmp_schema.errors import LimitExceededError
from pmp_schema.maps import backends, grids, mapping


@pytest.fixture(scope="module")
def arm() -> pmp.BodySchema:
    return pmp.BodySchema(pmp.robots.example_robot("ur5"))


@pytest.fixture(scope="module")
def hand(arm) -> np.ndarray:
    return arm.forward(arm.body.neutral())[arm.effectors[0]]


def chain_urdf(path, n: int) -> str:
    """A URDF of a chain of ``n`` revolute joints 1 cm apart, alternating about x and y."""
    inertia = '<inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/>' \
              '</inertial>'
    links = "".join(f'<link name="l{i}">{inertia}</link>' for i in range(n + 1))
    joints = "".join(f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
                     f'<origin xyz="0 0 0.01"/><axis xyz="{"0 1 0" if i % 2 else "1 0 0"}"/>'
                     '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>' for i in range(n))
    path.write_text(f'<robot name="chain{n}">{links}{joints}</robot>')
    return str(path)


# -- grid points ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("bounds, resolution", [
    (((0, 1), (0, 1), (0, 1)), 1e-9),  # np.prod of the shape went negative and passed the limit
    (((0, 1), (0, 1), (0, 1)), 1e-300),  # a span of 1e300 steps: no integer made of it
    (((0, 2**32 * 1e-3), (0, 2**32 * 1e-3), (0, 0)), 1e-3),  # 2^32 x 2^32 x 1 wraps int64 to 0
    (((0, grids.MAX_POINTS), (0, 0), (0, 0)), 1.0),  # one point over: MAX_POINTS + 1 along x
    (((0, 170), (0, 170), (0, 172)), 1.0),  # 171 x 171 x 173 = 5058693
])
def test_a_grid_over_the_point_limit_is_refused_before_its_points_exist(bounds, resolution) -> None:
    with pytest.raises(LimitExceededError, match=f"MAX_POINTS = {grids.MAX_POINTS}"):
        grids.grid(bounds, resolution)


def test_a_grid_of_exactly_the_limit_is_accepted() -> None:
    g = grids.grid(((0, grids.MAX_POINTS - 1), (0, 0), (0, 0)), 1.0)
    assert g.shape == (grids.MAX_POINTS, 1, 1)


def test_reachability_at_a_nanometre_fails_at_once(arm, hand) -> None:
    with pytest.raises(LimitExceededError, match="MAX_POINTS"):
        maps.reachability(arm, arm.effectors[0], bounds=np.stack([hand - 0.5, hand + 0.5], axis=1), resolution=1e-9)


# -- batch rows ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("rows, rollouts, limit", [
    (10**8, False, "MAX_ROWS"),
    (batch.MAX_ROWS + 1, False, "MAX_ROWS"),
    (10**6, True, "MAX_KEPT_SAMPLES"),
    (batch.MAX_KEPT_SAMPLES // 100, True, "MAX_KEPT_SAMPLES"),  # at least 100 samples a covert rollout may hold
])
def test_a_batch_over_its_limits_is_refused_before_any_reach(arm, hand, rows, rollouts, limit) -> None:
    targets = np.broadcast_to(hand, (rows, 3))  # no memory: every row the same view
    with pytest.raises(LimitExceededError, match=limit):
        batch.reach_many(arm, {arm.effectors[0]: targets}, rollouts=rollouts)


def test_the_rollout_limit_counts_the_most_samples_a_rollout_holds(arm, hand) -> None:
    kept = batch.reach_many(arm, {arm.effectors[0]: np.tile(hand + 0.05, (3, 1))}, rollouts=True)
    most = max(len(r.t) for r in kept.rollouts)
    with pytest.raises(LimitExceededError, match=r"x (\d+) =") as info:
        batch.reach_many(arm, {arm.effectors[0]: np.broadcast_to(hand, (10**6, 3))}, rollouts=True)
    per_row = int(info.value.args[0].split(" x ")[1].split(" ")[0])
    assert most <= per_row


# -- joints of a body --------------------------------------------------------------------------------------

@pytest.mark.parametrize("n", [MAX_JOINTS + 1, 1000])
def test_a_body_beyond_the_supported_joints_loads_but_gets_no_schema(tmp_path, n) -> None:
    body = pmp.robots.from_urdf(chain_urdf(tmp_path / "chain.urdf", n))
    assert body.nq == n
    with pytest.raises(LimitExceededError, match=f"MAX_JOINTS = {MAX_JOINTS}"):
        pmp.BodySchema(body)


def test_a_body_of_a_few_joints_gets_its_schema(tmp_path) -> None:
    schema = pmp.BodySchema(pmp.robots.from_urdf(chain_urdf(tmp_path / "chain.urdf", 6)))
    assert schema.body.nq == 6


# -- workers --------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("backend", ["local", "ray"])
@pytest.mark.parametrize("extra", [1, 10**6])
def test_workers_beyond_the_cpus_are_refused_before_any_process_starts(arm, hand, backend, extra) -> None:
    cpus = backends.available_cpus()
    assert cpus == len(os.sched_getaffinity(0))
    children = len(__import__("multiprocessing").active_children())
    with pytest.raises(LimitExceededError, match=f"exceed the {cpus} CPUs available"):
        maps.reachability(arm, arm.effectors[0], bounds=np.stack([hand, hand], axis=1), resolution=0.1,
                          backend=backend, workers=cpus + extra)
    assert len(__import__("multiprocessing").active_children()) == children
    ray = sys.modules.get("ray")
    assert ray is None or not ray.is_initialized()


# -- frames of a page -------------------------------------------------------------------------------------

@pytest.mark.parametrize("fps", [1e9, 20_000.0])
def test_a_page_over_the_keyframe_limit_is_refused(arm, hand, fps) -> None:
    from pmp_schema.viz.rollout_scene import MAX_FRAMES

    r = arm.reach({arm.effectors[0]: hand + 0.05})
    with pytest.raises(LimitExceededError, match=f"MAX_FRAMES = {MAX_FRAMES}"):
        pmp.viz.animate(arm.body, r, fps=fps)


# -- long computations say so ------------------------------------------------------------------------------

def test_a_long_batch_shows_a_progress_bar_unless_told_not_to(arm, hand, capsys, monkeypatch) -> None:
    targets = {arm.effectors[0]: hand + np.linspace(0, 0.05, 12)[:, None]}
    monkeypatch.setattr(batch, "LONG_BATCH", 10)
    batch.reach_many(arm, targets)
    assert "12/12" in capsys.readouterr().err
    batch.reach_many(arm, targets, progress=False)
    assert capsys.readouterr().err == ""
    counts = []
    batch.reach_many(arm, targets, progress=counts.append)
    assert sum(counts) == 12
    batch.reach_many(arm, targets, rollouts=True)  # one by one
    assert "12/12" in capsys.readouterr().err


def test_a_long_map_shows_a_progress_bar_unless_told_not_to(arm, hand, capsys, monkeypatch) -> None:
    monkeypatch.setitem(mapping.LONG_MAP, "covert", 20)
    bounds = np.stack([hand - 0.1, hand + 0.1], axis=1)
    maps.reachability(arm, arm.effectors[0], bounds=bounds, resolution=0.1)
    assert "27/27" in capsys.readouterr().err
    maps.reachability(arm, arm.effectors[0], bounds=bounds, resolution=0.1, progress=False)
    assert capsys.readouterr().err == ""
