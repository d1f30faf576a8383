"""Every figure, as matplotlib laid it out: axis labels, labelled colour bars, legends that hide no data."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from test_viz_figures import _rollout

import pmp_schema as pmp
from pmp_schema.actions.planning import PushPlan
from pmp_schema.concepts import ConceptNetwork, Percept
from pmp_schema.viz.concept_figures import plot_map_activity, plot_retroactivation
from pmp_schema.viz.push_figures import plot_push_plans


@pytest.fixture
def saved(monkeypatch):
    """The figures saved while the test runs (their layout as drawn)."""
    figures: list[Figure] = []
    original = Figure.savefig

    def record(self, *args, **kwargs):
        figures.append(self)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", record)
    return figures


def _data_points(ax) -> np.ndarray:
    """Display coordinates of every plotted vertex of an axes (lines and scatter points)."""
    pts = [ax.transData.transform(np.column_stack(line.get_data())) for line in ax.lines if len(line.get_xdata())]
    pts += [ax.transData.transform(c.get_offsets()) for c in ax.collections if len(c.get_offsets())]
    return np.vstack(pts) if pts else np.zeros((0, 2))


def _check(fig: Figure) -> None:
    canvas = FigureCanvasAgg(fig)  # pyplot's closed figures keep a bare canvas
    canvas.draw()
    renderer = canvas.get_renderer()
    colorbars = [ax for ax in fig.axes if getattr(ax, "_colorbar", None) is not None]
    data_axes = [ax for ax in fig.axes if ax not in colorbars]
    for cb in colorbars:
        assert cb.get_ylabel() or cb.get_xlabel(), "a colour bar without a label"
    points = np.vstack([_data_points(ax) for ax in data_axes])
    for ax in data_axes:
        xlabel = any(a.get_xlabel() for a in ax.get_shared_x_axes().get_siblings(ax))  # sharex: the bottom row's
        ylabel = any(a.get_ylabel() for a in ax.get_shared_y_axes().get_siblings(ax))
        if ax.images and not (xlabel and ylabel):  # maps: cells labelled by neuron index instead
            assert any(t.get_text() for t in ax.texts), f"map {ax.get_title()!r} has neither axis nor cell labels"
        elif not ax.images:
            assert xlabel and ylabel, f"{ax.get_title()!r} lacks axis labels"
    legends = [ax.get_legend() for ax in data_axes if ax.get_legend() is not None] + list(fig.legends)
    for legend in legends:
        box = legend.get_window_extent(renderer)
        x, y = points[:, 0], points[:, 1]
        inside = (x > box.x0) & (x < box.x1) & (y > box.y0) & (y < box.y1)
        first = legend.get_texts()[0].get_text()
        assert not inside.any(), f"a legend ({first!r}, ...) hides {int(inside.sum())} points"


def test_rollout_and_path_figures(tmp_path, saved):
    r = _rollout(joints=17)
    pmp.viz.plot_rollout(r, tmp_path / "r.png", title="a reach")
    wall = pmp.viz.Marker("sphere", (-0.25, 0.05, 0.05), radius=0.03, label="obstacle")
    pmp.viz.plot_paths([r, _rollout()], tmp_path / "p.png", ghost={0}, markers=[wall], labels=["imagined", "done"])
    assert len(saved) == 2
    for fig in saved:
        _check(fig)
    labels = [t.get_text() for t in saved[1].axes[0].get_legend().get_texts()]
    assert "obstacle" in labels and any("target" in t for t in labels)


def test_push_plan_figure(tmp_path, saved):
    n = 12
    vt = np.column_stack([np.linspace(-0.30, -0.45, n), np.full(n, 0.15), np.zeros(n)])
    plan = PushPlan(virtual_trajectory=vt, predicted_path=vt * [1.0, 1.0, 1.0] + [0.0, 0.005, 0.0],
                    direction_activity=np.random.default_rng(0).uniform(0, 1, (n - 1, 8)), mobility=0.05,
                    goal=np.array([-0.45, 0.15, 0.0]), converged=True, tolerance=0.01)
    plot_push_plans({"cube": plan, "ball": plan}, tmp_path / "push.png", executed={"cube": vt}, title="pushes")
    (fig,) = saved
    _check(fig)


def test_concept_figures(tmp_path, saved):
    cn = ConceptNetwork(seed=0)
    for words, colour in (("red cube", (1, 0, 0)), ("blue ball", (0, 0, 1))):
        cn.teach(Percept(color=colour, shape=words.split()[1], size=(0.05, 1.0, 0.0)), words)
    s = cn.imagine("red cube")
    plot_map_activity(s, tmp_path / "maps.png", title="red cube")
    plot_retroactivation(s, tmp_path / "retro.png", title="retro")
    for fig in saved:
        _check(fig)
    texts = [t.get_text() for ax in saved[0].axes for t in ax.texts]
    assert "0" in texts and any("red" in t for t in texts)


def test_assembly_figure(tmp_path, saved):
    from types import SimpleNamespace

    from pmp_schema.viz.assembly_figures import plot_assembly

    def line(a, b, n=10):
        return np.linspace(a, b, n)

    hole, face = np.array([-0.28, -0.14, -0.10]), np.array([-0.25, 0.15, -0.12])
    virtual = [SimpleNamespace(effector="r_hand", feasible=True, path=line(face + [0, 0, 0.1], face),
                               predicted_path=np.zeros((0, 3))),
               SimpleNamespace(effector="r_hand", feasible=False, path=line(face, hole + [0, 0.13, 0]),
                               predicted_path=np.zeros((0, 3))),
               SimpleNamespace(effector="l_hand", feasible=True, path=line([-0.3, -0.35, -0.1], hole),
                               predicted_path=line([-0.28, -0.28, -0.1], hole)),
               SimpleNamespace(effector="r_hand", feasible=True, path=line(face, hole),
                               predicted_path=np.zeros((0, 3)))]
    real = [SimpleNamespace(commanded=va.path) for va in virtual if va.feasible]
    outcome = SimpleNamespace(virtual_actions=virtual, real_actions=real)
    plot_assembly(outcome, tmp_path / "a.png", start={"face": face, "body": hole + [0, -0.14, 0]},
                  end={"face": hole, "body": hole}, title="assembly")
    (fig,) = saved
    _check(fig)
    numbers = [t.get_text() for t in fig.axes[0].texts]
    assert "2" in numbers and "1" in numbers
    assert "4" in " ".join(numbers)  # actions 3 and 4 end at the hole: one label "3, 4"
    keys = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "object before acting" in keys and "predicted body path (pushing network)" in keys
