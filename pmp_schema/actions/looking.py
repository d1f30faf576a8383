"""Looking at the table: the world's percepts, fixated for a while, as the robot estimates them.

Nothing above this reads the simulator's truth: every position, extent and heading an action or a
plan uses comes from here. Fixating an object for several looks averages the perception noise down by
the square root of their number; an object whose perceived centre is near the height at which it
would rest on the table is taken to rest there (its height is then known from the table and its seen
extent, not from a noisy estimate).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from pmp_schema.concepts import Percept
from pmp_schema.errors import UnknownObjectError

#: Looks averaged per fixation when the world's perception is noisy (the noise falls by 1/sqrt(LOOKS)).
LOOKS = 9
#: A perceived centre this close (m) to the height of resting on the table is taken to rest on it.
RESTING = 0.02


def look(world: Any, *, looks: int = LOOKS) -> dict[str, Percept]:
    """Every object as estimated from ``looks`` perceptions (one when the world's perception is exact).

    Args:
        world: anything with ``perceive() -> {name: Percept}``, ``perception_noise`` (m) and ``table``.
        looks: perceptions averaged, >= 1.

    Returns:
        Object name -> its percept with the averaged (and, if resting, table-height) position.

    """
    n = max(1, int(looks)) if float(getattr(world, "perception_noise", 0.0)) > 0 else 1
    seen = [world.perceive() for _ in range(n)]
    out = {}
    for name, first in seen[0].items():
        centre = np.mean([s[name].position for s in seen], axis=0)
        if first.extents is not None:
            resting = world.table.height + first.extents[2] / 2
            if abs(centre[2] - resting) < RESTING:
                centre[2] = resting
        out[name] = dataclasses.replace(first, position=tuple(float(v) for v in centre))
    return out


def look_at(world: Any, name: str, *, looks: int = LOOKS) -> Percept:
    """One object as estimated by :func:`look`.

    Raises:
        UnknownObjectError: nothing of that name is seen.

    """
    seen = look(world, looks=looks)
    if name not in seen:
        raise UnknownObjectError(str(name), seen)
    return seen[name]


def tallest(world: Any) -> float:
    """Height (m) of the tallest object seen, from its perceived extents (0 on an empty table)."""
    return max((p.extents[2] for p in world.perceive().values() if p.extents is not None), default=0.0)


def on_table(table: Any, percept: Percept, centre: np.ndarray) -> bool:
    """Whether an object centred at ``centre`` (m) lies wholly on the table (its footprint's circumcircle)."""
    ext = percept.extents or (0.0, 0.0, 0.0)
    half = 0.5 * float(np.hypot(ext[0], ext[1]))
    (x0, x1), (y0, y1) = table.x_range, table.y_range
    return bool(x0 + half <= centre[0] <= x1 - half and y0 + half <= centre[1] <= y1 - half)
