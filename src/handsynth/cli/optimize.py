"""``handsynth optimize``: the best design for a spec's objective, by CMA-ES or NSGA-II on Dask."""

from __future__ import annotations

import argparse

import numpy as np

from ..design import ParameterError
from ._common import HelpFormatter, add_progress, add_workers, count, resumable

__all__ = ["add", "run"]

FRONT_ROWS = 15
"""Front members printed (evenly spaced along the front); front.parquet holds them all."""

EXIT_INFEASIBLE = 1
"""Exit code when no evaluated design satisfied the constraints (the least-violating is reported)."""


def add(sub: argparse._SubParsersAction) -> None:
    from importlib import resources

    shipped = sorted(f.name.removesuffix(".toml") for f in resources.files("handsynth").joinpath("data", "optimize")
                     .iterdir() if f.name.endswith(".toml"))  # the package's optimize/ without its pandas  # fmt: skip
    p = sub.add_parser(
        "optimize",
        help="find the best design for a spec's objective (CMA-ES, or an NSGA-II Pareto front), resumable",
        description=(
            f"Optimize the design described by SPEC (a TOML file, or the name of a shipped spec: "
            f"{', '.join(shipped)}). "
            "One objective is optimized by CMA-ES (pycma, restarts with growing population), two by "
            "NSGA-II (pymoo); each generation is evaluated in parallel on a local Dask cluster "
            "(or --scheduler). Every evaluation is a row of DIR/history.parquet, written as the run goes: "
            "an interrupted run (Ctrl-C, a killed process) resumes with the same command and evaluates no "
            "design twice, and the same seed gives the same result. Writes DIR/best.toml (a hand file for "
            "'handsynth workspace --hand'), DIR/summary.json, DIR/convergence.png or, for a front, "
            "DIR/pareto.png and DIR/front.parquet. Exit code 1 when no design satisfies the constraints."
        ),
        formatter_class=HelpFormatter,
    )
    p.add_argument("spec", metavar="SPEC", help="optimization spec: a .toml file or a shipped spec's name")
    p.add_argument("--out", required=True, metavar="DIR", help="results folder (created; resumed if it exists)")
    add_workers(p)
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="address of a running Dask scheduler")
    p.add_argument("--seed", type=count(0), default=None, help="random seed (default: the spec's)")
    p.add_argument("--budget", type=count(1), default=None, help="evaluations (default: the spec's)")
    p.add_argument("--force", action="store_true", help="start over even if DIR holds another run")
    p.add_argument("--no-plots", dest="plots", action="store_false", help="skip the PNG plots")
    add_progress(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..optimize import load_spec
    from ..optimize import run as run_optimize
    from ..optimize.report import column_label, describe, format_value
    from ..progress import ProgressBar
    from ..sweep.cluster import connect

    spec = load_spec(args.spec)
    if not args.out.strip():
        raise ParameterError(f"--out = {args.out!r} is empty; give a folder")
    client = connect(args.scheduler) if args.scheduler is not None else None
    bar = ProgressBar(f"optimize {spec.name}", "evaluations", enabled=args.progress)
    hint = f"the evaluations so far are kept in {args.out}/history.parquet, run the same command again to resume"
    with resumable("optimize", hint, bar, client):
        result = run_optimize(spec, args.out, client=client, workers=args.workers, seed=args.seed,
                              budget=args.budget, force=args.force, plots=args.plots, progress=bar)  # fmt: skip
    s = result.spec
    print(f"optimize {s.name} ({s.method}, seed {s.seed}, grid {s.grid}): {result.message}")
    best = result.best
    print(f"\nbest design: {describe(result, best)}")
    metric_cols = [c for c in result.history.columns if c.split("_case")[0] in
                   ("kinematic", "fully_actuated", "under_actuated", "torque_max")]  # fmt: skip
    print("  " + ", ".join(f"{column_label(s, c)} = {format_value(c, best[c])}" for c in metric_cols))
    for b in result.baselines:
        objs = ", ".join(f"{o.name} = {format_value(o.name, b[f'obj_{o.name}'])}" for o in s.objectives)
        print(f"baseline {b['label']}: {objs}")
    if result.front is not None:
        cols = [*s.names, *(f"obj_{o.name}" for o in s.objectives)]
        front = result.front
        shown = front.iloc[np.unique(np.linspace(0, len(front) - 1, min(len(front), FRONT_ROWS)).round().astype(int))]
        more = f", {len(shown)} shown; all in {args.out}/front.parquet" if len(shown) < len(front) else ""
        print(f"\nPareto front ({len(front)} designs{more}):")
        table = shown[cols].copy().astype(object)
        for c in cols:
            table[c] = [format_value(c, v) if c.startswith("obj_") else f"{v:.4g}" for v in shown[c]]
        print(table.to_string(index=False))
    print(f"\n-> {args.out}/history.parquet, best.toml, summary.json")
    return 0 if result.feasible else EXIT_INFEASIBLE
