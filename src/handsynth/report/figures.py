"""Figures of the paper, drawn from sweep tables (pandas DataFrames) and workspace results.

Every figure is written twice, as PNG (150 dpi) and PDF, atomically. Sizes use one colour
map (``viridis``) throughout; axes carry the paper's symbols.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..design import HandDesign
from ..engines.result import WorkspaceResult
from ..io import atomic_path
from ..model.kinematics import contact_offsets, finger_bases

__all__ = [
    "save",
    "contour_panels",
    "polygon_figure",
    "stiffness_figure",
    "discretization_figure",
    "indices_figure",
    "draw_hand",
    "SYMBOLS",
]

CMAP = "viridis"
SYMBOLS = {
    "pr": "$P_r$",
    "l": "$l$",
    "or": "$O_r$",
    "alpha": r"$\alpha$ (rad)",
    "beta": r"$\beta$ (rad)",
    "kr": "$K_r$",
    "tr": "$T_r$",
    "fa_centroid_x": "$x_c$",
    "fa_centroid_z": "$z_c$",
    "ua_centroid_x": "$x_c$",
    "ua_centroid_z": "$z_c$",
    "fully_actuated": "fully actuated size (poses)",
    "under_actuated": "under-actuated size (poses)",
}
MEANINGS = {
    "pr": "palm diameter", "l": "proximal link", "or": "object diameter", "alpha": "finger bases' angle",
    "beta": "contacts' angle", "kr": "stiffness ratio", "tr": "transmission ratio",
}  # fmt: skip
"""What each parameter is, for axis labels (lengths in finger lengths)."""
FEW_SAMPLES = 5
"""A contour panel with fewer values than this along an axis shows its samples as cells (no
interpolation between them)."""


def axis_label(name: str) -> str:
    """``$P_r$, palm diameter (finger lengths)``: the symbol, what it is, its unit."""
    unit = "" if name in ("kr", "tr", "alpha", "beta") else " (finger lengths)" if name in ("pr", "l", "or") else ""
    meaning = MEANINGS.get(name)
    return f"{SYMBOLS.get(name, name)}, {meaning}{unit}" if meaning else SYMBOLS.get(name, name)


def _figure(width: float, height: float):
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), dpi=150, layout="constrained")


def save(fig, stem: Path) -> list[Path]:
    """Write ``stem.png`` and ``stem.pdf`` atomically; returns both paths."""
    out = []
    for fmt in ("png", "pdf"):
        path = stem.with_suffix(f".{fmt}")
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=fmt)
        out.append(path)
    return out


def contour_panels(
    df: pd.DataFrame,
    x: str,
    y: str,
    value: str,
    *,
    cols: str | None = None,
    rows: str | None = None,
    reduce: str = "max",
    title: str = "",
    vmax: float | None = None,
):
    """A grid of filled contour plots of ``value`` over ``(x, y)``, one panel per
    ``(rows, cols)`` value; ``value`` is reduced with ``reduce`` over the other columns.

    The samples are marked (dots); a panel with fewer than :data:`FEW_SAMPLES` values along
    an axis shows them as cells, one colour each, rather than interpolating between them.
    Without ``title``, one says what is drawn and how it was reduced."""
    col_vals = sorted(df[cols].unique()) if cols else [None]
    row_vals = sorted(df[rows].unique()) if rows else [None]
    fig = _figure(1.9 * len(col_vals) + 1.2, 1.7 * len(row_vals) + 0.8)
    axs = fig.subplots(len(row_vals), len(col_vals), squeeze=False, sharex=True, sharey=True)
    vmax = float(df[value].max()) if vmax is None else vmax
    vmin = min(float(df[value].min()), vmax - 1.0)
    levels = np.linspace(vmin, max(vmax, vmin + 1.0), 11)
    mappable = None
    for i, rv in enumerate(row_vals):
        for j, cv in enumerate(col_vals):
            ax = axs[i][j]
            sel = df
            if cols:
                sel = sel[sel[cols] == cv]
            if rows:
                sel = sel[sel[rows] == rv]
            grid = sel.groupby([y, x])[value].agg(reduce).unstack(x)
            if min(grid.shape) >= 2 and min(grid.shape) < FEW_SAMPLES:
                mappable = ax.pcolormesh(grid.columns, grid.index, grid.values, cmap=CMAP, vmin=vmin, vmax=vmax,
                                         shading="nearest")  # fmt: skip
                for yi, yv in enumerate(grid.index):
                    for xi, xv in enumerate(grid.columns):
                        v = grid.values[yi, xi]
                        if np.isfinite(v):
                            ax.text(xv, yv, f"{v:,.0f}", ha="center", va="center", fontsize=5, color="w")
            elif grid.shape[0] >= 2 and grid.shape[1] >= 2:
                mappable = ax.contourf(grid.columns, grid.index, grid.values, levels=levels, cmap=CMAP, extend="max")
                gx, gy = np.meshgrid(grid.columns.values, grid.index.values)
                ax.plot(gx.ravel(), gy.ravel(), "k.", ms=1.5, alpha=0.6)
            elif len(grid):
                mappable = ax.scatter(
                    np.repeat(grid.columns.values[None], len(grid), 0), np.repeat(grid.index.values[:, None],
                    grid.shape[1], 1), c=grid.values, cmap=CMAP, vmin=vmin, vmax=vmax,
                )  # fmt: skip
            label = []
            if cols:
                label.append(f"{SYMBOLS.get(cols, cols)} = {cv:.3g}")
            if rows:
                label.append(f"{SYMBOLS.get(rows, rows)} = {rv:.3g}")
            ax.set_title(", ".join(label), fontsize=7)
            ax.tick_params(labelsize=6)
            if i == len(row_vals) - 1:
                ax.set_xlabel(axis_label(x), fontsize=7)
            if j == 0:
                ax.set_ylabel(axis_label(y), fontsize=7)
    if mappable is not None:
        cb = fig.colorbar(mappable, ax=axs, shrink=0.8)
        cb.set_label(SYMBOLS.get(value, value), fontsize=7)
        cb.ax.tick_params(labelsize=6)
    if not title:
        others = [c for c in ("pr", "l", "or", "alpha", "beta", "kr", "tr") if c in df and c not in (x, y, cols, rows)
                  and df[c].nunique() > 1]  # fmt: skip
        how = f", the {reduce} over {', '.join(SYMBOLS.get(c, c) for c in others)}" if others else ""
        title = f"{SYMBOLS.get(value, value)} over {SYMBOLS.get(x, x)} and {SYMBOLS.get(y, y)}{how}"
    import textwrap

    fig.suptitle(textwrap.fill(title, max(30, int(13 * fig.get_figwidth()))), fontsize=8)
    return fig


def _polygons(ax, df: pd.DataFrame, axes: list[str], value: str, ranges: dict[str, tuple[float, float]]) -> object:
    """Draw one closed polygon per row over radial parameter axes, coloured by ``value``
    (0-100): the larger, the thicker and the more opaque, drawn last; the best in black.
    Axes on which every row has the same value are left out (they would be spokes of one
    value)."""
    from matplotlib.collections import LineCollection

    axes = [a for a in axes if ranges[a][1] > ranges[a][0]]
    n = len(axes)
    ang = np.pi / 2 - 2 * np.pi * np.arange(n) / n
    df = df.sort_values(value)
    radii = []
    for a in axes:
        lo, hi = ranges[a]
        radii.append(0.15 + 0.85 * ((df[a].to_numpy() - lo) / (hi - lo) if hi > lo else np.full(len(df), 0.5)))
    r = np.stack(radii, axis=1)
    pts = np.stack([r * np.cos(ang), r * np.sin(ang)], axis=-1)
    pts = np.concatenate([pts, pts[:, :1]], axis=1)
    v = df[value].to_numpy()
    lc = LineCollection(pts, array=v, cmap=CMAP, linewidths=0.3 + 1.5 * (v / 100.0) ** 4, alpha=0.8)
    lc.set_clim(0, 100)
    ax.add_collection(lc)
    if len(pts):
        ax.plot(pts[-1, :, 0], pts[-1, :, 1], color="k", lw=1.6, label="the largest")
    for a, t in zip(axes, ang, strict=True):
        ax.plot([0, 1.05 * math.cos(t)], [0, 1.05 * math.sin(t)], color="0.6", lw=0.5)
        lo, hi = ranges[a]
        ax.text(1.17 * math.cos(t), 1.17 * math.sin(t), f"{SYMBOLS.get(a, a)}\n{lo:.2g}–{hi:.2g}",
                ha="center", va="center", fontsize=6)  # fmt: skip
    ax.set_xlim(-1.35, 1.35)
    ax.set_ylim(-1.35, 1.35)
    ax.set_aspect("equal")
    ax.axis("off")
    return lc


def polygon_figure(df: pd.DataFrame, *, split: str | None = None, title: str = ""):
    """Figures 7 and 8: a polygon per design over ``Pr, l, Or, Kr, Tr`` and the workspace
    centroid ``x, z``, coloured by under-actuated size / largest x 100 (per ``split`` value
    when given, with a drawing of the best hand under each panel)."""
    axes = ["pr", "l", "or", "kr", "tr", "ua_centroid_x", "ua_centroid_z"]
    df = df.dropna(subset=["ua_centroid_x", "ua_centroid_z"])
    ranges = {a: (float(df[a].min()), float(df[a].max())) for a in axes}
    fixed = [f"{SYMBOLS.get(a, a)} {lo:g}" for a, (lo, hi) in ranges.items() if hi <= lo]
    if fixed and not title:
        title = "fixed: " + ", ".join(fixed)
    elif fixed:
        title += " (fixed: " + ", ".join(fixed) + ")"
    groups = [(None, df)] if split is None else list(df.groupby(split))
    fig = _figure(2.6 * len(groups) + 0.8, 5.2 if split else 3.6)
    overall = float(df["under_actuated"].max()) or 1.0
    if split:
        axs = fig.subplots(2, len(groups), squeeze=False, height_ratios=[2.2, 1])
    else:
        axs = fig.subplots(1, 1, squeeze=False)
    lc = None
    for j, (key, g) in enumerate(groups):
        g = g.assign(size=100.0 * g["under_actuated"] / (float(g["under_actuated"].max()) or 1.0))
        lc = _polygons(axs[0][j], g, axes, "size", ranges)
        if split:
            best = g.loc[g["under_actuated"].idxmax()]
            axs[0][j].set_title(
                f"{SYMBOLS.get(split, split)} = {key:.3g}: max {100 * best.under_actuated / overall:.0f} % of overall",
                fontsize=7,
            )
            design = HandDesign(Pr=best["pr"], l=best["l"], Or=best["or"], alpha=best["alpha"], beta=best["beta"])
            draw_hand(axs[1][j], design)
            axs[1][j].set_title(f"best: $P_r$ {best.pr:g}, $l$ {best.l:g}, $K_r$ {best.kr:g}, $T_r$ {best.tr:g}",
                                fontsize=6)  # fmt: skip
    cb = fig.colorbar(lc, ax=axs, shrink=0.6)
    cb.set_label("under-actuated size, % of the largest" + (" (per panel)" if split else ""), fontsize=7)
    if title:
        fig.suptitle(title, fontsize=8)
    return fig


def draw_hand(ax, design: HandDesign) -> None:
    """Top view of a hand: palm, finger bases, object and contacts (level, centred object)."""
    from matplotlib.patches import Circle

    ax.add_patch(Circle((0, 0), design.rp, fc="0.9", ec="0.3", lw=0.8))
    ax.add_patch(Circle((0, 0), design.ro, fc="none", ec="tab:red", lw=0.8))
    a, c = finger_bases(design), contact_offsets(design)
    for i in range(3):
        ax.plot([a[i, 0], c[i, 0]], [a[i, 1], c[i, 1]], color="k", lw=1.2)
    ax.plot(a[:, 0], a[:, 1], "ko", ms=3)
    ax.plot(c[:, 0], c[:, 1], "o", color="tab:red", ms=3)
    r = max(design.rp, design.ro) * 1.15
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_aspect("equal")
    ax.axis("off")


def stiffness_figure(df: pd.DataFrame):
    """Figure 9: under-actuated size and median motor torque against ``Kr``."""
    df = df.sort_values("kr")
    fig = _figure(3.6, 2.6)
    ax = fig.subplots()
    ax.plot(df["kr"], df["under_actuated"], "o-", color="tab:blue", ms=3, label="under-actuated")
    ax.plot(df["kr"], df["fully_actuated"], "--", color="k", lw=0.8, label="fully actuated")
    ax.set_xlabel("stiffness ratio $K_r$")
    ax.set_ylabel("workspace size (poses)")
    ax2 = ax.twinx()
    ax2.plot(df["kr"], df["torque_median"], "s-", color="tab:orange", ms=3, label="median motor torque")
    ax2.set_ylabel("median motor torque $|{}^a\\tau|$ (N m for $k_2$ = 0.5)", fontsize=7)
    lines = ax.get_lines() + ax2.get_lines()
    ax.legend(lines, [ln.get_label() for ln in lines], fontsize=6, loc="center left")
    return fig


def discretization_figure(stats: pd.DataFrame):
    """Figure 5: mean and max difference of normalized sizes against the finest grid."""
    fig = _figure(3.6, 2.4)
    ax = fig.subplots()
    x = np.arange(len(stats))
    ax.bar(x - 0.2, stats["mean_diff"], 0.4, label="mean", color="tab:blue")
    ax.bar(x + 0.2, stats["max_diff"], 0.4, label="max", color="tab:orange")
    ax.set_xticks(x, [f"{g}\n{p:,}" for g, p in zip(stats["grid"], stats["poses"], strict=True)], fontsize=6)
    ax.set_ylabel("|normalized size − finest grid's|")
    ax.legend(fontsize=6)
    return fig


def indices_figure(result: WorkspaceResult):
    """Figure 13: position workspace, fully actuated in black, under-actuated coloured by the
    minimum ``det J_a`` (left) and the median ``kappa(J^T)`` (right) over its orientations."""
    grid = result.grid
    n_o = grid.n_orientations
    fa_pos = np.unique(result.pose_indices("fully_actuated") // n_o)
    ua = result.under
    ua_pos = result.kinematics.pose_index[ua] // n_o
    det = pd.Series(np.abs(result.det_Ja[ua])).groupby(ua_pos).min()
    kappa = pd.Series(result.kinematics.kappa[ua]).groupby(ua_pos).median()
    fig = _figure(7.0, 3.4)
    pos = grid.positions
    from matplotlib.colors import LogNorm

    panels = ((det, r"min $|\det J_a|$", None), (kappa, r"median $\kappa(J^T)$ (log scale)", LogNorm()))
    for k, (series, label, norm) in enumerate(panels):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        only = np.setdiff1d(fa_pos, series.index.values)
        ax.scatter(*pos[only].T, s=1, c="k", depthshade=False)
        sc = ax.scatter(*pos[series.index.values].T, s=4, c=series.values, cmap=CMAP, norm=norm, depthshade=False)
        cb = fig.colorbar(sc, ax=ax, shrink=0.6, pad=0.1)
        cb.set_label(label, fontsize=7)
        ax.set_xlabel("$x$", fontsize=7)
        ax.set_ylabel("$y$", fontsize=7)
        ax.set_zlabel("$z$", fontsize=7)
        ax.tick_params(labelsize=5)
    return fig


def joint_axes_figure(theta: tuple[float, float, float] = (0.6, 0.5, 0.9)):
    """The frames of a general finger (docs/model.md, "General hands"): one panel per named
    joint-1 axis (``vertical``, ``abduction``), the finger at zero (grey) and at ``theta``.

    Draws the joint-1 axis ``k``, the flexion axis at zero ``w0`` and turned ``w``, and the
    flexion plane's ``e_u``, ``e_z``, all through the base.
    """
    from ..hands.hand import Finger, Hand
    from ..model.kinematics import finger_axes, forward_kinematics

    fig = _figure(10, 4.8)
    for col, axis in enumerate(("vertical", "abduction")):
        ax = fig.add_subplot(1, 2, col + 1, projection="3d")
        f = Finger(gamma=math.pi, radius=0.6, l=0.5, d=0.5, psi=axis)
        hand = Hand(fingers=(f, f, f), contacts=[[0.1, 0.0, 0.0]] * 3)
        a = hand.bases[0]
        for q, style in ((np.zeros(3), dict(color="0.7", lw=2)), (np.array(theta), dict(color="k", lw=3))):
            b, c = forward_kinematics(hand, 0, q[None])
            pts = np.array([a, b[0], c[0]])
            ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], marker="o", **style)
        e_u, e_z, w = (v[0] for v in finger_axes(hand, 0, np.array([theta[0]])))
        arrows = [(f.w0, "tab:cyan", "w0", 0.45), (w, "tab:blue", "w (flexion)", 0.45), (e_u, "tab:green", "e_u", 0.45),
                  (e_z, "tab:olive", "e_z", 0.45), (f.k, "tab:red", "k (joint 1), longer", 0.8)]  # fmt: skip
        for vec, colour, label, length in arrows:
            ax.quiver(*a, *(length * vec), color=colour, arrow_length_ratio=0.12, lw=2.5 if colour == "tab:red" else 2,
                      label=label)  # fmt: skip
        ax.set_title(f"{axis} axis (psi = {f.psi:.3g} rad), theta = {tuple(round(t, 2) for t in theta)}")
        ax.set_xlabel("x (toward the palm centre)")
        ax.set_ylabel("y")
        ax.set_zlabel("z (palm normal)")
        ax.set_xlim(a[0] - 0.6, a[0] + 0.9)
        ax.set_ylim(-0.75, 0.75)
        ax.set_zlim(0.0, 1.2)
        ax.view_init(elev=20, azim=-60)
        if col == 0:
            ax.legend(loc="upper left", fontsize=8)
    return fig
