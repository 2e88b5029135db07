"""Plotly figures of a workspace: the rotatable 3-D cloud, the x-z section, the hand at a pose.

One figure, two panels: on the left the position workspace as a 3-D point cloud coloured by
the orientations held at each position (one trace per workspace, switched by the buttons)
with the hand drawn at the picked pose (palm, links, object, contact forces as segments);
on the right the x-z section through the palm centre, like the paper's figures. The traces
keep a fixed order (:data:`TRACES`) so that a click handler (the standalone page's script,
the explorer's callback) can move the hand with :func:`hand_data`.
"""

from __future__ import annotations

import html
import math
from typing import Any

import numpy as np

from .views import FINGER_COLOURS, KINDS, LABELS, WorkspaceViews

__all__ = ["TRACES", "workspace_figure", "hand_data", "section_marker", "torque_figure", "force_scale", "unit_sphere"]

TRACES = {
    **{f"cloud_{k}": i for i, k in enumerate(KINDS)},
    **{f"section_{k}": 3 + i for i, k in enumerate(KINDS)},
    "finger1": 6,
    "finger2": 7,
    "finger3": 8,
    "palm": 9,
    "object": 10,
    "forces": 11,
    "picked": 12,
}
"""Index of every trace of :func:`workspace_figure`; with ``views.holding``, the holding
classes follow (:data:`HOLDING_TRACES`: cloud then section, one trace a class)."""
HOLDING = (("stable", "stable under force control", "#2ca02c"),
           ("servo", "held by the servos", "#1f77b4"),
           ("unheld", "not held at this stiffness", "#d62728"))  # fmt: skip
"""The holding classes of a position (its best orientation): name, legend, colour."""
HOLDING_TRACES = {**{f"cloud_{c[0]}": 13 + i for i, c in enumerate(HOLDING)},
                  **{f"section_{c[0]}": 16 + i for i, c in enumerate(HOLDING)}}  # fmt: skip
HAND_TRACES = ("finger1", "finger2", "finger3", "object", "forces")
CLOUD_OPACITY = 0.35
"""The cloud's markers are this opaque, so that the hand, the object and the contacts drawn
inside it stay visible."""
_FORCE_LENGTH = 0.25  # the largest contact force drawn this long (finger lengths)


def unit_sphere(n: int = 12) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A UV sphere of radius 1: vertices ``(x, y, z)`` and triangles ``(i, j, k)``."""
    th = np.linspace(0, math.pi, n + 1)
    ph = np.linspace(0, 2 * math.pi, 2 * n, endpoint=False)
    T, P = np.meshgrid(th, ph, indexing="ij")
    x, y, z = (np.sin(T) * np.cos(P)).ravel(), (np.sin(T) * np.sin(P)).ravel(), np.cos(T).ravel()
    i, j, k = [], [], []
    w = len(ph)
    for a in range(n):
        for b in range(w):
            p0, p1 = a * w + b, a * w + (b + 1) % w
            q0, q1 = p0 + w, p1 + w
            i += [p0, p1]
            j += [q0, q0]
            k += [p1, q1]
    return x, y, z, np.array(i), np.array(j), np.array(k)


def force_scale(views: WorkspaceViews) -> float:
    """Finger lengths per newton, so that the largest force drawn is a quarter finger long."""
    f = np.linalg.norm(views.forces, axis=-1)
    top = np.nanmax(f) if np.isfinite(f).any() else 0.0
    return _FORCE_LENGTH / top if top > 0 else 0.0


def hand_data(views: WorkspaceViews, k: int, scale: float | None = None) -> dict[str, dict[str, list]]:
    """Coordinates of the hand traces at position ``k``: trace name -> ``{x, y, z}``.

    Fingers are polylines base -> distal joint -> tip; the object a sphere about the
    position (or the contacts' triangle for a general hand); forces segments from each tip.
    """
    out: dict[str, dict[str, list]] = {}
    if k < 0 or k >= views.n:
        empty = {"x": [], "y": [], "z": []}
        return {name: empty for name in HAND_TRACES}
    for i in range(3):
        pts = np.stack([views.bases[k, i], views.joints[k, i], views.tips[k, i]])
        out[f"finger{i + 1}"] = {"x": pts[:, 0].tolist(), "y": pts[:, 1].tolist(), "z": pts[:, 2].tolist()}
    p = views.positions[k]
    if views.object_surface is not None:  # the shape at the representative orientation (issue 40)
        v = views.object_surface[0] @ views.rotations[k].T + p
        out["object"] = {"x": v[:, 0].tolist(), "y": v[:, 1].tolist(), "z": v[:, 2].tolist()}
    elif views.object_radius is not None:
        sx, sy, sz, *_ = unit_sphere()
        r = views.object_radius
        out["object"] = {"x": (p[0] + r * sx).tolist(), "y": (p[1] + r * sy).tolist(), "z": (p[2] + r * sz).tolist()}
    else:
        tri = np.vstack([views.tips[k], views.tips[k][:1]])
        out["object"] = {"x": tri[:, 0].tolist(), "y": tri[:, 1].tolist(), "z": tri[:, 2].tolist()}
    s = force_scale(views) if scale is None else scale
    xs: list[Any] = []
    ys: list[Any] = []
    zs: list[Any] = []
    f = views.forces[k]
    if np.isfinite(f).all() and s > 0:
        for i in range(3):
            a, b = views.tips[k, i], views.tips[k, i] + s * f[i]
            xs += [a[0], b[0], None]
            ys += [a[1], b[1], None]
            zs += [a[2], b[2], None]
    out["forces"] = {"x": xs, "y": ys, "z": zs}
    return out


def section_marker(views: WorkspaceViews, k: int) -> tuple[list[float], list[float]]:
    """The picked position in the section (empty when it does not lie in the y = 0 plane)."""
    if k < 0 or k >= views.n or abs(views.positions[k, 1]) >= views.step / 2:
        return [], []
    return [float(views.positions[k, 0])], [float(views.positions[k, 2])]


def workspace_figure(views: WorkspaceViews, title: str = "", index: int | None = None, kind: str = "under_actuated"):
    """The two-panel figure (3-D cloud with the hand; x-z section), ``kind`` shown first.

    Parameters
    ----------
    views : WorkspaceViews
    title : str
        First title line; the counts of the three workspaces follow it.
    index : int, optional
        Position to draw the hand at (default :meth:`WorkspaceViews.default_index`).
    kind : str
        Workspace shown first (the buttons switch).
    """
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    k0 = views.default_index() if index is None else index
    fig = make_subplots(rows=1, cols=2, column_widths=[0.62, 0.38], specs=[[{"type": "scene"}, {"type": "xy"}]],
                        subplot_titles=("positions (drag to turn; click one to hold the object there)",
                                        "x-z section (y = 0: the grid's polar rays)"))  # fmt: skip
    idx = np.arange(views.n)
    sec = views.section()
    for kd in KINDS:
        c = views.counts[kd]
        on = c > 0
        fig.add_trace(
            go.Scatter3d(
                x=views.positions[on, 0], y=views.positions[on, 1], z=views.positions[on, 2], mode="markers",
                marker={"size": 2.6, "color": c[on], "colorscale": "Viridis", "cmin": 0, "showscale": kd == kind,
                        "colorbar": {"title": "orientations", "x": 0.0, "len": 0.7},
                        "opacity": CLOUD_OPACITY},  # the hand and the object show through
                customdata=idx[on], name=f"{LABELS[kd]} ({views.totals[kd]:,} poses)", visible=kd == kind,
                hovertemplate="x %{x:.2f}  y %{y:.2f}  z %{z:.2f}<br>%{marker.color} orientations<extra></extra>",
            ),
            row=1, col=1,
        )  # fmt: skip
    for kd in KINDS:
        c = views.counts[kd][sec]
        on = c > 0
        fig.add_trace(
            go.Scatter(
                x=views.positions[sec[on], 0], y=views.positions[sec[on], 2], mode="markers",
                marker={"size": 7, "symbol": "square", "color": c[on], "colorscale": "Viridis", "cmin": 0},
                customdata=sec[on], name=f"section, {LABELS[kd]}", visible=kd == kind, showlegend=False,
                hovertemplate="x %{x:.2f}  z %{y:.2f}<br>%{marker.color} orientations<extra></extra>",
            ),
            row=1, col=2,
        )  # fmt: skip
    hd = hand_data(views, k0)
    for i in range(3):
        d = hd[f"finger{i + 1}"]
        colour = FINGER_COLOURS[i]
        fig.add_trace(go.Scatter3d(**d, mode="lines+markers", line={"width": 7, "color": colour},
                                   marker={"size": 5, "color": colour}, name=f"finger {i + 1}",
                                   hoverinfo="skip"), row=1, col=1)  # fmt: skip
    b = views.bases[0] if views.n else np.zeros((3, 3))
    r = float(np.max(np.linalg.norm(b[:, :2], axis=1))) if views.n else 0.0
    t = np.linspace(0, 2 * math.pi, 61)
    fig.add_trace(go.Scatter3d(x=r * np.cos(t), y=r * np.sin(t), z=np.zeros_like(t), mode="lines",
                               line={"color": "gray", "width": 3}, name="palm", hoverinfo="skip"),
                  row=1, col=1)  # fmt: skip
    if views.object_radius is not None or views.object_surface is not None:
        if views.object_surface is not None:
            ti, tj, tk = views.object_surface[1].T
        else:
            _, _, _, ti, tj, tk = unit_sphere()
        fig.add_trace(go.Mesh3d(**hd["object"], i=ti, j=tj, k=tk, color="orange", opacity=0.35, name="object",
                                hoverinfo="skip", showlegend=True), row=1, col=1)  # fmt: skip
    else:
        fig.add_trace(go.Scatter3d(**hd["object"], mode="lines", line={"color": "orange", "width": 4},
                                   name="object (contacts)", hoverinfo="skip"), row=1, col=1)  # fmt: skip
    fig.add_trace(go.Scatter3d(**hd["forces"], mode="lines", line={"color": "black", "width": 5},
                               name="contact forces", hoverinfo="skip"), row=1, col=1)  # fmt: skip
    px, pz = section_marker(views, k0)
    fig.add_trace(go.Scatter(x=px, y=pz, mode="markers", marker={"size": 13, "color": "rgba(0,0,0,0)",
                             "line": {"color": "red", "width": 2}}, name="picked", showlegend=False,
                             hoverinfo="skip"), row=1, col=2)  # fmt: skip
    hold = views.holding is not None
    if hold:
        _holding_traces(fig, views, sec, idx)
    switched = list(range(6)) + (list(HOLDING_TRACES.values()) if hold else [])
    buttons = []
    for kd in KINDS:
        vis = [x == kd for x in KINDS] * 2 + [False] * (6 if hold else 0)
        scale = [x == kd for x in KINDS] + [False] * (9 if hold else 3)
        style = {"visible": vis, "marker.showscale": scale}
        buttons.append({"label": LABELS[kd], "method": "restyle", "args": [style, switched]})
    totals = "   ".join(f"{LABELS[kd]} {views.totals[kd]:,}" for kd in KINDS)
    if hold:
        h = views.holding
        kp = h["kp"]
        buttons.append({"label": f"held (kp {kp:g})", "method": "restyle",
                        "args": [{"visible": [False] * 6 + [True] * 6, "marker.showscale": [False] * 12},
                                 switched]})  # fmt: skip
        totals += (
            f"<br>stable {int(h['stable'].sum()):,}   held at kp = {kp:g} k2: {int(h['held'].sum()):,} poses"
            "   (the held view colours a position by its best orientation: stable, else held, else not)"
        )
    fig.update_layout(
        # Plotly reads its titles as markup: the caller's text (a hand's path) is escaped.
        title={"text": f"{html.escape(title, quote=False)}<br><sup>{totals}</sup>" if title else totals, "x": 0.01},
        # The title and counts on top; under the plots, the section's axis title, then the legend,
        # then the view buttons: nothing shares a row, at any width the explorer gives the figure.
        # Three title lines with the holding counts: a top margin they fit in, above the panels' titles.
        height=720, margin={"l": 10, "r": 10, "t": 125 if hold else 75, "b": 150},
        legend={"orientation": "h", "x": 0.0, "y": -0.1, "yanchor": "top"},
        updatemenus=[{"type": "buttons", "direction": "right", "x": 0.0, "xanchor": "left", "y": -0.2,
                      "yanchor": "top", "buttons": buttons, "active": KINDS.index(kind), "showactive": True}],
        scene={"aspectmode": "data", "xaxis_title": "x", "yaxis_title": "y", "zaxis_title": "z"},
        uirevision="keep",
    )  # fmt: skip
    fig.update_xaxes(title_text="x (finger lengths)", row=1, col=2, scaleanchor="y", scaleratio=1)
    fig.update_yaxes(title_text="z (finger lengths)", row=1, col=2)
    return fig


def _holding_traces(fig, views: WorkspaceViews, sec: np.ndarray, idx: np.ndarray) -> None:
    """The holding classes (:data:`HOLDING`) of every under-actuated position, cloud and
    section, hidden until their button is pressed; the counts and the margin on hover."""
    import plotly.graph_objects as go

    h = views.holding
    kp = h["kp"]
    cls = np.where(h["stable"] > 0, 0, np.where(h["held"] > 0, 1, 2))
    on = h["under"] > 0
    margin = np.where(np.isnan(h["margin"]), -1.0, h["margin"])
    # Plain lists, not Plotly's typed arrays: the page's click handler reads a row's first entry.
    custom = np.stack([idx, h["stable"], h["held"], h["under"], np.round(margin, 4)], axis=1).astype(object)
    hover = ("%{customdata[1]} stable, %{customdata[2]} held at kp " + f"{kp:g}" +
             " k2, of %{customdata[3]} under-actuated orientations")  # fmt: skip
    if h.get("margins", True):
        hover += "<br>median force margin of the held %{customdata[4]:.3g} k2/L (-1: none held)"
    hover += "<extra></extra>"
    for c, (_, label, colour) in enumerate(HOLDING):
        k = np.flatnonzero(on & (cls == c))
        fig.add_trace(go.Scatter3d(x=views.positions[k, 0], y=views.positions[k, 1], z=views.positions[k, 2],
                                   mode="markers", marker={"size": 2.6, "color": colour, "opacity": CLOUD_OPACITY},
                                   customdata=custom[k].tolist(),
                                   name=f"{label} ({len(k):,} positions)", visible=False,
                                   hovertemplate="x %{x:.2f}  y %{y:.2f}  z %{z:.2f}<br>" + hover),
                      row=1, col=1)  # fmt: skip
    for c, (_, label, colour) in enumerate(HOLDING):
        k = sec[on[sec] & (cls[sec] == c)]
        fig.add_trace(go.Scatter(x=views.positions[k, 0], y=views.positions[k, 2], mode="markers",
                                 marker={"size": 7, "symbol": "square", "color": colour}, customdata=custom[k].tolist(),
                                 name=f"section, {label}", visible=False, showlegend=False,
                                 hovertemplate="x %{x:.2f}  z %{y:.2f}<br>" + hover),
                      row=1, col=2)  # fmt: skip


def torque_figure(views: WorkspaceViews):
    """Histogram of the largest motor torque over the under-actuated workspace (Figure 9's measure)."""
    import plotly.graph_objects as go

    t = views.torque
    fig = go.Figure(go.Histogram(x=t, nbinsx=60, marker={"color": "#1f77b4"}, name="poses"))
    med = float(np.median(t)) if len(t) else float("nan")
    fig.update_layout(
        title=f"largest motor torque over the under-actuated workspace: median {med:.3g}, max "
        f"{(float(t.max()) if len(t) else float('nan')):.3g} N m ({len(t):,} poses)",
        title_x=0.01, title_font_size=13, xaxis_title="largest |motor torque| (N m)", yaxis_title="poses",
        height=300, margin={"l": 50, "r": 10, "t": 60, "b": 40},
    )  # fmt: skip
    return fig


def result_figure(result, kp: float | None = None):
    """:meth:`handsynth.engines.result.WorkspaceResult.figure`: the
    browser views of ``result`` (with ``kp``, what servos of that stiffness hold)."""
    from .._extras import require
    from .views import workspace_views

    require("WorkspaceResult.figure", "viz", "plotly")
    views = workspace_views(result, result.design, result.params, result.options, kp=kp)
    return workspace_figure(views)
