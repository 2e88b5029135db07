"""The report's tables: how numbers are shown (Markdown, CSV), the tables derived from the
studies (Tables 3 and 5, the 2 % best lists), the comparison row of every number in
``paper-numbers.toml`` and the verdict on each conclusion of §6.

Pure functions of the studies' result tables; :mod:`handsynth.report.reproduce` runs the
studies and writes the report.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..design import HandDesign, ManipulationParams
from ..engines import evaluate
from ..grid import NAMED_GRIDS, PAPER_GRID
from ..io import write_text_atomic
from ..sweep import SweepSpec
from .paper import compare_with_paper, paper_cases, paper_numbers

GEOMETRY = ["pr", "l", "or", "alpha", "beta"]


def _md_table(df: pd.DataFrame) -> str:
    cols = list(df.columns)
    lines = ["| " + " | ".join(map(str, cols)) + " |", "|" + "---|" * len(cols)]
    for row in _display(df).itertuples(index=False):
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def _display(df: pd.DataFrame) -> pd.DataFrame:
    """Numbers as a reader wants them: counts with thousands separators, differences in %."""
    out = df.copy().astype(object)
    for col in out.columns:
        if str(col).startswith("mean abs") or str(col) == "rms":  # magnitudes: no sign
            out[col] = [("" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.1%}") for v in df[col]]
        elif col == "difference" or any(w in str(col) for w in ("diff", "change", "gap", "residual")):
            out[col] = [("" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:+.1%}") for v in df[col]]
        else:
            out[col] = [_fmt(v) for v in df[col]]
    return out


def _fmt(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float | np.floating):
        if math.isnan(v):
            return ""
        if float(v).is_integer() and abs(v) >= 1000:
            return f"{int(v):,}"
        return f"{v:.4g}"
    if isinstance(v, int | np.integer) and not isinstance(v, bool):
        return f"{int(v):,}"
    return str(v)


def _write_table(df: pd.DataFrame, stem: Path) -> None:
    stem.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(stem.with_suffix(".csv"), df.to_csv(index=False))
    write_text_atomic(stem.with_suffix(".md"), _md_table(df) + "\n")


def _best_per_geometry(df: pd.DataFrame) -> pd.DataFrame:
    """One row per geometry: its fully actuated size and its best under-actuated row."""
    idx = df.groupby(GEOMETRY, sort=False)["under_actuated"].idxmax()
    return df.loc[idx].reset_index(drop=True)


def _table3(ua: pd.DataFrame, n: int = 10) -> pd.DataFrame:
    best = _best_per_geometry(ua).sort_values("fully_actuated", ascending=False).head(n)
    best = best.sort_values("fully_actuated")
    return pd.DataFrame({"Pr": best.pr, "l": best.l, "Or": best["or"], "F-A": best.fully_actuated, "Kr": best.kr,
                         "Tr": best.tr, "U-A": best.under_actuated,
                         "%": (100 * best.under_share).round(1)})  # fmt: skip


def _table5(sym: pd.DataFrame, n: int = 4) -> pd.DataFrame:
    best = _best_per_geometry(sym).sort_values("fully_actuated", ascending=False).head(n)
    best = best.sort_values("fully_actuated")
    return pd.DataFrame({"Prox L": best.l, "alpha": best.alpha.round(3), "beta": best.beta.round(3),
                         "F-A": best.fully_actuated, "Tr": best.tr, "U-A": best.under_actuated})  # fmt: skip


def _top_fraction(df: pd.DataFrame, col: str, frac: float = 0.02) -> pd.DataFrame:
    """The rows within ``frac`` of the largest ``col`` (the paper's "2 % best")."""
    top = df[col].max()
    keep = df[df[col] >= (1 - frac) * top].sort_values(col, ascending=False)
    cols = [c for c in ("pr", "l", "or", "alpha", "beta", "kr", "tr") if df[c].nunique() > 1 or c in GEOMETRY]
    return keep[[*cols, "fully_actuated", "under_actuated"]]


def _best_tr(design: HandDesign, kr: float, trs: list[float]) -> tuple[float, int]:
    """Best ``Tr`` (and its size) for one design on the paper grid."""
    res = evaluate(design, [ManipulationParams(Kr=kr, Tr=t) for t in trs], PAPER_GRID, detail=False)
    k = int(np.argmax([r.under_actuated for r in res]))
    return trs[k], res[k].under_actuated


def _comparisons(sweeps: dict[str, pd.DataFrame], specs: dict[str, SweepSpec], quick: bool) -> pd.DataFrame:
    """One row for every number of ``paper-numbers.toml``: ours beside it."""
    num = paper_numbers()
    rows: list[dict[str, Any]] = []

    def add(key: str, paper: Any, ours: Any, basis: str) -> None:
        rel = (
            (ours / paper - 1.0) if isinstance(paper, int | float) and isinstance(ours, int | float) and paper else None
        )
        rows.append({"number": key, "paper": paper, "ours": ours, "difference": rel, "basis": basis})

    g = PAPER_GRID
    for k, v in (("positions", g.n_positions), ("orientations", g.n_orientations), ("poses", g.n_poses)):
        add(f"grid.{k}", num["grid"][k], v, "paper grid")
    direct = {c.case.label: c for c in compare_with_paper()}
    trs_t3 = [round(0.6 + 0.1 * i, 10) for i in range(7)]
    trs_t5 = list(specs["paper-symmetry"].axes["tr"]) if "tr" in specs["paper-symmetry"].axes else trs_t3
    for case in paper_cases():
        table, _, idx = case.label.partition("[")
        prefix = f"{table}[{idx}" if idx else table
        rowp = num[table][int(idx[:-1])] if idx else num[table]
        cmp_ = direct[case.label]
        for key, value in rowp.items():
            name = f"{prefix}.{key}"
            if key == "fa":
                add(name, value, cmp_.fa, "paper grid, direct")
            elif key == "ua":
                add(
                    name,
                    value,
                    cmp_.ua,
                    f"paper grid, direct, at the published Kr {case.params.Kr:g}, Tr {case.params.Tr:g}",
                )
            elif key == "tr" and table != "symmetric":
                best, size = _best_tr(case.design, case.params.Kr, trs_t3 if table == "table3" else trs_t5)
                add(name, value, best, f"best Tr on the paper grid ({size:,} poses)")
            else:
                add(name, value, value, "design parameter (input)")
    ua, sym, stiff = sweeps["paper-table1-ua"], sweeps["paper-symmetry"], sweeps["paper-stiffness"]
    basis = lambda name: f"sweep {specs[name].name} on grid {specs[name].grid}"  # noqa: E731
    fa_geo = ua.drop_duplicates(GEOMETRY).sort_values("fully_actuated", ascending=False)
    ua_sorted = ua.sort_values("under_actuated", ascending=False)
    head = num["headline"]
    add("headline.fa_best", head["fa_best"], int(fa_geo.fully_actuated.iloc[0]), basis("paper-table1-ua"))
    add("headline.fa_second", head["fa_second"], int(fa_geo.fully_actuated.iloc[1]), basis("paper-table1-ua"))
    add("headline.ua_best", head["ua_best"], int(ua_sorted.under_actuated.iloc[0]), basis("paper-table1-ua"))
    add("headline.ua_second", head["ua_second"], int(ua_sorted.under_actuated.iloc[1]), basis("paper-table1-ua"))
    add("headline.ua_sweep_workspaces", head["ua_sweep_workspaces"], specs["paper-table1-ua"].n_workspaces,
        "workspaces in the spec")  # fmt: skip
    add("headline.symmetry_fa_workspaces", head["symmetry_fa_workspaces"], len(specs["paper-symmetry"].units()),
        "geometries in the spec")  # fmt: skip
    add("headline.symmetry_ua_workspaces", head["symmetry_ua_workspaces"], specs["paper-symmetry"].n_workspaces,
        "workspaces in the spec")  # fmt: skip
    sym_sorted = sym.sort_values("under_actuated", ascending=False)
    for k, v in enumerate(head["ua_best_symmetry"]):
        add(f"headline.ua_best_symmetry[{k}]", v, int(sym_sorted.under_actuated.iloc[k]), basis("paper-symmetry"))
    add("headline.stiffness_saturation_kr", head["stiffness_saturation_kr"], _saturation_kr(stiff),
        basis("paper-stiffness") + ": smallest Kr from which the UA size grows at most 2 % more")  # fmt: skip
    for key, value in head["stiffness_study"].items():
        add(f"headline.stiffness_study.{key}", value, value, "design parameter (input)")
    names = ["fig5-1", "fig5-2", "fig5-3", "paper", "fig5-4", "fig5-5", "fig5-6"]
    for k, (row, name) in enumerate(zip(num["figure5"], names, strict=True)):
        grid = NAMED_GRIDS[name]
        add(f"figure5[{k}].step", row["step"], grid.step, f"grid {name}")
        add(f"figure5[{k}].positions", row["positions"], grid.n_positions, f"grid {name} (ring rule)")
        add(f"figure5[{k}].orientations", row["orientations"], grid.n_orientations, f"grid {name}")
        add(f"figure5[{k}].poses", row["poses"], grid.n_poses, f"grid {name}")
    out = pd.DataFrame(rows).astype({"paper": object, "ours": object})
    if quick:
        out.loc[out.basis.str.startswith("sweep"), "basis"] += " (quick: not comparable)"
    return out


def _saturation_kr(stiff: pd.DataFrame) -> float:
    s = stiff.sort_values("kr")
    final = float(s.under_actuated.iloc[-1])
    for kr, size in zip(s.kr, s.under_actuated, strict=True):
        if size > 0 and final / size - 1 <= 0.02:
            return float(kr)
    return float(s.kr.iloc[-1])


def _verdicts(sweeps: dict[str, pd.DataFrame], hand) -> pd.DataFrame:
    """One line on each conclusion of §6, tested against our data."""
    ua, sym, stiff = sweeps["paper-table1-ua"], sweeps["paper-symmetry"], sweeps["paper-stiffness"]
    rows = []

    def add(claim: str, ok: bool, evidence: str, figure: str) -> None:
        rows.append({"conclusion (§6)": claim, "verdict": "confirmed" if ok else "not confirmed",
                     "our data": evidence, "figure": figure})  # fmt: skip

    best_geo = _best_per_geometry(ua)
    per_or_ua = best_geo.loc[best_geo.groupby("or")["under_actuated"].idxmax()]
    per_or_fa = best_geo.loc[best_geo.groupby("or")["fully_actuated"].idxmax()]
    gap_ua = (per_or_ua.pr - per_or_ua["or"]).to_numpy()
    gap_fa = (per_or_fa.pr - per_or_fa["or"]).to_numpy()
    add("palm diameter ≈ object diameter + one finger length (Pr − Or ≈ 1)",
        0.75 <= float(np.median(gap_ua)) <= 1.25,
        f"best Pr − Or per object size: UA {', '.join(f'{x:.2f}' for x in gap_ua)}; "
        f"FA {', '.join(f'{x:.2f}' for x in gap_fa)}", "fig6, fig8")  # fmt: skip
    dpr_ua = ((1 - per_or_ua.l) / per_or_ua.l).to_numpy()
    dpr_fa = ((1 - per_or_fa.l) / per_or_fa.l).to_numpy()
    add("distal/proximal ≈ 1 (under-actuated) to slightly above 1 (fully actuated)",
        0.8 <= float(np.median(dpr_ua)) <= 1.25 and float(np.median(dpr_fa)) >= float(np.median(dpr_ua)) * 0.99,
        f"best d/l per object size: UA {', '.join(f'{x:.2f}' for x in dpr_ua)}; "
        f"FA {', '.join(f'{x:.2f}' for x in dpr_fa)}", "fig6")  # fmt: skip
    sb = sym.loc[sym.under_actuated.idxmax()]
    sf = sym.loc[sym.drop_duplicates(GEOMETRY).fully_actuated.idxmax()]
    step = math.pi / 30
    on_diag = abs(sb.alpha - sb.beta) < step / 2
    add("symmetric finger placement is best for the under-actuated hand; palm and contact symmetry equal",
        bool(on_diag and abs(sb.alpha - math.pi / 3) <= step and abs(sf.alpha - sf.beta) < step / 2),
        f"best UA at alpha {sb.alpha:.3f}, beta {sb.beta:.3f} (pi/3 = 1.047); best FA at alpha {sf.alpha:.3f}, "
        f"beta {sf.beta:.3f}", "fig11, fig12")  # fmt: skip
    top = _table3(ua)
    share = top["%"].to_numpy() / 100
    add(
        "under-actuation keeps up to ~50 % of the fully actuated workspace (loses 50-80 %)",
        0.4 <= float(share.max()) <= 0.6,
        f"UA/FA of the ten largest FA designs: {share.min():.0%} to {share.max():.0%}",
        "table3",
    )
    top_ua = best_geo.sort_values("under_actuated", ascending=False).head(10)
    add("the optimal transmission ratio is around 0.9",
        0.8 <= float(top_ua.tr.median()) <= 1.0,
        f"best Tr of the ten best UA geometries: median {top_ua.tr.median():.2f} "
        f"(range {top_ua.tr.min():.2f}-{top_ua.tr.max():.2f})", "fig10")  # fmt: skip
    s = stiff.sort_values("kr")
    above8 = s[s.kr >= 8]
    growth = (
        float(s.under_actuated.iloc[-1]) / float(above8.under_actuated.iloc[0]) - 1 if len(above8) else float("nan")
    )
    add("a larger Kr enlarges the UA workspace, saturating above Kr = 8 (at most 2 % more)",
        bool(s.under_actuated.is_monotonic_increasing and growth <= 0.02),
        f"UA {int(s.under_actuated.iloc[0]):,} at Kr {s.kr.iloc[0]:g} to {int(s.under_actuated.iloc[-1]):,} at "
        f"Kr {s.kr.iloc[-1]:g}; growth above Kr {above8.kr.iloc[0] if len(above8) else 8:g}: {growth:+.1%}",
        "fig9")  # fmt: skip
    pos = hand.grid.positions[hand.kinematics.pose_index // hand.grid.n_orientations]
    centre = pos[hand.kinematics.fully].mean(axis=0)
    dist = np.linalg.norm(pos - centre, axis=1)
    lost = hand.kinematics.fully & ~hand.under
    d_lost, d_kept = float(dist[lost].mean()), float(dist[hand.under].mean())
    add("configurations lost to under-actuation lie at the border of the workspace",
        d_lost > d_kept,
        f"§5.4 hand: mean distance from the FA centroid {d_lost:.3f} for lost poses, {d_kept:.3f} for kept ones",
        "fig13")  # fmt: skip
    return pd.DataFrame(rows)


def _discretization(disc: pd.DataFrame) -> pd.DataFrame:
    """Figure 5's statistics: per grid, normalized kinematic sizes against the finest grid."""
    d = disc.copy()
    d["norm"] = d.kinematic / d.groupby("grid").kinematic.transform("max").clip(lower=1)
    finest = max(d.grid.unique(), key=lambda g: NAMED_GRIDS[g].n_poses)
    ref = d[d.grid == finest].set_index(["pr", "or"]).norm
    out = []
    for grid in sorted(d.grid.unique(), key=lambda g: NAMED_GRIDS[g].n_poses):
        if grid == finest:
            continue
        diff = (d[d.grid == grid].set_index(["pr", "or"]).norm - ref).abs()
        out.append({"grid": grid, "poses": NAMED_GRIDS[grid].n_poses, "mean_diff": diff.mean(), "max_diff": diff.max()})
    return pd.DataFrame(out)
