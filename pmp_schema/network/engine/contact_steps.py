"""The implicit step with the volume's hard rows, as inequalities: both loops of the engine take it.

A contact row holds a pair (or a sphere and a shape) on its clearance: the step moves C dq = d, with
d the gap to the clearance. That is an inequality, C dq >= d, taken as an equality only while it
pushes: a row whose multiplier pulls the pair together (the rest of the step would move it apart
anyway) is dropped, and the step solved again without it, so that pairs on their clearance at the
start are free to leave it (held as equalities, the iCub's forearms at its chest locked the arms).
Rows come only for the pairs the free step (without them) would bring inside their clearance
(:func:`~pmp_schema.network.engine.volume_forces.rows_into`).
"""

from __future__ import annotations

import numpy as np

from pmp_schema.jit import kernel
from pmp_schema.network.engine import volume_forces
from pmp_schema.network.engine.kernels import robust_step_into, workspace

#: Solves at most per step while rows pulling the pair together are dropped.
DROPS = 4


@kernel(inline=True)
def _view(ws: tuple, r: int) -> tuple:  # pragma: no cover
    """The first r rows of a step workspace (:func:`~pmp_schema.network.engine.kernels.workspace`)."""
    return (ws[0][:r], ws[1][:r, :r], ws[2][:r], ws[3][:r, :r], ws[4][:r], ws[5][:r], ws[6], ws[7], ws[8], ws[9],
            ws[10], ws[11][:r])


@kernel
def hard_step_into(jac: np.ndarray, joints: np.ndarray, c1: float, c2: float, tasks: int, err: np.ndarray,
                   r: int, h: float, tau: np.ndarray, q: np.ndarray, passes: int, stops: bool, ws: tuple,
                   out: np.ndarray) -> None:  # pragma: no cover
    """The step with the first r rows of jac and err (``tasks`` task rows, then hard rows), into ``out``.

    The hard rows whose multiplier (the share G R of the step's solve) is negative are dropped,
    rows and right-hand sides compacted in place, and the step solved again: up to :data:`DROPS` times.
    """
    for _ in range(DROPS):
        robust_step_into(jac[:r], joints, c1, c2, tasks, err[:r], h, tau, q, passes, stops, _view(ws, r), out)
        force = ws[5]
        kept = tasks
        for i in range(tasks, r):
            if force[i] >= 0.0:
                if kept != i:
                    jac[kept, :] = jac[i]
                    err[kept] = err[i]
                kept += 1
        if kept == r:
            return
        r = kept
    robust_step_into(jac[:r], joints, c1, c2, tasks, err[:r], h, tau, q, passes, stops, _view(ws, r), out)


@kernel(inline=True)
def _leaves_range(joints: np.ndarray, new: np.ndarray, passes: int, stops: bool) -> bool:  # pragma: no cover
    """Whether the stops would act on the step to ``new``: a joint out of its range (``joints``' rows 3, 4).

    As :func:`~pmp_schema.network.engine.kernels.limited_step` reads them: the moving joints, and
    every joint when it has no passes (it clamps them all).
    """
    if not stops:
        return False
    for i in range(new.shape[0]):
        if (passes == 0 or joints[0, i] > 0.0) and (new[i] < joints[3, i] or new[i] > joints[4, i]):
            return True
    return False


@kernel
def volume_step_into(kin: tuple, volume: tuple, vw: tuple, jac: np.ndarray, joints: np.ndarray, c1: float,
                     c2: float, err: np.ndarray, h: float, tau: np.ndarray, q: np.ndarray, passes: int, stops: bool,
                     ws: tuple, hjac: np.ndarray, herr: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
    """One step: the pairs the free step would bring inside their clearance get hard rows, then the step with them.

    ``jac`` and ``err`` are the task rows; ``hjac``, ``herr`` and ``ws`` hold room for them and a
    row per group of volume items (a link pair, a link: one hard row each at most); ``vw`` is a volume workspace.
    """
    rows = jac.shape[0]
    if volume[3].shape[0] == 0:
        robust_step_into(jac, joints, c1, c2, rows, err, h, tau, q, passes, stops, _view(ws, rows), out)
        return
    robust_step_into(jac, joints, c1, c2, rows, err, h, tau, q, 0, False, _view(ws, rows), out)  # the free step
    dq = np.empty(q.shape[0])
    for c in range(q.shape[0]):
        dq[c] = out[c] - q[c]
    for i in range(rows):
        herr[i] = err[i]
        for c in range(q.shape[0]):
            hjac[i, c] = jac[i, c]
    hard = volume_forces.rows_into(kin, volume, q, dq, vw, hjac, herr, rows)
    if hard == 0 and not _leaves_range(joints, out, passes, stops):  # the step with stops: this one, bit for bit
        return
    hard_step_into(hjac, joints, c1, c2, rows, herr, rows + hard, h, tau, q, passes, stops, ws, out)


@kernel
def hard_step(jac: np.ndarray, joints: np.ndarray, c1: float, c2: float, tasks: int, err: np.ndarray, h: float,
              tau: np.ndarray, q: np.ndarray, passes: int, stops: bool) -> np.ndarray:  # pragma: no cover
    """:func:`hard_step_into` a new array, on copies of the rows: the step as the Python loop takes it."""
    out = np.empty(q.shape[0])
    hard_step_into(jac.copy(), joints, c1, c2, tasks, err.copy(), jac.shape[0], h, tau, q, passes, stops,
                   workspace(jac.shape[0], q.shape[0]), out)
    return out
