"""Activity dynamics of the concept small world: the paper's Eqs. 1-2 with the bifurcation parameter b.

Provincial hub, neuron k (Eq. 1)::

    tau_hub dh_k/dt = -h_k + (1 - b) sum_i W_prop,hub[k, i] x_i + b TopDown_k

Property-specific maps, neuron i (Eq. 2)::

    tau_prop dx_i/dt = -x_i + (1 - b) S_prop,i + b sum_k W_hub,prop[i, k] h_k

with h the provincial-hub activity, x the activity of the colour, shape, S1, S2 and word maps, W_prop,hub
the binary dual-dyad connectivity (W_hub,prop its transpose), S_prop the Gaussian kernel of the map
(:meth:`~pmp_schema.concepts.som.GrowingSOM.activity`), TopDown the connector hub's feedback and b in
[0, 1]. A map with no sensory stream now has S_prop = 0, so with b = 0 it stays silent and with b near 1 it is completed
top-down: b acts on every map. Departures, each for a reason (rows in docs/fidelity.md):

* Sum -> mean of a hub neuron's inputs: weights are binary and fan-in varies (1 to 3), so the mean keeps
  activities in [0, 1] and makes a dyad half active when one of its two inputs is.
* Where a map senses, (1 - b) S + b W h becomes (1 - b) S + b max(S, W h): top-down completes and
  anticipates but never erases what is sensed. Literally, b = 0.9 would drive a seen red to 0.55 and
  no percept would be recognised at the b that completes words.
* The provincial hub keeps its whole bottom-up drive (Eq. 1's (1 - b) is dropped, and TopDown enters as
  b max(TopDown - bottom-up, 0)): a dyad has no connector above it, so (1 - b) would only scale every
  top-down completion down to nothing as b -> 1, the opposite of what b near 1 means.
* Top-down into a property neuron is the max over its dyads (any word that names a colour evokes it);
  into a word neuron the least of its dyads: a word names the conjunction of what it was taught with
  (a shape, a magnitude and a proportion), so an object that shares one of them (every compact object
  has S2 = 1) does not evoke it. With a sum or a mean a seen green cube evokes "sphere" and "pyramid"
  at 0.4 and imagining at b = 0.95 explores instead of completing.
* TopDown comes only from recognised objects (connector activity >= ``recognise``); a provincial
  neuron bound to one map neuron (a relay for the connector hub) passes it down.

Integration: explicit Euler with step dt, from rest (or from a previous state), stopping as soon as
no activity changes by more than ``tol`` in one step (and after at least ``min_duration``), at most
``duration / dt`` steps per phase. With the defaults (dt = tau_hub: the hubs reach their drive in one
step; tol = 1e-4, at least 4 and at most 60 steps) a relaxation takes 15-45 steps. Only neurons that
can become active are stepped (sensory drive above :data:`EPS`, or bound to a hub neuron that is
reached); connector neurons that cannot reach ``recognise`` (and so never feed back) are found from a
few pivot inputs each and set to their fixed point once, at the end, and their history is recorded
as rest.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from pmp_schema.concepts.hubs import Hub
from pmp_schema.concepts.kernels import connector_rest, live_sets, pivots, relax_kernel
from pmp_schema.concepts.state import History
from pmp_schema.errors import InvalidParameterError

EPS = 1e-9
"""Sensory drive below which a map neuron is not stepped (it stays at rest): far below every threshold."""


@dataclass(frozen=True)
class Dynamics:
    """Integration settings of Eqs. 1-2.

    Attributes:
        tau_map: time constant of the property-specific maps (time unit).
        tau_hub: time constant of the hubs (time units).
        dt: Euler step (time units).
        duration: longest relaxation (time units).
        record_every: keep one history sample every this many steps.
        recognise: connector-hub activity from which an object feeds back top-down, in (0, 1].
        tol: stop once no activity changes by more than this in one step.
        min_duration: shortest relaxation (time units).

    """

    tau_map: float = 1.0
    tau_hub: float = 0.5
    dt: float = 0.5
    duration: float = 30.0
    record_every: int = 1
    recognise: float = 0.86
    tol: float = 1e-4
    min_duration: float = 2.0

    def __post_init__(self) -> None:
        if not (self.tau_map > 0 and self.tau_hub > 0 and 0 < self.dt <= min(self.tau_map, self.tau_hub)):
            raise InvalidParameterError(
                f"need tau_map, tau_hub > 0 and 0 < dt <= both, got {self.tau_map}, {self.tau_hub}, {self.dt}"
            )
        if self.duration < self.dt or self.record_every < 1 or not 0 < self.recognise <= 1:
            raise InvalidParameterError(f"bad duration/record_every/recognise in {self!r}")
        if not (self.tol > 0 and 0 <= self.min_duration <= self.duration):
            raise InvalidParameterError(f"need tol > 0 and 0 <= min_duration <= duration in {self!r}")


@dataclass(frozen=True)
class Wiring:
    """The learnt connectivity as flat CSR arrays (what the kernels step), for one version of the hubs.

    Attributes:
        offsets: per layer-1 map, (first, end) index of its neurons in the concatenated map vector.
        is_word: per map neuron, whether it belongs to the word map.
        dyad: per provincial neuron, whether it binds two or more inputs.
        up, down: W_prop,hub (hub -> inputs) and its transpose, each (indptr, indices).
        deg_h: inputs of every provincial neuron.
        cup: connector -> provincial inputs.
        cdown: its transpose (provincial neuron -> the connectors it feeds).
        pivot: provincial neuron -> the connectors indexed under it (see kernels.pivots).
        recognise: the ``Dynamics.recognise`` the pivots were chosen for.
        bounds: first neuron of every layer-1 map, then the end of the last.
        deg_c: inputs of every connector neuron.
        key: the versions it was built from.

    """

    offsets: dict[str, tuple[int, int]]
    is_word: np.ndarray
    dyad: np.ndarray
    up: tuple[np.ndarray, np.ndarray]
    down: tuple[np.ndarray, np.ndarray]
    deg_h: np.ndarray
    cup: tuple[np.ndarray, np.ndarray]
    cdown: tuple[np.ndarray, np.ndarray]
    pivot: tuple[np.ndarray, np.ndarray]
    recognise: float
    bounds: np.ndarray
    deg_c: np.ndarray
    key: tuple

    @property
    def n_maps(self) -> int:
        """Number of layer-1 neurons, all maps together."""
        return int(self.is_word.shape[0])


def _csr(rows: np.ndarray, cols: np.ndarray, n_rows: int) -> tuple[np.ndarray, np.ndarray]:
    order = np.lexsort((cols, rows))
    ptr = np.zeros(n_rows + 1, dtype=np.int64)
    np.add.at(ptr, rows + 1, 1)
    return np.cumsum(ptr), cols[order].astype(np.int64)


def _edges(hub: Hub, offsets: Mapping[str, tuple[int, int]]) -> tuple[np.ndarray, np.ndarray]:
    pairs = [hub.edges(source) for source in offsets]
    rows = [r for r, _ in pairs]
    cols = [c + start for (_, c), (start, _) in zip(pairs, offsets.values(), strict=True)]
    return np.concatenate(rows), np.concatenate(cols)


def wire(
    sizes: Mapping[str, int], provincial: Hub, connector: Hub, *, recognise: float, word_map: str = "word"
) -> Wiring:
    """Compile the hubs' bindings into a :class:`Wiring` (O(connections))."""
    offsets, start = {}, 0
    for m, n in sizes.items():
        offsets[m] = (start, start + int(n))
        start += int(n)
    is_word = np.zeros(start, dtype=np.bool_)
    if word_map in offsets:
        is_word[slice(*offsets[word_map])] = True
    r, c = _edges(provincial, offsets)
    nh, nc = provincial.capacity, connector.capacity
    deg_h = provincial.degree.copy()
    cr, cc = _edges(connector, {provincial.name: (0, nh)})
    cup, cdown, deg_c = _csr(cr, cc, nc), _csr(cc, cr, nh), connector.degree.copy()
    return Wiring(
        offsets=offsets,
        is_word=is_word,
        dyad=deg_h >= 2,
        up=_csr(r, c, nh),
        down=_csr(c, r, start),
        deg_h=deg_h,
        cup=cup,
        cdown=cdown,
        pivot=pivots(*cup, deg_c, np.diff(cdown[0]), float(recognise)),
        recognise=float(recognise),
        bounds=np.array([a for a, _ in offsets.values()] + [start], dtype=np.int64),
        deg_c=deg_c,
        key=key(sizes, provincial, connector, recognise),
    )


def key(sizes: Mapping[str, int], provincial: Hub, connector: Hub, recognise: float) -> tuple:
    """What a :class:`Wiring` depends on: map sizes, hub versions and the recognition threshold."""
    return (
        tuple(sizes.items()), provincial.version, provincial.capacity, connector.version, connector.capacity,
        float(recognise),
    )


@dataclass(frozen=True)
class Relaxed:
    """Final activities of one relaxation.

    Attributes:
        x: all layer-1 activities, concatenated in the wiring's map order.
        h: provincial-hub activity, shape (capacity,).
        c: connector-hub activity, shape (capacity,).
        top_down: the top-down drive W_hub,prop h into every layer-1 neuron at the end.
        steps: Euler steps taken.
        history: activity over time.
        live: the (map, provincial, connector) neurons that were stepped, sorted index arrays.

    """

    x: np.ndarray
    h: np.ndarray
    c: np.ndarray
    top_down: np.ndarray
    steps: int
    history: History
    live: tuple[np.ndarray, np.ndarray, np.ndarray]

    def maps(self, wiring: Wiring) -> dict[str, np.ndarray]:
        """The layer-1 activities split per map."""
        return {m: self.x[a:e] for m, (a, e) in wiring.offsets.items()}


def reachable(wiring: Wiring, s: np.ndarray, *, dynamics: Dynamics) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The (map, provincial, connector) neurons a relaxation on drive ``s`` steps (see kernels.live_sets)."""
    if dynamics.recognise != wiring.recognise:
        raise InvalidParameterError(
            f"the wiring was built for recognise = {wiring.recognise}, not {dynamics.recognise}"
        )
    return live_sets(
        s, EPS, *wiring.up, *wiring.down, wiring.dyad, *wiring.cup, *wiring.pivot, wiring.deg_c, dynamics.recognise
    )


def relax(
    wiring: Wiring,
    s: np.ndarray,
    sensed: np.ndarray,
    *,
    b: float,
    dynamics: Dynamics,
    start: Relaxed | None = None,
) -> Relaxed:
    """Integrate Eqs. 1-2 from rest, or onwards from ``start`` (a later phase of the same perception).

    Args:
        wiring: the compiled connectivity.
        s: S_prop of every layer-1 neuron (0 where its map senses nothing now).
        sensed: per layer-1 neuron, whether its map has a sensory stream now.
        b: bifurcation parameter in [0, 1] (0: the senses alone; near 1: top-down imagination).
        dynamics: integration settings.
        start: where to continue from, on the same ``s``; its history is continued and its live
            sets are stepped again.

    Returns:
        the :class:`Relaxed` activities.

    """
    if not (isinstance(b, int | float) and 0.0 <= b <= 1.0):
        raise InvalidParameterError(f"bifurcation parameter b must be in [0, 1], got {b!r}")
    d = dynamics
    s = np.asarray(s, dtype=float)
    if start is None:
        x, h, c = np.zeros(wiring.n_maps), np.zeros(wiring.deg_h.shape[0]), np.zeros(wiring.deg_c.shape[0])
        live = reachable(wiring, s, dynamics=d)
    else:
        x, h, c, live = start.x.copy(), start.h.copy(), start.c.copy(), start.live
    max_steps = int(round(d.duration / d.dt))
    rows = max_steps // d.record_every + 2
    rec = [np.empty((rows, idx.shape[0])) for idx in live]
    steps, n, td = relax_kernel(
        x, h, c, s, np.asarray(sensed, dtype=np.bool_), wiring.is_word, wiring.dyad, *live,
        *wiring.up, wiring.deg_h, *wiring.down, *wiring.cup, wiring.deg_c,
        float(b), d.dt / d.tau_map, d.dt / d.tau_hub, d.recognise, max_steps,
        int(round(d.min_duration / d.dt)), d.tol, d.record_every, *rec,
    )
    stepped = np.zeros(c.shape[0], dtype=np.bool_)
    stepped[live[2]] = True
    connector_rest(c, h, *wiring.cdown, wiring.deg_c, stepped)
    t0 = 0.0 if start is None else float(start.history.t[-1]) + d.dt
    t = t0 + d.dt * np.minimum(np.arange(n) * d.record_every, steps)
    history = History(t=t, b=np.full(n, float(b)), recorded=_recorded(wiring, live, rec, n, h.shape[0], c.shape[0]))
    if start is not None:
        history = start.history.extend(history)
    return Relaxed(x=x, h=h, c=c, top_down=td, steps=int(steps), history=history, live=live)


def _recorded(wiring: Wiring, live: tuple, rec: list[np.ndarray], n: int, nh: int, nc: int) -> dict:
    """The history buffers split per map (live map neurons are sorted, so each map is one slice)."""
    cuts = np.searchsorted(live[0], wiring.bounds)
    recorded = {}
    for k, (m, (a, e)) in enumerate(wiring.offsets.items()):
        lo, hi = cuts[k], cuts[k + 1]
        recorded[m] = (e - a, live[0][lo:hi] - a, rec[0][:n, lo:hi])
    recorded["hub"] = (nh, live[1], rec[1][:n])
    recorded["connector"] = (nc, live[2], rec[2][:n])
    return recorded
