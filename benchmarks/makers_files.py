"""The makers' own files against the presets (issue 31 item 4).

Usage: ``python benchmarks/makers_files.py --openhand DIR --barrett DIR [--grids coarse,paper]``,
with ``DIR`` a checkout of ``grablab/openhand_simulation`` and of ``jhu-lcsr/barrett_model``
(neither is copied into the project; fetch them yourself).

- **Yale OpenHand Model O**, ``model_o/model_o.urdf``: tips ``distal_t``, ``distal_r``,
  ``distal_l`` (finger 2 at +gamma, as the preset), each at ``(0, D, 0)`` in its distal link,
  ``D`` the distal mesh's reach along the link (``--model-o-tip``, default: measured from
  ``distal.STL`` with its visual origin, 45.3 mm) or the preset's 48.0 mm (``--model-o-tip 0.048``).
- **BarrettHand**, ``models/hand.urdf.xacro``: the macro ``bhand`` instantiated by a five-line
  wrapper written here (the file defines macros only), ``$(find barrett_model)`` resolved
  against the checkout's parent; tips ``finger_3``, ``finger_2``, ``finger_1`` ``tip_link`` (Barrett
  F3 is the preset's finger 1), palm frame ``bhand_palm_link`` (its centre the Barrett's; the
  fitted frame's centre would be the bases' circumcentre, 18.75 mm off it).

For each: the import (what ``handsynth hands --urdf`` prints, shortened), Pinocchio's forward
kinematics of the file against the model's on 200 joint vectors, the per-finger lengths, bases
and joint ranges beside the preset's, and the workspace counts on each grid: the preset; the
file as read; the file with the preset's joint ranges (the geometry alone); the preset with the
file's ranges (the ranges alone). The object is the preset's (its diameter, touched at the
preset's rule: the Model O's at the bases' angles, the Barrett's at pi and +-2pi/3); Kr and Tr
the preset's.
"""

from __future__ import annotations

import argparse
import math
import platform
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import handsynth as hs
from handsynth.design import JointLimits
from handsynth.engines import workspace
from handsynth.hands.handfile import load_hand
from handsynth.interop import check_kinematics, import_urdf
from handsynth.model.kinematics import as_hand

WRAPPER = """<?xml version="1.0"?>
<robot name="bhand" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:include filename="$(find barrett_model)/models/hand.urdf.xacro"/>
  <link name="world"/>
  <xacro:bhand parent_link="world" prefix="bh" xyz="0 0 0" rpy="0 0 0"/>
</robot>
"""


def distal_reach(urdf: Path) -> float:
    """The Model O's distal mesh's farthest point along its link's y (m), with the visual origin."""
    import trimesh
    from scipy.spatial.transform import Rotation

    mesh = trimesh.load(urdf.parent / "distal.STL")
    R = Rotation.from_euler("xyz", (0.0, 0.0, -2.4962)).as_matrix()  # distal_t's <visual><origin>
    v = mesh.vertices * 0.001 @ R.T + np.array([-0.0179, 0.0459, -0.008])
    return float(v[:, 1].max())


def with_limits(hand, limits_of):
    """``hand`` with each finger's ranges replaced by ``limits_of(i)``."""
    h = as_hand(hand)
    return replace(h, fingers=tuple(replace(f, limits=limits_of(i)) for i, f in enumerate(h.fingers)), design=None)


def counts(hand, params, grid) -> tuple[int, int]:
    r = workspace(hand, params, grid, hs.ModelOptions(), detail=False)
    return r.fully_actuated, r.under_actuated


def compare(name: str, imp, preset: str, grids, t0: float) -> None:
    hf = load_hand(preset)
    pre = as_hand(hf.hand)
    L = imp.finger_length
    pin = check_kinematics(imp, n=200)
    print(f"\n### {name}: {imp.path}\n")
    took = time.perf_counter() - t0
    print(f"palm {imp.palm.source}; L = {1e3 * L:.2f} mm (finger 1's l + d); couplings "
          f"{imp.actuation.describe()}; Pinocchio's forward kinematics of the file against the model's on "
          f"{pin['n']} joint vectors: largest tip difference {pin['max_error']:.2e} m; import and check {took:.2f} s"
          "\n")  # fmt: skip
    print("| finger | | base radius (L) | base angle (deg) | l (L) | d (L) | offset (L) | theta1 (deg) | theta2 (deg) "
          "| theta3 (deg) |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|")
    opts = hs.ModelOptions()
    for i, (a, b) in enumerate(zip(imp.hand.fingers, pre.fingers, strict=True)):
        for label, f in (("file", a), ("preset", b)):
            lim = f.limits or opts.limits
            rng = " | ".join(f"{math.degrees(lo):.1f} .. {math.degrees(hi):.1f}" for lo, hi in
                             (lim.theta1, lim.theta2, lim.theta3))  # fmt: skip
            print(f"| {i + 1} | {label} | {f.radius:.4f} | {math.degrees(f.gamma):.2f} | {f.l:.4f} | {f.d:.4f} | "
                  f"{f.offset:.4f} | {rng} |")  # fmt: skip
    params = hf.params()
    file_lim = [f.limits for f in imp.hand.fingers]
    pre_lim = [f.limits or opts.limits for f in pre.fingers]
    rows = [("the preset", pre), ("the file as read", imp.hand),
            ("the file, the preset's ranges", with_limits(imp.hand, lambda i: replace(pre_lim[i], name="preset"))),
            ("the preset, the file's ranges", with_limits(pre, lambda i: JointLimits(
                pre_lim[i].theta1 if imp.maps[i][0].joint is None else file_lim[i].theta1, file_lim[i].theta2,
                file_lim[i].theta3, name="file")))]  # fmt: skip
    print("\n| hand | " + " | ".join(f"{g.name} FA | {g.name} UA" for g in grids) + " |")
    print("|---|" + "---|---|" * len(grids))
    base = None
    for label, h in rows:
        cells = []
        for g in grids:
            fa, ua = counts(h, params, g)
            cells.append((fa, ua))
        if base is None:
            base = cells
        txt = " | ".join(f"{fa:,} ({(fa - b[0]) / b[0]:+.1%}) | {ua:,} ({(ua - b[1]) / b[1]:+.1%})" if b[0] and b[1]
                         else f"{fa:,} | {ua:,}" for (fa, ua), b in zip(cells, base, strict=True))  # fmt: skip
        print(f"| {label} | {txt} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--openhand", type=Path, required=True, help="a checkout of grablab/openhand_simulation")
    ap.add_argument("--barrett", type=Path, required=True, help="a checkout of jhu-lcsr/barrett_model")
    ap.add_argument("--grids", default="coarse,paper")
    ap.add_argument("--model-o-tip", type=float, default=None, help="the Model O's tip along its distal link (m)")
    args = ap.parse_args()
    grids = [hs.get_grid(g) for g in args.grids.split(",")]
    print(f"machine: {platform.machine()}, Python {platform.python_version()}; grids {args.grids}")
    urdf = args.openhand / "model_o" / "model_o.urdf"
    D = args.model_o_tip if args.model_o_tip is not None else distal_reach(urdf)
    print(f"Model O tip: {1e3 * D:.2f} mm along the distal link"
          + (" (the distal mesh's reach)" if args.model_o_tip is None else ""))  # fmt: skip
    pre = as_hand(load_hand("yale-model-o-paper-ranges").hand)
    t0 = time.perf_counter()
    tips = ",".join(f"distal_{s}:0,{D!r},0" for s in "trl")
    imp = import_urdf(urdf, tips, contacts=("bases", float(np.linalg.norm(pre.contact_array[0]))), name="model_o")
    compare("Yale OpenHand Model O", imp, "yale-model-o-paper-ranges", grids, t0)
    with tempfile.TemporaryDirectory() as tmp:
        wrapper = Path(tmp) / "bhand.urdf.xacro"
        wrapper.write_text(WRAPPER)
        t0 = time.perf_counter()
        barrett = as_hand(load_hand("barrett").hand)
        imp = import_urdf(wrapper, "bh/finger_3/tip_link,bh/finger_2/tip_link,bh/finger_1/tip_link",
                          palm_frame="bh/bhand_palm_link", package_dirs=[args.barrett.resolve().parent],
                          contacts=barrett.contact_array, name="bhand")  # fmt: skip
        if args.barrett.resolve().name != "barrett_model":
            print("note: the checkout's folder is not named barrett_model; xacro finds it by its package.xml")
        compare("BarrettHand (jhu-lcsr/barrett_model)", imp, "barrett", grids, t0)


if __name__ == "__main__":
    main()
