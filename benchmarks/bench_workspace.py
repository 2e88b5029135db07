"""Benchmark of the workspace engines (issue 3): prints the figures, as ratios measured in one run.

Usage: ``python benchmarks/bench_workspace.py [--quick] [--no-agreement] [--big]``
(``make bench``). Figures, for the symmetric hand of §5.4 on the paper grid:

- Numba compile time, uncached (fresh cache folder) and cached, each in a new process;
- steady-state seconds, poses per second and speed-up of ``fast`` over ``numpy``, kinematics
  + fully actuated + one under-actuated ``(Kr, Tr)``, both engines with ``detail=False``;
- 35 ``(Kr, Tr)`` pairs on one geometry, and its ratio to one pair;
- where the fast engine's time goes (first pass over all poses, second pass over the
  kinematic poses, the rest);
- peak resident memory of a process evaluating one design, per engine, and of the fast
  engine on Figure 5's 29-million-pose grid (``--big``);
- wall time of the whole ``handsynth workspace`` process, compile cache warm;
- the measured scalar floating-point throughput and the arithmetic lower bound;
- pose-by-pose agreement of the engines on the full grid for the symmetric hand, every
  row of Tables 3 and 5 and near-singular designs (``Pr = Or``): asserted.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import handsynth as hs
from handsynth.engines import fast_engine as fe
from handsynth.engines import fast_kernels as fk
from handsynth.model.kinematics import contact_normals, contact_points
from handsynth.report.paper import paper_cases

PEAK_SNIPPET = """
import sys, handsynth as hs
def hwm():  # peak resident set of this process (VmHWM starts anew at exec, unlike ru_maxrss)
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
if sys.argv[1] == "fast":  # the numpy engine never imports numba
    from handsynth.engines.fast_engine import warm_up
    warm_up()
base = hwm()
res = hs.workspace(grid=hs.get_grid(sys.argv[2]), engine=sys.argv[1], detail=False)
print(base, hwm(), res.kinematic, res.under_actuated)
"""

COMPILE_SNIPPET = """
import time
t0 = time.perf_counter()
from handsynth.engines.fast_engine import warm_up
t1 = time.perf_counter()
print(t1 - t0, warm_up())
"""


def best_of(fn, n: int) -> tuple[float, float]:
    """Minimum and median wall time of ``n`` calls."""
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return min(ts), statistics.median(ts)


def _python(snippet: str, *args: str, env: dict[str, str] | None = None) -> str:
    out = subprocess.run([sys.executable, "-c", snippet, *args], capture_output=True, text=True, check=True, env=env)
    return out.stdout.strip()


def compile_times() -> tuple[float, float, float]:
    """(import seconds, uncached compile seconds, cached load seconds), each in a new process."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        _, uncached = map(float, _python(COMPILE_SNIPPET, env=env).split())
        imp, cached = map(float, _python(COMPILE_SNIPPET, env=env).split())
    return imp, uncached, cached


def peak_memory(engine: str, grid: str) -> tuple[float, float, int, int]:
    """(baseline MB after imports and warm-up, peak MB, kinematic, under-actuated) in a new process.

    The baseline of the fast engine includes loading its compiled kernels (LLVM), which is
    most of its peak.
    """
    base, peak, kin, ua = _python(PEAK_SNIPPET, engine, grid).split()
    return float(base), float(peak), int(kin), int(ua)


def flops_per_second() -> float:
    """Scalar double-precision throughput of one core (dependent chains of multiply-adds)."""
    from numba import njit

    @njit(cache=False)
    def chains(n):
        a, b, c, d, e, f, g, h = 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7
        for _ in range(n):
            a = a * 0.999999 + 1e-7
            b = b * 0.999999 + 1e-7
            c = c * 0.999999 + 1e-7
            d = d * 0.999999 + 1e-7
            e = e * 0.999999 + 1e-7
            f = f * 0.999999 + 1e-7
            g = g * 0.999999 + 1e-7
            h = h * 0.999999 + 1e-7
        return a + b + c + d + e + f + g + h

    chains(10)
    n = 50_000_000
    t0 = time.perf_counter()
    chains(n)
    return 16 * n / (time.perf_counter() - t0)


def libm_seconds() -> float:
    """Seconds of one ``atan2`` or ``acos`` call (libm, as the kernels call it) on one core,
    over inputs like the kernels' (unit vectors, cosines), less the loop around them."""
    from numba import njit

    @njit(cache=False, fastmath=False, error_model="numpy")
    def angles(s, c, x):
        acc = 0.0
        for k in range(s.shape[0]):
            acc += math.atan2(s[k], c[k]) + math.acos(x[k])
        return acc

    @njit(cache=False, fastmath=False, error_model="numpy")
    def loop(s, c, x):
        acc = 0.0
        for k in range(s.shape[0]):
            acc += s[k] * c[k] + x[k]
        return acc

    rng = np.random.default_rng(0)
    a = rng.uniform(-1.5, 1.5, 1_000_000)
    s, c, x = np.sin(a), np.cos(a), rng.uniform(-0.9, 0.9, len(a))
    with_calls, _ = best_of(lambda: angles(s, c, x), 5)
    bare, _ = best_of(lambda: loop(s, c, x), 5)
    return (with_calls - bare) / (2 * len(a))


def agreement(
    designs: list[hs.HandDesign | hs.Hand],
    params: hs.ManipulationParams,
    options: hs.ModelOptions | None = None,
    label: str = "",
) -> list[str]:
    """Assert the engines' masks agree pose by pose on the paper grid; returns one line a design."""
    lines = []
    for d in designs:
        f = hs.workspace(d, params, options=options, engine="fast", detail=False)
        r = hs.workspace(d, params, options=options, engine="numpy", detail=False)
        for kind in ("kinematic", "fully_actuated", "under_actuated"):
            assert np.array_equal(f.mask(kind), r.mask(kind)), f"engines disagree on {d} {label} ({kind})"
        what = f"Pr {d.Pr:<5g} l {d.l:<5g} Or {d.Or:<4g} alpha {d.alpha:.3f} beta {d.beta:.3f}" if isinstance(
            d, hs.HandDesign) else "hand"  # fmt: skip
        lines.append(f"  {what}{label}: {f.counts()} identical")
    return lines


def general_hands() -> dict[str, hs.Hand]:
    """Six general hands (issue 9): a longer thumb and a non-circular palm throughout,
    contacts off the equator, then the joint-1 axis and the normals varied."""
    import math

    def hand(psi=(0.0, 0.0, 0.0), tilt=0.0, name=""):
        fingers = (
            hs.Finger(gamma=math.pi, radius=0.7, l=0.55, d=0.6, psi=psi[0]),
            hs.Finger(gamma=1.1, radius=0.6, l=0.5, d=0.5, psi=psi[1]),
            hs.Finger(gamma=-1.0, radius=0.65, l=0.45, d=0.5, psi=psi[2]),
        )
        contacts, normals = [], []
        for e, z in zip((math.pi, 1.0, -1.1), (0.15, -0.1, 0.05), strict=True):
            c = 0.22 * np.array([math.cos(e) * math.cos(z), math.sin(e) * math.cos(z), math.sin(z)])
            n = c / np.linalg.norm(c)
            side = np.cross(n, [0.0, 0.0, 1.0])
            contacts.append(c)
            normals.append(math.cos(tilt) * n + math.sin(tilt) * side / np.linalg.norm(side))
        return hs.Hand(fingers=fingers, contacts=contacts, normals=normals, name=name)

    return {
        "thumb longer, palm not round, contacts off the equator": hand(name="vertical"),
        "  + abduction axis on the thumb": hand(psi=("abduction", 0.0, 0.0), name="abduction thumb"),
        "  + abduction axis on every finger": hand(psi=("abduction",) * 3, name="abduction all"),
        "  + axes tilted 0.6 / 0.3 / 1.2 rad": hand(psi=(0.6, 0.3, 1.2), name="tilted axes"),
        "  + normals tilted 0.25 rad": hand(tilt=0.25, name="tilted normals"),
        "  + both": hand(psi=(0.6, 0.0, "abduction"), tilt=0.25, name="both"),
    }


def boundary_cases() -> list[tuple[hs.ModelOptions, str]]:
    """Conventions that put grid poses exactly on a limit (issue 8): the stated preset
    (theta2 = 0), contact angles 0 and pi, and a theta3 limit at an angle grid poses take."""
    import math

    sym = hs.SYMMETRIC_HAND
    res = hs.workspace(sym, engine="numpy", detail=True, grid=hs.get_grid("coarse"))
    angles = np.unique(res.kinematics.q[:, 0, 2])
    on_pose = float(angles[len(angles) // 2])
    return [
        (hs.ModelOptions(limits=hs.JointLimits.preset("stated")), " [stated limits]"),
        (hs.ModelOptions(contact_angle=0.0), " [contact angle 0]"),
        (hs.ModelOptions(contact_angle=math.pi), " [contact angle pi]"),
        (
            hs.ModelOptions(limits=hs.JointLimits(theta3=(0.0, on_pose))),
            f" [theta3 <= {on_pose:.6f}, a coarse-grid angle]",
        ),
        (hs.ModelOptions(limits=hs.JointLimits(theta1=(-0.3, 0.25))), " [theta1 in (-0.3, 0.25)]"),
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    ap.add_argument("--no-agreement", action="store_true", help="skip the full-grid agreement check")
    ap.add_argument("--big", action="store_true", help="also the 29-million-pose grid (fig5-6)")
    args = ap.parse_args()
    reps = 3 if args.quick else 10

    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, NumPy {np.__version__}"
    )
    import numba

    print(f"numba {numba.__version__}, threads {numba.get_num_threads()}")
    imp, uncached, cached = compile_times()
    print(
        f"\nimport handsynth.engines.fast_engine: {imp:.2f} s; kernels compile uncached {uncached:.1f} s, "
        f"load from cache {cached:.2f} s (excluded below)"
    )

    fe.warm_up()
    design, params, grid = hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, hs.PAPER_GRID
    t_fast, t_fast_med = best_of(lambda: hs.workspace(design, params, grid, engine="fast", detail=False), reps)
    t_np, t_np_med = best_of(
        lambda: hs.workspace(design, params, grid, engine="numpy", detail=False), max(2, reps // 3)
    )
    n = grid.n_poses
    print(f"\none design (symmetric hand, paper grid, {n:,} poses; kinematics + fully + 1 under-actuated):")
    print(f"  numpy  {t_np:8.4f} s (median {t_np_med:.4f})  {n / t_np / 1e6:7.2f} M poses/s")
    print(f"  fast   {t_fast:8.4f} s (median {t_fast_med:.4f})  {n / t_fast / 1e6:7.2f} M poses/s")
    print(f"  speed-up fast / numpy: {t_np / t_fast:.1f}x (medians {t_np_med / t_fast_med:.1f}x)")
    # The default call (hs.workspace(), the CLI's workspace): detail=True, kappa left for first access.
    t_detail, t_detail_med = best_of(lambda: hs.workspace(design, params, grid, engine="fast"), reps)
    t_kappa, _ = best_of(lambda: hs.workspace(design, params, grid, engine="fast").kinematics.kappa, max(2, reps // 3))
    print(f"  fast, detail=True (the default): {t_detail:.4f} s (median {t_detail_med:.4f}) = "
          f"{t_detail / t_fast:.2f}x detail=False (target <= 1.5x); reading kappa too: {t_kappa:.4f} s")  # fmt: skip

    pairs = [
        hs.ManipulationParams(Kr=kr, Tr=tr) for kr in (4, 7, 10, 20, 35, 50, 70) for tr in (0.6, 0.8, 0.9, 1.0, 1.2)
    ]
    t35, t35_med = best_of(lambda: hs.evaluate(design, pairs, grid, engine="fast", detail=False), reps)
    print(f"\n35 (Kr, Tr) pairs on one geometry: {t35:.4f} s (median {t35_med:.4f}) = {t35 / t_fast:.2f}x one pair")

    print("\ngeneral hands (fast engine, paper grid, min of runs; ratio to the paper's symmetric hand above):")
    for label, h in general_hands().items():
        tg, _ = best_of(lambda h=h: hs.workspace(h, grid=grid, engine="fast", detail=False), reps)
        r = hs.workspace(h, grid=grid, engine="fast", detail=False)
        print(f"  {label:<56} {tg:.4f} s = {tg / t_fast:.2f}x   {r.counts()}")

    # Where the time goes.
    geo = fe.pack_geometry(design, hs.ModelOptions())
    pos = np.ascontiguousarray(grid.positions)
    rot = contact_points(design, np.zeros((grid.n_orientations, 3)), grid.rotations)  # R c~ per orientation
    nrm = contact_normals(design, grid.rotations, rot)  # outward unit normals per orientation
    rot_t = np.ascontiguousarray(rot.reshape(-1, 9).T)  # the same, one row per finger and coordinate
    order, mask, counts = fe._position_order(len(pos)), np.empty(n, np.uint8), np.empty(len(pos), np.int64)
    t1, _ = best_of(lambda: fk.kinematic_mask(geo, 0, pos, rot, rot_t, nrm, order, mask, counts), reps)
    idx = np.flatnonzero(mask).astype(np.int64)
    nk = len(idx)

    def second_pass():
        fk.evaluate_kinematic(
            geo, 0, pos, rot, nrm, idx, np.array([0.9]), np.zeros(1, np.int64), np.array([7.0]), np.array([0.5]),
            np.array([0.7]), fe.BLOCK, False, np.empty((0, 3, 3)), np.empty(nk, bool), np.empty((1, nk), bool),
            np.empty((1, nk)), np.empty((1, 0, 6)), np.empty((1, 0)),
        )  # fmt: skip

    t2, _ = best_of(second_pass, reps)
    print(f"\nprofile of one fast evaluation ({t_fast:.4f} s):")
    print(f"  pass 1, every pose (reach, contact angle, limits): {t1:.4f} s = {t1 / n * 1e9:.1f} ns/pose")
    print(
        f"  pass 2, {nk:,} kinematic poses (IK angles, J_fi^-1, J_a LU, cones): {t2:.4f} s = "
        f"{t2 / nk * 1e9:.0f} ns/pose"
    )
    print(f"  the rest (R c~ per orientation, pose index, allocation, result): {max(t_fast - t1 - t2, 0):.4f} s")

    flops = flops_per_second()
    t_libm = libm_seconds()
    cores = numba.get_num_threads()
    # Operation counts by hand (see benchmarks/README.md): pass 1 ~ 30 flops a finger reach
    # test, ~60 more a finger for the contact test; pass 2 ~ 1,800 flops a pose plus
    # 6 libm calls (atan2 and acos of theta2, theta3 for each finger), timed apart.
    ops = 70 * n + 1_800 * nk
    bound = (ops / flops + 6 * nk * t_libm) / cores
    print(
        f"\nscalar throughput {flops / 1e9:.2f} Gflop/s a core x {cores} threads, libm {t_libm * 1e9:.1f} ns a call; "
        f"arithmetic ~{ops / 1e6:.0f} Mflop + {6 * nk:,} libm calls -> lower bound {bound:.4f} s "
        f"(libm {6 * nk * t_libm / cores:.4f} s of it)"
    )

    print("\npeak resident memory of one process, one design (MB; baseline = after imports and warm-up):")
    for engine in ("fast", "numpy"):
        base, peak, kin, _ = peak_memory(engine, "paper")
        print(f"  {engine:<6} paper grid: peak {peak:6.0f} MB (baseline {base:.0f}, +{peak - base:.0f})")
    if args.big:
        g6 = hs.get_grid("fig5-6")
        for engine in ("fast", "numpy"):
            t0 = time.perf_counter()
            base, peak, kin, ua = peak_memory(engine, "fig5-6")
            print(
                f"  {engine:<6} fig5-6 grid ({g6.n_poses:,} poses): peak {peak:6.0f} MB (baseline {base:.0f}, "
                f"+{peak - base:.0f}); {kin:,} kinematic, {time.perf_counter() - t0:.1f} s with start-up"
            )

    exe = os.path.join(os.path.dirname(sys.executable), "handsynth")
    cli = [exe, "workspace"] if os.path.exists(exe) else [sys.executable, "-m", "handsynth", "workspace"]
    subprocess.run(cli, capture_output=True, check=True)
    t_cli, t_cli_med = best_of(lambda: subprocess.run(cli, capture_output=True, check=True), max(3, reps // 2))
    print(f"\nwhole `handsynth workspace` process, cache warm: {t_cli:.2f} s (median {t_cli_med:.2f})")

    if not args.no_agreement:
        designs = [c.design for c in paper_cases()] + [
            hs.HandDesign(Pr=1.0, l=0.5, Or=1.0),
            hs.HandDesign(Pr=0.5, l=0.4, Or=0.5),
            hs.HandDesign(Pr=1.5, l=0.45, Or=1.5, alpha=0.9, beta=1.2),
        ]
        t0 = time.perf_counter()
        lines = agreement(designs, hs.ManipulationParams(Kr=4, Tr=0.8))
        for options, label in boundary_cases():
            lines += agreement([hs.SYMMETRIC_HAND, designs[7]], hs.ManipulationParams(Kr=4, Tr=0.8, k2=3.0), options,
                               label)  # fmt: skip
        for label, h in general_hands().items():
            lines += agreement([h], hs.ManipulationParams(Kr=4, Tr=0.8), None, f" [general: {label.strip(' +')}]")
        print(f"\nagreement, paper grid, Kr 4 Tr 0.8 ({time.perf_counter() - t0:.0f} s): every mask identical")
        print("\n".join(lines))


if __name__ == "__main__":
    main()
