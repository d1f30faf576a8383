"""The action connector hub: one neuron per action, reached from object neurons by links learnt in use."""

from __future__ import annotations

from collections.abc import Mapping

from pmp_schema.actions.pushing_som import X_THRESHOLD
from pmp_schema.concepts import ConceptNetwork, Percept
from pmp_schema.errors import InvalidParameterError

#: The action neurons.
ACTIONS: tuple[str, ...] = ("reach", "grasp", "push", "tool_use")
#: Activity of an action neuron from which its action counts as afforded: one successful attempt on
#: an object whose connector neuron is (nearly) fully active links it at rate x activity = 0.5; the
#: relaxed network leaves a fully matching neuron within 1e-4 of 1, so the bar sits a tenth under 0.5.
AFFORDED = 0.45


class ActionHub:
    """Single neurons for reach, grasp, push and tool use, linked from the object connector hub.

    A link from connector-hub neuron j to action a grows by a Hebbian step each time an object that
    activates j above the threshold is acted on successfully, and decays on a failure. Perceiving
    an object then activates what can be done with it: its affordances.

    Args:
        concepts: the concept network whose connector hub feeds the action neurons.
        rate: learning rate of one experience, in (0, 1].
        threshold: connector activity from which a hub neuron takes part (the paper's 0.86).

    """

    def __init__(self, concepts: ConceptNetwork, *, rate: float = 0.5, threshold: float = X_THRESHOLD) -> None:
        if not 0 < rate <= 1:
            raise InvalidParameterError(f"rate must be in (0, 1], got {rate!r}")
        if not 0 < threshold < 1:
            raise InvalidParameterError(f"threshold must be in (0, 1), got {threshold!r}")
        self.concepts = concepts
        self.rate = float(rate)
        self.threshold = float(threshold)
        self.links: dict[int, dict[str, float]] = {}

    def _active(self, percept: Percept, b: float | None = None) -> dict[int, float]:
        act = self.concepts.object_activity(percept, b=b)
        return {j: x for j, x in act.items() if x > self.threshold}

    @staticmethod
    def _check(action: str) -> str:
        if action not in ACTIONS:
            raise InvalidParameterError(f"unknown action {action!r}; known: {', '.join(ACTIONS)}")
        return action

    def experience(self, percept: Percept, action: str, success: bool) -> None:
        """Learn from one attempt of an action on a perceived object.

        Args:
            percept: the object as perceived (its connector-hub neurons must already exist to learn).
            action: one of :data:`ACTIONS`.
            success: whether the action did what it was for (the object moved, the hand got there, ...).

        """
        self._check(action)
        for j, x in self._active(percept).items():
            w = self.links.setdefault(j, {})
            old = w.get(action, 0.0)
            # Hebbian with saturation: co-activity of object and action neuron pulls the link to 1 (or 0).
            w[action] = old + self.rate * x * ((1.0 if success else 0.0) - old)

    def affordances(self, percept: Percept, *, b: float | None = None) -> dict[str, float]:
        """Activity in [0, 1] of every action neuron when the object is perceived at ``b`` (``b_rest`` if None).

        An action neuron takes the strongest product of an active connector neuron (of the relaxed
        concept network) and its link.
        """
        out = dict.fromkeys(ACTIONS, 0.0)
        for j, x in self._active(percept, b).items():
            for a, w in self.links.get(j, {}).items():
                out[a] = max(out[a], x * w)
        return out

    def tried(self, percept: Percept, *, b: float | None = None) -> frozenset[str]:
        """The actions ever experienced on objects like this one (a link exists from an active neuron).

        An action whose neuron is silent but that was never tried is an open question, which an
        exploratory attempt can answer; one that was tried and failed is not afforded.
        """
        return frozenset(a for j in self._active(percept, b) for a in self.links.get(j, {}))

    def affords(self, percept: Percept, action: str, *, level: float = AFFORDED) -> bool:
        """Whether perceiving the object activates an action neuron to ``level`` or more."""
        return self.affordances(percept)[self._check(action)] >= level

    def state(self) -> dict[str, object]:
        """A JSON-ready copy of the learnt links."""
        return {"rate": self.rate, "threshold": self.threshold,
                "links": {str(j): dict(w) for j, w in self.links.items()}}

    def restore(self, state: Mapping[str, object]) -> None:
        """Take the links of :meth:`state`; raises KeyError, TypeError or ValueError on a bad one."""
        links = {int(j): {self._check(str(a)): float(v) for a, v in w.items()}
                 for j, w in state["links"].items()}  # type: ignore[union-attr]
        self.rate, self.threshold = float(state["rate"]), float(state["threshold"])  # type: ignore[arg-type]
        self.links = links
