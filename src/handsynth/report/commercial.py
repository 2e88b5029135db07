"""Commercial hands against the optimum (issue 9): each commercial preset's workspaces beside
the best design of the paper's family for the same object, and the nearest better design.

This tests §6's claim that commercial hands have too small palms and distal links.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pandas as pd

from ..design import HandDesign, ManipulationParams, ModelOptions
from ..engines import evaluate
from ..grid import PoseGrid
from ..hands.handfile import load_hand

__all__ = ["COMMERCIAL", "OBJECTS", "commercial_table", "commercial_figure"]

COMMERCIAL = ("schunk-sdh2", "ihy", "yale-model-o")
"""The commercial presets compared."""
OBJECTS = (0.2, 0.3, 0.5)
"""Object diameters (finger lengths)."""
PARAMS = ManipulationParams(Kr=4.0, Tr=0.8)
"""The manipulation parameters of the comparison: Table 3's Kr with its best design's Tr."""
OPTIMUM_PR = tuple(np.round(np.arange(1.0, 2.51, 0.25), 2))
OPTIMUM_L = tuple(np.round(np.arange(0.3, 0.71, 0.1), 2))
STEP = 0.05
"""Step of the search for the nearest better design, in Pr and l."""
BETTER = 2.0
"""A design is better when its under-actuated workspace is at least this many times the hand's."""


def _ua(design: HandDesign, grid: PoseGrid, options: ModelOptions | None) -> tuple[int, int]:
    r = evaluate(design, [PARAMS], grid, options, engine="fast", detail=False)[0]
    return r.fully_actuated, r.under_actuated


def _optimum(o: float, grid: PoseGrid) -> tuple[HandDesign, int, int]:
    """The best under-actuated design of Table 1's (Pr, l) grid at alpha = beta = pi/3."""
    best = None
    for pr, l_ in itertools.product(OPTIMUM_PR, OPTIMUM_L):
        d = HandDesign(Pr=float(pr), l=float(l_), Or=o)
        fa, ua = _ua(d, grid, None)
        if best is None or ua > best[2]:
            best = (d, fa, ua)
    assert best is not None
    return best


def _nearest_better(design: HandDesign, ua: int, grid: PoseGrid, options, limit: int = 400):
    """The (Pr, l) nearest the hand's, on a STEP lattice through it, whose under-actuated
    workspace is at least BETTER times the hand's and at least 0.1 % of the grid's poses (the
    floor matters when the hand has almost none); alpha, beta and the object kept. None if none
    within ``limit`` evaluations."""
    need = max(BETTER * ua, grid.n_poses // 1000)
    cands = []
    for i, j in itertools.product(range(-40, 41), range(-12, 13)):
        pr, l_ = design.Pr + i * STEP, design.l + j * STEP
        if 0.05 <= pr <= 3.0 and 0.2 <= l_ <= 0.8 and (i, j) != (0, 0) and design.Or < pr + 2:
            cands.append((math.hypot(i, j), pr, l_))
    for _, pr, l_ in sorted(cands)[:limit]:
        d = replace(design, Pr=round(pr, 4), l=round(l_, 4))
        fa, u = _ua(d, grid, options)
        if u >= need:
            return d, fa, u
    return None


def commercial_table(grid: PoseGrid) -> pd.DataFrame:
    """One row per commercial preset and object diameter.

    Columns: hand, Or, its Pr and l, its fully / under-actuated workspaces (Kr 4, Tr 0.8, its
    own limits); the optimum's Pr, l and workspaces; the nearest better design's Pr, l and
    under-actuated workspace, and the ratio of the optimum's UA to the hand's.
    """
    rows = []
    optima = {o: _optimum(o, grid) for o in OBJECTS}
    for name in COMMERCIAL:
        hf = load_hand(name)
        options = ModelOptions(limits=hf.limits) if hf.limits is not None else None
        for o in OBJECTS:
            d = replace(hf.hand, Or=o)
            fa, ua = _ua(d, grid, options)
            opt, ofa, oua = optima[o]
            near = _nearest_better(d, ua, grid, options)
            rows.append({
                "hand": name, "Or": o, "Pr": d.Pr, "l": d.l, "FA": fa, "UA": ua,
                "optimum Pr": opt.Pr, "optimum l": opt.l, "optimum FA": ofa, "optimum UA": oua,
                "better Pr": near[0].Pr if near else np.nan, "better l": near[0].l if near else np.nan,
                "better UA": near[2] if near else np.nan,
                "optimum / hand (UA)": oua / ua if ua else np.inf,
            })  # fmt: skip
    return pd.DataFrame(rows)


def commercial_figure(df: pd.DataFrame):
    """Under-actuated workspace of each hand, its nearest better design and the optimum,
    one panel per object diameter (log scale)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4.2), dpi=150, layout="constrained")
    objects = sorted(df.Or.unique())
    bars = [("UA", "the hand", -0.27), ("better UA", f"nearest design with {BETTER:g}x its UA", 0.0),
            ("optimum UA", "optimum (Table 1's grid)", 0.27)]  # fmt: skip
    for k, o in enumerate(objects):
        ax = fig.add_subplot(1, len(objects), k + 1)
        sub = df[df.Or == o]
        x = np.arange(len(sub))
        for col, label, dx in bars:
            values = sub[col].fillna(0).to_numpy(dtype=float)
            ax.bar(x + dx, np.where(values > 0, values, np.nan), 0.27, label=label if k == 0 else None)
            for xi, v in zip(x + dx, values, strict=True):
                if v <= 0:  # nothing to draw on a log scale: say so
                    ax.text(xi, 1.2, "0", ha="center", va="bottom", fontsize=9)
        ax.set_xticks(x, sub.hand, rotation=20)
        ax.set_yscale("log")
        ax.set_ylim(bottom=1.0)
        ax.set_xlim(-0.6, len(sub) - 0.4)
        ax.set_title(f"object diameter {o:g}")
        if k == 0:
            ax.set_ylabel("under-actuated workspace (poses)")
    fig.legend(loc="outside upper center", ncol=3, fontsize=8)
    return fig
