"""Learning from acting: compare what was predicted with what happened, and explore what is not known yet."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from pmp_schema.actions.looking import look_at
from pmp_schema.reasoning.act import Executor
from pmp_schema.reasoning.memory import WorkingMemory
from pmp_schema.reasoning.simulate import Deliberation


def explore_grasp(part: str, hands: Sequence[str], think: Deliberation, run: Executor, actions: Any,
                  q: np.ndarray) -> str | None:
    """Try a grasp whose affordance is unknown, in the world, and teach the action hub what happened.

    Args:
        part: the object to try.
        hands: the hands that may try, in order of preference.
        think: the deliberation (its simulator checks that a hand can get there first).
        run: the executor.
        actions: the action hub that learns the outcome.
        q: the body's configuration.

    Returns:
        What was learnt, in words; None if no hand can reach the part to try (imagined, or a real
        movement to it refused: nothing is learnt from a grasp that was not tried).

    """
    obj = think.memory[part]
    im = think.memory.imagined()
    for hand in hands:
        with think.sim.among(think.others(im, {part})):
            feasible = think.come_down(part, hand, im, q)[0].feasible
        if feasible:
            ok = run.explore_grasp(part, hand, q)
            if ok is None:
                continue
            actions.experience(obj.percept, "grasp", ok)
            verdict = "it engaged: grasp learnt" if ok else "it did not engage: grasp not afforded"
            return f"an exploratory grasp of {part} with {hand}: {verdict}"
    return None


def explore_again(pushing: Any, world: Any, schema: Any, obj: str, effector: str, pushed: Any,
                  q: np.ndarray) -> str:
    """A push contradicted its prediction: explore the object again (Fig. 7, back to step 1) and say what changed.

    Args:
        pushing: the pushing network (it grows a neuron on the contradiction, or refines one).
        world: the tabletop.
        schema: the body schema.
        obj: the object pushed.
        effector: the effector that pushed it (and explores it now).
        pushed: the stopped push's report (its last round holds the contradiction).
        q: the body's configuration.

    Returns:
        What was learnt, in words.

    """
    last = pushed.rounds[-1]
    before = pushing.mobility(look_at(world, obj))
    exploration = pushing.explore(world, schema, obj, effector=effector, q0=q)
    grew = "a new pushing neuron" if exploration.grew else "no new neuron"
    return (f"pushing {obj} moved it {100 * last.stroke.displacement:.1f} cm where "
            f"{100 * last.predicted_displacement:.1f} cm was predicted: explored again with {effector} "
            f"({grew}; mobility {100 * (before or 0.0):.2f} -> {100 * exploration.mobility:.2f} cm per unit push)")


def explore_attended(memory: WorkingMemory, pushing: Any, world: Any, schema: Any, hands: Sequence[str],
                     q: np.ndarray) -> str | None:
    """Attention-driven exploration (Fig. 4): push the most salient object whose mobility is not known yet.

    Attention ranks what was seen, most salient first (a novel object draws it); the first object
    there that no pushing neuron answers for (at the b it was seen with) is explored, 8 directions x 3
    unit pushes, by the hand nearest to it; the world is put back as it was (see
    :meth:`~pmp_schema.actions.PushingNetwork.explore`).

    Args:
        memory: the working memory of the last look.
        pushing: the pushing network that learns.
        world: the tabletop.
        schema: the body schema.
        hands: the hands that may push.
        q: the body's configuration.

    Returns:
        What was learnt, in words; None if the pushing network knows every object seen.

    """
    home = schema.forward(q)
    for name in memory.attention:
        seen = memory[name]
        if pushing.mobility(seen.percept, b=seen.b) is not None:
            continue
        hand = min(hands, key=lambda h: float(np.linalg.norm(home[h][:2] - seen.position[:2])))
        exploration = pushing.explore(world, schema, name, effector=hand, q0=q)
        return (f"attention went to {name} (saliency {seen.saliency:.2f}), whose mobility was not known: explored "
                f"with {hand}, {100 * exploration.mobility:.2f} cm per unit push")
    return None
