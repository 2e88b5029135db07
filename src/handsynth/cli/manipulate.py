"""``handsynth manipulate`` (follow a path of actuator commands from a grasp) and
``handsynth reach`` (the reachable workspace from a grasp): docs/model.md "Manipulation"."""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

from .._extras import require
from ..design import ParameterError
from ..hands.units import SERVO_UNITS
from ._common import KP_UNITS_HELP, HelpFormatter, add_progress, add_renamed, count, number, quantity

__all__ = ["add", "run_manipulate", "run_reach"]

_PATH_HELP = (
    "segments separated by ';', each NAME=CHANGE[,NAME=CHANGE...][@STEPS]: change those commands by CHANGE rad "
    "(a tendon's excursion t1-t3, a motor's angle: m1-m3, or the hand file's motor names), linearly over STEPS "
    "steps (default --steps); e.g. 't1=+0.02,t2=-0.01;m1=0.05@200'"
)


def _common(p: argparse.ArgumentParser) -> None:
    from .workspace import add_hand_arguments, add_si_arguments

    add_hand_arguments(p)
    add_si_arguments(p)
    g = p.add_argument_group("grasp and servos (docs/model.md 'Manipulation')")
    g.add_argument("--start", default="auto", metavar="auto|X,Y,Z[,RX,RY,RZ]",
                   help="the start grasp: auto (the upright held pose nearest the centre of the upright held "
                        "poses on --grid), or the object centre (finger lengths) and a rotation vector (rad); a "
                        "hand with couplings is moved to the nearest pose that meets them")  # fmt: skip
    g.add_argument("--kp", type=quantity(SERVO_UNITS), default=None, metavar="KP",
                   help="servo stiffness on every tendon and motor, units of k2 (> 0); default the hand file's "
                        f"[actuation] kp, else 100. {KP_UNITS_HELP}")  # fmt: skip
    add_renamed(g, "--kp")
    g.add_argument("--uncoupled", action="store_true",
                   help="ignore the hand file's [actuation] couplings: a motor on every joint 1 (the paper's "
                        "hand)")  # fmt: skip
    g.add_argument("--engine", choices=("fast", "numpy"), default="fast",
                   help="fast = the compiled solver kernel; numpy = the reference")  # fmt: skip


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "manipulate",
        help="move the object by the actuators: follow a path of commands from a grasp",
        description="Follow a path of actuator commands (tendon excursions, joint-1 motor angles) from a grasp, "
        "by quasi-static continuation: at every step the object sits at the minimum of the springs' and servos' "
        "energy on sticking contacts (Odhner & Dollar's energy minimization; docs/model.md 'Manipulation'), "
        "and the path stops at the first step that slips, slackens a tendon, reaches a limit, loses stability "
        "or becomes singular, saying which. A hand file's [actuation] gives its couplings (a fixed joint 1, "
        "one motor turning two fingers): handsynth hands marks the coupled presets.",
        formatter_class=HelpFormatter,
    )
    _common(p)
    g = p.add_argument_group("path")
    g.add_argument("--path", required=True, help=_PATH_HELP)
    g.add_argument("--steps", type=count(1), default=100, help="steps of a segment without its own @STEPS")
    g = p.add_argument_group("output")
    g.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    g.add_argument("--out", metavar="FILE.parquet", default=None,
                   help="one row per step: commands, object pose, joint angles, actuator forces, margins")  # fmt: skip
    g.add_argument(
        "--plot",
        metavar="FILE.png",
        default=None,
        help="the path in the x-z plane with the hand, its pose, forces and margins; .png or .pdf",
    )
    g.add_argument(
        "--html",
        metavar="FILE.html",
        default=None,
        help="one self-contained page with the hand and the object moving (Plotly; the viz extra)",
    )
    p.set_defaults(run=run_manipulate)

    p = sub.add_parser(
        "reach",
        help="the reachable workspace: the poses the hand reaches from a grasp by moving its motors",
        description="The poses the hand reaches from a grasp along valid paths (docs/model.md 'Manipulation'). "
        "A hand with six independent inputs (three tendons, a motor on each joint 1): the connected part of the "
        "grid's poses held at --kp that holds the start, checked by continuation runs along --rays directions "
        "(--method lattice: without the grid's walls). A hand with couplings has fewer inputs and reaches a set "
        "of fewer dimensions: it is covered in command space (--method cover: a lattice of its commands joined by "
        "continuation from the grasp, refined until a refinement changes its command region by < 10 %), and "
        "reported as the reached poses' ranges, the grid cells they fall in and the command region. A hand whose "
        "pads roll (--tip-radius) has a state that a pose does not fix: it is sampled by continuation along --rays "
        "directions of its commands (a lower bound of the set; --method cover covers it too, slowly). "
        "--method continuation samples any hand the same way.",
        formatter_class=HelpFormatter,
    )
    _common(p)
    from ..manipulate.cover import LEVELS, MAX_LEVELS, MIN_SPACING, SPACING

    g = p.add_argument_group("continuation")
    g.add_argument("--method", choices=("auto", "grid", "lattice", "cover", "continuation"), default="auto",
                   help="grid: the held grid poses connected to the start (six inputs, point contacts); "
                        "lattice: the same without the grid's walls, on the grid extended at its own spacing "
                        "while the set touches its sides (tilt to 180, spin to +-180 deg); cover: a lattice of "
                        "the commands joined by continuation from the grasp, halved until a refinement changes "
                        "its command region by < 10 %% (any hand); continuation: samples of continuation runs; "
                        "auto: grid where it applies, cover for a coupled hand of up to four inputs, continuation "
                        "for rolling pads and five inputs")  # fmt: skip
    g.add_argument(
        "--spacing",
        type=number,
        default=SPACING,
        help=f"--method cover: the command lattice's first spacing (rad, {MIN_SPACING:g}-1), halved at each level",
    )
    g.add_argument("--levels", type=count(1), default=LEVELS,
                   help=f"--method cover: the most spacings it is refined through (1-{MAX_LEVELS})")  # fmt: skip
    g.add_argument("--dexterous", type=_orientation_set("tilt", "spin"), default=None, metavar="tilt=T,spin=S",
                   help="the dexterous workspace (Merlet): the positions where every orientation with tilt <= T "
                        "and |spin| <= S (deg) is reached; with --method grid (orientations within the grid's) "
                        "or lattice")  # fmt: skip
    g.add_argument("--orientation", type=_orientation_set("tilt", "spin", "azimuth"), default=None,
                   metavar="tilt=T,spin=S[,azimuth=A]",
                   help="the constant-orientation workspace (Merlet): the positions reached at the grid's "
                        "orientation nearest this one (deg)")  # fmt: skip
    g.add_argument("--check", type=_check_count, default=1000,
                   help="--method lattice: cells checked by a continuation path, outward from the start in the "
                        "search's order (a number, or 'all'; 0 none)")  # fmt: skip
    g.add_argument("--rays", type=count(0), default=None,
                   help="continuation runs (default: 2 per input with the grid method, the check; 64 with the "
                        "continuation method, the samples)")  # fmt: skip
    g.add_argument("--generations", type=count(1), default=None,
                   help="rounds of runs, each from random steps the last reached (default: 1 with the grid "
                        "method, 3 with the continuation method)")  # fmt: skip
    g.add_argument("--ray-length", type=number, default=1.0, help="each run's command excursion (rad)")
    g.add_argument("--ray-step", type=number, default=0.01, help="each run's step (rad)")
    g.add_argument("--seed", type=count(0), default=0, help="seed of the random directions")
    g = p.add_argument_group("output")
    g.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    g.add_argument(
        "--plot",
        metavar="FILE.png",
        default=None,
        help="the reached centres in the x-z and x-y planes and the orientations; .png or .pdf",
    )
    g.add_argument("--html", metavar="FILE.html", default=None,
                   help="one self-contained page: the reached centres in 3-D, the orientations, and the "
                        "--dexterous and --orientation workspaces as traces (Plotly; the viz extra)")  # fmt: skip
    add_progress(g)
    p.set_defaults(run=run_reach)


def _setup(args: argparse.Namespace):
    from ..grid import get_grid
    from ..hands.actuation import INDEPENDENT
    from ..manipulate import DEFAULT_KP
    from ..model.stability import check_servo_stiffness
    from .workspace import hand_and_options, params_from, scale_from, servo_in_k2

    hand, options = hand_and_options(args)
    params = params_from(args)
    if args.kp is not None:  # in SI: through the hand's [units] or --finger-length, --k2, --pulley-radius
        args.kp = servo_in_k2(args.kp, args, params)
    args.scale = scale_from(args, params)
    actuation = getattr(args, "hand_actuation", None) or INDEPENDENT
    if args.uncoupled:
        actuation = actuation.uncoupled()
    kp = args.kp if args.kp is not None else (actuation.kp if actuation.kp is not None else DEFAULT_KP)
    kp = check_servo_stiffness(kp, name="--kp")
    grid = get_grid(args.grid)
    start: Any = args.start
    if start != "auto":
        try:
            start = [float(number(x)) for x in start.split(",")]
        except argparse.ArgumentTypeError as exc:
            raise ParameterError(f"--start = {args.start!r}: {exc}") from None
        if len(start) not in (3, 6):
            raise ParameterError(f"--start = {args.start!r} must be auto or 3 or 6 numbers X,Y,Z[,RX,RY,RZ]")
    return hand, options, params, kp, actuation, grid, start


def _name(args, hand) -> str:
    """The hand's label: the file or preset named, else the symmetric hand, with its pads (item 34)."""
    from ..hands.objects import Sphere
    from ..model.kinematics import as_hand
    from .workspace import _general_label

    h = as_hand(hand)
    if not h.has_pads and (h.object is None or isinstance(h.object, Sphere)):
        return args.hand or getattr(hand, "name", "the symmetric hand")
    if args.hand:
        return f"{args.hand}: {_general_label(h, named=True)}"
    return _general_label(h).replace("the paper's hand", "the symmetric hand")


def run_manipulate(args: argparse.Namespace) -> int:
    from .. import manipulate as mp
    from ..io import atomic_path, check_output_file, json_safe

    hand, options, params, kp, actuation, grid, start = _setup(args)
    mp.parse_path(args.path, actuation.names, args.steps)  # refused before any work
    for opt, suffixes in (("plot", (".png", ".pdf")), ("out", (".parquet",)), ("html", (".html",))):
        if getattr(args, opt) is not None:
            check_output_file(getattr(args, opt), f"--{opt}", suffixes)
    if args.html is not None:
        require("--html", "viz", "plotly")
    if args.out is not None:
        require("--out", "test", "pandas", "pyarrow")
    t0 = time.perf_counter()
    grasp = mp.start_grasp(hand, start, params=params, options=options, kp=kp, actuation=actuation, grid=grid,
                          engine=args.engine)  # fmt: skip
    traj = mp.follow(hand, grasp, args.path, params=params, options=options, kp=kp, actuation=actuation,
                    steps=args.steps, engine=args.engine)  # fmt: skip
    seconds = time.perf_counter() - t0
    title = f"handsynth manipulate: {_name(args, hand)}, kp {kp:g} k2, path {args.path}"
    if args.out:
        with atomic_path(args.out) as tmp:
            traj.to_dataframe().to_parquet(tmp, index=False)
    if args.plot:
        from ..viz.motion import plot_trajectory

        plot_trajectory(hand, traj, args.plot, title=title)
    if args.html:
        from ..viz.motion import write_trajectory_html

        write_trajectory_html(hand, traj, args.html, title=title)
    out = {"hand": _name(args, hand), "actuation": actuation.describe(), "actuators": list(traj.names), "kp": kp,
           "path": args.path, **traj.summary(), "start_commands": traj.u[0].tolist(),
           "end_commands": traj.u[-1].tolist(), "seconds": seconds, "engine": args.engine}  # fmt: skip
    if args.scale is not None:
        out["si"] = _path_si(args.scale, traj, kp, out)
    if args.json:
        print(json.dumps(json_safe(out), indent=2, allow_nan=False))
        return 0
    e, s = traj.p[-1], traj.p[0]
    holding = (f"holding  friction margin >= {out['min_margin']:.3g}, smallest eigenvalue >= "
               f"{out['min_eigenvalue']:.3g} k2" + (" (along the rolling motion, M9)" if traj.contacts is not None
                                                   else "") + "\n")  # fmt: skip
    if traj.contacts is not None:  # rolling pads (M7-M8): where the contacts went
        rolled = "/".join(f"{x:.2f}" for x in out["contacts_rolled_deg"])
        holding += f"rolling  the contacts rolled {rolled} deg over the object (fingers 1/2/3)\n"
    print(f"hand     {out['hand']}  ({actuation.describe()}; tendons t1-t3)\n"
          f"servos   kp {kp:g} k2 on {', '.join(traj.names)}\n"
          f"start    object at ({s[0]:.4f}, {s[1]:.4f}, {s[2]:.4f}) finger lengths  commands (rad) "
          + ", ".join(f"{n} {v:.4f}" for n, v in zip(traj.names, traj.u[0], strict=True)) + "\n"
          f"path     {args.path}: {traj.steps} of {traj.requested} steps, {traj.stop}"
          + (f" ({traj.stop_detail})" if traj.stop_detail else "") + "\n"
          f"end      object at ({e[0]:.4f}, {e[1]:.4f}, {e[2]:.4f}) finger lengths, turned {out['turn_deg']:.2f} deg, "
          f"travel {out['travel']:.4f} finger lengths\n"
          + holding
          + f"time     {seconds:.2f} s ({args.engine})")  # fmt: skip
    if args.scale is not None:
        _print_path_si(args.scale, out["si"], kp)
    for opt in ("out", "plot", "html"):
        if getattr(args, opt):
            print(f"wrote    {getattr(args, opt)}")
    return 0


def _path_si(scale, traj, kp: float, out: dict[str, Any]) -> dict[str, Any]:
    """``--si``'s numbers of a path (:class:`~handsynth.hands.units.PhysicalScale`): the object's
    start and end in mm, its travel, the servos as servo settings, and the actuators' forces at
    the end (tendon tensions in N, motor torques in N m; the model's are in units of ``k2``)."""
    forces: dict[str, float | None] = {}
    for k, name in enumerate(traj.names):
        a = float(traj.servo[-1, k])
        forces[name] = scale.tension(a, k) if k < 3 else scale.torque(a)
    return {"scale": scale.summary(kp), "start_mm": [scale.mm(x) for x in traj.p[0]],
            "end_mm": [scale.mm(x) for x in traj.p[-1]], "travel_mm": scale.mm(out["travel"]),
            "end_forces": forces,
            "end_forces_units": "tendons N (None without a pulley radius), motors N m"}  # fmt: skip


def _print_path_si(scale, si: dict[str, Any], kp: float) -> None:
    s, e = si["start_mm"], si["end_mm"]
    forces = si["end_forces"]
    parts = [f"{n} {v:.4g} N" if k < 3 and v is not None else f"{n} {v:.4g} N m" if v is not None else f"{n} -"
             for k, (n, v) in enumerate(forces.items())]  # fmt: skip
    print(f"\nin SI    {scale.describe()}\n"
          f"servos   {scale.servo_text(kp)}\n"
          f"object   from ({s[0]:.2f}, {s[1]:.2f}, {s[2]:.2f}) mm to ({e[0]:.2f}, {e[1]:.2f}, {e[2]:.2f}) mm, "
          f"travel {si['travel_mm']:.2f} mm\n"
          f"forces   at the end: {', '.join(parts)} (tendon tensions, motor torques)")  # fmt: skip


def _orientation_set(*keys: str):
    """An argparse type: :func:`handsynth.manipulate.lattice.parse_orientation_set` of ``keys``."""

    def parse(text: str) -> dict[str, float]:
        from ..manipulate.lattice import parse_orientation_set

        try:
            return parse_orientation_set(text, keys)
        except ParameterError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    return parse


def _merlet_label(key: str, d: dict[str, Any]) -> str:
    """The printed name of a Merlet workspace of ``reach`` (:func:`~handsynth.manipulate.lattice.workspace_label`)."""
    from ..manipulate.lattice import workspace_label

    return workspace_label(key, d)


def _check_count(text: str) -> int | None:
    """``--check``: a whole number >= 0, or ``all`` (None)."""
    if text.strip().lower() == "all":
        return None
    try:
        return count(0)(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"{text[:60]!r} is not a whole number >= 0 or 'all'") from None


def _print_lattice(lat: dict[str, Any], grid_name: str) -> None:
    """The lattice method's lines of ``reach``."""
    d = lat["lattice"]
    print(f"lattice    {d['positions']:,} positions x {d['orientations']:,} orientations (the {grid_name} grid "
          f"extended by {d['rings']} rings, {d['below']} layers below, {d['above']} above, {d['tilt_rings']} tilt "
          f"rings, {d['spins']} spins each side; {lat['rounds']} rounds)\n"
          f"inside     {lat['inside_base_grid']:,} of the reached cells are the {grid_name} grid's poses\n"
          f"volume     {lat['position_volume']:.4f} L^3 of positions; at most {100 * lat['orientation_share_max']:.1f} "
          "% of all orientations at one position")  # fmt: skip
    for d_, reasons in lat["limits"].items():
        print(f"  ends {d_:<6} {', '.join(f'{k} {v}' for k, v in reasons.items()) or '-'}")
    if lat["capped"]:
        print(f"capped     the lattice's own cap on: {', '.join(lat['capped'])} (the set may go on there)")
    if lat["checked"]:
        print(f"check      continuation paths to {lat['checked']:,} cells: {lat['confirmed']:,} reached "
              f"({100 * lat['confirmed'] / lat['checked']:.1f} %)")  # fmt: skip


def run_reach(args: argparse.Namespace) -> int:
    from .. import manipulate as mp
    from ..io import check_output_file, json_safe
    from ..manipulate.cover import CONVERGED
    from ..progress import ProgressBar

    hand, options, params, kp, actuation, grid, start = _setup(args)
    from ..manipulate.reach import resolve_method

    method = resolve_method(hand, actuation, args.method)
    for opt, given in (("--dexterous", args.dexterous), ("--orientation", args.orientation)):
        if given is not None and method not in ("grid", "lattice"):  # refused before any work (issue 39 item 14)
            raise ParameterError(
                f"{opt} needs the grid or lattice method's cells; this reach runs the {method} "
                "method (a coupled hand's or a padded hand's reach is sampled, not a set of cells)"
            )
    if args.plot is not None:
        check_output_file(args.plot, "--plot", (".png", ".pdf"))
    if args.html is not None:
        from .._extras import require

        check_output_file(args.html, "--html", (".html",))
        require("--html", "viz", "plotly")
    t0 = time.perf_counter()
    bar = ProgressBar("reach", "rays", enabled=args.progress)
    levels: list[str] = []  # the cover's convergence, one line a level
    try:
        reach = mp.reachable(hand, start, params=params, options=options, kp=kp, actuation=actuation, grid=grid,
                            rays=args.rays, ray_length=args.ray_length, ray_step=args.ray_step,
                            generations=args.generations, method=args.method, check=args.check,
                            engine=args.engine, seed=args.seed, progress=bar, spacing=args.spacing,
                            levels=args.levels, log=None if args.json else levels.append)  # fmt: skip
    finally:
        bar.close()
    merlet = {}
    if args.dexterous is not None:
        merlet["dexterous"] = reach.dexterous(args.dexterous["tilt"], args.dexterous["spin"])
    if args.orientation is not None:
        o = args.orientation
        merlet["constant_orientation"] = reach.constant_orientation(o["tilt"], o["spin"], o.get("azimuth", 0.0))
    seconds = time.perf_counter() - t0
    out = {"hand": _name(args, hand), "actuation": actuation.describe(), "kr": params.Kr, "tr": params.Tr, "kp": kp,
           "grid": grid.name, **reach.summary(), "seconds": seconds}  # fmt: skip
    out.update({k: {key: v for key, v in d.items() if key != "p"} for k, d in merlet.items()})
    if args.plot:
        from ..viz.motion import plot_reach

        plot_reach(reach, args.plot, title=f"handsynth reach: {out['hand']}, kp {kp:g} k2, grid {grid.name}",
                   marked={_merlet_label(k, d): d["p"] for k, d in merlet.items()})  # fmt: skip
    if args.html:
        from ..viz.motion import write_reach_html

        write_reach_html(reach, args.html, title=f"handsynth reach: {out['hand']}, kp {kp:g} k2, grid {grid.name}",
                         marked={_merlet_label(k, d): d["p"] for k, d in merlet.items()})  # fmt: skip
    if args.scale is not None:
        mm = {k: [args.scale.mm(v) for v in out["ranges"][k]] for k in ("x", "y", "z")}
        out["si"] = {"scale": args.scale.summary(kp), "ranges_mm": mm}
    if args.json:
        print(json.dumps(json_safe(out), indent=2, allow_nan=False))
        return 0
    rng = out["ranges"]
    from ..model.kinematics import as_hand

    why = (
        "rolling pads: a pose does not fix the contacts"
        if as_hand(hand).has_pads
        else "a coupled hand: fewer than six inputs"
        if not actuation.is_independent
        else "--method continuation"
    )
    what = ("grid poses (the connected part of the held poses that holds the start)" if reach.method == "grid"
            else "lattice cells (the held poses connected to the start, without the grid's walls)"
            if reach.method == "lattice" else f"cells of the command cover ({why})" if reach.method == "cover"
            else f"continuation samples, a lower bound ({why})")  # fmt: skip
    reached = f"{reach.n:,} {what}" + ("" if reach.lattice is not None else f"; {out['grid_cells']:,} grid cells")
    if reach.method == "continuation" and out["rays"] and not out["rays_moved"]:  # issue 39 item 11
        reached = (f"nothing beyond the start: every one of the {out['rays']} continuation runs stopped at its "
                   "first step (how, below); the ranges are the start's")  # fmt: skip
    print(f"hand       {out['hand']}  ({actuation.describe()}; Kr {params.Kr:g}, Tr {params.Tr:g})\n"
          f"grid       {grid.name}: under-actuated {reach.under_actuated:,}, stable {reach.stable:,}, "
          f"held at kp {kp:g}: {reach.valid:,}\n"
          f"reached    {reached}")  # fmt: skip
    res = out["resolution"]
    walls = (res or {}).get("grid_bound") or {}

    def end(k: str, i: int, text: str) -> str:  # a grid method's end at the grid's own bound: starred
        return text + ("*" if walls.get(k, [False, False])[i] else "")

    for k in ("x", "y", "z"):
        mm = f"  ({out['si']['ranges_mm'][k][0]:+.1f} .. {out['si']['ranges_mm'][k][1]:+.1f} mm)" if "si" in out else ""
        print(f"  {k:<8} {end(k, 0, f'{rng[k][0]:+.4f}')} .. {end(k, 1, f'{rng[k][1]:+.4f}')} finger lengths{mm}")
    for k in ("tilt", "spin"):
        print(f"  {k:<8} {end(k, 0, f'{rng[k][0]:+.2f}')} .. {end(k, 1, f'{rng[k][1]:+.2f}')} deg")
    if res is not None:  # issue 39 item 30: the cells' resolution, and which ends are the grid's
        st = res["step"]
        print(f"  resolved to the cells' steps, {st['x']:g} L, {st['tilt']:.4g} deg of tilt, {st['spin']:.4g} deg "
              "of spin: each end is the last cell reached, the set's bound lies within one step past it")  # fmt: skip
        if any(any(v) for v in walls.values()):
            print(f"  * the {grid.name} grid's own bound, not the hand's: the set may go on past it "
                  "(--method lattice extends the grid)")  # fmt: skip
    if reach.lattice is not None:
        _print_lattice(out["lattice"], grid.name)
    if reach.cover is not None:
        cov = out["cover"]
        for line in levels:
            print(line)
        last = cov["levels"][-1]
        state = "converged" if cov["converged"] else "not converged (a finer --spacing or more --levels)"
        if last["change"] is not None:
            state += (f": the last refinement changed the command region by {100 * last['change']:.1f} "
                      f"% (converged below {100 * CONVERGED:g} %)")  # fmt: skip
        print(f"cover      {cov['cells']:,} cells at spacing {cov['spacing']:g} rad, {state}; command volume "
              f"{cov['command_volume']:.4g} rad^{len(cov['inputs'])}")  # fmt: skip
        for k, (a, b) in cov["command_ranges"].items():
            print(f"  {k:<8} {a:+.4f} .. {b:+.4f} rad")
        print(f"  edges not reached: {', '.join(f'{k} {v}' for k, v in cov['stops'].items()) or '-'}")
    for key, d in merlet.items():
        rng = "; ".join(f"{k} {a:+.3f} .. {b:+.3f}" for k, (a, b) in d["ranges"].items()) or "none"
        print(f"{_merlet_label(key, d):<10} {d['positions']:,} positions, {d['volume']:.4f} L^3 ({rng})")
    if reach.agreement is not None:
        print(
            f"check      {len(reach.rays)} continuation runs: {100 * reach.agreement:.1f} % of their steps on a "
            f"held grid pose are in the reached set ({100 * reach.off_grid:.1f} % fall between held grid poses)"
        )
    stops = ", ".join(f"{k} {v}" for k, v in out["ray_stops"].items())
    if stops:
        print(f"runs ended {stops}")
    print(f"time       {seconds:.2f} s")
    if args.scale is not None:
        print(f"in SI      {args.scale.describe()}; servos {args.scale.servo_text(kp)}")
    for written in (args.plot, args.html):
        if written:
            print(f"wrote      {written}")
    return 0
