"""The three compiled kernels against an earlier revision, alternately in one run (issue 27: one
pose routine for all of them must leave them no slower and their numbers identical).

Usage: ``python benchmarks/bench_kernels_against.py REV [--rounds 5] [--compile-rounds 1]``.

Checks ``REV`` out into a temporary git worktree. For each of the three workloads, the two trees
run alternately, one process each, ``--rounds`` times, each process in its own Numba cache
folder (warmed first), and the minimum over calls and rounds is kept:

- ``workspace`` (``bench_workspace.py``'s figure): the symmetric hand on the paper grid,
  kinematics, fully and Table 1's 35 under-actuated sets, ``detail=False``, min of 10 calls;
- ``stability`` (``bench_stability.py``'s): the fast engine's stability, ``kp*`` and margins
  with servos of 100 k2 on every under-actuated pose of the symmetric hand (paper grid), min of 5;
- ``manipulate`` (``bench_manipulate.py``'s): the 1,000-step path
  ``t1=0.1,t2=-0.05,m1=0.05@1000`` of the symmetric hand by the compiled solver, min of 3.

Every process also prints a SHA-256 of what it computed (the masks and torques; ``kp*``, the
decisions and the margins; the path's poses and joint angles), and the script **asserts** that
both trees give the same bytes. Then the first compile: both trees with an empty cache folder,
``--compile-rounds`` times alternately, the seconds of each kernel's first call.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
from pathlib import Path

from bench_against import trees_against

SNIPPETS = {
    "workspace": """
import hashlib, time, numpy as np, handsynth as hs
params = [hs.ManipulationParams(Kr=k, Tr=round(0.6 + 0.1 * t, 10)) for t in range(7) for k in (0.5, 1, 2, 3, 4)]
hs.evaluate(hs.HandDesign(), params, detail=False)
best = 9e9
for _ in range(10):
    t0 = time.perf_counter()
    rs = hs.evaluate(hs.HandDesign(), params, detail=False)
    best = min(best, time.perf_counter() - t0)
h = hashlib.sha256(rs[0].kinematics.pose_index.tobytes() + rs[0].kinematics.fully.tobytes())
for r in rs:
    h.update(r.under.tobytes()); h.update(r.torque.tobytes())
print(best, h.hexdigest())
""",
    "stability": """
import hashlib, time, numpy as np, handsynth as hs
from handsynth.engines.fast_stability import grasp_stability_fast
res = hs.workspace(hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, detail=False)
idx = res.kinematics.pose_index[res.under]
args = (hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, hs.ModelOptions(), hs.PAPER_GRID, idx, 100.0)
grasp_stability_fast(*args)
best = 9e9
for _ in range(5):
    t0 = time.perf_counter()
    s = grasp_stability_fast(*args)
    best = min(best, time.perf_counter() - t0)
h = hashlib.sha256()
for a in (s.kp_star, s.stable, s.force_margin, s.moment_margin, s.weakest_force, s.force_margin_servo,
          s.moment_margin_servo, s.weakest_force_servo):
    h.update(np.ascontiguousarray(a).tobytes())
print(best, h.hexdigest())
""",
    "manipulate": """
import hashlib, time, numpy as np, handsynth as hs
from handsynth import manipulate as mp
g = mp.start_grasp(hs.SYMMETRIC_HAND)
mp.follow(hs.SYMMETRIC_HAND, g, "t1=0.01@5")
best = 9e9
for _ in range(3):
    t0 = time.perf_counter()
    t = mp.follow(hs.SYMMETRIC_HAND, g, "t1=0.1,t2=-0.05,m1=0.05@1000", engine="fast")
    best = min(best, time.perf_counter() - t0)
h = hashlib.sha256(t.p.tobytes() + t.R.tobytes() + t.q.tobytes() + t.servo.tobytes() + t.stop.encode())
print(best, h.hexdigest())
""",
}

COMPILE = """
import time, handsynth as hs
from handsynth import manipulate as mp
from handsynth.engines.fast_engine import warm_up
t0 = time.perf_counter(); warm_up(notice=False); t1 = time.perf_counter()
grid = hs.get_grid("coarse")
res = hs.workspace(hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, grid=grid)
t2 = time.perf_counter(); res.stability(100.0); t3 = time.perf_counter()
t4 = time.perf_counter()  # the solver compiles its kernel when it is built (start_grasp)
mp.follow(hs.SYMMETRIC_HAND, mp.start_grasp(hs.SYMMETRIC_HAND, grid=grid), "t1=0.01@2"); t5 = time.perf_counter()
print(t1 - t0, t3 - t2, t5 - t4)
"""


def _run(src: Path, cache: Path, code: str) -> list[str]:
    env = {**os.environ, "PYTHONPATH": str(src), "NUMBA_CACHE_DIR": str(cache)}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    if out.returncode != 0:
        raise SystemExit(f"{src}: {out.stderr[-2000:]}")
    return out.stdout.split()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("rev", help="the earlier revision (a commit, a tag, HEAD~1)")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--compile-rounds", type=int, default=1)
    ap.add_argument("--compile-only", action="store_true", help="only the first compile")
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    with trees_against(args.rev) as (trees, tmp):
        caches = {k: Path(tmp) / f"cache-{k}" for k in trees}
        for name, code in {} if args.compile_only else SNIPPETS.items():
            best = {k: float("inf") for k in trees}
            digest = {}
            for _ in range(args.rounds):
                for k in trees:
                    t, h = _run(trees[k], caches[k], code)
                    best[k] = min(best[k], float(t))
                    assert digest.setdefault(k, h) == h, (name, k, "not deterministic")
            same = digest["before"] == digest["now"]
            print(f"{name:10s} before {best['before'] * 1e3:9.1f} ms   now {best['now'] * 1e3:9.1f} ms   "
                  f"now/before {best['now'] / best['before']:.3f}   results {'identical' if same else 'DIFFER'} "
                  f"(sha256 {digest['now'][:12]})")  # fmt: skip
            assert same, (name, digest)
        first = {k: [float("inf")] * 3 for k in trees}
        for r in range(args.compile_rounds):
            for k in trees:
                fresh = Path(tmp) / f"compile-{k}-{r}"
                first[k] = [min(a, float(b)) for a, b in zip(first[k], _run(trees[k], fresh, COMPILE), strict=True)]
        for j, name in enumerate(("workspace", "stability", "manipulate")):
            b, n = first["before"][j], first["now"][j]
            print(f"first compile of the {name} kernel: before {b:5.1f} s   now {n:5.1f} s   now/before {n / b:.3f}")
        b, n = sum(first["before"]), sum(first["now"])
        print(f"first compile, all three: before {b:5.1f} s   now {n:5.1f} s   now/before {n / b:.3f}")


if __name__ == "__main__":
    main()
