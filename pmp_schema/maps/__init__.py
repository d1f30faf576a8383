"""Reachability maps of a body schema: where its effectors (one, a pair, a tool's tip) reach, and how well.

    m = pmp.maps.reachability(schema, "r_hand", resolution=0.03, workers=2)
    m.save("r_hand.npz"); m.plot("r_hand.png"); m.page(schema.body, "r_hand.html")

Capability maps in the manner of Zacharias et al. (2007), made by the PMP relaxation itself: joint
limits hold at every sample of the simulated movement, not only at its end. Names are imported on
first use, so that the command line's parser (``maps.cli``) does not load Pinocchio.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

_NAMES = {
    "Grid": "grids", "grid": "grids", "reachability": "mapping",
    "MapSlice": "reachability_map", "ReachabilityMap": "reachability_map", "SchemaRecipe": "recipe",
    "recipe_of": "recipe",
}

if TYPE_CHECKING:
    from pmp_schema.maps.grids import Grid, grid
    from pmp_schema.maps.mapping import reachability
    from pmp_schema.maps.reachability_map import MapSlice, ReachabilityMap
    from pmp_schema.maps.recipe import SchemaRecipe, recipe_of

__all__ = ["Grid", "MapSlice", "ReachabilityMap", "SchemaRecipe", "grid", "reachability",
           "recipe_of"]


def __getattr__(name: str) -> Any:
    if name in _NAMES:
        return getattr(importlib.import_module(f"pmp_schema.maps.{_NAMES[name]}"), name)
    raise AttributeError(f"module 'pmp_schema.maps' has no attribute {name!r}")
