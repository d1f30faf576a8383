"""The concept small world: encoders, growing SOMs, hubs, dynamics and saliency (numpy only)."""

from pmp_schema.concepts.percept import Percept, size_from_extents

__all__ = ["Percept", "size_from_extents"]
