"""The relaxation engine: a network compiled into a plan, stepped; and its reference interpreter."""

from pmp_schema.network.engine.relaxation import ENGINES, relax

__all__ = ["ENGINES", "relax"]
