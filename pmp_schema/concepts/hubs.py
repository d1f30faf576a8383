"""Provincial and connector hubs: sparse, growing layers that bind neurons of lower maps.

The paper's three wiring rules live here:

* **preferential attachment** with a fitness gradient: a lower layer attaches to the hub that is both fit
  for it (layer-1 maps prefer the provincial hub, provincial hubs the connector hub) and well connected
  ("fit gets richer" times "rich gets richer"). Fitness is the level's gradient times the share of
  the hub's pool still free, so it changes with learning: a crowded hub (space and wiring are
  scarce) loses new comers to a less connected one of the same level;
* **temporal coincidence**: neurons of different maps that are co-active within one learning window are
  connected *through* a hub neuron, never directly to each other;
* **dual-dyad connectivity**: winners i and j that activate hub neuron k get W_ik = W_jk = 1, and k is
  drawn at random from the hub neurons whose internal weights are still zero.

Weights are binary and kept as coordinate lists, turned into CSR matrices on demand, so memory and the
cost of a matrix-vector product grow with the number of connections, not with neurons squared.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import scipy.sparse as sp

from pmp_schema.errors import InvalidParameterError

Member = tuple[str, int]
"""One input of a hub neuron: (source map or hub name, neuron index in that source)."""

FITNESS: dict[tuple[str, str], float] = {
    ("map", "provincial"): 1.0,
    ("map", "connector"): 0.0,
    ("provincial", "connector"): 1.0,
    ("provincial", "provincial"): 0.0,
}
"""Fitness of a hub level for a lower level: the gradient that space and wiring constraints impose."""


class Hub:
    """A growing hub: a pool of neurons, each bound to a few neurons of lower maps or hubs.

    Args:
        name: the hub's name ("hub" for the provincial hub, "connector" for the connector hub).
        level: "provincial" or "connector" (sets its fitness for :func:`preferential_attachment`).
        rng: random generator used to draw fresh neurons.
        capacity: initial number of neurons; the pool doubles when no neuron with zero weights is left.

    """

    def __init__(self, name: str, level: str, *, rng: np.random.Generator, capacity: int = 36) -> None:
        if level not in ("provincial", "connector"):
            raise InvalidParameterError(f"hub level must be 'provincial' or 'connector', got {level!r}")
        if capacity < 1:
            raise InvalidParameterError(f"hub capacity must be >= 1, got {capacity!r}")
        self.name = name
        self.level = level
        self._rng = rng
        self.capacity = int(capacity)
        self.members: dict[int, tuple[Member, ...]] = {}
        self._by_members: dict[frozenset[Member], int] = {}
        self._free: list[int] = list(range(self.capacity))
        self._coo: dict[str, tuple[list[int], list[int]]] = {}
        self._csr: dict[str, sp.csr_matrix] = {}
        self._deg = np.zeros(self.capacity)
        self._connections = 0
        self.version = 0

    @property
    def connections(self) -> int:
        """Number of binary connections into the hub."""
        return self._connections

    @property
    def degree(self) -> np.ndarray:
        """Number of inputs of every neuron of the pool, shape (capacity,)."""
        if self._deg.shape[0] != self.capacity:
            self._deg = np.concatenate([self._deg, np.zeros(self.capacity - self._deg.shape[0])])
        return self._deg

    def fitness(self, level: str) -> float:
        """Fitness of this hub for a neuron of ``level``: the gradient times the free share of its pool.

        The share is (free + 1) / (capacity + 1): a full pool still grows (it doubles), so it is unfit,
        never closed.
        """
        return FITNESS.get((level, self.level), 0.0) * (len(self._free) + 1) / (self.capacity + 1)

    def find(self, members: Sequence[Member]) -> int | None:
        """Return the neuron bound to exactly these inputs, if any."""
        return self._by_members.get(frozenset(members))

    def bind(self, members: Sequence[Member]) -> int:
        """Dual-dyad binding: give a fresh neuron k the inputs ``members`` (W = 1 each) and return k.

        A neuron already bound to exactly these inputs is reused, so teaching the same pair twice does
        not duplicate it.
        """
        key = frozenset(members)
        if not key:
            raise InvalidParameterError(f"{self.name}: a hub neuron needs at least one input")
        if key in self._by_members:
            return self._by_members[key]
        if not self._free:
            self._free = list(range(self.capacity, 2 * self.capacity))
            self.capacity *= 2
            self._csr.clear()
        # The paper draws k among the hub neurons whose internal weights are still zero.
        pick = int(self._rng.integers(len(self._free)))
        self._free[pick], self._free[-1] = self._free[-1], self._free[pick]
        k = self._free.pop()
        self._attach(k, tuple(sorted(key)))
        return k

    def _attach(self, k: int, members: tuple[Member, ...]) -> None:
        self.version += 1
        self.members[k] = members
        self.degree[k] = len(members)
        self._connections += len(members)
        self._by_members[frozenset(members)] = k
        for source, i in members:
            rows, cols = self._coo.setdefault(source, ([], []))
            rows.append(k)
            cols.append(int(i))
            self._csr.pop(source, None)

    def edges(self, source: str) -> tuple[np.ndarray, np.ndarray]:
        """The connections from ``source`` as (hub neuron, source neuron) index arrays."""
        rows, cols = self._coo.get(source, ([], []))
        return np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64)

    def matrix(self, source: str, n_source: int) -> sp.csr_matrix:
        """Binary connectivity from ``source`` into the hub, shape (capacity, n_source)."""
        cached = self._csr.get(source)
        if cached is not None and cached.shape == (self.capacity, n_source):
            return cached
        rows, cols = self._coo.get(source, ([], []))
        m = sp.csr_matrix(
            (np.ones(len(rows)), (np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64))),
            shape=(self.capacity, n_source),
        )
        self._csr[source] = m
        return m

    def bottom_up(self, activity: Mapping[str, np.ndarray]) -> np.ndarray:
        """Feed-forward drive of every hub neuron: the mean activity of its inputs, in [0, 1]."""
        total = np.zeros(self.capacity)
        for source, x in activity.items():
            if source in self._coo:
                total += self.matrix(source, len(x)) @ x
        deg = self.degree
        return np.divide(total, deg, out=np.zeros_like(total), where=deg > 0)

    def state(self) -> dict[str, object]:
        """Plain data for saving: capacity, free-neuron order and the members of every bound neuron."""
        return {
            "capacity": self.capacity,
            "free": list(self._free),
            "members": [[k, [[s, i] for s, i in m]] for k, m in sorted(self.members.items())],
        }

    def restore(self, state: Mapping[str, object]) -> None:
        """Replace the hub's learnt state by one made by :meth:`state`."""
        self.capacity = int(state["capacity"])  # type: ignore[arg-type]
        self._free = [int(k) for k in state["free"]]  # type: ignore[union-attr]
        self.members.clear()
        self._by_members.clear()
        self._coo.clear()
        self._csr.clear()
        self._deg = np.zeros(self.capacity)
        self._connections = 0
        self.version += 1
        for k, members in state["members"]:  # type: ignore[union-attr]
            self._attach(int(k), tuple((str(s), int(i)) for s, i in members))


def attachment_weights(level: str, hubs: Sequence[Hub]) -> np.ndarray:
    """Fitness-connectivity product of every hub for a neuron of ``level``: fitness * (1 + connections)."""
    return np.array([h.fitness(level) * (1.0 + h.connections) for h in hubs])


def preferential_attachment(level: str, hubs: Sequence[Hub], rng: np.random.Generator) -> Hub:
    """Choose the hub a neuron of ``level`` ("map" or "provincial") connects to.

    The probability of a hub is its fitness for that level times (1 + its number of connections), the
    fitness-connectivity product of growing scale-free networks (see :func:`attachment_weights`).

    Raises:
        InvalidParameterError: if no hub is fit for the level.

    """
    weights = attachment_weights(level, hubs)
    if weights.sum() <= 0:
        raise InvalidParameterError(f"no hub accepts connections from level {level!r}")
    return hubs[int(rng.choice(len(hubs), p=weights / weights.sum()))]
