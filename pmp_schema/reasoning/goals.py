"""Goals the agent can be given: the assembly of the paper's Fig. 10 and its building blocks."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from pmp_schema import checks
from pmp_schema.errors import InvalidParameterError, InvalidTargetError


def _name(value: object, what: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise InvalidParameterError(f"{what} must be an object's name, got {value!r}")
    return value


def _effector(value: object) -> None:
    if value is not None and (not isinstance(value, str) or not value.strip()):
        raise InvalidParameterError(f"effector must be an effector's name or None, got {value!r}")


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
        _effector(self.effector)
        if not isinstance(self.target, str):
            p = checks.finite_vector(self.target, 3, "a reach target (a name, or a point in m)",
                                         error=InvalidTargetError)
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
        _effector(self.effector)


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
        _effector(self.effector)
        p = checks.finite_vector(self.to, 2, "a push goal (x, y) (m)", error=InvalidTargetError)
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
        _effector(self.effector)
        if self.helpers is not None:  # a bare string would become one helper per letter
            object.__setattr__(self, "helpers", checks.names(self.helpers, "helpers", allow_empty=True))


#: Any goal :meth:`Agent.achieve` accepts.
Goal = Reach | Grasp | Push | Assemble
