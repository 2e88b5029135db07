"""What an optimization shows: a one-line summary, the convergence plot, the Pareto plot."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..io import atomic_path
from .result import OptimizeResult
from .spec import MARGIN_METRICS, TORQUE_METRICS

__all__ = ["summary_line", "describe", "format_value", "convergence_plot", "pareto_plot"]


def _fmt(metric: str, v: float) -> str:
    """A value as people read it: counts with thousands separators, the rest to 4 digits."""
    v = float(v)
    if not np.isfinite(v):
        return "n/a"
    if metric in TORQUE_METRICS or metric in MARGIN_METRICS or metric == "under_share":
        return f"{v:.4g}"
    if metric in ("tilt_max", "spin_range"):  # degrees
        return f"{v:.1f}"
    return f"{v:,.0f}" if v == round(v) else f"{v:,.1f}"  # counts, and their means


def format_value(column: str, v: float) -> str:
    """:func:`_fmt` for a history column (``under_actuated_case2``, ``obj_mean_torque_max``)."""
    metric = next((m for m in (*TORQUE_METRICS, *MARGIN_METRICS, "under_share", "tilt_max", "spin_range")
                   if m in column), "count")  # fmt: skip
    return _fmt(metric, v)


_WORDS = {
    "kinematic": "kinematic workspace", "fully_actuated": "fully actuated workspace",
    "under_actuated": "under-actuated workspace", "under_share": "under- / fully actuated",
    "torque_max": "largest motor torque", "torque_p95": "95th-percentile motor torque",
    "torque_median": "median motor torque", "stable": "poses stable under force control",
    "held": "poses held by the servos", "force_margin_median": "median force margin",
    "moment_margin_median": "median moment margin", "reached": "cells reached from the grasp",
    "dexterous": "positions of the dexterous workspace", "tilt_max": "largest tilt reached",
    "spin_range": "spin range reached",
}  # fmt: skip
"""A metric in words, for axis labels."""
_AGGREGATE = {"mean": "mean over the cases of the", "min": "smallest over the cases of the",
              "max": "largest over the cases of the"}  # fmt: skip


def _label(o, sense: str = "") -> str:
    """Axis label in words: ``under-actuated workspace (poses, maximized)``, ``mean over the
    cases of the under-actuated workspace (poses)``."""
    unit = {**dict.fromkeys(TORQUE_METRICS, "N m"), "under_share": "", "force_margin_median": "k2 / L",
            "moment_margin_median": "k2", "reached": "cells", "dexterous": "positions", "tilt_max": "deg",
            "spin_range": "deg"}.get(o.metric, "poses")  # fmt: skip
    notes = [x for x in (unit, {"max": "maximized", "min": "minimized"}.get(sense, "")) if x]
    words = _WORDS.get(o.metric, o.metric)
    if len(o.cases) > 1:
        words = f"{_AGGREGATE.get(o.aggregate, o.aggregate)} {words}"
    return f"{words} ({', '.join(notes)})" if notes else words


def describe(result: OptimizeResult, row: dict[str, Any]) -> str:
    """``pr = 1.23, l = 0.51, tr = 0.84``: a row's variable values."""
    return ", ".join(f"{k} = {float(row[k]):.4g}" for k in result.spec.names)


def column_label(spec: Any, column: str) -> str:
    """A history column as people read it: ``under_actuated_case3`` is ``under_actuated
    [or = 0.5]`` (the case's values), other columns as they are."""
    metric, sep, k = column.rpartition("_case")
    if not sep or not k.isdigit() or not 1 <= int(k) <= len(spec.cases):
        return column
    values = spec.cases[int(k) - 1]
    shown = ", ".join(f"{key} = {v}" if isinstance(v, str) else f"{key} = {v:g}" for key, v in values.items())
    return f"{metric} [{shown}]" if values else metric


def summary_line(result: OptimizeResult) -> str:
    """The outcome in one line: best value and design, evaluations, time, against the baselines."""
    spec, best = result.spec, result.best
    n, engine = len(result.history), int((result.history["evaluated"] & ~result.history["cached"]).sum())
    objs = ", ".join(f"{o.name} = {_fmt(o.metric, float(best[f'obj_{o.name}']))}" for o in spec.objectives)
    head = f"{n:,} evaluations ({engine:,} distinct designs on the engine), {result.seconds:.1f} s"
    if not result.feasible:
        why = best["error"] or ", ".join([*(f"{m} <= {b:g}" for m, b in spec.torque_bounds.items()),
                                          *(f"{m} >= {b:g}" for m, b in spec.margin_bounds.items())])  # fmt: skip
        return (f"no design satisfied the constraints in {head}; the least-violating design is "
                f"{describe(result, best)} (violation {float(best['violation']):.3g}: {why})")  # fmt: skip
    if result.front is not None:
        text = f"front of {len(result.front)} designs in {head}; best {spec.objectives[0].name}: {objs} at " + \
            describe(result, best)  # fmt: skip
    else:
        text = f"best {objs} at {describe(result, best)} in {head}"
    o = spec.objectives[0]
    beaten = []
    for b in result.baselines:
        v, mine = float(b[f"obj_{o.name}"]), float(best[f"obj_{o.name}"])
        if np.isfinite(v) and v:
            text += f"; vs {b['label']} {_fmt(o.metric, v)} ({(mine - v) / abs(v):+.1%})"
        if result.front is None and np.isfinite(v) and (v >= mine if o.sense == "max" else v <= mine):
            beaten.append(b["label"])
    if beaten:
        text += (
            f". No design better than the baseline {beaten[0]} was found: that is the result of this run, "
            f"not a better design (raise optimize.budget, now {spec.budget:,}, or start from the baseline)"
        )
    return text


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
    return path


def convergence_plot(result: OptimizeResult, folder: Path) -> Path:
    """``convergence.png``: best feasible value against evaluations, the baselines as lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    spec, df = result.spec, result.history
    o = spec.objectives[0]
    v = df[f"obj_{o.name}"].to_numpy(float).copy()
    v[~df["feasible"].to_numpy(bool)] = np.nan
    sign = 1.0 if o.sense == "max" else -1.0
    running = np.fmax.accumulate(np.where(np.isnan(v), -np.inf, sign * v)) * sign
    running[~np.isfinite(running)] = np.nan
    fig, ax = plt.subplots(figsize=(7, 4.2))
    x = np.arange(1, len(v) + 1)
    ax.plot(x, v, ".", color="0.75", ms=3, label="evaluated design")
    ax.plot(x, running, "-", color="C0", lw=2, label="best so far")
    for k, b in enumerate(result.baselines):
        bv = float(b[f"obj_{o.name}"])
        if np.isfinite(bv):
            ax.axhline(bv, color=f"C{k + 1}", ls="--", lw=1.2,
                       label=f"{b['label']}: {_fmt(o.metric, bv)} (our engine)")  # fmt: skip
            published = _published(spec, b) if o.metric in ("under_actuated", "fully_actuated") else None
            if published is not None and published.get(o.metric):
                pv = published[o.metric]
                ax.axhline(pv, color=f"C{k + 1}", ls=":", lw=1.2,
                           label=f"the paper's count for it: {pv:,} ({published['case']})")  # fmt: skip
    ax.set_xlabel("evaluations")
    ax.set_ylabel(_label(o))
    ax.yaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: _fmt(o.metric, v)))
    ax.set_title(f"{spec.name} ({spec.method}, seed {spec.seed}, grid {spec.grid})", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    return _save(fig, folder / "convergence.png")


def _published(spec, baseline: dict[str, Any]) -> dict[str, Any] | None:
    """The paper's counts for a baseline that is a published design on the paper grid with
    the default conventions (:func:`handsynth.report.summary.paper_counts`), else None."""
    from ..design import ModelOptions
    from ..grid import get_grid
    from ..hands.published import published_case

    if spec.grid != "paper" or spec.hand is not None or len(spec.cases) != 1:
        return None
    try:
        point = {k: float(baseline[k]) for k in spec.names}
        hand, params = spec.build(spec.values(point, spec.cases[0]))
    except (KeyError, TypeError, ValueError):
        return None
    default = ModelOptions()
    same_conventions = (spec.options.get("limits") == default.limits.name
                        and spec.options.get("theta1_mode") == default.theta1_mode
                        and abs(float(spec.options.get("contact_angle", -1)) - default.contact_angle)
                        < 1e-12)  # fmt: skip
    case, same = published_case(hand, params)
    if case is None or not same_conventions or get_grid(spec.grid).name != "paper":
        return None
    return {"case": case.label, "fully_actuated": case.fa, "under_actuated": case.ua if same else None}


def pareto_plot(result: OptimizeResult, folder: Path) -> Path:
    """``pareto.png``: every feasible design, the front, and the baselines placed on it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    spec, df, front = result.spec, result.history, result.front
    a, b = spec.objectives
    ok = df[df["feasible"]]
    fig, ax = plt.subplots(figsize=(7, 4.6))
    ax.plot(ok[f"obj_{a.name}"], ok[f"obj_{b.name}"], ".", color="0.75", ms=3, label="evaluated design")
    if front is not None and len(front):
        f = front.sort_values(f"obj_{a.name}")
        ax.plot(f[f"obj_{a.name}"], f[f"obj_{b.name}"], "o-", color="C0", ms=4, lw=1.5,
                label=f"front ({len(front)} designs)")  # fmt: skip
    for k, base in enumerate(result.baselines):
        ax.plot(base[f"obj_{a.name}"], base[f"obj_{b.name}"], "s", color=f"C{(k % 8) + 1}", ms=7,
                label=base["label"])  # fmt: skip
    ax.set_xlabel(_label(a, a.sense))
    ax.set_ylabel(_label(b, b.sense))
    ax.set_title(f"{spec.name} ({spec.method}, seed {spec.seed}, grid {spec.grid})", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    return _save(fig, folder / "pareto.png")
