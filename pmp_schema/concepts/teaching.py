"""What a teaching episode binds: which property each of the teacher's words names, and what was learnt."""

from __future__ import annotations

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
