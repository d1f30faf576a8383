"""Scratch arrays carved out of one buffer: a relaxation's few dozen small arrays in one allocation.

A covert reach's compiled relaxation needs some 40 small arrays (its samples, the kinematics' and
the step's scratch); allocating each on its own cost 1.7 us of a 16 us relaxation on the panda,
carving them out of one buffer a fifth of that. Each view is C-contiguous, as the array it
replaces; the callers zero those that were made with ``np.zeros``.
"""

from __future__ import annotations

import numpy as np

from pmp_schema.jit import kernel


@kernel(inline=True)
def vector(buf: np.ndarray, at: int, n: int) -> tuple:  # pragma: no cover
    """The n items of ``buf`` from ``at`` on, and the index after them."""
    return buf[at : at + n], at + n


@kernel(inline=True)
def matrix(buf: np.ndarray, at: int, a: int, b: int) -> tuple:  # pragma: no cover
    """An (a, b) view of ``buf`` from ``at`` on, and the index after it."""
    return buf[at : at + a * b].reshape((a, b)), at + a * b


@kernel(inline=True)
def block(buf: np.ndarray, at: int, a: int, b: int, c: int) -> tuple:  # pragma: no cover
    """An (a, b, c) view of ``buf`` from ``at`` on, and the index after it."""
    return buf[at : at + a * b * c].reshape((a, b, c)), at + a * b * c


@kernel(inline=True)
def block4(buf: np.ndarray, at: int, a: int, b: int, c: int, d: int) -> tuple:  # pragma: no cover
    """An (a, b, c, d) view of ``buf`` from ``at`` on, and the index after it."""
    return buf[at : at + a * b * c * d].reshape((a, b, c, d)), at + a * b * c * d
