"""A real action: what the agent did in the world and, with the robot's own body, how the body executed it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pmp_schema.network.rollout import Rollout
from pmp_schema.world.execution import Contact, Execution


@dataclass(frozen=True)
class RealAction:
    """One action executed in the world.

    Attributes:
        kind: "reach", "grasp", "carry", "insert", "release", "push", "retract", "attach", "detach" or
            "explore" (an exploratory grasp, to learn whether the object affords grasping).
        effector: the effector that acted.
        goal: what it aimed at, in words.
        commanded: the path sent to the effector (m, (N, 3)).
        final_position: where the effector ended (m, (3,)).
        ok: whether the world did what was intended (a grasp engaged, a push moved the object, ...).
        rollouts: the overt body-schema rollouts that drove it (for animation).
        objects: every object's perceived position once the action was done (m, (3,)).
        executions: in a world with the robot's own body, how its joints tracked each rollout (the
            executed q(t) and hand paths beside the imagined ones, the contacts); empty otherwise.
        unpredicted: the contacts of those executions that imagination did not predict: any link on
            the table, or a link other than the acting hand's on an object.
        refused: why the action was not done, in words, when imagination judged its movement failed
            (no overt action for a covert failure: nothing moved); "" when it was done.

    """

    kind: str
    effector: str
    goal: str
    commanded: np.ndarray
    final_position: np.ndarray
    ok: bool = True
    rollouts: tuple[Rollout, ...] = ()
    objects: dict[str, np.ndarray] = field(default_factory=dict)
    executions: tuple[Execution, ...] = ()
    unpredicted: tuple[Contact, ...] = ()
    refused: str = ""

    @property
    def deviation(self) -> float:
        """Largest distance between the executed and the imagined path of the acting effector (m); nan if none."""
        moved = [ex.hand_deviation(self.effector) for ex in self.executions if self.effector in ex.imagined]
        return max(moved, default=float("nan"))

    def report(self) -> str:
        """One line: the executed against the imagined path (mm) and the contacts imagination did not predict."""
        if self.refused:
            return f"{self.kind} ({self.effector}) {self.goal}: refused, {self.refused}"
        odd = ", ".join(f"{c.link} on {c.other} ({c.peak_force:.1f} N)" for c in self.unpredicted)
        return (f"{self.kind} ({self.effector}): executed within {1000 * self.deviation:.1f} mm of the imagined path"
                + (f"; contacts imagination did not predict: {odd}" if odd else ""))
