"""Branching nodes, where chains share a joint unit (two arms and one waist)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pmp_schema.network.work_unit import WorkUnit


@dataclass
class SumNode:
    """Adds the torques that several effectors' Jacobian links load onto one shared joint unit."""

    unit: WorkUnit
    sources: tuple[str, ...]

    def combine(self, contributions: dict[str, np.ndarray]) -> np.ndarray:
        """Total torque on the unit: the sum of every source effector's J^T F (N m)."""
        total = np.zeros(self.unit.dim)
        for name in self.sources:
            total += contributions[name]
        return total

    def describe(self) -> str:
        """One line for ``print(network)``."""
        return f"sum node on {self.unit.name!r}: torque = " + " + ".join(f"J^T F[{s}]" for s in self.sources)


@dataclass
class AssignmentNode:
    """Assigns the shared joint unit's motion to every chain that contains it."""

    unit: WorkUnit
    targets: tuple[str, ...]

    def assign(self, motion: np.ndarray) -> dict[str, np.ndarray]:
        """The same joint motion for every chain through the unit (each gets its own copy)."""
        return {name: motion.copy() for name in self.targets}

    def describe(self) -> str:
        """One line for ``print(network)``."""
        return f"assignment node on {self.unit.name!r}: motion -> chains " + ", ".join(repr(t) for t in self.targets)
