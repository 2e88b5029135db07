"""``handsynth sweep``: a design sweep from a TOML spec, on Dask, resumable."""

from __future__ import annotations

import argparse
import time

from ..design import ParameterError
from ._common import HelpFormatter, add_progress, add_workers, count, resumable

__all__ = ["add", "run"]


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="evaluate a design sweep (TOML spec) on Dask, resumable",
        description=(
            "Run the design sweep described by SPEC (a TOML file, or the name of a shipped spec: "
            "paper-table1-fa, paper-table1-ua, paper-symmetry, paper-stiffness, paper-palm, "
            "paper-discretization) and store one row per evaluated parameter combination in "
            "OUT/results.parquet. Each geometry is one unit of work, written to OUT/parts/ when it "
            "finishes: an interrupted sweep (Ctrl-C, a killed process, a dead worker) loses only the "
            "units in flight, and the same command resumes it. One run at a time holds OUT. By "
            "default a local Dask cluster (one worker process a core, loopback only) does the work; "
            "--scheduler sends it to a running Dask cluster instead."
        ),
        formatter_class=HelpFormatter,
    )
    p.add_argument("spec", metavar="SPEC", help="sweep specification: a .toml file or a shipped spec's name")
    p.add_argument("--out", required=True, metavar="DIR", help="results folder (created; resumed if it exists)")
    add_workers(p)
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="address of a running Dask scheduler, e.g. tcp://host:8786 (10 s to answer)",
    )
    p.add_argument("--force", action="store_true", help="adopt SPEC even if DIR holds another spec's results")
    p.add_argument("--top", type=count(0), default=5, help="how many best designs the summary lists")
    add_progress(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..progress import ProgressBar
    from ..sweep import load_spec
    from ..sweep import run as run_sweep
    from ..sweep.cluster import connect

    spec = load_spec(args.spec)
    if not args.out.strip():
        raise ParameterError(f"--out = {args.out!r} is empty; give a folder")
    client = connect(args.scheduler) if args.scheduler is not None else None  # before anything is written
    bar = ProgressBar(f"sweep {spec.name}", "units", enabled=args.progress)
    t0 = time.perf_counter()
    hint = f"finished units are kept in {args.out}, run the same command again to resume"
    with resumable("sweep", hint, bar, client):
        df = run_sweep(spec, args.out, client=client, workers=args.workers, force=args.force, progress=bar)
    seconds = time.perf_counter() - t0
    print(f"sweep {spec.name}: {len(df):,} rows, {spec.n_units:,} units, {seconds:.1f} s -> {args.out}/results.parquet")
    if len(df) and args.top:
        geometry = [c for c in ("pr", "l", "or", "alpha", "beta", "grid") if df[c].nunique() > 1]
        manipulation = [c for c in ("kr", "tr", "k2", "mu") if df[c].nunique() > 1]
        best_ua = df.sort_values("under_actuated", ascending=False, kind="stable").head(args.top)
        print("\nbest under-actuated:")
        print(best_ua[[*geometry, *manipulation, "fully_actuated", "under_actuated"]].to_string(index=False))
        best_fa = df.drop_duplicates(subset=["pr", "l", "or", "alpha", "beta", "grid"])
        best_fa = best_fa.sort_values("fully_actuated", ascending=False, kind="stable").head(args.top)
        print("\nbest fully actuated:")
        print(best_fa[[*geometry, "fully_actuated"]].to_string(index=False))
    return 0
