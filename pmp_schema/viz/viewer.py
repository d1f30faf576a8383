"""A live view on meshcat's own server: show a body, play rollouts, show objects and maps, write a page.

    viewer = pmp.viz.Viewer()           # starts meshcat's server; open viewer.url() in a browser
    viewer.show(body)                   # the body at rest
    viewer.play(rollout)                # the page's animation, live, of the body shown
    viewer.page("reach.html")           # the same scene as a self-contained page

In Jupyter, a ``Viewer`` as a cell's last expression shows the view inline (meshcat's iframe).
"""

from __future__ import annotations

import subprocess
import warnings
import weakref
from collections.abc import Collection, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import meshcat
import meshcat.animation as ma
import meshcat.geometry as mg
import numpy as np

from pmp_schema.checks import real
from pmp_schema.errors import InvalidParameterError
from pmp_schema.network.rollout import Rollout
from pmp_schema.robots.body import Body
from pmp_schema.viz import hud, meshcat_connection, page_scene, rollout_scene
from pmp_schema.viz.body_meshes import PartPoser, visual_parts
from pmp_schema.viz.markers import Marker, world_markers
from pmp_schema.viz.meshcat_page import animate, listed_rollouts, page_title

if TYPE_CHECKING:
    import matplotlib.colors

    from pmp_schema.world import Tabletop


#: How long a meshcat server at a given address may take to answer (s).
CONNECT_TIMEOUT = 5.0
#: How long a meshcat server this starts may take to say its address (s): a Python process starting.
START_TIMEOUT = 60.0


def _stop_server(proc: subprocess.Popen | None) -> None:
    """Stop a meshcat server this package started (at close, or when the interpreter exits)."""
    if proc is not None and proc.poll() is None:
        proc.kill()
        proc.wait()


class Viewer:
    """A meshcat visualizer on its own server (a subprocess; localhost, no network needed).

    The server this starts stops with :meth:`close`, when the viewer is garbage-collected, or when
    the interpreter exits or dies, whichever comes first (see :mod:`~pmp_schema.viz.meshcat_connection`).

    Args:
        zmq_url: connect to a meshcat server already running there (``tcp://host:port``) instead of
            starting one.
        timeout: how long that server may take to answer (s).

    Raises:
        ServerConnectionError: no meshcat server answers at ``zmq_url`` within ``timeout``.
        InvalidParameterError: ``zmq_url`` is not a ``tcp://host:port`` address.

    """

    def __init__(self, *, zmq_url: str | None = None, timeout: float = CONNECT_TIMEOUT) -> None:
        timeout = real(timeout, "timeout", low=0.0, open_low=True, high=600.0, unit="s")
        server = None
        if zmq_url is None:
            server, zmq_url = meshcat_connection.start_server(timeout=START_TIMEOUT)
        self._stop = weakref.finalize(self, _stop_server, server)
        try:
            meshcat_connection.check_answers(zmq_url, timeout=timeout)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DeprecationWarning)
                self.visualizer = meshcat.Visualizer(zmq_url=zmq_url)
        except BaseException:
            self._stop()
            raise
        meshcat_connection.bound_replies(self.visualizer.window, timeout=timeout)
        #: the meshcat server this viewer started, or None for one it joined
        self.server: subprocess.Popen | None = server
        self._last: dict[str, Any] | None = None
        self._body: Body | None = None

    def url(self) -> str:
        """The address a browser opens to see the view."""
        return self.visualizer.url()

    def clear(self) -> None:
        """Remove everything drawn, the title and the legend (the camera and the grid stay)."""
        self.visualizer["pmp"].delete()
        hud.clear(self.visualizer)

    def show(self, body: Body, q: Sequence[float] | None = None) -> None:
        """Draw ``body`` alone at configuration ``q`` (rad or m; its default posture if ``None``).

        The body is the one :meth:`play` moves from then on.
        """
        self.clear()
        self._body = body
        vis = self.visualizer["pmp"]["robot"]
        parts = visual_parts(body)
        page_scene.draw_body(vis, parts, opacity=1.0)
        poser = PartPoser(body, parts)
        rest = body.neutral() if q is None else body.check_configuration(q)
        for name, pose in poser.poses(rest).items():
            vis[page_scene.safe(name)].set_transform(pose)
        # Framed as a page frames it, from the side its effectors are on.
        hands = np.array([body.frame_position(rest, e) for e in body.effectors]).reshape(-1, 3)
        rollout_scene.frame(self.visualizer["pmp"], parts, poser, rest, points=[hands],
                            front=rollout_scene.front_of(hands))

    def play(self, rollouts: Rollout | Sequence[Rollout], *, body: Body | None = None, world: Tabletop | None = None,
             markers: Sequence[Marker] = (), ghost: Collection[int] | None = None,
             object_tracks: Mapping[str, tuple[Sequence[float], Sequence[Sequence[float]]]] | None = None,
             fps: float = 30.0, pause: float = 0.5, title: str | None = None) -> page_scene.SceneKey:
        """Draw and play rollouts one after the other, as :func:`~pmp_schema.viz.animate` writes them.

        Args:
            rollouts: one rollout or several, in playing order.
            body: the body they moved; the one last shown if ``None`` (and it is shown from then on).
            world: as :func:`~pmp_schema.viz.animate`; so are the other arguments.
            markers: extra shapes.
            ghost: indices of the virtual actions.
            object_tracks: label -> (page times (s), positions (N x 3, m)).
            fps: keyframes per second.
            pause: still time between rollouts (s).
            title: the title shown over the view and on the page :meth:`page` writes.

        Returns:
            What is shown: the legend's entries (also shown over the view) and the labelled objects.

        Raises:
            InvalidParameterError: no body was given or shown, or as :func:`~pmp_schema.viz.animate`.

        """
        body = body or self._body
        if body is None:
            raise InvalidParameterError("play needs a body: show(body) first or pass body=")
        self._body = body
        rollouts = [rollouts] if isinstance(rollouts, Rollout) else listed_rollouts(rollouts)
        self.clear()
        vis = self.visualizer["pmp"]
        drawn = rollout_scene.draw(vis, body, rollouts, world=world, markers=markers, ghost=ghost or (),
                                   object_tracks=object_tracks, fps=fps, pause=pause)
        vis.set_animation(drawn.animation, play=True, repetitions=1)
        hud.show(self.visualizer, title=page_title(body, rollouts, title), legend=drawn.key.legend)
        self._last = dict(body=body, rollouts=rollouts, world=world, markers=markers, ghost=ghost,
                          object_tracks=object_tracks, fps=fps, pause=pause, title=title)
        return drawn.key

    def show_world(self, world: Tabletop) -> None:
        """Draw a tabletop's table and objects at their current positions (added to what is shown)."""
        shapes = page_scene.distinct_colors(world_markers(world))
        page_scene.draw_shapes(self.visualizer["pmp"]["scene"], ma.Animation(), shapes, {}, 30.0,
                               page_scene.SceneKey())

    def show_map(self, points: np.ndarray, values: np.ndarray, *, name: str = "map", cmap: str = "viridis",
                 vmin: float | None = None, vmax: float | None = None,
                 size: float = 0.01) -> matplotlib.colors.Normalize:
        """Draw a map: points (N x 3, m) coloured by their values (N,), e.g. a reachability map's residuals.

        Returns:
            The normalisation of values to colours (its vmin and vmax), to label a colour bar.

        Raises:
            InvalidParameterError: shapes that do not match or non-finite points.

        """
        import matplotlib

        p = np.asarray(points, dtype=float)
        v = np.asarray(values, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3 or v.shape != (len(p),) or not np.all(np.isfinite(p)):
            raise InvalidParameterError(f"a map needs finite points (N, 3) and values (N,), "
                                        f"got {p.shape} and {v.shape}")
        norm = matplotlib.colors.Normalize(vmin=np.nanmin(v) if vmin is None else vmin,
                                           vmax=np.nanmax(v) if vmax is None else vmax)
        colors = matplotlib.colormaps[cmap](norm(v))[:, :3]
        self.visualizer["pmp"]["maps"][page_scene.safe(name)].set_object(
            mg.PointCloud(p.T.astype(np.float32), colors.T.astype(np.float32), size=size))
        return norm

    def page(self, path: str | Path, **kwargs: Any) -> str:
        """Write the last :meth:`play` as a self-contained page (keywords override its arguments).

        Raises:
            InvalidParameterError: nothing was played yet.

        """
        if self._last is None:
            raise InvalidParameterError("nothing to write: call play() first")
        args = {**self._last, **kwargs}
        return animate(args.pop("body"), args.pop("rollouts"), path=path, **args)

    def close(self) -> None:
        """Stop the server this viewer started (a viewer connected to another server leaves it running)."""
        self._stop()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _repr_html_(self) -> str:
        return self.visualizer.jupyter_cell()._repr_html_()
