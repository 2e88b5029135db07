"""Population entry point (issue 13): 64 geometries in one call against one by one, same run.

64 designs (Pr 1 ... 2.5 x l 0.3 ... 0.7, 8 x 8; Or 0.3, alpha = beta = pi/3; one (Kr, Tr)
each) on the paper grid: ``evaluate`` one after another (each design parallel inside its
kernels on every core) against ``evaluate_population`` (designs in parallel, one kernel
thread each). Counts are asserted identical. Min of ``--repeat`` runs, alternating.

Usage::

    python benchmarks/bench_population.py [--repeat 3] [--grid paper]
"""

from __future__ import annotations

import argparse
import itertools
import os
import platform
import time

import numpy as np

from handsynth import HandDesign, ManipulationParams, get_grid
from handsynth.design import ModelOptions
from handsynth.engines import evaluate, evaluate_population


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--grid", default="paper")
    args = ap.parse_args()
    import numba

    g, o = get_grid(args.grid), ModelOptions()
    designs = [HandDesign(Pr=pr, l=l, Or=0.3)
               for pr, l in itertools.product(np.linspace(1.0, 2.5, 8), np.linspace(0.3, 0.7, 8))]  # fmt: skip
    params = [[ManipulationParams(Kr=4, Tr=0.8)] for _ in designs]
    evaluate(designs[0], params[0], g, o, detail=False)
    serial, population = [], []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        ser = [evaluate(d, p, g, o, detail=False) for d, p in zip(designs, params, strict=True)]
        serial.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        pop = evaluate_population(designs, params, g, o)
        population.append(time.perf_counter() - t0)
        assert all(a[0].counts() == b[0].counts() for a, b in zip(ser, pop, strict=True))
    ts, tp = min(serial), min(population)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Numba threading layer {numba.threading_layer()}; grid {g.name}")  # fmt: skip
    print(f"64 designs one by one: {ts:.2f} s ({ts / 64 * 1e3:.1f} ms a design); in one population call: "
          f"{tp:.2f} s; ratio {tp / ts:.2f} (target <= 0.90); counts identical")  # fmt: skip


if __name__ == "__main__":
    main()
