"""``handsynth reproduce --quick``: every table, figure and comparison row is there."""

import pytest

from handsynth.cli import main
from handsynth.hands import handfile
from handsynth.report.paper import paper_numbers

TABLES = ["holding", "table3", "table5", "best2pct_fully_actuated", "best2pct_under_actuated", "figure5", "comparison",
          "conclusions", "commercial", "published", "sensitivity", "sensitivity_per_design", "contact_angle_scan",
          "contact_angle_fit", "reach", "reach_ranking", "pads", "pads_reach", "objects"]  # fmt: skip
FIGURES = [
    "fig5",
    "fig6_fa",
    "fig6_ua",
    "fig7",
    "fig8",
    "fig9",
    "fig10",
    "fig11",
    "fig12",
    "fig13",
    "fig_commercial",
    "fig_holding",
]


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
    md = (report / "tables" / "comparison.md").read_text()
    keys = list(_published_keys(paper_numbers()))
    assert len(keys) > 100
    missing = [k for k in keys if f"| {k} |" not in md]
    assert not missing


def test_the_report_compares_each_published_design_once_and_no_input_with_itself(report):
    import pandas as pd

    md = (report / "report.md").read_text()
    assert "design parameter (input)" not in md  # the long table lives in tables/comparison.csv
    df = pd.read_csv(report / "tables" / "published.csv")
    num = paper_numbers()
    published = [(r["fa"], r["ua"]) for r in num["table3"]] + [(r["fa"], r["ua"]) for r in num["table5"]]
    published.append((num["symmetric"]["fa"], num["symmetric"]["ua"]))
    assert list(zip(df["FA paper"], df["UA paper"], strict=True)) == published
    assert (df["FA diff"] - (df["FA ours"] / df["FA paper"] - 1)).abs().max() < 1e-12
    assert (df["UA diff"] - (df["UA ours"] / df["UA paper"] - 1)).abs().max() < 1e-12
    t3 = df[df.design.str.startswith("table3")]
    assert list(t3["best Tr paper"]) == [r["tr"] for r in num["table3"]]
    assert t3["best Tr ours"].between(0.6, 1.2).all()
    html = (report / "report.html").read_text()
    assert '<iframe src="figures/fig13_interactive.html"' in html
    assert (report / "figures" / "fig13_interactive.html").stat().st_size > 1_000_000


def test_sensitivity_moves_the_counts_the_way_the_model_says(report):
    import pandas as pd

    per = pd.read_csv(report / "tables" / "sensitivity_per_design.csv")
    by = {d: g.set_index("design") for d, g in per.groupby("detail")}
    ours = by["our reading (docs/model.md)"]
    assert (ours[["FA change", "UA change"]] == 0).all().all()
    # A pose passes the contact test when its angle is at least the limit: a lower limit admits
    # a superset of poses, a higher one a subset.
    assert (by["contact-angle limit −1°"]["FA"] >= ours["FA"]).all()
    assert (by["contact-angle limit +1°"]["FA"] <= ours["FA"]).all()
    # Friction enters the under-actuated test only, and a wider cone holds more.
    assert (by["friction μ +0.1"]["FA"] == ours["FA"]).all() and (by["friction μ −0.1"]["FA"] == ours["FA"]).all()
    assert (by["friction μ +0.1"]["UA"] >= ours["UA"]).all() and (by["friction μ −0.1"]["UA"] <= ours["UA"]).all()
    scan = pd.read_csv(report / "tables" / "contact_angle_scan.csv")
    fit = pd.read_csv(report / "tables" / "contact_angle_fit.csv")
    best = scan.loc[scan.rms.idxmin(), "angle_deg"]
    assert f"ours at {best:g}°" in fit.columns
    assert scan.rms.min() <= float(scan.loc[(scan.angle_deg - 120).abs().idxmin(), "rms"])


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


# -- the §6 verdict logic on synthetic tables with known answers, both ways ------------------
def _world(true: bool):
    """Sweep tables built so that every conclusion of §6 holds (``true``) or none does."""
    import math
    from types import SimpleNamespace

    import numpy as np
    import pandas as pd

    rows = []
    g_ua, l_ua, t_ua, s = (1.0, 0.5, 0.9, 0.55) if true else (0.25, 0.3, 0.6, 0.15)
    g_fa, l_fa = (1.0, 0.4) if true else (0.25, 0.7)
    for o in (0.3, 0.6):
        for pr in np.arange(0.5, 2.51, 0.25):
            for l_ in np.round(np.arange(0.3, 0.71, 0.1), 2):
                fa = 100_000 - 40_000 * (pr - o - g_fa) ** 2 - 200_000 * (l_ - l_fa) ** 2
                for tr in np.round(np.arange(0.6, 1.21, 0.1), 2):
                    ua = s * 100_000 * math.exp(-((pr - o - g_ua) ** 2) / 0.1 - (l_ - l_ua) ** 2 / 0.05
                                                - (tr - t_ua) ** 2 / 0.05)  # fmt: skip
                    rows.append(dict(pr=pr, l=l_, alpha=math.pi / 3, beta=math.pi / 3, kr=4.0, tr=tr,
                                     fully_actuated=int(fa), under_actuated=int(min(ua, fa)),
                                     under_share=min(ua, fa) / fa, **{"or": o}))  # fmt: skip
    ua_df = pd.DataFrame(rows)
    step = math.pi / 30
    sym = []
    a_ua, b_ua = (math.pi / 3, math.pi / 3) if true else (0.7, 1.2)
    a_fa, b_fa = (1.2, 1.2) if true else (0.7, 1.4)
    for a in np.arange(math.pi / 6, math.pi / 2 + 1e-9, step):
        for b in np.arange(math.pi / 6, math.pi / 2 + 1e-9, step):
            fa = 90_000 - 20_000 * ((a - a_fa) ** 2 + (b - b_fa) ** 2)
            for tr in (0.8, 0.9):
                ua = 40_000 - 30_000 * ((a - a_ua) ** 2 + (b - b_ua) ** 2) - 1000 * (tr - 0.9) ** 2
                sym.append(dict(pr=1.5, l=0.45, alpha=a, beta=b, kr=7.0, tr=tr, fully_actuated=int(fa),
                                under_actuated=int(ua), under_share=ua / fa, **{"or": 0.5}))  # fmt: skip
    kr = np.array([4, 5, 6, 7, 8, 9, 10, 12, 15, 20, 30, 40, 50, 60, 70], dtype=float)
    stiff_ua = 50_000 * (1 - np.exp(-kr / 2)) if true else 30_000 + 300 * kr
    stiff = pd.DataFrame({"kr": kr, "under_actuated": stiff_ua.astype(int)})
    rng = np.random.default_rng(0)
    pos = rng.uniform(-1, 1, size=(2000, 3))
    radius = np.linalg.norm(pos - pos.mean(axis=0), axis=1)
    under = radius < np.median(radius) if true else radius > np.median(radius)
    hand = SimpleNamespace(
        grid=SimpleNamespace(positions=pos, n_orientations=1),
        kinematics=SimpleNamespace(pose_index=np.arange(2000), fully=np.ones(2000, dtype=bool)),
        under=under,
    )
    return {"paper-table1-ua": ua_df, "paper-symmetry": pd.DataFrame(sym), "paper-stiffness": stiff}, hand


@pytest.mark.parametrize("true", [True, False], ids=["all-hold", "none-holds"])
def test_verdicts_on_synthetic_tables(true):
    from handsynth.report.tables import _verdicts

    sweeps, hand = _world(true)
    verdicts = _verdicts(sweeps, hand)
    assert len(verdicts) == 7
    want = "confirmed" if true else "not confirmed"
    wrong = verdicts[verdicts.verdict != want]
    assert wrong.empty, wrong[["conclusion (§6)", "verdict", "our data"]].to_string()


def test_report_ours_column_equals_direct_evaluations(report):
    """The 'ours' column of every published design's counts, against a direct evaluation."""
    import pandas as pd

    from handsynth import PAPER_GRID, workspace
    from handsynth.report.paper import paper_cases

    cmp_ = pd.read_csv(report / "tables" / "comparison.csv").set_index("number")
    for case in paper_cases():
        table, _, idx = case.label.partition("[")
        prefix = f"{table}[{idx}" if idx else table
        res = workspace(case.design, case.params, PAPER_GRID, detail=False)
        assert int(cmp_.loc[f"{prefix}.fa", "ours"]) == res.fully_actuated, case.label
        assert int(cmp_.loc[f"{prefix}.ua", "ours"]) == res.under_actuated, case.label
        assert int(cmp_.loc[f"{prefix}.fa", "paper"]) == case.fa


def test_commercial_table_rows_hold_what_they_claim(monkeypatch):
    """Each row's 'nearest better' design, evaluated again directly, has at least twice the
    hand's under-actuated workspace, and no lattice point closer to the hand does; the
    optimum is the best of Table 1's grid."""
    import itertools
    import math
    from dataclasses import replace

    import handsynth as hs
    from handsynth.hands.handfile import load_hand
    from handsynth.report import commercial as cm

    monkeypatch.setattr(cm, "COMMERCIAL", ("yale-model-o",))
    monkeypatch.setattr(cm, "OBJECTS", (0.3,))
    grid = hs.get_grid("coarse")
    row = cm.commercial_table(grid).iloc[0]
    hf = load_hand("yale-model-o")
    hand = replace(hf.hand, Or=0.3)
    own = hs.ModelOptions(limits=hf.limits)  # the hand at its own ranges (the real distal 0..71 deg, item 33)
    assert hf.limits.theta3[1] - hf.limits.theta3[0] == pytest.approx(1.24)  # the file's distal 0..1.24 rad

    def ua(d, options=None):
        return hs.workspace(d, cm.PARAMS, grid, options, engine="numpy", detail=False).under_actuated

    assert row.UA == ua(hand, own)
    better = replace(hand, Pr=row["better Pr"], l=row["better l"])
    assert ua(better, own) == row["better UA"] >= max(2 * row.UA, grid.n_poses // 1000)
    radius = math.hypot((row["better Pr"] - hand.Pr) / cm.STEP, (row["better l"] - hand.l) / cm.STEP)
    for i, j in itertools.product(range(-3, 4), range(-3, 4)):
        if 0 < math.hypot(i, j) < radius - 1e-9:
            closer = replace(hand, Pr=round(hand.Pr + i * cm.STEP, 4), l=round(hand.l + j * cm.STEP, 4))
            assert ua(closer, own) < max(2 * row.UA, grid.n_poses // 1000)
    sizes = [ua(hs.HandDesign(Pr=float(p), l=float(q), Or=0.3)) for p in cm.OPTIMUM_PR for q in cm.OPTIMUM_L]
    assert row["optimum UA"] == max(sizes)


def test_the_holding_table_counts_what_the_stability_module_says(report):
    """The report's holding table against the module on one published design (an
    independent count from the kp* array), and its invariants on every row."""
    import numpy as np
    import pandas as pd

    import handsynth as hs
    from handsynth.report.paper import paper_cases

    df = pd.read_csv(report / "tables" / "holding.csv")
    free = [n for n in handfile.presets(variants=False) if not handfile.load_hand(n).coupled]  # a coupled one's static
    assert len(df) == 15 + len(free) and not df.design.str.endswith("-coupled").any()  # workspace is its free one's
    assert (df["stable"] <= df["held_kp50"]).all() and (df["held_kp50"] <= df["held_kp100"]).all()
    assert (df["held_kp100"] <= df["held_kp200"]).all() and (df["held_kp200"] <= df["under_actuated"]).all()
    case = next(c for c in paper_cases() if c.label == "symmetric")
    res = hs.workspace(case.design, case.params, grid=hs.get_grid("coarse"))
    k = res.stability().kp_star
    row = df[df.design == "paper symmetric"].iloc[0]
    assert row["under_actuated"] == res.under_actuated
    assert row["held_kp100"] == int((k < 100).sum()) and row["stable"] == int((k == 0).sum())
    assert row["kp_star_median"] == pytest.approx(float(np.median(k)))


def test_contour_and_polygon_figures_say_what_they_show():
    """Issue 21's reviewer: a 3 x 3 sample is drawn as its nine cells with their values (no
    diamonds interpolated between them), a finer one as contours with the samples marked; the
    axes name their parameter; a default title says what is reduced; polygon plots leave out a
    parameter every design shares and say it is fixed."""
    import itertools

    import numpy as np
    import pandas as pd
    from matplotlib.collections import QuadMesh

    from handsynth.report import figures

    rows = [dict(pr=p, l=l_, tr=t, under_actuated=1000 * p * l_ + 100 * t) for p, l_, t in
            itertools.product([1.0, 1.25, 1.5], [0.4, 0.5, 0.6], [0.8, 0.9])]  # fmt: skip
    fig = figures.contour_panels(pd.DataFrame(rows), "pr", "l", "under_actuated")
    ax = fig.axes[0]
    assert any(isinstance(c, QuadMesh) for c in ax.collections)
    assert len([t for t in ax.texts if t.get_text().replace(",", "").isdigit()]) == 9
    assert "palm diameter" in ax.get_xlabel() and "proximal link" in ax.get_ylabel()
    assert "the max over $T_r$" in fig._suptitle.get_text().replace("\n", " ")
    grid = itertools.product(np.linspace(1, 2, 6), np.linspace(0.3, 0.7, 6))
    fine = [dict(pr=p, l=l_, under_actuated=p * l_) for p, l_ in grid]
    fig = figures.contour_panels(pd.DataFrame(fine), "pr", "l", "under_actuated")
    assert not any(isinstance(c, QuadMesh) for c in fig.axes[0].collections)
    assert any(len(line.get_xdata()) == 36 for line in fig.axes[0].lines)  # the samples, marked
    poly = pd.DataFrame([dict(pr=p, l=0.5, **{"or": 0.3}, kr=4, tr=t, under_actuated=int(1e4 * p * t),
                              ua_centroid_x=0.01 * p, ua_centroid_z=0.4 + 0.1 * t)
                         for p, t in itertools.product([1.0, 1.5, 2.0], [0.8, 1.0])])  # fmt: skip
    fig = figures.polygon_figure(poly)
    labels = [t.get_text() for t in fig.axes[0].texts]
    assert not any(lbl.startswith("$O_r$") for lbl in labels) and any(lbl.startswith("$P_r$") for lbl in labels)
    assert "fixed:" in fig._suptitle.get_text() and "$O_r$ 0.3" in fig._suptitle.get_text()


def test_the_reach_section_matches_the_library(report, capsys):
    """The report's reachable workspaces are ``handsynth reach --hand NAME``'s and its held poses
    ``handsynth compare NAME --stability``'s, each hand at its file's own Kr and Tr (issue 29 item
    6: the Model O at its lab's 2.5 / 1.0); its common-transmission columns are
    :func:`handsynth.manipulate.reachable`'s at Kr 4, Tr 0.8; its verdict names the optimum (issue 22).
    A six-input hand's reach is without the grid's walls (``--method lattice``, issue 30): its cells
    inside the grid are at most the poses it holds there, and its first cells are checked by
    continuation."""
    import json

    import pandas as pd

    from handsynth import ModelOptions, get_grid
    from handsynth.hands.handfile import load_hand
    from handsynth.manipulate import reachable
    from handsynth.report.reach import COMMON_PARAMS, REACH_CHECK
    from handsynth.report.reproduce import QUICK_COVER

    from .conftest import run_cli

    df = pd.read_csv(report / "tables" / "reach.csv").set_index("design")
    holding = pd.read_csv(report / "tables" / "holding.csv").set_index("design")
    six = df[df.method == "lattice"]
    assert len(six) == 7 and (six.inside_grid <= six.held).all() and (six.inside_grid <= six.reached).all()
    assert (six.checked == f"{REACH_CHECK} / {REACH_CHECK}").any() and (df.method == "grid").sum() == 0
    for name in ("yale-model-o", "yale-model-o-coupled"):
        row = df.loc[f"preset {name}"]
        coupled = name.endswith("-coupled")
        how = (["--spacing", str(QUICK_COVER[0]), "--levels", str(QUICK_COVER[1])] if coupled
               else ["--method", "lattice", "--check", str(REACH_CHECK)])  # fmt: skip
        code, out, _ = run_cli(capsys, "reach", "--hand", name, "--grid", "coarse", *how, "--json")
        assert code == 0
        cli = json.loads(out)
        assert (row.kr, row.tr) == (cli["kr"], cli["tr"]) == (2.5, 1.0)  # the lab's design table
        assert row.reached == cli["reached"] and row.held == cli["valid"] and row.method == cli["method"]
        assert row.under_actuated == cli["under_actuated"]
        hf = load_hand(name)
        own = ModelOptions(limits=hf.limits) if hf.limits is not None else ModelOptions()  # its own ranges
        common = reachable(hf.hand, params=COMMON_PARAMS, actuation=hf.actuation, grid=get_grid("coarse"),
                           options=own,
                           spacing=QUICK_COVER[0], levels=QUICK_COVER[1], method="auto" if coupled else "lattice",
                           check=REACH_CHECK)  # fmt: skip
        assert row.reached_common == common.n and row.held_common == common.valid
        if coupled:  # the cover's convergence, as reach prints it
            last = cli["cover"]["levels"][-1]
            assert (
                row.method == "cover"
                and str(last["spacing"]) in row.cover
                and f"region changed {100 * (last['added'] + last['lost']):.1f} %" in row.cover
            )
        if not coupled:
            lat = cli["lattice"]
            assert row.inside_grid == lat["inside_base_grid"]
            assert row.checked == f"{lat['confirmed']} / {lat['checked']}"
    code, out, _ = run_cli(capsys, "compare", "yale-model-o", "--grid", "coarse", "--stability", "--json")
    assert code == 0
    (cmp,) = json.loads(out)
    assert cmp["held"] == df.loc["preset yale-model-o", "held"] == holding.loc["preset yale-model-o", "held_kp100"]
    assert cmp["under_actuated"] == holding.loc["preset yale-model-o", "under_actuated"]
    # the transmission matters: the coupled Model O's cover at its lab's 2.5 / 1.0 and at Kr 4, Tr 0.8
    assert df.loc["preset yale-model-o-coupled", "reached_common"] != df.loc["preset yale-model-o-coupled", "reached"]
    own = df[(df.kr == COMMON_PARAMS.Kr) & (df.tr == COMMON_PARAMS.Tr)]
    assert len(own) and (own.reached_common == own.reached).all()  # the optimum: its own is the common one
    assert df.loc["preset yale-model-o-coupled", "joint1"] == "coupled" and df.loc["preset yale-model-o", "inputs"] == 6
    md = (report / "report.md").read_text()
    section = md.split("## What the hands reach", 1)[1].split("\n## ", 1)[0]
    assert "the paper's optimum reaches" in section and "yale-model-o-coupled: with its real couplings" in section
    assert "on the grid extended at its own spacing" in section
    assert "yale-model-o and yale-model-o-coupled at Kr 2.5, Tr 1" in section and "Kr 4, Tr 0.8" in section


def test_the_reach_ranking_is_the_lattice_reach_of_table3(report):
    """§6's ranking asked by reach (issue 30 item 4): the optimum's row is the reach table's (the
    same design and transmission), another design's reach is the reference engine's, and the ranks
    are the columns' orders (1 the largest, ties sharing the smaller rank)."""
    import pandas as pd

    from handsynth import HandDesign, ManipulationParams, get_grid
    from handsynth.hands.published import paper_cases
    from handsynth.manipulate import reachable
    from handsynth.report.reach import REACH_KP

    df = pd.read_csv(report / "tables" / "reach_ranking.csv").set_index("design")
    reach = pd.read_csv(report / "tables" / "reach.csv").set_index("design")
    assert list(df.index) == [f"table3[{k}]" for k in range(10)]  # the quick report runs no optimizer
    optimum = reach.loc["paper the optimum, Table 3's best"]
    assert df.loc["table3[7]", "reached"] == optimum.reached and df.loc["table3[7]", "held"] == optimum.held
    case = next(c for c in paper_cases() if c.label == "table3[4]")
    d = HandDesign(Pr=case.design.Pr, l=case.design.l, Or=case.design.Or, alpha=case.design.alpha,
                   beta=case.design.beta)  # fmt: skip
    r = reachable(d, params=ManipulationParams(Kr=case.params.Kr, Tr=case.params.Tr), kp=REACH_KP,
                  grid=get_grid("coarse"), method="lattice", check=0, engine="numpy")  # fmt: skip
    assert df.loc["table3[4]", "reached"] == r.n and df.loc["table3[4]", "under_actuated"] == r.under_actuated
    for col, name in (("under_actuated", "static"), ("held", "held"), ("reached", "reached")):
        for design, row in df.iterrows():
            assert row[f"rank_{name}"] == 1 + int((df[col] > row[col]).sum()), (design, col)
    md = (report / "report.md").read_text()
    section = md.split("## What the hands reach", 1)[1].split("\n## ", 1)[0]
    assert "By the static count Table 3's first is table3[7]" in section and "Spearman" in section
    assert "Not run by the quick report" in section


def test_the_pads_section_is_the_workspace_with_pads(report, capsys):
    """Issue 29 item 7: the report's pad table is the library's workspace with pads (here by the
    command line, ``workspace --tip-radius``), its r = 0 column the point contact's, and its
    verdict names the best design it shows."""
    import json

    import pandas as pd

    from handsynth.hands.published import paper_cases

    from .conftest import run_cli

    df = pd.read_csv(report / "tables" / "pads.csv").set_index("design")
    case = paper_cases()[7]
    row = df.loc[case.label]
    d = case.design
    for r in ("0", "0.05"):
        code, out, _ = run_cli(capsys, "workspace", "--grid", "coarse", "--pr", repr(d.Pr), "--l", repr(d.l), "--or",
                               repr(d.Or), "--kr", str(row.kr), "--tr", str(row.tr), "--tip-radius", r, "--stability",
                               "--kp", "100", "--json")  # fmt: skip
        assert code == 0
        assert json.loads(out)["under_actuated"] == row[f"under r={r}"]
        assert json.loads(out)["stability"]["held"] == row[f"held r={r}"]  # with r > 0 the rolling stability
    # a preset: at its own file's Kr, Tr (the Model O's 2.5 / 1.0) and limits, as workspace --hand runs it
    code, out, _ = run_cli(capsys, "workspace", "--grid", "coarse", "--hand", "yale-model-o", "--tip-radius", "0.05",
                           "--stability", "--kp", "100", "--json")  # fmt: skip
    got = json.loads(out)
    row = df.loc["preset yale-model-o"]
    assert (row.kr, row.tr) == (2.5, 1.0) and got["under_actuated"] == row["under r=0.05"]
    assert got["stability"]["held"] == row["held r=0.05"]
    # ihy-general's contacts are expressions on its sphere (issue 39 item 24): its pads roll too
    code, out, _ = run_cli(capsys, "workspace", "--grid", "coarse", "--hand", "ihy-general", "--tip-radius", "0.05",
                           "--stability", "--kp", "100", "--json")  # fmt: skip
    assert code == 0 and json.loads(out)["stability"]["held"] == df.loc["preset ihy-general", "held r=0.05"]
    # the rotation reached with the pads rolling: reach --method continuation, as a user runs it
    reach = pd.read_csv(report / "tables" / "pads_reach.csv").set_index("design")
    for r in ("0", "0.05"):
        code, out, _ = run_cli(capsys, "reach", "--grid", "coarse", "--hand", "yale-model-o", "--tip-radius", r,
                               "--method", "continuation", "--rays", "8", "--generations", "1", "--json")  # fmt: skip
        assert code == 0
        got = json.loads(out)
        row = reach.loc["preset yale-model-o"]
        assert got["reached"] == row[f"samples r={r}"]
        assert got["ranges"]["tilt"][1] == pytest.approx(row[f"tilt r={r}"], abs=1e-9)
        assert got["ranges"]["spin"][1] - got["ranges"]["spin"][0] == pytest.approx(row[f"spin r={r}"], abs=1e-9)
    assert "table3[7]" in reach.index and reach.loc["preset ihy-general", "tilt r=0.05"] > 0  # rolls (item 24)
    assert (df["kinematic r=0.05"] < df["kinematic r=0"]).all()  # pads push the fingertips out
    md = (report / "report.md").read_text()
    assert "## What round fingertips change" in md
    t3 = df[df.index.str.startswith("table3")]
    assert f"at r = 0.05 L the best is {t3['under r=0.05'].idxmax()}" in md


def test_the_objects_section_is_the_workspace_on_each_object(report, capsys):
    """Issue 40 item 5: the report's can and box columns are ``workspace --object`` as a user runs
    it (the design's ball scaled, its contacts on the equator), with point contacts and with pads
    held at kp 100; the verdict names the best design on the box."""
    import json

    import pandas as pd

    from handsynth.hands.published import paper_cases

    from .conftest import run_cli

    df = pd.read_csv(report / "tables" / "objects.csv").set_index("design")
    case = paper_cases()[7]
    d, row = case.design, df.loc[case.label]
    a = d.Or / 2
    specs = {"can": f"cylinder:radius={a!r},length={101 / 33 * a!r},rounding={2 / 33 * a!r}",
             "box": f"box:sides={2 * a!r},rounding={0.08 * a!r}"}  # fmt: skip
    # --object replaces the ball (--or): the contacts are where the design's contact angles meet it
    base = ("workspace", "--grid", "coarse", "--pr", repr(d.Pr), "--l", repr(d.l), "--kr", str(row.kr), "--tr",
            str(row.tr), "--json")  # fmt: skip
    for name, spec in specs.items():
        code, out, err = run_cli(capsys, *base, "--object", spec)
        assert code == 0, err
        assert json.loads(out)["under_actuated"] == row[f"under {name}"]
        code, out, err = run_cli(capsys, *base, "--object", spec, "--tip-radius", "0.05", "--stability", "--kp", "100")
        assert code == 0, err
        assert json.loads(out)["stability"]["held"] == row[f"held {name}"]
    assert (df["under can"] == df["under ball"]).all()  # the can's equator is the ball's (no curvature statically)
    assert (df["under box"] != df["under ball"]).any()
    md = (report / "report.md").read_text()
    assert "## Does §6's ranking hold for a can and a box?" in md
    assert f"on the box the best is {df['under box'].idxmax()}" in md


def test_the_full_reports_ranking_adds_the_optimizers_answer_unranked():
    """The full report's reach ranking (issue 30 item 4) with the ``paper-table1-reach`` run's best
    row: its values are the row's, unranked, Table 3's ranks unchanged, and the verdict compares
    it with Table 3's most reached (the quick report runs no optimizer: this is its only test)."""
    from handsynth import get_grid
    from handsynth.report.reach import ranking_verdict, reach_ranking

    grid = get_grid("coarse")
    best = {"pr": 1.3, "l": 0.5, "tr": 0.9, "or": 0.3, "under_actuated": 900, "reached": 800, "tilt_max": 45.0,
            "spin_range": 60.0}  # fmt: skip
    alone, df = reach_ranking(grid), reach_ranking(grid, optimized=best)
    assert len(df) == len(alone) + 1
    row = df.iloc[-1]
    assert row.design == "optimizer (paper-table1-reach)"
    assert (row.pr, row.l, row.tr, row.reached) == (1.3, 0.5, 0.9, 800)
    assert row.isna()[["held", "rank_static", "rank_held", "rank_reached"]].all()
    ranks = ["rank_static", "rank_reached"]
    assert (df.iloc[:-1][ranks].to_numpy(dtype=int) == alone[ranks].to_numpy(dtype=int)).all()
    top = int(alone.reached.max())
    assert f"reaches 800 cells at Pr 1.300, l 0.500, Tr 0.900, {800 / top - 1:+.1%} against Table 3's most ({top:,})" \
        in ranking_verdict(df)  # fmt: skip
