"""ConceptNetwork: the colour-word-shape-size small world with its provincial and connector hubs.

Size is two maps, as in the paper: S1 (magnitude, the largest extent) and S2 (proportion, the largest
extent over the mean of the other two), so a flat tile and a cube of one largest extent differ in S2
alone, a big and a small cube in S1 alone, and a green cube and a green stick in both. Teaching binds,
through the provincial hub, each property winner to the word that names it (dual dyads: colour-word,
shape-word, S1-word, S2-word). The teacher's words follow the paper's order size-colour-shape ("small
red cube"), a size word naming both size maps; with two words the first names the colour and the
second the shape, and the shape word also names the size when no size word is said (a "stick" is a
shape and a size).

Every property winner also gets a provincial relay neuron bound to it alone; the connector hub binds
relays, never words, so that object neurons do not depend on names and the action layer can learn
objects it has never heard named. Each taught object gets two connector neurons: an *object* neuron
(colour, shape, S1, S2 relays) and a *shape-level* neuron (shape, S1 and S2 relays only). A connector
neuron's bottom-up activity is the mean of its relays' activities, i.e. the mean over its bound maps of
the Gaussian match of the stimulus, so a blue cube of the red cube's shape and size activates the cube's
shape-level neuron at about 1.0 (above the 0.86 the pushing network uses) and the red cube's object
neuron at about 3/4; colour alone never carries an object neuron past 1/4.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pmp_schema import checks
from pmp_schema.concepts import saliency as _saliency
from pmp_schema.concepts.dynamics import Dynamics, Wiring, key, relax, wire
from pmp_schema.concepts.encoders import (
    SHAPE_BITS,
    WORD_DIM,
    encode_color,
    encode_magnitude,
    encode_phrase,
    encode_proportion,
    encode_shape,
)
from pmp_schema.concepts.hubs import Hub, preferential_attachment
from pmp_schema.concepts.percept import Percept
from pmp_schema.concepts.som import GrowingSOM
from pmp_schema.concepts.state import ACTIVE, MAPS, SIZE_MAPS, State, Verdict
from pmp_schema.concepts.teaching import Taught, named_maps, object_words, ordered_words, word_roles
from pmp_schema.errors import InvalidParameterError, InvalidTypeError

if TYPE_CHECKING:
    from pmp_schema.concepts.smallworld import SmallWorld

class ConceptNetwork:
    """Growing property maps, a provincial hub, a connector hub, and their dynamics (Eqs. 1-2).

    Args:
        seed: seed of the random draws (which free hub neuron a binding takes).
        dynamics: integration settings of Eqs. 1-2.
        threshold: saliency from which a map is salient: it learns and grows, and it is a mismatch.
        b_rest: bifurcation parameter when nothing is salient (endogenous simulation): the default b
            of :meth:`perceive`, and where the b carried from one perception to the next returns to.
        b_imagine: bifurcation parameter of :meth:`imagine` (top-down).
        b_explore: a perception whose global saliency asks for a b below this switches to
            attention-driven exploration for the rest of the perception.
        b_return: the fraction of the way back to ``b_rest`` the carried b goes between one
            perception of a sequence and the next, in [0, 1] (see :meth:`next_b`).

    """

    def __init__(
        self,
        seed: int = 0,
        *,
        dynamics: Dynamics | None = None,
        threshold: float = 0.3,
        b_rest: float = 0.85,
        b_imagine: float = 0.9,
        b_explore: float = 0.5,
        b_return: float = 0.5,
    ) -> None:
        checked = (("threshold", threshold), ("b_rest", b_rest), ("b_imagine", b_imagine), ("b_explore", b_explore),
                   ("b_return", b_return))
        for name, v in checked:
            checks.real(v, name, low=0.0, high=1.0)
        if dynamics is not None and not isinstance(dynamics, Dynamics):
            raise InvalidTypeError(f"dynamics must be a Dynamics, got {dynamics!r}")
        self.seed = checks.integer(seed, "seed", low=0, high=2**63 - 1)
        self.dynamics = dynamics or Dynamics()
        self.threshold = float(threshold)
        self.b_rest = float(b_rest)
        self.b_imagine = float(b_imagine)
        self.b_explore = float(b_explore)
        self.b_return = float(b_return)
        self.b = self.b_rest
        self._wiring: Wiring | None = None
        self._activity: dict[tuple, dict[int, float]] = {}
        self.rng = np.random.default_rng(self.seed)
        grow = 1.0 - self.threshold
        self.maps = {
            "color": GrowingSOM("color", 3, sigma=0.25, grow_below=grow),
            "shape": GrowingSOM("shape", SHAPE_BITS, sigma=1.0, grow_below=grow),
            "magnitude": GrowingSOM("magnitude", 1, sigma=0.25, grow_below=grow),
            "proportion": GrowingSOM("proportion", 1, sigma=0.25, grow_below=grow),
            # Words come from the keyboard: a narrow kernel makes every different word its own neuron.
            "word": GrowingSOM("word", WORD_DIM, sigma=0.02, grow_below=grow),
        }
        self.provincial = Hub("hub", "provincial", rng=self.rng)
        self.connector = Hub("connector", "connector", rng=self.rng)

    # -- sensory layer -------------------------------------------------------------------------------
    def _stimuli(self, percept: Percept | None) -> dict[str, np.ndarray]:
        if percept is None:
            return {}
        if not isinstance(percept, Percept):
            raise InvalidParameterError(f"expected a Percept, got {percept!r}")
        out = {}
        if percept.color is not None:
            out["color"] = encode_color(percept.color)
        if percept.shape is not None:
            out["shape"] = encode_shape(percept.shape)
        if percept.size is not None:
            out["magnitude"] = encode_magnitude(percept.size)
            out["proportion"] = encode_proportion(percept.size)
        return out

    def _sensory(self, percept: Percept | None, words: object) -> dict[str, np.ndarray]:
        sensory = {m: self.maps[m].activity(v) for m, v in self._stimuli(percept).items()}
        if words is not None:
            phrase = encode_phrase(words)  # type: ignore[arg-type]
            per_word = [self.maps["word"].activity(v) for v in phrase.vectors]
            # Words arrive in sequence; the map's activity is the superposition of their activities.
            sensory["word"] = np.max(per_word, axis=0)
        return sensory

    # -- dynamics ------------------------------------------------------------------------------------
    def wiring(self) -> Wiring:
        """The compiled connectivity of the current maps and hubs (rebuilt only after learning)."""
        sizes = {m: s.size for m, s in self.maps.items()}
        recognise = self.dynamics.recognise
        if self._wiring is None or self._wiring.key != key(sizes, self.provincial, self.connector, recognise):
            self._wiring = wire(sizes, self.provincial, self.connector, recognise=recognise)
        return self._wiring

    def _run(self, sensory: dict[str, np.ndarray], *, b: float, carry: bool = True) -> State:
        """Relax at b; if the global saliency felt asks for a b under ``b_explore``, go on at that b."""
        w = self.wiring()
        s = np.zeros(w.n_maps)
        mask = np.zeros(w.n_maps, dtype=np.bool_)
        for m, v in sensory.items():
            a, e = w.offsets[m]
            s[a:e], mask[a:e] = v, True
        sensed = frozenset(sensory)
        r = relax(w, s, mask, b=b, dynamics=self.dynamics)
        sal = _saliency.local_saliency(r, w, s, sensed)
        g = float(sum(sal.values()))
        b_next = _saliency.bifurcation(g, rest=self.b_rest)
        exploring = b_next < min(self.b_explore, b)
        steps = r.steps
        if exploring:
            r = relax(w, s, mask, b=b_next, dynamics=self.dynamics, start=r)
            steps += r.steps
        activity = {**r.maps(w), "hub": r.h}
        winners = {m: int(np.argmax(a)) if a.size and a.max() >= ACTIVE else None for m, a in activity.items()}
        salient = sorted((m for m in MAPS if sal[m] >= self.threshold), key=lambda m: -sal[m])
        state = State(
            activity=activity,
            winners={m: winners[m] for m in MAPS},
            saliency=sal,
            global_saliency=g,
            b=b_next,
            b_used=float(b),
            exploring=bool(exploring),
            attention=tuple(salient) if exploring else (),
            sensed=sensed,
            connector=r.c,
            word_labels=tuple(self.maps["word"].labels),
            steps=steps,
            history=r.history,
        )
        if carry:
            self.b = state.b
        return state

    def perceive(
        self, percept: Percept, words: object = None, *, b: float | None = None, learn: bool = True
    ) -> State:
        """Perception of a percept, with the teacher's words if any.

        A relaxation that meets a contradiction or a novelty lowers b for the rest of the same perception
        (see :class:`State`); the b it ends with is kept as :attr:`b`. A sequence of perceptions (the
        agent looking from object to object) starts each at :meth:`next_b`, the b the previous one ended
        with on its way back to ``b_rest``; a single perception (teaching, probing) starts at ``b_rest``.

        Args:
            percept: what the sensory layer sees (a partial cue leaves properties ``None``).
            words: the teacher's phrase of one to three words, or None.
            b: bifurcation parameter the relaxation starts with; defaults to ``b_rest`` (0.85 unless the
                network was built with another); :meth:`next_b` carries it over. With b = 0 the
                senses alone drive the maps (nothing is completed cross-modally); with b near 1 unsensed
                maps are completed top-down (a seen red evokes the word "red").
            learn: when True, a salient perception is learnt (:meth:`teach` with the words heard, or
                :meth:`learn_object` without): a novel stimulus or word grows a neuron, bound to the hubs
                at once (a relay, the dyads with the words, the object's connector neurons), and a
                contradiction between the words and what is seen binds the new pairing.

        Returns:
            the :class:`State` before any growth it triggered.

        """
        if not isinstance(percept, Percept):
            raise InvalidTypeError(f"percept must be a Percept (for words alone, see imagine), got {percept!r}")
        sensory = self._sensory(percept, words)
        if not sensory:
            raise InvalidParameterError(f"perceive needs something to sense: a property of the percept or words, "
                                        f"got {percept!r} and words={words!r}")
        state = self._run(sensory, b=self.b_rest if b is None else checks.real(b, "b", low=0.0, high=1.0))
        if learn and self._surprised(percept, words, sensory, state):
            self._learn(percept, words)
        return state

    def _surprised(self, percept: Percept, words: object, sensory: dict[str, np.ndarray], state: State) -> bool:
        """Whether a perception asks to learn: a salient, novel stimulus or word, or a contradiction with words."""
        salient = [m for m in MAPS if state.saliency[m] >= self.threshold]
        novel = any(m in sensory and 1.0 - sensory[m].max(initial=0.0) >= self.threshold for m in salient)
        if words is None:
            return novel and any(m in self._stimuli(percept) for m in salient)
        unheard = any(self.maps["word"].winner(v)[1] < self.maps["word"].grow_below
                      for v in encode_phrase(words).vectors)  # type: ignore[arg-type]
        # The teacher's words contradict what is seen (Fig. 4): a stepping stone to learn the new pairing.
        return novel or unheard or bool(salient)

    def next_b(self) -> float:
        """The b the next perception starts with: the carried :attr:`b`, a ``b_return`` of the way back to rest."""
        return float(self.b + self.b_return * (self.b_rest - self.b))

    def imagine(self, words: object, *, b: float | None = None) -> State:
        """Top-down simulation from words alone (no object in front of the robot).

        Args:
            words: a phrase of one to three words.
            b: bifurcation parameter; defaults to ``b_imagine`` (0.9 unless the network was built with another).

        """
        if words is None:
            raise InvalidParameterError("imagine needs words, got None")
        b = self.b_imagine if b is None else checks.real(b, "b", low=0.0, high=1.0)
        return self._run(self._sensory(None, words), b=b)

    def compare(self, expected: State, observed: State) -> Verdict:
        """Resonance or mismatch of an anticipation with an observation, per map (see saliency.compare)."""
        for what, s in (("expected", expected), ("observed", observed)):
            if not isinstance(s, State):
                raise InvalidTypeError(f"{what} must be a State (of perceive or imagine), got {s!r}")
        return _saliency.compare(expected, observed, threshold=self.threshold, hub_members=self.provincial.members)

    # -- learning ------------------------------------------------------------------------------------
    def teach(self, percept: Percept, words: object) -> Taught:
        """Present a percept with the teacher's words in one temporal window, and learn both.

        Map winners adapt or grow; each word and the properties it names, co-active in the window, are
        connected through a provincial-hub neuron (dual dyad); the object gets connector neurons.
        """
        if words is None:
            raise InvalidParameterError("teach needs the teacher's words, got None; see learn_object")
        return self._learn(percept, words)

    def learn_object(self, percept: Percept, words: object = None) -> int:
        """Learn a percept (and its words, if given) and return its connector-hub (object) neuron."""
        return self._learn(percept, words).object

    def _learn(self, percept: Percept, words: object) -> Taught:
        self._activity.clear()
        stimuli = self._stimuli(percept)
        if not stimuli:
            raise InvalidParameterError(f"a percept to learn needs colour, shape or size, got {percept!r}")
        phrase = encode_phrase(words) if words is not None else None
        neurons, grew = {}, []
        for m, v in stimuli.items():
            step = self.maps[m].learn(v)
            neurons[m] = step.neuron
            if step.grew:
                grew.append(m)
        hubs = [self.provincial, self.connector]
        province = preferential_attachment("map", hubs, self.rng)
        said: dict[str, int] = {}
        if phrase is not None:
            for w, v, roles in zip(
                phrase.words, phrase.vectors, word_roles(len(phrase.words), set(neurons)), strict=True
            ):
                step = self.maps["word"].learn(v, label=w)
                said[w] = step.neuron
                if step.grew and "word" not in grew:
                    grew.append("word")
                for m in roles:
                    if m in neurons:
                        province.bind([(m, neurons[m]), ("word", step.neuron)])
        relays = {m: province.bind([(m, i)]) for m, i in neurons.items()}
        top = preferential_attachment("provincial", hubs, self.rng)
        obj = top.bind([(province.name, k) for k in relays.values()])
        shape_level = [(province.name, relays[m]) for m in ("shape", *SIZE_MAPS) if m in relays]
        if "shape" in relays:
            top.bind(shape_level)
        return Taught(neurons=neurons, words=said, object=obj, grew=tuple(grew))

    # -- readouts ------------------------------------------------------------------------------------
    def recall_words(self, state: State) -> list[str]:
        """Return the words the network would use for a state, in size-colour-shape order."""
        return ordered_words(self.provincial, self.maps["word"].labels, state.active("word"))

    def object_words(self, neuron: int) -> list[str]:
        """The words that name a connector-hub (object) neuron, in size-colour-shape order (see teaching).

        Raises:
            InvalidParameterError: ``neuron`` is not a bound connector-hub neuron.

        """
        if neuron not in self.connector.members:
            raise InvalidParameterError(f"{neuron!r} is not a bound connector-hub neuron")
        return object_words(self.provincial, self.connector, self.maps["word"].labels, neuron)

    def named_maps(self, words: object) -> frozenset[str]:
        """The property maps that the words of a phrase name (colour for "red", shape and size for "cube")."""
        return named_maps(self.provincial, self.maps["word"].labels, encode_phrase(words).words)  # type: ignore[arg-type]

    def object_activity(self, percept: Percept, *, b: float | None = None) -> dict[int, float]:
        """Activity in [0, 1] of every connector-hub (object) neuron once Eqs. 1-2 relax on a percept.

        This is what the action layer reads (affordances, the pushing SOM): the connector hub as the
        relaxed network leaves it, at the b the perception runs with. A readout: nothing is learnt and
        the network's carried b is left as it is.

        Args:
            percept: what is seen.
            b: the bifurcation parameter of the perception; ``b_rest`` when None.

        """
        if not isinstance(percept, Percept):
            raise InvalidTypeError(f"percept must be a Percept, got {percept!r}")
        b = self.b_rest if b is None else checks.real(b, "b", low=0.0, high=1.0)
        # Only colour, shape and size reach the maps: one relaxation per seen kind of object and wiring.
        memo = (percept.color, percept.shape, percept.size, b, self.wiring().key)
        if memo not in self._activity:
            if len(self._activity) > 1024:
                self._activity.clear()
            self._activity[memo] = self.connector_activity(self._run(self._sensory(percept, None), b=b, carry=False))
        return dict(self._activity[memo])

    def connector_activity(self, state: State) -> dict[int, float]:
        """The bound connector-hub neurons' activity in a relaxed state (see :meth:`object_activity`)."""
        c = state.connector
        return {int(o): float(c[o]) if o < c.shape[0] else 0.0 for o in sorted(self.connector.members)}

    def object_neuron(self, percept: Percept) -> int | None:
        """Return the winning connector-hub neuron for a percept, or None below ``dynamics.recognise``.

        Ties go to the neuron that binds more maps (the object over its shape-level neuron).
        """
        act = self.object_activity(percept)
        if not act:
            return None
        deg = self.connector.degree
        best = max(act, key=lambda o: (round(act[o], 9), deg[o], -o))
        return best if act[best] >= self.dynamics.recognise else None

    def small_world(self) -> SmallWorld:
        """Clustering, characteristic path length and sigma of the learnt graph (see smallworld)."""
        from pmp_schema.concepts.smallworld import small_world

        return small_world(self)

    def save(self, path: str | Path) -> None:
        """Write the learnt state atomically (see persistence)."""
        from pmp_schema.concepts.persistence import save

        save(self, path)  # type: ignore[arg-type] - checked there, a bad path named

    @classmethod
    def load(cls, path: str | Path) -> ConceptNetwork:
        """Read a state written by :meth:`save`; raises CorruptStateError on a damaged file."""
        from pmp_schema.concepts.persistence import load

        return load(path)  # type: ignore[arg-type] - checked there, a bad path named

    @property
    def neurons(self) -> dict[str, int]:
        """Number of neurons per layer-1 map and bound neurons per hub."""
        out = {m: s.size for m, s in self.maps.items()}
        out["hub"] = len(self.provincial.members)
        out["connector"] = len(self.connector.members)
        return out
