"""Reproduction of the paper's published workspace sizes on the full paper grid.

Run with ``make reproduce-check`` (``pytest -m slow -s tests/slow``). The acceptance
criteria are the issue's: every fully actuated count within 20 % of the paper, the ranking
of the 15 designs preserved (Spearman >= 0.95), every under-actuated count of Table 3 and
of the symmetric hand within 20 %. The measured differences are printed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import spearmanr

from handsynth import JointLimits, ModelOptions, get_grid
from handsynth.engines import ENGINES
from handsynth.paper import compare_with_paper, format_comparison

pytestmark = pytest.mark.slow

TOLERANCE = 0.20
MIN_SPEARMAN = 0.95


def _summary(label, rows):
    fa = np.array([r.fa / r.case.fa for r in rows])
    ua = np.array([r.ua / r.case.ua for r in rows])
    rho = spearmanr([r.fa for r in rows], [r.case.fa for r in rows]).statistic
    print(
        f"{label:<34} FA ratio mean {fa.mean():.3f} [{fa.min():.3f}, {fa.max():.3f}]  Spearman {rho:.3f}   "
        f"UA ratio mean {ua.mean():.3f} [{ua.min():.3f}, {ua.max():.3f}]"
    )
    return rho


def test_reproduce_paper_reading():
    rows = compare_with_paper(engine=ENGINES[0])
    print("\n" + format_comparison(rows))
    rho = _summary("paper reading (default)", rows)
    for r in rows:
        assert abs(r.fa_rel) <= TOLERANCE, f"{r.case.label}: FA {r.fa} vs {r.case.fa} ({r.fa_rel:+.1%})"
    for r in rows:
        if r.case.label.startswith("table3") or r.case.label == "symmetric":
            assert abs(r.ua_rel) <= TOLERANCE, f"{r.case.label}: UA {r.ua} vs {r.case.ua} ({r.ua_rel:+.1%})"
    assert rho >= MIN_SPEARMAN


ALTERNATIVES = {
    "theta1 within +-90 deg (front)": (ModelOptions(theta1_mode="front"), "paper"),
    "either theta1 branch (any)": (ModelOptions(theta1_mode="any"), "paper"),
    "orientations Ry Rx Rz": (ModelOptions(), "paper-ryrx"),
    "front + Ry Rx Rz": (ModelOptions(theta1_mode="front"), "paper-ryrx"),
    "no flexion limit": (ModelOptions(limits=JointLimits(theta2=(-math.pi, math.pi), theta3=(0, math.pi))), "paper"),
    "springs rest flat (delta2 = -90 deg)": (ModelOptions(spring_rest=(-math.pi / 2, 0.0)), "paper"),
    "stated limits [0, 90] deg": (ModelOptions(limits=JointLimits.preset("stated")), "paper"),
}


@pytest.mark.parametrize("label", list(ALTERNATIVES))
def test_report_alternative_readings(label):
    """Measured, not asserted against the paper: how close each alternative reading comes."""
    options, grid = ALTERNATIVES[label]
    rows = compare_with_paper(get_grid(grid), options, engine=ENGINES[0])
    _summary(label, rows)
    assert all(0 <= r.ua <= r.fa for r in rows)  # the under-actuated workspace is a subset
