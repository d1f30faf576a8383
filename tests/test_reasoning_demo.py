"""The assembly demo writes its figure and page and says what happened."""

from pmp_schema.demos.assembly import run


def test_demo_writes_figure_and_page_and_reports_the_cost_of_thinking(tmp_path):
    lines = run(tmp_path)
    text = "\n".join(lines)
    assert "SUCCESS" in text
    assert "simulated actions in" in text and "execution" in text
    assert (tmp_path / "assembly_paths.png").stat().st_size > 10_000
    assert (tmp_path / "assembly.html").stat().st_size > 10_000
