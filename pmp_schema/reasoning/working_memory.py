"""Working memory: what is on the table, where, what it affords, and which effectors are coupled to goals."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from pmp_schema.concepts import ConceptNetwork, Percept
from pmp_schema.errors import UnknownEffectorError, UnknownObjectError
from pmp_schema.reasoning.imagined import ImaginedWorld

#: Activity of an action-hub neuron from which an action counts as afforded.
AFFORDED = 0.5


@dataclass(frozen=True)
class ObjectMemory:
    """One object as the working memory keeps it.

    Attributes:
        name: the world's name for it.
        percept: what was seen (colour, shape, size, position).
        neuron: its connector-hub neuron in the concept network ("what is it").
        words: the words the concept network recalls for it.
        position: centre in the robot's root frame (m, (3,)).
        extents: full extents along its own axes (m), from the object's description.
        affordances: action -> activity of the action-hub neuron ("what can be done with it").
        sites: fixing-site name -> position (m, (3,)).
        tried: the actions ever tried on objects like it (an untried one may be explored).

    """

    name: str
    percept: Percept
    neuron: int | None
    words: tuple[str, ...]
    position: np.ndarray
    extents: tuple[float, float, float]
    affordances: Mapping[str, float]
    sites: Mapping[str, np.ndarray]
    tried: frozenset[str] = frozenset()

    def affords(self, action: str, *, threshold: float = AFFORDED) -> bool:
        """Whether the action hub's neuron for ``action`` is active enough for this object."""
        return float(self.affordances.get(action, 0.0)) >= threshold


class WorkingMemory:
    """The paper's working memory: objects, their egocentric positions, affordances and effector use.

    Args:
        objects: what was perceived, one :class:`ObjectMemory` per object.
        effectors: the body schema's effectors; all free at first.

    """

    def __init__(self, objects: Sequence[ObjectMemory], effectors: Sequence[str]) -> None:
        self._objects = {o.name: o for o in objects}
        self._coupled: dict[str, object | None] = {e: None for e in effectors}

    @classmethod
    def observe(
        cls,
        world: Any,
        concepts: ConceptNetwork,
        effectors: Sequence[str],
        *,
        actions: Any = None,
        affordances: Any = None,
    ) -> WorkingMemory:
        """Look at the table: perceive every object, recognise it, and ask what it affords.

        Args:
            world: the tabletop (its percepts, object descriptions and fixing sites are read).
            concepts: the concept network; an object it does not know yet is learnt (a new connector
                neuron).
            effectors: the body schema's effectors.
            actions: the action hub; ``affordances(percept) -> {action: activity}``.
            affordances: fallback ``percept -> {action: activity}`` used when there is no hub.

        """
        sites = _site_names(world)
        memories = []
        for name, p in world.perceive().items():
            neuron = concepts.object_neuron(p)
            if neuron is None:
                neuron = concepts.learn_object(p)
            words = tuple(concepts.recall_words(concepts.perceive(p, learn=False)))
            tried: frozenset[str] = frozenset()
            if actions is not None:
                aff = dict(actions.affordances(p))
                tried = frozenset(actions.tried(p))
            elif affordances is not None:
                aff = dict(affordances(p))
            else:
                aff = {}
            # Sites are measured relative to the perceived centre, so that noise on the percept moves
            # the site with the object rather than pulling them apart.
            true_centre = world.object_position(name)
            centre = np.asarray(p.position, dtype=float)
            own = {s: world.site_position(s) - true_centre + centre for s in sites if s.split("/")[0] == name}
            memories.append(ObjectMemory(name=name, percept=p, neuron=neuron, words=words, position=centre,
                                         extents=tuple(world.spec(name).extents), affordances=aff, sites=own,
                                         tried=tried))
        return cls(memories, effectors)

    # -- objects -------------------------------------------------------------------------------------
    @property
    def objects(self) -> tuple[str, ...]:
        """Names of the objects in memory."""
        return tuple(self._objects)

    def __getitem__(self, name: str) -> ObjectMemory:
        if name not in self._objects:
            raise UnknownObjectError(str(name), self._objects)
        return self._objects[name]

    def position(self, name: str) -> np.ndarray:
        """Egocentric position of an object (m, (3,))."""
        return self[name].position.copy()

    def affordances(self, name: str) -> dict[str, float]:
        """Action -> activity of the action hub for an object."""
        return dict(self[name].affordances)

    def imagined(self, *, tools: Mapping[str, str] | None = None) -> ImaginedWorld:
        """The world as perceived, the starting point of every simulation.

        Args:
            tools: hand -> the tool it holds now.

        """
        return ImaginedWorld(
            positions={n: o.position.copy() for n, o in self._objects.items()},
            sites={s: p.copy() for o in self._objects.values() for s, p in o.sites.items()},
            tools=dict(tools or {}),
        )

    # -- effectors -----------------------------------------------------------------------------------
    @property
    def effectors(self) -> tuple[str, ...]:
        """Every effector the memory tracks."""
        return tuple(self._coupled)

    def couple(self, effector: str, goal: object) -> None:
        """Mark an effector as busy with a goal."""
        self._check(effector)
        self._coupled[effector] = goal

    def release(self, effector: str) -> None:
        """Mark an effector as free."""
        self._check(effector)
        self._coupled[effector] = None

    def is_free(self, effector: str) -> bool:
        """Whether an effector is coupled to no goal."""
        self._check(effector)
        return self._coupled[effector] is None

    def free_effectors(self) -> tuple[str, ...]:
        """The effectors coupled to no goal, in the schema's order."""
        return tuple(e for e, g in self._coupled.items() if g is None)

    def _check(self, effector: str) -> None:
        if effector not in self._coupled:
            raise UnknownEffectorError(str(effector), self._coupled)

    def describe(self) -> list[str]:
        """One line per object and one for the effectors."""
        lines = []
        for o in self._objects.values():
            aff = ", ".join(f"{a} {v:.2f}" for a, v in sorted(o.affordances.items())) or "none known"
            pos = ", ".join(f"{v:+.3f}" for v in o.position)
            lines.append(f"{o.name} ({' '.join(o.words) or 'unnamed'}; neuron {o.neuron}) at ({pos}) m; "
                         f"affords {aff}")
        lines.append("effectors: " + ", ".join(f"{e} {'free' if g is None else 'busy'}"
                                               for e, g in self._coupled.items()))
        return lines


def _site_names(world: Any) -> list[str]:
    names = []
    for n in world.objects:
        for suffix in ("screw", "hole"):
            try:
                world.site_position(f"{n}/{suffix}")
            except UnknownObjectError:
                continue
            names.append(f"{n}/{suffix}")
    return names
