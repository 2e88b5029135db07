"""``handsynth reproduce --quick``: every table, figure and comparison row is there."""

import pytest

from handsynth.cli import main
from handsynth.paper import paper_numbers

TABLES = ["table3", "table5", "best2pct_fully_actuated", "best2pct_under_actuated", "figure5", "comparison",
          "conclusions"]  # fmt: skip
FIGURES = ["fig5", "fig6_fa", "fig6_ua", "fig7", "fig8", "fig9", "fig10", "fig11", "fig12", "fig13"]


def _published_keys(obj, prefix=""):
    """Every number of paper-numbers.toml, as the report names it (``table3[0].fa``)."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _published_keys(v, f"{prefix}.{k}" if prefix else k)
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _published_keys(v, f"{prefix}[{i}]")
    else:
        yield prefix


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert main(["reproduce", "--out", str(out), "--quick"]) == 0
    return out


def test_every_table_and_figure_written(report):
    for name in TABLES:
        for ext in ("csv", "md"):
            assert (report / "tables" / f"{name}.{ext}").stat().st_size > 0
    for name in FIGURES:
        assert (report / "figures" / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
        assert (report / "figures" / f"{name}.pdf").read_bytes()[:4] == b"%PDF"
    html = (report / "report.html").read_text()
    md = (report / "report.md").read_text()
    for name in FIGURES:
        assert f"figures/{name}.png" in html and f"figures/{name}.png" in md


def test_a_comparison_row_for_every_published_number(report):
    md = (report / "report.md").read_text()
    keys = list(_published_keys(paper_numbers()))
    assert len(keys) > 100
    missing = [k for k in keys if f"| {k} |" not in md]
    assert not missing


def test_every_conclusion_has_a_verdict(report):
    md = (report / "report.md").read_text()
    section = md.split("## Conclusions of §6 against our data", 1)[1].split("##", 1)[0]
    rows = [ln for ln in section.splitlines() if ln.startswith("| ") and "verdict" not in ln]
    assert len(rows) == 7
    assert all(("| confirmed |" in r) or ("| not confirmed |" in r) for r in rows)


def test_plot_command(report, tmp_path, capsys):
    sweep = report / "sweeps" / "paper-table1-ua-quick"
    out = tmp_path / "c.png"
    assert main(["plot", str(sweep), "--x", "pr", "--y", "l", "--cols", "or", "--out", str(out)]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert main(["plot", str(sweep), "--kind", "polygon", "--out", str(tmp_path / "p.pdf")]) == 0
    assert main(["plot", str(sweep), "--x", "alpha", "--y", "l", "--out", str(out)]) == 2
    assert "takes a single value" in capsys.readouterr().err
