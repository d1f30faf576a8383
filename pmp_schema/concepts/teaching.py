"""What a teaching episode binds: which property each of the teacher's words names, and what was learnt."""

from __future__ import annotations

from dataclasses import dataclass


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
    """Which property maps each word of an n-word phrase names (size-colour-shape order)."""
    if n_words == 3:
        return [("size",), ("color",), ("shape",)]
    if n_words == 2:
        return [("color",), ("shape", "size")]
    if present <= {"color"}:
        return [("color",)]
    if present == {"size"}:
        return [("size",)]
    return [("shape", "size")]
