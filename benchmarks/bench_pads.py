"""The workspace with fingertip pads against the point contact, alternately in one run (issue 29,
item 8: the workspace with pads at most 1.3 times the point-contact evaluation).

Usage: ``python benchmarks/bench_pads.py [--rounds 5] [--grid paper] [--radius 0.05] [--path-rounds 3]``.

Both hands are the symmetric hand of §5.4 as a general hand (``Hand.from_design``), one with
pads of ``--radius`` on every finger. The workload is ``bench_workspace.py``'s: kinematics,
the fully actuated and Table 1's 35 under-actuated ``(Kr, Tr)`` sets on one geometry, fast
engine, ``detail=False``. The two run alternately in one process, ``--rounds`` times, and the
minimum of each is kept; the ratio is pads over point. The counts of both are printed, and the
point hand's are checked against the shorthand's (the r = 0 case: the same numbers).

Then the stability (item 8: with pads at most 1.3 times today's): ``WorkspaceResult.stability``
at kp 100 (stability, kp*, the margins under force control and servos) of both hands at Kr 7,
Tr 0.9: the point contact by the fast engine's compiled kernel and by the NumPy reference, the
pads by the fast engine's rolling kernel (M9-M10 with M9a's closed-form terms), min of
``--rounds`` alternating; per under-actuated pose, since the padded hand has fewer.

Then the paths (item 8's other targets: a 1,000-step rolling path under 1.5 s and at most 2x the
point contact's): ``bench_manipulate.py``'s path ``t1=0.1,t2=-0.05,m1=0.05@1000`` of the
symmetric hand by the compiled solver, from the coarse grid's central grasp, with point
contacts and with rolling pads of ``--radius`` (``interop.mujoco_replay.padded_like``: the same
start), min of ``--path-rounds`` alternating.
"""

from __future__ import annotations

import argparse
import platform
import time

import handsynth as hs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--grid", default="paper")
    ap.add_argument("--radius", type=float, default=0.05)
    ap.add_argument("--path-rounds", type=int, default=3)
    args = ap.parse_args()
    grid = hs.get_grid(args.grid)
    params = [hs.ManipulationParams(Kr=k, Tr=round(0.6 + 0.1 * t, 10)) for t in range(7) for k in (0.5, 1, 2, 3, 4)]
    point = hs.Hand.from_design(hs.SYMMETRIC_HAND)
    pads = point.with_pads(args.radius)
    hands = {"point": point, f"pads {args.radius:g} L": pads}
    for h in hands.values():  # compile and warm
        hs.evaluate(h, params[:1], grid, detail=False)
    best = dict.fromkeys(hands, float("inf"))
    counts = {}
    for _ in range(args.rounds):
        for name, h in hands.items():
            t0 = time.perf_counter()
            res = hs.evaluate(h, params, grid, detail=False)
            best[name] = min(best[name], time.perf_counter() - t0)
            counts[name] = (res[0].kinematic, res[0].fully_actuated, [r.under_actuated for r in res])
    shorthand = hs.evaluate(hs.SYMMETRIC_HAND, params, grid, detail=False)
    assert counts["point"] == (shorthand[0].kinematic, shorthand[0].fully_actuated,
                               [r.under_actuated for r in shorthand])  # fmt: skip
    print(f"machine: {platform.machine()}, Python {platform.python_version()}; grid {grid.name} "
          f"({grid.n_poses:,} poses), 35 (Kr, Tr) sets, min of {args.rounds} alternating rounds")  # fmt: skip
    for name in hands:
        k, fa, ua = counts[name]
        print(f"  {name:<14} {best[name] * 1e3:8.1f} ms   kinematic {k:,}, fully {fa:,}, under (Kr 4, Tr 0.9) "
              f"{ua[params.index(hs.ManipulationParams(Kr=4, Tr=0.9))]:,}")  # fmt: skip
    names = list(hands)
    print(f"  ratio pads / point: {best[names[1]] / best[names[0]]:.3f} (target <= 1.3)")
    stability(hands, grid, args.rounds)
    paths(args.radius, args.path_rounds)


def stability(hands: dict, grid, rounds: int) -> None:
    """The workspace-wide stability at kp 100 of the point hand (fast engine, and the NumPy
    reference) and the padded hand."""
    (pn, point), (padn, pads) = hands.items()
    results = {f"{pn} (fast)": hs.workspace(point, hs.SYMMETRIC_PARAMS, grid),
               f"{pn} (NumPy)": hs.workspace(point, hs.SYMMETRIC_PARAMS, grid, engine="numpy"),
               padn: hs.workspace(pads, hs.SYMMETRIC_PARAMS, grid)}  # fmt: skip
    for r in results.values():
        r.stability(100.0)  # compile and warm
    best = dict.fromkeys(results, float("inf"))
    for _ in range(rounds):
        for name, r in results.items():
            r._memo.clear()  # computed once per kp and kept: time the computation
            t0 = time.perf_counter()
            s = r.stability(100.0)
            best[name] = min(best[name], time.perf_counter() - t0)
            assert s.force_margin_servo is not None and len(s.force_margin_servo) == r.under_actuated
    print(f"stability at kp 100 (Kr 7, Tr 0.9; with the margins), min of {rounds} alternating")
    for name, r in results.items():
        print(f"  {name:<16} {best[name]:7.3f} s   {r.under_actuated:,} under-actuated poses "
              f"({1e6 * best[name] / max(r.under_actuated, 1):.1f} us a pose)")  # fmt: skip
    fast, ref, padded = (best[k] / results[k].under_actuated for k in results)
    print(f"  per pose, pads / point: {padded / fast:.2f} against the fast engine, {padded / ref:.2f} against the "
          "NumPy reference (target <= 1.3)")  # fmt: skip


def paths(radius: float, rounds: int) -> None:
    """The 1,000-step path with point contacts and with rolling pads."""
    from handsynth import manipulate as mp
    from handsynth.interop.mujoco_replay import padded_like
    from handsynth.manipulate.system import _log

    path = "t1=0.1,t2=-0.05,m1=0.05@1000"
    point = hs.Hand.from_design(hs.SYMMETRIC_HAND)
    g = mp.start_grasp(point, grid=hs.get_grid("coarse"))
    pads = padded_like(point, radius)
    gp = mp.start_grasp(pads, list(g.p) + list(_log(g.R)))
    runs = {"point": (point, g), f"rolling {radius:g} L": (pads, gp)}
    for h, start in runs.values():
        mp.follow(h, start, "t1=0.01@5")  # compile and warm
    best = dict.fromkeys(runs, float("inf"))
    steps = {}
    for _ in range(rounds):
        for name, (h, start) in runs.items():
            t0 = time.perf_counter()
            tr = mp.follow(h, start, path)
            best[name] = min(best[name], time.perf_counter() - t0)
            steps[name] = (tr.steps, tr.stop)
    print(f"path {path}, compiled solver, min of {rounds} alternating")
    for name in runs:
        print(f"  {name:<14} {best[name]:7.3f} s   {steps[name][0]} steps, {steps[name][1]}")
    names = list(runs)
    print(f"  ratio rolling / point: {best[names[1]] / best[names[0]]:.2f} (targets: < 1.5 s, <= 2)")


if __name__ == "__main__":
    main()
