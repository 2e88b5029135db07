"""``handsynth compare HAND ...``: several hands side by side on one grid and object size."""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from typing import Any

from ..design import ParameterError, renamed_keywords
from ._common import HelpFormatter, add_renamed, number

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
    p.add_argument("--or", dest="or_", type=number, default=None, metavar="OR",
                   help="one object diameter for every shorthand hand (finger lengths); general hands keep "
                        "their own object, and the table says so")  # fmt: skip
    p.add_argument("--kr", type=number, default=None, help="one Kr for every hand (default: each file's, or 7)")
    p.add_argument("--tr", type=number, default=None, help="one Tr for every hand (default: each file's, or 0.9)")
    p.add_argument("--stability", action="store_true",
                   help="also the poses stable under force control and held by servos (docs/model.md "
                        "'Stability')")  # fmt: skip
    p.add_argument("--kp", type=number, default=None, metavar="KP",
                   help=f"with --stability: the held column's servo stiffness, units of k2 (default "
                        f"{DEFAULT_SERVO:g})")  # fmt: skip
    add_renamed(p, "--kp")
    p.add_argument("--json", action="store_true", help="print one JSON list instead of a table")
    p.add_argument("--plot", metavar="FILE.png", default=None,
                   help="a bar chart of the workspaces (and the paper's counts as marks); .png or .pdf")  # fmt: skip
    p.set_defaults(run=run)


@renamed_keywords
def compare_hands(names: list[str], grid_name: str, Or: float | None = None, kr: float | None = None,
                  tr: float | None = None, kp: float | None = None) -> list[dict[str, Any]]:  # fmt: skip
    """One row per hand: its parameters, counts, holding (with ``kp``) and the
    paper's counts where published (:func:`handsynth.report.summary.paper_counts`)."""
    from ..design import HandDesign, ModelOptions, ParameterError
    from ..engines import workspace
    from ..grid import get_grid
    from ..hands.hand import angles_in_degrees
    from ..hands.handfile import load_hand
    from ..model.kinematics import as_hand
    from ..model.stability import check_servo_stiffness, summarize
    from ..report.summary import paper_counts

    grid = get_grid(grid_name)
    if kp is not None:
        kp = check_servo_stiffness(kp)
    if len(set(names)) != len(names):
        raise ParameterError(f"HAND: {sorted({n for n in names if names.count(n) > 1})[0]!r} is named twice")
    rows = []
    for name in names:
        hf = load_hand(name)
        hand, note = hf.hand, ""
        if Or is not None:
            if isinstance(hand, HandDesign):
                try:
                    hand = replace(hand, Or=Or)
                except ParameterError as exc:
                    raise ParameterError(f"--or for {name}: {exc}") from None
            else:
                note = "its own object (general hand)"
        params = hf.params()
        params = replace(params, **{k: v for k, v in (("Kr", kr), ("Tr", tr)) if v is not None})
        options = ModelOptions(limits=hf.limits) if hf.limits is not None else ModelOptions()
        res = workspace(hand, params, grid, options, detail=False)
        row: dict[str, Any] = {
            "hand": name,
            "name": hf.name,
            "form": "shorthand" if isinstance(hand, HandDesign) else "general",
            "or": float(hand.Or) if isinstance(hand, HandDesign) else None,
            "kr": params.Kr,
            "tr": params.Tr,
            "limits": options.limits.name if isinstance(hand, HandDesign) else "the file's",
            "bases_deg": angles_in_degrees(as_hand(hand))[0],
            "kinematic": res.kinematic,
            "fully_actuated": res.fully_actuated,
            "under_actuated": res.under_actuated,
            "note": note,
            "paper": paper_counts(hand, params, grid, options),
        }
        if kp is not None:
            s = summarize(res.stability(), kps=(kp,))
            row.update(stable=s["stable"], held=s["held_curve"]["held"][0], kp=kp)
        rows.append(row)
    return rows


def _plot(rows: list[dict[str, Any]], path: str, grid_name: str, Or: float | None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    import numpy as np

    from ..io import atomic_path

    kinds = [("fully_actuated", "fully actuated"), ("under_actuated", "under-actuated")]
    if "held" in rows[0]:
        kinds.append(("held", f"held at kp = {rows[0]['kp']:g} k2"))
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
    obj = f"object diameter {Or:g}" if Or is not None else "each hand with its own object"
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
    if args.kp is not None and not args.stability:  # as workspace refuses it
        raise ParameterError("--kp needs --stability (it sets the servos the held column is for)")
    kp = (args.kp if args.kp is not None else DEFAULT_SERVO) if args.stability else None
    rows = compare_hands(args.hands, args.grid, args.or_, args.kr, args.tr, kp)
    if args.plot:
        _plot(rows, args.plot, args.grid, args.or_)
    if args.json:
        from ..io import json_safe

        print(json.dumps(json_safe(rows), indent=2, allow_nan=False))
        return 0
    hold = f" {'stable':>7} {'held':>8}" if kp is not None else ""
    print(f"{'hand':<20} {'bases (deg)':>12} {'Or':>5} {'Kr':>4} {'Tr':>5} {'kinematic':>10} {'fully act.':>10} "
          f"{'under-act.':>10}{hold}  paper (FA / UA)")  # fmt: skip
    for r in rows:
        line = (f"{r['hand']:<20} {r['bases_deg']:>12} {r['or'] if r['or'] is not None else 'own':>5} {r['kr']:>4g} "
                f"{r['tr']:>5g} "
                f"{r['kinematic']:>10,} {r['fully_actuated']:>10,} {r['under_actuated']:>10,}")  # fmt: skip
        if kp is not None:
            line += f" {r['stable']:>7,} {r['held']:>8,}"
        p = r["paper"]
        if p:
            ua = f"{p['under_actuated']:,}" if p["under_actuated"] else "other Kr, Tr"
            line += f"  {p['fully_actuated']:,} / {ua}"
        print(line + (f"  ({r['note']})" if r["note"] else ""))
    if kp is not None:
        print(f"\nheld: by servos of {kp:g} k2 on each tendon and joint 1 (docs/model.md 'Stability')")
    print(f"grid {args.grid}; each hand at its file's Kr, Tr and joint limits unless --kr, --tr are given")
    if args.plot:
        print(f"wrote {args.plot}")
    return 0
