"""``handsynth export``: a hand as URDF or MJCF, and workspace samples with their statics."""

from __future__ import annotations

import argparse
import json
import os

from ..design import ParameterError
from ..grid import get_grid
from ..io import json_safe
from ._common import HelpFormatter, count
from .workspace import add_hand_arguments, finger_length_from, hand_and_options, params_from

__all__ = ["add", "run"]


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "export",
        help="write a hand as URDF or MJCF (and sampled workspace poses as JSON)",
        description=(
            "Write the hand (the design options, --hand or --urdf) as URDF (kinematics, joint limits, "
            "the object and its contact frames) or MJCF (the same plus springs, one tendon per finger "
            "with a motor, the object as a free body, fingertip spheres, elliptic friction cones). "
            "Joint names finger{i}_joint{j} are the model's theta_ij with the same zeros and signs; "
            "tips are finger{i}_tip. Frames and units: docs/interop.md."
        ),
        formatter_class=HelpFormatter,
    )
    g = p.add_argument_group("what to write")
    g.add_argument("--format", choices=("urdf", "mjcf"), required=True, help="the robot description format")
    g.add_argument("--out", metavar="FILE", required=True, help="the file to write (.urdf, .xml or .mjcf)")
    g.add_argument("--actuation", choices=("under", "full"), default="under",
                   help="MJCF: under = joint-1 motor + tendon motor per finger with springs (a hand file's "
                   "[actuation] couplings as equality constraints and a coupling tendon per geared motor); full = a "
                   "motor per joint")  # fmt: skip
    g.add_argument("--samples", type=count(1), default=None, metavar="N",
                   help="also write N poses drawn from the under-actuated workspace (needs --samples-out)")  # fmt: skip
    g.add_argument("--samples-out", metavar="FILE.json", default=None, help="where the samples go")
    g.add_argument("--seed", type=count(0), default=0, help="seed of the sample draw")
    g.add_argument("--render", metavar="FILE.png", default=None,
                   help="MJCF: also a rendered frame of the hand holding the object at a sampled under-actuated "
                        "pose (MuJoCo's renderer; headless, set MUJOCO_GL=egl)")  # fmt: skip
    add_hand_arguments(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..interop import to_mjcf, to_urdf, workspace_samples
    from ..interop.samples import SAMPLE_KEYS
    from ..io import atomic_path, check_output_file

    suffixes = (".urdf",) if args.format == "urdf" else (".xml", ".mjcf")
    check_output_file(args.out, "--out", suffixes)
    if (args.samples is None) != (args.samples_out is None):
        raise ParameterError("--samples N and --samples-out FILE.json go together")
    if args.samples_out is not None:
        check_output_file(args.samples_out, "--samples-out", (".json",))
    if args.render is not None:
        if args.format != "mjcf":
            raise ParameterError("--render draws the MJCF: give --format mjcf")
        check_output_file(args.render, "--render", (".png",))
    hand, options = hand_and_options(args)
    L = finger_length_from(args)  # after the hand: a hand file's [units], an imported file's own
    params = params_from(args)
    # Everything is computed before anything is written: a failure leaves no half of it.
    mesh = None  # an object URDF has no primitive for: its mesh file beside the URDF (issue 40)
    if args.format == "urdf":
        from ..interop.export import URDF_MESH_SHAPES, _urdf_kind, object_mesh
        from ..model.kinematics import as_hand

        imp = getattr(args, "hand_import", None)
        shape = as_hand(hand).object
        mesh_name = None
        if shape is not None and shape.kind != "sphere" and _urdf_kind(shape) in URDF_MESH_SHAPES:
            mesh_name = os.path.basename(args.out) + ".object.stl"
            mesh = (os.path.join(os.path.dirname(os.path.abspath(args.out)), mesh_name), object_mesh(shape, L))
        text = to_urdf(hand, options, finger_length=L, joint_maps=imp.maps if imp is not None else None,
                       couplings=getattr(args, "hand_actuation", None), object_mesh_file=mesh_name)  # fmt: skip
    else:
        coupled = getattr(args, "hand_actuation", None)  # a hand file's [actuation]: its gears in the MJCF
        if coupled is not None and args.actuation == "full":
            coupled = None  # a motor on every joint: no gears to carry
        text = to_mjcf(hand, params, options, finger_length=L, actuation=args.actuation, couplings=coupled)
    samples = None
    if args.samples is not None:
        samples = workspace_samples(hand, args.samples, params, options, get_grid(args.grid), seed=args.seed,
                                    finger_length=L)  # fmt: skip
    if mesh is not None:
        with atomic_path(mesh[0]) as tmp:
            mesh[1].export(tmp, file_type="stl")
    with atomic_path(args.out) as tmp:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
    if args.render is not None:
        from ..interop.render import render_grasp

        render_grasp(hand, args.render, params, options, grid=args.grid, finger_length=L, seed=args.seed,
                     couplings=getattr(args, "hand_actuation", None))  # fmt: skip
        print(f"wrote {args.render} (a rendered frame)")
    if mesh is not None:
        print(f"wrote {mesh[0]} (the object's mesh, named by the URDF)")
    print(f"wrote {args.out} ({args.format.upper()}, finger length {L:g} m)")
    if samples is not None:
        doc = {
            "units": "SI: metres, newtons, newton-metres, radians",
            "frame": "palm frame: origin at the palm centre, z the palm normal (docs/interop.md)",
            "finger_length_m": L,
            "params": {"Kr": params.Kr, "Tr": params.Tr, "k2": params.k2, "mu": params.mu},
            "grid": args.grid,
            "seed": args.seed,
            "keys": SAMPLE_KEYS,
            "samples": samples,
        }
        with atomic_path(args.samples_out) as tmp:
            with open(tmp, "w", encoding="utf-8") as fh:
                json.dump(json_safe(doc), fh, indent=1, allow_nan=False)
        print(f"wrote {args.samples_out} ({len(samples)} poses of the under-actuated workspace)")
    return 0
