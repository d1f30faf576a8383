"""What the sensory layer hands to the concept network: one object's colour, shape, size and position."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pmp_schema.errors import InvalidParameterError


@dataclass(frozen=True)
class Percept:
    """One perceived object; every property is optional (a partial cue leaves the others ``None``).

    Attributes:
        color: RGB triad, each channel in [0, 1].
        shape: shape name ("cube", "cylinder", ...); the encoder turns it into a 120-bit identifier.
        size: (S1, S2, S3): S1 magnitude = largest extent (m), S2 proportion = largest extent over the
            mean of the other two (>= 1), S3 orientation of the largest extent relative to the observer's
            line of sight (rad, in [0, pi/2]).
        position: object centre in the robot's root frame (m), where known.
        name: the world's name for the object, where known (never used by the concept network).
        extents: full extents along the object's own x, y, z axes (m), where seen; z is vertical
            when it rests. The concept network reads size, never extents.
        yaw: the object's heading about the vertical (rad), where seen.

    """

    color: tuple[float, float, float] | None = None
    shape: str | None = None
    size: tuple[float, float, float] | None = None
    position: tuple[float, float, float] | None = None
    name: str | None = field(default=None, compare=False)
    extents: tuple[float, float, float] | None = field(default=None, compare=False)
    yaw: float | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if self.color is not None:
            c = np.asarray(self.color, dtype=float)
            if c.shape != (3,) or not np.all(np.isfinite(c)) or np.any(c < 0) or np.any(c > 1):
                raise InvalidParameterError(f"color must be an RGB triad in [0, 1], got {self.color!r}")
            object.__setattr__(self, "color", tuple(float(v) for v in c))
        if self.shape is not None and (not isinstance(self.shape, str) or not self.shape.strip()):
            raise InvalidParameterError(f"shape must be a non-empty name, got {self.shape!r}")
        if self.size is not None:
            s = np.asarray(self.size, dtype=float)
            if s.shape != (3,) or not np.all(np.isfinite(s)) or s[0] <= 0:
                raise InvalidParameterError(f"size must be (S1 > 0, S2, S3), got {self.size!r}")
            if not 0.0 <= s[2] <= np.pi / 2:
                raise InvalidParameterError(f"size's orientation S3 must be an angle in [0, pi/2] rad, got "
                                            f"{self.size!r}")
            object.__setattr__(self, "size", tuple(float(v) for v in s))
        if self.position is not None:
            p = np.asarray(self.position, dtype=float)
            if p.shape != (3,) or not np.all(np.isfinite(p)):
                raise InvalidParameterError(f"position must be a finite 3-vector, got {self.position!r}")
            object.__setattr__(self, "position", tuple(float(v) for v in p))
        if self.extents is not None:
            e = np.asarray(self.extents, dtype=float)
            if e.shape != (3,) or not np.all(np.isfinite(e)) or np.any(e <= 0):
                raise InvalidParameterError(f"extents must be three positive lengths (m), got {self.extents!r}")
            object.__setattr__(self, "extents", tuple(float(v) for v in e))
        if self.yaw is not None:
            if isinstance(self.yaw, bool) or not (isinstance(self.yaw, int | float) and np.isfinite(self.yaw)):
                raise InvalidParameterError(f"yaw must be a finite angle (rad), got {self.yaw!r}")
            object.__setattr__(self, "yaw", float(self.yaw))


def size_from_extents(
    extents: tuple[float, float, float], *, orientation: float = 0.0
) -> tuple[float, float, float]:
    """Size descriptor (S1, S2, S3) from an object's three extents (m).

    Args:
        extents: the object's extents along its three principal axes (m), all > 0.
        orientation: angle between the largest extent and the observer's line of sight (rad).

    Returns:
        (S1, S2, S3) as documented on :class:`Percept`.

    """
    e = np.sort(np.asarray(extents, dtype=float))[::-1]
    if e.shape != (3,) or not np.all(np.isfinite(e)) or np.any(e <= 0):
        raise InvalidParameterError(f"extents must be three positive lengths, got {extents!r}")
    return (float(e[0]), float(e[0] / np.mean(e[1:])), float(orientation))
