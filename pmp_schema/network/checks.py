"""Checks of a relaxation's arguments: its duration, settings and fields, and the sizes they may reach.

Each check raises a :class:`~pmp_schema.errors.PmpError` naming the argument and the bad value
before anything is computed (the generic checks are :mod:`pmp_schema.checks`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from pmp_schema.checks import integer, real
from pmp_schema.errors import InvalidParameterError, InvalidTypeError, LimitExceededError
from pmp_schema.network.contributions.base import Contribution
from pmp_schema.network.links import Stiffness
from pmp_schema.network.settings import RelaxationSettings

#: Largest number of samples one rollout may hold: a 200 s ``follow`` at its default 10 ms grid. For the
#: 17-joint iCub that is about 10 MB of trajectories (480 bytes a sample for one hand) and, at the 0.6 ms
#: a sample measured, some 12 s; an unbounded ``follow(duration=1e6)`` asked for 12.7 GiB.
MAX_SAMPLES = 20_000
#: Largest movement time a reach or a follow accepts (s): a day.
MAX_DURATION = 86_400.0
#: Shortest movement time (s). The relaxation is scale-free down to about 1e-300 s, but no body moves
#: in less than a millisecond, and at subnormal durations the TBG's grid divides by zero.
MIN_DURATION = 1e-3
#: Largest count of Gauss-Newton relaxations, limit passes or halvings per relaxation.
MAX_ITERATIONS = 1_000


def duration(value: object, what: str = "duration") -> float:
    """A movement time (s) in [MIN_DURATION, MAX_DURATION]."""
    v = real(value, what, low=0.0, open_low=True, high=MAX_DURATION, unit="s")
    if v < MIN_DURATION:
        raise InvalidParameterError(f"{what} must be >= {MIN_DURATION:g} s, got {value!r}")
    return v


def settings(value: object) -> RelaxationSettings | None:
    """Relaxation settings whose sample and iteration counts stay within the limits (or None)."""
    if value is None:
        return None
    if not isinstance(value, RelaxationSettings):
        raise InvalidTypeError(f"settings must be a RelaxationSettings, got {value!r}")
    integer(value.steps, "settings.steps", low=1, high=MAX_SAMPLES)
    real(value.alpha, "settings.alpha", low=0.0, open_low=True)
    real(value.nonlinearity, "settings.nonlinearity", low=0.0)
    if not isinstance(value.stiffness, Stiffness):
        raise InvalidTypeError(f"settings.stiffness must be a Stiffness, got {value.stiffness!r}")
    for label in ("terminal_iterations", "limit_passes", "max_splits"):
        integer(getattr(value, label), f"settings.{label}", low=0, high=MAX_ITERATIONS)
    if value.steps + value.max_splits > MAX_SAMPLES:
        raise LimitExceededError(f"settings.steps + settings.max_splits must be <= {MAX_SAMPLES} samples "
                                 f"(the limit), got {value.steps + value.max_splits}")
    return value


def torque_fields(value: object) -> tuple[object, ...]:
    """Force fields for a relaxation: a list of pmp.fields (contributions).

    Their names and sizes (an obstacle's links, an orientation's effector, a posture's reference) are
    checked when the relaxation binds them, before anything is computed.

    Raises:
        InvalidTypeError: not a list of fields.

    """
    if isinstance(value, str | bytes | Mapping) or not isinstance(value, Sequence):
        raise InvalidTypeError(f"fields must be a list of force fields (pmp.fields), got {value!r}")
    for f in value:
        if not isinstance(f, Contribution):
            raise InvalidTypeError(f"fields must be force fields (pmp.fields), got {f!r}")
    return tuple(value)
