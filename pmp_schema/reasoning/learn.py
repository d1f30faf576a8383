"""Learning from acting: compare what was predicted with what happened, and explore what is not known yet."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from pmp_schema.actions.looking import look_at
from pmp_schema.reasoning.act import Executor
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
        What was learnt, in words; None if no hand can reach the part to try.

    """
    obj = think.memory[part]
    im = think.memory.imagined()
    for hand in hands:
        with think.sim.among(think.others(im, {part})):
            feasible = think.come_down(part, hand, im, q)[0].feasible
        if feasible:
            ok = run.explore_grasp(part, hand, q)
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
