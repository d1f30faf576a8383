"""Concurrent reaches on one schema give exactly the serial rollouts (one Pinocchio data per thread)."""

import sys
import threading

import numpy as np

import pmp_schema as pmp


def _in_eight_threads(work) -> None:
    """Run work(k) for k = 0..7 in eight threads that switch as often as the interpreter can."""
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        threads = [threading.Thread(target=work, args=(k,)) for k in range(8)]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
    finally:
        sys.setswitchinterval(interval)


def test_eight_threads_reach_as_one(icub, icub_schema) -> None:
    rng = np.random.default_rng(11)
    targets = [icub_schema.forward(icub.random_configuration(rng)) for _ in range(48)]
    modes = ["covert", "overt"] * 24
    serial = [icub_schema.reach(t, mode=m) for t, m in zip(targets, modes, strict=True)]
    results: list = [None] * len(targets)

    def work(k: int) -> None:
        for i in range(k, len(targets), 8):
            results[i] = icub_schema.reach(targets[i], mode=modes[i])

    _in_eight_threads(work)
    for a, b in zip(serial, results, strict=True):
        np.testing.assert_array_equal(a.q, b.q)
        for e in a.x:
            np.testing.assert_array_equal(a.x[e], b.x[e])
        assert a.reached == b.reached


def test_rollout_positions_are_the_forward_model_of_its_joints(icub, icub_schema) -> None:
    r = icub_schema.reach({"r_hand": [-0.3, 0.12, -0.02], "l_hand": [-0.28, -0.16, 0.05]}, mode="overt")
    for q, xr, xl in zip(r.q, r.x["r_hand"], r.x["l_hand"], strict=True):
        x = icub_schema.forward(q)
        np.testing.assert_allclose(x["r_hand"], xr, atol=1e-12)
        np.testing.assert_allclose(x["l_hand"], xl, atol=1e-12)


def test_a_field_of_ones_own_works_with_reach_and_follow(icub) -> None:
    sys.path.insert(0, "examples")
    try:
        from custom_field import AboveTable
    finally:
        sys.path.remove("examples")
    schema = pmp.BodySchema(icub, effectors=["r_hand"])
    start = schema.forward(icub.neutral())["r_hand"]
    table = start[2] - 0.05
    below = start + np.array([-0.05, 0.05, -0.12])
    assert schema.reach({"r_hand": below}).x["r_hand"][:, 2].min() < table  # without it the hand goes under
    r = schema.reach({"r_hand": below}, fields=[AboveTable(table)])
    assert not r.reached and np.all(r.x["r_hand"][:, 2] >= table + 0.01 - 1e-6)
    assert r.error["r_hand"] > 0.07  # it stops on the plane, 8 cm above the target

    def dip(t: float) -> np.ndarray:
        return start + np.array([-0.1 * t, 0.0, -0.15 * np.sin(np.pi * t)])

    f = schema.follow({"r_hand": dip}, duration=1.0, fields=[AboveTable(table)])
    assert np.all(f.x["r_hand"][:, 2] >= table + 0.01 - 1e-6)
    assert f.x["r_hand"][-1, 0] < start[0] - 0.08  # and it still follows the path along x


def test_forward_from_eight_threads_is_the_serial_forward(icub, icub_schema) -> None:
    rng = np.random.default_rng(12)
    qs = [icub.random_configuration(rng) for _ in range(400)]
    serial = [icub_schema.forward(q) for q in qs]
    results: list = [None] * len(qs)

    def work(k: int) -> None:
        for i in range(k, len(qs), 8):
            results[i] = icub_schema.forward(qs[i])

    _in_eight_threads(work)
    for a, b in zip(serial, results, strict=True):
        for e in a:
            np.testing.assert_array_equal(a[e], b[e])
