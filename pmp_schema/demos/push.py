"""Learning to push (the paper's Figs. 7-9): explore a ball, a cube and a heavy box, then push them to a goal."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pmp_schema.actions import PushingNetwork
from pmp_schema.concepts import ConceptNetwork
from pmp_schema.robots import icub
from pmp_schema.schema import BodySchema
from pmp_schema.viz import Marker, animate
from pmp_schema.viz.push_figures import plot_push_plans
from pmp_schema.world import Tabletop, catalog

START = (-0.30, 0.15)
KINDS = ("ball", "cube", "heavy_box")


def run(out_dir: Path, *, seed: int = 0) -> list[str]:
    """Explore the three objects with the right hand, plan a 15 cm push of each, push each to a goal.

    Writes ``push_fig9.png`` (planned trajectories), ``push_world.png`` (with the world's outcome) and
    ``icub_push_cube.html`` (a meshcat page of the iCub pushing the cube).

    Returns:
        Lines to print.

    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    schema = BodySchema(icub(), effectors=["r_hand", "l_hand"])
    net = PushingNetwork(ConceptNetwork(seed=seed))
    lines, plans, outcomes = [], {}, {}
    goal = np.array(START) + [-0.15, 0.0]  # the plans' common goal, as in Fig. 9
    target = np.array(START) + [-0.05, 0.12]  # in the world: 13 cm away, where even the box fits
    for kind in KINDS:
        world = Tabletop([catalog(kind, position=START)], seed=seed)
        e = net.explore(world, schema, kind, "r_hand")
        p = world.perceive()[kind]
        lines.append(f"explored {kind}: P = {100 * e.mobility:.2f} cm per unit push (world mean "
                     f"{100 * e.mean:.2f} cm over {e.observed.size} pushes), pushing neuron {e.neuron}")
        plans[kind] = net.plan(p, p.position, goal)
        outcomes[kind] = net.push(world, schema, kind, target, "r_hand")
        o = outcomes[kind]
        lines.append(f"  plan to a goal 15 cm away: virtual trajectory {100 * plans[kind].virtual_length:.1f} cm "
                     f"in {plans[kind].iterations} iterations; pushed 13 cm in the world: {o.n_rounds} rounds, "
                     f"{100 * o.final_error:.1f} cm from the goal ({o.reason})")
    fig = plot_push_plans(plans, out / "push_fig9.png",
                          title="iCub: goal-directed pushing plans for three objects, same goal (Fig. 9)")
    world_fig = plot_push_plans({k: o.rounds[0].plan for k, o in outcomes.items() if o.rounds},
                                out / "push_world.png",
                                executed={k: o.positions for k, o in outcomes.items()},
                                title="iCub: first-round push plans and the objects' paths in the world")
    page = _page(schema, net, out / "icub_push_cube.html", target, seed=seed)
    lines += [f"  wrote {fig}", f"  wrote {world_fig}", f"  wrote {page}"]
    return lines


def _page(schema: BodySchema, net: PushingNetwork, path: Path, goal: np.ndarray, *, seed: int) -> Path:
    """A meshcat page of the iCub pushing the cube to the goal, the cube moving as it did in the world."""
    world = Tabletop([catalog("cube", position=START)], seed=seed)
    shown = world.copy()
    o = net.push(world, schema, "cube", goal, "r_hand")
    durations = np.array([r.duration for r in o.rollouts])
    pause = 0.1
    ends = np.cumsum(durations + pause) - pause
    times = [0.0, *(float(ends[k - 1]) for k in o.round_ends)]
    marker = Marker("sphere", (*goal, o.positions[0][2]), radius=0.012, color=(0.1, 0.8, 0.2), opacity=0.9,
                    label="goal of the push")
    animate(schema.body, list(o.rollouts), path=path, world=shown, markers=[marker], pause=pause,
            object_tracks={"cube": (times, o.positions)},
            title="iCub: the right hand pushes the cube to a goal (Figs. 7-9)")
    return path
