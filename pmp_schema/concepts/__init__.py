"""The concept small world: encoders, growing SOMs, hubs, dynamics and saliency (numpy only)."""

from pmp_schema.concepts import encoders
from pmp_schema.concepts.dynamics import Dynamics
from pmp_schema.concepts.network import ConceptNetwork
from pmp_schema.concepts.percept import Percept, size_from_extents
from pmp_schema.concepts.state import MAPS, History, State, Verdict
from pmp_schema.concepts.teaching import Taught

__all__ = [
    "MAPS",
    "ConceptNetwork",
    "Dynamics",
    "History",
    "Percept",
    "State",
    "Taught",
    "Verdict",
    "encoders",
    "size_from_extents",
]
