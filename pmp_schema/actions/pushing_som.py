"""The pushing SOM: neurons that each hold an object's mobility P_i, reached from the connector hub by W."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from pmp_schema.errors import InvalidParameterError

#: Connector-hub activity above which a hub neuron takes part in learning and recall (the paper's 0.86).
X_THRESHOLD = 0.86


@dataclass
class PushingNeuron:
    """One neuron of the pushing SOM.

    Attributes:
        mobility: P_i, the average displacement of the objects it codes per unit force (m per unit push).
        pushes: how many unit pushes the average is over.
        spread: sum of squared deviations of those pushes from their mean (m^2), Welford's running sum.

    """

    mobility: float
    pushes: int = 1
    spread: float = 0.0

    def add(self, displacement: float) -> None:
        """Fold one more observed displacement per unit push (m) into the running mean and spread."""
        d = float(displacement)
        self.pushes += 1
        old = self.mobility
        self.mobility += (d - old) / self.pushes
        self.spread += (d - old) * (d - self.mobility)

    @property
    def std(self) -> float | None:
        """Standard deviation of the pushes it learnt from (m), or None under two pushes."""
        return math.sqrt(self.spread / (self.pushes - 1)) if self.pushes > 1 else None


@dataclass
class PushingSOM:
    """A growing map of mobilities with binary links W from connector-hub neurons (W_ji = 1).

    Attributes:
        neurons: the pushing neurons, in the order they grew.
        links: connector-hub neuron j -> the pushing neurons i with W_ji = 1.
        threshold: connector activity a hub neuron needs to link or to activate (0.86).

    """

    neurons: list[PushingNeuron] = field(default_factory=list)
    links: dict[int, set[int]] = field(default_factory=dict)
    threshold: float = X_THRESHOLD

    def __post_init__(self) -> None:
        if not 0.0 < self.threshold < 1.0:
            raise InvalidParameterError(f"threshold must be in (0, 1), got {self.threshold!r}")

    def __len__(self) -> int:
        return len(self.neurons)

    def active_hub(self, hub_activity: Mapping[int, float]) -> dict[int, float]:
        """The connector-hub neurons above the threshold, with their activity."""
        return {j: float(x) for j, x in hub_activity.items() if x > self.threshold}

    def activation(self, hub_activity: Mapping[int, float]) -> np.ndarray:
        """A_i for every pushing neuron, normalised to sum to 1 (all zeros: no neuron is active).

        A neuron's raw activity is the strongest above-threshold hub neuron linked to it; normalising
        makes P = sum A_i P_i an average when several neurons share in coding the object.
        """
        raw = np.zeros(len(self.neurons))
        for j, x in self.active_hub(hub_activity).items():
            for i in self.links.get(j, ()):
                raw[i] = max(raw[i], x)
        total = raw.sum()
        return raw / total if total > 0 else raw

    def mobility(self, hub_activity: Mapping[int, float]) -> float | None:
        """P = sum A_i P_i (m per unit push), or None when no pushing neuron is active."""
        a = self.activation(hub_activity)
        if not a.any():
            return None
        return float(a @ np.array([n.mobility for n in self.neurons]))

    def winner(self, hub_activity: Mapping[int, float]) -> int | None:
        """The most active pushing neuron, or None when none is active."""
        a = self.activation(hub_activity)
        return int(np.argmax(a)) if a.any() else None

    def grow(self, hub_activity: Mapping[int, float], displacement: float) -> int:
        """Add a neuron holding one observed displacement (m) and link every active hub neuron to it.

        Raises:
            InvalidParameterError: no connector-hub neuron is above the threshold (nothing to link).

        """
        active = self.active_hub(hub_activity)
        if not active:
            raise InvalidParameterError(
                f"no connector-hub neuron is above {self.threshold}; the object must be learnt first"
            )
        i = len(self.neurons)
        self.neurons.append(PushingNeuron(mobility=float(displacement)))
        for j in active:
            self.links.setdefault(j, set()).add(i)
        return i

    def state(self) -> dict[str, object]:
        """A JSON-ready copy of the map."""
        return {
            "threshold": self.threshold,
            "neurons": [[n.mobility, n.pushes, n.spread] for n in self.neurons],
            "links": {str(j): sorted(s) for j, s in self.links.items()},
        }

    @classmethod
    def from_state(cls, state: Mapping[str, object]) -> PushingSOM:
        """Rebuild a map from :meth:`state`; raises KeyError, TypeError or ValueError on a bad one."""
        neurons = [PushingNeuron(float(n[0]), int(n[1]), float(n[2]) if len(n) > 2 else 0.0)
                   for n in state["neurons"]]  # type: ignore[union-attr]
        links = {int(j): {int(i) for i in s} for j, s in state["links"].items()}  # type: ignore[union-attr]
        if any(i < 0 or i >= len(neurons) for s in links.values() for i in s):
            raise ValueError("a link names a pushing neuron that does not exist")
        return cls(neurons=neurons, links=links, threshold=float(state["threshold"]))  # type: ignore[arg-type]
