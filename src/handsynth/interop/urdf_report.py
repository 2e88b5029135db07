"""What an import found (issue 31 item 3): :func:`describe_import` (the text ``handsynth hands
--urdf FILE`` prints) and :func:`import_figure` (the hand at the file's zero pose and at the
model's, side by side)."""

from __future__ import annotations

import math

import numpy as np

from .urdf_import import UrdfImport

__all__ = ["describe_import", "import_figure", "import_summary"]


def _deg(x: float) -> str:
    """An angle already in degrees, infinite ends as ``inf``."""
    return f"{x:.0f}" if math.isinf(x) else f"{x:.2f}"


def import_summary(imp: UrdfImport) -> dict[str, object]:
    """The import as plain data (``--json``): the palm frame, and per finger its base, lengths,
    axis, joint maps, range and pad (millimetres and finger lengths; degrees). An unbounded end
    of a range is ``None`` (JSON's null: JSON has no infinity)."""
    L = imp.finger_length
    fingers = []
    for i, (f, maps) in enumerate(zip(imp.hand.fingers, imp.maps, strict=True)):
        lim = f.limits
        fingers.append({
            "tip": imp.tips[i],
            "tip_offset_mm": (1e3 * imp.tip_offsets[i]).tolist(),
            "base_mm": (1e3 * L * imp.hand.bases[i]).tolist(),
            "gamma_deg": math.degrees(f.gamma),
            "radius": f.radius,
            "l": f.l, "d": f.d, "l_mm": 1e3 * L * f.l, "d_mm": 1e3 * L * f.d,
            "offset": f.offset, "offset_mm": 1e3 * L * f.offset,
            "psi_deg": math.degrees(f.psi),
            "axis": "vertical" if f.psi == 0 else ("abduction" if abs(f.psi - math.pi / 2) < 1e-12 else "tilted"),
            "joints": [{"model": f"theta{j + 1}", "file": m.joint, "sign": m.sign, "zero_deg": math.degrees(m.zero),
                        "range_deg": [math.degrees(x) for x in getattr(lim, f"theta{j + 1}")]}
                       for j, m in enumerate(maps)],  # fmt: skip
            "pad": f.tip_radius, "pad_mm": 1e3 * L * f.tip_radius,
        })  # fmt: skip
    return {
        "file": imp.path,
        "root": imp.root,
        "palm": {
            "source": imp.palm.source,
            "origin_mm": (1e3 * imp.palm.origin).tolist(),
            "axes": imp.palm.rotation.T.tolist(),
        },  # fmt: skip
        "finger_length_mm": 1e3 * L,
        "finger_length_source": imp.unit_source,
        "fingers": fingers,
        "actuation": imp.actuation.describe(),
        "convention": imp.is_convention,
    }


def describe_import(imp: UrdfImport) -> str:
    """The import in lines: the palm frame, each finger's base, lengths in mm and in finger
    lengths, its joint-1 axis, each joint's offset and sign (``theta = s q + q0``) and the
    model's range, the couplings and the pads."""
    s = import_summary(imp)
    p = s["palm"]
    o = p["origin_mm"]
    x, y, z = p["axes"]
    out = [f"file     {s['file']} (root link {s['root']!r})",
           f"palm     {p['source']}: origin ({o[0]:.3f}, {o[1]:.3f}, {o[2]:.3f}) mm, "
           f"x ({x[0]:.4f}, {x[1]:.4f}, {x[2]:.4f}), z ({z[0]:.4f}, {z[1]:.4f}, {z[2]:.4f}) in the root frame",
           f"unit     finger length L = {s['finger_length_mm']:.3f} mm ({imp.unit_source})",
           ""]  # fmt: skip
    for i, f in enumerate(s["fingers"]):
        b = f["base_mm"]
        off = f" {f['tip_offset_mm'][0]:.3g},{f['tip_offset_mm'][1]:.3g},{f['tip_offset_mm'][2]:.3g} mm" \
            if any(f["tip_offset_mm"]) else ""  # fmt: skip
        out.append(f"finger {i + 1}  tip {f['tip']}{off}")
        out.append(f"  base     ({b[0]:.3f}, {b[1]:.3f}, {b[2]:.3f}) mm: gamma {f['gamma_deg']:.3f} deg, "
                   f"radius {f['radius']:.4f} L")  # fmt: skip
        out.append(
            f"  links    l {f['l_mm']:.3f} mm ({f['l']:.4f} L), d {f['d_mm']:.3f} mm ({f['d']:.4f} L)"
            + (f", offset {f['offset_mm']:.3f} mm ({f['offset']:.4f} L)" if f["offset"] else "")
        )
        out.append(f"  joint 1  {f['axis']} axis (psi {f['psi_deg']:.3f} deg)")
        for j in f["joints"]:
            rng = f"[{_deg(j['range_deg'][0])}, {_deg(j['range_deg'][1])}] deg"
            if j["file"] is None:
                out.append(f"  {j['model']}   fixed at {j['zero_deg']:.3f} deg (no joint in the file: manipulate and "
                           f"reach hold it there; the static workspace counts it turning over {rng})")  # fmt: skip
            else:
                out.append(f"  {j['model']}   = {j['sign']:+.0f} {j['file']} {j['zero_deg']:+.3f} deg; range {rng}")
        pad = f"radius {f['pad_mm']:.3f} mm ({f['pad']:.4f} L)" if f["pad"] else "none (a point contact)"
        out.append(f"  pad      {pad}")
    out += ["", f"couplings {s['actuation']}"]
    return "\n".join(out)


def import_figure(imp: UrdfImport):
    """Two 3-D panels in the palm frame (finger lengths): the hand at the file's zero pose
    (``theta = q0``) and at the model's (``theta = 0``), with the palm's bases and axes."""
    from matplotlib.figure import Figure

    from ..model.kinematics import finger_axes, forward_kinematics, joint2_origin

    fig = Figure(figsize=(10, 4.8), dpi=120, layout="constrained")
    h = imp.hand
    zero_file = np.array([[m.zero for m in f] for f in imp.maps])
    colours = ("tab:red", "tab:blue", "tab:green")
    panels = (("the file's zero pose", zero_file), ("the model's zero pose", np.zeros((3, 3))))
    for col, (title, Q) in enumerate(panels):
        ax = fig.add_subplot(1, 2, col + 1, projection="3d")
        for i in range(3):
            q = Q[i][None]
            e_u, e_z, _ = finger_axes(h, i, q[:, 0])
            a2 = np.asarray(joint2_origin(h, i, e_u, e_z)).reshape(-1, 3)[0]
            b, c = forward_kinematics(h, i, q)
            pts = np.array([h.bases[i], a2, b[0], c[0]])
            ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], marker="o", color=colours[i], lw=2.5, label=f"finger {i + 1}")
        ring = np.vstack([h.bases, h.bases[:1]])
        ax.plot(ring[:, 0], ring[:, 1], ring[:, 2], color="0.5", lw=1)
        ax.quiver(0, 0, 0, 0.3, 0, 0, color="k", arrow_length_ratio=0.15)
        ax.quiver(0, 0, 0, 0, 0, 0.3, color="k", arrow_length_ratio=0.15)
        span = float(np.max(np.abs(h.bases))) + 1.1
        ax.set_xlim(-span, span)
        ax.set_ylim(-span, span)
        ax.set_zlim(-0.6 * span, 1.4 * span)
        ax.set_xlabel("x (L)")
        ax.set_ylabel("y (L)")
        ax.set_zlabel("z, palm normal (L)")
        ax.set_title(title)
        ax.view_init(elev=22, azim=-60)
        if col == 0:
            ax.legend(loc="upper left", fontsize=8)
    fig.suptitle(f"{h.name}: {imp.palm.source}, L = {1e3 * imp.finger_length:.1f} mm")
    return fig
