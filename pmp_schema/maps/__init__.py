"""Reachability maps of a body schema: where its effectors (one, a pair, a tool's tip) reach, and how well.

    m = pmp.maps.reachability(schema, "r_hand", resolution=0.03, workers=2)
    m.save("r_hand.npz"); m.plot("r_hand.png"); m.page(schema.body, "r_hand.html")

Capability maps in the manner of Zacharias et al. (2007), made by the PMP relaxation itself: joint
limits hold at every sample of the simulated movement, not only at its end.
"""

from pmp_schema.maps.backends import MissingExtraError
from pmp_schema.maps.grid import Grid, grid
from pmp_schema.maps.reachability import reachability
from pmp_schema.maps.reachability_map import MapSlice, ReachabilityMap
from pmp_schema.maps.recipe import SchemaRecipe, recipe_of

__all__ = ["Grid", "MapSlice", "MissingExtraError", "ReachabilityMap", "SchemaRecipe", "grid", "reachability",
           "recipe_of"]
