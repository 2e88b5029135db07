"""How much of the workspace can be held (issue 20): for every published design and every
preset, the under-actuated workspace beside the part of it that is stable under force
control and the part held by servos of three stiffnesses, the critical servo stiffness
``kp*`` (median, and the ``kp`` that holds half and 90 % of it), the median disturbance
margins at one stiffness, and the ``held(kp)`` curves (docs/model.md "Stability").
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..design import ManipulationParams, ModelOptions
from ..engines import workspace
from ..grid import PoseGrid
from ..hands.handfile import load_hand, presets
from ..model.stability import held_curve
from .paper import paper_cases

__all__ = ["HELD_KP", "MARGIN_KP", "CURVE", "holding_table", "holding_figure", "design_cases"]

HELD_KP = (50.0, 100.0, 200.0)
"""Servo stiffnesses (units of ``k2``) of the table's ``held`` columns."""
MARGIN_KP = 200.0
"""The servo stiffness the table's margins are for."""
CURVE = tuple(float(x) for x in np.geomspace(5.0, 2000.0, 40))
"""Servo stiffnesses of the ``held(kp)`` curves."""


def design_cases() -> list[tuple[str, object, ManipulationParams, ModelOptions]]:
    """``(label, hand, params, options)``: the 15 published designs at their published
    ``(Kr, Tr)``, then every shipped preset (its own limits) at its hand file's ``[manipulation]``
    (else the paper's defaults, as ``handsynth compare`` runs it), but the ``-coupled`` ones (their
    static workspace is their free-joint-1 preset's)."""
    out = [(f"paper {c.label}", c.design, c.params, ModelOptions()) for c in paper_cases()]
    for name in sorted(presets(variants=False)):
        hf = load_hand(name)
        if hf.coupled:  # the same static workspace as its free-joint-1 preset (report/reach.py has them)
            continue
        options = ModelOptions(limits=hf.limits) if hf.limits is not None else ModelOptions()
        out.append((f"preset {name}", hf.hand, hf.params(), options))
    return out


def holding_table(grid: PoseGrid, cases=None, progress=None) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
    """One row per design and its ``held(kp)`` curve over :data:`CURVE`.

    Returns
    -------
    table : pandas.DataFrame
        ``design, kr, tr, under_actuated, stable, held_kp50, held_kp100, held_kp200,
        kp_star_median, kp_for_50, kp_for_90, force_margin_median, moment_margin_median``
        (margins at :data:`MARGIN_KP`, over every under-actuated pose, 0 where not held).
    curves : dict
        Label -> held share of the under-actuated workspace at each ``CURVE`` stiffness.
    """
    rows, curves = [], {}
    cases = design_cases() if cases is None else cases
    for n, (label, hand, params, options) in enumerate(cases):
        res = workspace(hand, params, grid, options, engine="fast", detail=False)
        s = res.stability(MARGIN_KP)
        k = s.kp_star[s.equilibrium]
        ua = res.under_actuated
        row = {"design": label, "kr": params.Kr, "tr": params.Tr, "under_actuated": ua, "stable": int(s.stable.sum())}
        for kp, held in zip(HELD_KP, held_curve(k, np.array(HELD_KP)), strict=True):
            row[f"held_kp{kp:g}"] = int(held)
        if len(k):
            row.update(kp_star_median=float(np.median(k)), kp_for_50=float(np.quantile(k, 0.5, method="higher")),
                       kp_for_90=float(np.quantile(k, 0.9, method="higher")),
                       force_margin_median=float(np.median(s.force_margin_servo[s.equilibrium])),
                       moment_margin_median=float(np.median(s.moment_margin_servo[s.equilibrium])))  # fmt: skip
        rows.append(row)
        curves[label] = held_curve(k, np.array(CURVE)) / max(ua, 1)
        if progress is not None:
            progress(n + 1, len(cases))
    return pd.DataFrame(rows), curves


def holding_figure(curves: dict[str, np.ndarray], table: pd.DataFrame):
    """The ``held(kp)`` curves: the share of each design's under-actuated workspace held by
    servos of stiffness ``kp`` (log axis); published designs grey (§5.4's and eq. 15's
    black), presets coloured; the title counts the poses stable under force control."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 4.4), constrained_layout=True)
    for label, share in curves.items():
        if label.startswith("paper"):
            style = {"paper symmetric": "--", "paper table3[7]": "-"}.get(label)  # §5.4 and eq. 15
            ax.plot(CURVE, 100 * share, color="k" if style else "0.7", lw=1.6 if style else 0.8, ls=style or "-",
                    label=label if style else None)  # fmt: skip
        else:
            ax.plot(CURVE, 100 * share, lw=1.4, label=label)
    ax.set_xscale("log")
    ax.set_xlabel("servo stiffness kp on each tendon and joint 1 (units of k2)")
    ax.set_ylabel("under-actuated workspace held (%)")
    ax.set_ylim(0, 100)
    ax.grid(True, which="both", lw=0.3)
    stable, ua = int(table["stable"].sum()), int(table["under_actuated"].sum())
    ax.set_title(f"held(kp); stable under force control (kp = 0): {stable:,} of {ua:,} poses, all designs")
    ax.legend(fontsize=7, loc="lower right")
    return fig
