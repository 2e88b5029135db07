"""What one evaluation says about itself, as ``handsynth workspace --json`` prints it (and
``--html`` embeds it): the counts, the parameters, the grid and options, the limits applied and
the paper's published counts where they apply."""

from __future__ import annotations

from typing import Any

from .._version import __version__
from ..design import HandDesign, ModelOptions
from ..hands.hand import Hand

__all__ = ["json_summary", "limits_used", "paper_counts"]


def limits_used(hand: HandDesign | Hand, options: ModelOptions) -> dict[str, Any]:
    """The joint limits an evaluation applies, as ``--json`` reports them: ``limits`` (a name)
    and ``theta1..3_limits`` (rad) where every finger has the same ranges; else ``limits``
    holds each finger's name and ranges and the ``theta*_limits`` are None."""
    used = [options.limits] * 3 if isinstance(hand, HandDesign) else [f.limits or options.limits for f in hand.fingers]
    if len({(u.theta1, u.theta2, u.theta3) for u in used}) == 1:
        u = used[0]
        return {"limits": u.name, **{f"theta{j}_limits": list(getattr(u, f"theta{j}")) for j in (1, 2, 3)}}
    per = {f"finger{i + 1}": {"name": u.name, **{f"theta{j}": list(getattr(u, f"theta{j}")) for j in (1, 2, 3)}}
           for i, u in enumerate(used)}  # fmt: skip
    return {"limits": per, "theta1_limits": None, "theta2_limits": None, "theta3_limits": None}


def json_summary(result, design, params, grid, options, hand_name: str | None) -> dict:
    """What ``--json`` prints (and ``--html`` embeds) for one evaluation."""
    summary = result.summary()
    return {
        "poses": result.n_poses,
        "kinematic": result.kinematic,
        "fully_actuated": result.fully_actuated,
        "under_actuated": result.under_actuated,
        "under_share": summary["under_share"],
        "seconds": result.seconds,
        "engine": result.engine,
        "hand": hand_name,
        "parameters": {
            **(
                {"pr": design.Pr, "l": design.l, "or": design.Or, "alpha": design.alpha, "beta": design.beta}
                if isinstance(design, HandDesign)
                else {}
            ),
            "kr": params.Kr,
            "tr": params.Tr,
            "k2": params.k2,
            "mu": params.mu,
        },
        "centroid": {"x": summary["centroid_x"], "z": summary["centroid_z"]},
        "torque": {"median": summary["torque_median"], "max": summary["torque_max"]},
        "grid": grid.describe(),
        "options": {**options.describe(), **limits_used(design, options)},
        "paper": paper_counts(design, params, grid, options),
        "object": _object_summary(design),
        "version": __version__,
    }


def _object_summary(design) -> dict | None:
    """The object's shape (issue 40) and its contacts, for ``--json``; None without a shape."""
    shape = getattr(design, "object", None)
    if shape is None:
        return None
    table = shape.to_table()
    table.pop("vertices", None)  # a mesh's hull: its source says which
    return {**table, "description": shape.describe(), "contacts": [list(c) for c in design.contacts],
            "normals": [list(n) for n in design.normals]}  # fmt: skip


def paper_counts(design, params, grid, options) -> dict[str, Any] | None:
    """The paper's published counts for this evaluation, where it is a published design on
    the paper's grid with the default conventions (docs/reproduction.md): ``case``,
    ``fully_actuated``, ``under_actuated`` (None unless Kr and Tr are the published ones too)
    and a ``note``; None elsewhere."""
    from ..report.paper import published_case

    case, same = published_case(design, params)
    if case is None or grid.name != "paper" or options != ModelOptions():
        return None
    note = f"{case.label}, published fully actuated {case.fa:,}"
    if same:
        note += f", under-actuated {case.ua:,} (Kr {case.params.Kr:g}, Tr {case.params.Tr:g})"
    else:
        note += (f"; its under-actuated count {case.ua:,} is for Kr {case.params.Kr:g}, Tr {case.params.Tr:g}, "
                 "not these")  # fmt: skip
    note += "; the differences are the paper's engine against ours (docs/reproduction.md)"
    return {"case": case.label, "fully_actuated": case.fa, "under_actuated": case.ua if same else None, "note": note}
