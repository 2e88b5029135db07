"""Does §6's ranking hold for a can and a box? (issue 40 item 5): Table 3's designs holding a
ball, a can and a cube of the ball's size (docs/model.md "Objects"), by their under-actuated
counts with point contacts and by the poses their servos hold with rolling pads (R1-R4).

Each design's object is scaled to its own ball (radius ``Or / 2``): the can is the 66 x 101 mm
preset's proportions (radius the ball's, length 3.06 radii, rims rounded by 0.06 radii), the
cube's side is the ball's diameter (edges rounded by 0.04 of a side, the 50 mm preset's 2 mm).
The contacts are where the design's contact angles meet each shape on its equator. The can's
side there has the ball's contacts and normals, so with point contacts it counts exactly as the
ball (the static model has no curvature in it); with pads the curvature enters (M9 with R4).
"""

from __future__ import annotations

import pandas as pd

from ..design import ParameterError
from ..engines import workspace
from ..grid import PoseGrid
from ..hands.objects import Box, Cylinder, Shape
from ..model.kinematics import as_hand
from .holding import design_cases
from .pads import HELD_KP

__all__ = ["OBJECT_PAD", "objects_for", "objects_table", "objects_verdict"]

OBJECT_PAD = 0.05
"""The pads' radius (finger lengths) of the held columns."""
CAN_LENGTH = 101.0 / 33.0
"""The can's length in radii (the 66 x 101 mm preset)."""


def objects_for(radius: float) -> dict[str, Shape | None]:
    """The section's objects for a ball of ``radius``: None (the ball itself), the can, the cube."""
    return {"ball": None, "can": Cylinder(radius, CAN_LENGTH * radius, 2.0 / 33.0 * radius),
            "box": Box((2 * radius,) * 3, 0.04 * 2 * radius)}  # fmt: skip


def objects_table(grid: PoseGrid, pad: float = OBJECT_PAD, kp: float = HELD_KP) -> pd.DataFrame:
    """One row per Table 3 design at its published ``(Kr, Tr)``: the under-actuated count on each
    object with point contacts, and the poses held by servos of ``kp`` with pads of ``pad``
    rolling on it (M9 with R4), with each column's rank among the designs (1 the largest).

    Returns
    -------
    pandas.DataFrame
        ``design, kr, tr``, then ``under OBJ`` and ``rank under OBJ``, ``held OBJ`` and
        ``rank held OBJ`` for ``OBJ`` in ball, can, box (held empty where the pads do not fit
        the object: larger than its surface's radius of curvature).
    """
    rows = []
    for label, design, params, options in design_cases():
        if not label.startswith("paper table3"):
            continue
        hand = as_hand(design)
        radius = float(design.Or) / 2
        row = {"design": label.removeprefix("paper "), "kr": params.Kr, "tr": params.Tr}
        for name, shape in objects_for(radius).items():
            h = hand if shape is None else hand.with_object(shape)
            row[f"under {name}"] = workspace(h, params, grid, options, detail=False).under_actuated
            try:
                res = workspace(h.with_pads(pad), params, grid, options, detail=False)
                row[f"held {name}"] = int(res.stability().held(kp).sum())
            except ParameterError:  # a pad larger than the surface's radius of curvature there
                row[f"held {name}"] = None
        rows.append(row)
    df = pd.DataFrame(rows)
    for name in ("ball", "can", "box"):
        df[f"held {name}"] = df[f"held {name}"].astype("Int64")
        for what in ("under", "held"):
            col = df[f"{what} {name}"]
            df[f"rank {what} {name}"] = col.rank(ascending=False, method="min").astype("Int64")
    return df


def objects_verdict(table: pd.DataFrame) -> str:
    """A paragraph: the best design on each object, and the rank correlation (Spearman) of each
    object's counts with the ball's."""
    t = table.set_index("design")
    parts = []
    for what, words in (("under", "under-actuated poses (point contacts)"), ("held", "poses held with pads")):
        base = t[f"{what} ball"].astype(float)
        bits = []
        for name in ("can", "box"):
            col = t[f"{what} {name}"].astype(float)
            if col.isna().all():
                continue
            rho = base.rank().corr(col.rank())
            best = col.idxmax()
            bits.append(f"on the {name} the best is {best} ({int(col[best]):,}), rank correlation with the ball's "
                        f"{rho:.2f}")  # fmt: skip
        best0 = base.idxmax()
        parts.append(f"By {words}, the ball's best is {best0} ({int(base[best0]):,}); " + "; ".join(bits) + ".")
    same_under = t["under can"].equals(t["under ball"])
    return (" ".join(parts) + (" With point contacts the can counts exactly as the ball: on its equator the can has "
                               "the ball's contacts and normals, and the static model has no curvature in it; the "
                               "pads bring the curvature in." if same_under else ""))  # fmt: skip
