"""Reproduction of the paper's published workspace sizes on the full paper grid.

Run with ``make reproduce-check`` (``pytest -m slow -s tests/slow``). The expected numbers
are the paper's; the tolerance of each design is its gap measured in the last full run
(``MEASURED``, docs/reproduction.md) plus ``MARGIN``, two percentage points, so that a
change of the model that moves any count by more than that fails here, in either
direction. The ranking of the 15 designs must stay as measured (Spearman >= 0.989 - margin).
The measured differences are printed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from handsynth import JointLimits, ModelOptions, get_grid
from handsynth.engines import ENGINES
from handsynth.report.paper import compare_with_paper, format_comparison

pytestmark = pytest.mark.slow

MARGIN = 0.02
"""Allowed drift, in relative difference, beyond the gap measured for each design."""

# ours / paper - 1 of (fully actuated, under-actuated) per published design, measured on the
# paper grid with the default reading (make reproduce-check, 2026-12-14).
MEASURED = {
    "table3[0]": (-0.079, -0.114),
    "table3[1]": (-0.171, -0.040),
    "table3[2]": (-0.049, -0.062),
    "table3[3]": (-0.043, -0.130),
    "table3[4]": (-0.088, +0.009),
    "table3[5]": (-0.055, -0.094),
    "table3[6]": (-0.049, -0.071),
    "table3[7]": (-0.064, -0.037),
    "table3[8]": (-0.049, -0.125),
    "table3[9]": (-0.050, -0.126),
    "table5[0]": (-0.048, -0.104),
    "table5[1]": (-0.043, -0.105),
    "table5[2]": (-0.051, -0.121),
    "table5[3]": (-0.044, -0.123),
    "symmetric": (-0.048, -0.066),
}
MIN_SPEARMAN = 0.989 - MARGIN


def spearman(x, y) -> float:
    """Rank correlation (no ties among these counts)."""
    rx, ry = np.argsort(np.argsort(x)), np.argsort(np.argsort(y))
    return float(np.corrcoef(rx, ry)[0, 1])


def _summary(label, rows):
    fa = np.array([r.fa / r.case.fa for r in rows])
    ua = np.array([r.ua / r.case.ua for r in rows])
    rho = spearman([r.fa for r in rows], [r.case.fa for r in rows])
    print(
        f"{label:<34} FA ratio mean {fa.mean():.3f} [{fa.min():.3f}, {fa.max():.3f}]  Spearman {rho:.3f}   "
        f"UA ratio mean {ua.mean():.3f} [{ua.min():.3f}, {ua.max():.3f}]"
    )
    return rho


def test_reproduce_paper_reading():
    rows = compare_with_paper(engine=ENGINES[0])
    print("\n" + format_comparison(rows))
    rho = _summary("paper reading (default)", rows)
    assert [r.case.label for r in rows] == list(MEASURED)
    for r in rows:
        fa_gap, ua_gap = MEASURED[r.case.label]
        assert abs(r.fa_rel - fa_gap) <= MARGIN, f"{r.case.label}: FA {r.fa} vs {r.case.fa} ({r.fa_rel:+.1%})"
        assert abs(r.ua_rel - ua_gap) <= MARGIN, f"{r.case.label}: UA {r.ua} vs {r.case.ua} ({r.ua_rel:+.1%})"
    assert rho >= MIN_SPEARMAN


# reading: (options, grid, measured mean of ours/paper for FA and UA, docs/model.md)
ALTERNATIVES = {
    "theta1 within +-90 deg (front)": (ModelOptions(theta1_mode="front"), "paper", 0.949, 0.913),
    "either theta1 branch (any)": (ModelOptions(theta1_mode="any"), "paper", 0.959, 0.918),
    "orientations Ry Rx Rz": (ModelOptions(), "paper-ryrx", 0.950, 0.923),
    "front + Ry Rx Rz": (ModelOptions(theta1_mode="front"), "paper-ryrx", 0.961, 0.923),
    "no flexion limit": (
        ModelOptions(limits=JointLimits(theta2=(-math.pi, math.pi), theta3=(0, math.pi))), "paper", 0.962, 0.913),
    "springs rest flat (delta2 = -90 deg)": (ModelOptions(spring_rest=(-math.pi / 2, 0.0)), "paper", 0.938, 0.893),
    "stated limits [0, 90] deg": (ModelOptions(limits=JointLimits.preset("stated")), "paper", 0.039, 0.063),
}  # fmt: skip


@pytest.mark.parametrize("label", list(ALTERNATIVES))
def test_report_alternative_readings(label):
    """How close each alternative reading comes to the paper, as docs/model.md reports it."""
    options, grid, fa_mean, ua_mean = ALTERNATIVES[label]
    rows = compare_with_paper(get_grid(grid), options, engine=ENGINES[0])
    _summary(label, rows)
    fa = np.mean([r.fa / r.case.fa for r in rows])
    ua = np.mean([r.ua / r.case.ua for r in rows])
    assert abs(fa - fa_mean) <= MARGIN and abs(ua - ua_mean) <= MARGIN
