"""``handsynth compare HAND ...``: several hands side by side on one grid and object size."""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from functools import partial
from typing import Any

from ..design import ParameterError, renamed_keywords
from ..hands.units import LENGTH_UNITS, SERVO_UNITS
from ._common import KP_UNITS_HELP, HelpFormatter, add_renamed, count, number, quantity

__all__ = ["add", "run", "compare_hands"]

DEFAULT_SERVO = 100.0
"""The servo stiffness (units of ``k2``) of the ``held`` column with ``--stability``."""


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "compare",
        help="several hands side by side: workspaces, holding, the paper's numbers",
        description="Evaluate several hands (presets of handsynth hands, or hand files) on one grid and, with "
        "--or, one object size, each at its own file's Kr, Tr and joint limits (--kr, --tr override them all), "
        "and print one row each: kinematic, fully and under-actuated poses, with --stability the poses stable "
        "under force control and held by servos of --kp, and the paper's counts where the hand is "
        "a published design on the paper grid.",
        formatter_class=HelpFormatter,
    )
    p.add_argument("hands", nargs="+", metavar="HAND", help="a preset name (handsynth hands) or a hand file")
    p.add_argument("--grid", default="paper", help="a named grid (default: the paper's)")
    p.add_argument("--or", dest="or_", type=quantity(LENGTH_UNITS), default=None, metavar="OR",
                   help="one object diameter for every shorthand hand (finger lengths, or in mm, cm or m: 66mm, "
                        "through --finger-length or each hand's [units]); general hands keep their own object, "
                        "and the table says so")  # fmt: skip
    p.add_argument("--kr", type=number, default=None, help="one Kr for every hand (default: each file's, or 7)")
    p.add_argument("--tr", type=number, default=None, help="one Tr for every hand (default: each file's, or 0.9)")
    p.add_argument("--stability", action="store_true",
                   help="also the poses stable under force control and held by servos (docs/model.md "
                        "'Stability')")  # fmt: skip
    p.add_argument("--kp", type=quantity(SERVO_UNITS), default=None, metavar="KP",
                   help=f"with --stability: the held column's servo stiffness, units of k2 (default "
                        f"{DEFAULT_SERVO:g}); with --reach: the reach's (default each hand's own, else "
                        f"100). {KP_UNITS_HELP}, each hand's own")  # fmt: skip
    add_renamed(p, "--kp")
    g = p.add_argument_group("pads and reach (issue 39 item 29)")
    g.add_argument("--tip-radius", type=quantity(LENGTH_UNITS), default=None, metavar="R",
                   help="fingertip pads of radius R (finger lengths, or 6mm through --finger-length or each hand's "
                        "[units]) on every finger of every hand (docs/model.md "
                        "'Pads'; default: each file's own, else point contacts); --stability and --reach take the "
                        "rolling model")  # fmt: skip
    g.add_argument("--object", default=None, metavar="PRESET|KIND:KEY=VALUE,...",
                   help="one object shape for every hand (as workspace --object: a preset such as can-66x101mm "
                        "sized by each hand's finger length, or e.g. box:sides=0.5/0.5/0.5,rounding=0.05), touched "
                        "at each hand's own contact angles and heights (issue 40)")  # fmt: skip
    g.add_argument(
        "--tip-arc",
        type=number,
        default=None,
        metavar="RAD",
        help="with --tip-radius: the pads' usable arc, rad, (0, pi]",
    )
    g.add_argument("--reach", action="store_true",
                   help="also the reach from one start grasp: each hand's object ranges, its largest tilt and its "
                        "spin range, by --reach-method")  # fmt: skip
    g.add_argument(
        "--reach-method",
        choices=("continuation", "auto"),
        default="continuation",
        help="continuation: the same continuation samples for every hand (like for like, pads or not); "
        "auto: each hand's own reach method (grid, cover or continuation: handsynth reach)",
    )
    g.add_argument(
        "--rays", type=count(1), default=None, help="--reach: continuation runs a round (default 64, of 3 rounds)"
    )
    g.add_argument("--finger-length", type=number, default=None, metavar="METRES",
                   help="metres per finger length: the object and the reach's positions also in mm "
                        "(default: none, finger lengths only)")  # fmt: skip
    g.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="a progress bar over the hands on standard error (default: when it is a terminal)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON list instead of a table")
    p.add_argument("--plot", metavar="FILE.png", default=None,
                   help="a bar chart of the workspaces (and the paper's counts as marks); .png or .pdf")  # fmt: skip
    p.set_defaults(run=run)


@renamed_keywords
def compare_hands(names: list[str], grid_name: str, Or: float | str | None = None, kr: float | None = None,
                  tr: float | None = None, kp: float | str | None = None, *, tip_radius: float | str | None = None,
                  tip_arc: float | None = None, reach: bool = False, reach_method: str = "continuation",
                  rays: int | None = None, finger_length: float | None = None, reach_kp: float | str | None = None,
                  object_spec: str | None = None, progress=None) -> list[dict[str, Any]]:  # fmt: skip
    """One row per hand: its parameters, counts, holding (with ``kp``), the paper's counts where
    published (:func:`handsynth.report.summary.paper_counts`) and, with ``reach``, its reach.

    Parameters
    ----------
    Or, tip_radius, kp, reach_kp : float or str, optional
        In the model's units (finger lengths, ``k2``), or as a length (``66mm``) or a servo
        stiffness (``220N/mm``, ``50Nm/rad``) in SI, converted for each hand with its own
        ``[units]`` (or ``finger_length``) and ``k2`` (:mod:`handsynth.hands.units`; issue 39
        item 32).
    tip_radius, tip_arc : float, optional
        Pads on every finger of every hand (:meth:`handsynth.hands.hand.Hand.with_pads`).
    reach : bool
        The reach from one start grasp a hand (:func:`comparison_start`): the same start with
        pads as without, on any grid; ``reach_method`` ``continuation`` (the same samples for
        every hand) or ``auto`` (``reachable``'s choice); ``rays`` its runs a round; ``reach_kp``
        its servos (default each hand's own, else ``DEFAULT_KP``). A hand whose reach cannot start
        gets the reason in its row (``reach["error"]``), and the others go on.
    finger_length : float, optional
        Metres per finger length: the object's diameter and the reach's positions in mm too.
    object_spec : str, optional
        One object shape for every hand (:func:`handsynth.hands.objects.shape_from_spec`; a
        preset sized by each hand's own finger length), held at each hand's contact angles
        (:meth:`handsynth.hands.hand.Hand.with_object`). Refused with ``Or``.
    progress : callable, optional
        ``progress(done, total)`` over the hands.
    """
    import numpy as np

    from ..design import HandDesign, ModelOptions, ParameterError
    from ..engines import workspace
    from ..grid import get_grid
    from ..hands.hand import angles_in_degrees
    from ..hands.handfile import load_hand
    from ..hands.units import PhysicalScale, length_to_finger_lengths, servo_to_k2
    from ..model.kinematics import as_hand
    from ..model.stability import check_servo_stiffness, summarize
    from ..report.summary import paper_counts

    grid = get_grid(grid_name)
    if kp is not None and not isinstance(kp, str):
        kp = check_servo_stiffness(kp)
    if tip_arc is not None and tip_radius is None:
        raise ParameterError("--tip-arc needs --tip-radius (it is the pads' arc)")
    if finger_length is not None:
        from ..hands.units import FINGER_LENGTH_RANGE, check_finger_length

        try:
            finger_length = check_finger_length(finger_length)
        except ParameterError:
            raise ParameterError(f"--finger-length = {finger_length!r} is outside the allowed range "
                                 f"{FINGER_LENGTH_RANGE} (m)") from None  # fmt: skip
    if reach_method not in ("continuation", "auto"):
        raise ParameterError(f"--reach-method = {reach_method!r} is not one of: continuation, auto")
    if len(set(names)) != len(names):
        raise ParameterError(f"HAND: {sorted({n for n in names if names.count(n) > 1})[0]!r} is named twice")
    hands = [load_hand(name) for name in names]  # every file read before any work
    rows = []
    for done, (name, hf) in enumerate(zip(names, hands, strict=True)):
        if progress is not None:
            progress(done, len(names))
        hand, note = hf.hand, ""
        own_length = finger_length if finger_length is not None else (hf.units or {}).get("finger_length")
        params = hf.params()
        params = replace(params, **{k: v for k, v in (("Kr", kr), ("Tr", tr)) if v is not None})
        scale = (PhysicalScale(own_length, params.k2, (hf.units or {}).get("pulley_radius"))
                 if own_length is not None else None)  # fmt: skip
        hand_kp = None if kp is None else check_servo_stiffness(servo_to_k2(kp, scale, f"--kp for {name}"))
        hand_reach_kp = None if reach_kp is None else servo_to_k2(reach_kp, scale, f"--kp for {name}")
        if Or is not None:
            if isinstance(hand, HandDesign):
                try:
                    hand = replace(hand, Or=length_to_finger_lengths(Or, own_length, f"--or for {name}"))
                except ParameterError as exc:
                    raise ParameterError(f"--or for {name}: {exc}") from None
            else:
                note = "its own object (general hand)"
        if object_spec is not None:
            from ..hands.objects import shape_from_spec

            if Or is not None:
                raise ParameterError("--object gives the object; --or is the sphere's diameter: give one")
            try:
                shape, _ = shape_from_spec(object_spec, partial(_length, finger_length=own_length))
                hand = as_hand(hand).with_object(shape)
            except ParameterError as exc:
                raise ParameterError(f"--object for {name}: {exc}") from None
            note = shape.describe()
        point = hand
        if tip_radius is not None:
            try:
                radius = length_to_finger_lengths(tip_radius, own_length, f"--tip-radius for {name}")
                hand = as_hand(hand).with_pads(radius, tip_arc)
            except ParameterError as exc:
                raise ParameterError(f"--tip-radius for {name}: {exc}") from None
        options = ModelOptions(limits=hf.limits) if hf.limits is not None else ModelOptions()
        res = workspace(hand, params, grid, options, detail=False)
        h = as_hand(hand)
        row: dict[str, Any] = {
            "hand": name,
            "name": hf.name,
            "form": "shorthand" if isinstance(point, HandDesign) else "general",
            "or": float(point.Or) if isinstance(point, HandDesign) else None,
            "object_diameter": 2.0 * float(np.linalg.norm(h.contact_array, axis=1).mean()),  # the contacts' sphere
            "pads": [float(f.tip_radius) for f in h.fingers],
            "kr": params.Kr,
            "tr": params.Tr,
            "limits": options.limits.name if isinstance(point, HandDesign) else "the file's",
            "bases_deg": angles_in_degrees(h)[0],
            "kinematic": res.kinematic,
            "fully_actuated": res.fully_actuated,
            "under_actuated": res.under_actuated,
            "note": note,
            # the paper's counts are for its point contacts: none for a padded hand
            "paper": None if h.has_pads else paper_counts(hand, params, grid, options),
        }
        if finger_length is not None:
            row["finger_length_m"] = finger_length
            row["object_diameter_mm"] = 1000.0 * finger_length * row["object_diameter"]
        if hand_kp is not None:
            s = summarize(res.stability(), kps=(hand_kp,))
            held = s["held_curve"]["held"][0]
            row.update(stable=s["stable"], held=held, kp=hand_kp,
                       held_share=held / res.under_actuated if res.under_actuated else None)  # fmt: skip
        if reach:
            row["reach"] = _reach_row(name, hf, point, hand, params, options, grid, hand_reach_kp, reach_method, rays,
                                      finger_length)  # fmt: skip
        rows.append(row)
    if progress is not None:
        progress(len(names), len(names))
    return rows


def _length(value, name: str, finger_length: float | None) -> float:
    """A size of ``--object`` in finger lengths (a unit through the hand's own finger length)."""
    from ..hands.units import length_to_finger_lengths

    return length_to_finger_lengths(value, finger_length, name)


def comparison_start(point, params, options, actuation, kp: float):
    """The start grasp of a comparison's reach (issue 39 item 29): the hand's central grasp with
    point contacts on the paper grid (:func:`handsynth.manipulate.start_grasp`, ``auto``), the
    same whatever the comparison's grid, pads or method, so that pads against no pads start from
    one pose. Returns ``(x, y, z, rx, ry, rz)``."""
    from .. import manipulate as mp
    from ..grid import PAPER_GRID
    from ..manipulate.paths import _log

    g = mp.start_grasp(point, "auto", params=params, options=options, kp=kp, actuation=actuation, grid=PAPER_GRID)
    return [*map(float, g.p), *map(float, _log(g.R))]


def _reach_row(name, hf, point, hand, params, options, grid, kp, method, rays, finger_length) -> dict[str, Any]:
    """``compare --reach``'s columns for one hand: from :func:`comparison_start` (where the
    padded hand does not hold it, its own central grasp, and the row says so)."""
    from .. import manipulate as mp
    from ..hands.actuation import INDEPENDENT
    from ..manipulate import DEFAULT_KP
    from ..manipulate.paths import NoHeldStartError, _log

    act = hf.actuation or INDEPENDENT
    kp = kp if kp is not None else (act.kp if act.kp is not None else DEFAULT_KP)
    note = ""
    try:
        start = comparison_start(point, params, options, act, kp)
    except (NoHeldStartError, ParameterError) as exc:
        return {"error": f"no start grasp with point contacts at kp {kp:g} ({str(exc)[:160]})", "ranges": {},
                "kp": kp}  # fmt: skip
    kw = dict(params=params, options=options, kp=kp, actuation=act, grid=grid, rays=rays,
              method="continuation" if method == "continuation" else "auto")  # fmt: skip
    try:
        r = mp.reachable(hand, start, **kw)
    except ParameterError as exc:  # the padded hand does not hold the point contacts' start
        note = f"its own start: the point contacts' does not hold ({str(exc)[:80]})"
        try:
            r = mp.reachable(hand, "auto", **kw)
        except ParameterError as exc2:
            return {"error": f"no start grasp ({str(exc2)[:160]})", "ranges": {}, "kp": kp}
    rng = r.ranges()
    out = {"method": r.method, "kp": kp, "start": [*map(float, r.start.p), *map(float, _log(r.start.R))],
           "start_note": note, "reached": r.n, "error": "",
           "ranges": rng, "tilt_max": rng["tilt"][1] if rng else None,
           "spin_range": rng["spin"][1] - rng["spin"][0] if rng else None,
           "moved": sum(len(t.p) > 1 for t in r.rays) if r.method == "continuation" else None}  # fmt: skip
    if finger_length is not None and rng:
        out["ranges_mm"] = {k: [1000.0 * finger_length * v for v in rng[k]] for k in ("x", "y", "z")}
    return out


def _plot(rows: list[dict[str, Any]], path: str, grid_name: str, Or: float | None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    import numpy as np

    from ..io import atomic_path

    kinds = [("fully_actuated", "fully actuated"), ("under_actuated", "under-actuated")]
    if "held" in rows[0]:
        kps = sorted({r["kp"] for r in rows})
        kinds.append(("held", f"held at kp = {kps[0]:g} k2" if len(kps) == 1 else "held at each hand's kp"))
    x = np.arange(len(rows))
    w = 0.8 / len(kinds)
    fig, ax = plt.subplots(figsize=(max(6.0, 1.3 * len(rows) + 2), 4.2))
    for k, (key, label) in enumerate(kinds):
        at = x + (k - (len(kinds) - 1) / 2) * w
        values = [r[key] for r in rows]
        bars = ax.bar(at, [max(v, 0.5) for v in values], w, label=label, color=f"C{k}")  # 0 drawn as 0.5 (log)
        ax.bar_label(bars, labels=[f"{v:,}" for v in values], fontsize=7, rotation=90, padding=2)
        for i, r in enumerate(rows):
            ref = (r["paper"] or {}).get(key)
            if ref:
                ax.plot(x[i] + (k - (len(kinds) - 1) / 2) * w, ref, "k_", ms=16, mew=2,
                        label="the paper's count" if not ax.get_legend_handles_labels()[1].count(
                            "the paper's count") else None)  # fmt: skip
    ax.set_xticks(x, [r["name"] for r in rows], rotation=20, ha="right")  # the files' own names
    ax.set_yscale("log")  # a small hand's few poses beside a large hand's many
    ax.set_ylabel(f"poses ({grid_name} grid, log scale)")
    obj = (
        f"object diameter {Or:g}"
        if isinstance(Or, float)
        else f"object diameter {Or}"
        if Or
        else "each hand with its own object"
    )
    ax.set_title(f"workspaces side by side\n({obj}; each at its own Kr, Tr)", fontsize=10)
    ax.yaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:,.0f}" if v >= 1 else ""))
    ax.set_ylim(0.5, 4 * max(max(r[key] for r in rows) for key, _ in kinds) + 1)
    ax.legend(frameon=False, fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=150, format=path.rsplit(".", 1)[-1])
    plt.close(fig)


def run(args: argparse.Namespace) -> int:
    from ..io import check_output_file

    if args.plot:
        check_output_file(args.plot, "--plot", (".png", ".pdf"))
    if args.kp is not None and not (args.stability or args.reach):  # as workspace refuses it
        raise ParameterError("--kp needs --stability or --reach (it sets the servos the held column and the reach "
                             "are for)")  # fmt: skip
    kp = (args.kp if args.kp is not None else DEFAULT_SERVO) if args.stability else None
    if args.rays is not None and not args.reach:
        raise ParameterError("--rays needs --reach (it sets the reach's continuation runs)")
    from ..progress import ProgressBar

    bar = ProgressBar("compare", "hands", enabled=args.progress)
    try:
        rows = compare_hands(args.hands, args.grid, args.or_, args.kr, args.tr, kp, tip_radius=args.tip_radius,
                             tip_arc=args.tip_arc, reach=args.reach, reach_method=args.reach_method, rays=args.rays,
                             finger_length=args.finger_length, reach_kp=args.kp, object_spec=args.object,
                             progress=bar)  # fmt: skip
    finally:
        bar.close()
    if args.plot:
        _plot(rows, args.plot, args.grid, args.or_)
    if args.json:
        from ..io import json_safe

        print(json.dumps(json_safe(rows), indent=2, allow_nan=False))
        return 0
    hold = f" {'stable':>7} {'held':>8} {'held %':>6}" if kp is not None else ""
    pads = any(any(r["pads"]) for r in rows)
    reach = f" {'tilt max':>8} {'spin':>6}" if args.reach else ""
    pad_head = f"{'pads':>6}" if pads else ""
    w = max(20, *(len(r["hand"]) for r in rows))  # the hand column fits the longest name
    print(f"{'hand':<{w}} {'bases (deg)':>12} {'Or':>5}{pad_head} {'Kr':>4} {'Tr':>5} "
          f"{'kinematic':>10} {'fully act.':>10} {'under-act.':>10}{hold}{reach}  paper (FA / UA)")  # fmt: skip
    for r in rows:
        pad = ""
        if pads:
            pad = f" {r['pads'][0]:>5g}" if len(set(r["pads"])) == 1 else f" {'mixed':>5}"
        line = (f"{r['hand']:<{w}} {r['bases_deg']:>12} {r['or'] if r['or'] is not None else 'own':>5}{pad} "
                f"{r['kr']:>4g} {r['tr']:>5g} "
                f"{r['kinematic']:>10,} {r['fully_actuated']:>10,} {r['under_actuated']:>10,}")  # fmt: skip
        if kp is not None:
            share = "-" if r["held_share"] is None else f"{100 * r['held_share']:.1f}"
            line += f" {r['stable']:>7,} {r['held']:>8,} {share:>6}"
        if args.reach:
            rc = r["reach"]
            line += f" {rc['tilt_max']:>7.2f}° {rc['spin_range']:>5.2f}°" if rc["ranges"] else f" {'-':>8} {'-':>6}"
        p = r["paper"]
        if p:
            ua = f"{p['under_actuated']:,}" if p["under_actuated"] else "other Kr, Tr"
            line += f"  {p['fully_actuated']:,} / {ua}"
        print(line + (f"  ({r['note']})" if r["note"] else ""))
    if kp is not None:
        servos = f"{kp:g} k2" if not isinstance(kp, str) else f"{kp} (" + ", ".join(
            f"{r['hand']} {r['kp']:.4g} k2" for r in rows) + ")"  # fmt: skip
        print(f"\nheld: by servos of {servos} on each tendon and joint 1 (docs/model.md 'Stability'); held %: of "
              "the under-actuated poses" + ("; with pads the rolling model (M9)" if pads else ""))  # fmt: skip
    if args.reach:
        how = ("the same continuation samples for every hand (a lower bound)" if args.reach_method == "continuation"
               else "each hand's own reach method")  # fmt: skip
        print(f"reach: {how}, from each hand's central grasp with point contacts on the paper grid, with pads "
              "as without; tilt max: the object's largest tilt, spin: its spin range (deg)")  # fmt: skip
        for r in rows:
            rc = r["reach"]
            if rc["error"]:
                print(f"  {r['hand']:<{w}} not reached: {rc['error']}")
                continue
            mm = ""
            if "ranges_mm" in rc:
                mm = "; " + ", ".join(f"{k} {a:+.1f} .. {b:+.1f} mm" for k, (a, b) in rc["ranges_mm"].items())
            moved = "" if rc["moved"] is None or rc["moved"] else "; nothing reached beyond the start"
            print(f"  {r['hand']:<{w}} {rc['method']} at kp {rc['kp']:g}, {rc['reached']:,} reached, start z "
                  f"{rc['start'][2]:.4f}"
                  f"{mm}{moved}" + (f" ({rc['start_note']})" if rc["start_note"] else ""))  # fmt: skip
    if args.finger_length is not None:
        print("object diameters: " + ", ".join(f"{r['hand']} {r['object_diameter_mm']:.1f} mm" for r in rows)
              + f" (finger length {1000 * args.finger_length:g} mm)")  # fmt: skip
    print(f"grid {args.grid}; each hand at its file's Kr, Tr and joint limits unless --kr, --tr are given")
    if args.plot:
        print(f"wrote {args.plot}")
    return 0
