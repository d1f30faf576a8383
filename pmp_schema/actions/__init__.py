"""The action layer: the action connector hub (affordances) and the pushing sub-network.

pushing = PushingNetwork(concepts)
pushing.explore(world, schema, "cube", effector="r_hand")     # 3 unit pushes in each of 8 directions
pushing.mobility(world.perceive()["cube"])                    # P, m per unit push
pushing.plan(percept, start, goal).virtual_trajectory         # Eqs. 4-5
pushing.push(world, schema, "cube", goal, effector="r_hand")  # closed loop with re-perception
pushing.identify(0.05)                                        # [(words, probability), ...]: W reversed
"""

from pmp_schema.actions import directions
from pmp_schema.actions.action_hub import ACTIONS, ActionHub
from pmp_schema.actions.identify import Identity
from pmp_schema.actions.motor import Actor
from pmp_schema.actions.planning import UNIT_PUSH, PushPlan, plan_push
from pmp_schema.actions.pushing import PushingNetwork
from pmp_schema.actions.pushing_som import X_THRESHOLD, PushingNeuron, PushingSOM
from pmp_schema.actions.results import Exploration, PushOutcome, PushRound
from pmp_schema.actions.strokes import Stroke, StrokeSettings

__all__ = [
    "ACTIONS", "UNIT_PUSH", "X_THRESHOLD", "ActionHub", "Actor", "Exploration", "Identity", "PushOutcome",
    "PushPlan", "PushRound", "PushingNetwork", "PushingNeuron", "PushingSOM", "Stroke", "StrokeSettings",
    "directions", "plan_push",
]
