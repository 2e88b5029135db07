"""One lattice boundary cell held in MuJoCo after its path (issue 39 item 36, open).

Usage: ``MUJOCO_GL=egl python benchmarks/hold_cell.py [--cell 16946] [--direction +y] [--mu-factor 1 2]
[--hold 0.3 1.0]``.

The symmetric hand (§5.4, kp 100 k2) on the paper grid's lattice (``reachable(method="lattice")``
with every cell checked by continuation, about 3 minutes): the cell's model path
(:func:`handsynth.manipulate.path_to`, 10 steps a lattice edge) is replayed as
``benchmarks/replay_lattice.py`` replays it (rigid contacts, tips of 0.001 L, 0.03 s a step),
then its last commands are held ``--hold`` seconds, with MuJoCo's friction at ``--mu-factor``
times the model's. Prints the cell's pose, joint angles and kp* (the stability model's), the
``--direction``'s ten boundary cells' kp*, and each replay's end and held errors.

Measured 2026-12-25 (x86-64, 2 cores, MuJoCo 4.2.0): cell 16946 (+y) ends within 0.135 % L and
0.29 deg of the model's pose, and is lost while held (1,046 % L and 81 deg after 0.3 s); with
MuJoCo's friction doubled it is still lost (24 % L, 91 deg), so the cone is not it (the export's
cones are elliptic). No joint is near its range. kp* is 96.5 (held at 100 by 3.5 %), but the kept
+y cells 31512 and 15294 have kp* 99.1 and 98.9: the servos' margin alone does not tell them apart.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace

import numpy as np

import handsynth as hs
from handsynth import manipulate as mp
from handsynth.hands.actuation import INDEPENDENT
from handsynth.interop.mujoco_replay import replay_path
from handsynth.manipulate.lattice import extreme_cells
from handsynth.model.stability import grasp_stability
from handsynth.model.statics import pose_statics

KP = 100.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cell", type=int, default=16946)
    ap.add_argument("--direction", default="+y")
    ap.add_argument("--mu-factor", type=float, nargs="+", default=[1.0, 2.0])
    ap.add_argument("--hold", type=float, nargs="+", default=[0.3, 1.0])
    args = ap.parse_args()
    hand, params, options = hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, hs.ModelOptions()
    t0 = time.perf_counter()
    r = mp.reachable(hand, params=params, kp=KP, grid=hs.get_grid("paper"), method="lattice", check=10**9)
    print(f"lattice: {r.n:,} cells, the check reached {r.lattice.confirmed:,}, {time.perf_counter() - t0:.0f} s")
    k = args.cell
    p, R = r.p[k][None], r.R[k][None]
    q = np.degrees(pose_statics(hand, params, options, p, R)["q"][0])
    kp_star = float(grasp_stability(hand, params, options, p, R).kp_star[0])
    print(
        f"cell {k}: p {np.round(r.p[k], 4).tolist()}, joint angles (deg) {np.round(q, 1).tolist()}, kp* {kp_star:.2f}"
    )
    ks = extreme_cells(r.lattice, args.direction, 10)
    stars = grasp_stability(hand, params, options, r.p[ks], r.R[ks]).kp_star
    print(f"{args.direction} boundary cells, kp*: " + ", ".join(f"{c} {s:.1f}" for c, s in zip(ks, stars, strict=True)))
    traj = mp.path_to(hand, r, k, params=params, steps=10)
    print(f"model path: {traj.steps} steps, {traj.stop}; at its end friction margin {traj.margin[-1]:.3f}, "
          f"smallest eigenvalue {traj.min_eigenvalue[-1]:.3f} k2")  # fmt: skip
    for factor in args.mu_factor:
        for hold in args.hold:
            res = replay_path(hand, traj, replace(params, mu=factor * params.mu), options, KP, INDEPENDENT,
                              seconds_per_step=0.03, contacts="rigid", tip_radius=0.001, hold=hold)  # fmt: skip
            print(f"MuJoCo mu x{factor:g}, held {hold:g} s: at the path's end {100 * res.pos_error[-1]:.3f} % L "
                  f"{math.degrees(res.angle_error[-1]):.2f} deg; after the hold {100 * res.hold_pos_error:.3f} % L "
                  f"{math.degrees(res.hold_angle_error):.2f} deg")  # fmt: skip


if __name__ == "__main__":
    main()
