"""A force field of your own: keep the hands above a table top, with reach and follow.

A field is one class with a ``bind`` method that says what it supplies to a relaxation
(``pmp.fields.BoundContribution``): here a repulsive joint torque (J^T F of an upward force that grows as a hand
nears the plane) and a hard contact (a step that would take a hand below the plane stops on it).
Nothing in the package changes. Run: ``python examples/custom_field.py``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

import pmp_schema as pmp


class AboveTable(pmp.fields.Contribution):
    """Keeps effector frames above the horizontal plane z = ``height`` + ``margin`` (m).

    Args:
        height: the table top's height in the root frame (m).
        effectors: the frames to keep above it; None for every effector of the network.
        margin: clearance above the table (m).
        stiffness: upward force at the clearance height (N), falling to 0 at ``influence`` above it.
        influence: height of the repulsive zone above the clearance height (m).
    """

    def __init__(self, height: float, effectors: Sequence[str] | None = None, *, margin: float = 0.01,
                 stiffness: float = 2.0, influence: float = 0.05) -> None:
        self.floor = float(height) + float(margin)
        self.effectors, self.stiffness, self.influence = effectors, float(stiffness), float(influence)

    def bind(self, ctx: pmp.fields.FieldContext) -> pmp.fields.BoundContribution:
        """A torque at every sample and hard rows for the guarded frames."""
        frames = tuple(ctx.frame_id(e) for e in (self.effectors or ctx.effectors))

        def torque(c: pmp.fields.FieldContext) -> np.ndarray:
            tau = np.zeros_like(c.q)
            for f in frames:
                d = c.position(f)[2] - self.floor
                if d < self.influence:
                    push = self.stiffness * min(1.0, (self.influence - d) / self.influence)
                    tau += c.jacobian(f)[2] * push  # J^T of an upward force
            return tau

        def contacts(c: pmp.fields.FieldContext, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
            rows, rhs = [], []
            for f in frames:
                jz, z = c.jacobian(f)[2], c.position(f)[2]
                if z + jz @ dq < self.floor:  # the step would go below: stop on the plane
                    rows.append(jz)
                    rhs.append(self.floor - z)
            return (np.array(rows), np.array(rhs)) if rows else None

        return pmp.fields.BoundContribution(torque=torque, contacts=contacts, frames=frames)


def main() -> None:
    body = pmp.robots.icub()
    schema = pmp.BodySchema(body, effectors=["r_hand"])
    start = schema.forward(body.neutral())["r_hand"]
    table = start[2] - 0.05
    below = start + np.array([-0.05, 0.05, -0.12])  # a target under the table top
    free = schema.reach({"r_hand": below})
    kept = schema.reach({"r_hand": below}, fields=[AboveTable(table)])
    print(f"table top at z = {table:.3f} m; target at z = {below[2]:.3f} m")
    print(f"  without the field: {free.summary()}, lowest hand z = {free.x['r_hand'][:, 2].min():.3f} m")
    print(f"  with the field:    {kept.summary()}, lowest hand z = {kept.x['r_hand'][:, 2].min():.3f} m")
    dip = lambda t: start + np.array([-0.1 * t, 0.0, -0.15 * np.sin(np.pi * t)])  # noqa: E731
    path = schema.follow({"r_hand": dip}, duration=1.0, fields=[AboveTable(table)])
    print(f"  following a dip:   lowest hand z = {path.x['r_hand'][:, 2].min():.3f} m")


if __name__ == "__main__":
    main()
