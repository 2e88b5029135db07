"""Benchmark of the sweep runner (issue 4): the paper's Table 1 under-actuated sweep.

Usage: ``python benchmarks/bench_sweep.py [SPEC] [--workers 1 2]`` (``make bench-sweep``).
Prints, for ``sweeps/paper-table1-ua.toml`` (175 units, 6,125 under-actuated workspaces on
the paper grid) by default:

- the bare kernel: every unit evaluated in this process, one after another, with all
  threads (no Dask, no store) — the arithmetic the sweep needs;
- the Dask runner with a local cluster of 1 and of 2 worker processes (fresh result folders,
  cluster start-up included): seconds, units per second, overhead over the bare kernel,
  and the scaling from 1 to 2 workers;
- with ``--cluster``: the same sweep on a cluster started as users start one (``dask
  scheduler`` and two ``dask worker`` processes, loopback), one worker SIGKILLed when half
  the units are done and another started; its time beside the local 2-worker run's, and
  whether its rows are the local run's, none twice, none missing;
- the best designs beside the paper's eqs. (14) and (15).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

from handsynth.engines.fast_engine import warm_up
from handsynth.sweep import evaluate_unit, load_spec, run

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("spec", nargs="?", default=str(ROOT / "sweeps" / "paper-table1-ua.toml"))
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--cluster", action="store_true", help="also run it on dask scheduler/worker processes")
    args = ap.parse_args()
    spec = load_spec(args.spec)
    units = spec.units()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"spec {spec.name}: {len(units)} units, {spec.n_workspaces:,} workspaces, grid {spec.grid}")
    warm_up()

    t0 = time.perf_counter()
    spec_dict = spec.to_dict()
    rows = [r for u in units for r in evaluate_unit(u, spec_dict)]
    bare = time.perf_counter() - t0
    print(
        f"\nbare kernel, in process, all threads: {bare:.1f} s  ({len(units) / bare:.1f} units/s, "
        f"{len(rows) / bare:.0f} workspaces/s)"
    )

    times, tables = {}, {}
    for n in args.workers:
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            df = tables[n] = run(spec, out, workers=n)
            times[n] = time.perf_counter() - t0
        assert len(df) == spec.n_workspaces
        print(
            f"dask runner, {n} worker(s): {times[n]:.1f} s  ({len(units) / times[n]:.1f} units/s; "
            f"overhead over the bare kernel {times[n] / bare - 1:+.0%})"
        )
    if 1 in times and 2 in times:
        print(f"scaling 1 -> 2 workers: {times[1] / times[2]:.2f}x")
    if args.cluster:
        _on_a_cluster(spec, df, times.get(2))

    best = df.sort_values("under_actuated", ascending=False).head(5)
    print("\nbest under-actuated (paper eq. 15: 52,441 at Pr 1.25, l 0.5, Or 0.3, Kr 4, Tr 0.8; 52,321 at Tr 0.9):")
    print(best[["pr", "l", "or", "kr", "tr", "fully_actuated", "under_actuated"]].to_string(index=False))
    fa = df.drop_duplicates(subset=["pr", "l", "or"]).sort_values("fully_actuated", ascending=False).head(5)
    print("\nbest fully actuated (paper eq. 14: 124,451 at Pr 1.5, l 0.4, Or 0.3; 122,914 at Pr 1.25):")
    print(fa[["pr", "l", "or", "fully_actuated"]].to_string(index=False))


def _on_a_cluster(spec, local: pd.DataFrame, local_seconds: float | None) -> None:
    sys.path.insert(0, str(ROOT))
    from tests.dask_processes import DaskProcesses

    key = ["pr", "l", "or", "kr", "tr"]
    cols = [*key, "kinematic", "fully_actuated", "under_actuated", "ua_centroid_x", "ua_centroid_z"]
    want = local.sort_values(key)[cols].reset_index(drop=True)
    for kill in (False, True):
        with tempfile.TemporaryDirectory() as tmp:
            procs = DaskProcesses(Path(tmp) / "logs", n_workers=2)
            killed: list[int] = []

            def kill_at_half(done: int, total: int, kill=kill, killed=killed, procs=procs) -> None:
                if kill and done >= total // 2 and not killed:
                    killed.append(procs.kill_worker())
                    procs.add_worker()

            try:
                t0 = time.perf_counter()
                df = run(spec, Path(tmp) / "out", client=procs.client, progress=kill_at_half)
                seconds = time.perf_counter() - t0
            finally:
                procs.close()
        same = df.sort_values(key)[cols].reset_index(drop=True).equals(want)
        dup = df.duplicated(subset=key).sum()
        beside = f"; local 2-worker run {local_seconds:.1f} s ({seconds / local_seconds:.2f}x)" if local_seconds else ""
        what = "one SIGKILLed at half and another started" if kill else "none killed"
        print(f"dask scheduler + 2 dask workers, {what}: {seconds:.1f} s{beside}")
        print(f"  rows {len(df):,} (expected {spec.n_workspaces:,}), duplicated {dup}, "
              f"identical to the local run: {same}")  # fmt: skip


if __name__ == "__main__":
    main()
