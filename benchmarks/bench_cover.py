"""A coupled hand's converged command cover (issue 30 item 5: at most 60 s), and the fast engine
against the reference on one level, in one run.

Usage: ``python benchmarks/bench_cover.py [--grid paper] [--spacing 0.2] [--levels 2]
[--hands yale-model-o-coupled-paper-ranges,ihy-general-coupled]``.

For each hand with its real couplings (its hand file's Kr, Tr, limits; kp 100, the central
grasp of ``--grid``): the cover (``reachable(method="cover")``, docs/model.md M12) from
``--spacing`` refined until a refinement changes its command region by < 10 % (issue 39 item 31),
at most ``--levels``, with its convergence, ranges and time; then one level at spacing 0.25 rad
on the fast and the reference (NumPy) engine, their cells compared and the ratio of their times.
The continuation samples the cover replaces (``method="continuation"``, 64 runs x 3 rounds) are
timed and counted beside it.
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

import handsynth as hs
from handsynth import manipulate as mp
from handsynth.hands.handfile import load_hand


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", default="paper")
    ap.add_argument("--spacing", type=float, default=0.2)
    ap.add_argument("--levels", type=int, default=mp.cover.LEVELS)
    ap.add_argument("--hands", default="yale-model-o-coupled-paper-ranges,ihy-general-coupled")
    args = ap.parse_args()
    grid = hs.get_grid(args.grid)
    print(f"machine: {platform.machine()}, Python {platform.python_version()}; grid {grid.name}, kp 100")
    for name in args.hands.split(","):
        hf = load_hand(name)
        options = hs.ModelOptions(limits=hf.limits) if hf.limits is not None else hs.ModelOptions()
        kw = dict(params=hf.params(), options=options, actuation=hf.actuation, grid=grid)
        t0 = time.perf_counter()
        r = mp.reachable(hf.hand, method="cover", spacing=args.spacing, levels=args.levels, log=print, **kw)
        t_cover = time.perf_counter() - t0
        c, rng = r.cover, r.ranges()
        print(f"{name}: {len(c.z):,} cells at {c.spacing:g} rad, converged {c.converged}, {t_cover:.1f} s; "
              f"{len(np.unique(r.grid_cells)):,} grid cells; x {rng['x'][1] - rng['x'][0]:.3f}, "
              f"y {rng['y'][1] - rng['y'][0]:.3f}, z {rng['z'][1] - rng['z'][0]:.3f} L, tilt to "
              f"{rng['tilt'][1]:.1f} deg, spin {rng['spin'][1] - rng['spin'][0]:.1f} deg; command volume "
              f"{c.command_volume():.4g} rad^{len(c.names)}")  # fmt: skip
        t0 = time.perf_counter()
        s = mp.reachable(hf.hand, method="continuation", **kw)
        t_rays = time.perf_counter() - t0
        srng = s.ranges()
        print(
            f"  continuation samples (64 x 3): {s.n:,} in {len(np.unique(s.grid_cells)):,} grid cells, "
            f"{t_rays:.1f} s; tilt to {srng['tilt'][1]:.1f} deg, spin {srng['spin'][1] - srng['spin'][0]:.1f} deg"
        )
        times, cells = {}, {}
        for engine in ("fast", "numpy"):
            t0 = time.perf_counter()
            one = mp.reachable(hf.hand, method="cover", spacing=0.25, levels=1, engine=engine, **kw).cover
            times[engine], cells[engine] = time.perf_counter() - t0, {tuple(z) for z in one.z.tolist()}
        same = cells["fast"] == cells["numpy"]
        print(f"  one level at 0.25 rad: {len(cells['fast']):,} cells fast / {len(cells['numpy']):,} reference "
              f"({'the same' if same else 'DIFFERENT'}), {times['fast']:.2f} / {times['numpy']:.2f} s, "
              f"reference / fast {times['numpy'] / times['fast']:.1f}")  # fmt: skip


if __name__ == "__main__":
    main()
