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
HAND = "yale-model-o-coupled-paper-ranges"  # the paper's ranges: the numbers of docs/model.md M12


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
        ({"spacing": 0.001}, "spacing = 0.001 is outside the allowed range [0.05, 1]"),  # issue 39 item 18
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

    hf = load_hand("yale-model-o-coupled-paper-ranges")
    five = Actuation((Motor("m2", (1,), (1.0,)), Motor("m3", (2,), (1.0,))), ((0, 0.0),))
    kw = dict(params=hf.params(), grid=get_grid("coarse"), kp=100.0)
    assert mp.reach.COVER_AUTO_INPUTS == 4 and hf.actuation.n_inputs == 4 and five.n_inputs == 5
    r5 = mp.reachable(hf.hand, actuation=five, rays=2, generations=1, ray_length=0.05, **kw)
    assert r5.method == "continuation"
    r4 = mp.reachable(hf.hand, actuation=hf.actuation, spacing=0.4, levels=1, **kw)
    assert r4.method == "cover"


@pytest.mark.parametrize(
    ("coarse", "fine", "want"),
    [
        # one coarse cube [-h/2, h/2]^k (k = 2) against its centre's fine cube [-h/4, h/4]^2: the
        # fine region is a quarter of the coarse one, so it loses 3 of its own volume and adds none
        ([[0, 0]], [[0, 0]], (0.0, 3.0)),
        # against the nine fine cubes w in {-1, 0, 1}^2: [-3h/4, 3h/4]^2, of area 9/4 h^2, holds the
        # coarse h^2; adds 5/4 of 9/4, loses none
        ([[0, 0]], [[a, b] for a in (-1, 0, 1) for b in (-1, 0, 1)], (5 / 9, 0.0)),
        # k = 1: the coarse [-h/2, h/2] against fine cubes about h/2 and h: [h/4, 5h/4], length h:
        # the common part [h/4, h/2] is h/4, so it adds 3/4 and loses 3/4 of h
        ([[0]], [[1], [2]], (0.75, 0.75)),
    ],
)
def test_the_region_change_is_the_cubes_symmetric_difference_by_hand(coarse, fine, want):
    from handsynth.manipulate.cover import region_change

    assert region_change(np.array(coarse), np.array(fine)) == pytest.approx(want, abs=1e-12)


def test_the_covers_convergence_is_its_region_change_recounted_by_sampling(covers):
    """Issue 39 item 31: the measure the cover converges on can be checked. Recounted from two
    separate one-level covers by sampling the command box at random (a point is in a level's
    region where it rounds to one of its cells), and against the volumes: ``V_fine - V_coarse =
    (added - lost) V_fine``; the points' measure (the former one, with what is lost) recounted
    from the fine cover's even points. The region changes by far more than 10 %: not converged."""
    hf, options = _hand()
    kw = dict(params=hf.params(), options=options, kp=KP, actuation=hf.actuation, grid=COARSE, method="cover")
    coarse = mp.reachable(hf.hand, spacing=0.4, levels=1, **kw).cover
    fine = mp.reachable(hf.hand, spacing=0.2, levels=1, **kw).cover
    lv = covers["two"].cover.levels[1]
    lo, hi = fine.z.min(axis=0) * 0.2 - 0.4, fine.z.max(axis=0) * 0.2 + 0.4
    x = np.random.default_rng(1).uniform(lo, hi, size=(400_000, 4))
    cset, fset = {tuple(z) for z in coarse.z.tolist()}, {tuple(z) for z in fine.z.tolist()}
    in_c = np.array([tuple(z) in cset for z in np.rint(x / 0.4).astype(int).tolist()])
    in_f = np.array([tuple(z) in fset for z in np.rint(x / 0.2).astype(int).tolist()])
    assert in_f.sum() > 2000
    assert lv.added == pytest.approx((in_f & ~in_c).sum() / in_f.sum(), abs=0.05)
    assert lv.lost == pytest.approx((in_c & ~in_f).sum() / in_f.sum(), abs=0.05)
    assert fine.command_volume() - coarse.command_volume() == pytest.approx(
        (lv.added - lv.lost) * fine.command_volume(), rel=1e-9
    )
    even = {tuple(c // 2 for c in z) for z in fine.z.tolist() if all(c % 2 == 0 for c in z)}
    assert lv.points == pytest.approx((len(even - cset) / len(cset), len(cset - even) / len(cset)), abs=1e-12)
    assert not covers["two"].cover.converged and lv.change > mp.cover.CONVERGED


def test_the_covers_progress_knows_its_total_from_the_coarser_level(covers):
    """Issue 39 item 18: the ETA receded because the total was the cells reached plus the frontier.
    The first level's total is said to be unknown; a finer level's is the coarser level's cells
    times 2^k from its first report, never below what is reached."""
    hf, options = _hand()
    calls = []

    def record(done, total):
        calls.append((done, total))

    mp.reachable(hf.hand, params=hf.params(), options=options, kp=KP, actuation=hf.actuation, grid=COARSE,
                 method="cover", spacing=0.4, levels=2, progress=record)  # fmt: skip
    first, second = covers["two"].cover.levels[0].cells, covers["two"].cover.levels[1].cells
    one = calls[: next(i for i, c in enumerate(calls) if c[0] == c[1] == first) + 1]
    two = calls[len(one) :]
    assert all(t is None for _, t in one[:-1]) and one[-1] == (first, first)
    assert two[0][1] >= first * 2**4 and all(t >= d for d, t in two) and two[-1] == (second, second)
