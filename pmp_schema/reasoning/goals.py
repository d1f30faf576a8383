"""Goals the agent can be given: the assembly of the paper's Fig. 10 and its building blocks."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pmp_schema.errors import InvalidParameterError, InvalidTargetError


def _name(value: object, what: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise InvalidParameterError(f"{what} must be an object's name, got {value!r}")
    return value


@dataclass(frozen=True)
class Reach:
    """Bring an effector to an object (the point just above its top) or to a point.

    Attributes:
        target: an object's name, or a point (x, y, z) in the root frame (m).
        effector: the effector to couple the goal to; ``None`` lets the agent choose a free one.

    """

    target: str | tuple[float, float, float]
    effector: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.target, str):
            p = np.asarray(self.target, dtype=float)
            if p.shape != (3,) or not np.all(np.isfinite(p)):
                raise InvalidTargetError(f"a reach target must be a name or a finite (3,) point, got {self.target!r}")
            object.__setattr__(self, "target", tuple(float(v) for v in p))


@dataclass(frozen=True)
class Grasp:
    """Grasp an object from above (and hold it).

    Attributes:
        part: the object's name.
        effector: the effector; ``None`` lets the agent choose a free one.

    """

    part: str
    effector: str | None = None

    def __post_init__(self) -> None:
        _name(self.part, "the part to grasp")


@dataclass(frozen=True)
class Push:
    """Push an object to a spot on the table with the pushing network.

    Attributes:
        part: the object's name.
        to: goal (x, y) of the object's centre (m, root frame).
        effector: the pushing effector; ``None`` lets the agent choose a free one.

    """

    part: str
    to: tuple[float, float]
    effector: str | None = None

    def __post_init__(self) -> None:
        _name(self.part, "the part to push")
        p = np.asarray(self.to, dtype=float)
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise InvalidTargetError(f"a push goal must be a finite (x, y) point (m), got {self.to!r}")
        object.__setattr__(self, "to", (float(p[0]), float(p[1])))


@dataclass(frozen=True)
class Assemble:
    """Insert a part's screw into another object's hole: pick the part up, carry it there, insert it.

    Attributes:
        part: the object with the screw (a MECCANO-like face).
        into: the object with the hole (a MECCANO-like body).
        effector: the hand that must carry the part; ``None`` lets the search choose (in the paper's
            Fig. 10 it chooses the right hand).
        helpers: the hands that may change the world first (push an object, hold a tool); ``None``
            means every hand of the body schema.

    """

    part: str
    into: str
    effector: str | None = None
    helpers: Sequence[str] | None = None

    def __post_init__(self) -> None:
        _name(self.part, "the part to assemble")
        _name(self.into, "the object to assemble into")
        if self.part == self.into:
            raise InvalidParameterError(f"cannot assemble {self.part!r} into itself")
        if self.helpers is not None:
            object.__setattr__(self, "helpers", tuple(self.helpers))


#: Any goal :meth:`Agent.achieve` accepts.
Goal = Reach | Grasp | Push | Assemble
