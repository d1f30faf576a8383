"""Reasoning through embodied simulation: working memory, an imagined world, and a search over virtual actions.

agent = Agent(schema, concepts, pushing, world, tools={"stick": pmp.robots.tool("stick")})
outcome = agent.achieve(Assemble("face", into="body"))
outcome.considered           # every candidate plan simulated, a rejected one with the simulation that rejected it
outcome.plan, outcome.cost   # the cheapest plan found (real actions, effort, residual) and its cost
outcome.virtual_actions      # simulated: the default plan, reaches, pushes, the assembly in the imagined world
outcome.real_actions         # executed, only once a plan was found feasible

One goal goes down these modules once per look: perceive (percepts to working memory) -> memory ->
search over imagine / simulate / imagine_push (the imagined world, covert assemblies and pushes) -> act
(execution in the world) -> learn (compare what was predicted with what happened, explore), and
agent.py is the loop over them. goals, outcome (plans and results) and insertion (geometry) are data.
"""

from pmp_schema.reasoning.agent import ASSEMBLED, Agent
from pmp_schema.reasoning.goals import Assemble, Goal, Grasp, Push, Reach
from pmp_schema.reasoning.imagine import ImaginedWorld
from pmp_schema.reasoning.insertion import InsertionWaypoints
from pmp_schema.reasoning.memory import ObjectMemory, WorkingMemory
from pmp_schema.reasoning.outcome import Considered, Outcome, SearchResult, Step, VirtualAction
from pmp_schema.reasoning.real import RealAction
from pmp_schema.reasoning.search import Limits, PlanSearch

__all__ = [
    "ASSEMBLED", "Agent", "Assemble", "Considered", "Goal", "Grasp", "ImaginedWorld", "InsertionWaypoints",
    "Limits", "ObjectMemory", "Outcome", "PlanSearch", "Push", "Reach", "RealAction", "SearchResult", "Step",
    "VirtualAction", "WorkingMemory",
]
