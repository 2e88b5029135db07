"""Report v2 (issue 12): one compact row per published design, and how the unpublished details move it.

The paper does not print every convention its counts depend on. For each one
(``docs/model.md`` names them) :func:`sensitivity` re-evaluates the 15 published designs
with the detail changed and reports how much each published count moves; :func:`fit_contact_angle`
fits the one threshold that most plausibly differs (the contact-angle limit) to the published
fully actuated counts and reports the residuals. A finding, never the default: the model's
reading stays ``docs/model.md``'s.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
import pandas as pd

from ..design import JointLimits, ManipulationParams, ModelOptions
from ..engines import evaluate
from ..grid import NAMED_GRIDS, PoseGrid
from .paper import PaperCase, paper_cases

__all__ = ["compact_table", "sensitivity", "fit_contact_angle", "VARIANTS"]

_DEG = math.pi / 180


def _variants() -> dict[str, tuple[Callable[[ModelOptions], ModelOptions], Callable, str | None]]:
    """Name -> (options change, params change, grid override): each one unpublished detail."""
    same = lambda p: p  # noqa: E731
    return {
        "contact-angle limit −1°": (lambda o: dataclasses.replace(o, contact_angle=o.contact_angle - _DEG), same, None),
        "contact-angle limit +1°": (lambda o: dataclasses.replace(o, contact_angle=o.contact_angle + _DEG), same, None),
        "joint-1 branch: front": (lambda o: dataclasses.replace(o, theta1_mode="front"), same, None),
        "joint-1 branch: any": (lambda o: dataclasses.replace(o, theta1_mode="any"), same, None),
        "orientation frame: Ry Rx": (lambda o: o, same, "paper-ryrx"),
        "flexion limits: stated (0..90°)": (
            lambda o: dataclasses.replace(o, limits=JointLimits.preset("stated")),
            same,
            None,
        ),  # fmt: skip
        "friction μ −0.1": (lambda o: o, lambda p: dataclasses.replace(p, mu=p.mu - 0.1), None),
        "friction μ +0.1": (lambda o: o, lambda p: dataclasses.replace(p, mu=p.mu + 0.1), None),
    }


VARIANTS = tuple(_variants())
"""The unpublished details :func:`sensitivity` varies, one at a time."""


def _counts(case: PaperCase, grid: PoseGrid, options: ModelOptions, params: ManipulationParams) -> tuple[int, int]:
    res = evaluate(case.design, [params], grid, options, detail=False)[0]
    return res.fully_actuated, res.under_actuated


def _label(case: PaperCase) -> str:
    d, m = case.design, case.params
    return (f"{case.label}: Pr {d.Pr:g}, l {d.l:g}, Or {d.Or:g}, α {d.alpha:.3g}, β {d.beta:.3g}, "
            f"Kr {m.Kr:g}, Tr {m.Tr:g}")  # fmt: skip


def compact_table(grid: PoseGrid, best_tr: Callable[[PaperCase], tuple[float, int]] | None = None) -> pd.DataFrame:
    """One row per published design: FA and UA paper / ours / difference, best Tr paper / ours.

    ``best_tr(case)`` gives our best ``Tr`` (and its size) for Table 3's and Table 5's rows,
    whose published ``Tr`` is the best over a sweep; the symmetric hand's ``Tr`` is an input.
    """
    rows = []
    options = ModelOptions()
    for case in paper_cases():
        fa, ua = _counts(case, grid, options, case.params)
        row = {"design": _label(case), "FA paper": case.fa, "FA ours": fa, "FA diff": fa / case.fa - 1,
               "UA paper": case.ua, "UA ours": ua, "UA diff": ua / case.ua - 1}  # fmt: skip
        if best_tr is not None and case.label != "symmetric":
            tr, _ = best_tr(case)
            row.update({"best Tr paper": case.params.Tr, "best Tr ours": tr})
        else:
            row.update({"best Tr paper": None, "best Tr ours": None})
        rows.append(row)
    return pd.DataFrame(rows)


def sensitivity(grid: PoseGrid, progress: Callable[[str], None] | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """How much each unpublished detail moves the published counts.

    Returns
    -------
    summary : DataFrame
        One row per detail: the mean, smallest and largest relative change of the 15 fully
        and under-actuated counts against our reading, and the mean |ours / paper − 1|
        after the change (before it in the first row, ``our reading``).
    per_case : DataFrame
        Every count: detail, design, FA, UA, their changes and gaps to the paper.
    """
    cases = paper_cases()
    base = ModelOptions()
    ref = {c.label: _counts(c, grid, base, c.params) for c in cases}
    rows = []
    for c in cases:
        fa, ua = ref[c.label]
        rows.append({"detail": "our reading (docs/model.md)", "design": c.label, "FA": fa, "UA": ua,
                     "FA change": 0.0, "UA change": 0.0, "FA gap": fa / c.fa - 1, "UA gap": ua / c.ua - 1})  # fmt: skip
    for name, (opt, prm, grid_name) in _variants().items():
        g = NAMED_GRIDS[grid_name] if grid_name and grid.name == "paper" else grid
        for c in cases:
            fa, ua = _counts(c, g, opt(base), prm(c.params))
            fa0, ua0 = ref[c.label]
            rows.append({"detail": name, "design": c.label, "FA": fa, "UA": ua,
                         "FA change": fa / fa0 - 1 if fa0 else math.nan, "UA change": ua / ua0 - 1 if ua0 else math.nan,
                         "FA gap": fa / c.fa - 1, "UA gap": ua / c.ua - 1})  # fmt: skip
        if progress is not None:
            progress(name)
    per = pd.DataFrame(rows)
    summary = (
        per.groupby("detail", sort=False)
        .agg(**{
            "FA change mean": ("FA change", "mean"), "FA change min": ("FA change", "min"),
            "FA change max": ("FA change", "max"), "UA change mean": ("UA change", "mean"),
            "UA change min": ("UA change", "min"), "UA change max": ("UA change", "max"),
            "mean abs FA gap": ("FA gap", lambda x: float(np.mean(np.abs(x)))),
            "mean abs UA gap": ("UA gap", lambda x: float(np.mean(np.abs(x)))),
        })
        .reset_index()
    )  # fmt: skip
    return summary, per


def fit_contact_angle(
    grid: PoseGrid, lo_deg: float = 110.0, hi_deg: float = 130.0, step_deg: float = 0.5
) -> tuple[float, pd.DataFrame, pd.DataFrame]:
    """Fit the contact-angle limit to the 15 published fully actuated counts (least squares).

    Scans ``[lo_deg, hi_deg]`` in ``step_deg``, then a quarter step about the best;
    minimizes the sum of ``(ours / paper − 1)²``.

    Returns
    -------
    best_deg : float
    scan : DataFrame
        ``angle_deg``, ``rms`` (root mean square of the relative residuals).
    residuals : DataFrame
        Per design: paper, ours at our reading (120°), ours at the fit, the residuals.
    """
    cases = paper_cases()
    paper = np.array([c.fa for c in cases], dtype=float)

    def fa_at(deg: float) -> np.ndarray:
        opt = ModelOptions(contact_angle=deg * _DEG)
        return np.array([_counts(c, grid, opt, c.params)[0] for c in cases], dtype=float)

    seen: dict[float, np.ndarray] = {}

    def rms(deg: float) -> float:
        deg = round(deg, 6)
        if deg not in seen:
            seen[deg] = fa_at(deg)
        return float(np.sqrt(np.mean((seen[deg] / paper - 1) ** 2)))

    coarse = np.arange(lo_deg, hi_deg + 1e-9, step_deg)
    best = min(coarse, key=rms)
    fine = np.arange(best - step_deg, best + step_deg + 1e-9, step_deg / 4)
    best = float(min(fine, key=rms))
    scan = pd.DataFrame({"angle_deg": sorted(seen), "rms": [rms(a) for a in sorted(seen)]})
    ours = seen.get(120.0, fa_at(120.0))
    fit = seen[round(best, 6)]
    res = pd.DataFrame({"design": [c.label for c in cases], "FA paper": paper.astype(int),
                        "ours at 120°": ours.astype(int), "residual at 120°": ours / paper - 1,
                        f"ours at {best:g}°": fit.astype(int), f"residual at {best:g}°": fit / paper - 1})  # fmt: skip
    return best, scan, res
