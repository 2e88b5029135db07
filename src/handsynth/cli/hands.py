"""``handsynth hands``: the hand presets that ship, with their key numbers."""

from __future__ import annotations

import argparse

from ._common import HelpFormatter

__all__ = ["add", "run", "key_numbers"]


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "hands",
        help="list the hand presets with their key numbers (handsynth workspace --hand NAME)",
        description="List the hand presets that ship with handsynth: the form of the file, the palm (diameter, "
        "or twice the largest base radius), the links l and d, the object diameter (in finger lengths), the "
        "file's Kr and Tr (else the defaults 7, 0.9, marked *), its joint limits, its joint 1 (free: a motor on "
        "each finger, the paper's; coupled: the hand's real gears and fixed joints, which handsynth manipulate and "
        "reach use), and what it is. With --counts, "
        "also the three workspaces on a grid. Use one with handsynth workspace --hand NAME; write your own as a "
        "TOML hand file (docs/getting-started.md).",
        formatter_class=HelpFormatter,
    )
    p.add_argument("--counts", metavar="GRID", default=None,
                   help="also evaluate each preset on this named grid (coarse: a second; paper: a few)")  # fmt: skip
    from ._common import number
    from .workspace import add_urdf_arguments

    g = p.add_argument_group("a maker's URDF or xacro file: what the import finds (docs/interop.md)")
    add_urdf_arguments(g)
    g.add_argument("--finger-length", type=number, default=None, metavar="METRES",
                   help="with --urdf: metres per finger length (default finger 1's l + d, or what a handsynth "
                        "export records)")  # fmt: skip
    from ..hands.units import LENGTH_UNITS
    from ._common import quantity

    g.add_argument("--or", dest="or_", type=quantity(LENGTH_UNITS), default=None, metavar="OR",
                   help="with --urdf: the object's diameter (finger lengths, or 66mm: the file's own finger length) "
                        "for a file with no contact frames (touched at the bases' angles; default 0.5)")  # fmt: skip
    g.add_argument(
        "--plot",
        metavar="FILE.png",
        default=None,
        help="with --urdf: the hand at the file's zero pose and at the model's, side by side",
    )
    g.add_argument(
        "--dump",
        metavar="FILE.toml",
        default=None,
        help="with --urdf: write the imported hand as a hand file (its couplings and finger length too)",
    )
    g.add_argument("--json", action="store_true", help="with --urdf: the import as JSON")
    p.set_defaults(run=run)


def key_numbers(hf) -> dict[str, object]:
    """A hand file's key numbers (finger lengths; the file's Kr, Tr or the defaults)."""
    import numpy as np

    from ..design import SYMMETRIC_PARAMS, HandDesign
    from ..hands.hand import angles_in_degrees
    from ..model.kinematics import as_hand

    h = as_hand(hf.hand)
    shorthand = isinstance(hf.hand, HandDesign)
    ls = sorted({round(float(f.l), 4) for f in h.fingers})
    ds = sorted({round(float(f.d), 4) for f in h.fingers})
    own = hf.manipulation or {}
    return {
        "form": "shorthand" if shorthand else "general",
        "palm": float(hf.hand.Pr) if shorthand else float(2 * np.max(np.linalg.norm(h.bases[:, :2], axis=1))),
        "l": ls,
        "d": ds,
        "object": float(2 * np.max(np.linalg.norm(h.contact_array, axis=1))),
        "kr": own.get("Kr", SYMMETRIC_PARAMS.Kr),
        "tr": own.get("Tr", SYMMETRIC_PARAMS.Tr),
        "own_params": "Kr" in own or "Tr" in own,
        "limits": hf.limits.name
        if hf.limits is not None
        else ("each finger's own" if any(f.limits is not None for f in h.fingers) else "the options'"),  # fmt: skip
        "joint1": "coupled" if hf.coupled else "free",
        "bases": angles_in_degrees(h)[0],
        "actuation": hf.actuation.describe() if hf.actuation is not None else "joint 1: a motor on each finger",
    }


def inspect(args: argparse.Namespace) -> int:
    """``hands --urdf FILE``: what the import found (the palm frame, the fingers, the joint maps,
    the couplings, the pads), optionally its figure and its hand file."""
    import json

    from ..hands.handfile import dump_hand
    from ..interop.urdf_report import describe_import, import_figure, import_summary
    from ..io import atomic_path, check_output_file, write_text_atomic
    from .workspace import import_from

    for path, opt, suffixes in ((args.plot, "--plot", (".png", ".pdf", ".svg")), (args.dump, "--dump", (".toml",))):
        if path is not None:
            check_output_file(path, opt, suffixes)
    if args.counts is not None:
        from ..design import ParameterError

        raise ParameterError("--counts lists the presets; with --urdf run handsynth workspace --urdf FILE")
    given = {"Or": args.or_} if args.or_ is not None else {}
    imp = import_from(args, given)
    if args.json:
        from ..io import json_safe

        print(json.dumps(json_safe(import_summary(imp)), indent=2, allow_nan=False))
    else:
        print(describe_import(imp))
    if args.plot is not None:
        fig = import_figure(imp)
        with atomic_path(args.plot) as tmp:
            fig.savefig(tmp, format=args.plot.rsplit(".", 1)[1])
        if not args.json:
            print(f"\nwrote {args.plot}")
    if args.dump is not None:
        maps = [f"finger {i + 1}: " + "; ".join(
            f"theta{j + 1} fixed at {m.zero!r} rad" if m.joint is None else
            f"theta{j + 1} = {m.sign:+.0f} {m.joint} {m.zero:+.17g} rad" for j, m in enumerate(f))
            for i, f in enumerate(imp.maps)]  # fmt: skip
        text = dump_hand(imp.hand, imp.hand.name, description=f"imported from {imp.path}",
                         source=f"{imp.path} (tips {', '.join(imp.tips)}; palm {imp.palm.source})",
                         comments=("Written by handsynth hands --urdf --dump (issue 31): the maker's file read by its",
                                   "structure (docs/interop.md). The model's joint angles from the file's:", *maps),
                         actuation=None if imp.actuation.is_independent else imp.actuation,
                         units={"finger_length": imp.finger_length})  # fmt: skip
        write_text_atomic(args.dump, text)
        if not args.json:
            print(f"wrote {args.dump}")
    return 0


def run(args: argparse.Namespace) -> int:
    if getattr(args, "urdf", None) is not None:
        return inspect(args)
    for opt, val in (("--plot", args.plot), ("--dump", args.dump)):
        if val is not None:
            from ..design import ParameterError

            raise ParameterError(f"{opt} applies to --urdf FILE (what an import finds)")
    from .workspace import check_urdf_options

    check_urdf_options(args)
    from ..design import ModelOptions
    from ..engines import workspace
    from ..grid import get_grid
    from ..hands.handfile import load_hand, presets

    grid = get_grid(args.counts) if args.counts is not None else None

    def lengths(v: list[float]) -> str:
        return "/".join(f"{x:g}" for x in v)

    rows = [(name, load_hand(name)) for name in sorted(presets())]
    keys = {name: key_numbers(hf) for name, hf in rows}
    wn = max(21, *(len(name) for name, _ in rows))  # the columns fit the longest name and limits
    wl = max(26, *(len(str(k["limits"])) for k in keys.values()))
    head = (f"{'name':<{wn}} {'form':<9} {'palm':>5} {'l':>9} {'d':>9} {'object':>6} {'bases (deg)':>12} "
            f"{'Kr':>4} {'Tr':>5}  {'limits':<{wl}} {'joint 1':<7}")  # fmt: skip
    print(head + (f" {'FA':>8} {'UA':>8}" if grid else "") + "  what it is")
    for name, hf in rows:
        k = keys[name]
        mark = "" if k["own_params"] else "*"
        line = (f"{name:<{wn}} {k['form']:<9} {k['palm']:>5.3g} {lengths(k['l']):>9} {lengths(k['d']):>9} "
                f"{k['object']:>6.3g} {k['bases']:>12} {k['kr']:>4g}{mark:1}{k['tr']:>4g}{mark:1} "
                f"{k['limits']:<{wl}} {k['joint1']:<7}")  # fmt: skip
        if grid is not None:
            options = ModelOptions(limits=hf.limits) if hf.limits is not None else ModelOptions()
            res = workspace(hf.hand, hf.params(), grid, options, detail=False)
            line += f" {res.fully_actuated:>8,} {res.under_actuated:>8,}"
        print(f"{line}  {hf.description}")
    print("\nlengths in finger lengths; * the defaults (the file has no [manipulation]); "
          "a general hand's palm is twice its largest base radius; the workspace counts (--counts) take joint 1 "
          "free, a coupled hand's reachable poses are `handsynth reach --hand NAME`")  # fmt: skip
    return 0
