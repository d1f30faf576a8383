"""Clearing a path: which other object stands in a push's way, and where pushing it aside clears the way.

A push of one object towards another stops short of any third object (it must not collide with it, see
:data:`~pmp_schema.reasoning.imagine_push.STANDOFF`), and a push whose hand would come down on a third
object is not made (:meth:`~pmp_schema.reasoning.imagine_push.ImaginedPush.hand_blocker`). Such a
third object can itself be pushed, in the directions of the direction neurons around it that take it
out of the way soonest.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pmp_schema.actions import directions
from pmp_schema.reasoning.imagine import ImaginedWorld
from pmp_schema.reasoning.imagine_push import STANDOFF

#: Distances (m) tried for pushing an object aside, shortest first.
ASIDE = np.arange(0.04, 0.205, 0.02)
#: Directions kept per blocking object.
DIRECTIONS = 2


def _to_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Horizontal distance (m) of a point from the segment a-b."""
    d = b - a
    t = float(np.clip((p - a) @ d / max(float(d @ d), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * d)))


def blockers(obj: str, toward: np.ndarray, im: ImaginedWorld, keep: Sequence[str]) -> list[str]:
    """The objects other than ``keep`` within :data:`STANDOFF` of the way from ``obj`` to ``toward``."""
    a, b = im.position(obj)[:2], np.asarray(toward, dtype=float)[:2]
    return [n for n in im.positions if n not in keep and _to_segment(im.position(n)[:2], a, b) < STANDOFF]


def aside(blocker: str, way: tuple[np.ndarray, np.ndarray], im: ImaginedWorld, table: object,
          half: float) -> list[np.ndarray]:
    """Goals (x, y) (m) that take a blocker out of a way, along the direction neurons around it.

    Each of the 8 preferred directions is tried at the distances :data:`ASIDE`; the first point clear of
    the way (the segment ``way``, by :data:`STANDOFF`) and of every other object, on the table with
    ``half`` (m) to spare, is its goal; the :data:`DIRECTIONS` directions that need the shortest push
    are kept. The way is a pushed object's (its centre to where it goes) or a pushing hand's (where it
    comes down behind the object to where the object goes).
    """
    a, b = (np.asarray(p, dtype=float)[:2] for p in way)
    start = im.position(blocker)[:2]
    (x0, x1), (y0, y1) = table.x_range, table.y_range  # type: ignore[attr-defined]
    found: list[tuple[float, np.ndarray]] = []
    for angle in directions.PREFERRED:
        u = directions.unit(float(angle))[:2]
        for t in ASIDE:
            p = start + t * u
            if not (x0 + half <= p[0] <= x1 - half and y0 + half <= p[1] <= y1 - half):
                break
            others = (im.position(n)[:2] for n in im.positions if n != blocker)
            if _to_segment(p, a, b) >= STANDOFF and all(np.linalg.norm(p - o) >= STANDOFF for o in others):
                found.append((float(t), p))
                break
    found.sort(key=lambda f: f[0])
    return [p for _, p in found[:DIRECTIONS]]
