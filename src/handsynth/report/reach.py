"""What the hands reach (issue 22): for every preset and the paper's optimum, the static
under-actuated workspace beside the part stable under force control, the part held by servos,
the reachable workspace from the central grasp (docs/model.md "Manipulation", M5-M6; without the
grid's walls for six-input hands, M11) and its ranges of motion.
"""

from __future__ import annotations

from dataclasses import replace

import pandas as pd

from ..design import SYMMETRIC_PARAMS, ManipulationParams, ModelOptions, ParameterError
from ..grid import PoseGrid
from ..hands.actuation import INDEPENDENT
from ..hands.handfile import load_hand, presets
from ..manipulate import DEFAULT_KP, NoHeldStartError, reachable
from ..model.kinematics import as_hand

__all__ = ["reach_cases", "reach_table", "REACH_KP", "COMMON_PARAMS", "reach_verdict", "own_transmissions",
           "reach_ranking", "ranking_verdict", "REACH_SPEC"]  # fmt: skip

REACH_KP = DEFAULT_KP
"""The servo stiffness (units of ``k2``) the table's held and reached columns are for."""
REACH_CHECK = 100
"""Cells of a six-input hand's lattice reach checked by a continuation path (the table's ``check``)."""
REACH_SPEC = "paper-table1-reach"
"""The shipped optimization spec "which Table 1 design reaches most" (issue 30 item 4)."""
COMMON_PARAMS = ManipulationParams(Kr=4.0, Tr=0.8)
"""The common transmission of the paper's comparison (Table 3's Kr with its best design's Tr, as in
the commercial comparison): the table's ``*_common`` columns."""


def reach_cases() -> list[tuple[str, object, ManipulationParams, ModelOptions, object]]:
    """``(label, hand, params, options, actuation)``: the paper's optimum (Table 3's best
    under-actuated design, eq. 15) and the §5.4 hand, then every commercial preset (its own limits
    and actuation), each at its hand file's ``[manipulation]`` (else the paper's defaults): what
    ``handsynth reach --hand NAME`` and ``handsynth compare NAME`` run (issue 29 item 6)."""
    out = []
    for preset, name in (("paper-table3-best", "the optimum, Table 3's best"), ("paper-symmetric", "the §5.4 hand")):
        hf = load_hand(preset)  # at the published Kr and Tr, its [manipulation]
        out.append((f"paper {name}", hf.hand, hf.params(), ModelOptions(), INDEPENDENT))
    for name in sorted(presets(variants=False)):
        if name.startswith("paper-"):  # the two above
            continue
        hf = load_hand(name)
        options = ModelOptions(limits=hf.limits) if hf.limits is not None else ModelOptions()
        out.append((f"preset {name}", hf.hand, hf.params(), options, hf.actuation or INDEPENDENT))
    return out


def own_transmissions() -> str:
    """The commercial presets whose hand file gives its own ``(Kr, Tr)``, for the report's text:
    e.g. ``"yale-model-o and yale-model-o-coupled at Kr 2.5, Tr 1; the others at the paper's
    defaults, Kr 7, Tr 0.9"``."""
    own: dict[tuple[float, float], list[str]] = {}
    for name in sorted(presets(variants=False)):
        hf = load_hand(name)
        if not name.startswith("paper-") and hf.manipulation:
            p = hf.params()
            own.setdefault((p.Kr, p.Tr), []).append(name)
    text = "; ".join(f"{' and '.join(names)} at Kr {kr:g}, Tr {tr:g}" for (kr, tr), names in own.items())
    d = SYMMETRIC_PARAMS
    return f"{text or 'no preset has its own'}; the others at the paper's defaults, Kr {d.Kr:g}, Tr {d.Tr:g}"


def _reach(hand, params, options, kp, act, grid, cover=None, check=REACH_CHECK):
    """:func:`~handsynth.manipulate.reachable`, or None where no held upright pose starts it (with
    the reason): a six-input hand's without the grid's walls (``method="lattice"``, M11, with
    ``check`` cells checked), a coupled hand's by its command cover (``method="cover"``, M12;
    ``cover``: ``(spacing, levels)``, default ``reachable``'s)."""
    six = act.n_inputs == 6 and act.is_independent and not as_hand(hand).has_pads  # what method="lattice" takes
    own = {} if cover is None else {"spacing": cover[0], "levels": cover[1]}  # else reachable's defaults
    try:
        return reachable(hand, params=params, options=options, kp=kp, actuation=act, grid=grid,
                         method="lattice" if six else "auto", check=check, **own), ""  # fmt: skip
    except ParameterError as exc:  # no held upright pose to start from
        return None, str(exc)


def reach_table(grid: PoseGrid, cases=None, kp: float = REACH_KP, progress=None,
                cover: tuple[float, int] | None = None) -> pd.DataFrame:  # fmt: skip
    """One row per case, at the case's own ``(Kr, Tr)`` and again at :data:`COMMON_PARAMS`
    (``cover``: the command cover's first spacing and levels for a hand with fewer than six
    inputs, default ``reachable``'s).

    Returns
    -------
    pandas.DataFrame
        ``design, kr, tr, kp, joint1, inputs, under_actuated, stable, held, reached, method,
        grid_cells, inside_grid, checked, x_range, y_range, z_range, tilt_max, spin_range, runs_end,
        cover, held_common, reached_common`` (ranges in finger lengths and degrees; ``reached``:
        lattice cells for a six-input hand, ``inside_grid`` of them the grid's poses and ``checked``
        the continuation check, "reached / run"; for a coupled one the cells of its command cover,
        ``cover`` its convergence (the last refinement's spacing and region change, M12) and ``runs_end``
        how its edges that were not reached ended; ``*_common``:
        the held and reached poses at the common transmission, the same as ``held`` and
        ``reached`` where the case's own is it).
    """
    rows = []
    cases = reach_cases() if cases is None else cases
    for n, (label, hand, params, options, act) in enumerate(cases):
        kp_i = act.kp if act.kp is not None else kp  # a hand file's own servos (the Barrett's worm drives)
        row = {"design": label, "kr": params.Kr, "tr": params.Tr, "kp": kp_i,
               "joint1": "coupled" if not act.is_independent else "free", "inputs": act.n_inputs}  # fmt: skip
        r, why = _reach(hand, params, options, kp_i, act, grid, cover)
        if r is None:
            row.update(under_actuated=None, stable=None, held=None, reached=0, method="none", runs_end=why[:80])
        else:
            summary = r.summary()  # the ranges, grid cells and how the runs ended, computed once
            rng, stops = summary["ranges"], summary["ray_stops"]
            lat, cov = summary.get("lattice"), summary.get("cover")
            if cov is not None:  # the cover's edges that were not reached, and its last refinement
                stops = cov["stops"]
                last = cov["levels"][-1]
                row["cover"] = (f"{'converged' if cov['converged'] else 'not converged'} at {last['spacing']:g} rad"
                                + ("" if last["change"] is None else
                                   f" (region changed {100 * last['change']:.1f} %)"))  # fmt: skip
            row.update(
                under_actuated=r.under_actuated, stable=r.stable, held=r.valid, reached=r.n, method=r.method,
                grid_cells=summary["grid_cells"], inside_grid=lat["inside_base_grid"] if lat else None,
                checked=f"{lat['confirmed']} / {lat['checked']}" if lat else None,
                x_range=rng["x"][1] - rng["x"][0], y_range=rng["y"][1] - rng["y"][0],
                z_range=rng["z"][1] - rng["z"][0], tilt_max=rng["tilt"][1], spin_range=rng["spin"][1] - rng["spin"][0],
                runs_end=", ".join(f"{k} {v}" for k, v in list(stops.items())[:3]),
            )  # fmt: skip
        same = (params.Kr, params.Tr) == (COMMON_PARAMS.Kr, COMMON_PARAMS.Tr)  # the common columns: counts, no check
        common = r if same else _reach(hand, replace(params, Kr=COMMON_PARAMS.Kr, Tr=COMMON_PARAMS.Tr), options,
                                       kp_i, act, grid, cover, check=0)[0]  # fmt: skip
        row.update(
            held_common=None if common is None else common.valid, reached_common=0 if common is None else common.n
        )
        rows.append(row)
        if progress is not None:
            progress(n + 1, len(cases))
    return pd.DataFrame(rows)


def reach_verdict(table: pd.DataFrame) -> str:
    """A paragraph on §6's comparison when the designs are compared by what they reach."""
    six = table[table.method == "lattice"].set_index("design")
    best = "paper the optimum, Table 3's best"
    if best not in six.index or len(six) < 2:
        return "Not enough six-input designs on this grid to compare."
    top = int(six.loc[best, "reached"])
    others = six.drop(index=best)
    beaten = others[others.reached >= top]
    share = (six.inside_grid / six.held.where(six.held > 0)).dropna()
    walls = six[(six.reached > six.inside_grid)]
    text = (
        f"Six-input hands: the paper's optimum reaches {top:,} cells from its central grasp at kp {REACH_KP:g}, "
        f"on the grid extended at its own spacing ({int(six.loc[best, 'inside_grid']):,} of them the grid's poses; "
        f"{len(walls)} of the {len(six)} six-input hands reach past the grid's bounds)"
        + (f"; as many or more: {', '.join(b.removeprefix('paper ').removeprefix('preset ') for b in beaten.index)} "
           "(a design of its own object size: the comparison is §6's only at the same Or). " if len(beaten) else
           f", more than any other design here (next: {others.reached.max():,}), so §6's ranking survives. ")
        + f"Inside the grid each reaches {share.min():.1%}-{share.max():.1%} of the poses it holds there: the held "
        "poses form one connected set with the central grasp, so for these hands the comparison by reach is the "
        "comparison by held poses (the held column), not by the static count."
    )  # fmt: skip
    coupled = table[table.method.isin(["cover", "continuation"])]
    for _, row in coupled.iterrows():
        free = six.loc[row.design.replace("-coupled", "")] if row.design.replace("-coupled", "") in six.index else None
        if free is None:
            continue
        text += (
            f" {row.design.split()[-1]}: with its real couplings it moves the object over y {row.y_range:.3f} and "
            f"spin {row.spin_range:.1f}° (free joint 1: {free.y_range:.3f} and {free.spin_range:.0f}°), tilt up to "
            f"{row.tilt_max:.0f}°."
        )
    if len(coupled):
        text += (
            " The couplings leave four inputs and a four-dimensional reachable set (covered in command space, "
            "M12): across the plane of symmetry the coupled hands barely move the object, and they turn it less "
            "in spin than with a free joint 1, which the static counts do not show."
        )
    return text


def reach_ranking(grid: PoseGrid, kp: float = REACH_KP, optimized: dict | None = None, progress=None) -> pd.DataFrame:
    """§6's ranking asked three ways (issue 30 item 4): Table 3's designs at their published
    ``(Kr, Tr)``, ranked by the static under-actuated count (the paper's), by the poses held at
    ``kp`` and by the cells reached from the central grasp without the grid's walls (the
    optimizer's ``reached``: ``reachable(method="lattice", check=0)``), then, where given, the
    answer of the :data:`REACH_SPEC` optimization (``optimized``: its best history row).

    Returns
    -------
    pandas.DataFrame
        ``design, pr, l, or, tr, under_actuated, held, reached, inside_grid, tilt_max, spin_range,
        rank_static, rank_held, rank_reached`` (ranks among Table 3's rows, 1 the largest; the
        optimizer's row unranked).
    """
    from ..hands.published import paper_cases

    rows = []
    cases = [c for c in paper_cases() if c.label.startswith("table3")]
    for n, c in enumerate(cases):
        d = c.design
        try:
            r = reachable(d, params=c.params, kp=kp, grid=grid, method="lattice", check=0)
            rng = r.ranges()
            row = {"under_actuated": r.under_actuated, "held": r.valid, "reached": r.n,
                   "inside_grid": r.lattice.summary()["inside_base_grid"], "tilt_max": rng["tilt"][1],
                   "spin_range": rng["spin"][1] - rng["spin"][0]}  # fmt: skip
        except NoHeldStartError:  # nothing held upright: it reaches nothing
            row = {"under_actuated": None, "held": 0, "reached": 0, "inside_grid": 0, "tilt_max": 0.0,
                   "spin_range": 0.0}  # fmt: skip
        rows.append({"design": c.label, "pr": d.Pr, "l": d.l, "or": d.Or, "tr": c.params.Tr, **row})
        if progress is not None:
            progress(n + 1, len(cases))
    df = pd.DataFrame(rows)
    if df.under_actuated.isna().any():  # the static count of a design that holds nothing, from the engine
        from ..engines import workspace

        for k in df.index[df.under_actuated.isna()]:
            c = cases[k]
            df.loc[k, "under_actuated"] = workspace(c.design, c.params, grid, detail=False).under_actuated
    for col, name in (("under_actuated", "static"), ("held", "held"), ("reached", "reached")):
        df[f"rank_{name}"] = df[col].astype(float).rank(ascending=False, method="min").astype(int)
    if optimized is not None:  # its history row: the same reach (evaluate.reach_metrics) at the spec's kp
        row = {k: optimized.get(k) for k in ("pr", "l", "tr", "under_actuated", "reached", "tilt_max", "spin_range")}
        df = pd.concat([df, pd.DataFrame([{"design": f"optimizer ({REACH_SPEC})", "or": optimized.get("or", 0.3),
                                           **row}])], ignore_index=True)  # fmt: skip
        counts = ("under_actuated", "held", "reached", "inside_grid", "rank_static", "rank_held", "rank_reached")
        df = df.astype({c: "Int64" for c in counts})  # whole numbers, empty on the optimizer's row
    return df


def ranking_verdict(table: pd.DataFrame) -> str:
    """A paragraph: whether §6's ranking of Table 3 survives once the designs are compared by what
    they hold and by what they reach (Spearman's rank correlation with the static ranking)."""
    t3 = table[table.design.str.startswith("table3")]
    if len(t3) < 3:
        return "Too few Table 3 designs to rank."
    top = {k: t3.loc[t3[f"rank_{k}"].idxmin(), "design"] for k in ("static", "held", "reached")}
    rho = {k: float(t3.rank_static.corr(t3[f"rank_{k}"], method="spearman")) for k in ("held", "reached")}
    text = (f"By the static count Table 3's first is {top['static']}; by the poses held it is {top['held']}, and by "
            f"the poses reached without the grid's walls {top['reached']}. Spearman's rank correlation with the "
            f"static ranking: {rho['held']:.2f} held, {rho['reached']:.2f} reached"
            + (" (§6's ranking survives)" if top["reached"] == top["static"] and rho["reached"] > 0.7 else
               " (the walls and the servos change §6's ranking)") + ".")  # fmt: skip
    opt = table[table.design.str.startswith("optimizer")]
    if len(opt):
        o = opt.iloc[0]
        best = t3.reached.max()
        text += (f" The optimizer ({REACH_SPEC}: Pr, l, Tr continuous at Table 3's Or 0.3, Kr 4) reaches "
                 f"{int(o.reached):,} cells at Pr {o.pr:.3f}, l {o.l:.3f}, Tr {o.tr:.3f}, "
                 f"{o.reached / best - 1:+.1%} against Table 3's most ({int(best):,}).")  # fmt: skip
    return text
