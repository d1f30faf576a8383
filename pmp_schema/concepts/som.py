"""A growing self-organising map: one property-specific map of layer 1 (colour, shape, S1, S2 or word).

Learning follows the paper's two steps: the winner is the neuron whose sensory weights are nearest the
stimulus, and the winner's weights move towards the stimulus (Hebbian adaptation). The map grows a new
neuron when its best neuron codes the stimulus too weakly. Bottom-up activity is the Gaussian kernel of
S_prop, scaled so that a neuron whose weights equal the stimulus has activity 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pmp_schema.errors import InvalidParameterError
from pmp_schema.jit import kernel


@dataclass(frozen=True)
class Learnt:
    """What one learning step did to a map.

    Attributes:
        neuron: index of the neuron that now codes the stimulus.
        grew: True when that neuron was grown for this stimulus.
        activity: its bottom-up activity before learning, in [0, 1] (0 for a grown neuron).

    """

    neuron: int
    grew: bool
    activity: float


class GrowingSOM:
    """One growing, property-specific self-organising map.

    Neurons also carry the map's topology (the competitive Hebbian rule of growing maps): a grown neuron
    is linked to the two nearest neurons already in the map. The links are used to report the small
    world of the learnt graph, not by the activity dynamics.

    Args:
        name: the map's name ("color", "shape", "magnitude", "proportion", "word").
        dim: length of the sensory vectors.
        sigma: width of the Gaussian kernel, in the units of the sensory vector.
        grow_below: a stimulus whose best neuron's activity is below this (in (0, 1)) grows a neuron.
        learning_rate: fraction of the distance the winner moves towards the stimulus, in (0, 1].

    """

    def __init__(
        self, name: str, dim: int, *, sigma: float, grow_below: float = 0.7, learning_rate: float = 0.3
    ) -> None:
        if dim < 1:
            raise InvalidParameterError(f"dim must be >= 1, got {dim!r}")
        if not (np.isfinite(sigma) and sigma > 0):
            raise InvalidParameterError(f"sigma must be > 0, got {sigma!r}")
        if not 0 < grow_below < 1:
            raise InvalidParameterError(f"grow_below must be in (0, 1), got {grow_below!r}")
        if not 0 < learning_rate <= 1:
            raise InvalidParameterError(f"learning_rate must be in (0, 1], got {learning_rate!r}")
        self.name = name
        self.dim = int(dim)
        self.sigma = float(sigma)
        self.grow_below = float(grow_below)
        self.learning_rate = float(learning_rate)
        self._weights = np.zeros((0, self.dim))
        self._norms = np.zeros(0)
        self._codes: BinaryCodes | None = BinaryCodes(self.dim)
        self.labels: list[str | None] = []
        self.edges: set[tuple[int, int]] = set()

    @property
    def size(self) -> int:
        """Number of neurons."""
        return self._weights.shape[0]

    @property
    def weights(self) -> np.ndarray:
        """Sensory weights, shape (size, dim); a read-only view."""
        view = self._weights.view()
        view.flags.writeable = False
        return view

    def _check(self, stimulus: np.ndarray) -> np.ndarray:
        s = np.asarray(stimulus, dtype=float)
        if s.shape != (self.dim,) or not np.all(np.isfinite(s)):
            raise InvalidParameterError(
                f"{self.name} stimulus must be {self.dim} finite values, got {stimulus!r}"
            )
        return s

    def activity(self, stimulus: np.ndarray) -> np.ndarray:
        """Bottom-up activity of every neuron: exp(-|s_i - S|^2 / (2 sigma^2)), in [0, 1].

        The paper's kernel carries a 1/sqrt(2 pi sigma) factor; it is dropped so that activities of maps
        with different widths are comparable and a perfect match is 1.
        """
        s = self._check(stimulus)
        if self._codes is not None and (a := self._codes.activity(s, self.sigma)) is not None:
            return a
        # |w - s|^2 = |w|^2 - 2 w.s + |s|^2: one matrix-vector product, no (size, dim) temporary.
        d2 = np.maximum(self._norms - 2.0 * (self._weights @ s) + s @ s, 0.0)
        return np.exp(-d2 / (2.0 * self.sigma**2))

    def winner(self, stimulus: np.ndarray) -> tuple[int | None, float]:
        """Nearest neuron and its activity; (None, 0.0) for an empty map."""
        if self.size == 0:
            self._check(stimulus)
            return None, 0.0
        a = self.activity(stimulus)
        i = int(np.argmax(a))
        return i, float(a[i])

    def learn(self, stimulus: np.ndarray, *, label: str | None = None) -> Learnt:
        """One learning step: adapt the winner, or grow a neuron if nothing codes the stimulus well enough.

        Args:
            stimulus: the sensory vector.
            label: a name for a grown neuron (the word map labels its neurons with their words).

        Returns:
            the :class:`Learnt` neuron.

        """
        s = self._check(stimulus)
        i, a = self.winner(s)
        if i is None or a < self.grow_below:
            return Learnt(neuron=self.grow(s, label=label), grew=True, activity=0.0 if i is None else a)
        self._weights[i] += self.learning_rate * (s - self._weights[i])
        if self._codes is not None and not self._codes.replace(i, self._weights[i]):
            self._codes = None  # a weight left {0, 1}: back to the general distance
        self._norms[i] = self._weights[i] @ self._weights[i]
        if label is not None and self.labels[i] is None:
            self.labels[i] = label
        return Learnt(neuron=i, grew=False, activity=a)

    def grow(self, stimulus: np.ndarray, *, label: str | None = None) -> int:
        """Add a neuron whose sensory weights are the stimulus; link it to its two nearest neighbours."""
        s = self._check(stimulus)
        new = self.size
        if new:
            d2 = self._norms - 2.0 * (self._weights @ s)  # |w - s|^2 - |s|^2: the same order
            for j in np.argsort(d2, kind="stable")[:2]:
                self.edges.add((int(j), new))
        self._weights = np.vstack([self._weights, s[None, :]])
        self._norms = np.append(self._norms, s @ s)
        if self._codes is not None and not self._codes.append(s):
            self._codes = None
        self.labels.append(label)
        return new

    def restore(self, weights: np.ndarray, labels: list[str | None], edges: list[tuple[int, int]]) -> None:
        """Replace the map's learnt state (used when loading a saved network)."""
        w = np.asarray(weights, dtype=float).reshape(-1, self.dim)
        if len(labels) != w.shape[0]:
            raise InvalidParameterError(f"{self.name}: {len(labels)} labels for {w.shape[0]} neurons")
        self._weights = w.copy()
        self._norms = np.einsum("ij,ij->i", w, w)
        self._codes = BinaryCodes(self.dim)
        if not all(self._codes.append(row) for row in w):
            self._codes = None
        self.labels = list(labels)
        self.edges = {(int(a), int(b)) for a, b in edges}


class BinaryCodes:
    """The map's weights packed as bits, while every weight is 0 or 1 (the 120-bit shape identifiers).

    For binary weights w and a binary stimulus S, |w - S|^2 is the number of differing bits, an exact
    integer either way, so a popcount over 64-bit words gives the same squared distance as the general
    formula, in a fraction of the memory traffic; the kernel is then a lookup by that integer.
    """

    def __init__(self, dim: int) -> None:
        self.dim = dim
        self._words = -(-dim // 64)
        self._bits = np.zeros((0, self._words), dtype=np.uint64)
        self._table: tuple[float, np.ndarray] | None = None

    @staticmethod
    def binary(v: np.ndarray) -> bool:
        """Whether every entry of ``v`` is exactly 0 or 1."""
        return bool(np.all((v == 0.0) | (v == 1.0)))

    def _pack(self, v: np.ndarray) -> np.ndarray:
        packed = np.zeros(self._words * 8, dtype=np.uint8)
        bytes_ = np.packbits(v.astype(np.uint8))
        packed[: bytes_.shape[0]] = bytes_
        return packed.view(np.uint64)

    def append(self, v: np.ndarray) -> bool:
        """Add one neuron's weights; False (and nothing added) if they are not binary."""
        if not self.binary(v):
            return False
        self._bits = np.vstack([self._bits, self._pack(v)[None, :]])
        return True

    def replace(self, i: int, v: np.ndarray) -> bool:
        """Replace neuron i's weights; False if they are no longer binary."""
        if not self.binary(v):
            return False
        self._bits[i] = self._pack(v)
        return True

    def activity(self, s: np.ndarray, sigma: float) -> np.ndarray | None:
        """exp(-|w - S|^2 / (2 sigma^2)) of every neuron, or None if ``s`` is not binary."""
        if not self.binary(s):
            return None
        if self._table is None or self._table[0] != sigma:
            d2 = np.arange(self.dim + 1, dtype=float)
            self._table = (sigma, np.exp(-d2 / (2.0 * sigma**2)))
        return hamming_kernel(self._bits, self._pack(s), self._table[1])


@kernel
def _popcount(v):
    v = v - ((v >> np.uint64(1)) & np.uint64(0x5555555555555555))
    v = (v & np.uint64(0x3333333333333333)) + ((v >> np.uint64(2)) & np.uint64(0x3333333333333333))
    v = (v + (v >> np.uint64(4))) & np.uint64(0x0F0F0F0F0F0F0F0F)
    return (v * np.uint64(0x0101010101010101)) >> np.uint64(56)


@kernel
def hamming_kernel(bits, code, table):
    """table[number of bits in which each row of ``bits`` differs from ``code``]."""
    out = np.empty(bits.shape[0])
    for i in range(bits.shape[0]):
        d = 0
        for w in range(bits.shape[1]):
            d += _popcount(bits[i, w] ^ code[w])
        out[i] = table[d]
    return out
