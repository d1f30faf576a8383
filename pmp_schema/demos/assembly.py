"""The assembly of the paper's Fig. 10 and its variants: the robot finds out by simulation what it must do first."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pmp_schema.actions import PushingNetwork
from pmp_schema.concepts import ConceptNetwork
from pmp_schema.errors import InvalidParameterError
from pmp_schema.network.rollout import Rollout
from pmp_schema.reasoning import Agent, Assemble
from pmp_schema.reasoning.outcome import Outcome
from pmp_schema.robots import Body, icub, tool
from pmp_schema.schema import BodySchema
from pmp_schema.viz import animate, sequence_starts
from pmp_schema.viz.assembly_figures import plot_assembly
from pmp_schema.world import Tabletop, catalog

#: Effectors of a world where either hand may hold the stick: its tip is an effector too.
_WITH_STICK = {"r_hand": 0.02, "l_hand": 0.02, "r_hand_stick_tip": 0.02, "l_hand_stick_tip": 0.02}


@dataclass(frozen=True)
class Scenario:
    """A layout (m, root frame) and what the agent may use."""

    face: tuple[float, float]
    body: tuple[float, float]
    title: str
    yaw: float = 0.0
    stick: bool = False
    body_fields: dict = field(default_factory=dict)


#: The scenarios: Fig. 10 (the face beyond the left hand, the body beyond the right), and its variants.
SCENARIOS: dict[str, Scenario] = {
    "fig10": Scenario((-0.27, 0.31), (-0.28, -0.28), "Fig. 10: push the body with the left hand, then assemble"),
    "near": Scenario((-0.25, 0.15), (-0.27, -0.02), "everything in reach: no push"),
    "mirror": Scenario((-0.27, -0.31), (-0.28, 0.28), "the mirror image of Fig. 10", yaw=np.pi),
    "stick": Scenario((-0.25, 0.15), (-0.45, -0.25), "the body within reach of the stick only", stick=True),
    "crossed": Scenario((-0.27, -0.31), (-0.42, 0.30), "the part beyond the right hand, the body beyond both bare "
                        "hands: the stick in the right hand, the left assembles", stick=True),
    "heavy": Scenario((-0.27, 0.31), (-0.28, -0.28), "a body too heavy to push far enough",
                      body_fields={"mass": 2.0, "color": (1.0, 0.0, 0.0)}),
    "unreachable": Scenario((-0.47, 0.36), (-0.47, -0.36), "both objects beyond every hand"),
}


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


def _explored(schema: BodySchema, seed: int, body_fields: dict,
              robot: Body | None) -> tuple[ConceptNetwork, PushingNetwork, str]:
    concepts = ConceptNetwork(seed=seed)
    pushing = PushingNetwork(concepts)
    t0 = time.perf_counter()
    ex = pushing.explore(Tabletop(objects=[catalog("body", position=(-0.28, -0.12), **body_fields)], seed=seed,
                                  robot=robot), schema, "body", effector="l_hand")
    return concepts, pushing, (f"explored pushing the body with the left hand: {ex.mobility * 100:.1f} cm per unit "
                               f"push ({time.perf_counter() - t0:.1f} s)")


def _executed(outcome: Outcome) -> tuple[list[Rollout], list[str]]:
    """The real rollouts as the robot's body executed them, and a report of each real action's execution."""
    real = [r for a in outcome.real_actions for r in a.rollouts]
    done = {id(ex.rollout): ex for ex in outcome.executions}
    lines = [f"  {i + 1}. {a.report()}" for i, a in enumerate(outcome.real_actions) if a.executions or a.refused]
    return [done[id(r)].as_rollout() if id(r) in done else r for r in real], [
        "the robot's body executed the real actions (imagined against executed hand paths, contacts):", *lines]


def run(out_dir: Path, *, seed: int = 0, scenario: str = "fig10", robot: bool = False) -> list[str]:
    """Explore the body by pushing it, then let the agent assemble the face into the body; draw it all.

    Args:
        out_dir: directory for the page and the figure (created if missing).
        seed: seed of the concept network and of the world.
        scenario: one of :data:`SCENARIOS`; Fig. 10 writes ``assembly.html`` and ``assembly_paths.png``,
            the others ``assembly_<scenario>.html`` and ``.png``.
        robot: act through the iCub's own body in the world (``Tabletop(objects, robot=body)``) instead
            of floating hands; the page then plays the executed body, the imagined paths beside it,
            and the lines report how far execution strayed from imagination.

    Returns:
        Human-readable lines: what the agent simulated, considered, chose and did, and what thinking cost.

    Raises:
        InvalidParameterError: an unknown scenario.

    """
    if scenario not in SCENARIOS:
        raise InvalidParameterError(f"unknown scenario {scenario!r}; known: {', '.join(SCENARIOS)}")
    sc = SCENARIOS[scenario]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    body = icub()
    schema = BodySchema(body, effectors=["r_hand", "l_hand"])
    concepts, pushing, explored = _explored(schema, seed, sc.body_fields, body if robot else None)
    lines = [f"scenario {scenario}: {sc.title}", explored]
    world = Tabletop(objects=[catalog("face", position=sc.face, yaw=sc.yaw),
                              catalog("body", position=sc.body, yaw=sc.yaw, **sc.body_fields)],
                     effectors=_WITH_STICK if sc.stick and not robot else None, seed=seed,
                     robot=body if robot else None, tools=[tool("stick")] if sc.stick and robot else ())
    for name, percept in world.perceive().items():  # a naming game first, so that memory names what it sees
        concepts.teach(percept, name)
    start = {n: world.object_position(n) for n in world.objects}
    agent = Agent(schema, concepts, pushing, world, tools={"stick": tool("stick")} if sc.stick else None)
    lines += ["working memory (first look):", *(f"  {s}" for s in agent.observe().describe())]
    outcome = agent.achieve(Assemble("face", into="body"))
    lines += outcome.summary()
    if outcome.execution_time > 0:
        lines.append(f"thinking took {outcome.simulation_time / outcome.execution_time:.2f}x the wall time of acting "
                     f"in the simulated world, {outcome.simulation_time / max(outcome.world_time, 1e-9):.3f}x the "
                     f"robot's time")
    end = {n: world.object_position(n) for n in world.objects}
    stem = "assembly" if scenario == "fig10" else f"assembly_{scenario}"
    chosen = [va for s in outcome.steps for va in s.virtual] if outcome.steps else list(outcome.virtual_actions)
    fig = plot_assembly(outcome, out / (f"{stem}_paths.png" if scenario == "fig10" else f"{stem}.png"),
                        start=start, end=end,
                        title=f"iCub: {sc.title}, {len(outcome.virtual_actions)} virtual actions and "
                              f"{len(outcome.real_actions)} real ones")
    # The chosen plan's virtual actions, ghosted, then the real ones; without a plan, every virtual action.
    virtual = [r for va in chosen for r in va.rollouts]
    real = [r for a in outcome.real_actions for r in a.rollouts]
    if robot:
        real, report = _executed(outcome)
        lines += report
    page = out / f"{stem}.html"
    animate(body, virtual + real, path=page, world=world, ghost=range(len(virtual)),
            object_tracks=_object_tracks(outcome, virtual, start),
            title=f"iCub: {sc.title}, the chosen plan imagined (translucent), then done",
            close_up=(world.site_position("body/hole"), 0.12),
            close_up_caption="close-up of the insertion (bodies translucent)")
    d = np.linalg.norm(world.site_position("face/screw") - world.site_position("body/hole"))
    lines += [f"screw tip to hole in the world: {1000 * d:.1f} mm", f"figure: {fig}", f"page: {page}"]
    return lines
