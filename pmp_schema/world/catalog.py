"""Object descriptions for the tabletop: what each kind of object is made of and how it looks."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pmp_schema.checks import finite_vector
from pmp_schema.errors import InvalidParameterError, LimitExceededError

#: Heaviest object of a tabletop (kg). MuJoCo's contacts held a cube of 1e9 kg on the table, and let one of
#: 1e30 kg fall through it; no object an arm pushes weighs a tonne.
MAX_MASS = 1000.0

#: Height of the body's hole and of the face's screw above the table (m): equal, so that the face,
#: lying on the table, can be slid (pushed or carried) screw-first into the hole.
FIXING_HEIGHT = 0.0075
#: Radius and length of the face's screw (m).
SCREW_RADIUS = 0.004
SCREW_LENGTH = 0.02


@dataclass(frozen=True)
class ObjectSpec:
    """One object on the table, as the scene builder and the percept see it.

    Attributes:
        name: the world's unique name for the object.
        kind: one of :data:`KINDS` ("ball", "cube", "cylinder", "heavy_box", "face", "body").
        shape: shape name handed to the percept ("sphere", "cube", "cylinder", "box", "plate", "block").
        extents: full extents along the object's own x, y, z axes (m); z is vertical when it rests.
        mass: mass (kg).
        friction: MuJoCo friction triple (sliding [-], torsional [m], rolling [m]).
        color: RGB, each channel in [0, 1].
        position: (x, y) of the object's centre on the table, robot root frame (m).
        yaw: rotation about the vertical axis (rad).
        condim: MuJoCo contact dimensionality; 6 enables the rolling friction a ball needs to stop.

    """

    name: str
    kind: str
    shape: str
    extents: tuple[float, float, float]
    mass: float
    friction: tuple[float, float, float]
    color: tuple[float, float, float]
    position: tuple[float, float]
    yaw: float = 0.0
    condim: int = 3

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip() or "/" in self.name:
            raise InvalidParameterError(f"object name must be non-empty, without '/', got {self.name!r}")
        if not isinstance(self.kind, str) or self.kind not in KINDS:
            raise InvalidParameterError(f"unknown object kind {self.kind!r}; known: {', '.join(KINDS)}")
        ext = finite_vector(self.extents, 3, "extents")
        if np.any(ext <= 0):
            raise InvalidParameterError(f"extents must be positive lengths (m), got {self.extents!r}")
        if self.kind == "ball" and not np.allclose(ext, ext[0]):
            raise InvalidParameterError(f"a ball's extents must be equal, got {self.extents!r}")
        if self.kind == "cylinder" and not math.isclose(ext[0], ext[1]):
            raise InvalidParameterError(f"a cylinder's x and y extents must be equal, got {self.extents!r}")
        if isinstance(self.mass, bool) or not (isinstance(self.mass, int | float) and math.isfinite(self.mass)
                                                and self.mass > 0):
            raise InvalidParameterError(f"mass must be a positive number of kg, got {self.mass!r}")
        if self.mass > MAX_MASS:
            raise LimitExceededError(f"mass must be <= {MAX_MASS:g} kg (MAX_MASS, the limit), got {self.mass!r}")
        fr = finite_vector(self.friction, 3, "friction")
        if np.any(fr < 0):
            raise InvalidParameterError(f"friction coefficients must be >= 0, got {self.friction!r}")
        col = finite_vector(self.color, 3, "color")
        if np.any(col < 0) or np.any(col > 1):
            raise InvalidParameterError(f"color must be an RGB triad in [0, 1], got {self.color!r}")
        pos = finite_vector(self.position, 2, "position")
        if isinstance(self.yaw, bool) or not (isinstance(self.yaw, int | float) and math.isfinite(self.yaw)):
            raise InvalidParameterError(f"yaw must be a finite angle (rad), got {self.yaw!r}")
        if isinstance(self.condim, bool) or self.condim not in (1, 3, 4, 6):
            raise InvalidParameterError(f"condim must be 1, 3, 4 or 6, got {self.condim!r}")
        object.__setattr__(self, "extents", tuple(float(v) for v in ext))
        object.__setattr__(self, "friction", tuple(float(v) for v in fr))
        object.__setattr__(self, "color", tuple(float(v) for v in col))
        object.__setattr__(self, "position", tuple(float(v) for v in pos))
        object.__setattr__(self, "mass", float(self.mass))
        object.__setattr__(self, "yaw", float(self.yaw))

    @property
    def half_height(self) -> float:
        """Height of the centre above the surface the object rests on (m)."""
        return self.extents[2] / 2.0


# Defaults per kind. Masses follow the paper's objects: light toys, and a box with a bottle of water.
_DEFAULTS: dict[str, dict[str, Any]] = {
    "ball": dict(shape="sphere", extents=(0.06, 0.06, 0.06), mass=0.05,
                 friction=(0.8, 0.005, 0.002), color=(1.0, 0.5, 0.0), condim=6),
    "cube": dict(shape="cube", extents=(0.05, 0.05, 0.05), mass=0.05,
                 friction=(0.5, 0.005, 0.0001), color=(1.0, 0.0, 0.0)),
    "cylinder": dict(shape="cylinder", extents=(0.05, 0.05, 0.08), mass=0.1,
                     friction=(0.5, 0.005, 0.0001), color=(1.0, 1.0, 0.0)),
    "heavy_box": dict(shape="box", extents=(0.12, 0.12, 0.15), mass=5.0,
                      friction=(0.19, 0.005, 0.0001), color=(0.6, 0.4, 0.2)),
    "face": dict(shape="plate", extents=(0.06, 0.06, 2 * FIXING_HEIGHT), mass=0.03,
                 friction=(0.5, 0.005, 0.0001), color=(0.0, 0.0, 1.0)),
    "body": dict(shape="block", extents=(0.06, 0.06, 0.05), mass=0.1,
                 friction=(0.5, 0.005, 0.0001), color=(0.0, 0.0, 1.0)),
}

#: The kinds of object :func:`catalog` knows.
KINDS: tuple[str, ...] = tuple(_DEFAULTS)

_DEFAULT_POSITIONS: dict[str, tuple[float, float]] = {
    "ball": (-0.30, 0.12), "cube": (-0.30, 0.0), "cylinder": (-0.30, -0.12),
    "heavy_box": (-0.35, 0.26), "face": (-0.22, -0.26), "body": (-0.22, -0.12),
}


def catalog(
    kind: str,
    *,
    color: tuple[float, float, float] | None = None,
    position: tuple[float, float] | None = None,
    name: str | None = None,
    **overrides: Any,
) -> ObjectSpec:
    """Describe one object of a known kind, with the kind's defaults for whatever is not given.

    Kinds: "ball" (6 cm, 50 g, rolls), "cube" (5 cm, 50 g), "cylinder" (5 cm x 8 cm, 100 g, upright),
    "heavy_box" (12 x 12 x 15 cm, 5 kg), "face" (a 6 x 6 x 1.5 cm plate whose screw sticks out of its
    +y side; site ``"<name>/screw"`` at the screw's tip) and "body" (a 6 x 6 x 5 cm block with a hole
    in its -y side; site ``"<name>/hole"`` at the hole's mouth, at the screw's height).

    Args:
        kind: one of :data:`KINDS`.
        color: RGB in [0, 1]; the kind's default colour if ``None``.
        position: (x, y) on the table, robot root frame (m); a default spot in front of the robot if ``None``.
        name: unique name in the world; defaults to ``kind``.
        **overrides: any other :class:`ObjectSpec` field (extents, mass, friction, yaw, condim, shape).

    Returns:
        The object's :class:`ObjectSpec`.

    Raises:
        InvalidParameterError: an unknown kind or override, or a value out of its range.

    """
    if not isinstance(kind, str) or kind not in _DEFAULTS:
        raise InvalidParameterError(f"unknown object kind {kind!r}; known: {', '.join(KINDS)}")
    allowed = {f.name for f in dataclasses.fields(ObjectSpec)} - {"name", "kind", "color", "position"}
    unknown = sorted(set(overrides) - allowed)
    if unknown:
        raise InvalidParameterError(
            f"unknown object field(s) {', '.join(map(repr, unknown))}; allowed: {', '.join(sorted(allowed))}"
        )
    fields = {**_DEFAULTS[kind], **overrides}
    if color is not None:
        fields["color"] = color
    return ObjectSpec(
        name=kind if name is None else name,
        kind=kind,
        position=_DEFAULT_POSITIONS[kind] if position is None else position,
        **fields,
    )
