"""Goal-directed pushing as the paper's loop of Eqs. 4-5: a virtual trajectory and a predicted object path."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pmp_schema.actions import directions
from pmp_schema.errors import InvalidParameterError, InvalidTargetError

#: Attempted effector movement that counts as one unit force (m).
UNIT_PUSH = 0.05

#: Readings of Eq. 4 that :func:`plan_push` offers (see there).
EQ4 = ("linear", "paper")


@dataclass(frozen=True)
class PushPlan:
    """The result of one run of the Eqs. 4-5 loop.

    Attributes:
        virtual_trajectory: (N, 3) virtual targets VT (m), from the object's start position: where the
            effector's point of contact is driven, one row per iteration.
        predicted_path: (N, 3) predicted object positions X (m), from the start.
        direction_activity: (N - 1, 8) activity of the direction neurons at each iteration.
        mobility: P, the predicted displacement per unit force used by the plan (m per unit push).
        goal: the goal (3,) (m), at the start's height.
        converged: the predicted object ended within the tolerance of the goal.
        tolerance: the stopping distance (m).
        eq4: the reading of Eq. 4 the plan used ("linear" or "paper").

    """

    virtual_trajectory: np.ndarray
    predicted_path: np.ndarray
    direction_activity: np.ndarray
    mobility: float
    goal: np.ndarray
    converged: bool
    tolerance: float
    eq4: str = "linear"

    @property
    def iterations(self) -> int:
        """Number of iterations of the loop."""
        return int(self.direction_activity.shape[0])

    @property
    def virtual_length(self) -> float:
        """Length of the virtual trajectory (m)."""
        return float(np.linalg.norm(np.diff(self.virtual_trajectory, axis=0), axis=1).sum())

    @property
    def predicted_length(self) -> float:
        """Length of the predicted object path (m)."""
        return float(np.linalg.norm(np.diff(self.predicted_path, axis=0), axis=1).sum())

    @property
    def final_error(self) -> float:
        """Distance of the predicted object's end from the goal (m)."""
        return float(np.linalg.norm(self.predicted_path[-1, :2] - self.goal[:2]))

    def units(self) -> np.ndarray:
        """Cumulative attempted effector movement at each row of the virtual trajectory (unit forces)."""
        steps = np.linalg.norm(np.diff(self.virtual_trajectory, axis=0), axis=1)
        return np.concatenate([[0.0], np.cumsum(steps)]) / UNIT_PUSH


def as_point(value: object, *, z: float, what: str) -> np.ndarray:
    """A 2- or 3-vector (m) as a 3-vector; a 2-vector gets height ``z``.

    Raises:
        InvalidTargetError: not 2 or 3 finite numbers.

    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidTargetError(f"{what} must be 2 or 3 finite numbers (m), got {value!r}") from None
    if arr.shape not in ((2,), (3,)) or not np.all(np.isfinite(arr)):
        raise InvalidTargetError(f"{what} must be 2 or 3 finite numbers (m), got {value!r}")
    return arr.copy() if arr.shape == (3,) else np.array([arr[0], arr[1], z])


def plan_push(
    mobility: float,
    start: np.ndarray,
    goal: np.ndarray,
    *,
    step: float = 0.2,
    tolerance: float = 0.01,
    preferred: bool = False,
    allowed: Sequence[int] | None = None,
    max_iterations: int = 2000,
    eq4: str = "linear",
) -> PushPlan:
    """Iterate steps (b)-(e) of the paper: direction, mobility, virtual target, predicted object position.

    Each iteration applies ``step`` of a unit force and the object is predicted to advance by
    ``step * P`` along the heading h (Eq. 5, X += P (cos h, sin h)). Eq. 4 moves the virtual target:

    * ``eq4="paper"``: VT += (1/P) (cos h, sin h) as printed, with lengths in unit pushes (P / UNIT_PUSH),
      i.e. ``step * UNIT_PUSH**2 / P`` m per iteration. Under the linear response the mobility was
      learnt from (the object moves P per UNIT_PUSH of effector), this moves the object only
      ``step * UNIT_PUSH`` per iteration, not the ``step * P`` Eq. 5 predicts: the effort grows as 1/P,
      not as the response asks (a heavy box's target runs 1/P**2, not 1/P, ahead of the box).
    * ``eq4="linear"`` (default): VT += UNIT_PUSH (cos h, sin h) per unit force, the effector movement
      that by definition of P moves the object P, so the virtual trajectory is what the body must do
      for the predicted path of Eq. 5. Both give the paper's ordering: a ball's virtual trajectory
      shorter than its path, a cube's about equal, a heavy box's well past the goal.
    The last iteration is shortened so as not to carry the prediction past the goal. The direction is
    decoded from the distributed activity of the 8 direction neurons; with ``preferred`` the object is
    instead pushed along the preferred direction of the winning neuron, and then along its neighbour
    once the rest of the way lies along that one (the goal reached in at most two legs, each along a
    direction pushed during exploration, which a box's flat faces need).

    Args:
        mobility: P (m per unit push), > 0.
        start: the object's position (3,) (m); the virtual trajectory starts there too.
        goal: the goal (3,) (m); its height is ignored (pushing happens on the table plane).
        step: fraction of a unit force per iteration, in (0, 1].
        tolerance: stop when the predicted object is this close to the goal (m), > 0.
        preferred: push along the 8 preferred directions only (see above).
        allowed: with ``preferred``, the direction neurons that may be used (default: all 8).
        max_iterations: bound on the loop.
        eq4: "linear" or "paper", the reading of Eq. 4 (see above).

    Raises:
        InvalidParameterError: a non-positive mobility, step or tolerance, or an unknown ``eq4``.

    """
    if not (math.isfinite(mobility) and mobility > 0):
        raise InvalidParameterError(f"mobility must be a positive displacement (m), got {mobility!r}")
    if not 0 < step <= 1:
        raise InvalidParameterError(f"step must be a fraction of a unit force in (0, 1], got {step!r}")
    if not tolerance > 0:
        raise InvalidParameterError(f"tolerance must be a positive distance (m), got {tolerance!r}")
    if eq4 not in EQ4:
        raise InvalidParameterError(f"eq4 must be one of {EQ4}, got {eq4!r}")
    # effector movement per unit force (m): constant, or 1/P with lengths in unit pushes
    effort = UNIT_PUSH if eq4 == "linear" else UNIT_PUSH * UNIT_PUSH / mobility
    x = np.array(start, dtype=float)
    vt = x.copy()
    target = np.array([goal[0], goal[1], x[2]])
    xs, vts, acts = [x.copy()], [vt.copy()], []
    current: int | None = None
    while np.linalg.norm(target[:2] - x[:2]) > tolerance and len(acts) < max_iterations:
        a = directions.activity(directions.heading(target - x))
        if preferred:
            current, remaining = directions.leg(a, target - x, tolerance=tolerance, keep=current,
                                                allowed=allowed)
            u = directions.unit(float(directions.PREFERRED[current]))
        else:
            u = directions.unit(directions.decode(a))
            remaining = float(np.linalg.norm(target[:2] - x[:2]))
        f = min(step, remaining / mobility)
        vt = vt + f * effort * u  # Eq. 4
        x = x + f * mobility * u  # Eq. 5
        xs.append(x.copy())
        vts.append(vt.copy())
        acts.append(a)
    return PushPlan(
        virtual_trajectory=np.array(vts),
        predicted_path=np.array(xs),
        direction_activity=np.array(acts).reshape(-1, directions.N_DIRECTIONS),
        mobility=float(mobility),
        goal=target,
        converged=bool(np.linalg.norm(target[:2] - x[:2]) <= tolerance),
        tolerance=float(tolerance),
        eq4=eq4,
    )
