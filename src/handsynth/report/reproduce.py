"""``handsynth reproduce``: the paper's results section, regenerated and set beside the paper.

Runs (or reuses, through the sweep result store) the paper's studies, writes Tables 3 and 5
and the 2 % best lists (CSV and Markdown), Figures 5-13 (PNG and PDF), a comparison row for
every number in ``paper-numbers.toml``, a one-line verdict on each conclusion of §6, and
``report.md`` / ``report.html`` holding all of it. ``quick`` runs every study on the coarse
grid with at most three values an axis (the sweeps' numbers are then not comparable with
the paper's; the direct evaluations of the published designs still use the paper grid).
"""

from __future__ import annotations

import html
import time
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .._version import __version__
from ..design import SYMMETRIC_HAND, SYMMETRIC_PARAMS, ModelOptions, ParameterError
from ..engines import workspace
from ..grid import NAMED_GRIDS, PAPER_GRID
from ..io import write_text_atomic
from ..sweep import SweepSpec, parse_spec, run
from . import figures
from .tables import (
    GEOMETRY,
    _best_tr,
    _comparisons,
    _discretization,
    _display,
    _md_table,
    _table3,
    _table5,
    _top_fraction,
    _verdicts,
    _write_table,
)

__all__ = ["reproduce", "STUDIES", "study_spec"]

STUDIES = ("paper-table1-ua", "paper-symmetry", "paper-stiffness", "paper-palm", "paper-discretization")
QUICK_GRIDS = ["tiny", "coarse", "fig5-1"]
QUICK_COVER = (0.4, 2)
"""The quick report's command cover of a coupled hand: its first spacing (rad) and levels (the full
report: reachable's 0.2 and 2)."""


def study_spec(name: str, quick: bool = False) -> SweepSpec:
    """The shipped spec of a study; with ``quick``, on the coarse grid, <= 3 values an axis."""
    text = resources.files("handsynth").joinpath(f"data/sweeps/{name}.toml").read_text()
    spec = parse_spec(tomllib.loads(text))
    if not quick:
        return spec
    axes: dict[str, list[Any]] = {}
    for key, values in spec.axes.items():
        if key == "grid":
            axes[key] = QUICK_GRIDS
        else:
            idx = sorted({round(i) for i in np.linspace(0, len(values) - 1, min(3, len(values)))})
            axes[key] = [values[i] for i in idx]
    return parse_spec(
        {
            "sweep": {
                "name": f"{spec.name}-quick",
                "grid": "coarse",
                "engine": spec.engine,
                "outputs": list(spec.outputs),
                **spec.options,
            },  # fmt: skip
            "fixed": spec.fixed,
            "axes": axes,
        }
    )


@dataclass
class _Report:
    """Blocks of the report, rendered to Markdown and HTML."""

    blocks: list[tuple[str, Any]]

    def h(self, text: str, level: int = 2) -> None:
        self.blocks.append(("h", (level, text)))

    def p(self, text: str) -> None:
        self.blocks.append(("p", text))

    def table(self, df: pd.DataFrame) -> None:
        self.blocks.append(("table", df))

    def image(self, path: str, caption: str) -> None:
        self.blocks.append(("img", (path, caption)))

    def embed(self, path: str, caption: str) -> None:
        """An interactive page: an iframe in the HTML report, a link in the Markdown one."""
        self.blocks.append(("embed", (path, caption)))

    def markdown(self) -> str:
        out = []
        for kind, x in self.blocks:
            if kind == "h":
                out.append(f"{'#' * x[0]} {x[1]}\n")
            elif kind == "p":
                out.append(f"{x}\n")
            elif kind == "table":
                out.append(_md_table(x) + "\n")
            elif kind == "embed":
                out.append(f"[{x[1]} (interactive, opens in a browser)]({x[0]})\n")
            else:
                out.append(f"![{x[1]}]({x[0]})\n\n*{x[1]}*\n")
        return "\n".join(out)

    def html(self) -> str:
        body = []
        for kind, x in self.blocks:
            if kind == "h":
                body.append(f"<h{x[0]}>{html.escape(x[1])}</h{x[0]}>")
            elif kind == "p":
                body.append(f"<p>{html.escape(x)}</p>")
            elif kind == "table":
                body.append(_display(x).to_html(index=False, border=0, classes="t"))
            elif kind == "embed":
                body.append(f'<figure><iframe src="{x[0]}" title="{html.escape(x[1])}" style="width:100%;height:'
                            f'820px;border:1px solid #ddd"></iframe><figcaption>{html.escape(x[1])}</figcaption>'
                            "</figure>")  # fmt: skip
            else:
                body.append(f'<figure><img src="{x[0]}" alt="{html.escape(x[1])}">'
                            f"<figcaption>{html.escape(x[1])}</figcaption></figure>")  # fmt: skip
        style = (
            "body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}"
            "table.t{border-collapse:collapse;font-size:13px}table.t td,table.t th{padding:2px 8px;"
            "border-bottom:1px solid #ddd;text-align:right}img{max-width:100%}figcaption{font-size:13px}"
        )
        return (f"<!doctype html><html><head><meta charset='utf-8'><title>handsynth reproduction</title>"
                f"<style>{style}</style></head><body>{''.join(body)}</body></html>\n")  # fmt: skip


MARKER = ".handsynth-reproduce"
"""Marks a folder as a reproduce output, which a later run may write into again."""


def _interactive_view(path: Path, quick: bool) -> str | None:
    """The §5.4 hand's standalone 3-D page (``handsynth workspace --html``), or None without plotly."""
    from .._extras import missing

    if missing("plotly"):
        return None
    from ..io import json_safe
    from ..viz.html import write_html
    from ..viz.views import workspace_views
    from .summary import json_summary

    grid = NAMED_GRIDS["coarse" if quick else "paper"]
    options = ModelOptions()
    res = workspace(SYMMETRIC_HAND, SYMMETRIC_PARAMS, grid, options, detail=False)
    summary = json_summary(res, SYMMETRIC_HAND, SYMMETRIC_PARAMS, grid, options, "paper-symmetric")
    views = workspace_views(res, SYMMETRIC_HAND, SYMMETRIC_PARAMS, options)
    write_html(views, path, json_safe(summary), title=f"§5.4 symmetric hand, Kr 7, Tr 0.9, grid {grid.name}")
    return f"figures/{path.name}"


def _reach_optimization(out: Path, quick: bool, workers: int | None, log) -> tuple[dict | None, str]:
    """The :data:`~handsynth.report.reach.REACH_SPEC` optimization's best design (its history row
    with the spec's fixed values), run into ``out/optimize/`` by the full report; None with
    ``quick`` (its 150 lattice reaches on the paper grid take minutes) or without the optimize
    extra, with the sentence the report says instead."""
    from .reach import REACH_SPEC

    if quick:
        return None, "Not run by the quick report (150 evaluations on the paper grid)."
    from .._extras import missing
    from ..optimize import load_spec
    from ..optimize import run as optimize

    gone = missing("cma", "pymoo")
    if gone:
        return None, f"Not run: it needs {', '.join(gone)} (pip install 'handsynth[optimize]')."
    t0 = time.perf_counter()
    spec = load_spec(REACH_SPEC)
    res = optimize(spec, out / "optimize" / REACH_SPEC, workers=workers, plots=False)
    log(f"  {REACH_SPEC}: {len(res.history):,} evaluations, {time.perf_counter() - t0:.1f} s")
    return {**spec.fixed, **res.best}, f"Its run: {len(res.history):,} evaluations (seed {spec.seed})."


def reproduce(
    out: str | Path,
    *,
    quick: bool = False,
    workers: int | None = None,
    force: bool = False,
    log: Callable[[str], None] = print,
) -> Path:
    """Build the reproduction report in ``out``; returns the path of ``report.md``.

    ``out`` must be new, empty or an earlier reproduce output (it holds the marker file
    ``.handsynth-reproduce``); any other folder is refused unless ``force``, so that a
    report never mixes its files into somebody's data.
    """
    from dask.distributed import Client, LocalCluster

    from ..io import check_output_dir

    t0 = time.perf_counter()
    if not str(out).strip():
        raise ParameterError(f"--out = {str(out)!r} is empty; give a folder")
    out = Path(out)
    marker = out / MARKER
    if out.is_dir() and any(out.iterdir()) and not marker.exists() and not force:
        raise ParameterError(
            f"--out = {str(out)!r} is not empty and is not an earlier reproduce output; "
            "use a new folder, or --force to write into it"
        )
    check_output_dir(out, "--out")
    marker.write_text("handsynth reproduce output: tables/, figures/, sweeps/, report.md, report.html\n")
    (out / "figures").mkdir(parents=True, exist_ok=True)
    specs = {name: study_spec(name, quick) for name in STUDIES}
    sweeps: dict[str, pd.DataFrame] = {}
    from ..engines.fast_engine import warm_up

    warm_up()
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address="127.0.0.1:0")  # fmt: skip
    client = Client(cluster)
    try:
        for name, spec in specs.items():
            ts = time.perf_counter()
            sweeps[name] = run(spec, out / "sweeps" / spec.name, client=client)
            log(f"  {spec.name}: {spec.n_workspaces:,} workspaces on {spec.grid}, {time.perf_counter() - ts:.1f} s")
    finally:
        client.close()
        cluster.close()
    ua, sym = sweeps["paper-table1-ua"], sweeps["paper-symmetry"]
    hand = workspace(SYMMETRIC_HAND, SYMMETRIC_PARAMS, NAMED_GRIDS["coarse" if quick else "paper"], detail=True)

    # Tables
    t3, t5 = _table3(ua), _table5(sym)
    best_fa = _top_fraction(ua.drop_duplicates(GEOMETRY), "fully_actuated")
    best_ua = _top_fraction(ua, "under_actuated")
    for df, name in ((t3, "table3"), (t5, "table5"), (best_fa, "best2pct_fully_actuated"),
                     (best_ua, "best2pct_under_actuated")):  # fmt: skip
        _write_table(df, out / "tables" / name)

    # Figures
    figs: dict[str, str] = {}

    def fig(name: str, figure, caption: str) -> None:
        figures.save(figure, out / "figures" / name)
        figs[name] = caption

    disc = _discretization(sweeps["paper-discretization"])
    _write_table(disc, out / "tables" / "figure5")
    fig("fig5", figures.discretization_figure(disc), "Figure 5: discretization error of the kinematic workspace size "
        "(20 designs, normalized per grid) against the finest grid")  # fmt: skip
    kr_max = ua.kr.max()
    fig(
        "fig6_fa",
        figures.contour_panels(
            ua.drop_duplicates(GEOMETRY),
            "pr",
            "l",
            "fully_actuated",
            cols="or",
            title="Figure 6 (top): fully actuated size",
        ),  # fmt: skip
        "Figure 6, top row: fully actuated size over palm size and proximal length, per object size",
    )
    fig("fig6_ua", figures.contour_panels(ua[ua.kr == kr_max], "pr", "l", "under_actuated", cols="or", rows="tr",
                                    title=f"Figure 6 (rows below): under-actuated size, Kr = {kr_max:g}"),
        "Figure 6, lower rows: under-actuated size per transmission ratio")  # fmt: skip
    fig("fig7", figures.polygon_figure(ua, title="Figure 7: under-actuated designs"),
        "Figure 7: one polygon per design over Pr, l, Or, Kr, Tr and the workspace centroid, "
        "coloured by under-actuated size (% of the largest)")  # fmt: skip
    fig(
        "fig8",
        figures.polygon_figure(ua, split="or", title="Figure 8: per object size"),
        "Figure 8: Figure 7 split per object size (colours per panel) with the best hand of each",
    )
    fig(
        "fig9",
        figures.stiffness_figure(sweeps["paper-stiffness"]),
        "Figure 9: under-actuated size and median motor torque against the stiffness ratio",
    )
    fig(
        "fig10",
        figures.contour_panels(
            sweeps["paper-palm"],
            "l",
            "tr",
            "under_actuated",
            cols="pr",
            rows="or",
            title="Figure 10: under-actuated size, Tr against l",
        ),  # fmt: skip
        "Figure 10: under-actuated size over proximal length and transmission ratio, per palm and object size",
    )
    fig(
        "fig11",
        figures.contour_panels(
            sym.drop_duplicates(GEOMETRY),
            "alpha",
            "beta",
            "fully_actuated",
            cols="l",
            title="Figure 11: fully actuated size, Pr 1.5, Or 0.5",
        ),  # fmt: skip
        "Figure 11: fully actuated size over alpha and beta per proximal length",
    )
    fig(
        "fig12",
        figures.contour_panels(
            sym,
            "alpha",
            "beta",
            "under_actuated",
            cols="l",
            reduce="max",
            title="Figure 12: best under-actuated size over Tr, Kr 7",
        ),  # fmt: skip
        "Figure 12: under-actuated size (best over Tr) over alpha and beta per proximal length",
    )
    fig("fig13", figures.indices_figure(hand), "Figure 13: position workspace of the §5.4 hand; fully actuated only in "
        "black, under-actuated coloured by minimum |det J_a| (left) and median kappa(J^T) (right)")  # fmt: skip

    from .commercial import commercial_figure, commercial_table

    commercial = commercial_table(NAMED_GRIDS["coarse" if quick else "paper"])
    _write_table(commercial, out / "tables" / "commercial")
    fig("fig_commercial", commercial_figure(commercial), "Commercial hands against the optimum: under-actuated "
        "workspace of each preset, the nearest design with twice its workspace, and the best of Table 1's grid, "
        "Kr 4, Tr 0.8")  # fmt: skip

    from .holding import MARGIN_KP, holding_figure, holding_table

    th = time.perf_counter()
    holding, curves = holding_table(NAMED_GRIDS["coarse" if quick else "paper"])
    _write_table(holding, out / "tables" / "holding")
    fig("fig_holding", holding_figure(curves, holding), "How much of the workspace can be held: the share of each "
        "design's under-actuated workspace held by servos of stiffness kp on each tendon and joint 1 (docs/model.md "
        "'Stability')")  # fmt: skip
    log(f"  holding (stability of every under-actuated pose, 21 designs): {time.perf_counter() - th:.1f} s")

    from .reach import (
        COMMON_PARAMS,
        REACH_KP,
        REACH_SPEC,
        own_transmissions,
        ranking_verdict,
        reach_ranking,
        reach_table,
        reach_verdict,
    )

    tr_ = time.perf_counter()
    reach = reach_table(NAMED_GRIDS["coarse" if quick else "paper"], cover=QUICK_COVER if quick else None)
    _write_table(reach, out / "tables" / "reach")
    log(f"  reachable workspaces ({len(reach)} hands): {time.perf_counter() - tr_:.1f} s")
    optimized, opt_note = _reach_optimization(out, quick, workers, log)
    ranking = reach_ranking(NAMED_GRIDS["coarse" if quick else "paper"], optimized=optimized)
    _write_table(ranking, out / "tables" / "reach_ranking")

    from .pads import HELD_KP as PADS_KP
    from .pads import REACH_RAYS, pads_reach_table, pads_reach_verdict, pads_table, pads_verdict

    tp = time.perf_counter()
    pads = pads_table(NAMED_GRIDS["coarse" if quick else "paper"])
    _write_table(pads, out / "tables" / "pads")
    pads_rays = (8, 1) if quick else REACH_RAYS
    pads_reach = pads_reach_table(NAMED_GRIDS["coarse" if quick else "paper"], rays=pads_rays)
    _write_table(pads_reach, out / "tables" / "pads_reach")
    log(f"  round fingertips ({len(pads)} designs and presets, 3 pad radii): {time.perf_counter() - tp:.1f} s")

    from .objects import OBJECT_PAD, objects_table, objects_verdict

    to = time.perf_counter()
    objects = objects_table(NAMED_GRIDS["coarse" if quick else "paper"])
    _write_table(objects, out / "tables" / "objects")
    log(f"  objects ({len(objects)} designs, a ball, a can and a box): {time.perf_counter() - to:.1f} s")

    comparison = _comparisons(sweeps, specs, quick)
    _write_table(comparison, out / "tables" / "comparison")
    # Report v2: one row per published design, and what the unpublished details do to it.
    from .sensitivity import compact_table, fit_contact_angle, sensitivity

    trs_t3 = [round(0.6 + 0.1 * i, 10) for i in range(7)]
    trs_t5 = list(specs["paper-symmetry"].axes.get("tr", trs_t3))

    def best_tr(c):
        return _best_tr(c.design, c.params.Kr, trs_t3 if c.label.startswith("table3") else trs_t5)

    compact = compact_table(PAPER_GRID, best_tr)
    _write_table(compact, out / "tables" / "published")
    sens_grid = NAMED_GRIDS["coarse" if quick else "paper"]
    ts = time.perf_counter()
    sens, sens_cases = sensitivity(sens_grid)
    fit_deg, fit_scan, fit_res = fit_contact_angle(sens_grid, step_deg=2.0 if quick else 0.5)
    log(f"  sensitivity and contact-angle fit on {sens_grid.name}: {time.perf_counter() - ts:.1f} s")
    for df, name in ((sens, "sensitivity"), (sens_cases, "sensitivity_per_design"), (fit_scan, "contact_angle_scan"),
                     (fit_res, "contact_angle_fit")):  # fmt: skip
        _write_table(df, out / "tables" / name)
    interactive = _interactive_view(out / "figures" / "fig13_interactive.html", quick)
    verdicts = _verdicts(sweeps, hand)
    _write_table(verdicts, out / "tables" / "conclusions")

    rep = _Report([])
    rep.h("handsynth: reproduction of Borràs & Dollar (IJRR)", 1)
    mode = (
        "QUICK run: coarse grid, reduced axes; the sweep numbers are not comparable with the paper's"
        if quick
        else "full run on the paper grid"
    )
    rep.p(f"handsynth {__version__}; {mode}; built in {time.perf_counter() - t0:.0f} s.")
    rep.h("Conclusions of §6 against our data")
    rep.table(verdicts)
    rep.h("The published designs, ours beside them")
    rep.p(
        "Each design of Table 3, Table 5 and §5.4 evaluated directly on the paper grid at its published Kr and "
        "Tr: fully and under-actuated counts, paper / ours / difference (ours / paper − 1), and the best Tr "
        "(published: the best of the paper's sweep; ours: the best of the same Tr values). The inputs are in the "
        "design column; every other published number (grids, headlines, Figure 5) is in tables/comparison.csv."
    )
    rep.table(compact)
    rep.h("Sensitivity: what the unpublished details do to the published counts")
    rep.p(
        "The paper does not print every convention its counts depend on (docs/model.md). Each row changes one "
        "of them against our reading and re-evaluates the 15 published designs"
        + (" (QUICK: on the coarse grid, not comparable)" if quick else "")
        + ": the mean, smallest and largest relative change of their fully (FA) and under-actuated (UA) counts, "
        "and the mean distance to the published counts after the change (the first row: our reading). Per "
        "design: tables/sensitivity_per_design.csv."
    )
    rep.table(sens)
    rep.h("A one-parameter fit of the contact-angle limit", 3)
    base_rms = float(fit_scan.loc[(fit_scan.angle_deg - 120.0).abs().idxmin(), "rms"])
    best_rms = float(fit_scan.rms.min())
    rep.p(
        f"The contact-angle limit is the detail the counts are most sensitive to. Fitted by least squares to the "
        f"15 published fully actuated counts (scan in tables/contact_angle_scan.csv), it lands at {fit_deg:g}° "
        f"instead of our 120° (2π/3, docs/model.md): root mean square residual {best_rms:.1%} against "
        f"{base_rms:.1%}. This is a finding about the paper's unpublished threshold, not a correction: the "
        "default stays 120°, and --contact-angle selects another."
    )
    rep.table(fit_res)
    if interactive is not None:
        rep.h("Interactive 3-D view")
        rep.embed(
            interactive,
            "The §5.4 hand's position workspace: turn it, switch kinematic / fully / "
            "under-actuated, click a point to see the hand holding the object there",
        )
    rep.h("Table 3: ten largest fully actuated workspaces, best under-actuated Kr, Tr")
    rep.table(t3)
    rep.h("Table 5: best fully actuated workspaces for Pr 1.5, Or 0.5 (Kr 7)")
    rep.table(t5)
    rep.h("The 2 % best (§5)")
    rep.p("Fully actuated geometries:")
    rep.table(best_fa)
    rep.p("Under-actuated designs:")
    rep.table(best_ua)
    rep.h("Figure 5 statistics")
    rep.table(disc)
    rep.h("Commercial hands against the optimum")
    rep.p("Each commercial preset (handsynth hands) at Kr 4, Tr 0.8 with its own joint limits, beside the best "
          "design of Table 1's (Pr, l) grid for the same object, and the nearest (Pr, l), in steps of 0.05 with "
          "alpha, beta and the object kept, whose under-actuated workspace is at least twice the hand's (and 0.1 % "
          "of the grid's poses). This tests "
          "§6: commercial hands have too small palms and distal links.")  # fmt: skip
    rep.table(commercial)
    rep.h("How much of the workspace can be held")
    rep.p("Every under-actuated pose's equilibrium tested to second order (docs/model.md 'Stability'): stable "
          "under force control (the paper's actuation: constant tendon tensions and joint-1 torques), the critical "
          "servo stiffness kp* (units of k2) above which position servos on each tendon and joint 1 hold it, the "
          "poses held at three servo stiffnesses, the kp that holds half and 90 % of the workspace, and the median "
          f"disturbance margins at kp = {MARGIN_KP:g} (force in k2 per finger length, moment in k2; 0 where not "
          "held). Published designs at their published Kr, Tr; presets at their hand file's, as handsynth "
          f"compare runs them ({own_transmissions()}). MuJoCo agrees "
          "(benchmarks/bench_holding.py: under force control and at 0.8 kp* the object leaves, at 1.25 kp* it "
          "stays, in 88-100 % of 50 poses of each of four hands).")  # fmt: skip
    rep.table(holding)
    rep.h("What the hands reach")
    rep.p("From the central grasp (the upright held pose nearest the centre of the upright held poses), the "
          f"poses each hand reaches by moving its motors, with servos of kp = {REACH_KP:g} k2 on every tendon and "
          "motor (docs/model.md 'Manipulation'): for a hand with six independent inputs, the connected part of its "
          "held poses that holds the grasp, on the grid extended at its own spacing for as long as the set touches "
          "its bounds (M11: the hand's own ranges, not the grid's; inside_grid: the reached cells that are the "
          "grid's poses, today's count; checked: continuation paths from the grasp to the first cells, reached / "
          "run); for a hand with its real couplings (the thumb's "
          "joint 1 fixed, one spread motor: four inputs), the cells of its command cover (M12: a lattice of its "
          "four commands joined by continuation from the grasp, halved until a refinement adds < 2 % of the "
          "cells; cover: where it stopped) and the grid cells their poses fall in. Ranges in finger lengths and "
          "degrees; runs_end: how the cover's edges that were not reached ended. Every hand at its hand file's "
          "Kr, Tr (the paper's designs at their published "
          f"ones; {own_transmissions()}) and kp where it has one (the Barrett: 10,000 k2, its worm drives): "
          "what handsynth reach --hand NAME (--method lattice for six inputs) gives. The held_common and "
          "reached_common columns are the paper's "
          f"comparison at one common transmission, Kr {COMMON_PARAMS.Kr:g}, Tr {COMMON_PARAMS.Tr:g}, for every "
          "hand.")  # fmt: skip
    rep.table(reach)
    rep.p(reach_verdict(reach))
    rep.p(f"§6's ranking asked three ways: Table 3's designs at their published Kr, Tr by the static under-actuated "
          f"count (the paper's), by the poses held at kp = {REACH_KP:g} k2 and by the cells reached from the "
          "central grasp without the grid's walls (the optimizer's reached metric: the lattice's cells, counted "
          f"without the continuation check), with the answer of the shipped spec {REACH_SPEC} (handsynth optimize "
          f"{REACH_SPEC}: Pr, l, Tr continuous for the most reached cells). {opt_note}")  # fmt: skip
    rep.table(ranking)
    rep.p(ranking_verdict(ranking))
    rep.h("What round fingertips change")
    rep.p("The published designs at their published Kr, Tr, and the presets at their hand file's (their own "
          "limits), with fingertip pads of radius r on every finger "
          "(docs/model.md 'Pads': the finger reaches the pad's centre, the force acts at the contact), the static "
          f"counts at the grasp's contact points, the poses held by servos of {PADS_KP:g} k2 with the pads rolling "
          "(docs/model.md M9; empty where the rolling model refuses a hand whose contacts are rounded off one "
          "sphere), and each Table 3 design's rank by its under-actuated count.")  # fmt: skip
    rep.table(pads)
    rep.p(pads_verdict(pads))
    rep.p(f"The rotation reached with the pads rolling: for the optimum (Table 3's best) and the presets, the "
          "largest tilt and the spin range (deg) of the poses reached from the central grasp, sampled by "
          f"{pads_rays[0]} continuation runs in {pads_rays[1]} round(s) with servos of {PADS_KP:g} k2 (handsynth "
          "reach --method continuation; the point contact, r = 0, sampled the same way). Samples are a lower bound "
          "of the reachable set (docs/model.md M5-M8); empty where no held upright grasp starts the runs or the "
          "rolling model refuses the hand.")  # fmt: skip
    rep.table(pads_reach)
    rep.p(pads_reach_verdict(pads_reach))
    rep.h("Does §6's ranking hold for a can and a box?")
    rep.p("Table 3's designs at their published Kr, Tr holding, instead of the paper's ball, a can and a cube of "
          "the ball's size (docs/model.md 'Objects': the can of the 66 x 101 mm preset's proportions, radius the "
          "ball's, rims rounded; the cube's side the ball's diameter, edges rounded by 4 % of a side), touched at "
          "the design's contact angles on the equator: the under-actuated count with point contacts, and the poses "
          f"held by servos of {PADS_KP:g} k2 with pads of {OBJECT_PAD:g} L rolling on the object (docs/model.md "
          "M9 with R4), each with the design's rank.")  # fmt: skip
    rep.table(objects)
    rep.p(objects_verdict(objects))
    rep.h("Figures")
    for name, caption in figs.items():
        rep.image(f"figures/{name}.png", caption)
    write_text_atomic(out / "report.md", rep.markdown())
    write_text_atomic(out / "report.html", rep.html())
    return out / "report.md"
