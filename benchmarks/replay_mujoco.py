"""The manipulation model's paths replayed in MuJoCo (issue 22): 3 hands x 5 paths.

Usage: ``MUJOCO_GL=egl python benchmarks/replay_mujoco.py [--kp 100] [--tips] [--rolling | --shapes]
[--pace 0.03] [--own-params] [--stiff-contacts]``.

Every hand runs at the paper's Kr 7, Tr 0.9, at which benchmarks/README.md's tables were measured;
``--own-params`` takes each hand file's ``[manipulation]`` instead (since issue 29 the Model O's
presets carry their lab's Kr 2.5, Tr 1.0).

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

``--rolling`` (issue 29 item 5): at pad radii 0.02, 0.05 and 0.08 L, each path by the point
contact and by the rolling model (:func:`handsynth.interop.mujoco_replay.padded_like`: pads of
``r`` on an object ``r`` smaller, started from the point contact's grasp pose), both replayed
on the same MuJoCo model at ``--pace`` simulated seconds a step. Prints the table side by side
and the count within issue 29's bounds: rotation within max(1 deg, 10 % of the path's turn)
and position within 0.5 % L.

``--shapes`` (issue 40 item 6): the same 15 paths with pads of 0.02 and 0.05 L on a vertical
cylinder (half-height = radius), a flat and a tall ellipsoid (polar semi-axis 0.6 and 1.6 of
the equator's) and a rounded cube (edges 0.01 L), each the size of the rolling replay's ball
(its equator ``r`` inside the point contacts'). Each row: the shape's own rolling path
(docs/model.md R1-R4), started at the point contact's central grasp pose (where that is not an
equilibrium of the shape, the cube's, at the shape's own central grasp: "own start"), replayed
on the shape's MJCF; beside it the sphere model's path from the same pose (the ball's,
``padded_like``) replayed on the same shape, which is what the sphere model predicts for it. On
the cylinder and the ellipsoids the start's contacts and normals are the ball's (the equator),
on the cube they are not (its faces), so the sphere model starts off the cube's equilibrium
there. A row out of the bound says from which step MuJoCo is out of it. Default pace 0.12 s a step (issue 40: at 0.03 s
MuJoCo lags the quasi-static path by 0.4 deg).
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import handsynth as hs
from handsynth import manipulate as mp
from handsynth.hands.actuation import INDEPENDENT
from handsynth.hands.handfile import load_hand
from handsynth.interop.mujoco_replay import padded_like, replay_path, replay_table
from handsynth.manipulate.system import _log

CASES = {
    "paper-symmetric": [
        "t1=0.05,t2=-0.03@100",
        "m1=0.1@100",
        "t2=0.05,t3=0.05@100",
        "m2=0.08,m3=-0.08@100",
        "t1=1@500",
    ],
    "yale-model-o-coupled-paper-ranges": [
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
    ap.add_argument("--rolling", action="store_true", help="the rolling model against the point contact")
    ap.add_argument("--shapes", action="store_true", help="pads rolling on a cylinder, an ellipsoid and a box")
    ap.add_argument("--pace", type=float, default=None,
                    help="with --rolling (default 0.03) or --shapes (0.12): simulated seconds a step")  # fmt: skip
    ap.add_argument("--own-params", action="store_true", help="each hand file's Kr, Tr (default: the paper's 7, 0.9)")
    ap.add_argument("--stiff-contacts", action="store_true",
                    help="with --rolling: stiffer MuJoCo contacts (replay_path(stiff_contacts=True))")  # fmt: skip
    args = ap.parse_args()
    params_of = (lambda hf: hf.params()) if args.own_params else (lambda hf: hs.SYMMETRIC_PARAMS)
    if args.rolling:
        rolling(args.kp, args.pace or 0.03, params_of, args.stiff_contacts)
        return
    if args.shapes:
        shapes(args.kp, args.pace or 0.12, params_of)
        return
    results, paths = [], {}
    for name, cases in CASES.items():
        hf = load_hand(name)
        opt = hs.ModelOptions(limits=hf.limits) if hf.limits is not None else hs.ModelOptions()
        act, params = hf.actuation or INDEPENDENT, params_of(hf)
        g = mp.start_grasp(hf.hand, params=params, options=opt, actuation=act, kp=args.kp)
        for path in cases:
            tr = mp.follow(hf.hand, g, path, params=params, options=opt, actuation=act, kp=args.kp)
            paths[(name, path)] = (hf, opt, act, tr)
            results.append(replay_path(hf.hand, tr, params, opt, args.kp, act, path=path, name=name))
    print(replay_table(results))
    ok = sum(r.within() for r in results)
    print(f"\nwithin 2 % L and 2 deg over the whole path: {ok} of {len(results)}")
    if args.tips:
        print("\nrotation error (deg) against the fingertip radius (finger lengths):")
        for key in (
            ("paper-symmetric", "t1=0.05,t2=-0.03@100"),
            ("yale-model-o-coupled-paper-ranges", "spread=0.2@100"),
        ):
            hf, opt, act, tr = paths[key]
            turn = math.degrees(float(abs(tr.rotation_vectors[-1]).max()))
            row = []
            for tip in (0.02, 0.01, 0.005):
                r = replay_path(hf.hand, tr, params_of(hf), opt, args.kp, act, tip_radius=tip)
                row.append(f"{tip:g}: {math.degrees(r.max_angle_error):.2f}")
            print(f"  {key[0]} {key[1]} (model turns {turn:.1f} deg): " + ", ".join(row))


def _point_start(name: str, params_of, kp: float):
    """A hand file's point-contact hand and its central grasp: ``(options, actuation, params,
    hand, grasp, start pose)`` (the pose as ``x, y, z, rx, ry, rz``: where the padded hands start)."""
    hf = load_hand(name)
    opt = hs.ModelOptions(limits=hf.limits) if hf.limits is not None else hs.ModelOptions()
    act, params = hf.actuation or INDEPENDENT, params_of(hf)
    point = hs.Hand.from_design(hf.hand) if isinstance(hf.hand, hs.HandDesign) else hf.hand
    g = mp.start_grasp(point, params=params, options=opt, actuation=act, kp=kp)
    return opt, act, params, point, g, list(g.p) + list(_log(g.R))


def rolling(kp: float, pace: float, params_of, stiff: bool = False) -> None:
    """``--rolling``: the table of issue 29 item 5 (``params_of(hand_file)``: the hand's Kr, Tr;
    ``stiff``: stiffer MuJoCo contacts)."""
    print(f"MuJoCo {pace:g} s a step, servos kp {kp:g} k2, paper-grid start"
          + (", stiff contacts (STIFF_SOLREF, STIFF_SOLIMP)" if stiff else ""))  # fmt: skip
    print("| hand | path | r (L) | point: steps, turn, err | rolling: steps, stop, turn, err "
          "| pos err point / rolling (% L) | rolling within |\n|---|---|---|---|---|---|---|")  # fmt: skip
    ok = total = 0
    for name, cases in CASES.items():
        opt, act, params, point, g, start = _point_start(name, params_of, kp)
        for path in cases:
            tr0 = mp.follow(point, g, path, params=params, options=opt, actuation=act, kp=kp)
            for r in (0.02, 0.05, 0.08):
                try:
                    padded = padded_like(point, r)
                except hs.ParameterError as exc:
                    print(f"| {name} | `{path}` | {r:g} | — | refused: {exc} | | |")
                    continue
                a = replay_path(point, tr0, params, opt, kp, act, path=path, tip_radius=r, seconds_per_step=pace,
                                stiff_contacts=stiff)  # fmt: skip
                gr = mp.start_grasp(padded, start, params=params, options=opt, actuation=act, kp=kp)
                tr = mp.follow(padded, gr, path, params=params, options=opt, actuation=act, kp=kp)
                b = replay_path(padded, tr, params, opt, kp, act, path=path, seconds_per_step=pace,
                                stiff_contacts=stiff)  # fmt: skip
                turn0 = math.degrees(float(np.linalg.norm(_log(tr0.R[-1] @ tr0.R[0].T))))
                turn = math.degrees(float(np.linalg.norm(_log(tr.R[-1] @ tr.R[0].T))))
                inside = math.degrees(b.max_angle_error) <= max(1.0, 0.1 * turn) and b.max_pos_error <= 0.005
                ok, total = ok + inside, total + 1
                err0 = math.degrees(a.max_angle_error)
                print(f"| {name} | `{path}` | {r:g} | {tr0.steps}, {turn0:.2f}°, {err0:.2f}° | "
                      f"{tr.steps}, {tr.stop}, {turn:.2f}°, {math.degrees(b.max_angle_error):.2f}° | "
                      f"{100 * a.max_pos_error:.2f} / {100 * b.max_pos_error:.2f} | {'yes' if inside else 'no'} |",
                      flush=True)  # fmt: skip
    print(f"\nrolling model within max(1 deg, 10 % of its turn) and 0.5 % L: {ok} of {total}")


def shapes(kp: float, pace: float, params_of) -> None:
    """``--shapes``: issue 40 item 6's replay table (module docstring)."""
    from handsynth.hands.objects import Box, Cylinder, Ellipsoid

    print(f"MuJoCo {pace:g} s a step, servos kp {kp:g} k2, from the point contacts' central grasp pose")
    print("| hand | path | shape | r (L) | shape model: steps, stop, turn | MuJoCo err (deg, % L) | within "
          "| sphere model: steps, turn | MuJoCo err (deg, % L) |\n|---|---|---|---|---|---|---|---|---|")  # fmt: skip
    ok = total = 0
    for name, cases in CASES.items():
        opt, act, params, point, _, start = _point_start(name, params_of, kp)
        rho = float(np.linalg.norm(point.contact_array[0]))
        for r in (0.02, 0.05):
            a = rho - r  # the replay's ball: pads of r on an object r smaller (padded_like)
            objects = {"cylinder": Cylinder(a, 2 * a, 0.0), "flat ellipsoid": Ellipsoid((a, a, 0.6 * a)),
                       "tall ellipsoid": Ellipsoid((a, a, 1.6 * a)), "box": Box((2 * a,) * 3, 0.01)}  # fmt: skip
            ball = padded_like(point, r)
            gb = mp.start_grasp(ball, start, params=params, options=opt, actuation=act, kp=kp)
            for path in cases:
                tb = mp.follow(ball, gb, path, params=params, options=opt, actuation=act, kp=kp)
                for label, shape in objects.items():
                    row = f"| {name} | `{path}` | {label} | {r:g} | "
                    try:
                        h = point.with_object(shape).with_pads(r)
                    except hs.ParameterError as exc:
                        print(row + f"refused: {str(exc)[:150]} | | | | |", flush=True)
                        continue
                    try:  # the point contacts' pose; a box's contacts are not the ball's: its own central grasp
                        gs = mp.start_grasp(h, start, params=params, options=opt, actuation=act, kp=kp)
                        other = tb
                    except hs.ParameterError:
                        try:
                            gs = mp.start_grasp(h, params=params, options=opt, actuation=act, kp=kp)
                        except hs.ParameterError as exc:
                            print(row + f"no start: {str(exc)[:150]} | | | | |", flush=True)
                            continue
                        try:
                            gbs = mp.start_grasp(ball, list(gs.p) + list(_log(gs.R)), params=params, options=opt,
                                                 actuation=act, kp=kp)  # fmt: skip
                            other = mp.follow(ball, gbs, path, params=params, options=opt, actuation=act, kp=kp)
                        except hs.ParameterError:
                            other = None
                        row = row.replace(f"| {label} |", f"| {label} (own start) |")
                    tr = mp.follow(h, gs, path, params=params, options=opt, actuation=act, kp=kp)
                    b = replay_path(h, tr, params, opt, kp, act, path=path, seconds_per_step=pace)
                    turn = math.degrees(float(np.linalg.norm(_log(tr.R[-1] @ tr.R[0].T))))
                    bound = max(1.0, 0.1 * turn)
                    out = np.flatnonzero((np.degrees(b.angle_error) > bound) | (b.pos_error > 0.005))
                    inside = not len(out)
                    ok, total = ok + inside, total + 1
                    verdict = "yes" if inside else f"no (from step {out[0]} of {tr.steps})"
                    if other is None:
                        beside = "— | — |"
                    else:
                        c = replay_path(h, other, params, opt, kp, act, path=path, seconds_per_step=pace)
                        t_o = math.degrees(float(np.linalg.norm(_log(other.R[-1] @ other.R[0].T))))
                        beside = (f"{other.steps}, {t_o:.2f}° | {math.degrees(c.max_angle_error):.3f}°, "
                                  f"{100 * c.max_pos_error:.3f} |")  # fmt: skip
                    print(row + f"{tr.steps}, {tr.stop}, {turn:.2f}° | {math.degrees(b.max_angle_error):.3f}°, "
                          f"{100 * b.max_pos_error:.3f} | {verdict} | " + beside, flush=True)  # fmt: skip
    print(f"\nshape model within max(1 deg, 10 % of its turn) and 0.5 % L: {ok} of {total}")


if __name__ == "__main__":
    main()
