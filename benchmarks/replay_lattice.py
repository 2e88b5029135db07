"""The lattice reach's boundary checked by MuJoCo, and the held cells it leaves out (issue 30 item 6).

Usage: ``MUJOCO_GL=egl python benchmarks/replay_lattice.py [--grid paper] [--cells 10] [--steps 10]
[--pace 0.03] [--contacts rigid] [--tip-radius 0.001] [--hold 0.3] [--left-out 20]
[--hands paper-symmetric,paper-table3-best] [--islands table3[2]]``.

For each hand (its hand file's Kr, Tr; servos of 100 k2): the reachable set without the grid's
walls (``reachable(method="lattice")``, docs/model.md M11). In each of the nine directions
(``+x ... -spin``, :data:`handsynth.manipulate.lattice.DIRECTIONS`) the ``--cells`` reached cells
farthest that way (:func:`~handsynth.manipulate.lattice.extreme_cells`) are each reached by the
model's continuation path from the central grasp (:func:`handsynth.manipulate.path_to`,
``--steps`` steps a lattice edge): the path the continuation check confirmed (``--check`` cells,
default all; the search tree's straight segments leave the held set for 10-15 % of the boundary
cells, where the check's retries go round), and the path's commands are replayed on the exported
MJCF with position servos (:func:`handsynth.interop.mujoco_replay.replay_path`, ``--pace``
simulated seconds a step), then held ``--hold`` seconds.

The replay is the rigid point-contact model's check only in that model's limit, so by default:
- ``--contacts rigid``: ten times finer steps and ten times stiffer contacts than the export's
  stiff setting (``mujoco_replay.RIGID_TIMESTEP``, ``RIGID_SOLREF``). With the export's soft
  contacts, or the stiff ones at MuJoCo's floor of two 0.2 ms steps, the contacts' compliance and
  a lightly loaded tip's chatter let the object creep off boundary equilibria the model holds
  (Table 3's best: 70 of 86 within the bound with stiff contacts);
- ``--tip-radius 0.001``: MuJoCo's tip spheres roll on the object where the model's points do
  not, and on these long paths (30-90 steps, up to 73 deg of turn) tips of 0.005 L turn the
  object 1.3-3.5 deg off the point model's pose (the rolling model, M7-M8, at 0.005 L predicts
  that turn; MuJoCo follows it within 0.8-1.7 deg).
Prints per direction: the cells, the model's paths that arrive, the replays whose object ends
within 2 % L and 2 deg of the cell, the largest end errors, and the replays whose object is still
within that bound after the hold.

Then the ``--left-out`` held cells of the lattice the set leaves out nearest the start, for each
hand and for the ``--islands`` designs (Table 3's rows by label: table3[2] leaves out 26 of its
held grid poses, more than any preset)
(:func:`handsynth.manipulate.left_out`): each one's island of held cells, how the poses walling
the island off fail (the path checks' kinds, counted), and a direct continuation attempt from the
nearest reached cell and how it ended.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import handsynth as hs
from handsynth import manipulate as mp
from handsynth.hands.actuation import INDEPENDENT
from handsynth.hands.handfile import load_hand
from handsynth.interop.mujoco_replay import CONTACTS, replay_path
from handsynth.manipulate.lattice import DIRECTIONS, extreme_cells

POS_TOL, ANGLE_TOL = 0.02, 2.0
"""The issue's bound: the object ends within 2 % L and 2 deg of the cell."""


def _hand(name: str):
    """A preset or hand file, or a published design by its label (``table3[2]``): ``(hand, params)``."""
    from handsynth.hands.published import paper_cases

    for c in paper_cases():
        if c.label == name:
            return c.design, c.params
    hf = load_hand(name)
    return hf.hand, hf.params()


def left_out_table(name: str, hand, params, r, n_left: int) -> None:
    t2 = time.perf_counter()
    lo = mp.left_out(hand, r, n_left, params=params)
    print(
        f"\nHeld cells {name}'s set leaves out, nearest the start ({len(lo)} shown, "
        f"{time.perf_counter() - t2:.1f} s):\n"
    )
    print(
        "| cell | centre (L) | tilt, spin (deg) | island (held cells) | its wall fails by (of the cells probed) "
        "| direct path from the nearest reached cell |"
    )
    print("|---|---|---|---|---|---|")
    for x in lo:
        wall = ", ".join(f"{k} {v}" for k, v in x["wall"].items())
        dr = x["direct"]
        direct = "arrives" if dr["arrived"] else f"stops after {dr['steps']} of 20 steps: {dr['stop']}"
        print(f"| {x['cell']} | {', '.join(f'{v:+.3f}' for v in x['p'])} | {x['tilt']:.2f}, {x['spin']:+.2f} | "
              f"{x['cells']} | {wall} ({x['wall_cells']} neighbours) | {direct} |")  # fmt: skip


def boundary(name: str, grid, cells: int, steps: int, pace: float, kp: float, n_left: int, contacts: str,
             check: int | None, tip_radius: float, hold: float) -> None:  # fmt: skip
    hand, params = _hand(name)
    t0 = time.perf_counter()
    r = mp.reachable(hand, params=params, kp=kp, grid=grid, method="lattice", check=check)
    lat = r.lattice
    print(f"\n### {name} (Kr {params.Kr:g}, Tr {params.Tr:g}, kp {kp:g} k2), grid {grid.name}: {r.n:,} cells "
          f"({lat.inside:,} inside the grid; the check reached {lat.confirmed:,} of {lat.checked:,}), "
          f"{time.perf_counter() - t0:.1f} s; MuJoCo: {contacts} contacts, tip spheres {tip_radius:g} L, "
          f"{pace:g} s a step, then {hold:g} s held\n")  # fmt: skip
    print(
        "| direction | cells | model arrives | MuJoCo within 2 % L, 2° | largest end error (% L / deg) "
        f"| still within {hold:g} s later | path steps |"
    )
    print("|---|---|---|---|---|---|---|")
    total = [0, 0, 0, 0]
    t1 = time.perf_counter()
    for d in DIRECTIONS:
        ks = extreme_cells(lat, d, cells)
        arrive = within = kept = 0
        worst_p = worst_a = 0.0
        n_steps = []
        for k in ks.tolist():
            traj = mp.path_to(hand, r, k, params=params, steps=steps)
            ok = traj.stop == "end of path" and np.abs(traj.p[-1] - r.p[k]).max() < 1e-6
            arrive += ok
            n_steps.append(traj.steps)
            if not ok:
                continue
            res = replay_path(hand, traj, params, hs.ModelOptions(), kp, INDEPENDENT, seconds_per_step=pace,
                              contacts=contacts, tip_radius=tip_radius, hold=hold)  # fmt: skip
            pe, ae = float(res.pos_error[-1]), math.degrees(float(res.angle_error[-1]))
            within += pe <= POS_TOL and ae <= ANGLE_TOL
            kept += res.hold_pos_error <= POS_TOL and math.degrees(res.hold_angle_error) <= ANGLE_TOL
            worst_p, worst_a = max(worst_p, pe), max(worst_a, ae)
        total = [total[0] + len(ks), total[1] + arrive, total[2] + within, total[3] + kept]
        print(f"| {d} | {len(ks)} | {arrive} | {within} | {100 * worst_p:.2f} / {worst_a:.2f} | {kept} | "
              f"{min(n_steps)}-{max(n_steps)} |")  # fmt: skip
    print(f"\n{total[0]} boundary cells: the model's path arrives at {total[1]}, MuJoCo's object ends within "
          f"{POS_TOL:.0%} L and {ANGLE_TOL:g} deg of {total[2]}, and is still there {hold:g} s later at {total[3]} "
          f"({time.perf_counter() - t1:.1f} s).")  # fmt: skip
    left_out_table(name, hand, params, r, n_left)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grid", default="paper")
    ap.add_argument("--cells", type=int, default=10, help="boundary cells per direction")
    ap.add_argument("--steps", type=int, default=10, help="path steps a lattice edge")
    ap.add_argument("--pace", type=float, default=0.03, help="simulated seconds a step")
    ap.add_argument("--kp", type=float, default=mp.DEFAULT_KP)
    ap.add_argument("--left-out", type=int, default=20, help="left-out held cells explained")
    ap.add_argument("--hands", default="paper-symmetric,paper-table3-best")
    ap.add_argument(
        "--contacts",
        choices=CONTACTS,
        default="rigid",
        help="MuJoCo's contacts: the export's (soft), stiff, or rigid (ten times finer steps; default)",
    )
    ap.add_argument("--hold", type=float, default=0.3, help="seconds the last commands are held after each path")
    ap.add_argument(
        "--tip-radius",
        type=float,
        default=0.001,
        help="MuJoCo's tip spheres (finger lengths; they roll, the model's points do not)",
    )
    ap.add_argument("--check", type=int, default=None, help="cells the continuation check runs (default all)")
    ap.add_argument("--islands", default="table3[2]", help="designs whose left-out held cells are listed too")
    args = ap.parse_args()
    grid = hs.get_grid(args.grid)
    for name in args.hands.split(","):
        boundary(name, grid, args.cells, args.steps, args.pace, args.kp, args.left_out, args.contacts,
                 args.check, args.tip_radius, args.hold)  # fmt: skip
    for name in filter(None, args.islands.split(",")):
        hand, params = _hand(name)
        r = mp.reachable(hand, params=params, kp=args.kp, grid=grid, method="lattice", check=0)
        print(f"\n### {name} (Kr {params.Kr:g}, Tr {params.Tr:g}): {r.n:,} cells, {r.valid:,} grid poses held, "
              f"{r.lattice.inside:,} of them reached")  # fmt: skip
        left_out_table(name, hand, params, r, args.left_out)


if __name__ == "__main__":
    main()
