"""Reach without walls against the grid's reach, in one run (issue 30 item 5: the reach of a
six-input paper design without walls in at most 30 s).

Usage: ``python benchmarks/bench_lattice.py [--grid paper] [--check 1000] [--rounds 2]``.

For the symmetric hand of §5.4 and Table 3's best (kp 100, the default start): the grid method
(``reachable(method="grid", rays=0)``, M5 on the grid) and the lattice (``method="lattice"``, M11)
with ``check=0`` and with ``--check`` cells checked by continuation; min of ``--rounds``. Prints
the reached cells, the grid part, the ranges and the ratios lattice / grid.
"""

from __future__ import annotations

import argparse
import platform
import time

import handsynth as hs
from handsynth import manipulate as mp
from handsynth.hands.handfile import load_hand


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", default="paper")
    ap.add_argument("--check", type=int, default=1000)
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args()
    grid = hs.get_grid(args.grid)
    print(f"machine: {platform.machine()}, Python {platform.python_version()}; grid {grid.name}, kp 100, "
          f"min of {args.rounds}")  # fmt: skip
    best_hf = load_hand("paper-table3-best")
    for name, hand, params in (("symmetric", hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS),
                               ("Table 3's best", best_hf.hand, best_hf.params())):  # fmt: skip
        mp.reachable(hand, params=params, grid=hs.get_grid("tiny"), kp=100.0, method="lattice", check=2)  # warm
        runs = {"grid": {"method": "grid", "rays": 0}, "lattice": {"method": "lattice", "check": 0},
                f"lattice, check {args.check}": {"method": "lattice", "check": args.check}}  # fmt: skip
        best, out = {}, {}
        for key, kw in runs.items():
            for _ in range(args.rounds):
                t0 = time.perf_counter()
                r = mp.reachable(hand, params=params, grid=grid, kp=100.0, **kw)
                best[key] = min(best.get(key, float("inf")), time.perf_counter() - t0)
            out[key] = r
        g, lat = out["grid"], out[f"lattice, check {args.check}"]
        s = lat.lattice.summary()
        rg, rl = g.ranges(), lat.ranges()
        checked, ratio = best[f"lattice, check {args.check}"], best["lattice"] / best["grid"]
        print(f"{name}: grid {g.n:,} cells in {best['grid']:.2f} s; lattice {lat.n:,} cells "
              f"({s['inside_base_grid']:,} the grid's) in {best['lattice']:.2f} s ({ratio:.1f}x), "
              f"with the check {checked:.2f} s ({s['confirmed']:,} of {s['checked']:,} reached)")  # fmt: skip
        for k in ("x", "y", "z", "tilt", "spin"):
            print(f"    {k:<5} grid {rg[k][0]:+8.3f} .. {rg[k][1]:+8.3f}   "
                  f"lattice {rl[k][0]:+8.3f} .. {rl[k][1]:+8.3f}")  # fmt: skip
        print(f"    lattice {s['lattice']['positions']:,} x {s['lattice']['orientations']:,}, {s['rounds']} rounds, "
              f"volume {s['position_volume']:.4f} L^3, capped {s['capped'] or 'nothing'}")  # fmt: skip
        ends = "; ".join(f"{d} {', '.join(f'{k} {v}' for k, v in r_.items())}" for d, r_ in s["limits"].items())
        print(f"    ends: {ends}")


if __name__ == "__main__":
    main()
