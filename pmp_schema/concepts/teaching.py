"""What a teaching episode binds: which property each of the teacher's words names, and what was learnt."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from pmp_schema.concepts.state import SIZE_MAPS

if TYPE_CHECKING:
    from pmp_schema.concepts.hubs import Hub


@dataclass(frozen=True)
class Taught:
    """What one teaching episode learnt.

    Attributes:
        neurons: per property map, the neuron that codes the percept's property.
        words: per word, the word-map neuron that codes it.
        object: the connector-hub (object) neuron of the percept.
        grew: the maps that grew a neuron in this episode.

    """

    neurons: dict[str, int]
    words: dict[str, int]
    object: int
    grew: tuple[str, ...]


def word_roles(n_words: int, present: set[str]) -> list[tuple[str, ...]]:
    """Which property maps each word of an n-word phrase names (size-colour-shape order).

    A size word ("small") names both size maps, S1 and S2; with two words the shape word names the
    shape and the size (a "stick" is a shape, a magnitude and a proportion).
    """
    if n_words == 3:
        return [SIZE_MAPS, ("color",), ("shape",)]
    if n_words == 2:
        return [("color",), ("shape", *SIZE_MAPS)]
    if present <= {"color"}:
        return [("color",)]
    if present <= set(SIZE_MAPS):
        return [SIZE_MAPS]
    return [("shape", *SIZE_MAPS)]


def named_properties(provincial: Hub, word_map: str = "word") -> dict[int, dict[str, list[int]]]:
    """For every word neuron bound in the provincial hub: the neurons of each property map it names.

    A readout of what teaching bound (used to order recalled words), never used by the dynamics.
    """
    out: dict[int, dict[str, list[int]]] = {}
    for members in provincial.members.values():
        words = [i for s, i in members if s == word_map]
        props = [(s, i) for s, i in members if s != word_map]
        for j in words:
            for s, i in props:
                out.setdefault(j, {}).setdefault(s, []).append(i)
    return out


_ROLE_RANK = {"magnitude": 0, "proportion": 0, "color": 1, "shape": 2}


def ordered_words(provincial: Hub, labels: list[str | None], neurons: list[int]) -> list[str]:
    """The labelled words of some word neurons, in the teacher's size-colour-shape order."""
    named = named_properties(provincial)

    def rank(j: int) -> int:
        return max((_ROLE_RANK[m] for m in named.get(j, {})), default=3)

    usable = [j for j in neurons if j < len(labels) and labels[j] is not None]
    return [str(labels[j]) for j in sorted(usable, key=rank)]


def object_words(provincial: Hub, connector: Hub, labels: list[str | None], neuron: int) -> list[str]:
    """The words that name a bound connector-hub (object) neuron, in size-colour-shape order.

    A word names the object when, in every map where both the word and the object have neurons, one of
    the word's neurons is the object's ("cube" names a cube of any colour, not a ball of a cube's size).
    A neuron no word was taught with gets [].
    """
    own: dict[str, set[int]] = {}
    for _, relay in connector.members[neuron]:
        for m, i in provincial.members[relay]:
            own.setdefault(m, set()).add(i)
    naming = [
        j for j, maps in named_properties(provincial, "word").items()
        if (shared := [m for m in maps if m in own]) and all(own[m] & set(maps[m]) for m in shared)
    ]
    return ordered_words(provincial, labels, naming)


def named_maps(provincial: Hub, labels: list[str | None], words: Sequence[str]) -> frozenset[str]:
    """The property maps some words name, as teaching bound them; words never taught name nothing.

    A readout for judging a goal on what its words say: "cube" says nothing about colour.
    """
    said = set(words)
    neurons = {j for j, w in enumerate(labels) if w in said}
    named = named_properties(provincial, "word")
    return frozenset(m for j in neurons for m in named.get(j, {}))
