"""Benchmark of the stability computation (issue 20) against the under-actuated evaluation.

Usage: ``python benchmarks/bench_stability.py [--grid paper] [--servo 100]``. For the
symmetric hand (§5.4) on the paper grid, in one run: the fast engine's evaluation
(``detail=False``, min of 5), then :func:`handsynth.stability.grasp_stability` on its
under-actuated poses (the reference engine, NumPy) without and with servo margins, as
ratios to the evaluation, and where the stability's time goes (the statics recomputed pose
by pose, the reduced Hessian, its eigenvalues, ``kp*``, the margins).
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

import handsynth as hs
from handsynth.engines.fast_engine import warm_up
from handsynth.stability import _margins, critical_stiffness, grasp_stability, reduced_hessian
from handsynth.statics import pose_statics


def best(fn, n=3):
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grid", default="paper")
    ap.add_argument("--servo", type=float, default=100.0)
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"NumPy {np.__version__}")  # fmt: skip
    warm_up()
    grid = hs.get_grid(args.grid)
    d, m, o = hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, hs.ModelOptions()
    t_ua, res = best(lambda: hs.workspace(d, m, grid, o, detail=False), 5)
    idx = res.kinematics.pose_index[res.under]
    n_o = grid.n_orientations
    p, R = grid.positions[idx // n_o], grid.rotations[idx % n_o]
    print(f"symmetric hand, grid {grid.name}: {res.under_actuated:,} under-actuated poses")
    print(f"  under-actuated evaluation (fast engine, detail=False): {t_ua:.4f} s")
    t_s, s = best(lambda: grasp_stability(d, m, o, p, R))
    t_m, _ = best(lambda: grasp_stability(d, m, o, p, R, servo_stiffness=args.servo), 1)
    print(f"  stability + kp* (+ force-control margins), reference engine: {t_s:.3f} s = {t_s / t_ua:.1f}x "
          f"(target <= 2x)")  # fmt: skip
    print(f"  the same with margins at kp = {args.servo:g}: {t_m:.3f} s = {t_m / t_ua:.1f}x")
    # Where the time goes.
    t0 = time.perf_counter()
    st = pose_statics(d, m, o, p, R)
    t1 = time.perf_counter()
    terms = reduced_hessian(d, m, o, st, p)
    t2 = time.perf_counter()
    np.linalg.eigh(terms["H_r"])
    t3 = time.perf_counter()
    kp_star = critical_stiffness(terms["H_r"], terms["P"], o.stability_tol)
    t4 = time.perf_counter()
    k = np.arange(min(len(p), 4096))
    part = {key: v[k] for key, v in terms.items()}
    sub = {key: v[k] for key, v in st.items()}
    _margins(terms["H_r"][k] + args.servo * terms["P"][k], part, sub, m.k2, m.mu, args.servo, kp_star[k] < args.servo)
    t5 = time.perf_counter()
    scale = len(p) / len(k)
    print("  where the time goes (one pass):")
    print(f"    statics recomputed pose by pose (pose_statics): {t1 - t0:.3f} s")
    print(f"    reduced Hessian and servo term (S3-S9):          {t2 - t1:.3f} s")
    print(f"    eigenvalues of H_r:                              {t3 - t2:.3f} s")
    print(f"    kp* (S10):                                       {t4 - t3:.3f} s")
    print(f"    margins at kp (S11-S12), all poses (from {len(k):,}): {(t5 - t4) * scale:.3f} s")
    print(f"  stable {int(s.stable.sum()):,}, kp* median {np.median(s.kp_star[s.equilibrium]):.4g}")


if __name__ == "__main__":
    main()
