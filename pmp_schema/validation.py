"""Checks of user input shared by every layer: numbers, names, configurations and the body schema's arguments.

Each check returns the value in the form the caller uses (a float, a tuple of names, an array) or
raises a :class:`~pmp_schema.errors.PmpError` naming the argument and the bad value, before anything
reaches the relaxation engine or Pinocchio (whose native code does not check names or sizes).
"""

from __future__ import annotations

import functools
import math
import numbers
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from pmp_schema.errors import (
    InvalidConfigurationError,
    InvalidParameterError,
    InvalidTypeError,
    LimitExceededError,
    PmpError,
    UndrivenEffectorError,
    UnknownFrameError,
    UnknownJointError,
)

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
#: Fallback relaxations :meth:`BodySchema.reach` knows (a pose's: ``modes.POSE_RETRIES``).
MAX_RETRIES = 4


@functools.cache
def _types() -> SimpleNamespace:
    """The classes the body schema's checks test against, imported once on first use.

    Importing them at module level would load the relaxation engine (numba) for every user of the
    generic checks, the tabletop world among them.
    """
    from pmp_schema.network.contributions import Contribution
    from pmp_schema.network.links import Stiffness
    from pmp_schema.network.settings import RelaxationSettings
    from pmp_schema.robots.body import Body
    from pmp_schema.robots.tools import Tool

    return SimpleNamespace(Contribution=Contribution, RelaxationSettings=RelaxationSettings, Body=Body, Tool=Tool,
                           Stiffness=Stiffness)


def finite_vector(value: object, n: int, what: str, *, error: type[PmpError] = InvalidParameterError) -> np.ndarray:
    """``value`` as a float array of shape (n,), or ``error`` naming ``what`` and the bad value."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise error(f"{what} must be {n} finite numbers, got {value!r}") from None
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise error(f"{what} must be {n} finite numbers, got {value!r}")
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


def configuration(body: object, q: object, what: str = "q") -> np.ndarray:
    """A joint configuration of ``body``: a finite float vector of size nq inside the joint limits.

    Raises:
        InvalidConfigurationError: not numbers, the wrong size, not finite or outside the limits.

    """
    try:
        arr = np.asarray(q, dtype=float)
    except (TypeError, ValueError):
        raise InvalidConfigurationError(f"{what} must be {body.nq} joint values, got {q!r}") from None
    if arr.shape != (body.nq,):
        raise InvalidConfigurationError(f"{what} must have shape ({body.nq},), got {arr.shape}: {q!r}")
    try:
        return body.check_configuration(arr)
    except InvalidConfigurationError as exc:  # the body's message says "q"
        raise InvalidConfigurationError(f"{what}: {exc}") from None


def frames(model: object, frame_names: Sequence[str], what: str) -> None:
    """Every name is a frame of the Pinocchio ``model`` (Pinocchio's getFrameId does not check).

    Raises:
        UnknownFrameError: naming the first unknown frame and the closest known ones.

    """
    for name in frame_names:
        if not isinstance(name, str) or not model.existFrame(name):
            err = UnknownFrameError(name, [f.name for f in model.frames])
            err.args = (f"{err.args[0]} (in {what} {tuple(frame_names)!r})",)
            raise err


def driven(body: object, effectors: Sequence[str]) -> None:
    """Every effector is moved by some joint of ``body``.

    A frame whose parent is the universe (its chain locked, like the feet of the iCub's upper body),
    or one on the axis of the only joint that carries it, has a zero Jacobian: a goal on it would pull
    without moving anything and its force would grow without bound (to 1e5 N and more).

    Raises:
        InvalidConfigurationError: the body has no moving joint at all.
        UndrivenEffectorError: naming the effector no joint moves.

    """
    import pinocchio as pin

    if body.nq == 0:
        raise InvalidConfigurationError(f"body {body.name!r} has no moving joint (all are locked)")
    model, data = body.model, body.model.createData()
    rng = np.random.default_rng(0)
    samples = [body.neutral(), *(body.random_configuration(rng) for _ in range(3))]
    moving = [f.name for f in model.frames if f.parentJoint > 0 and f.type == pin.FrameType.BODY][-3:]
    hint = f"; links the joints move include {', '.join(moving)}"
    for e in effectors:
        fid = body.frame_id(e)
        if model.frames[fid].parentJoint == 0:
            raise UndrivenEffectorError(
                f"effector {e!r} of body {body.name!r} is moved by no joint (its chain is locked or fixed){hint}")
        if all(np.abs(pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]).max() < 1e-9
               for q in samples):
            raise UndrivenEffectorError(
                f"effector {e!r} of body {body.name!r} does not move when its joints do (a zero Jacobian: it lies "
                f"on the axis of the joint that carries it){hint}")


def schema_arguments(
    body: object, effectors: object, admittance: object, posture_stiffness: object,
) -> tuple[tuple[str, ...], dict[str, float], float]:
    """The arguments of :class:`~pmp_schema.BodySchema`: effectors, admittance per group, posture stiffness.

    Raises:
        InvalidTypeError: ``body`` is not a Body, or an argument has the wrong type.
        UnknownFrameError: an effector is not a frame of the body.
        UndrivenEffectorError: an effector that no moving joint drives.
        InvalidParameterError: an admittance or stiffness out of range, or an unknown group.

    """
    if not isinstance(body, _types().Body):
        raise InvalidTypeError(f"body must be a pmp_schema.robots.Body, got {body!r}")
    effs = body.effectors if effectors is None else names(effectors, "effectors")
    if len(set(effs)) != len(effs):
        raise InvalidParameterError(f"effectors must be distinct, got {effs!r}")
    for e in effs:
        body.frame_id(e)  # an unknown name: the error lists the body's effector candidates
    driven(body, effs)
    if admittance is not None and not isinstance(admittance, Mapping):
        raise InvalidTypeError(f"admittance must be a mapping joint group -> rad/(s N m), got {admittance!r}")
    adm = dict(admittance or {})
    unknown = [g for g in adm if g not in body.groups]
    if unknown:
        raise InvalidParameterError(f"admittance names unknown joint groups {unknown}; groups: {list(body.groups)}")
    adm = {g: real(a, f"admittance of {g!r}", low=0.0, open_low=True, unit="rad/(s N m)") for g, a in adm.items()}
    k = real(posture_stiffness, "posture_stiffness", low=0.0, unit="N m/rad")
    return tuple(effs), adm, k


def duration(value: object, what: str = "duration") -> float:
    """A movement time (s) in [MIN_DURATION, MAX_DURATION]."""
    v = real(value, what, low=0.0, open_low=True, high=MAX_DURATION, unit="s")
    if v < MIN_DURATION:
        raise InvalidParameterError(f"{what} must be >= {MIN_DURATION:g} s, got {value!r}")
    return v


def settings(value: object) -> object:
    """Relaxation settings whose sample and iteration counts stay within the limits (or None)."""
    if value is None:
        return None
    if not isinstance(value, _types().RelaxationSettings):
        raise InvalidTypeError(f"settings must be a RelaxationSettings, got {value!r}")
    integer(value.steps, "settings.steps", low=1, high=MAX_SAMPLES)
    real(value.alpha, "settings.alpha", low=0.0, open_low=True)
    real(value.nonlinearity, "settings.nonlinearity", low=0.0)
    if not isinstance(value.stiffness, _types().Stiffness):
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
        if not isinstance(f, _types().Contribution):
            raise InvalidTypeError(f"fields must be force fields (pmp.fields), got {f!r}")
    return tuple(value)


def _inside(body: object, q: object) -> bool:
    """A fast yes for the common case: a float array of the right size, finite and inside the limits."""
    if not (isinstance(q, np.ndarray) and q.dtype == float and q.shape == (body.nq,)):
        return False
    return bool(((q >= body.lower - 1e-9) & (q <= body.upper + 1e-9)).all())  # NaN compares False


def relax_arguments(schema: object, *, q0: object, duration_s: object, fields: object, settings_: object,
                    retries: object = 0) -> None:
    """Every argument a reach or a follow shares, checked against the schema's body and effectors."""
    duration(duration_s)
    body = schema.body
    if q0 is not None and not _inside(body, q0):  # the full check only to name what is wrong
        configuration(body, q0, "q0")
    torque_fields(fields)
    settings(settings_)
    integer(retries, "retries", low=0, high=MAX_RETRIES)


def follow_samples(duration_s: float, settings_: object) -> None:
    """Refuse a follow whose default grid (one sample per 10 ms) would exceed MAX_SAMPLES."""
    if settings_ is None and duration_s / 0.01 > MAX_SAMPLES:
        raise LimitExceededError(
            f"follow(duration={duration_s:g}) would take {duration_s / 0.01:.3g} samples at 10 ms; the limit is "
            f"{MAX_SAMPLES} ({MAX_SAMPLES * 0.01:g} s): pass settings=RelaxationSettings(steps=...) for fewer")


def tool_arguments(effector: object, item: object, grip: object) -> None:
    """The arguments of :meth:`BodySchema.attach_tool`: an effector name, a Tool, a placement or None."""
    import pinocchio as pin

    if not isinstance(effector, str):
        raise InvalidTypeError(f"effector must be a frame name, got {effector!r}")
    if not isinstance(item, _types().Tool):
        raise InvalidTypeError(f"item must be a Tool (pmp.robots.tool(name)), got {item!r}")
    if grip is not None and not isinstance(grip, pin.SE3):
        raise InvalidTypeError(f"grip must be a pinocchio.SE3 placement or None, got {grip!r}")


def file_path(value: object, what: str) -> Path:
    """A path given as a string or a PathLike (not a number, not empty)."""
    if not isinstance(value, str | os.PathLike) or not str(value).strip():
        raise InvalidTypeError(f"{what} path must be a file name, got {value!r}")
    return Path(value)


def loader_arguments(model: object, *, locked: object, home: object, effectors: object, groups: object) -> None:
    """The arguments of :func:`~pmp_schema.robots.from_urdf`, against the full model.

    Args:
        model: the Pinocchio model of the whole URDF (nothing locked).
        locked: joint -> value (rad or m), or joint names.
        home: joint -> value, or None.
        effectors: frame names.
        groups: group name -> joint names, or None.

    Raises:
        InvalidTypeError: a bare string where names go, or values that are not numbers.
        UnknownJointError: a name the URDF lacks.
        InvalidConfigurationError: a locked value that is not finite or outside the joint's limits.

    """
    names(effectors, "effectors", allow_empty=True)
    if groups is not None:
        if not isinstance(groups, Mapping):
            raise InvalidTypeError(f"groups must be a mapping group -> joint names, got {groups!r}")
        for g, joints in groups.items():
            names(joints, f"joints of group {g!r}")
    if isinstance(locked, Mapping):
        values = dict(locked)
        names(list(values), "locked", allow_empty=True)
    else:
        values = dict.fromkeys(names(locked, "locked", allow_empty=True))
    if home is not None and not isinstance(home, Mapping):
        raise InvalidTypeError(f"home must be a mapping joint -> value, got {home!r}")
    joints = list(model.names)[1:]
    for what, mapping in (("locked", values), ("home", dict(home or {}))):
        for joint, value in mapping.items():
            if not isinstance(joint, str) or joint not in joints:
                raise UnknownJointError(joint, joints)
            if value is None and what == "locked":
                continue
            v = real(value, f"{what} value of {joint!r}", unit="rad or m")
            jm = model.joints[model.getJointId(joint)]
            if what == "locked" and jm.nq == 1:
                lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
                if not lo - 1e-9 <= v <= hi + 1e-9:
                    raise InvalidConfigurationError(
                        f"locked value of {joint!r} = {v:.6g} is outside its limits [{lo:.6g}, {hi:.6g}]")
