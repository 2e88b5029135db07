"""``handsynth validate --mujoco``: hold the model's equilibria in MuJoCo and measure the drift."""

from __future__ import annotations

import argparse
import math

from ..design import ParameterError
from ..grid import get_grid
from ..hands.units import SERVO_UNITS
from ._common import KP_UNITS_HELP, HelpFormatter, add_progress, count, number, quantity
from .workspace import add_hand_arguments, finger_length_from, hand_and_options, params_from, servo_in_k2

__all__ = ["add", "run"]


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "validate",
        help="simulate sampled workspace poses in MuJoCo: does the object stay put?",
        description=(
            "Load the hand's MJCF, place hand and object at poses drawn from the under-actuated workspace "
            "and at as many fully actuated poses that fail only the under-actuated conditions, apply the "
            "model's motor and tendon torques, let it settle, and report per group the share of poses where "
            "the object stays put (drift under 1 %% of a finger length and under 2 deg), the share the model "
            "predicts held, and the median drift. Two controls, each named in the output: force control (the "
            "paper's actuation: constant torques and tensions, --settle seconds) and position servos of --kp "
            "(the under-actuated poses again, --hold seconds). A hand file's [actuation] applies: its gears and "
            "fixed joints 1 are equality constraints of the MJCF, and the poses are moved onto them. "
            "docs/interop.md explains the setup and the results."
        ),
        formatter_class=HelpFormatter,
    )
    g = p.add_argument_group("check")
    g.add_argument("--mujoco", action="store_true", required=True, help="simulate in MuJoCo (the only check so far)")
    g.add_argument("--samples", type=count(1), default=50, metavar="N", help="poses per group")
    g.add_argument("--seed", type=count(0), default=0, help="seed of the sample draw")
    g.add_argument("--settle", type=number, default=0.1, metavar="SECONDS", help="simulated time per pose, (0, 10]")
    g.add_argument("--kp", type=quantity(SERVO_UNITS), default=None, metavar="KP",
                   help="servo stiffness of the servo group, units of k2 (> 0); default the hand file's [actuation] "
                        f"kp, else 100. {KP_UNITS_HELP}")  # fmt: skip
    g.add_argument("--hold", type=number, default=HOLD_SECONDS, metavar="SECONDS",
                   help="simulated time per pose of the servo group, (0, 10]: near kp* an unstable mode grows "
                        "slowly, and --settle's 0.1 s does not show it")  # fmt: skip
    g.add_argument(
        "--uncoupled",
        action="store_true",
        help="ignore the hand file's [actuation] couplings: a motor on every joint 1 (the paper's hand)",
    )
    g.add_argument("--plot", metavar="FILE.png", default=None, help="drift against friction margin (.png or .pdf)")
    add_progress(g)
    add_hand_arguments(p)
    for action in p._actions:  # validate's own default of --k2 (the hand file's still comes first)
        if "--k2" in action.option_strings:
            action.help = (f"proximal spring stiffness, N m/rad (default: the hand file's [manipulation] k2, else "
                           f"{VALIDATE_K2:g}: a small hand's spring)")  # fmt: skip
    p.set_defaults(run=run)


HOLD_SECONDS = 1.0
"""``--hold``'s default: :data:`handsynth.interop.mujoco_check.HOLD_SECONDS` (kept here so that
``--help`` needs no MuJoCo)."""

VALIDATE_K2 = 0.001
"""``validate``'s ``k2`` (N m/rad) where neither ``--k2`` nor the hand file gives one: a small hand's
spring (0.1 m fingers). The equilibria are force-controlled and unstable, and they diverge on a
time scale that shrinks with the forces (docs/interop.md)."""


def run(args: argparse.Namespace) -> int:
    from ..hands.actuation import INDEPENDENT
    from ..interop.mujoco_check import check_mujoco, plot_drift
    from ..io import check_output_file
    from ..manipulate import DEFAULT_KP
    from ..model.stability import check_servo_stiffness
    from ..progress import ProgressBar

    if args.plot is not None:
        check_output_file(args.plot, "--plot", (".png", ".pdf"))
    if not (math.isfinite(args.settle) and 0 < args.settle <= 10):
        raise ParameterError(f"--settle = {args.settle!r} is outside the allowed range (0, 10] (seconds)")
    if not (math.isfinite(args.hold) and 0 < args.hold <= 10):
        raise ParameterError(f"--hold = {args.hold!r} is outside the allowed range (0, 10] (seconds)")
    hand, options = hand_and_options(args)
    L = finger_length_from(args)  # after the hand: a hand file's [units], an imported file's own
    actuation = getattr(args, "hand_actuation", None) or INDEPENDENT
    if args.uncoupled:
        actuation = actuation.uncoupled()
    if args.k2 is None and "k2" not in (getattr(args, "hand_manipulation", None) or {}):
        args.k2 = VALIDATE_K2
    params = params_from(args)
    kp = args.kp if args.kp is not None else (actuation.kp if actuation.kp is not None else DEFAULT_KP)
    kp = check_servo_stiffness(servo_in_k2(kp, args, params), name="--kp")
    bar = ProgressBar("validate", "poses", enabled=args.progress)
    try:
        check = check_mujoco(hand, params, options, get_grid(args.grid), samples=args.samples, seed=args.seed,
                             finger_length=L, settle=args.settle, couplings=actuation, kp=kp, hold=args.hold,
                             progress=bar)  # fmt: skip
    finally:
        bar.close()
    check.hand_name = getattr(args, "hand_name", None) or args.urdf or "the symmetric hand (§5.4)"
    print(f"MuJoCo check of {check.hand_name}: finger length {L:g} m, k2 {params.k2:g} N m/rad\n"
          f"  {actuation.describe()}\n"
          f"  held:   the object moves < 1 % of a finger length and turns < 2 deg\n"
          f"  force:  the paper's actuation, constant joint-1 torques and tendon tensions, {args.settle:g} s per pose\n"
          f"  servos: position servos of kp {kp:g} k2 on every tendon and motor, {args.hold:g} s per pose\n"
          f"  model:  the share the model predicts held under the same control\n")  # fmt: skip
    print(check.table())
    if check.unstable_simulations:
        print(f"\n{check.unstable_simulations} MuJoCo warning(s) of a simulation that blew up (its poses count as not "
              "held)")  # fmt: skip
    if args.plot:
        plot_drift(check, args.plot)
        print(f"\nwrote {args.plot}")
    return 0
