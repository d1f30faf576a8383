"""Reasoning through embodied simulation: working memory, goals, and an agent that simulates before acting.

agent = Agent(schema, concepts, pushing, world)
outcome = agent.achieve(Assemble("face", into="body"))
outcome.virtual_actions      # simulated: default plan, left reach, push, assembly in the imagined world
outcome.real_actions         # executed, only once a plan was found feasible
"""

from pmp_schema.reasoning.agent import ASSEMBLED, Agent
from pmp_schema.reasoning.goals import Assemble, Goal, Grasp, Push, Reach
from pmp_schema.reasoning.imagined import ImaginedWorld
from pmp_schema.reasoning.insertion import InsertionWaypoints
from pmp_schema.reasoning.outcome import Outcome, RealAction, VirtualAction
from pmp_schema.reasoning.working_memory import ObjectMemory, WorkingMemory

__all__ = [
    "ASSEMBLED", "Agent", "Assemble", "Goal", "Grasp", "ImaginedWorld", "InsertionWaypoints", "ObjectMemory",
    "Outcome", "Push", "Reach", "RealAction", "VirtualAction", "WorkingMemory",
]
