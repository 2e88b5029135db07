"""Figures of a followed path (issue 22): the object and the hand moving, and the path's
numbers step by step. matplotlib for the paper figure, Plotly for the page (the viz extra).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..design import HandDesign
from ..hands.hand import Hand
from ..model.kinematics import as_hand, forward_kinematics
from .views import FINGER_COLOURS
from .views import object_sphere_radius as _object_radius

__all__ = ["hand_points", "plot_trajectory", "write_trajectory_html", "plot_reach", "reach_figure", "write_reach_html",
           "motion_figure"]  # fmt: skip

FRAMES = 60
"""Frames of the page's animation (steps are sampled evenly)."""


def hand_points(hand: Hand | HandDesign, q: np.ndarray) -> np.ndarray:
    """Base, distal joint and tip of every finger at joint angles ``q`` ``(n, 3, 3)``:
    ``(n, 3, 3, 3)`` (step, finger, point, xyz)."""
    h = as_hand(hand)
    out = np.empty(q.shape[:1] + (3, 3, 3))
    for i in range(3):
        b, c = forward_kinematics(h, i, q[:, i])
        out[:, i, 0], out[:, i, 1], out[:, i, 2] = h.bases[i], b, c
    return out


def _pads(hand: Hand) -> list[tuple[int, float]]:
    """``(finger, radius)`` of each finger with a pad: drawn as a sphere about its distal link's
    end (the pad's centre, where the inverse kinematics holds it)."""
    return [(i, float(r)) for i, r in enumerate(hand.tip_radii) if r > 0]


def plot_trajectory(hand: Hand | HandDesign, traj, path: str | Path, title: str = "") -> None:
    """Four panels: the object's path in the x-z plane with the hand at the start and the end,
    its centre and rotation against the step, the actuator forces, the friction margin and the
    holding eigenvalue. ``.png`` or ``.pdf``, written atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..io import atomic_path

    h = as_hand(hand)
    pts = hand_points(h, traj.q)
    steps = np.arange(len(traj.p))
    fig, ax = plt.subplots(2, 2, figsize=(11, 7.5))
    a = ax[0, 0]
    for k, style in ((0, ":"), (len(pts) - 1, "-")):
        for i in range(3):
            a.plot(pts[k, i, :, 0], pts[k, i, :, 2], style, color=FINGER_COLOURS[i], lw=2,
                   label=f"finger {i + 1}" if k else None)  # fmt: skip
    a.plot(traj.p[:, 0], traj.p[:, 2], "k-", lw=1.5, label="object centre")
    a.plot(*traj.p[0, [0, 2]], "ko", ms=5)
    a.plot(*traj.p[-1, [0, 2]], "ks", ms=5)
    ro = _object_radius(h)
    mesh = _object_mesh(h)
    if mesh is not None and mesh[2]:  # a shape: its outline in the x-z plane, turned with the object
        from scipy.spatial import ConvexHull

        for k, ls in ((0, ":"), (-1, "-")):
            xz = (traj.p[k] + mesh[0] @ traj.R[k].T)[:, [0, 2]]
            ring = xz[ConvexHull(xz).vertices]
            a.add_patch(plt.Polygon(ring, closed=True, fill=False, ls=ls, color="0.4"))
    elif ro is not None:
        for k, ls in ((0, ":"), (-1, "-")):
            a.add_patch(plt.Circle(traj.p[k, [0, 2]], ro, fill=False, ls=ls, color="0.4"))
    for i, r in _pads(h):  # the pads to scale, at the start and the end
        for k, ls in ((0, ":"), (-1, "-")):
            a.add_patch(plt.Circle(pts[k, i, 2, [0, 2]], r, fill=False, ls=ls, color=FINGER_COLOURS[i]))
    a.set_aspect("equal")
    a.set_xlabel("x (finger lengths)")
    a.set_ylabel("z (finger lengths)")
    a.set_title("x-z plane: start dotted, end solid")
    a.legend(fontsize=8, loc="best")
    a = ax[0, 1]
    for k, nm in enumerate("xyz"):
        a.plot(steps, traj.p[:, k] - traj.p[0, k], label=f"{nm} - {nm}0")
    a.set_xlabel("step")
    a.set_ylabel("displacement (finger lengths)")
    b = a.twinx()
    b.plot(steps, np.degrees(np.linalg.norm(traj.rotation_vectors, axis=1)), "k--", label="turn")
    b.set_ylabel("turn from the start (deg)")
    a.legend(fontsize=8, loc="upper left")
    b.legend(fontsize=8, loc="upper right")
    a.set_title("object centre and rotation")
    a = ax[1, 0]
    for k, nm in enumerate(traj.names):
        a.plot(steps, traj.servo[:, k], label=nm)
    a.axhline(0, color="0.6", lw=0.8)
    a.set_xlabel("step")
    a.set_ylabel("actuator force (units of k2)")
    a.set_title("tendon tensions and motor torques")
    a.legend(fontsize=8, ncol=2)
    a = ax[1, 1]
    a.plot(steps, traj.margin, "C0", label="friction margin (mu - |f_t|/f_n)")
    a.set_ylim(bottom=0)
    a.set_xlabel("step")
    a.set_ylabel("friction margin", color="C0")
    b = a.twinx()
    b.plot(steps, traj.min_eigenvalue, "C3", label="smallest eigenvalue (holding)")
    b.set_ylim(bottom=0)
    b.set_ylabel("smallest eigenvalue of the servo Hessian (k2)", color="C3")
    a.set_title(f"stopped: {traj.stop} after {traj.steps} of {traj.requested} steps")
    import textwrap

    fig.suptitle(textwrap.fill(title, 110), fontsize=11)  # a padded hand's label is long: wrapped, not cut
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=150, format=Path(path).suffix[1:].lower())
    plt.close(fig)


def write_trajectory_html(hand: Hand | HandDesign, traj, path: str | Path, title: str = "") -> Path:
    """One self-contained page (works offline): the hand and the object moving along the path,
    with a slider over the steps and play/pause. Needs Plotly (the viz extra)."""
    import plotly.graph_objects as go

    from ..io import atomic_path

    h = as_hand(hand)
    pts = hand_points(h, traj.q)
    n = len(pts)
    ks = np.unique(np.linspace(0, n - 1, min(FRAMES, n)).round().astype(int))
    fig = go.Figure(data=_motion_traces(h, traj, pts, 0), frames=_motion_frames(h, traj, pts, ks))
    fig.update_layout(
        title=f"{title}<br><sub>stopped: {traj.stop} after {traj.steps} of {traj.requested} steps</sub>",
        scene={**_motion_axes(h, traj, pts), "aspectmode": "cube"}, height=720,
        updatemenus=[{"type": "buttons", "buttons": [
            {"label": "play", "method": "animate", "args": [None, {"frame": {"duration": 60}, "fromcurrent": True}]},
            {"label": "pause", "method": "animate", "args": [[None], {"mode": "immediate"}]}]}],
        sliders=[{"currentvalue": {"prefix": "step "}, "steps": [
            {"label": str(int(k)), "method": "animate", "args": [[str(int(k))], {"mode": "immediate"}]}
            for k in ks]}],
    )  # fmt: skip
    with atomic_path(path) as tmp:
        fig.write_html(tmp, include_plotlyjs=True, full_html=True)
    return Path(path)


def plot_reach(reach, path: str | Path, title: str = "", marked: dict | None = None) -> None:
    """The reached poses' centres in the x-z and x-y planes (every orientation projected), and
    their tilt against spin; ``.png`` or ``.pdf``, written atomically. ``marked``: label ->
    positions (n, 3) drawn over them (the dexterous and constant-orientation workspaces)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..io import atomic_path
    from ..manipulate import spin_angle

    fig, ax = plt.subplots(1, 3, figsize=(13, 4.2))
    p = reach.p
    tilt = np.degrees(np.arccos(np.clip(reach.R[:, 2, 2], -1, 1)))
    spin = np.degrees(spin_angle(reach.R))
    for a, (i, j, nm) in zip(ax[:2], ((0, 2, "x-z"), (0, 1, "x-y")), strict=True):
        dots = a.scatter(p[:, i], p[:, j], s=4, c=tilt, cmap="viridis", alpha=0.5)
        fig.colorbar(dots, ax=a, label="tilt (deg)", shrink=0.8)
        sets = sorted((marked or {}).items(), key=lambda kv: -len(kv[1]))  # the larger set first, larger rings
        for k, ((label, pts), colour) in enumerate(zip(sets, ("C1", "C3"), strict=False)):
            if len(pts):
                face = "none" if k == 0 else colour  # the smaller set filled, inside the larger one's rings
                a.scatter(pts[:, i], pts[:, j], s=40 - 26 * k, facecolors=face, edgecolors=colour, linewidths=1.2,
                          label=f"{label.split(' (')[0]} ({len(pts)})")  # fmt: skip
        a.plot(reach.start.p[i], reach.start.p[j], "r*", ms=12, label="start")
        a.set_xlabel("xyz"[i] + " (finger lengths)")
        a.set_ylabel("xyz"[j] + " (finger lengths)")
        a.set_aspect("equal")
        a.set_title(f"{nm}: reached centres (colour: tilt)")
        a.legend(fontsize=8)
    ax[2].scatter(spin, tilt, s=4, alpha=0.4)
    ax[2].set_xlabel("spin (deg)")
    ax[2].set_ylabel("tilt (deg)")
    ax[2].set_title("orientations reached")
    fig.suptitle(f"{title}\n{reach.n:,} {_REACHED[reach.method]} reached")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=150, format=Path(path).suffix[1:].lower())
    plt.close(fig)


_REACHED = {"grid": "grid poses", "lattice": "lattice cells", "cover": "command-cover cells",
            "continuation": "continuation samples"}  # fmt: skip
"""What a reach's poses are, by its method (figure titles)."""


def reach_figure(reach, title: str = "", marked: dict | None = None):
    """The reached poses' centres in 3-D (one point a position, coloured by the largest tilt
    reached there; the start a star) and the orientations reached (tilt against spin), with each
    ``marked`` set of positions (label -> (n, 3): the dexterous and constant-orientation
    workspaces) as its own trace, to show or hide from the legend. A Plotly figure."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    from ..manipulate import spin_angle

    tilt = np.degrees(np.arccos(np.clip(reach.R[:, 2, 2], -1, 1)))
    spin = np.degrees(spin_angle(reach.R))
    pos, inv = np.unique(np.round(reach.p, 9), axis=0, return_inverse=True)
    tmax = np.full(len(pos), -np.inf)
    np.maximum.at(tmax, inv.ravel(), tilt)
    fig = make_subplots(
        rows=1,
        cols=2,
        specs=[[{"type": "scene"}, {"type": "xy"}]],
        column_widths=[0.6, 0.4],
        horizontal_spacing=0.16,
        subplot_titles=("reached centres (colour: largest tilt there, deg)", "orientations reached"),
    )
    fig.add_trace(go.Scatter3d(x=pos[:, 0], y=pos[:, 1], z=pos[:, 2], mode="markers", name=f"reached ({len(pos):,} "
                               "positions)", marker={"size": 3, "color": tmax, "colorscale": "Viridis",
                               "colorbar": {"title": "tilt", "x": 0.47, "len": 0.8}}), row=1, col=1)  # fmt: skip
    for (label, pts), colour in zip(sorted((marked or {}).items(), key=lambda kv: -len(kv[1])),
                                    ("orange", "crimson"), strict=False):  # fmt: skip
        fig.add_trace(go.Scatter3d(x=pts[:, 0], y=pts[:, 1], z=pts[:, 2], mode="markers", name=f"{label} "
                                   f"({len(pts):,})", marker={"size": 4, "color": colour}), row=1, col=1)  # fmt: skip
    s = reach.start.p
    fig.add_trace(go.Scatter3d(x=[s[0]], y=[s[1]], z=[s[2]], mode="markers", name="start",
                               marker={"size": 7, "color": "red", "symbol": "diamond"}), row=1, col=1)  # fmt: skip
    fig.add_trace(go.Scattergl(x=spin, y=tilt, mode="markers", name="orientations", marker={"size": 6, "opacity": 0.4},
                               showlegend=False), row=1, col=2)  # fmt: skip
    fig.update_xaxes(title_text="spin (deg)", row=1, col=2)
    fig.update_yaxes(title_text="tilt (deg)", row=1, col=2)
    fig.update_layout(title=f"{title}<br><sub>{reach.n:,} {_REACHED[reach.method]} reached</sub>", height=640,
                      scene={"xaxis_title": "x (L)", "yaxis_title": "y (L)", "zaxis_title": "z (L)",
                             "aspectmode": "data"})  # fmt: skip
    return fig


def write_reach_html(reach, path: str | Path, title: str = "", marked: dict | None = None) -> Path:
    """:func:`reach_figure` as one self-contained page (works offline), written atomically. Needs
    Plotly (the viz extra)."""
    from ..io import atomic_path

    fig = reach_figure(reach, title, marked)
    with atomic_path(path) as tmp:
        fig.write_html(tmp, include_plotlyjs=True, full_html=True)
    return Path(path)


def motion_figure(hand: Hand | HandDesign, traj, k: int | None = None, title: str = "", frames: int = 0):
    """The hand and the object at step ``k`` of a path (default its last), the object centre's
    trail up to it, for the explorer's moving view. With ``frames``, also that many frames
    from the start to ``k`` and a play button: the hand drawn step by step. A Plotly figure
    (the viz extra)."""
    import plotly.graph_objects as go

    h = as_hand(hand)
    pts = hand_points(h, traj.q)
    k = len(pts) - 1 if k is None else k
    fig = go.Figure(data=_motion_traces(h, traj, pts, k))
    layout = {"title": title, "scene": {**_motion_axes(h, traj, pts), "aspectmode": "cube"},
              "margin": {"l": 0, "r": 0, "t": 40, "b": 0}, "legend": {"orientation": "h"}}  # fmt: skip
    if frames and k > 0:
        ks = np.unique(np.linspace(0, k, min(frames, k + 1)).round().astype(int))
        fig.frames = _motion_frames(h, traj, pts, ks)
        layout["updatemenus"] = [{"type": "buttons", "x": 0.0, "y": 1.0, "buttons": [
            {"label": "play the path", "method": "animate",
             "args": [None, {"frame": {"duration": 50, "redraw": True}, "fromcurrent": False}]}]}]  # fmt: skip
    fig.update_layout(**layout)
    return fig


def _object_mesh(h: Hand):
    """The object as the 3-D views draw it: ``(vertices (v, 3) object frame, triangles (t, 3),
    turns)``: a sphere's unit-sphere mesh scaled (``turns`` False: drawn about the centre as it
    is), a shape's surface mesh (issue 40; ``turns`` True: turned with the object), or None (the
    contacts' triangle)."""
    from .figures import unit_sphere

    if h.object is not None and h.object.kind != "sphere":
        v, t = h.object.surface_mesh()
        return v, t, True
    ro = _object_radius(h)
    if ro is None:
        return None
    sx, sy, sz, si, sj, sk = unit_sphere()
    return ro * np.stack([sx, sy, sz], axis=-1), np.stack([si, sj, sk], axis=-1), False


def _motion_coords(h: Hand, traj, pts: np.ndarray, k: int) -> list[np.ndarray]:
    """The points of each moving trace at step ``k``, ``(m, 3)`` each: three fingers, the object
    (a sphere's vertices, or the contacts' triangle), the centre's trail, then each pad's
    sphere (:func:`_pads`)."""
    from .figures import unit_sphere

    out = [pts[k, i] for i in range(3)]
    mesh = _object_mesh(h)
    if mesh is not None:
        v, _, turns = mesh
        out.append(traj.p[k] + (v @ traj.R[k].T if turns else v))
    else:
        out.append(np.vstack([pts[k, :, 2], pts[k, :1, 2]]))
    out.append(traj.p[: k + 1])
    if _pads(h):
        sx, sy, sz, *_ = unit_sphere()
        unit = np.stack([sx, sy, sz], axis=-1)
        out.extend(pts[k, i, 2] + r * unit for i, r in _pads(h))
    return out


def _xyz(points: np.ndarray) -> dict[str, list]:
    """``x``, ``y``, ``z`` as plain lists: the page and the explorer's JSON read them as numbers,
    not typed arrays."""
    return {a: points[:, j].tolist() for j, a in enumerate("xyz")}


def _motion_traces(h: Hand, traj, pts: np.ndarray, k: int) -> list:
    """Plotly traces of the hand at step ``k``: three fingers, the object, the centre's trail."""
    import plotly.graph_objects as go

    from .figures import unit_sphere

    c = _motion_coords(h, traj, pts, k)
    out = [go.Scatter3d(**_xyz(c[i]), mode="lines+markers", line={"width": 8, "color": FINGER_COLOURS[i]},
                        marker={"size": 3}, name=f"finger {i + 1}") for i in range(3)]  # fmt: skip
    mesh = _object_mesh(h)
    if mesh is not None:
        si, sj, sk = np.asarray(mesh[1]).T
        out.append(go.Mesh3d(**_xyz(c[3]), i=si.tolist(), j=sj.tolist(), k=sk.tolist(), color="gold", opacity=0.45,
                             name="object"))  # fmt: skip
    else:
        out.append(go.Scatter3d(**_xyz(c[3]), mode="lines", name="object", line={"color": "goldenrod", "width": 5}))
    out.append(go.Scatter3d(**_xyz(c[4]), mode="lines", line={"color": "black", "width": 4}, name="object centre"))
    if _pads(h):
        *_, si, sj, sk = unit_sphere()
        out.extend(go.Mesh3d(**_xyz(c[5 + n]), i=si.tolist(), j=sj.tolist(), k=sk.tolist(), color=FINGER_COLOURS[i],
                             opacity=0.7, name=f"pad {i + 1} (r {r:g})")
                   for n, (i, r) in enumerate(_pads(h)))  # fmt: skip
    return out


def _motion_frames(h: Hand, traj, pts: np.ndarray, ks) -> list:
    """Animation frames at the steps ``ks``: only the moving points of each trace (Plotly keeps
    the rest, the sphere's triangles and the styles, from the figure's traces)."""
    import plotly.graph_objects as go

    kinds = (["scatter3d"] * 3 + ["mesh3d" if _object_mesh(h) is not None else "scatter3d", "scatter3d"]
             + ["mesh3d"] * len(_pads(h)))  # fmt: skip
    frames = []
    for k in ks:
        coords = _motion_coords(h, traj, pts, int(k))
        frames.append(go.Frame(data=[{"type": t, **_xyz(c)} for t, c in zip(kinds, coords, strict=True)],
                               name=str(int(k))))  # fmt: skip
    return frames


def _motion_axes(h: Hand, traj, pts: np.ndarray) -> dict:
    """Equal axis ranges about the hand and the path."""
    ro = _object_radius(h) or 0.0
    lo = np.minimum(pts.reshape(-1, 3).min(axis=0), traj.p.min(axis=0) - ro)
    hi = np.maximum(pts.reshape(-1, 3).max(axis=0), traj.p.max(axis=0) + ro)
    span = float((hi - lo).max()) / 2 + 0.05
    mid = (hi + lo) / 2
    return {f"{a}axis": {"range": [mid[i] - span, mid[i] + span], "title": a} for i, a in enumerate("xyz")}
