"""Perception: what the world's perception returns, turned into the working memory's objects and goals.

The agent knows only what :func:`~pmp_schema.actions.looking.look` returns (positions, extents,
headings, colours and shape classes, with the world's perception noise averaged over a fixation). The
fixing sites it needs are estimated from the object's percept and the offsets learnt from one seen
example of its class (:class:`~pmp_schema.reasoning.memory.SiteKnowledge`). A goal's words are
imagined by the concept network and compared with every perceived object: the one that resonates is
the goal's object (Fig. 3, right).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from pmp_schema.actions.looking import LOOKS, look
from pmp_schema.concepts import ConceptNetwork, Percept
from pmp_schema.errors import UnknownObjectError
from pmp_schema.reasoning.memory import SITE_KINDS, ObjectMemory, SiteKnowledge, WorkingMemory


def observe(
    world: Any,
    concepts: ConceptNetwork,
    effectors: Sequence[str],
    *,
    actions: Any = None,
    sites: SiteKnowledge | None = None,
    rng: np.random.Generator | None = None,
    looks: int = LOOKS,
    attend: Sequence[str] = (),
) -> WorkingMemory:
    """Look at the table: perceive every object, recognise it, ask what it affords, place its sites.

    Args:
        world: the tabletop; only its perception is read (and, once per shape class the agent has
            never seen, the demonstration of that class's sites: :func:`see_sites`).
        concepts: the concept network; an object it does not know yet is learnt (a new connector
            neuron).
        effectors: the body schema's effectors.
        actions: the action hub; ``affordances(percept) -> {action: activity}``.
        sites: what the agent knows of sites; a class it has never looked at is learnt here.
        rng: draws the noise of a demonstration's seen sites.
        looks: perceptions averaged per fixation.
        attend: the objects to look at first, in order (the last look's attention, most salient
            first); the others follow in the order the world shows them.

    Each object is perceived by the concept network in turn, the b of one perception carried to the
    next (:meth:`~pmp_schema.concepts.ConceptNetwork.next_b`): after a salient object the next is seen
    more bottom up. Its affordances are read from the relaxed network at the b its perception ran with.

    """
    sites = sites if sites is not None else SiteKnowledge()
    rng = rng if rng is not None else np.random.default_rng(0)
    seen = look(world, looks=looks)
    order = [n for n in attend if n in seen] + [n for n in seen if n not in attend]
    memories = []
    for name in order:
        p = seen[name]
        if not sites.knows(p.shape):
            sites.learn(p, see_sites(world, name, rng, looks=looks))
        neuron = concepts.object_neuron(p)
        if neuron is None:
            neuron = concepts.learn_object(p)
        state = concepts.perceive(p, learn=False, b=concepts.next_b())
        words = tuple(concepts.recall_words(state))
        b = state.b_used
        aff = dict(actions.affordances(p, b=b)) if actions is not None else {}
        tried = frozenset(actions.tried(p, b=b)) if actions is not None else frozenset()
        own = {f"{name}/{k}": v for k, v in sites.estimate(p).items()}
        memories.append(ObjectMemory(name=name, percept=p, neuron=neuron, words=words,
                                     position=np.asarray(p.position, dtype=float), extents=tuple(p.extents),
                                     affordances=aff, sites=own, tried=tried, b=b, saliency=state.global_saliency))
    return WorkingMemory(memories, effectors)


def see_sites(world: Any, name: str, rng: np.random.Generator, *, looks: int = LOOKS) -> dict[str, np.ndarray]:
    """The demonstration: the sites of one object shown once, seen with the world's perception noise.

    This is the one place where a site's position comes from the world; it is seen like any position
    (averaged over ``looks`` noisy looks) and only its offset from the object is kept.

    Returns:
        Site kind -> seen position (m); empty when the object has none.

    """
    noise = float(getattr(world, "perception_noise", 0.0)) / np.sqrt(max(1, looks))
    out = {}
    for kind in SITE_KINDS:
        try:
            p = world.site_position(f"{name}/{kind}")
        except UnknownObjectError:
            continue
        out[kind] = p + (rng.normal(0.0, noise, 3) if noise > 0 else 0.0)
    return out


@dataclass(frozen=True)
class Resolved:
    """Which perceived object a goal's words mean.

    Attributes:
        words: the goal's words.
        name: the perceived object they resonate with, or None (none does, or several do).
        resonant: every perceived object that resonates with them.
        saliency: perceived object -> global saliency of comparing it with the imagined words.
        why: for no single answer, why, in words.

    """

    words: str
    name: str | None
    resonant: tuple[str, ...]
    saliency: Mapping[str, float]
    why: str = ""


def resolve(words: str, percepts: Mapping[str, Percept], concepts: ConceptNetwork) -> Resolved:
    """The perceived object that a goal's words mean: imagine them, compare with each object, take the resonant one.

    A name the world gives an object (e.g. "face") stands for it directly, as pointing at it would.
    Otherwise the words are imagined top down and compared map by map with each object's bottom-up
    perception, on the property maps the words name (a goal that says "body" takes a body of any
    colour); exactly one resonant object is the answer; none, or more than one, is said so.
    """
    if words in percepts:
        return Resolved(words, words, (words,), {words: 0.0})
    maps = concepts.named_maps(words)
    if not maps:
        return Resolved(words, None, (), {}, f"the words {words!r} were never taught: nothing can resonate with them")
    imagined = concepts.imagine(words)
    verdicts = {n: concepts.compare(imagined, concepts.perceive(p, learn=False)) for n, p in percepts.items()}
    saliency = {n: v.global_saliency for n, v in verdicts.items()}
    resonant = tuple(n for n, v in verdicts.items() if not set(v.mismatched) & maps)
    if len(resonant) == 1:
        return Resolved(words, resonant[0], resonant, saliency)
    if resonant:
        return Resolved(words, None, resonant, saliency,
                        f"{len(resonant)} objects resonate with {words!r} ({', '.join(resonant)}): which one is meant")
    closest = min(verdicts, key=lambda n: verdicts[n].global_saliency, default=None)
    if closest is None:
        return Resolved(words, None, (), saliency, f"nothing is on the table to resonate with {words!r}")
    off = ", ".join(m for m in verdicts[closest].mismatched if m in maps)
    return Resolved(words, None, (), saliency, f"nothing on the table resonates with {words!r} (closest: "
                    f"{closest}, mismatched in {off})")


def resolve_goal(goal: Any, memory: WorkingMemory | None, concepts: ConceptNetwork) -> tuple[Any, str]:
    """A goal with the words of its objects replaced by the perceived objects they resonate with.

    Returns:
        (the goal naming perceived objects, ""), or (None, why) when some words resonate with no single
        object, or two of them with the same one.

    """
    percepts = {n: memory[n].percept for n in memory.objects} if memory is not None else {}
    fields = {f: getattr(goal, f) for f in ("part", "into", "target") if isinstance(getattr(goal, f, None), str)}
    named = {}
    for f, words in fields.items():
        r = resolve(words, percepts, concepts)
        if r.name is None:
            return None, r.why
        named[f] = r.name
    if len(set(named.values())) < len(named):
        return None, f"the words of {goal!r} resonate with one object twice: {named}"
    return replace(goal, **named), ""
