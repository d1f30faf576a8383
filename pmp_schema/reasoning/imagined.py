"""An imagined world: object positions as the agent believes them, updated by its predictions."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from pmp_schema.errors import UnknownObjectError


@dataclass(frozen=True)
class ImaginedWorld:
    """Where the agent believes the objects (and their fixing sites) are; not a physics run.

    Attributes:
        positions: object name -> centre (m, (3,), root frame).
        sites: site name ("<object>/screw", "<object>/hole") -> position (m, (3,)); a site moves with
            its object.
        held: effector -> the object it holds in this imagined state.
        tools: hand -> the name of the tool it holds in this imagined state.
        note: what produced this state ("perceived", "after pushing body", ...).

    """

    positions: Mapping[str, np.ndarray]
    sites: Mapping[str, np.ndarray] = field(default_factory=dict)
    held: Mapping[str, str] = field(default_factory=dict)
    tools: Mapping[str, str] = field(default_factory=dict)
    note: str = "perceived"

    def position(self, name: str) -> np.ndarray:
        """Believed centre of an object (m, (3,))."""
        if name not in self.positions:
            raise UnknownObjectError(str(name), self.positions)
        return np.array(self.positions[name], dtype=float)

    def site(self, name: str) -> np.ndarray:
        """Believed position of a site (m, (3,))."""
        if name not in self.sites:
            raise UnknownObjectError(str(name), self.sites)
        return np.array(self.sites[name], dtype=float)

    def moved(self, name: str, centre: np.ndarray, *, note: str | None = None) -> ImaginedWorld:
        """The same world with one object translated to a new centre (its sites with it).

        Args:
            name: the object.
            centre: its new centre (m, (3,)); a (2,) point keeps the current height.
            note: what the new state stands for.

        """
        old = self.position(name)
        new = np.array(centre, dtype=float)
        if new.shape == (2,):
            new = np.array([new[0], new[1], old[2]])
        shift = new - old
        positions = {n: (new if n == name else np.array(p)) for n, p in self.positions.items()}
        sites = {s: (np.array(p) + shift if s.split("/")[0] == name else np.array(p)) for s, p in self.sites.items()}
        return ImaginedWorld(positions=positions, sites=sites, held=dict(self.held), tools=dict(self.tools),
                             note=note if note is not None else f"after moving {name}")

    def holding(self, effector: str, name: str | None) -> ImaginedWorld:
        """The same world with an effector holding an object (or nothing)."""
        held = {e: o for e, o in self.held.items() if e != effector}
        if name is not None:
            held[effector] = name
        return ImaginedWorld(positions=dict(self.positions), sites=dict(self.sites), held=held, tools=dict(self.tools),
                             note=self.note)

    def wielding(self, hand: str, tool: str | None) -> ImaginedWorld:
        """The same world with a hand holding a tool (or none): the body schema re-wired in imagination."""
        tools = {h: t for h, t in self.tools.items() if h != hand}
        if tool is not None:
            tools[hand] = tool
        note = f"{hand} holds the {tool}" if tool is not None else f"{hand} put its tool down"
        return ImaginedWorld(positions=dict(self.positions), sites=dict(self.sites), held=dict(self.held),
                             tools=tools, note=note)

    def distance(self, a: str, b: str) -> float:
        """Horizontal distance between two objects' centres (m)."""
        return float(np.linalg.norm(self.position(a)[:2] - self.position(b)[:2]))
