"""Activity dynamics of the concept small world: the paper's Eqs. 1-2 with the bifurcation parameter b.

Provincial hub (Eq. 1)::

    tau_hub dh/dt = -h + (1 - b) W_prop,hub x + b TopDown

Property-specific maps (Eq. 2)::

    tau_prop dx/dt = -x + (1 - b) S_prop + b W_hub,prop h

with S_prop the Gaussian kernel of the map (:meth:`GrowingSOM.activity`). Choices made where the paper
leaves room, each for a reason:

* Weights are binary, so hub drive is normalised: a hub neuron's feed-forward input is the *mean* of its
  inputs, which keeps activities in [0, 1] however many inputs a neuron has.
* Top-down into a map that senses completes and anticipates but never erases the senses: Eq. 2's
  top-down term is max(S_prop, W h), so that with b near 1 a heard word stays heard.
* A map that has no sensory stream in this window (no colour seen, no word heard) has nothing to mix
  with, so it is driven by the hub alone (its effective b is 1). This is what lets a red colour alone
  complete the word "red" with b = 0 everywhere else.
* Top-down into a property map is the *max* over its hub neurons (a colour is evoked by any word that
  names it); top-down into the word map is the *mean* (a word such as "cube" names a shape and a size,
  and is evoked when both are present).
* The connector hub's top-down into the provincial hub (Eq. 1's "TopDown") comes only from recognised
  objects (connector neurons at or above ``recognise``) and never lowers the bottom-up evidence, so that
  imagination completes an object without erasing what is there. A provincial neuron bound to one map
  neuron only (a relay for the connector hub) passes down the connector's top-down alone.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from pmp_schema.concepts.hubs import Hub
from pmp_schema.concepts.state import History
from pmp_schema.errors import InvalidParameterError


@dataclass(frozen=True)
class Dynamics:
    """Integration settings of Eqs. 1-2.

    Attributes:
        tau_map: time constant of the property-specific maps (time unit).
        tau_hub: time constant of the hubs (time units).
        dt: Euler step (time units).
        duration: relaxation time (time units).
        record_every: keep one history sample every this many steps.
        recognise: connector-hub activity from which an object feeds back top-down, in (0, 1].

    """

    tau_map: float = 1.0
    tau_hub: float = 0.5
    dt: float = 0.2
    duration: float = 20.0
    record_every: int = 2
    recognise: float = 0.86

    def __post_init__(self) -> None:
        if not (self.tau_map > 0 and self.tau_hub > 0 and 0 < self.dt <= min(self.tau_map, self.tau_hub)):
            raise InvalidParameterError(
                f"need tau_map, tau_hub > 0 and 0 < dt <= both, got {self.tau_map}, {self.tau_hub}, {self.dt}"
            )
        if self.duration < self.dt or self.record_every < 1 or not 0 < self.recognise <= 1:
            raise InvalidParameterError(f"bad duration/record_every/recognise in {self!r}")


@dataclass(frozen=True)
class Relaxed:
    """Final activities of one relaxation.

    Attributes:
        x: per layer-1 map, activity of every neuron.
        h: provincial-hub activity, shape (capacity,).
        c: connector-hub activity, shape (capacity,).
        history: activity over time.

    """

    x: dict[str, np.ndarray]
    h: np.ndarray
    c: np.ndarray
    history: History


def _row_max(mt: sp.csr_matrix, v: np.ndarray) -> np.ndarray:
    """Row-wise max of a binary CSR matrix times v (v broadcast over columns); 0 for empty rows.

    Done on the CSR arrays directly: O(nnz), without building the product matrix.
    """
    out = np.zeros(mt.shape[0])
    if mt.nnz == 0:
        return out
    starts = mt.indptr[:-1]
    nonempty = np.diff(mt.indptr) > 0
    out[nonempty] = np.maximum.reduceat(v[mt.indices], starts[nonempty])
    return out


def relax(
    sizes: Mapping[str, int],
    sensory: Mapping[str, np.ndarray],
    provincial: Hub,
    connector: Hub,
    *,
    b: float,
    dynamics: Dynamics,
    word_map: str = "word",
) -> Relaxed:
    """Integrate Eqs. 1-2 from rest.

    Args:
        sizes: number of neurons of every layer-1 map.
        sensory: S_prop of each map that has a sensory stream now (maps left out are completed top-down).
        provincial: the provincial hub.
        connector: the connector hub.
        b: bifurcation parameter in [0, 1] (0: the senses alone; near 1: top-down imagination).
        dynamics: integration settings.
        word_map: name of the map whose top-down is the mean over its hub neurons.

    Returns:
        the :class:`Relaxed` activities.

    """
    if not 0.0 <= b <= 1.0:
        raise InvalidParameterError(f"bifurcation parameter b must be in [0, 1], got {b!r}")
    up = {m: provincial.matrix(m, n) for m, n in sizes.items()}
    down = {m: w.T.tocsr() for m, w in up.items()}
    deg = provincial.degree.copy()
    dyad = deg >= 2
    word_fan = down[word_map] @ dyad.astype(float) if word_map in down else None
    wc = connector.matrix(provincial.name, provincial.capacity)
    wc_t = wc.T.tocsr()
    deg_c = connector.degree.copy()

    x = {m: np.zeros(n) for m, n in sizes.items()}
    h = np.zeros(provincial.capacity)
    c = np.zeros(connector.capacity)
    steps = int(round(dynamics.duration / dynamics.dt))
    a_map, a_hub = dynamics.dt / dynamics.tau_map, dynamics.dt / dynamics.tau_hub
    times: list[float] = []
    rec: dict[str, list[np.ndarray]] = {m: [] for m in [*sizes, "hub", "connector"]}

    for step in range(steps + 1):
        if step % dynamics.record_every == 0:
            times.append(step * dynamics.dt)
            for m in sizes:
                rec[m].append(x[m].copy())
            rec["hub"].append(h.copy())
            rec["connector"].append(c.copy())
        if step == steps:
            break
        bu = np.zeros_like(h)
        for m, w in up.items():
            bu += w @ x[m]
        bu = np.divide(bu, deg, out=np.zeros_like(bu), where=deg > 0)
        c_drive = np.divide(wc @ h, deg_c, out=np.zeros_like(c), where=deg_c > 0)
        if b > 0 and c.size:
            gated = np.where(c >= dynamics.recognise, c, 0.0)
            td_ph = _row_max(wc_t, gated) if gated.any() else np.zeros_like(h)
        else:
            td_ph = np.zeros_like(h)
        descending = np.where(dyad, h, b * td_ph)
        h = np.clip(h + a_hub * (-h + bu + b * np.maximum(td_ph - bu, 0.0)), 0.0, 1.0)
        c = np.clip(c + a_hub * (-c + c_drive), 0.0, 1.0)
        for m in sizes:
            if m == word_map:
                td = np.divide(down[m] @ (h * dyad), word_fan, out=np.zeros(sizes[m]), where=word_fan > 0)
            else:
                td = _row_max(down[m], descending)
            if m in sensory:
                target = (1.0 - b) * sensory[m] + b * np.maximum(sensory[m], td)
            else:
                target = td
            x[m] = np.clip(x[m] + a_map * (-x[m] + target), 0.0, 1.0)

    history = History(
        t=np.asarray(times),
        activity={m: np.asarray(v) for m, v in rec.items()},
        b=np.full(len(times), float(b)),
    )
    return Relaxed(x=x, h=h, c=c, history=history)
