"""The position workspace of one hand, drawn like the paper's Figure 13."""

from __future__ import annotations

import os

import numpy as np

from ..design import HandDesign
from ..engines.result import WorkspaceResult
from ..io import atomic_path

__all__ = ["plot_position_workspace"]


def plot_position_workspace(result: WorkspaceResult, path: str | os.PathLike[str]) -> None:
    """Write a 3-D picture of the position workspace to ``path`` (PNG or PDF, by suffix).

    Positions reached by the fully actuated hand are small black dots; positions reached
    by the under-actuated hand are coloured by how many orientations it reaches there.
    """
    from matplotlib.figure import Figure  # heavy: import only when drawing

    pos = result.grid.positions
    fa_idx, _ = result.positions_count("fully_actuated")
    ua_idx, ua_n = result.positions_count("under_actuated")
    fig = Figure(figsize=(6.4, 5.2), dpi=150, layout="constrained")
    ax = fig.add_subplot(projection="3d")
    only_fa = np.setdiff1d(fa_idx, ua_idx)
    ax.scatter(*pos[only_fa].T, s=2, c="k", depthshade=False, label="fully actuated only")
    if len(ua_idx):
        sc = ax.scatter(
            *pos[ua_idx].T,
            s=6,
            c=ua_n,
            cmap="viridis",
            vmin=1,
            vmax=result.grid.n_orientations,
            depthshade=False,
            label="under-actuated",
        )
        fig.colorbar(sc, ax=ax, shrink=0.7, pad=0.08, label="under-actuated orientations per position")
    d, m = result.design, result.params
    hand = (
        f"$P_r$={d.Pr:g}, $l$={d.l:g}, $O_r$={d.Or:g}, $\\alpha$={d.alpha:.3g}, $\\beta$={d.beta:.3g}"
        if isinstance(d, HandDesign)
        else f"hand {d.name!r}"
    )
    ax.set_title(
        f"Position workspace: {hand}, $K_r$={m.Kr:g}, $T_r$={m.Tr:g}\n"
        f"FA {result.fully_actuated:,} poses, UA {result.under_actuated:,} poses",
        fontsize=9,
    )
    ax.set_xlabel("$x$ / finger length")
    ax.set_ylabel("$y$ / finger length")
    ax.set_zlabel("$z$ / finger length")
    r = result.grid.radius
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_zlim(result.grid.z_lo, result.grid.z_hi)
    ax.legend(loc="upper left", fontsize=7, markerscale=2)
    suffix = os.fspath(path).rsplit(".", 1)[-1].lower()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=suffix)
