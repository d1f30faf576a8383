"""The arguments of an :class:`~pmp_schema.reasoning.Agent`, checked before anything is built from them."""

from __future__ import annotations

import warnings
from collections.abc import Mapping

import numpy as np

from pmp_schema.actions import PushingNetwork
from pmp_schema.actions.action_hub import ActionHub
from pmp_schema.concepts import ConceptNetwork
from pmp_schema.errors import InvalidTypeError
from pmp_schema.reasoning.search import Limits
from pmp_schema.robots import checks as body_checks
from pmp_schema.robots.tools import Tool
from pmp_schema.schema import BodySchema
from pmp_schema.world import Tabletop


def check_agent(schema: object, concepts: object, pushing: object, world: object, *, actions: object,
                tools: object, q0: object, limits: object) -> tuple[dict[str, Tool], np.ndarray | None]:
    """Every part of an agent of its type; the tools as a dict and the start configuration checked.

    Warns (UserWarning) when there is no pushing network: the agent then cannot push, and a plan
    that needs a push is infeasible.

    Raises:
        InvalidTypeError: a part of the wrong type, naming it.
        InvalidConfigurationError: a start configuration that is not one of the body's.

    """
    for what, value, kind in (("schema", schema, BodySchema), ("concepts", concepts, ConceptNetwork),
                              ("world", world, Tabletop)):
        if not isinstance(value, kind):
            raise InvalidTypeError(f"{what} must be a {kind.__name__}, got {value!r}")
    if pushing is None:
        warnings.warn("Agent without a pushing network (pushing=None): it cannot push, and plans that need a push "
                      "are infeasible; pass pushing=PushingNetwork(concepts) to let it push", UserWarning,
                      stacklevel=3)
    elif not isinstance(pushing, PushingNetwork):
        raise InvalidTypeError(f"pushing must be a PushingNetwork or None, got {pushing!r}")
    if actions is not None and not isinstance(actions, ActionHub):
        raise InvalidTypeError(f"actions must be an ActionHub or None, got {actions!r}")
    if limits is not None and not isinstance(limits, Limits):
        raise InvalidTypeError(f"limits must be a pmp_schema.reasoning.Limits or None, got {limits!r}")
    if tools is not None and not isinstance(tools, Mapping):
        raise InvalidTypeError(f"tools must be a mapping tool name -> Tool, got {tools!r}")
    for name, item in (tools or {}).items():
        if not isinstance(name, str) or not name:
            raise InvalidTypeError(f"tools must be keyed by tool names (strings), got the key {name!r}")
        if not isinstance(item, Tool):
            raise InvalidTypeError(f"tool {name!r} must be a pmp.robots.Tool, got {item!r}")
    q = None if q0 is None else body_checks.configuration(schema.body, q0, "q0")
    return dict(tools or {}), q
