"""Command line: ``handsynth workspace ...``. Thin: parses, calls the library, prints."""

from __future__ import annotations

import argparse
import json
import math
import sys
import threading
from collections.abc import Sequence

from . import __version__
from .design import (
    JOINT_LIMIT_PRESETS,
    SYMMETRIC_HAND,
    SYMMETRIC_PARAMS,
    HandDesign,
    JointLimits,
    ManipulationParams,
    ModelOptions,
    ParameterError,
)
from .engines import ENGINES
from .expr import parse_number
from .grid import NAMED_GRIDS, get_grid

__all__ = ["main"]

EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see --help)\n")


def _number(text: str) -> float:
    try:
        return parse_number(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _range(text: str) -> tuple[float, float]:
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"{text!r} is not a range LO,HI")
    lo, hi = (_number(p) for p in parts)
    return lo, hi


def _count(lowest: int):
    """An argparse type: a whole number >= ``lowest``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if value < lowest:
            raise argparse.ArgumentTypeError(f"{value} is outside the allowed range [{lowest}, inf)")
        return value

    return parse


def _add_progress(parser) -> None:
    parser.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bar on stderr (default: when stderr is a terminal)",
    )


def _add_workspace(sub: argparse._SubParsersAction) -> None:
    d, m = SYMMETRIC_HAND, SYMMETRIC_PARAMS
    p = sub.add_parser(
        "workspace",
        help="kinematic, fully actuated and under-actuated workspace of one hand",
        description=(
            "Compute the precision manipulation workspace of one three-fingered hand holding "
            "a round object (Borràs & Dollar, §3-§4): the kinematic workspace, the fully "
            "actuated workspace and the under-actuated (tendon + springs) workspace, as "
            "counts of object poses on the grid. Lengths are fractions of the finger length "
            "(l + d = 1). Angles are in radians; expressions such as pi/3 are accepted. "
            "Defaults: the symmetric hand of §5.4."
        ),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    g = p.add_argument_group("hand and object (Table 1)")
    g.add_argument("--pr", type=_number, default=d.Pr, help="palm diameter / finger length, > 0")
    g.add_argument("--l", type=_number, default=d.l, help="proximal link length, in (0, 1); distal d = 1 - l")
    g.add_argument(
        "--or", dest="or_", type=_number, default=d.Or, help="object diameter / finger length, in (0, pr + 2)"
    )
    g.add_argument("--alpha", type=_number, default=d.alpha, help="polar angle of finger bases 2, 3 (rad), in (0, pi)")
    g.add_argument("--beta", type=_number, default=d.beta, help="polar angle of contacts 2, 3 (rad), in (0, pi)")
    g = p.add_argument_group("under-actuation (§3.2)")
    g.add_argument("--kr", type=_number, default=m.Kr, help="spring stiffness ratio k3/k2, >= 0")
    g.add_argument("--tr", type=_number, default=m.Tr, help="transmission (pulley) ratio r3/r2, > 0")
    g.add_argument("--k2", type=_number, default=m.k2, help="proximal spring stiffness, > 0")
    g.add_argument("--mu", type=_number, default=m.mu, help="friction coefficient, >= 0")
    g = p.add_argument_group("model conventions (docs/model.md)")
    g.add_argument(
        "--limits",
        choices=sorted(JOINT_LIMIT_PRESETS),
        default="paper",
        help="joint-limit preset: paper = theta2 in [-90, 90] deg, theta3 in [0, 180] deg; "
        "stated = both flexions in [0, 90] deg",
    )
    for j in (1, 2, 3):
        g.add_argument(
            f"--theta{j}",
            type=_range,
            metavar="LO,HI",
            default=None,
            help=f"explicit range of joint {j} (rad), overrides the preset",
        )
    g.add_argument(
        "--theta1-mode",
        choices=("toward", "front", "any"),
        default="toward",
        help="joint-1 branch: toward = the finger plane turns to face the contact; "
        "front = it stays within 90 deg of its zero; any = either",
    )
    g.add_argument(
        "--contact-angle",
        type=_number,
        default=2 * math.pi / 3,
        help="minimum angle between distal link and outward normal (rad)",
    )
    g.add_argument(
        "--grid",
        choices=list(NAMED_GRIDS),
        default="paper",
        help="pose grid (paper: 4,879 positions x 305 orientations)",
    )
    g.add_argument(
        "--engine",
        choices=ENGINES,
        default=ENGINES[0],
        help="fast = compiled Numba kernels; numpy = the plain reference implementation",
    )
    g = p.add_argument_group("output")
    g.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    g.add_argument(
        "--plot",
        metavar="FILE.png",
        default=None,
        help="write a 3-D picture of the position workspace (like Figure 13); .png or .pdf",
    )
    _add_progress(g)
    p.set_defaults(run=_cmd_workspace)


def _options(args: argparse.Namespace) -> ModelOptions:
    base = JointLimits.preset(args.limits)
    ranges = {f"theta{j}": getattr(args, f"theta{j}") for j in (1, 2, 3)}
    if any(v is not None for v in ranges.values()):
        base = JointLimits(
            **{k: (v if v is not None else getattr(base, k)) for k, v in ranges.items()},
            name=f"{base.name}+custom",
        )
    return ModelOptions(limits=base, contact_angle=args.contact_angle, theta1_mode=args.theta1_mode)


def _cmd_workspace(args: argparse.Namespace) -> int:
    from .engines import workspace
    from .progress import ProgressBar

    design = HandDesign(Pr=args.pr, l=args.l, Or=args.or_, alpha=args.alpha, beta=args.beta)
    params = ManipulationParams(Kr=args.kr, Tr=args.tr, k2=args.k2, mu=args.mu)
    options = _options(args)
    grid = get_grid(args.grid)
    if args.plot is not None and args.plot.rsplit(".", 1)[-1].lower() not in ("png", "pdf"):
        raise ParameterError(f"--plot = {args.plot!r} must end in .png or .pdf")
    bar = ProgressBar("workspace", "poses", enabled=args.progress)
    # On a fresh install the fast engine's kernels compile first (Numba caches them): say so
    # if nothing has come back after a few seconds, instead of sitting silent.
    notice = threading.Timer(
        3.0,
        lambda: print(
            "handsynth: compiling the fast engine's kernels (first run only, about a minute) ...",
            file=sys.stderr,
            flush=True,
        ),
    )
    notice.daemon = True
    if args.engine == "fast":
        notice.start()
    try:
        result = workspace(design, params, grid, options, engine=args.engine, detail=False, progress=bar)
    finally:
        notice.cancel()
        bar.close()
    if args.plot:
        from .report.workspace_plot import plot_position_workspace

        plot_position_workspace(result, args.plot)
    summary = result.summary()
    if args.json:
        out = {
            "poses": result.n_poses,
            "kinematic": result.kinematic,
            "fully_actuated": result.fully_actuated,
            "under_actuated": result.under_actuated,
            "under_share": summary["under_share"],
            "seconds": result.seconds,
            "engine": result.engine,
            "parameters": {
                "pr": design.Pr,
                "l": design.l,
                "or": design.Or,
                "alpha": design.alpha,
                "beta": design.beta,
                "kr": params.Kr,
                "tr": params.Tr,
                "k2": params.k2,
                "mu": params.mu,
            },
            "centroid": {"x": summary["centroid_x"], "z": summary["centroid_z"]},
            "torque": {"median": summary["torque_median"], "max": summary["torque_max"]},
            "grid": grid.describe(),
            "options": options.describe(),
            "version": __version__,
        }
        print(json.dumps(_json_safe(out), indent=2, allow_nan=False))
        return 0
    print(
        f"hand   Pr {design.Pr:g}  l {design.l:g}  Or {design.Or:g}  "
        f"alpha {design.alpha:.4g}  beta {design.beta:.4g}   (radians)\n"
        f"under  Kr {params.Kr:g}  Tr {params.Tr:g}  k2 {params.k2:g}  mu {params.mu:g}\n"
        f"grid   {grid.name}: {grid.n_poses:,} poses ({grid.n_positions:,} positions x "
        f"{grid.n_orientations} orientations)   limits {options.limits.name}   engine {result.engine}\n"
    )
    fa = result.fully_actuated
    rows = [
        ("kinematic", result.kinematic, ""),
        ("fully actuated", fa, ""),
        ("under-actuated", result.under_actuated, f"{result.under_share:6.1%} of fully actuated"),
    ]
    print(f"{'workspace':<16}{'poses':>10}")
    for name, n, note in rows:
        print(f"{name:<16}{n:>10,}  {note}")
    print(f"\n{result.seconds:.2f} s")
    if args.plot:
        print(f"wrote {args.plot}")
    return 0


def _finite(x: object) -> float | None:
    """JSON has no NaN or inf: an undefined value (an empty workspace's centroid) or an
    unbounded joint limit is null."""
    v = float(x)  # type: ignore[arg-type]
    return v if math.isfinite(v) else None


def _json_safe(obj: object) -> object:
    """``obj`` with numpy scalars made plain and non-finite floats made null."""
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, bool | int | str) or obj is None:
        return obj
    return _finite(obj)


def _add_sweep(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="evaluate a design sweep (TOML spec) on Dask, resumable",
        description=(
            "Run the design sweep described by SPEC (a TOML file; the paper's studies are in "
            "sweeps/) and store one row per evaluated parameter combination in OUT/results.parquet. "
            "Each geometry is one unit of work, written to OUT/parts/ when it finishes: an "
            "interrupted sweep (Ctrl-C, a killed process, a dead worker) loses only the units in "
            "flight, and the same command resumes it. By default a local Dask cluster (one worker "
            "process a core, loopback only) does the work; --scheduler sends it to a running "
            "Dask cluster instead."
        ),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("spec", metavar="SPEC.toml", help="sweep specification")
    p.add_argument("--out", required=True, metavar="DIR", help="results folder (created; resumed if it exists)")
    p.add_argument("--workers", type=_count(1), default=None, help="local worker processes (default: one a core)")
    p.add_argument(
        "--scheduler", default=None, metavar="ADDRESS", help="address of a running Dask scheduler, e.g. tcp://host:8786"
    )
    p.add_argument("--force", action="store_true", help="adopt SPEC even if DIR holds another spec's results")
    p.add_argument("--top", type=_count(0), default=5, help="how many best designs the summary lists")
    _add_progress(p)
    p.set_defaults(run=_cmd_sweep)


def _cmd_sweep(args: argparse.Namespace) -> int:
    import time

    from .progress import ProgressBar
    from .sweep import load_spec, run

    spec = load_spec(args.spec)
    bar = ProgressBar(f"sweep {spec.name}", "units", enabled=args.progress)
    t0 = time.perf_counter()
    try:
        df = run(spec, args.out, workers=args.workers, scheduler=args.scheduler, force=args.force, progress=bar)
    except KeyboardInterrupt:
        bar.close()
        print(
            f"handsynth sweep: interrupted; finished units are kept in {args.out}, "
            "run the same command again to resume",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    finally:
        bar.close()
    seconds = time.perf_counter() - t0
    n_units = len(spec.units())
    print(f"sweep {spec.name}: {len(df):,} rows, {n_units:,} units, {seconds:.1f} s -> {args.out}/results.parquet")
    if len(df) and args.top:
        geometry = [c for c in ("pr", "l", "or", "alpha", "beta", "grid") if df[c].nunique() > 1]
        manipulation = [c for c in ("kr", "tr", "k2", "mu") if df[c].nunique() > 1]
        best_ua = df.sort_values("under_actuated", ascending=False, kind="stable").head(args.top)
        print("\nbest under-actuated:")
        print(best_ua[[*geometry, *manipulation, "fully_actuated", "under_actuated"]].to_string(index=False))
        best_fa = df.drop_duplicates(subset=["pr", "l", "or", "alpha", "beta", "grid"])
        best_fa = best_fa.sort_values("fully_actuated", ascending=False, kind="stable").head(args.top)
        print("\nbest fully actuated:")
        print(best_fa[[*geometry, "fully_actuated"]].to_string(index=False))
    return 0


def _add_reproduce(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "reproduce",
        help="regenerate the paper's tables and figures and compare every published number",
        description=(
            "Run (or reuse, through the sweep result store under OUT/sweeps) the paper's studies and "
            "write Tables 3 and 5, the 2 %% best lists, Figures 5-13 (PNG and PDF), the comparison of "
            "every published number, a verdict on each conclusion of §6, and OUT/report.md and "
            "OUT/report.html. --quick uses the coarse grid and at most three values an axis "
            "(a few minutes; its sweep numbers are not comparable with the paper's)."
        ),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--out", required=True, metavar="DIR", help="report folder (created; sweeps resumed)")
    p.add_argument("--quick", action="store_true", help="coarse grid, reduced axes")
    p.add_argument("--workers", type=_count(1), default=None, help="local Dask worker processes (default: one a core)")
    p.set_defaults(run=_cmd_reproduce)


def _cmd_reproduce(args: argparse.Namespace) -> int:
    import time

    from .report.reproduce import reproduce

    t0 = time.perf_counter()
    print(f"handsynth reproduce{' --quick' if args.quick else ''} -> {args.out}")
    path = reproduce(args.out, quick=args.quick, workers=args.workers)
    print(f"wrote {path} and {path.with_suffix('.html')} in {time.perf_counter() - t0:.0f} s")
    return 0


def _add_plot(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plot",
        help="contour or polygon plots of a sweep's results",
        description=(
            "Plot the results of a sweep folder (handsynth sweep --out DIR): filled contours of a "
            "workspace size over two parameter axes (one panel per value of --cols/--rows, the "
            "largest value over the other parameters), or one polygon per design over the "
            "swept parameters and the workspace centroid (--kind polygon)."
        ),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("dir", metavar="DIR", help="a sweep's result folder")
    p.add_argument("--kind", choices=("contour", "polygon"), default="contour")
    p.add_argument("--x", default="pr", help="horizontal axis (a parameter column)")
    p.add_argument("--y", default="l", help="vertical axis (a parameter column)")
    p.add_argument("--cols", default=None, help="one column of panels per value of this parameter")
    p.add_argument("--rows", default=None, help="one row of panels per value of this parameter")
    p.add_argument("--value", choices=("under_actuated", "fully_actuated", "kinematic"), default="under_actuated")
    p.add_argument("--out", required=True, metavar="FILE", help="output .png or .pdf")
    p.set_defaults(run=_cmd_plot)


def _cmd_plot(args: argparse.Namespace) -> int:
    from .io import atomic_path
    from .report import figures
    from .sweep import load

    if args.out.rsplit(".", 1)[-1].lower() not in ("png", "pdf"):
        raise ParameterError(f"--out = {args.out!r} must end in .png or .pdf")
    try:
        df = load(args.dir)
    except FileNotFoundError as exc:
        raise ParameterError(str(exc)) from None
    if df.empty:
        raise ParameterError(f"{args.dir} holds no finished units yet")
    params = ("pr", "l", "or", "alpha", "beta", "kr", "tr", "k2", "mu", "grid")
    if args.kind == "contour":
        for name in ("x", "y", "cols", "rows"):
            col = getattr(args, name)
            if col is not None and col not in params:
                raise ParameterError(f"--{name} = {col!r} is not a parameter; allowed: {', '.join(params)}")
            if col is not None and df[col].nunique() < (2 if name in ("x", "y") else 1):
                raise ParameterError(f"--{name} = {col!r} takes a single value in this sweep; pick a swept axis")
        fig = figures.contour_panels(df, args.x, args.y, args.value, cols=args.cols, rows=args.rows)
    else:
        if "ua_centroid_x" not in df:
            raise ParameterError("polygon plots need the centroid output (sweep.outputs)")
        fig = figures.polygon_figure(df)
    fmt = args.out.rsplit(".", 1)[-1].lower()
    with atomic_path(args.out) as tmp:
        fig.savefig(tmp, format=fmt)
    print(f"wrote {args.out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="handsynth",
        description="Dimensional synthesis of three-fingered robot hands for maximal precision "
        "manipulation workspace (Borràs & Dollar). Angles are in radians.",
    )
    parser.add_argument("--version", action="version", version=f"handsynth {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)
    _add_workspace(sub)
    _add_sweep(sub)
    _add_reproduce(sub)
    _add_plot(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except ParameterError as exc:
        print(f"{parser.prog} {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"\n{parser.prog} {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # output piped into head & co.
        sys.stderr.close()
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
