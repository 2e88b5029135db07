"""A coupled hand's reach as a cover of its command space (issue 30 item 3; docs/model.md M12):
the cells, both engines, the couplings at every cell, the convergence and the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from handsynth import manipulate as mp
from handsynth.design import ModelOptions, ParameterError
from handsynth.grid import get_grid
from handsynth.hands.handfile import load_hand

from .conftest import run_cli

KP = 100.0
COARSE = get_grid("coarse")
HAND = "yale-model-o-coupled"


def _hand():
    hf = load_hand(HAND)
    return hf, ModelOptions(limits=hf.limits) if hf.limits is not None else ModelOptions()


@pytest.fixture(scope="module")
def covers():
    """The Model O's cover at spacings 0.4 and 0.2 (two levels, the fast engine), and at 0.25 (one
    level) on both engines (the reference engine's Newton steps cost 14 times the fast one's)."""
    hf, options = _hand()
    kw = dict(params=hf.params(), options=options, kp=KP, actuation=hf.actuation, grid=COARSE, method="cover")
    out = {"two": mp.reachable(hf.hand, spacing=0.4, levels=2, **kw)}
    for engine in ("fast", "numpy"):
        out[engine] = mp.reachable(hf.hand, spacing=0.25, levels=1, engine=engine, **kw)
    return out


def test_both_engines_cover_the_same_cells_in_the_same_states(covers):
    fast, ref = covers["fast"].cover, covers["numpy"].cover
    assert len(fast.z) == len(ref.z) > 50
    order = {tuple(z): k for k, z in enumerate(ref.z.tolist())}
    idx = np.array([order[tuple(z)] for z in fast.z.tolist()])
    assert np.abs(fast.p - ref.p[idx]).max() < 1e-7 and np.abs(fast.R - ref.R[idx]).max() < 1e-7
    assert [lv.cells for lv in fast.levels] == [lv.cells for lv in ref.levels]


def test_every_cell_is_a_held_equilibrium_that_keeps_the_couplings(covers):
    """By the reference checks, independently of the search: at every cell the object pose is held
    at the cell's commands (the static checks, M3), and the fingers' joint angles there keep the
    hand's couplings: the thumb's joint 1 at 0 and the spread motor turning fingers 2 and 3 by +1
    and -1 of one angle (C q = c0)."""
    from handsynth.manipulate.checks import _validate
    from handsynth.manipulate.system import _System

    hf, options = _hand()
    r = covers["two"]
    sys = _System(hf.hand, hf.params(), options, KP, hf.actuation, "numpy", rolling=False)
    cov = r.cover
    v = _validate(sys, cov.p, cov.R, cov.u)
    assert (v["reason"] == "").all()
    q = v["q"].reshape(len(cov.p), 3, 3)
    assert np.abs(q[:, 0, 0]).max() < 1e-6  # the thumb's joint 1, fixed
    assert np.abs(q[:, 1, 0] + q[:, 2, 0]).max() < 1e-6  # +1 f2, -1 f3: one spread angle
    # the spread motor's command moves that angle: it is not pinned by the search
    assert np.ptp(q[:, 1, 0]) > 0.1 and np.ptp(cov.u[:, 3]) >= 2 * cov.spacing


def test_the_convergence_is_the_share_of_coarse_points_a_refinement_adds(covers):
    """Recounted from two separate one-level covers: the finer one's even points (the coarser
    lattice's), less the coarser cover's cells, over them, is the two-level cover's ``added``."""
    hf, options = _hand()
    kw = dict(params=hf.params(), options=options, kp=KP, actuation=hf.actuation, grid=COARSE, method="cover")
    coarse = mp.reachable(hf.hand, spacing=0.4, levels=1, **kw).cover
    fine = mp.reachable(hf.hand, spacing=0.2, levels=1, **kw).cover
    two = covers["two"].cover
    even = {tuple(c // 2 for c in z) for z in fine.z.tolist() if all(c % 2 == 0 for c in z)}
    have = {tuple(z) for z in coarse.z.tolist()}
    assert two.levels[1].added == pytest.approx(len(even - have) / len(have), abs=1e-12)
    assert two.levels[0].cells == len(coarse.z) and len(two.z) == len(fine.z)
    assert not two.converged and two.levels[1].added > 0.02  # 6 cells at 0.4 rad are no cover yet


def test_cli_reach_prints_the_covers_convergence_and_json_has_it(capsys, covers):
    code, out, _ = run_cli(capsys, "reach", "--hand", HAND, "--grid", "coarse", "--spacing", "0.4", "--levels", "2")
    assert code == 0
    assert "cells of the command cover" in out and "cover      level 2: spacing 0.2 rad" in out
    assert "not converged" in out and "spread" in out
    code, text, _ = run_cli(capsys, "reach", "--hand", HAND, "--grid", "coarse", "--spacing", "0.4", "--levels", "2",
                            "--json")  # fmt: skip
    got = json.loads(text)
    assert code == 0 and got["method"] == "cover" and got["reached"] == len(covers["two"].cover.z)
    assert got["cover"]["cells"] == got["reached"] and len(got["cover"]["levels"]) == 2


@pytest.mark.parametrize(
    ("kw", "needle"),
    [
        ({"spacing": 0.0}, "spacing = 0.0 is outside the allowed range"),
        ({"levels": 5}, "levels = 5 is outside the allowed range [1, 4]"),
    ],
)
def test_bad_cover_parameters_are_refused(kw, needle):
    hf, options = _hand()
    with pytest.raises(ParameterError, match=needle.replace("[", r"\[").replace("]", r"\]")):
        mp.reachable(hf.hand, params=hf.params(), options=options, actuation=hf.actuation, grid=COARSE,
                     method="cover", **kw)  # fmt: skip


def test_auto_takes_the_cover_up_to_four_inputs_and_samples_past_them():
    """``method="auto"``: the cover for the Model O's four inputs, the continuation samples for
    five (its thumb fixed, each spread joint its own motor: what a maker's file without ``mimic``
    imports as), whose cover's lattice the default spacing makes too slow to be a default."""
    from handsynth.hands.actuation import Actuation, Motor

    hf = load_hand("yale-model-o-coupled")
    five = Actuation((Motor("m2", (1,), (1.0,)), Motor("m3", (2,), (1.0,))), ((0, 0.0),))
    kw = dict(params=hf.params(), grid=get_grid("coarse"), kp=100.0)
    assert mp.reach.COVER_AUTO_INPUTS == 4 and hf.actuation.n_inputs == 4 and five.n_inputs == 5
    r5 = mp.reachable(hf.hand, actuation=five, rays=2, generations=1, ray_length=0.05, **kw)
    assert r5.method == "continuation"
    r4 = mp.reachable(hf.hand, actuation=hf.actuation, spacing=0.4, levels=1, **kw)
    assert r4.method == "cover"
