"""A meshcat page of a reachability map: the reached points as a coloured cloud around the body."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pmp_schema.errors import InvalidParameterError
from pmp_schema.files import output_file
from pmp_schema.network.rollout import Rollout
from pmp_schema.robots.body import Body

if TYPE_CHECKING:
    from pmp_schema.maps.reachability_map import ReachabilityMap

def _still(body: Body, q: np.ndarray, effectors: tuple[str, ...]) -> Rollout:
    """A rollout that holds the body at q: the page shows the body where every reach of the map starts."""
    x = {e: np.tile(body.frame_position(q, e), (2, 1)) for e in effectors}
    zeros = np.zeros((2, body.nq))
    return Rollout(t=np.array([0.0, 0.1]), q=np.tile(q, (2, 1)), x=x, tau=zeros, tau_intrinsic=zeros,
                   force={e: np.zeros((2, 3)) for e in effectors}, target=x, error=dict.fromkeys(effectors, 0.0),
                   reached=True, q_final=q.copy(), joint_names=body.joint_names)


def map_page(m: ReachabilityMap, body: Body, path: str | Path, *, max_points: int = 200_000) -> Path:
    """Write a self-contained meshcat page: the body at the maps' start posture and the reached points.

    The reached grid points are one point cloud coloured by manipulability (viridis: dark low,
    yellow high); unreached points are not drawn. Beyond ``max_points`` reached points an evenly
    strided subset is drawn, so that the page stays light.

    Returns:
        The path written.

    Raises:
        InvalidParameterError: the body lacks an effector of the map, or ``max_points`` < 1.
        MissingPathError: the folder of ``path`` does not exist.

    """
    from matplotlib import colormaps

    from pmp_schema.viz import Marker, animate

    out = output_file(path, "the page")  # before any work
    if not isinstance(max_points, int) or max_points < 1:
        raise InvalidParameterError(f"max_points must be a positive integer, got {max_points!r}")
    missing = [e for e in m.effectors if not body.model.existFrame(e)]
    if missing:
        raise InvalidParameterError(f"body {body.name!r} has no effector {missing} of this map: pass the body the "
                                    "map was made with (tools attached)")
    idx = np.flatnonzero(m.reached)
    idx = idx[:: max(1, int(np.ceil(len(idx) / max_points)))]
    value = m.manipulability[idx]
    span = float(value.max() - value.min()) if len(idx) else 0.0
    level = (value - value.min()) / span if span > 0 else np.full(len(idx), 0.5)
    colors = colormaps["viridis"](level)[:, :3] if len(idx) else np.zeros((0, 3))
    points = m.points
    # two tiny corner markers make the page frame the whole grid, not only the body
    corners = [Marker("sphere", c, radius=0.2 * m.grid.resolution, color=(0.5, 0.5, 0.5), label=f"map_corner_{i}")
               for i, c in enumerate((points.min(axis=0), points.max(axis=0)))]
    q = body.check_configuration(np.asarray(m.meta.get("q0", body.neutral()), dtype=float))
    animate(body, [_still(body, q, m.effectors)], path=out, markers=corners,
            title=f"{m.summary()} (colour: manipulability)",
            clouds={"reachability_map": (points[idx], colors, 0.4 * m.grid.resolution)})
    return out
