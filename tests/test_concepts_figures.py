from pmp_schema.concepts import ConceptNetwork, Percept
from pmp_schema.demos.naming import run
from pmp_schema.viz.concept_figures import plot_map_activity, plot_retroactivation


def test_figures_are_written(tmp_path):
    cn = ConceptNetwork()
    cn.teach(Percept(color=(1, 0, 0), shape="cube", size=(0.05, 1.0, 0.0)), "red cube")
    s = cn.imagine("red cube")
    a = plot_map_activity(s, tmp_path / "maps.png", title="red cube")
    b = plot_retroactivation(s, tmp_path / "retro.png")
    assert a.stat().st_size > 5000 and b.stat().st_size > 5000


def test_naming_demo_runs_every_case(tmp_path):
    lines = run(tmp_path, seed=0)
    text = "\n".join(lines)
    assert "partial cue red -> words ['red'], shape winner None" in text
    assert "resonant=True" in text
    assert "green container in view: goal not present (mismatch in color" in text
    assert "red container in view: goal present" in text
    assert "sigma" in text
    assert len(list(tmp_path.glob("*.png"))) >= 12
