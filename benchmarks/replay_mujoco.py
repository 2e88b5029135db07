"""The manipulation model's paths replayed in MuJoCo (issue 22): 3 hands x 5 paths.

Usage: ``MUJOCO_GL=egl python benchmarks/replay_mujoco.py [--kp 100] [--tips]``.

For the symmetric hand (six inputs) and two hands with their real couplings (the Yale Model O,
the i-HY with its real base layout: the thumb's joint 1 fixed, one motor spreading the other two),
five command paths each from the central grasp are followed by the model
(:func:`handsynth.manipulate.follow`) and replayed on the exported MJCF with position servos and
the couplings as equality constraints (:func:`handsynth.interop.mujoco_replay.replay_path`).
Prints the Markdown table of benchmarks/README.md: the model's steps and stop, MuJoCo's largest
position (finger lengths) and rotation (deg) error over the path, and, where the model's path
ends for a slack tendon or an instability, the steps after which MuJoCo's object departs from
the extrapolated path. ``--tips`` also prints the rotation error's dependence on the fingertip
radius (MuJoCo's tip sphere rolls where the model's point contact sticks).
"""

from __future__ import annotations

import argparse
import math

import handsynth as hs
from handsynth import manipulate as mp
from handsynth.hands.actuation import INDEPENDENT
from handsynth.hands.handfile import load_hand
from handsynth.interop.mujoco_replay import replay_path, replay_table

CASES = {
    "paper-symmetric": [
        "t1=0.05,t2=-0.03@100",
        "m1=0.1@100",
        "t2=0.05,t3=0.05@100",
        "m2=0.08,m3=-0.08@100",
        "t1=1@500",
    ],
    "yale-model-o-coupled": [
        "spread=0.2@100",
        "t1=0.05@100",
        "t2=0.04,t3=-0.04@100",
        "spread=-0.15,t1=0.03@100",
        "spread=0.3,t2=0.03,t3=0.03@150",
    ],
    "ihy-general-coupled": [
        "spread=0.2@100",
        "t1=0.05@100",
        "t2=0.04,t3=-0.04@100",
        "spread=-0.15,t1=0.03@100",
        "t1=0.3@400",
    ],
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--kp", type=float, default=100.0)
    ap.add_argument("--tips", action="store_true")
    args = ap.parse_args()
    results, paths = [], {}
    for name, cases in CASES.items():
        hf = load_hand(name)
        opt = hs.ModelOptions(limits=hf.limits) if hf.limits is not None else hs.ModelOptions()
        act = hf.actuation or INDEPENDENT
        g = mp.start_grasp(hf.hand, params=hf.params(), options=opt, actuation=act, kp=args.kp)
        for path in cases:
            tr = mp.follow(hf.hand, g, path, params=hf.params(), options=opt, actuation=act, kp=args.kp)
            paths[(name, path)] = (hf, opt, act, tr)
            results.append(replay_path(hf.hand, tr, hf.params(), opt, args.kp, act, path=path, name=name))
    print(replay_table(results))
    ok = sum(r.within() for r in results)
    print(f"\nwithin 2 % L and 2 deg over the whole path: {ok} of {len(results)}")
    if args.tips:
        print("\nrotation error (deg) against the fingertip radius (finger lengths):")
        for key in (("paper-symmetric", "t1=0.05,t2=-0.03@100"), ("yale-model-o-coupled", "spread=0.2@100")):
            hf, opt, act, tr = paths[key]
            turn = math.degrees(float(abs(tr.rotation_vectors[-1]).max()))
            row = []
            for tip in (0.02, 0.01, 0.005):
                r = replay_path(hf.hand, tr, hf.params(), opt, args.kp, act, tip_radius=tip)
                row.append(f"{tip:g}: {math.degrees(r.max_angle_error):.2f}")
            print(f"  {key[0]} {key[1]} (model turns {turn:.1f} deg): " + ", ".join(row))


if __name__ == "__main__":
    main()
