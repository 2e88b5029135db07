"""What round fingertips change (issue 29, item 7): the published designs' and the presets'
workspaces with pads of a few radii (docs/model.md "Pads"), and whether §6's ranking survives.

The kinematic and under-actuated counts at the grasp's contact points, and the poses held by
servos of ``HELD_KP`` with the pads rolling (docs/model.md M9); then the rotation reached from
the central grasp (``reachable``'s continuation samples, M8's rolling paths) for the optimum and
the presets.
"""

from __future__ import annotations

import pandas as pd

from ..design import ParameterError
from ..engines import workspace
from ..grid import PoseGrid
from ..model.kinematics import as_hand
from .holding import design_cases
from .reach import REACH_KP

__all__ = ["PAD_RADII", "HELD_KP", "pads_table", "pads_verdict", "pads_reach_table", "pads_reach_verdict", "REACH_RAYS"]

PAD_RADII = (0.0, 0.02, 0.05)
"""The pad radii of the section (finger lengths): the point contact, and pads of 2 and 5 % of a
finger (the Model O's pads are 4.5 mm on a 110 mm finger: 0.04)."""


HELD_KP = REACH_KP
"""The servo stiffness (units of ``k2``) of the held columns: the reach table's."""
REACH_RAYS = (64, 3)
"""Continuation runs and rounds of the reached rotation (``reachable``'s defaults for samples)."""


def pads_table(grid: PoseGrid, radii: tuple[float, ...] = PAD_RADII, kp: float = HELD_KP) -> pd.DataFrame:
    """One row per published design (Tables 3 and 5, §5.4) at its published ``(Kr, Tr)``, then
    per shipped preset (its own limits, its file's Kr and Tr; :func:`.holding.design_cases`): the
    kinematic and under-actuated counts with pads of each radius on every finger, the poses held
    by servos of ``kp`` (the rolling stability, M9), and the design's rank among Table 3's by
    its under-actuated count.

    Returns
    -------
    pandas.DataFrame
        ``design, kr, tr``, then ``kinematic r=R``, ``under r=R``, ``held r=R`` (empty where the
        rolling model refuses the hand: contacts off one sphere) and ``rank r=R`` (Table 3's rows
        only, "-" elsewhere; 1 the largest) for each radius.
    """
    rows = []
    for label, design, params, options in design_cases():
        if label.startswith("preset paper-"):  # the published designs again
            continue
        hand = as_hand(design)
        row = {"design": label.removeprefix("paper "), "kr": params.Kr, "tr": params.Tr}
        for r in radii:
            res = workspace(hand.with_pads(r), params, grid, options, detail=False)
            row[f"kinematic r={r:g}"], row[f"under r={r:g}"] = res.kinematic, res.under_actuated
            try:
                row[f"held r={r:g}"] = int(res.stability().held(kp).sum())
            except ParameterError:  # rolling needs the contacts on one sphere (a preset's rounded ones)
                row[f"held r={r:g}"] = None
        rows.append(row)
    df = pd.DataFrame(rows)
    for r in radii:
        df[f"held r={r:g}"] = df[f"held r={r:g}"].astype("Int64")
    t3 = df.design.str.startswith("table3")
    for r in radii:  # Table 3's rows only (its designs are the ones §6 ranks); the others "-"
        ranks = df.loc[t3, f"under r={r:g}"].rank(ascending=False, method="min").astype(int)
        df[f"rank r={r:g}"] = [str(ranks[k]) if k in ranks.index else "-" for k in df.index]
    return df


def pads_verdict(table: pd.DataFrame, radii: tuple[float, ...] = PAD_RADII) -> str:
    """A paragraph: Table 3's best design at each radius, and the rank correlation (Spearman)
    of Table 3's under-actuated counts with the point contact's."""
    t3 = table[table.design.str.startswith("table3")].set_index("design")
    base = f"under r={radii[0]:g}"
    parts = []
    for r in radii[1:]:
        col = f"under r={r:g}"
        rho = t3[base].rank().corr(t3[col].rank())
        best = t3[col].idxmax()
        parts.append(f"at r = {r:g} L the best is {best} ({int(t3.loc[best, col]):,} under-actuated poses; its "
                     f"point-contact count {int(t3.loc[best, base]):,}), rank correlation {rho:.2f}")  # fmt: skip
    best0 = t3[base].idxmax()
    same = all(t3[f"under r={r:g}"].idxmax() == best0 for r in radii[1:])
    return (
        f"With point contacts Table 3's best under-actuated design is {best0}; " + "; ".join(parts) + ". "
        + ("§6's best survives the pads." if same else "§6's best does not survive the largest pads: the order of "
           "the top designs changes, while the rest of the ranking mostly holds.")
        + " Pads push the fingertips out by r along the contact normals, as an object 2r larger would (docs/model.md "
        "P1)."
    )  # fmt: skip


def pads_reach_table(grid: PoseGrid, radii: tuple[float, ...] = PAD_RADII, kp: float = HELD_KP,
                     rays: tuple[int, int] = REACH_RAYS) -> pd.DataFrame:  # fmt: skip
    """The rotation reached with pads: for Table 3's best design (the optimum, eq. 15) and every
    shipped preset (not the coupled ones; their file's Kr, Tr and limits), the largest tilt and the
    spin range (deg) of the poses reached from the central grasp, sampled by ``rays = (runs,
    rounds)`` continuation runs with servos of ``kp``, the pads rolling (M8). The point contact
    (r = 0) is sampled the same way (``method="continuation"``), so the columns compare like with
    like; every value is a lower bound of the reachable set's.

    Returns
    -------
    pandas.DataFrame
        ``design, kr, tr``, then ``samples r=R``, ``tilt r=R`` and ``spin r=R`` for each radius
        (empty where no held upright grasp starts it, or the rolling model refuses the hand).
    """
    from ..manipulate import reachable

    runs, rounds = rays
    rows = []
    cases = [c for c in design_cases() if c[0] == "paper table3[7]" or
             (c[0].startswith("preset ") and not c[0].startswith("preset paper-"))]  # fmt: skip
    for label, design, params, options in cases:
        hand = as_hand(design)
        row = {"design": label.removeprefix("paper "), "kr": params.Kr, "tr": params.Tr}
        for r in radii:
            try:
                got = reachable(hand.with_pads(r), params=params, options=options, kp=kp, grid=grid, rays=runs,
                                generations=rounds, method="continuation")  # fmt: skip
            except ParameterError:  # no held upright pose to start from, or contacts off one sphere
                got = None
            rng = got.ranges() if got is not None else {}
            row[f"samples r={r:g}"] = got.n if got is not None else None
            row[f"tilt r={r:g}"] = rng["tilt"][1] if rng else None
            row[f"spin r={r:g}"] = rng["spin"][1] - rng["spin"][0] if rng else None
        rows.append(row)
    df = pd.DataFrame(rows)
    for r in radii:
        df[f"samples r={r:g}"] = df[f"samples r={r:g}"].astype("Int64")
    return df


def pads_reach_verdict(table: pd.DataFrame, radii: tuple[float, ...] = PAD_RADII) -> str:
    """A sentence per design of :func:`pads_reach_table`: the tilt and spin reached with the point
    contact and with the largest pads."""
    a, b = radii[0], radii[-1]
    parts, grows = [], 0
    for _, row in table.iterrows():
        if pd.isna(row[f"tilt r={a:g}"]) or pd.isna(row[f"tilt r={b:g}"]):
            continue
        grows += row[f"tilt r={b:g}"] > row[f"tilt r={a:g}"] and row[f"spin r={b:g}"] > row[f"spin r={a:g}"]
        parts.append(f"{row.design.removeprefix('preset ')}: tilt {row[f'tilt r={a:g}']:.0f}° to "
                     f"{row[f'tilt r={b:g}']:.0f}°, spin range {row[f'spin r={a:g}']:.0f}° to "
                     f"{row[f'spin r={b:g}']:.0f}°")  # fmt: skip
    if not parts:
        return "No design here is sampled both with point contacts and with pads."
    return (f"From the point contact to pads of {b:g} L (the same runs, lower bounds): " + "; ".join(parts) + ". "
            f"Both the tilt and the spin grow for {grows} of these {len(parts)}: a rolling pad adds the contact's "
            "roll to the fingers' motion (docs/model.md M7), while the pads also shrink the workspace the runs move "
            "in (the static counts above).")  # fmt: skip
