"""The physics where overt actions happen: a MuJoCo tabletop built in code from object descriptions.

Imports mujoco, numpy and the :class:`~pmp_schema.concepts.percept.Percept` dataclass only.
"""

from pmp_schema.world.catalog import KINDS, ObjectSpec, catalog
from pmp_schema.world.effector import EffectorDrive, MoveResult
from pmp_schema.world.scene import Table, build_mjcf
from pmp_schema.world.state import WorldSnapshot
from pmp_schema.world.tabletop import Tabletop

__all__ = [
    "KINDS", "EffectorDrive", "MoveResult", "ObjectSpec", "Table", "Tabletop", "WorldSnapshot",
    "build_mjcf", "catalog",
]
