"""``handsynth validate --mujoco``: hold the model's equilibria in MuJoCo and measure the drift."""

from __future__ import annotations

import argparse
import math

from ..design import ParameterError
from ..grid import get_grid
from ._common import HelpFormatter, add_progress, count, number
from .workspace import add_hand_arguments, finger_length_from, hand_and_options, params_from

__all__ = ["add", "run"]


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "validate",
        help="simulate sampled workspace poses in MuJoCo: does the object stay put?",
        description=(
            "Load the hand's MJCF, place hand and object at poses drawn from the under-actuated workspace "
            "and at as many fully actuated poses that fail only the under-actuated conditions, apply the "
            "model's motor and tendon torques, let it settle, and report per group the share of poses where "
            "the object stays put (drift under 1 %% of a finger length and under 2 deg) and the median drift. "
            "docs/interop.md explains the setup and the results."
        ),
        formatter_class=HelpFormatter,
    )
    g = p.add_argument_group("check")
    g.add_argument("--mujoco", action="store_true", required=True, help="simulate in MuJoCo (the only check so far)")
    g.add_argument("--samples", type=count(1), default=50, metavar="N", help="poses per group")
    g.add_argument("--seed", type=count(0), default=0, help="seed of the sample draw")
    g.add_argument("--settle", type=number, default=0.1, metavar="SECONDS", help="simulated time per pose, (0, 10]")
    g.add_argument("--plot", metavar="FILE.png", default=None, help="drift against friction margin (.png or .pdf)")
    add_progress(g)
    add_hand_arguments(p)
    for action in p._actions:  # validate's own default of --k2 (the hand file's still comes first)
        if "--k2" in action.option_strings:
            action.help = (f"proximal spring stiffness, N m/rad (default: the hand file's [manipulation] k2, else "
                           f"{VALIDATE_K2:g}: a small hand's spring)")  # fmt: skip
    p.set_defaults(run=run)


VALIDATE_K2 = 0.001
"""``validate``'s ``k2`` (N m/rad) where neither ``--k2`` nor the hand file gives one: a small hand's
spring (0.1 m fingers). The equilibria are force-controlled and unstable, and they diverge on a
time scale that shrinks with the forces (docs/interop.md)."""


def run(args: argparse.Namespace) -> int:
    from ..interop.mujoco_check import check_mujoco, plot_drift
    from ..io import check_output_file
    from ..progress import ProgressBar

    if args.plot is not None:
        check_output_file(args.plot, "--plot", (".png", ".pdf"))
    L = finger_length_from(args)
    if not (math.isfinite(args.settle) and 0 < args.settle <= 10):
        raise ParameterError(f"--settle = {args.settle!r} is outside the allowed range (0, 10] (seconds)")
    hand, options = hand_and_options(args)
    if args.k2 is None and "k2" not in (getattr(args, "hand_manipulation", None) or {}):
        args.k2 = VALIDATE_K2
    params = params_from(args)
    bar = ProgressBar("validate", "poses", enabled=args.progress)
    try:
        check = check_mujoco(hand, params, options, get_grid(args.grid), samples=args.samples, seed=args.seed,
                             finger_length=L, settle=args.settle, progress=bar)  # fmt: skip
    finally:
        bar.close()
    check.hand_name = args.hand or args.urdf or "the symmetric hand"
    print(f"MuJoCo check of {check.hand_name}: {args.settle:g} s settled per pose, finger length {L:g} m, "
          f"held = drift < 1 % of a finger length and < 2 deg\n")  # fmt: skip
    print(check.table())
    if args.plot:
        plot_drift(check, args.plot)
        print(f"\nwrote {args.plot}")
    return 0
