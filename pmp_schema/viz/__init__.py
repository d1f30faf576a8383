"""Pictures of the body schema: meshcat pages (static HTML) of rollouts, a live viewer, matplotlib figures.

    page = pmp.viz.animate(body, [rollout], path="reach.html", markers=[pmp.viz.Marker("sphere", c, radius=0.04)])
    pmp.viz.plot_rollout(rollout, "reach.png")
    pmp.viz.browser.screenshot("reach.html", "reach_shot.png", fragment="t=end")
    viewer = pmp.viz.Viewer(); viewer.show(body); viewer.play(rollout); print(viewer.url())

Imports network, robots and world only (actions and concepts in the modules of their own figures).
"""

import warnings

with warnings.catch_warnings():
    # meshcat 0.3.2 imports its server (pages are written without one; Viewer starts it), which imports
    # pyzmq's deprecated ioloop; importing it here first keeps that warning out of every client.
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat  # noqa: F401

from pmp_schema.viz import browser  # noqa: E402
from pmp_schema.viz.figures import RolloutFigure, plot_paths, plot_rollout  # noqa: E402
from pmp_schema.viz.markers import MARKER_KINDS, Marker, obstacle_marker  # noqa: E402
from pmp_schema.viz.meshcat_page import animate  # noqa: E402
from pmp_schema.viz.timeline import sequence_starts  # noqa: E402
from pmp_schema.viz.viewer import Viewer  # noqa: E402

__all__ = ["MARKER_KINDS", "Marker", "RolloutFigure", "Viewer", "animate", "browser", "obstacle_marker",
           "plot_paths", "plot_rollout", "sequence_starts"]
