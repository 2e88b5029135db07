"""Objects as shapes (issue 40): speed against the sphere, and the point contact's holding on
each shape in MuJoCo.

Usage: ``MUJOCO_GL=egl python benchmarks/bench_objects.py [--samples 50] [--repeat 5] [--no-mujoco]
[--replay] [--rolling]``.

1. **Speed** (item 7), as ratios against the sphere measured in the same run: the paper grid's
   workspace (fast engine, the best of ``--repeat``) and the stability of its under-actuated
   poses, for the symmetric hand holding a ball of diameter 0.5, a rounded cube of side 0.5, an
   ellipsoid 0.3 x 0.2 x 0.25, a vertical cylinder of radius 0.25 and the hexagonal-prism mesh
   (corners at 0.25), each touched at the paper's contact angles on its equator.
2. **MuJoCo's normals**: at up to 21 kinematic poses per shape, MuJoCo's collision normals on
   the exported geom against the shape's (the worst angle).
3. **Holding** (item 6): for the symmetric hand and Table 3's best (eq. 15), ``--samples``
   under-actuated poses per shape, held 0.3 s by servos at 0.8 and 1.25 kp* with rigid contacts
   (``check_holding(contacts="rigid")``, tips of 0.001 L; the shapes scaled to each hand's own
   ball, the paper grid's poses): the shares lost and held.
4. **Point-contact paths** (``--replay``): the symmetric hand's three tilting and turning paths
   from its coarse-grid start grasp on each shape, replayed in MuJoCo (``replay_path``, rigid
   contacts, tips of 0.001 L, 0.03 s a step): the model's turn and MuJoCo's largest errors.
3b. **Holding with pads** (``--pads 0.05``, item 6): part 3 with pads of that radius rolling on
   each shape (kp* of docs/model.md R4), MuJoCo's export contacts and its no-slip solver.
5. **Rolling speed** (``--rolling``, item 7): with pads of 0.05 L, the stability of the paper
   grid's under-actuated poses (fast engine, M9-M10 with R4) and a 1,000-step rolling path
   (``t1=0.05,t2=-0.03@1000`` from the coarse grid's start, fast engine, R1-R3), each shape's
   seconds and their ratio to the sphere's, the best of ``--repeat``.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import time
from importlib import resources

import numpy as np

import handsynth as hs
from handsynth.engines import workspace
from handsynth.hands.objects import shape_from_spec
from handsynth.model.kinematics import as_hand

SHAPES = {
    "sphere": "sphere:diameter=0.5",
    "box": "box:sides=0.5/0.5/0.5,rounding=0.05",
    "ellipsoid": "ellipsoid:semi_axes=0.3/0.2/0.25",
    "cylinder": "cylinder:radius=0.25,length=0.5",
    "mesh": "mesh:file={data}/hex-prism-40x60mm.stl,scale=12.5",
}
"""The shapes for the symmetric hand's ball of radius 0.25; :func:`scaled` sizes them for another."""


def scaled(spec: str, factor: float) -> str:
    """``spec`` with every size times ``factor`` (the mesh's scale too)."""
    kind, _, rest = spec.partition(":")
    out = []
    for item in rest.split(","):
        key, _, value = item.partition("=")
        if key == "file":
            out.append(item)
        else:
            out.append(f"{key}=" + "/".join(f"{float(v) * factor:.12g}" for v in value.split("/")))
    return f"{kind}:{','.join(out)}"


def shaped(hand, spec: str):
    """``hand`` holding the shape of ``spec``, touched on its equator at the hand's contact angles."""
    shape, _ = shape_from_spec(spec.replace("{data}", str(resources.files("handsynth").joinpath("data/objects"))))
    return as_hand(hand).with_object(shape)


def _best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def _stability_seconds(h, params, grid, options) -> float:
    """Seconds of one fresh result's stability (its cache empty)."""
    res = workspace(h, params, grid, options, detail=False)
    t0 = time.perf_counter()
    res.stability()
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=50)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--no-mujoco", action="store_true")
    ap.add_argument("--replay", action="store_true", help="only part 4, the point-contact paths")
    ap.add_argument("--rolling", action="store_true", help="only part 5, the rolling pads' speed")
    ap.add_argument("--pads", type=float, default=0.0,
                    help="part 3 with pads of this radius (finger lengths) rolling on each shape (docs/model.md R4): "
                         "MuJoCo's export contacts and its own settle time, as bench_holding.py --pads")  # fmt: skip
    ap.add_argument(
        "--grid",
        default="paper",
        help="the holding samples' grid (Table 3's best has no under-actuated pose on the coarse one)",
    )
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.python_version()}")
    params, options, grid = hs.SYMMETRIC_PARAMS, hs.ModelOptions(), hs.get_grid("paper")
    hands = {k: shaped(hs.SYMMETRIC_HAND, v) for k, v in SHAPES.items()}
    if args.replay:
        _replays(hands, params, options)
        return
    if args.rolling:
        _rolling_speed(hands, params, options, args.repeat)
        return
    if args.pads:
        _holding(args, params, args.pads)
        return
    workspace(hands["sphere"], params, hs.get_grid("coarse"), options, detail=False)  # compile
    base = {}
    print(f"{'object':<10} {'FA':>8} {'UA':>8} {'workspace s':>12} {'ratio':>6} {'stability s':>12} {'ratio':>6}")
    for name, h in hands.items():
        res = workspace(h, params, grid, options, detail=False)
        tw = _best(lambda h=h: workspace(h, params, grid, options, detail=False), args.repeat)
        ts = min(_stability_seconds(h, params, grid, options) for _ in range(max(1, args.repeat // 2)))
        base.setdefault("w", tw)
        base.setdefault("s", ts)
        print(f"{name:<10} {res.fully_actuated:>8,} {res.under_actuated:>8,} {tw:>12.3f} {tw / base['w']:>6.2f} "
              f"{ts:>12.3f} {ts / base['s']:>6.2f}")  # fmt: skip
    if args.no_mujoco:
        return
    from handsynth.interop.mujoco_check import contact_normal_error

    for name, h in list(hands.items())[1:]:
        worst, found, placed = contact_normal_error(h, params, options, "coarse", poses=20)
        print(f"MuJoCo's normals, {name}: {found} contacts at {placed} poses, worst {worst:.4f} deg")
    _holding(args, params)


def _holding(args, params, pads: float = 0.0) -> None:
    """Part 3: for the symmetric hand and Table 3's best, ``args.samples`` under-actuated poses per
    shape (scaled to each hand's own ball) held at 0.8 and 1.25 kp*. Point contacts (``pads`` 0):
    rigid contacts, tips of 0.001 L, 0.3 s; with pads of ``pads`` rolling on each shape (kp* of
    R4): MuJoCo's export contacts and its own settle time, as ``bench_holding.py --pads``."""
    from handsynth.hands.handfile import load_hand
    from handsynth.interop.mujoco_check import check_holding

    table3 = load_hand("paper-table3-best")
    label = "holding with pads" if pads else "holding"
    options = {} if pads else {"settle": 0.3, "tip_radius": 0.001, "contacts": "rigid"}
    if pads:
        print(f"pads of {pads:g} L, {args.samples} poses a shape and hand, MuJoCo's export contacts")
    for hand_name, hand, hp in (("symmetric", hs.SYMMETRIC_HAND, params), ("Table 3's best", table3.hand,
                                                                           table3.params())):  # fmt: skip
        factor = float(np.linalg.norm(as_hand(hand).contact_array[0])) / 0.25  # its own ball's radius
        for name, spec in SHAPES.items():
            t0 = time.perf_counter()
            try:
                h = shaped(hand, scaled(spec, factor))
                check = check_holding(h.with_pads(pads) if pads else h, hp, grid=args.grid, samples=args.samples,
                                      seed=1, factors=(0.8, 1.25), **options)  # fmt: skip
            except hs.ParameterError as exc:
                print(f"{label}, {hand_name}, {name}: {exc}")
                continue
            g = {x.name: x for x in check.groups}
            lo, hi = g["servo 0.8 x kp*"], g["servo 1.25 x kp*"]
            print(f"{label}, {hand_name}, {name}: lost at 0.8 kp* {int((~lo.held).sum())}/{lo.n} "
                  f"({100 * float(np.mean(~lo.held)):.0f} %), held at 1.25 kp* {int(hi.held.sum())}/{hi.n} "
                  f"({100 * float(np.mean(hi.held)):.0f} %) [{time.perf_counter() - t0:.0f} s]",
                  flush=True)  # fmt: skip


def _replays(hands, params, options) -> None:
    from handsynth import manipulate as mp
    from handsynth.hands.actuation import INDEPENDENT
    from handsynth.interop.mujoco_replay import replay_path

    for name, h in hands.items():
        if name == "mesh":
            continue
        for path in ("t1=0.05,t2=-0.03@100", "t2=0.05,t3=0.05@100", "m1=0.1@100"):
            g = mp.start_grasp(h, "auto", params=params, options=options, kp=100.0, grid=hs.get_grid("coarse"))
            traj = mp.follow(h, g, path, params=params, options=options, kp=100.0)
            cos = (np.trace(traj.R[0].T @ traj.R[-1]) - 1) / 2
            turn = math.degrees(math.acos(max(-1.0, min(1.0, float(cos)))))
            res = replay_path(h, traj, params, options, 100.0, INDEPENDENT, seconds_per_step=0.03, contacts="rigid",
                              tip_radius=0.001)  # fmt: skip
            print(f"replay, {name:<10} {path:<22} {traj.steps} steps ({traj.stop}), turn {turn:.2f} deg: MuJoCo "
                  f"within {math.degrees(res.angle_error.max()):.3f} deg, {100 * res.pos_error.max():.3f} % L",
                  flush=True)  # fmt: skip


def _rolling_speed(hands, params, options, repeat: int, r: float = 0.05) -> None:
    """Part 5: pads of ``r`` on each shape, the stability and a 1,000-step path against the sphere's."""
    from handsynth import manipulate as mp

    grid, kp = hs.get_grid("paper"), 100.0
    padded = {k: h.with_pads(r) for k, h in hands.items()}
    path = "t1=0.05,t2=-0.03@1000"
    # the start: the padded ball's central grasp (on the equator every shape has the ball's contacts, or near)
    start = mp.start_grasp(padded["sphere"], params=params, options=options, kp=kp, grid=hs.get_grid("coarse"))
    pose = list(start.p) + [0.0, 0.0, 0.0]
    mp.follow(padded["sphere"], start, "t1=0.01@5", params=params, options=options, kp=kp)  # compile
    print(f"pads of {r:g} L, fast engine, best of {repeat}")
    print(f"{'object':<10} {'UA':>8} {'stability s':>12} {'ratio':>6} {'path steps':>10} {'stop':>12} "
          f"{'path s':>8} {'ratio a step':>12}")  # fmt: skip
    base = {}
    for name, h in padded.items():
        res = workspace(h, params, grid, options, detail=False)
        ts = min(_stability_seconds(h, params, grid, options) for _ in range(max(1, repeat // 2)))
        try:
            g = mp.start_grasp(h, pose, params=params, options=options, kp=kp)
        except hs.ParameterError as exc:
            print(f"{name:<10} {res.under_actuated:>8,} {ts:>12.3f}  (no start: {exc})")
            continue
        out = {}

        def run(h=h, g=g, out=out):
            out["t"] = mp.follow(h, g, path, params=params, options=options, kp=kp)

        tp = _best(run, repeat)
        tr = out["t"]
        base.setdefault("s", ts)
        base.setdefault("p", tp / max(tr.steps, 1))  # per step: a path that stops early is shorter
        print(f"{name:<10} {res.under_actuated:>8,} {ts:>12.3f} {ts / base['s']:>6.2f} {tr.steps:>10} "
              f"{tr.stop:>12} {tp:>8.2f} {tp / max(tr.steps, 1) / base['p']:>12.2f}", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
