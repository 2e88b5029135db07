"""Optimizer against grid: evaluations and wall time to reach the grid's best (issue 11).

On ``paper-table1-ua-continuous`` (Pr, l, Tr continuous; Or 0.3, Kr 4, alpha = beta = pi/3)
for several seeds, against the grid of Table 1 computed in the same run on the same
cluster: the 245 workspaces of the paper-table1-ua sweep at Or 0.3 and Kr 4 (of its
6,125). Prints, per seed, the best value found, the evaluations and seconds it took to
reach the grid's best, and the share of seeds that reached it within the budget.

``--long`` also times a 2,000-evaluation run of ``paper-all-ua`` (six variables).

``--reach`` (issue 30 item 5: a 150-evaluation optimization on ``reached`` in at most 30 minutes on
2 cores) instead times ``paper-table1-reach`` (150 evaluations, each a workspace and a lattice
reach) against ``paper-table1-held`` (the same 150-evaluation design question on the held
count, the stability of every pose) on the same cluster, and prints both answers and the ratio.

Usage::

    python benchmarks/bench_optimize.py [--seeds 5] [--workers 2] [--long] [--reach]
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from handsynth.optimize import load_spec
from handsynth.optimize import run as optimize
from handsynth.sweep import run as sweep
from handsynth.sweep.runner import cluster

GRID_SPEC = {
    "sweep": {"name": "table1-or0.3-kr4", "grid": "paper", "limits": "paper", "outputs": ["counts"]},
    "fixed": {"alpha": "pi/3", "beta": "pi/3", "or": 0.3, "kr": 4},
    "axes": {
        "pr": {"start": 1.0, "stop": 2.5, "step": 0.25},
        "l": {"start": 0.3, "stop": 0.7, "step": 0.1},
        "tr": {"start": 0.6, "stop": 1.2, "step": 0.1},
    },
}
PAPER_GRID_WORKSPACES = 6125


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--long", action="store_true", help="also time 2,000 evaluations of paper-all-ua")
    ap.add_argument("--reach", action="store_true", help="time paper-table1-reach against paper-table1-held only")
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, {args.workers} workers")
    if args.reach:
        reach_against_held(args.workers)
        return
    spec = load_spec("paper-table1-ua-continuous")
    with tempfile.TemporaryDirectory() as tmp, cluster(None, args.workers, "fast") as (client, _):
        t0 = time.perf_counter()
        grid = sweep(GRID_SPEC, Path(tmp) / "grid", client=client)
        t_grid = time.perf_counter() - t0
        top = grid.sort_values("under_actuated", ascending=False).iloc[0]
        target = int(top["under_actuated"])
        print(
            f"grid (Or 0.3, Kr 4): {len(grid)} workspaces in {t_grid:.1f} s; best {target:,} at "
            f"Pr {top['pr']:g}, l {top['l']:g}, Tr {top['tr']:g}"
        )
        print(f"\n{'seed':>4} {'best':>8} {'vs grid':>8} {'evals to reach':>15} {'~s to reach':>11} {'s total':>8}")
        reached, evals_needed = 0, []
        for seed in range(1, args.seeds + 1):
            t0 = time.perf_counter()
            res = optimize(spec, Path(tmp) / f"seed{seed}", client=client, seed=seed, plots=False)
            total = time.perf_counter() - t0
            v = res.history["obj_under_actuated"].to_numpy(float).copy()
            v[~res.history["feasible"].to_numpy(bool)] = -np.inf
            hit = np.flatnonzero(np.maximum.accumulate(v) >= target)
            best = float(np.max(v))
            if len(hit):
                n = int(hit[0]) + 1
                reached += 1
                evals_needed.append(n)
                # Seconds to reach, pro rata of the run's wall time (generations cost alike).
                t_reach = total * n / len(v)
                print(f"{seed:>4} {best:>8,.0f} {best / target - 1:>+8.1%} {n:>15,} {t_reach:>11.1f} {total:>8.1f}")
            else:
                print(f"{seed:>4} {best:>8,.0f} {best / target - 1:>+8.1%} {'not reached':>15} {'-':>11} {total:>8.1f}")
        print(f"\nreached the grid's best within {spec.budget} evaluations in {reached} of {args.seeds} seeds")
        if evals_needed:
            med = float(np.median(evals_needed))
            print(
                f"median evaluations to reach: {med:,.0f} = {med / len(grid):.0%} of the grid's {len(grid)} "
                f"workspaces at Or 0.3 and Kr 4, {med / PAPER_GRID_WORKSPACES:.1%} of Table 1's "
                f"{PAPER_GRID_WORKSPACES:,}"
            )
        if args.long:
            long = load_spec("paper-all-ua")
            t0 = time.perf_counter()
            res = optimize(long, Path(tmp) / "long", client=client, budget=2000, plots=False)
            s = time.perf_counter() - t0
            print(
                f"\npaper-all-ua, 2,000 evaluations on the paper grid with {args.workers} workers: {s:.1f} s "
                f"({s / 2000 * 1e3:.0f} ms an evaluation); best {res.best['obj_under_actuated']:,.0f}"
            )


def reach_against_held(workers: int) -> None:
    """``--reach``: the two shipped 150-evaluation specs on one cluster, timed."""
    with tempfile.TemporaryDirectory() as tmp, cluster(None, workers, "fast") as (client, _):
        seconds = {}
        for name, metric in (("paper-table1-held", "held"), ("paper-table1-reach", "reached")):
            spec = load_spec(name)
            t0 = time.perf_counter()
            res = optimize(spec, Path(tmp) / name, client=client, plots=False)
            seconds[name] = time.perf_counter() - t0
            b = res.best
            print(f"{name}: {len(res.history):,} evaluations in {seconds[name]:.1f} s; best {metric} "
                  f"{b[metric]:,.0f} at Pr {b['pr']:.4g}, l {b['l']:.4g}, Tr {b['tr']:.4g}")  # fmt: skip
        ratio = seconds["paper-table1-reach"] / seconds["paper-table1-held"]
        print(f"reach / held: {ratio:.2f} (the 30-minute target: {seconds['paper-table1-reach'] / 1800:.1%} of it)")


if __name__ == "__main__":
    main()
