"""The position workspace of one hand, drawn like the paper's Figure 13."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from ..design import HandDesign
from ..io import atomic_path

if TYPE_CHECKING:  # WorkspaceResult.plot draws with this module: no import back at run time
    from ..engines.result import WorkspaceResult

__all__ = ["plot_position_workspace", "position_workspace_figure"]


def plot_position_workspace(result: WorkspaceResult, path: str | os.PathLike[str]) -> None:
    """Write :func:`position_workspace_figure` to ``path`` (PNG or PDF, by suffix)."""
    fig = position_workspace_figure(result)
    suffix = os.fspath(path).rsplit(".", 1)[-1].lower()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=suffix)


def position_workspace_figure(result: WorkspaceResult):
    """A 3-D picture of the position workspace (a matplotlib ``Figure``).

    Positions reached by the fully actuated hand are small black dots; positions reached
    by the under-actuated hand are coloured by how many orientations it reaches there (the
    colour scale runs to the largest such count); the palm is drawn as its circle through the
    finger bases.
    """
    from matplotlib.figure import Figure  # heavy: import only when drawing

    from ..model.kinematics import as_hand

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
            vmax=max(int(ua_n.max()), 2),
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
    bases = as_hand(d).bases
    palm = float(np.max(np.linalg.norm(bases[:, :2], axis=1)))
    t = np.linspace(0, 2 * np.pi, 121)
    ax.plot(palm * np.cos(t), palm * np.sin(t), 0 * t, color="0.45", lw=1.2, label="palm (finger bases' circle)")
    ax.scatter(*bases.T, s=18, c="0.3", marker="s", depthshade=False)
    r = max(result.grid.radius, palm) * 1.05
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_zlim(0.0, result.grid.z_hi)  # from the palm plane up
    ax.legend(loc="upper left", fontsize=7, markerscale=2)
    return fig


def plot_result(result: WorkspaceResult, path=None):
    """:meth:`handsynth.engines.result.WorkspaceResult.plot`: the figure,
    written to ``path`` (.png, .pdf) when given."""
    if path is not None:
        from ..io import check_output_file

        check_output_file(path, "path", (".png", ".pdf"))
        plot_position_workspace(result, path)
    return position_workspace_figure(result)
