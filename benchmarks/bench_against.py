"""The fast engine against an earlier revision of itself, in one run (issue 9's "general /
today" ratio; any before/after comparison of the kernels).

Usage: ``python benchmarks/bench_against.py REV [--rounds N]``. Checks ``REV`` out into a
temporary git worktree, warms both trees' kernels (each in its own Numba cache folder), then
alternates the two, one process each, ``--rounds`` times: the symmetric hand on the paper
grid, kinematics + fully + one under-actuated set (``--pairs 35``: Table 1's 35), minimum
of 10 calls per process. Prints
the minimum over rounds of each and the ratio, and asserts that both give the same counts.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

SNIPPET = """
import os, time, handsynth as hs
from handsynth.engines.fast_engine import warm_up
warm_up()
if os.environ["BENCH_PAIRS"] == "35":  # Table 1's manipulation sets: 5 Kr x 7 Tr
    params = [hs.ManipulationParams(Kr=k, Tr=round(0.6 + 0.1 * t, 10)) for t in range(7) for k in (0.5, 1, 2, 3, 4)]
else:
    params = [hs.ManipulationParams(Kr=7, Tr=0.9)]
best = 9.0
for _ in range(10):
    t0 = time.perf_counter()
    rs = hs.evaluate(hs.HandDesign(), params, detail=False)
    best = min(best, time.perf_counter() - t0)
print(best, rs[0].kinematic, rs[0].fully_actuated, *[r.under_actuated for r in rs])
"""


def run(src: Path, cache: Path, pairs: int = 1) -> tuple[float, tuple[int, ...]]:
    env = {**os.environ, "PYTHONPATH": str(src), "NUMBA_CACHE_DIR": str(cache), "BENCH_PAIRS": str(pairs)}
    out = subprocess.run([sys.executable, "-c", SNIPPET], capture_output=True, text=True, check=True, env=env)
    t, *counts = out.stdout.split()
    return float(t), tuple(int(c) for c in counts)


@contextlib.contextmanager
def trees_against(rev: str) -> Iterator[tuple[dict[str, Path], Path]]:
    """``({"before": REV's src, "now": this tree's src}, a scratch folder)``: ``rev`` checked out
    into a temporary git worktree for the time of the block."""
    root = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "before"
        subprocess.run(["git", "-C", str(root), "worktree", "add", "--detach", str(tree), rev], check=True,
                       capture_output=True)  # fmt: skip
        try:
            yield {"before": tree / "src", "now": root / "src"}, Path(tmp)
        finally:
            subprocess.run(["git", "-C", str(root), "worktree", "remove", "--force", str(tree)], capture_output=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("rev", help="the earlier revision (a commit, a tag, HEAD~1)")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--pairs", type=int, choices=(1, 35), default=1, help="(Kr, Tr) sets: 1, or Table 1's 35")
    args = ap.parse_args()
    with trees_against(args.rev) as (trees, tmp):
        caches = {k: Path(tmp) / f"cache-{k}" for k in trees}
        for k in trees:  # compile both first
            run(trees[k], caches[k])
        best = {k: float("inf") for k in trees}
        counts = {}
        for _ in range(args.rounds):
            for k in trees:
                t, counts[k] = run(trees[k], caches[k], args.pairs)
                best[k] = min(best[k], t)
        assert counts["before"] == counts["now"], counts
        print(f"revision {args.rev} against the working tree, {args.pairs} (Kr, Tr) set(s), {args.rounds} rounds, "
              "min of 10 calls each:")  # fmt: skip
        ratio = best["now"] / best["before"]
        print(f"  before {best['before']:.4f} s   now {best['now']:.4f} s   ratio now / before {ratio:.2f}")
        print(f"  counts (kinematic, fully, under per set) identical: {counts['now'][:6]}{' ...' * (args.pairs > 4)}")


if __name__ == "__main__":
    main()
