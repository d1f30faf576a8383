"""Checks of the body schema's arguments: its effectors and admittances, and what a reach or a follow takes.

Each check raises a :class:`~pmp_schema.errors.PmpError` naming the argument and the bad value
before anything reaches the relaxation engine. The common case costs microseconds: a float array of
the right size inside the limits is accepted at a glance, and only a bad value is examined further
to name what is wrong.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from pmp_schema.checks import integer, names, real
from pmp_schema.errors import InvalidParameterError, InvalidTypeError, LimitExceededError
from pmp_schema.modes import RETRIES
from pmp_schema.network import checks as network_checks
from pmp_schema.network.checks import MAX_DURATION, MAX_SAMPLES, MIN_DURATION
from pmp_schema.robots import checks as body_checks
from pmp_schema.robots.body import Body

#: Fallback relaxations :meth:`BodySchema.reach` knows.
MAX_RETRIES = len(RETRIES)
#: Most moving joints a body schema supports. Its memory grows with the cube of the joints: a chain of
#: 100 joints took 0.22 GB, of 200 0.68 GB, of 300 1.9 GB, and of 1000 more than 3 GB (refused before any of it).
MAX_JOINTS = 200

def schema_arguments(
    body: object, effectors: object, admittance: object, posture_stiffness: object,
) -> tuple[tuple[str, ...], dict[str, float], float]:
    """The arguments of :class:`~pmp_schema.BodySchema`: effectors, admittance per group, posture stiffness.

    Raises:
        InvalidTypeError: ``body`` is not a Body, or an argument has the wrong type.
        UnknownFrameError: an effector is not a frame of the body.
        UndrivenEffectorError: an effector that no moving joint drives.
        InvalidParameterError: an admittance or stiffness out of range, or an unknown group.
        LimitExceededError: a body of more than :data:`MAX_JOINTS` moving joints.

    """
    if not isinstance(body, Body):
        raise InvalidTypeError(f"body must be a pmp_schema.robots.Body, got {body!r}")
    if body.nq > MAX_JOINTS:
        raise LimitExceededError(f"body {body.name!r} moves {body.nq} joints; a body schema supports at most "
                                 f"MAX_JOINTS = {MAX_JOINTS}: lock joints (from_urdf(locked=...)) or map a part")
    effs = body.effectors if effectors is None else names(effectors, "effectors")
    if len(set(effs)) != len(effs):
        raise InvalidParameterError(f"effectors must be distinct, got {effs!r}")
    for e in effs:
        body.frame_id(e)  # an unknown name: the error lists the body's effector candidates
    body_checks.driven(body, effs)
    if admittance is not None and not isinstance(admittance, Mapping):
        raise InvalidTypeError(f"admittance must be a mapping joint group -> rad/(s N m), got {admittance!r}")
    adm = dict(admittance or {})
    unknown = [g for g in adm if g not in body.groups]
    if unknown:
        raise InvalidParameterError(f"admittance names unknown joint groups {unknown}; groups: {list(body.groups)}")
    adm = {g: real(a, f"admittance of {g!r}", low=0.0, open_low=True, unit="rad/(s N m)") for g, a in adm.items()}
    k = real(posture_stiffness, "posture_stiffness", low=0.0, unit="N m/rad")
    return tuple(effs), adm, k


#: Body id -> (body, lower - 1e-9, upper + 1e-9, the starts found inside): a body's limits computed once,
#: and a start that a loop of reaches passes again and again checked once (by its bytes: a start
#: changed in place is checked anew).
_BOUNDS: dict[int, tuple[Body, np.ndarray, np.ndarray, set[bytes]]] = {}


def _inside(body: Body, q: object) -> bool:
    """A fast yes for the common case: a float array of the right size, finite and inside the limits."""
    found = _BOUNDS.get(id(body))
    if found is None or found[0] is not body:
        if len(_BOUNDS) > 64:
            _BOUNDS.clear()
        found = _BOUNDS[id(body)] = (body, body.lower - 1e-9, body.upper + 1e-9, set())
    if not (isinstance(q, np.ndarray) and q.dtype == float and q.shape == found[1].shape):
        return False
    seen, key = found[3], q.tobytes()
    if key in seen:
        return True
    inside = bool(((q >= found[1]) & (q <= found[2])).all())  # NaN compares False
    if inside:
        if len(seen) > 1024:
            seen.clear()
        seen.add(key)
    return inside


def relax_arguments(schema: object, *, q0: object, duration_s: object, fields: object, settings_: object,
                    retries: object = 0) -> None:
    """Every argument a reach or a follow shares, checked against the schema's body and effectors.

    The common values (a float duration in range, no fields, default settings, a retry count in
    range) are accepted at a glance; any other value gets the full check, which names what is wrong.
    """
    if not (type(duration_s) is float and MIN_DURATION <= duration_s <= MAX_DURATION):
        network_checks.duration(duration_s)
    body = schema.body
    if q0 is not None and not _inside(body, q0):  # the full check only to name what is wrong
        body_checks.configuration(body, q0, "q0")
    if not (type(fields) is tuple and not fields):
        network_checks.torque_fields(fields)
    if settings_ is not None:
        network_checks.settings(settings_)
    if not (type(retries) is int and 0 <= retries <= MAX_RETRIES):
        integer(retries, "retries", low=0, high=MAX_RETRIES)


def follow_samples(duration_s: float, settings_: object) -> None:
    """Refuse a follow whose default grid (one sample per 10 ms) would exceed MAX_SAMPLES."""
    if settings_ is None and duration_s / 0.01 > MAX_SAMPLES:
        raise LimitExceededError(
            f"follow(duration={duration_s:g}) would take {duration_s / 0.01:.3g} samples at 10 ms; the limit is "
            f"{MAX_SAMPLES} ({MAX_SAMPLES * 0.01:g} s): pass settings=RelaxationSettings(steps=...) for fewer")
