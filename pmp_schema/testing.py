"""Kinematics assertions for a user's own tests: is my body's model my URDF, are its Jacobians right?

Use them from pytest on any body::

    from pmp_schema.testing import assert_fk_matches_urdf, assert_jacobians_match_fd, assert_within_limits

    def test_my_arm():
        body = pmp.robots.from_urdf("my_arm.urdf", effectors=["tool0"])
        assert_fk_matches_urdf(body, "my_arm.urdf", samples=50)
        assert_jacobians_match_fd(body)
        assert_within_limits(pmp.BodySchema(body).reach({"tool0": [0.4, 0.1, 0.3]}), body)

Each raises ``AssertionError`` with the worst frame, the error and the configuration where it occurred.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from pmp_schema.kinematics_check import compare_jacobians, compare_with_urdf
from pmp_schema.network.rollout import Rollout
from pmp_schema.robots.body import Body


def assert_fk_matches_urdf(
    body: Body, urdf: str | Path, *, samples: int = 20, seed: int = 0, atol: float = 1e-6,
    locked: Mapping[str, float] | None = None,
) -> None:
    """Assert that the body places every link where yourdfpy, parsing ``urdf`` independently, does.

    Args:
        body: the body (Pinocchio model, locked joints baked in).
        urdf: the URDF the body was loaded from.
        samples: random configurations inside the joint limits.
        seed: seed of the draw.
        atol: largest position (m) and rotation (rad) difference accepted.
        locked: the values the body's locked joints were locked at, where not the loader's default
            (0, or mid-range where 0 is outside the limits).

    Raises:
        AssertionError: naming the worst link, its error and the configuration.

    """
    c = compare_with_urdf(body, urdf, samples=samples, seed=seed, locked=locked)
    if c.position_error > atol or c.rotation_error > atol:
        raise AssertionError(
            f"{body.name}: link {c.frame!r} differs from the URDF by {c.position_error:.3g} m and "
            f"{c.rotation_error:.3g} rad (atol {atol:g}) at q = {np.round(c.q, 6).tolist()}")


def assert_jacobians_match_fd(
    body: Body, frames: Sequence[str] | None = None, *, samples: int = 5, seed: int = 0, eps: float = 1e-6,
    atol: float = 1e-5,
) -> None:
    """Assert that Pinocchio's frame Jacobians equal central differences of the frames' placements.

    Args:
        body: the body.
        frames: frames to check (default: the body's effectors).
        samples: random configurations inside the limits.
        seed: seed of the draw.
        eps: finite-difference step (rad or m).
        atol: largest entry error accepted (m/rad linear, rad/rad angular).

    Raises:
        AssertionError: naming the worst frame and the configuration.

    """
    c = compare_jacobians(body, frames, samples=samples, seed=seed, eps=eps)
    if c.position_error > atol or c.rotation_error > atol:
        raise AssertionError(
            f"{body.name}: the Jacobian of {c.frame!r} differs from finite differences by {c.position_error:.3g} "
            f"(linear) and {c.rotation_error:.3g} (angular), atol {atol:g}, at q = {np.round(c.q, 6).tolist()}")


def assert_within_limits(rollout: Rollout, body: Body, *, tol: float = 1e-9) -> None:
    """Assert that every sample of a rollout is finite and keeps every joint inside its limits.

    Args:
        rollout: a rollout of a schema built on ``body``.
        body: the body.
        tol: slack on the limits (rad or m).

    Raises:
        AssertionError: naming the first sample and joint outside its range, or a non-finite value.

    """
    if tuple(rollout.joint_names) != tuple(body.joint_names):
        raise AssertionError(f"the rollout's joints {rollout.joint_names} are not those of body {body.name!r}")
    arrays = {"q": rollout.q, "tau": rollout.tau, "t": rollout.t,
              **{f"x[{e}]": v for e, v in rollout.x.items()}, **{f"force[{e}]": v for e, v in rollout.force.items()}}
    for name, values in arrays.items():
        if not np.all(np.isfinite(values)):
            raise AssertionError(f"rollout {name} is not finite (first bad sample: "
                                 f"{int(np.argwhere(~np.isfinite(values))[0][0])})")
    outside = (rollout.q < body.lower - tol) | (rollout.q > body.upper + tol)
    if np.any(outside):
        k, j = (int(v) for v in np.argwhere(outside)[0])
        raise AssertionError(
            f"sample {k} (t = {rollout.t[k]:.4g} s): {body.joint_names[j]} = {rollout.q[k, j]:.6g} is outside "
            f"[{body.lower[j]:.6g}, {body.upper[j]:.6g}]")
