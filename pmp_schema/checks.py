"""Generic checks of user input: numbers, vectors, names and paths, for every layer of the package.

Each check returns the value in the form the caller uses (a float, a tuple of names, an array) or
raises a :class:`~pmp_schema.errors.PmpError` naming the argument and the bad value, before anything
reaches native code (Pinocchio, MuJoCo, numba), which checks neither names nor sizes. This module
imports numpy and the errors only: each package keeps its own domain's checks (``network/checks.py``,
``robots/checks.py``, ``arguments.py`` for the body schema's).
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pmp_schema.errors import InvalidParameterError, InvalidTypeError, LimitExceededError, PmpError


def finite_vector(value: object, n: int | None, what: str, *,
                  error: type[PmpError] = InvalidParameterError) -> np.ndarray:
    """``value`` as a float array of shape (n,) (n None: any length but 0), or ``error`` naming ``what`` and it."""
    count = "one or more" if n is None else str(n)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise error(f"{what} must be {count} finite numbers, got {value!r}") from None
    shaped = arr.ndim == 1 and arr.size > 0 if n is None else arr.shape == (n,)
    if not shaped or not np.all(np.isfinite(arr)):
        raise error(f"{what} must be {count} finite numbers, got {value!r}")
    return arr


def real(value: object, what: str, *, low: float | None = None, high: float | None = None,
         open_low: bool = False, unit: str = "") -> float:
    """A finite real number (not a bool) in [low, high] (or (low, high] with ``open_low``), as a float.

    Raises:
        InvalidTypeError: not a real number.
        InvalidParameterError: not finite, or outside the range.

    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidTypeError(f"{what} must be a number{unit and ' of ' + unit}, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise InvalidParameterError(f"{what} must be finite, got {value!r}")
    if low is not None and (v < low or (open_low and v == low)):
        raise InvalidParameterError(f"{what} must be {'>' if open_low else '>='} {low:g}{unit and ' ' + unit}, "
                                    f"got {value!r}")
    if high is not None and v > high:
        raise LimitExceededError(f"{what} must be <= {high:g}{unit and ' ' + unit} (the limit), got {value!r}")
    return v


def integer(value: object, what: str, *, low: int, high: int) -> int:
    """An integer (not a bool, not a float) in [low, high].

    Raises:
        InvalidTypeError: not an integer.
        InvalidParameterError: below ``low``; LimitExceededError above ``high``.

    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InvalidTypeError(f"{what} must be an integer, got {value!r}")
    if value < low:
        raise InvalidParameterError(f"{what} must be >= {low}, got {value!r}")
    if value > high:
        raise LimitExceededError(f"{what} must be <= {high} (the limit), got {value!r}")
    return int(value)


def names(value: object, what: str, *, allow_empty: bool = False) -> tuple[str, ...]:
    """A sequence of names as a tuple; a bare string is refused (it would become one name per letter).

    Raises:
        InvalidTypeError: a string, or not a sequence of strings.
        InvalidParameterError: empty when that is not allowed.

    """
    if isinstance(value, str | bytes) or not isinstance(value, Sequence | set | frozenset):
        raise InvalidTypeError(f"{what} must be a list of names, got {value!r}")
    out = tuple(value)
    bad = [v for v in out if not isinstance(v, str)]
    if bad:
        raise InvalidTypeError(f"{what} must be names (strings), got {bad[0]!r}")
    if not out and not allow_empty:
        raise InvalidParameterError(f"{what} must name at least one, got {value!r}")
    return out


def file_path(value: object, what: str) -> Path:
    """A path given as a string or a PathLike (not a number, not empty)."""
    if not isinstance(value, str | os.PathLike) or not str(value).strip():
        raise InvalidTypeError(f"{what} path must be a file name, got {value!r}")
    return Path(value)
