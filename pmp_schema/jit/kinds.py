"""The kinds of a kernel's arguments: what numba specialises on, found without importing numba.

A kind is a small tuple of strings and numbers (kept in the background compiler's request files):
an array's dtype, dimensions, layout and writability, a Python or numpy scalar's type, a tuple's
items. :func:`numba_types` turns kinds into the numba types that ``numba.typeof`` gives the same
arguments, so that the compiled signature is the one the call looks up.
"""

from __future__ import annotations

import numpy as np

Kind = tuple


_DTYPES: dict[np.dtype, str] = {}  # dtype -> its str: the kinds are looked up on every compiled call
#: id -> (tuple, its kind) of small tuples seen lately. A kernel's call mostly passes the same
#: prepared tuples (a kinematic program's arrays, a plan's goals) again and again, and an array's
#: dtype, dimensions and layout never change; the tuple is kept, so its id is not reused meanwhile.
_TUPLES: dict[int, tuple[tuple, Kind | None]] = {}
#: The most a remembered tuple's arrays may hold (bytes), and how many tuples are remembered:
#: what the memory keeps alive is bounded (16 MiB).
_SMALL, _REMEMBERED = 64 * 1024, 256


def _array(value: np.ndarray) -> Kind:
    flags = value.flags
    layout = "C" if flags.c_contiguous else ("F" if flags.f_contiguous else "A")
    dtype = value.dtype
    name = _DTYPES.get(dtype)
    if name is None:
        name = _DTYPES[dtype] = dtype.str
    return ("array", name, value.ndim, layout, bool(flags.writeable))


def kind(value: object) -> Kind | None:
    """The kind of one argument, or None for a value this module does not describe."""
    if type(value) is np.ndarray:  # the common case first: a kernel's arguments are mostly arrays
        return _array(value)
    if isinstance(value, np.ndarray):
        return _array(value)
    if isinstance(value, bool):
        return ("bool",)
    if isinstance(value, int):
        return ("int",)
    if isinstance(value, float):
        return ("float",)
    if isinstance(value, np.generic):
        return ("scalar", value.dtype.str)
    if isinstance(value, tuple):
        return _tuple(value)
    if value is None:
        return ("none",)
    return None


def _tuple(value: tuple) -> Kind | None:
    """A tuple's kind, remembered for small tuples (see ``_TUPLES``)."""
    seen = _TUPLES.get(id(value))
    if seen is not None and seen[0] is value:
        return seen[1]
    items = kinds(value)
    found = None if items is None else ("tuple", items)
    if sum(v.nbytes for v in value if isinstance(v, np.ndarray)) <= _SMALL:
        if len(_TUPLES) >= _REMEMBERED:
            _TUPLES.clear()
        _TUPLES[id(value)] = (value, found)
    return found


def kinds(values: tuple) -> tuple[Kind, ...] | None:
    """The kinds of the arguments, or None if one of them has none."""
    out = tuple(map(kind, values))
    return None if None in out else out


def from_lists(value: object) -> object:
    """A kind read back from JSON (lists) as the tuples :func:`kind` makes."""
    return tuple(from_lists(v) for v in value) if isinstance(value, list) else value


def numba_type(k: Kind):  # noqa: ANN201 - a numba type
    """The numba type of an argument of kind ``k`` (as ``numba.typeof`` types it)."""
    from numba import from_dtype
    from numba.core import types

    tag = k[0]
    if tag == "array":
        _, dtype, ndim, layout, writeable = k
        return types.Array(from_dtype(np.dtype(dtype)), ndim, layout, readonly=not writeable)
    if tag == "tuple":
        return types.BaseTuple.from_types([numba_type(i) for i in k[1]])
    if tag == "scalar":
        return from_dtype(np.dtype(k[1]))
    return {"bool": types.boolean, "int": types.int64, "float": types.float64, "none": types.none}[tag]


def numba_types(ks: tuple[Kind, ...]) -> tuple:
    """The numba signature of arguments of kinds ``ks``."""
    return tuple(numba_type(k) for k in ks)
