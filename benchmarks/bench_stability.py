"""Benchmark of the stability computation (issue 20) against the under-actuated evaluation.

Usage: ``python benchmarks/bench_stability.py [--grid paper] [--servo 100] [--repeat 10]``.
For the symmetric hand (§5.4) on the paper grid, in one run: the fast engine's evaluation
(``detail=False``) and its stability (``WorkspaceResult.stability``: stable, ``kp*``,
force-control margins; then with the mode, ``detail=True``; then with the servo margins),
timed alternately, min of ``--repeat`` (median in brackets), as ratios to the evaluation;
then the reference engine (:func:`handsynth.model.stability.grasp_stability`, one run) and where
its time goes. It also **asserts** that both engines take the same decisions pose by pose
(stable, held at five servo stiffnesses) and give ``kp*`` to 1e-9 on the paper grid for the
symmetric hand, Table 3's best and a low-``Kr`` design with force-control-stable poses.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

import handsynth as hs
from handsynth.engines.fast_engine import warm_up
from handsynth.engines.fast_stability import grasp_stability_fast
from handsynth.model.stability import _margins, critical_stiffness, grasp_stability, reduced_hessian
from handsynth.model.statics import pose_statics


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
    ap.add_argument("--repeat", type=int, default=10)
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"NumPy {np.__version__}")  # fmt: skip
    warm_up()
    grid = hs.get_grid(args.grid)
    d, m, o = hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, hs.ModelOptions()
    res = hs.workspace(d, m, grid, o, detail=False)
    idx = res.kinematics.pose_index[res.under]
    grasp_stability_fast(d, m, o, grid, idx[:10], args.servo, detail=True)  # compiled (or loaded) first
    runs = {
        "evaluation": lambda: hs.workspace(d, m, grid, o, detail=False),
        "stability": lambda: grasp_stability_fast(d, m, o, grid, idx),
        "detail": lambda: grasp_stability_fast(d, m, o, grid, idx, detail=True),
        "servo": lambda: grasp_stability_fast(d, m, o, grid, idx, args.servo),
    }
    times: dict[str, list[float]] = {k: [] for k in runs}
    for _ in range(args.repeat):  # alternately, so that a slow spell of the machine hits all
        for name, fn in runs.items():
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
    t_ua = min(times["evaluation"])
    print(f"symmetric hand, grid {grid.name}: {res.under_actuated:,} under-actuated poses; min of {args.repeat} "
          "[median]")  # fmt: skip
    labels = {
        "evaluation": "under-actuated evaluation (fast engine, detail=False)",
        "stability": "stability + kp* + force-control margins (fast)",
        "detail": "the same with the smallest eigenvalue and its mode",
        "servo": f"the same with the servo margins at kp = {args.servo:g}",
    }
    for name, label in labels.items():
        t = times[name]
        target = " (target <= 2x)" if name == "stability" else ""
        print(f"  {label}: {min(t):.4f} s [{np.median(t):.4f}] = {min(t) / t_ua:.2f}x{target}")
    n_o = grid.n_orientations
    p, R = grid.positions[idx // n_o], grid.rotations[idx % n_o]
    t_s, s = best(lambda: grasp_stability(d, m, o, p, R), 1)
    t_m, _ = best(lambda: grasp_stability(d, m, o, p, R, kp=args.servo), 1)
    print(f"  reference engine: stability + kp* (+ force-control margins) {t_s:.3f} s = {t_s / t_ua:.1f}x; "
          f"with margins at kp = {args.servo:g}: {t_m:.3f} s = {t_m / t_ua:.1f}x")  # fmt: skip
    _same_decisions(grid, args.servo)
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


def _same_decisions(grid, kp: float) -> None:
    """Both engines, pose by pose, on three designs: the same stable and held decisions."""
    o = hs.ModelOptions()
    cases = [("symmetric", hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS),
             ("Table 3 best", hs.HandDesign(Pr=1.25, l=0.5, Or=0.3), hs.ManipulationParams(Kr=4, Tr=0.8)),
             ("Pr 1.5, l 0.5, Or 0.5, Kr 1, Tr 1.3", hs.HandDesign(Pr=1.5, l=0.5, Or=0.5),
              hs.ManipulationParams(Kr=1, Tr=1.3))]  # fmt: skip
    n_o = grid.n_orientations
    for label, d, m in cases:
        res = hs.workspace(d, m, grid, o, detail=False)
        idx = res.kinematics.pose_index[res.under]
        fast = grasp_stability_fast(d, m, o, grid, idx, kp)
        ref = grasp_stability(d, m, o, grid.positions[idx // n_o], grid.rotations[idx % n_o], kp)
        assert (fast.stable == ref.stable).all(), label
        for k in (10.0, 30.0, 60.0, kp, 500.0):
            assert (fast.held(k) == ref.held(k)).all(), (label, k)
        fin = np.isfinite(ref.kp_star)
        assert (np.isfinite(fast.kp_star) == fin).all()
        gap = np.abs(fast.kp_star[fin] - ref.kp_star[fin]) / np.maximum(1.0, ref.kp_star[fin])
        assert gap.max() < 1e-9, (label, gap.max())
        print(f"  same decisions, both engines, {label}: {len(idx):,} poses, {int(ref.stable.sum())} stable, "
              f"{int(ref.held(kp).sum()):,} held at kp = {kp:g}; largest kp* difference {gap.max():.1e}")  # fmt: skip


if __name__ == "__main__":
    main()
