"""Checks of user input shared by every layer: finite vectors of a given size."""

from __future__ import annotations

import numpy as np

from pmp_schema.errors import InvalidParameterError, PmpError


def finite_vector(value: object, n: int, what: str, *, error: type[PmpError] = InvalidParameterError) -> np.ndarray:
    """``value`` as a float array of shape (n,), or ``error`` naming ``what`` and the bad value."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise error(f"{what} must be {n} finite numbers, got {value!r}") from None
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise error(f"{what} must be {n} finite numbers, got {value!r}")
    return arr
