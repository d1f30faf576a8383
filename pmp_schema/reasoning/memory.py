"""Memory: what is on the table, where, what it affords, which effectors are busy; and where sites are on objects."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from pmp_schema.actions.action_hub import AFFORDED
from pmp_schema.concepts import Percept
from pmp_schema.errors import InvalidParameterError, UnknownEffectorError, UnknownObjectError
from pmp_schema.reasoning.imagine import ImaginedWorld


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
        b: the bifurcation parameter its perception ran with (affordances and mobility are read there).
        saliency: the global saliency of its perception: how much it draws attention.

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
    b: float | None = None
    saliency: float = 0.0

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

    # -- objects -------------------------------------------------------------------------------------
    @property
    def attention(self) -> tuple[str, ...]:
        """The objects most salient first: where the next look starts."""
        return tuple(sorted(self._objects, key=lambda n: -self._objects[n].saliency))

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


#: The fixing sites an object may have, by the names the world's demonstration gives them.
SITE_KINDS = ("screw", "hole")


@dataclass
class SiteKnowledge:
    """Where the fixing sites of each shape class are, learnt from one seen example of the class.

    A site is kept in the object's own frame (its seen heading about the vertical) as a fraction of its
    half extents, so that a hole seen at the middle of a body's -y side is expected at the middle of
    the -y side of any body, wherever it lies, however it is turned and whatever its size.

    Attributes:
        offsets: shape class -> site kind -> offset from the centre in the object's frame, in half
            extents (an empty mapping: the class was looked at and has no sites).

    """

    offsets: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)

    def knows(self, shape: str | None) -> bool:
        """Whether the class has been looked at (with or without sites)."""
        return shape in self.offsets

    def learn(self, percept: Percept, seen: Mapping[str, np.ndarray]) -> None:
        """Learn a class's sites from one example: its percept and where its sites were seen (m).

        Raises:
            InvalidParameterError: a percept without shape, position, extents or heading.

        """
        centre, half, rot = _frame(percept)
        self.offsets[str(percept.shape)] = {k: rot.T @ (np.asarray(p, dtype=float) - centre) / half
                                            for k, p in seen.items()}

    def estimate(self, percept: Percept) -> dict[str, np.ndarray]:
        """Site kind -> where the site of a perceived object should be (m), from its class's example."""
        own = self.offsets.get(str(percept.shape), {})
        if not own:
            return {}
        centre, half, rot = _frame(percept)
        return {k: centre + rot @ (f * half) for k, f in own.items()}


def _frame(percept: Percept) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if percept.position is None or percept.extents is None or percept.shape is None:
        raise InvalidParameterError(f"a site needs a seen shape, position and extents, got {percept!r}")
    yaw = percept.yaw or 0.0
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return np.asarray(percept.position, dtype=float), np.asarray(percept.extents, dtype=float) / 2, rot
