"""Rollout figures: four panels of trajectories, and effector paths, written as PNG files."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

import pmp_schema as pmp
from pmp_schema.errors import InvalidParameterError


def _rollout(n: int = 50, joints: int = 5) -> pmp.Rollout:
    t = np.linspace(0.0, 1.0, n)
    s = 10 * t**3 - 15 * t**4 + 6 * t**5  # minimum-jerk profile
    q = np.outer(s, np.linspace(-0.5, 0.5, joints))
    q[:, 0] = 0.0  # one joint that does not move
    start, goal = np.array([-0.2, 0.1, 0.0]), np.array([-0.3, 0.0, 0.1])
    x = start + np.outer(s, goal - start)
    force = np.outer(1 - s, goal - start) * 5.0
    names = tuple(f"j{k}" for k in range(joints))
    return pmp.Rollout(
        t=t, q=q, x={"r_hand": x}, tau=np.gradient(q, axis=0), tau_intrinsic=np.zeros_like(q),
        force={"r_hand": force}, target={"r_hand": np.tile(goal, (n, 1))}, error={"r_hand": 1e-5},
        reached=True, q_final=q[-1], joint_names=names,
    )


def _entropy(path) -> float:
    img = np.asarray(Image.open(path).convert("L"))
    hist = np.bincount(img.ravel(), minlength=256) / img.size
    hist = hist[hist > 0]
    return float(-(hist * np.log2(hist)).sum())


def test_plot_rollout_writes_four_panels(tmp_path):
    fig = pmp.viz.plot_rollout(_rollout(), tmp_path / "rollout.png", title="a reach")
    assert fig.path.is_file()
    assert fig.panels == ("joint angles", "effector positions", "joint torques", "effector forces")
    with Image.open(fig.path) as img:
        assert img.size == fig.size
        assert img.size[0] > 800 and img.size[1] > 500
    # Lines and text, not an empty canvas.
    assert _entropy(fig.path) > 0.5
    assert fig.path.stat().st_size > 30_000


def test_plot_rollout_with_many_joints_and_two_effectors(tmp_path):
    r = _rollout(joints=17)
    two = pmp.Rollout(**{**r.__dict__, "x": {"r_hand": r.x["r_hand"], "l_hand": r.x["r_hand"] * [1, -1, 1]},
                         "force": {**r.force, "l_hand": r.force["r_hand"]},
                         "target": {**r.target, "l_hand": r.target["r_hand"] * [1, -1, 1]},
                         "error": {"r_hand": 1e-5, "l_hand": 2e-5}})
    fig = pmp.viz.plot_rollout(two, tmp_path / "two.png")
    assert len(fig.panels) == 4
    assert _entropy(fig.path) > 0.5


@pytest.mark.parametrize("view", ["top", "3d"])
def test_plot_paths(tmp_path, view):
    a, b = _rollout(), _rollout()
    obstacle = pmp.viz.Marker("sphere", (-0.25, 0.05, 0.05), radius=0.03)
    box = pmp.viz.Marker("box", (-0.3, 0.1, -0.1), extents=(0.05, 0.05, 0.05))
    fig = pmp.viz.plot_paths([a, b], tmp_path / f"paths_{view}.png", view=view, ghost={0},
                             markers=[obstacle, box], labels=["imagined", "executed"])
    assert fig.path.is_file()
    assert len(fig.panels) == 1
    assert _entropy(fig.path) > 0.3


def test_plot_paths_rejects_bad_arguments(tmp_path):
    with pytest.raises(InvalidParameterError, match="view"):
        pmp.viz.plot_paths(_rollout(), tmp_path / "x.png", view="side")
    with pytest.raises(InvalidParameterError, match="labels"):
        pmp.viz.plot_paths([_rollout()], tmp_path / "x.png", labels=["a", "b"])
