"""``handsynth plot``: contour and polygon plots of a sweep's results."""

from __future__ import annotations

import argparse

from ..design import ParameterError
from ._common import HelpFormatter

__all__ = ["add", "run"]

PARAMS = ("pr", "l", "or", "alpha", "beta", "kr", "tr", "k2", "mu", "grid")


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plot",
        help="contour or polygon plots of a sweep's results",
        description=(
            "Plot the results of a sweep folder (handsynth sweep --out DIR): filled contours of a "
            "workspace size over two parameter axes (one panel per value of --cols/--rows, the "
            "largest value over the other parameters), or one polygon per design over the "
            "swept parameters and the workspace centroid (--kind polygon)."
        ),
        formatter_class=HelpFormatter,
    )
    p.add_argument("dir", metavar="DIR", help="a sweep's result folder")
    p.add_argument("--kind", choices=("contour", "polygon"), default="contour")
    p.add_argument("--x", default="pr", help="horizontal axis (a parameter column)")
    p.add_argument("--y", default="l", help="vertical axis (a parameter column)")
    p.add_argument("--cols", default=None, help="one column of panels per value of this parameter")
    p.add_argument("--rows", default=None, help="one row of panels per value of this parameter")
    p.add_argument("--value", choices=("under_actuated", "fully_actuated", "kinematic"), default="under_actuated")
    p.add_argument("--out", required=True, metavar="FILE", help="output .png or .pdf")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..io import atomic_path, check_output_file
    from ..report import figures
    from ..sweep import load

    if args.kind == "contour":
        chosen = {n: getattr(args, n) for n in ("x", "y", "cols", "rows") if getattr(args, n) is not None}
        for name, col in chosen.items():
            if col not in PARAMS:
                raise ParameterError(f"--{name} = {col!r} is not a parameter; allowed: {', '.join(PARAMS)}")
        names = list(chosen)
        for a, name in enumerate(names):
            for other in names[a + 1 :]:
                if chosen[name] == chosen[other]:
                    raise ParameterError(f"--{name} and --{other} are both {chosen[name]!r}; give different parameters")
    out = check_output_file(args.out, "--out", (".png", ".pdf"))
    try:
        df = load(args.dir)
    except FileNotFoundError as exc:
        raise ParameterError(str(exc)) from None
    if df.empty:
        raise ParameterError(f"{args.dir} holds no finished units yet")
    if args.kind == "contour":
        for name in ("x", "y", "cols", "rows"):
            col = getattr(args, name)
            if col is not None and df[col].nunique() < (2 if name in ("x", "y") else 1):
                raise ParameterError(f"--{name} = {col!r} takes a single value in this sweep; pick a swept axis")
        fig = figures.contour_panels(df, args.x, args.y, args.value, cols=args.cols, rows=args.rows)
    else:
        if "ua_centroid_x" not in df:
            raise ParameterError("polygon plots need the centroid output (sweep.outputs)")
        fig = figures.polygon_figure(df)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, format=out.suffix.lower()[1:])
    print(f"wrote {args.out}")
    return 0
