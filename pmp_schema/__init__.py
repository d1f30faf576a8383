"""pmp_schema: a Passive Motion Paradigm body schema for any URDF robot, with DARWIN's cognitive layers.

The heavy layers (concepts, actions, world, reasoning, viz) are imported on first use, so that
``import pmp_schema`` stays cheap and a client of the body schema does not pay for MuJoCo.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from pmp_schema import errors
from pmp_schema._version import __version__

_LAZY_MODULES = ("robots", "network", "concepts", "actions", "world", "reasoning", "viz", "fields", "maps")
_LAZY_NAMES = {"BodySchema": "pmp_schema.schema", "Rollout": "pmp_schema.network.rollout"}

if TYPE_CHECKING:
    from pmp_schema import actions, concepts, fields, maps, network, reasoning, robots, viz, world  # noqa: F401
    from pmp_schema.network.rollout import Rollout
    from pmp_schema.schema import BodySchema

__all__ = ["BodySchema", "Rollout", "__version__", "errors", *_LAZY_MODULES]


def __getattr__(name: str) -> Any:
    if name in _LAZY_MODULES:
        return importlib.import_module(f"pmp_schema.{name}")
    if name in _LAZY_NAMES:
        return getattr(importlib.import_module(_LAZY_NAMES[name]), name)
    raise AttributeError(f"module 'pmp_schema' has no attribute {name!r}")
