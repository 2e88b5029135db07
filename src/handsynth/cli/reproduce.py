"""``handsynth reproduce``: the paper's tables and figures, every published number compared."""

from __future__ import annotations

import argparse
import time

from ._common import HelpFormatter, count

__all__ = ["add", "run"]


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "reproduce",
        help="regenerate the paper's tables and figures and compare every published number",
        description=(
            "Run (or reuse, through the sweep result store under OUT/sweeps) the paper's studies and "
            "write Tables 3 and 5, the 2 %% best lists, Figures 5-13 (PNG and PDF), the comparison of "
            "every published number, a verdict on each conclusion of §6, and OUT/report.md and "
            "OUT/report.html. --quick uses the coarse grid and at most three values an axis "
            "(about 30 s; its sweep numbers are not comparable with the paper's). OUT must be new, "
            "empty or an earlier reproduce output (use --force otherwise)."
        ),
        formatter_class=HelpFormatter,
    )
    p.add_argument("--out", required=True, metavar="DIR", help="report folder (created; sweeps resumed)")
    p.add_argument("--quick", action="store_true", help="coarse grid, reduced axes")
    p.add_argument("--workers", type=count(1), default=None, help="local Dask worker processes (default: one a core)")
    p.add_argument("--force", action="store_true", help="write into DIR even if it holds other files")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..report.reproduce import reproduce

    t0 = time.perf_counter()
    print(f"handsynth reproduce{' --quick' if args.quick else ''} -> {args.out}")
    path = reproduce(args.out, quick=args.quick, workers=args.workers, force=args.force)
    print(f"wrote {path} and {path.with_suffix('.html')} in {time.perf_counter() - t0:.0f} s")
    return 0
