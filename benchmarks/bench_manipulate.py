"""Benchmark of quasi-static manipulation (issue 22): a 1,000-step path and the reachable
workspaces, against the reference solver in the same run.

Usage: ``python benchmarks/bench_manipulate.py [--repeat 5] [--grid paper]``.

- A 1,000-step path of the symmetric hand (``t1=0.1,t2=-0.05,m1=0.05`` over 1,000 steps) from
  its central grasp, by the fast solver (the compiled linearization) and by the NumPy reference:
  min of ``--repeat`` (median in brackets), the ratio, the share spent in the per-step checks
  (the reference statics and stability, the same in both). It **asserts** that both give the
  same poses to 1e-9.
- The reachable workspace of the six-input symmetric hand on ``--grid`` (the static
  workspace, its stability, the neighbour graph and 12 check runs), and of the coupled Model O
  (3 rounds of 64 continuation runs of 1 rad in steps of 0.01).
Targets: the path under 1 s, the six-input reach under 10 s, the coupled one under 60 s.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np

import handsynth as hs
from handsynth import manipulate as mp
from handsynth.hands.actuation import INDEPENDENT
from handsynth.hands.handfile import load_hand

PATH = "t1=0.1,t2=-0.05,m1=0.05@1000"


def timed(fn, n):
    times, out = [], None
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--grid", default="paper")
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"NumPy {np.__version__}")  # fmt: skip
    hand = hs.SYMMETRIC_HAND
    g = mp.start_grasp(hand)
    mp.follow(hand, g, "t1=0.01@5")  # compile or load the kernel
    fast = timed(lambda: mp.follow(hand, g, PATH, engine="fast"), args.repeat)
    ref = timed(lambda: mp.follow(hand, g, PATH, engine="numpy"), max(1, args.repeat // 2))
    a, b = fast[2], ref[2]
    assert a.steps == b.steps == 1000 and a.stop == b.stop, (a.stop, b.stop)
    gap = float(np.abs(a.p - b.p).max())
    assert gap < 1e-9, gap
    sys_ = mp.system._System(hand, hs.SYMMETRIC_PARAMS, hs.ModelOptions(), mp.DEFAULT_KP, INDEPENDENT, "fast")
    checks = timed(lambda: mp.checks._validate(sys_, a.p, a.R, a.u), args.repeat)[0]
    print(f"\n1,000-step path ({PATH}), {a.steps} steps, stop: {a.stop}, Newton iterations "
          f"{a.iterations[1:].mean():.2f} a step")  # fmt: skip
    print(f"  fast solver      {fast[0]:.3f} s [{fast[1]:.3f}]   (target < 1 s)")
    print(f"  reference solver {ref[0]:.3f} s [{ref[1]:.3f}]   ratio {ref[0] / fast[0]:.1f}x")
    print(f"  of which the per-step checks (both): {checks:.3f} s; fast vs reference poses agree to {gap:.1e}")

    grid = hs.get_grid(args.grid)
    mp.reachable(hand, grid=hs.get_grid("coarse"))  # warm: kernels loaded
    six = timed(lambda: mp.reachable(hand, grid=grid), max(1, args.repeat // 2))
    r = six[2]
    print(f"\nreachable, symmetric hand (six inputs), {grid.name} grid: {six[0]:.2f} s [{six[1]:.2f}] "
          f"(target < 10 s)")  # fmt: skip
    print(f"  reached {r.n:,} of {r.valid:,} held ({r.under_actuated:,} under-actuated, {r.stable} stable); "
          f"check: {100 * r.agreement:.1f} % of the runs' steps on held grid poses in the set, "
          f"{100 * r.off_grid:.1f} % between held poses")  # fmt: skip
    hf = load_hand("yale-model-o-coupled-paper-ranges")
    opt = hs.ModelOptions(limits=hf.limits) if hf.limits is not None else hs.ModelOptions()
    cpl = timed(lambda: mp.reachable(hf.hand, params=hf.params(), options=opt, actuation=hf.actuation, grid=grid),
                max(1, args.repeat // 2))  # fmt: skip
    r = cpl[2]
    steps = sum(t.steps for t in r.rays)
    print(f"\nreachable, Yale Model O with its couplings (4 inputs), 3 x 64 runs: {cpl[0]:.2f} s [{cpl[1]:.2f}] "
          f"(target < 60 s)")  # fmt: skip
    print(
        f"  {r.n:,} samples ({steps:,} steps), {len(np.unique(r.grid_cells)):,} grid cells; runs ended "
        + ", ".join(f"{k} {v}" for k, v in r.summary()["ray_stops"].items())
    )


if __name__ == "__main__":
    main()
