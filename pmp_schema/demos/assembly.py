"""The assembly of the paper's Fig. 10: the robot finds out by simulation that it must push the body first."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from pmp_schema.actions import PushingNetwork
from pmp_schema.concepts import ConceptNetwork
from pmp_schema.network.rollout import Rollout
from pmp_schema.reasoning import Agent, Assemble
from pmp_schema.reasoning.outcome import Outcome
from pmp_schema.robots import icub
from pmp_schema.schema import BodySchema
from pmp_schema.viz import animate, sequence_starts
from pmp_schema.viz.assembly_figures import plot_assembly
from pmp_schema.world import Tabletop, catalog

#: The Fig. 10 layout: the face within the right hand's reach, the body on the left, out of it (m).
FACE = (-0.25, 0.15)
BODY = (-0.28, -0.28)


def _object_tracks(outcome: Outcome, virtual: list[Rollout], start: dict[str, np.ndarray]) -> dict:
    """Objects on the page's clock: still during the virtual actions, then where each real action left them."""
    real = [r for a in outcome.real_actions for r in a.rollouts]
    starts = sequence_starts(virtual + real)
    times, tracks = [0.0], {n: [p] for n, p in start.items()}
    i = len(virtual)
    if i < len(starts) and starts[i] > 0:
        times.append(starts[i])
        for n in tracks:
            tracks[n].append(start[n])
    for a in outcome.real_actions:
        if not a.rollouts or not a.objects:
            continue
        i += len(a.rollouts)
        t_end = starts[i - 1] + a.rollouts[-1].duration
        if t_end <= times[-1]:
            continue
        times.append(t_end)
        for n in tracks:
            tracks[n].append(a.objects[n])
    return {n: (np.array(times), np.array(p)) for n, p in tracks.items()}


def run(out_dir: Path, *, seed: int = 0) -> list[str]:
    """Explore the body by pushing it, then let the agent assemble the face into the body; draw it all.

    Args:
        out_dir: directory for the page and the figure (created if missing).
        seed: seed of the concept network and of the world.

    Returns:
        Human-readable lines: what the agent simulated, chose and did, and what thinking cost.

    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    body = icub()
    schema = BodySchema(body, effectors=["r_hand", "l_hand"])
    concepts = ConceptNetwork(seed=seed)
    pushing = PushingNetwork(concepts)
    t0 = time.perf_counter()
    ex = pushing.explore(Tabletop(objects=[catalog("body", position=(-0.28, -0.12))], seed=seed), schema, "body",
                         effector="l_hand")
    lines = [f"explored pushing the body with the left hand: {ex.mobility * 100:.1f} cm per unit push "
             f"({time.perf_counter() - t0:.1f} s)"]
    world = Tabletop(objects=[catalog("face", position=FACE), catalog("body", position=BODY)], seed=seed)
    for name, percept in world.perceive().items():  # a naming game first, so that memory names what it sees
        concepts.teach(percept, name)
    start = {n: world.object_position(n) for n in world.objects}
    agent = Agent(schema, concepts, pushing, world)
    lines += ["working memory (first look):", *(f"  {s}" for s in agent.observe().describe())]
    outcome = agent.achieve(Assemble("face", into="body"))
    lines += outcome.summary()
    ratio = outcome.execution_time / max(outcome.simulation_time, 1e-9)
    lines.append(f"simulating cost {ratio:.0f}x less wall time than executing")
    end = {n: world.object_position(n) for n in world.objects}
    fig = plot_assembly(outcome, out / "assembly_paths.png", start=start, end=end,
                        title=f"iCub: assembling the face into the body, {len(outcome.virtual_actions)} virtual "
                              f"actions and {len(outcome.real_actions)} real ones (Fig. 10)")
    virtual = [r for va in outcome.virtual_actions for r in va.rollouts]
    real = [r for a in outcome.real_actions for r in a.rollouts]
    page = out / "assembly.html"
    animate(body, virtual + real, path=page, world=world, ghost=range(len(virtual)),
            object_tracks=_object_tracks(outcome, virtual, start),
            title="iCub: assembling the face into the body, virtual actions (translucent), then real ones (Fig. 10)",
            close_up=(world.site_position("body/hole"), 0.12),
            close_up_caption="close-up of the insertion (bodies translucent)")
    d = np.linalg.norm(world.site_position("face/screw") - world.site_position("body/hole"))
    lines += [f"screw tip to hole in the world: {1000 * d:.1f} mm", f"figure: {fig}", f"page: {page}"]
    return lines
