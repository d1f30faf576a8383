"""Pictures of the body schema: meshcat pages (static HTML) of rollouts and matplotlib figures.

    page = pmp.viz.animate(body, [rollout], path="reach.html", markers=[pmp.viz.Marker("sphere", c, radius=0.04)])
    pmp.viz.plot_rollout(rollout, "reach.png")
    pmp.viz.browser.screenshot("reach.html", "reach_shot.png", fragment="t=end")

Imports network, robots and world only.
"""

from pmp_schema.viz import browser
from pmp_schema.viz.figures import RolloutFigure, plot_paths, plot_rollout
from pmp_schema.viz.markers import MARKER_KINDS, Marker
from pmp_schema.viz.meshcat_page import animate
from pmp_schema.viz.timeline import sequence_starts

__all__ = ["MARKER_KINDS", "Marker", "RolloutFigure", "animate", "browser", "plot_paths", "plot_rollout",
           "sequence_starts"]
