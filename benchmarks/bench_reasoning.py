"""Thinking against acting: the wall time of the agent's simulations over that of its real actions, same run.

Each scenario of the assembly demo is run a few times with one body schema and one explored pushing
network; the table prints, per scenario, the simulations run, the median wall time of simulating and of
executing (MuJoCo, about 65x real time), their ratio, and the ratio of simulating to the robot's time
(the physical time the real actions last).

Run: python benchmarks/bench_reasoning.py [--repeats 3]
"""

from __future__ import annotations

import argparse

import numpy as np

import pmp_schema as pmp
from pmp_schema import jit
from pmp_schema.actions import PushingNetwork
from pmp_schema.concepts import ConceptNetwork
from pmp_schema.demos.assembly import SCENARIOS
from pmp_schema.reasoning import Agent, Assemble
from pmp_schema.world import Tabletop, catalog

jit.set_mode("compiled")  # steady-state speed: the kernels compiled in this process, not their first-use path

_WITH_STICK = {"r_hand": 0.02, "l_hand": 0.02, "r_hand_stick_tip": 0.02, "l_hand_stick_tip": 0.02}


def once(schema: pmp.BodySchema, learnt: tuple, name: str) -> pmp.reasoning.Outcome:
    """One run of a scenario in a fresh world; the grasp is learnt anew (fresh networks per scenario)."""
    sc = SCENARIOS[name]
    world = Tabletop(objects=[catalog("face", position=sc.face, yaw=sc.yaw),
                              catalog("body", position=sc.body, yaw=sc.yaw, **sc.body_fields)],
                     effectors=_WITH_STICK if sc.stick else None)
    tools = {"stick": pmp.robots.tool("stick")} if sc.stick else None
    return Agent(schema, *learnt, world, tools=tools).achieve(Assemble("face", into="body"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    repeats = parser.parse_args().repeats
    schema = pmp.BodySchema(pmp.robots.icub(), effectors=["r_hand", "l_hand"])
    print(f"{'scenario':12s} {'ok':>3s} {'sims':>5s} {'think ms':>9s} {'act ms':>8s} {'think/act':>9s} "
          f"{'robot s':>8s} {'think/robot':>11s}")
    for name, sc in SCENARIOS.items():
        concepts = ConceptNetwork(seed=0)
        pushing = PushingNetwork(concepts)
        pushing.explore(Tabletop(objects=[catalog("body", position=(-0.28, -0.12), **sc.body_fields)]), schema,
                        "body", effector="l_hand")
        runs = [once(schema, (concepts, pushing), name) for _ in range(repeats)]
        think = float(np.median([o.simulation_time for o in runs]))
        act = float(np.median([o.execution_time for o in runs]))
        robot = float(np.median([o.world_time for o in runs]))
        ratio = f"{think / act:9.3f}" if act > 0 else f"{'-':>9s}"
        per_robot = f"{think / robot:11.4f}" if robot > 0 else f"{'-':>11s}"
        print(f"{name:12s} {sum(o.success for o in runs):3d} {runs[-1].simulations:5d} {1e3 * think:9.1f} "
              f"{1e3 * act:8.1f} {ratio} {robot:8.1f} {per_robot}")


if __name__ == "__main__":
    main()
