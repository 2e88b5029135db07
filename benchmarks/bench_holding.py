"""Benchmark of the stability predictions (issue 20) against MuJoCo: which poses are held.

Usage: ``python benchmarks/bench_holding.py [--samples 50] [--grid paper] [--seconds 1]``.
For the symmetric hand (§5.4), Table 3's best (eq. 15), the i-HY and the Yale Model O, it
draws ``--samples`` under-actuated poses (seeded), computes each pose's stability and
critical servo stiffness ``kp*`` (``handsynth.model.stability``), and holds each in MuJoCo for
``--seconds`` (``handsynth.interop.mujoco_check.check_holding``): under force control, and
under position servos at 0.5, 0.8, 1.25 and 2 times ``kp*``. A pose is held when the
object drifts less than 1 % of the finger length and turns less than 2 degrees. Then the
push test (``check_push``): ``--push`` poses held by servos of ``--push-kp`` k2 are pushed
in the predicted weakest direction by 0.8 and 1.2 times the predicted force margin; the
grasp fails when a contact reaches its friction limit or is lost, or a tendon goes slack.
Prints, per hand and group, the poses, the share held (failed) and the share that agrees
with the prediction. Then the growth test (``check_growth``): for ``--growth`` poses, the
rate at which the predicted-unstable poses leave under force control (a least-squares fit of
``ln`` drift between 1e-4 and 1e-2 finger lengths) against the growth rate of the negative
eigenvalue with MuJoCo's own mass matrix and damping: the median and range of
measured / predicted (the issue's target: median within 30 %).

``--pads R`` (issue 29, item 5): every hand with fingertip pads of radius ``R`` (finger lengths)
on every finger, the predictions from the rolling stability (docs/model.md M9) and MuJoCo's
exported model with the pads as its tip spheres, for the holding, the push (the margins with
rolling, M10) and the growth tests.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

import handsynth as hs
from handsynth.hands.handfile import load_hand
from handsynth.interop.mujoco_check import check_growth, check_holding, check_push
from handsynth.model.kinematics import as_hand

HANDS = {
    "symmetric (§5.4)": ("paper-symmetric", hs.SYMMETRIC_PARAMS),
    "Table 3 best (eq. 15)": ("paper-table3-best", hs.ManipulationParams(Kr=4, Tr=0.8)),
    "i-HY": ("ihy", hs.SYMMETRIC_PARAMS),
    "Yale Model O": ("yale-model-o-paper-ranges", hs.SYMMETRIC_PARAMS),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=50, help="poses a hand for the holding test (0: none)")
    ap.add_argument("--grid", default="paper")
    ap.add_argument("--seconds", type=float, default=1.0)
    ap.add_argument("--factors", type=float, nargs="+", default=[0.5, 0.8, 1.25, 2.0], help="servo stiffness / kp*")
    ap.add_argument("--push", type=int, default=20, help="poses a hand for the push test (0: none)")
    ap.add_argument("--push-kp", type=float, default=400.0, help="servo stiffness of the push test (units of k2)")
    ap.add_argument("--growth", type=int, default=20, help="poses a hand for the growth-rate test (0: none)")
    ap.add_argument("--pads", type=float, default=0.0, help="fingertip pads of this radius on every finger (L)")
    args = ap.parse_args()
    import mujoco

    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"MuJoCo {mujoco.__version__}")  # fmt: skip
    print(f"{args.samples} under-actuated poses a hand, grid {args.grid}, held for {args.seconds:g} s"
          + (f", pads of {args.pads:g} L (the rolling stability and margins, M9-M10)" if args.pads else "")
          + "\n")  # fmt: skip
    print(f"{'hand':<24}{'group':<36}{'poses':>6}{'held':>7}{'agrees':>8}")
    for label, (name, params) in HANDS.items():
        hf = load_hand(name)
        options = hs.ModelOptions(limits=hf.limits) if hf.limits is not None else hs.ModelOptions()
        hand = as_hand(hf.hand).with_pads(args.pads) if args.pads else hf.hand
        t0 = time.perf_counter()
        if args.samples:
            check = check_holding(hand, params, options, args.grid, samples=args.samples, settle=args.seconds,
                                  factors=tuple(args.factors))  # fmt: skip
            for g in check.groups:
                agrees = float(np.mean(g.held == (g.margin == 1.0))) if g.n else float("nan")
                print(f"{label:<24}{g.name:<36}{g.n:>6}{g.held_share:>7.0%}{agrees:>8.0%}")
            print(f"{'':<24}({time.perf_counter() - t0:.1f} s)")
        if args.push:
            t0 = time.perf_counter()
            pushed = check_push(hand, params, options, args.grid, samples=args.push, kp=args.push_kp,
                                factors=(0.8, 1.2))  # fmt: skip
            control = pushed.pop(0.0)
            print(f"{label:<24}{'unpushed control: failed (left out)':<36}{len(control):>6}{control.mean():>7.0%}")
            for f, failed in pushed.items():
                failed = failed[~control]
                want = f > 1
                agrees = float(np.mean(failed == want)) if len(failed) else float("nan")
                what = f"push {f:g} x margin (kp {args.push_kp:g}): failed"
                print(f"{label:<24}{what:<36}{len(failed):>6}{failed.mean() if len(failed) else float('nan'):>7.0%}"
                      f"{agrees:>8.0%}")  # fmt: skip
            print(f"{'':<24}({time.perf_counter() - t0:.1f} s)")
        if args.growth:
            t0 = time.perf_counter()
            g = check_growth(hand, params, options, args.grid, samples=args.growth)
            r = g["ratio"][np.isfinite(g["ratio"])]
            print(f"{label:<24}{'growth rate, measured / predicted':<36}{len(r):>6}  median {np.median(r):.2f}, "
                  f"range {r.min():.2f}-{r.max():.2f}; predicted {np.nanmin(g['predicted']):.0f}-"
                  f"{np.nanmax(g['predicted']):.0f} /s ({time.perf_counter() - t0:.1f} s)")  # fmt: skip


if __name__ == "__main__":
    main()
