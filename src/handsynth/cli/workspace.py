"""``handsynth workspace``: the three workspaces of one hand."""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from .._extras import require
from ..design import (
    BOUNDS,
    DEFAULT_OPTIONS,
    JOINT_LIMIT_PRESETS,
    SYMMETRIC_HAND,
    SYMMETRIC_PARAMS,
    THETA1_MODES,
    HandDesign,
    JointLimits,
    ManipulationParams,
    ModelOptions,
    ParameterError,
)
from ..engines import ENGINES
from ..grid import NAMED_GRIDS, PAPER_GRID, get_grid
from ..hands.hand import Hand
from ..hands.handfile import load_hand
from ..hands.units import LENGTH_UNITS, SERVO_UNITS
from ..io import json_safe
from ..report.summary import json_summary, limits_used
from ._common import KP_UNITS_HELP, HelpFormatter, add_progress, add_renamed, number, number_range, quantity

__all__ = ["add", "run", "add_hand_arguments", "hand_from", "options_from", "hand_and_options",
           "params_from"]  # fmt: skip

VIEW_SERVO_STIFFNESS = 100.0
"""The servo stiffness (units of ``k2``) ``--html`` colours what is held at, with
``--stability`` and no ``--kp``."""


def add_urdf_arguments(g) -> None:
    """``--urdf``, ``--tips``, ``--palm-frame``, ``--xacro-arg``, ``--package-dir`` (the hand
    options, and ``handsynth hands --urdf``)."""
    g.add_argument(
        "--urdf",
        metavar="FILE",
        default=None,
        help="a URDF or xacro hand, handsynth's own or a maker's (chains of two or three revolute joints off one "
        "palm: read by structure, with a palm frame, joint zeros and signs, fixed joints 1 and mimic couplings; "
        "docs/interop.md); its contacts come from its object_contact1..3 frames, else at the bases' polar angles "
        "on an object of diameter --or (default 0.5), or at --beta's angles",
    )
    g.add_argument(
        "--tips",
        metavar="T1,T2,T3",
        default=None,
        help="with --urdf: the three fingertip links, finger 1 first (default finger1_tip,finger2_tip,finger3_tip); "
        "LINK:x,y,z puts a tip at that point of the link's frame (metres), for a file whose distal links have no "
        "tip frame",
    )
    g.add_argument(
        "--palm-frame",
        metavar="LINK",
        default=None,
        help="with --urdf: the link whose frame is the palm (its z the palm normal; its origin moved along z onto "
        "the bases' plane; finger 1 turned onto -x); default the root link where the bases lie in its z = 0, "
        "else a frame fitted to the bases",
    )
    g.add_argument(
        "--xacro",
        action="store_true",
        default=None,
        help="with --urdf: compile the file with xacro even without a .xacro name (a .urdf is otherwise read as "
        "plain XML); xacro's ${...} and $(eval) are limited to arithmetic on numbers and the file's properties",
    )
    g.add_argument(
        "--xacro-arg",
        metavar="NAME:=VALUE",
        action="append",
        default=None,
        help="with a xacro --urdf: a $(arg NAME) value (repeat the option for more)",
    )
    g.add_argument(
        "--package-dir",
        metavar="DIR",
        action="append",
        default=None,
        help="with a xacro --urdf: a folder holding the packages its $(find PKG) names (repeatable)",
    )


def add_hand_arguments(p: argparse.ArgumentParser) -> argparse._ArgumentGroup:
    """The hand, under-actuation and model-convention options (shared by ``workspace``,
    ``export`` and ``validate``); returns the model-conventions group."""
    d, m, o = SYMMETRIC_HAND, SYMMETRIC_PARAMS, DEFAULT_OPTIONS
    b = BOUNDS
    g = p.add_argument_group("hand and object (Table 1; defaults: the symmetric hand of §5.4, or --hand)")
    g.add_argument(
        "--hand",
        metavar="FILE|PRESET",
        default=None,
        help="a hand file (TOML, docs/model.md) or a preset's name (handsynth hands lists them); "
        "the options below override a shorthand hand file's values",
    )
    add_urdf_arguments(g)
    g.add_argument(
        "--finger-length",
        type=number,
        default=None,
        metavar="METRES",
        help="metres per model length unit (URDF/MJCF lengths, --samples, --si), [0.0001, 100]; default the hand "
        "file's [units] finger_length, else 0.1",
    )
    g.add_argument(
        "--tip-radius",
        default=None,
        metavar="R|R1,R2,R3",
        help="fingertip pads: each pad's radius in finger lengths, [0, 1] and below the object's radius, one "
        "for every finger or three, or in mm or m (6mm: with --finger-length or a hand file's [units]) "
        "(docs/model.md 'Pads'; default: the hand file's, else 0, the paper's point "
        "contact); the pads roll in manipulate, reach and the stability model (M7-M10)",
    )
    g.add_argument(
        "--tip-arc",
        type=number,
        default=None,
        metavar="RAD",
        help="with --tip-radius: the pads' usable arc about the distal link, rad, (0, pi] (default: pi minus "
        "--contact-angle, the paper's test)",
    )
    g.add_argument(
        "--object",
        default=None,
        metavar="PRESET|KIND:KEY=VALUE,...",
        help="the object's shape (issue 40; docs/model.md 'Objects'), touched where rays from its axis at "
        "the hand's contact angles and heights meet it: a preset (ball-65mm, can-66x101mm, cube-50mm, "
        "egg-45x60mm, hex-prism-40x60mm: with --finger-length or [units]) or sphere:diameter=D, "
        "ellipsoid:semi_axes=A/B/C, cylinder:radius=R,length=H[,rounding=E], capsule:radius=R,length=H, "
        "box:sides=X/Y/Z[,rounding=E], mesh:file=F.stl[,scale=S][,rounding=E]; sizes in finger lengths or "
        "mm/cm/m (default: the hand file's, else the sphere of --or)",
    )
    g.add_argument("--pr", type=number, default=None, help=f"palm diameter / finger length, in {b['Pr'].describe()} "
                   f"(default: {d.Pr:g})")  # fmt: skip
    g.add_argument("--l", type=number, default=None, help=f"proximal link length, in {b['l'].describe()}; distal "
                   f"d = 1 - l (default: {d.l:g})")  # fmt: skip
    g.add_argument(
        "--or",
        dest="or_",
        metavar="OR",
        type=quantity(LENGTH_UNITS),
        default=None,
        help=f"object diameter / finger length, in {b['Or'].describe('pr + 2')} (default: {d.Or:g}), or in mm, "
        "cm or m (66mm: with --finger-length or a hand file's [units])",
    )
    g.add_argument("--alpha", type=number, default=None, help="polar angle of finger bases 2, 3 (rad), in (0, pi) "
                   "(default: pi/3)")  # fmt: skip
    g.add_argument("--beta", type=number, default=None, help="polar angle of contacts 2, 3 (rad), in (0, pi) "
                   "(default: pi/3)")  # fmt: skip
    g = p.add_argument_group("under-actuation (§3.2)")
    own = "; default %s, or the hand file's [manipulation]"
    g.add_argument("--kr", type=number, default=None,
                   help=f"spring stiffness ratio k3/k2, in {b['Kr'].describe()}{own % f'{m.Kr:g}'}")  # fmt: skip
    g.add_argument("--tr", type=number, default=None,
                   help=f"transmission (pulley) ratio r3/r2, in {b['Tr'].describe()}{own % f'{m.Tr:g}'}")  # fmt: skip
    g.add_argument("--k2", type=number, default=None,
                   help=f"proximal spring stiffness, in {b['k2'].describe()} (scales torques, not the workspace)"
                        f"{own % f'{m.k2:g}'}")  # fmt: skip
    g.add_argument("--mu", type=number, default=None,
                   help=f"friction coefficient, in {b['mu'].describe()}{own % f'{m.mu:g}'}")  # fmt: skip
    g = p.add_argument_group("model conventions (docs/model.md)")
    g.add_argument(
        "--limits",
        choices=sorted(JOINT_LIMIT_PRESETS),
        default=None,
        help="joint-limit preset: paper = theta2 in [-90, 90] deg, theta3 in [0, 180] deg; "
        f"stated = both flexions in [0, 90] deg (default: a hand file's [limits], else {o.limits.name})",
    )
    for j in (1, 2, 3):
        g.add_argument(
            f"--theta{j}",
            type=number_range,
            metavar="LO,HI",
            default=None,
            help=f"explicit range of joint {j} (rad), overrides the preset",
        )
    g.add_argument(
        "--theta1-mode",
        choices=THETA1_MODES,
        default=o.theta1_mode,
        help="joint-1 branch: toward = the finger plane turns to face the contact; "
        "front = it stays within 90 deg of its zero; any = either",
    )
    g.add_argument(
        "--contact-angle",
        type=number,
        default=o.contact_angle,
        help="minimum angle between distal link and outward normal (rad), in [0, pi]",
    )
    g.add_argument(
        "--grid",
        choices=list(NAMED_GRIDS),
        default=PAPER_GRID.name,
        help="pose grid (paper: 4,879 positions x 305 orientations)",
    )
    return g


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "workspace",
        help="kinematic, fully actuated and under-actuated workspace of one hand",
        description=(
            "Compute the precision manipulation workspace of one three-fingered hand holding "
            "a round object (Borràs & Dollar, §3-§4): the kinematic workspace, the fully "
            "actuated workspace and the under-actuated (tendon + springs) workspace, as "
            "counts of object poses on the grid. Lengths are fractions of the finger length "
            "(l + d = 1). Angles are in radians; expressions such as pi/3 and negative values "
            "such as --theta2 -0.3,1.2 are accepted. Defaults: the symmetric hand of §5.4."
        ),
        formatter_class=HelpFormatter,
    )
    g = add_hand_arguments(p)
    g.add_argument(
        "--engine",
        choices=ENGINES,
        default=ENGINES[0],
        help="fast = compiled Numba kernels; numpy = the plain reference implementation",
    )
    g = p.add_argument_group("holding (docs/model.md 'Stability')")
    g.add_argument(
        "--stability",
        action="store_true",
        help="also say which under-actuated equilibria can be held: stable under force control, the critical "
        "servo stiffness kp* (units of k2) that holds each, the workspace held as a function of kp",
    )
    g.add_argument(
        "--kp",
        type=quantity(SERVO_UNITS),
        default=None,
        metavar="KP",
        help="with --stability: the poses held by servos of stiffness KP k2 on each tendon and joint 1, and "
        f"their disturbance margins (force, units of k2/L; moment, k2); > 0. {KP_UNITS_HELP}",
    )
    add_renamed(g, "--kp")
    g = p.add_argument_group("output")
    g.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    g.add_argument(
        "--plot",
        metavar="FILE.png",
        default=None,
        help="write a 3-D picture of the position workspace (like Figure 13); .png or .pdf",
    )
    g.add_argument(
        "--html",
        metavar="FILE.html",
        default=None,
        help="write one self-contained page (works offline): the 3-D position workspace, its x-z section "
        "and the hand at any pose you click (Plotly; the viz extra); with --stability also what is held, "
        "position by position (stable / held by the servos / not held at --kp, default 100 k2), "
        "with the margin on hover",
    )
    g.add_argument(
        "--out",
        metavar="FILE.parquet",
        default=None,
        help="write one row per kinematic pose (position, orientation, joint angles, actuation torques, "
        "the three workspace flags; with --stability each pose's holding) as Parquet",
    )
    add_progress(g)
    add_si_arguments(p)
    p.set_defaults(run=run)


def options_from(args: argparse.Namespace, file_limits: JointLimits | None = None) -> ModelOptions:
    """The model conventions the options ask for (a hand file's limits unless --limits)."""
    if args.limits is None and file_limits is not None:
        base = file_limits
    else:
        base = JointLimits.preset(args.limits or DEFAULT_OPTIONS.limits.name)
    ranges = {f"theta{j}": getattr(args, f"theta{j}") for j in (1, 2, 3)}
    if any(v is not None for v in ranges.values()):
        base = JointLimits(
            **{k: (v if v is not None else getattr(base, k)) for k, v in ranges.items()},
            name=f"{base.name}+custom",
        )
    return ModelOptions(limits=base, contact_angle=args.contact_angle, theta1_mode=args.theta1_mode)


def hand_and_options(args: argparse.Namespace) -> tuple[HandDesign | Hand, ModelOptions]:
    """The hand and the model options, with the limit options applied to every finger.

    docs/model.md's rule, for both forms of hand file: a file's limits (its ``[limits]``,
    a general hand's per-finger ranges) apply unless ``--limits`` is given, which replaces
    them all; ``--theta1..3`` then replace that joint's range on every finger.
    """
    hand, file_limits = hand_from(args)
    hand = _with_object(args, hand)
    hand = _with_pads(args, hand)
    options = options_from(args, file_limits)
    ranges = {f"theta{j}": getattr(args, f"theta{j}") for j in (1, 2, 3) if getattr(args, f"theta{j}") is not None}
    if isinstance(hand, Hand) and (args.limits is not None or ranges):
        fingers = []
        for f in hand.fingers:
            own = f.limits if args.limits is None else None
            if own is not None and ranges:
                own = JointLimits(**{k: ranges.get(k, getattr(own, k)) for k in ("theta1", "theta2", "theta3")},
                                  name=f"{own.name}+custom")  # fmt: skip
            fingers.append(replace(f, limits=own))
        hand = replace(hand, fingers=tuple(fingers))
    return hand, options


def _with_object(args: argparse.Namespace, hand: HandDesign | Hand) -> HandDesign | Hand:
    """The hand holding ``--object`` (issue 40): each contact where the ray from the object's axis at
    that contact's polar angle and height meets the shape (O2). A one-line error where the shape
    leaves a contact on an unrounded edge or a pad too large for it."""
    spec = getattr(args, "object", None)
    if spec is None:
        return hand
    if args.or_ is not None:
        raise ParameterError("--object gives the object; --or is the sphere's diameter: give one")
    from ..hands.objects import shape_from_spec
    from ..model.kinematics import as_hand

    shape, note = shape_from_spec(spec, lambda v, name: length_in_finger_lengths(v, args, name))
    if note:
        print(f"note: {note}")
    try:
        return as_hand(hand).with_object(shape)
    except ParameterError as exc:
        raise ParameterError(f"--object {spec!r}: {exc}") from None


def _with_pads(args: argparse.Namespace, hand: HandDesign | Hand) -> HandDesign | Hand:
    """The hand with ``--tip-radius`` and ``--tip-arc`` applied (a general hand: a shorthand has
    no pads)."""
    if args.tip_radius is None:
        if args.tip_arc is not None:
            raise ParameterError("--tip-arc needs --tip-radius (it is the pads' arc)")
        return hand
    radii = [length_in_finger_lengths(x, args, "--tip-radius") for x in args.tip_radius.split(",")]
    if len(radii) not in (1, 3):
        raise ParameterError(f"--tip-radius = {args.tip_radius!r}: one radius, or three (fingers 1-3)")
    from ..model.kinematics import as_hand

    try:
        return as_hand(hand).with_pads(tuple(radii) if len(radii) == 3 else radii[0], args.tip_arc)
    except ParameterError as exc:
        raise ParameterError(f"--tip-radius/--tip-arc: {exc}") from None


def run(args: argparse.Namespace) -> int:
    from ..engines import workspace
    from ..io import atomic_path, check_output_file
    from ..progress import ProgressBar

    design, options = hand_and_options(args)
    params = params_from(args)
    grid = get_grid(args.grid)
    if args.kp is not None:
        from ..model.stability import check_servo_stiffness

        if not args.stability:
            raise ParameterError("--kp needs --stability (it sets the servos the holding is computed for)")
        args.kp = check_servo_stiffness(servo_in_k2(args.kp, args, params), name="--kp")
    scale = scale_from(args, params)
    # Every output is checked before the computation, so that none is lost at the end.
    if args.plot is not None:
        check_output_file(args.plot, "--plot", (".png", ".pdf"))
    if args.out is not None:
        check_output_file(args.out, "--out", (".parquet",))
    if args.html is not None:
        check_output_file(args.html, "--html", (".html",))
        require("--html", "viz", "plotly")
    if args.engine == "fast":  # a fresh install compiles first, and says so (fast_engine.warm_up)
        from ..engines.fast_engine import warm_up

        warm_up()
    bar = ProgressBar("workspace", "poses", enabled=args.progress)
    try:
        result = workspace(design, params, grid, options, engine=args.engine, detail=args.out is not None, progress=bar)
    finally:
        bar.close()
    if args.plot:
        from ..report.workspace_plot import plot_position_workspace

        plot_position_workspace(result, args.plot)
    if args.out:
        df = result.to_dataframe(stability=args.stability, kp=args.kp)
        with atomic_path(args.out) as tmp:
            df.to_parquet(tmp, index=False)
    out = json_summary(result, design, params, grid, options, args.hand)
    if args.stability:
        from ..model.stability import summarize

        t0 = time.perf_counter()
        holding = result.stability(args.kp)
        from ..model.kinematics import as_hand

        engine = result.engine + (" (rolling pads, docs/model.md M9)" if as_hand(design).has_pads else "")
        out["stability"] = {**summarize(holding), "seconds": time.perf_counter() - t0, "engine": engine}
        out["stability"]["fully_actuated"] = _fully_actuated_holding(result, design, params, options)
    if scale is not None:
        out["si"] = _si_summary(scale, result, out)
    if args.html:
        from ..viz.html import write_html
        from ..viz.views import workspace_views

        kp = (args.kp or VIEW_SERVO_STIFFNESS) if args.stability else None
        views = workspace_views(result, design, params, options, kp=kp)
        shorthand = f"Pr {design.Pr:g}, l {design.l:g}, Or {design.Or:g}, alpha {design.alpha:.4g}, " \
            f"beta {design.beta:.4g}" if isinstance(design, HandDesign) else _general_label(design)  # fmt: skip
        name = (
            args.hand
            or (args.urdf and Path(args.urdf).name)
            or ("the paper's symmetric hand (§5.4)" if design == SYMMETRIC_HAND else shorthand)
        )
        title = f"handsynth: {name}, Kr {params.Kr:g}, Tr {params.Tr:g}, grid {grid.name}"
        write_html(views, args.html, json_safe(out), title=title)
    if args.json:
        print(json.dumps(json_safe(out), indent=2, allow_nan=False))
        return 0
    from ..hands.hand import angles_in_degrees
    from ..model.kinematics import as_hand

    bases, contacts = angles_in_degrees(as_hand(design))
    hand_line = (
        f"Pr {design.Pr:g}  l {design.l:g}  Or {design.Or:g}  alpha {design.alpha:.4g}  "
        f"beta {design.beta:.4g}   (radians)"
        if isinstance(design, HandDesign)
        else f"{_general_label(design, named=bool(args.hand))} (general: "
        + ", ".join(
            f"l {f.l:g} d {f.d:g} psi {f.psi:.3g}" + (f" pad {f.tip_radius:g}" if f.tip_radius else "")
            for f in design.fingers
        )
        + ")"
    ) + f"\n       bases at {bases} deg, contacts at {contacts} deg (fingers 1/2/3, about the palm normal)"
    shape = getattr(design, "object", None)
    if shape is not None:  # issue 40: the object it holds, and where it touches it
        where = "; ".join(f"({c[0]:.4g}, {c[1]:.4g}, {c[2]:.4g})" for c in design.contacts)
        hand_line += f"\nobject {shape.describe()} (finger lengths), touched at {where}"
        for note in getattr(args, "hand_notes", ()) or ():
            hand_line += f"\n       {note}"
    print(
        f"hand   {(args.hand + ': ') if args.hand else ''}{hand_line}\n"
        f"under  Kr {params.Kr:g}  Tr {params.Tr:g}  k2 {params.k2:g}  mu {params.mu:g}\n"
        f"grid   {grid.name}: {grid.n_poses:,} poses ({grid.n_positions:,} positions x "
        f"{grid.n_orientations} orientations)   limits {_limits_text(limits_used(design, options))}   "
        f"engine {result.engine}\n"
    )
    fa = result.fully_actuated
    paper = out.get("paper")
    published = {"fully actuated": paper and paper["fully_actuated"],
                 "under-actuated": paper and paper["under_actuated"]}  # fmt: skip
    rows = [
        ("kinematic", result.kinematic, ""),
        ("fully actuated", fa, ""),
        ("under-actuated", result.under_actuated, f"{result.under_share:6.1%} of fully actuated"),
    ]
    print(f"{'workspace':<16}{'poses':>10}" + (f"{'paper':>10}{'ours vs paper':>15}" if paper else ""))
    for name, n, note in rows:
        ref = published.get(name)
        cells = (f"{ref:>10,}{(n - ref) / ref:>+15.1%}" if ref else " " * 25) if paper else ""
        print(f"{name:<16}{n:>10,}{cells}  {note}".rstrip())
    if paper:
        print(f"\npaper: {paper['note']}")
    coupled = getattr(args, "hand_actuation", None)
    if coupled is not None and not coupled.is_independent:
        again = (f"--hand {args.hand}" if args.hand is not None else urdf_options(args)) + object_options(args)
        print(f"\nnote: this hand {'file ' if args.hand is not None else ''}couples joint 1 ({coupled.describe()}); "
              f"the workspace counts poses with each finger's joint 1 turning on its own: "
              f"{joint1_counted(as_hand(design), coupled, options)}. What the couplings let the hand reach: "
              f"handsynth reach {again}")  # fmt: skip
    if args.stability:
        _print_holding(out["stability"], result.under_actuated)
    if scale is not None:
        _print_si(scale, out["si"], out.get("stability"))
    print(f"\nworkspace {result.seconds:.2f} s" + (f", stability {out['stability']['seconds']:.2f} s"
                                                    if args.stability else ""))  # fmt: skip
    for path in (args.plot, args.out, args.html):
        if path:
            print(f"wrote {path}")
    return 0


def _print_holding(st: dict[str, Any], ua: int) -> None:
    """The holding lines of the text output (``--stability``)."""

    def share(n: int) -> str:
        return f"{n / ua:6.1%}" if ua else "   n/a"

    print("\nholding (docs/model.md 'Stability'; servo stiffness kp in units of k2)")
    print(f"  stable under force control   {st['stable']:>10,}  {share(st['stable'])} of under-actuated")
    if ua:
        print(f"  critical servo stiffness kp*  median {st['kp_star_median']:.4g}; servos stiffer than kp = "
              f"{st['kp_for_50']:.4g} hold half the poses, stiffer than {st['kp_for_90']:.4g} hold 90 %")  # fmt: skip
    curve = st["held_curve"]
    print(
        "  held(kp)  "
        + "  ".join(f"{k:g}: {share(h).strip()}" for k, h in zip(curve["kp"], curve["held"], strict=True))
    )
    if st["kp"] is not None:
        kp = st["kp"]
        print(f"  held at kp = {kp:g}        {st['held']:>10,}  {share(st['held'])} of under-actuated")
        if st["force_margin_median"] == st["force_margin_median"]:  # not NaN
            print(f"  median margins at kp = {kp:g}: force {st['force_margin_median']:.4g} k2/L, "
                  f"moment {st['moment_margin_median']:.4g} k2 (0 where not held)")  # fmt: skip
    fa = st["fully_actuated"]
    if fa["grasped"]:
        print(f"  fully actuated, a servo on every joint, squeezed (kp* per unit squeeze force x L): median "
              f"{fa['kp_star_median']:.4g}; servos stiffer than {fa['kp_for_50']:.4g} hold half the poses, "
              f"stiffer than {fa['kp_for_90']:.4g} hold 90 % "
              f"({fa['grasped']:,} of {fa['poses']:,} poses squeezed inside the cones)")  # fmt: skip
    skipped = {"under-actuated": st.get("undifferentiable", 0), "fully actuated": fa.get("undifferentiable", 0)}
    for what, n in skipped.items():
        if n:
            print(f"  {what}: {n:,} {'pose lies' if n == 1 else 'poses lie'} within the rolling difference step "
                  "of a finger's reach: not differentiated, counted as not held; the rest stands")  # fmt: skip
    print(f"  (the {st['engine']} engine)")


def _si_summary(scale, result, out: dict[str, Any]) -> dict[str, Any]:
    """``--si``'s numbers (:class:`~handsynth.hands.units.PhysicalScale`): the under-actuated
    positions' extent in mm, and with ``--stability`` the servo stiffnesses as servo settings
    and the margins in N and N m. (The motor torques are N m already: ``k2`` is.)"""
    import numpy as np

    si: dict[str, Any] = {"scale": scale.summary()}
    idx = result.pose_indices("under_actuated")
    if len(idx):
        pos = result.grid.positions[idx // result.grid.n_orientations]
        si["under_actuated_extent_mm"] = {k: [scale.mm(float(pos[:, j].min())), scale.mm(float(pos[:, j].max()))]
                                          for j, k in enumerate("xyz")}  # fmt: skip
    st = out.get("stability")
    if st is not None:
        for key in ("kp_star_median", "kp_for_50", "kp_for_90", "kp"):
            if st.get(key) is not None and np.isfinite(st[key]):
                si[key] = scale.summary(st[key])
        if st.get("kp") is not None and np.isfinite(st["force_margin_median"]):
            si["force_margin_median_N"] = scale.force(st["force_margin_median"])
            si["moment_margin_median_Nm"] = scale.torque(st["moment_margin_median"])
    return si


def _print_si(scale, si: dict[str, Any], st: dict[str, Any] | None) -> None:
    """``--si``'s lines of the text output (``st``: ``--stability``'s numbers, if any)."""
    print(f"\nin SI ({scale.describe()})")
    if "under_actuated_extent_mm" in si:
        ext = si["under_actuated_extent_mm"]
        print("  under-actuated positions  " + ", ".join(f"{k} {lo:+.1f}..{hi:+.1f}" for k, (lo, hi) in ext.items())
              + " mm")  # fmt: skip
    for key, label in (("kp_star_median", "kp* median"), ("kp_for_90", "kp holding 90 %"), ("kp", "kp")):
        if key in si:
            print(f"  {label:<24}  {scale.servo_text(st[key])}")
    if "force_margin_median_N" in si:
        print(f"  median margins at kp      force {si['force_margin_median_N']:.4g} N, "
              f"moment {si['moment_margin_median_Nm']:.4g} N m")  # fmt: skip


def _fully_actuated_holding(result, design, params, options) -> dict[str, Any]:
    """``--stability``'s fully actuated part (:func:`handsynth.model.stability.fully_actuated_stiffness`; with
    pads :func:`handsynth.model.rolling.rolling_squeeze_stiffness`)."""
    import numpy as np

    from ..model.kinematics import as_hand
    from ..model.rolling import rolling_squeeze_stiffness
    from ..model.stability import fully_actuated_stiffness

    idx = result.pose_indices("fully_actuated")
    squeeze = rolling_squeeze_stiffness if as_hand(design).has_pads else fully_actuated_stiffness  # pads roll
    g = result.grid
    fa = squeeze(design, params, options, g.positions[idx // g.n_orientations], g.rotations[idx % g.n_orientations])
    k = fa["kp_star"][fa["grasped"]]
    q = (lambda x: float(np.quantile(k, x, method="higher"))) if len(k) else (lambda x: float("nan"))
    return {"poses": len(idx), "grasped": int(fa["grasped"].sum()),
            "undifferentiable": int(fa.get("undifferentiable", np.zeros(0, bool)).sum()),
            "kp_star_median": float(np.median(k)) if len(k)
            else float("nan"), "kp_for_50": q(0.5), "kp_for_90": q(0.9),
            "units": "squeeze force x finger length per rad (the squeeze's smallest normal force 1)"}  # fmt: skip


def _limits_text(used: dict[str, Any]) -> str:
    """:func:`~handsynth.report.summary.limits_used`'s ``limits`` as one line: the name, or each finger's."""
    name = used["limits"]
    return name if isinstance(name, str) else ", ".join(f"{k} {v['name']}" for k, v in name.items())


def hand_from(args: argparse.Namespace) -> tuple[HandDesign | Hand, JointLimits | None]:
    """The hand: --hand (a file or preset) or --urdf, with the design options over a shorthand,
    or the options alone."""
    given = {k: v for k, v in (("Pr", args.pr), ("l", args.l), ("Or", args.or_), ("alpha", args.alpha),
                               ("beta", args.beta)) if v is not None}  # fmt: skip
    urdf = getattr(args, "urdf", None)
    check_urdf_options(args)
    if urdf is not None:
        if args.hand is not None:
            raise ParameterError("--hand and --urdf both name a hand; give one")
        return _hand_from_urdf(args, given), None
    if args.hand is None:
        if "Or" in given:
            given["Or"] = length_in_finger_lengths(given["Or"], args, "--or")
        return replace(SYMMETRIC_HAND, **given), None
    hf = load_hand(args.hand)
    args.hand_manipulation = hf.manipulation  # the defaults of --kr, --tr, --k2, --mu (params_from)
    args.hand_actuation = hf.actuation  # its couplings (manipulate, reach)
    args.hand_name = hf.name  # its own name, for the outputs' titles
    args.hand_units = hf.units  # the defaults of --finger-length and --pulley-radius
    args.hand_notes = hf.notes  # what reading it found (a non-convex mesh, projected contacts)
    if "Or" in given:  # after [units]: --or 66mm is the file's finger lengths
        given["Or"] = length_in_finger_lengths(given["Or"], args, "--or")
    if isinstance(hf.hand, Hand):
        if given:
            opt = {"Pr": "--pr", "l": "--l", "Or": "--or", "alpha": "--alpha", "beta": "--beta"}[next(iter(given))]
            raise ParameterError(f"{opt} does not apply to the general hand {hf.name!r} (it has no such parameter)")
        return hf.hand, hf.limits
    return replace(hf.hand, **given), hf.limits


URDF_ONLY = (("--tips", "tips"), ("--palm-frame", "palm_frame"), ("--xacro", "xacro"), ("--xacro-arg", "xacro_arg"),
             ("--package-dir", "package_dir"))  # fmt: skip
"""The options that read a --urdf file, refused without one (issue 39 item 21)."""


def check_urdf_options(args: argparse.Namespace) -> None:
    """A ParameterError for an option of :data:`URDF_ONLY` given without --urdf (it would be ignored)."""
    if getattr(args, "urdf", None) is None:
        for opt, attr in URDF_ONLY:
            if getattr(args, attr, None):
                raise ParameterError(f"{opt} applies to --urdf FILE (it reads the file); give --urdf or leave it out")


def _hand_from_urdf(args: argparse.Namespace, given: dict) -> Hand:
    """--urdf: the file's fingers (read by structure, :func:`~handsynth.interop.import_urdf`); its
    contacts, or the paper's from --or/--beta where it has none. Its couplings become the hand's
    actuation (manipulate, reach) and its finger length the default of --finger-length."""

    imp = import_from(args, given)
    args.hand_actuation = None if imp.actuation.is_independent else imp.actuation
    args.hand_units = {"finger_length": imp.finger_length}
    args.hand_import = imp
    return imp.hand


def urdf_options(args: argparse.Namespace) -> str:
    """The --urdf options as a command line takes them (for a line that suggests another command)."""
    import shlex

    parts = ["--urdf", args.urdf] + (["--tips", args.tips] if args.tips else [])
    if getattr(args, "palm_frame", None):
        parts += ["--palm-frame", args.palm_frame]
    for d in getattr(args, "package_dir", None) or []:
        parts += ["--package-dir", d]
    if getattr(args, "xacro", None):
        parts += ["--xacro"]
    for a in getattr(args, "xacro_arg", None) or []:
        parts += ["--xacro-arg", a]
    return " ".join(shlex.quote(str(p)) for p in parts)


def object_options(args: argparse.Namespace) -> str:
    """The object, pad and under-actuation options given, as a command line takes them (for a
    line that suggests another command on the same hand and object)."""
    import shlex

    parts = []
    for opt, attr in (("--or", "or_"), ("--beta", "beta"), ("--kr", "kr"), ("--tr", "tr"), ("--k2", "k2"),
                      ("--mu", "mu"), ("--tip-radius", "tip_radius"), ("--tip-arc", "tip_arc"),
                      ("--finger-length", "finger_length")):  # fmt: skip
        value = getattr(args, attr, None)
        if value is not None:
            parts += [opt, f"{value:g}" if isinstance(value, float) else str(value)]
    return "".join(" " + shlex.quote(p) for p in parts)


def joint1_counted(hand, actuation, options) -> str:
    """What the static count takes for each finger's joint 1 (issue 39 item 9): its own range
    (the hand's limits, else the model options'), and for a finger the actuation fixes, that
    the count lets it turn over that range all the same."""
    import math

    fixed = dict(actuation.fixed)
    out = []
    for i, f in enumerate(hand.fingers):
        lo, hi = (f.limits if f.limits is not None else options.limits).theta1
        rng = f"[{math.degrees(lo):.1f}, {math.degrees(hi):.1f}] deg"
        rng = "unbounded" if math.isinf(lo) and math.isinf(hi) else rng
        what = f"finger {i + 1} {rng}"
        if i in fixed:
            what += f" (fixed at {math.degrees(fixed[i]):.1f} deg in manipulate and reach)"
        out.append(what)
    return "; ".join(out)


def xacro_args_from(args: argparse.Namespace) -> dict[str, str]:
    """--xacro-arg NAME:=VALUE (or NAME=VALUE), each once."""
    out: dict[str, str] = {}
    for item in getattr(args, "xacro_arg", None) or []:
        name, sep, value = item.partition(":=")
        if not sep:
            name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ParameterError(f"--xacro-arg {item!r} must be NAME:=VALUE")
        if name.strip() in out:
            raise ParameterError(f"--xacro-arg {name.strip()!r} is given twice")
        out[name.strip()] = value
    return out


def import_from(args: argparse.Namespace, given: dict | None = None):
    """The :class:`~handsynth.interop.UrdfImport` of --urdf with --tips, --palm-frame, --xacro-arg,
    --package-dir and --finger-length (default the file's own), and --or/--beta's contacts."""
    from ..hands.hand import contact_offsets
    from ..interop import import_urdf
    from ..interop.urdf_import import DEFAULT_TIPS

    given = given or {}
    if set(given) & {"Pr", "l", "alpha"}:
        opt = {"Pr": "--pr", "l": "--l", "alpha": "--alpha"}[sorted(set(given) & {"Pr", "l", "alpha"})[0]]
        raise ParameterError(f"{opt} does not apply to a URDF hand (its geometry comes from the file)")
    obj = {k: v for k, v in given.items() if k in ("Or", "beta")}
    L = finger_length_from(args) if args.finger_length is not None else None
    if isinstance(obj.get("Or"), str):  # a diameter in SI: the file's own finger length (a first read) divides it
        from ..hands.units import length_to_finger_lengths

        if L is None:
            L = import_from(args).finger_length
        obj["Or"] = length_to_finger_lengths(obj["Or"], L, "--or")
        L = finger_length_from(args) if args.finger_length is not None else None
    if "beta" in obj:  # asked for: refused where the URDF has its own
        kw = {"contacts": contact_offsets(replace(SYMMETRIC_HAND, **obj))}
    elif obj:  # the object's diameter: touched at the bases' own angles
        kw = {"contacts": ("bases", float(obj["Or"]) / 2)}
    else:  # the paper's object (diameter 0.5) touched at the bases' own angles (the presets' beta = alpha)
        kw = {"default_contacts": "bases"}
    tips = args.tips or DEFAULT_TIPS
    return import_urdf(args.urdf, tips, finger_length=L, palm_frame=getattr(args, "palm_frame", None),
                       xacro_args=xacro_args_from(args) or None, package_dirs=getattr(args, "package_dir", None),
                       xacro=getattr(args, "xacro", None) or None, **kw)  # fmt: skip


def length_in_finger_lengths(text: str | float, args: argparse.Namespace, option: str) -> float:
    """A length option's value in finger lengths: a number (finger lengths), or a length in
    millimetres, centimetres or metres (``6mm``, ``0.006m``; issue 39 item 32) divided by the
    finger length the command knows, ``--finger-length`` or the hand file's ``[units]`` (the
    default 0.1 m is a placeholder, not a hand's length, so a unit needs one of them).
    ParameterError names the option."""
    from ..hands.units import length_to_finger_lengths

    known = args.finger_length is not None or "finger_length" in (getattr(args, "hand_units", None) or {})
    return length_to_finger_lengths(text, finger_length_from(args) if known else None, option)


def servo_in_k2(text: str | float, args: argparse.Namespace, params: ManipulationParams, option: str = "--kp") -> float:
    """A servo stiffness option's value in units of k2: a number, or one in N/mm of tendon or
    N m/rad of a joint-1 motor (``--kp 220N/mm``; issue 39 item 32) through the hand's finger
    length, k2 and pulley radius (:func:`~handsynth.hands.units.servo_to_k2`)."""
    from ..hands.units import PhysicalScale, servo_to_k2

    if not isinstance(text, str):
        return float(text)
    args.kp_in_si = True  # its pulley radius is used without --si (scale_from)
    known = args.finger_length is not None or "finger_length" in (getattr(args, "hand_units", None) or {})
    scale = PhysicalScale(finger_length=finger_length_from(args), k2=params.k2,
                          pulley_radius=pulley_radius_from(args)) if known else None  # fmt: skip
    return servo_to_k2(text, scale, option)


def finger_length_from(args: argparse.Namespace) -> float:
    """--finger-length in metres (default the hand file's [units], else 0.1), or a ParameterError
    naming the option."""
    from ..hands.units import DEFAULT_FINGER_LENGTH, check_finger_length

    if args.finger_length is None:
        return (getattr(args, "hand_units", None) or {}).get("finger_length", DEFAULT_FINGER_LENGTH)
    try:
        return check_finger_length(args.finger_length)
    except ParameterError:
        raise ParameterError(f"--finger-length = {args.finger_length!r} is outside the allowed range [0.0001, 100] "
                             "(metres)") from None  # fmt: skip


def add_si_arguments(p: argparse.ArgumentParser) -> None:
    """``--si`` and ``--pulley-radius``: the outputs in SI (docs/glossary.md "SI units")."""
    g = p.add_argument_group("SI units (docs/glossary.md 'SI units')")
    g.add_argument("--si", action="store_true",
                   help="also give the results in SI: lengths in mm (--finger-length), torques in N m (k2), forces "
                        "and force margins in N, servo stiffness in N m/rad on a joint-1 motor and in N/mm of "
                        "tendon (--pulley-radius)")  # fmt: skip
    g.add_argument("--pulley-radius", default=None, metavar="R|R1,R2,R3",
                   help="with --si (or a --kp in N/mm): each tendon's pulley radius at joint 2, in finger lengths, "
                        "[0.001, 1], or in mm (8mm); one for every finger or three; default the hand file's [units] "
                        "pulley_radius")  # fmt: skip


def scale_from(args: argparse.Namespace, params: ManipulationParams):
    """The :class:`~handsynth.hands.units.PhysicalScale` of ``--si`` (None without it)."""
    from ..hands.units import PhysicalScale

    if not args.si:
        if args.pulley_radius is not None and not getattr(args, "kp_in_si", False):
            raise ParameterError("--pulley-radius needs --si (it turns the tendons' numbers into N and N/mm) or a "
                                 "--kp in N/mm of tendon")  # fmt: skip
        return None
    placeholder = args.k2 is None and "k2" not in (getattr(args, "hand_manipulation", None) or {})
    return PhysicalScale(finger_length=finger_length_from(args), k2=params.k2, pulley_radius=pulley_radius_from(args),
                         k2_placeholder=placeholder)  # fmt: skip


def pulley_radius_from(args: argparse.Namespace) -> tuple[float, float, float] | None:
    """--pulley-radius in finger lengths (each a number, or a length: ``8mm``), else the hand
    file's [units] pulley_radius, else None."""
    from ..hands.units import parse_pulley_radius

    if getattr(args, "pulley_radius", None) is None:
        return (getattr(args, "hand_units", None) or {}).get("pulley_radius")
    values = [length_in_finger_lengths(x, args, "--pulley-radius") for x in args.pulley_radius.split(",")]
    return parse_pulley_radius(values, "--pulley-radius")


def params_from(args: argparse.Namespace) -> ManipulationParams:
    """The manipulation parameters the options ask for: each option given, else the hand
    file's ``[manipulation]`` (read by :func:`hand_from`), else the symmetric hand's."""
    from dataclasses import asdict

    values = {**asdict(SYMMETRIC_PARAMS), **(getattr(args, "hand_manipulation", None) or {})}
    given = {"Kr": args.kr, "Tr": args.tr, "k2": args.k2, "mu": args.mu}
    return ManipulationParams(**{k: v if v is not None else values[k] for k, v in given.items()})


def _general_label(hand, named: bool = False) -> str:
    """A general hand's name for the ``hand`` line, with its pads and object (issue 39 item 34:
    the symmetric hand with ``--tip-radius`` was labelled "paper", as the point contact's).
    ``named``: the line already names the hand file (a shorthand's pads then need no name)."""
    import numpy as np

    from ..hands.objects import Sphere

    name = ("" if named else "the paper's hand") if hand.name == "paper" else hand.name
    shape = getattr(hand, "object", None)
    shaped = shape is not None and not isinstance(shape, Sphere)
    if hand.has_pads:
        r = sorted({float(x) for x in hand.tip_radii})
        pads = f"{r[0]:.4g}" if len(r) == 1 else "/".join(f"{x:.4g}" for x in hand.tip_radii)
        diameter = 2.0 * float(np.linalg.norm(hand.contact_array, axis=1).mean())
        held = shape.describe() if shaped else f"an object of diameter {diameter:.4g} L"
        name = (name + " " if name else "") + f"with pads of {pads} L on {held}"
    elif shaped:  # issue 40: the object it holds
        name = (name + " " if name else "") + f"holding {shape.describe()}"
    return name
