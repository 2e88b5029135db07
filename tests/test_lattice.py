"""Reach without walls (issue 30 item 1; docs/model.md M11): the lattice, the search, the set's
end in each direction, its measures and the continuation check."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from handsynth import manipulate as mp
from handsynth.design import DEFAULT_OPTIONS, SYMMETRIC_HAND, SYMMETRIC_PARAMS, ParameterError
from handsynth.grid import PoseGrid, get_grid
from handsynth.manipulate.lattice import LIMIT_KINDS, LatticeGrid, LatticeReach, _orientation_weights
from handsynth.model.stability import grasp_stability
from handsynth.model.statics import pose_statics

from .conftest import run_cli

KP = 100.0
COARSE = get_grid("coarse")


@pytest.fixture(scope="module")
def lattice_reach():
    return mp.reachable(SYMMETRIC_HAND, grid=COARSE, kp=KP, method="lattice", check=None)


def test_the_lattice_is_its_grid_extended_at_the_grids_own_spacing():
    """With no extension the lattice is its grid, array for array; extended, its first positions
    and orientations are still the grid's, bit for bit, and its poses are those of the grid
    built by PoseGrid's own rule with the wider bounds (the same set, to rounding)."""
    plain = LatticeGrid.around(COARSE)
    assert np.array_equal(plain.positions, COARSE.positions) and np.array_equal(plain.rotations, COARSE.rotations)
    lat = LatticeGrid.around(COARSE, rings=2, below=3, above=1, tilt_rings=2, spins=2)
    assert np.array_equal(lat.positions[: COARSE.n_positions], COARSE.positions)
    assert np.array_equal(lat.rotations[: COARSE.n_orientations], COARSE.rotations)
    wide = PoseGrid("wide", step=0.1, radius=0.85, z_lo=-0.1, z_hi=1.1, n_tilt=4, max_tilt=math.pi / 2, n_spin=7,
                    max_spin=math.pi / 2)  # fmt: skip
    assert (lat.n_positions, lat.n_orientations) == (wide.n_positions, wide.n_orientations)
    key = np.round(lat.positions, 9)
    assert {tuple(r) for r in key} == {tuple(r) for r in np.round(wide.positions, 9)}
    assert np.abs(np.sort(lat.rotations.reshape(len(lat.rotations), -1), axis=0)
                  - np.sort(wide.rotations.reshape(len(wide.rotations), -1), axis=0)).max() < 1e-12  # fmt: skip
    cells = np.array([0, 5 * lat.n_orientations + 3, lat.n_poses - 1])
    assert lat.base_index(cells).tolist() == [0, 5 * COARSE.n_orientations + 3, -1]


def test_the_lattices_measures_tile_space_and_the_rotation_group():
    """Each position's cell is its ring's annulus shared by its points, ``step`` high: one layer
    of the lattice tiles the disc of radius ``(rings + 1/2) step``. The orientations' cells, with
    tilt to 180 degrees and spin around the circle, tile the rotations: their shares sum to 1."""
    lat = LatticeGrid.around(COARSE, rings=1)
    layer = np.flatnonzero(np.isclose(lat.positions[:, 2], lat.positions[0, 2]))
    r = LatticeReach(lattice=lat, cells=layer * lat.n_orientations, parents=np.full(len(layer), -1), inside=0)
    n_ring = int(lat.ring_index.max())
    assert r.position_volume() == pytest.approx(math.pi * ((n_ring + 0.5) * lat.step) ** 2 * lat.step, rel=1e-12)
    full = LatticeGrid.around(COARSE, tilt_rings=6, spins=5)
    assert full.max_tilt == pytest.approx(math.pi) and full.max_spin == pytest.approx(math.pi)
    assert _orientation_weights(full).sum() == pytest.approx(1.0, rel=1e-12)


def test_reach_without_walls_is_the_grids_answer_inside_the_grid_and_goes_past_its_bounds(lattice_reach):
    """The symmetric hand on the coarse lattice: the reached cells inside the grid are the grid
    method's, pose by pose; the set goes below the grid's lowest layer (z 0.2), as `manipulate`
    takes the ball there; every cell is held by the NumPy reference (the static model's
    under-actuated test and S10's held test at the pose)."""
    r = lattice_reach
    grid = mp.reachable(SYMMETRIC_HAND, grid=COARSE, kp=KP, method="grid", rays=0)
    lat = r.lattice
    inside = lat.lattice.base_index(lat.cells)
    assert set(inside[inside >= 0].tolist()) == set(grid.grid_cells.tolist())
    assert lat.inside == grid.n and r.valid == grid.valid
    assert r.ranges()["z"][0] < COARSE.z_lo - 0.05
    st = pose_statics(SYMMETRIC_HAND, SYMMETRIC_PARAMS, DEFAULT_OPTIONS, r.p, r.R)
    assert st["under"].all()
    assert grasp_stability(SYMMETRIC_HAND, SYMMETRIC_PARAMS, DEFAULT_OPTIONS, r.p, r.R).held(KP).all()


def test_reach_without_walls_is_a_whole_connected_part_of_the_held_lattice(lattice_reach):
    """By a second route: the held cells of the final lattice, the grid method's neighbour graph
    (scipy's connected components on the dense relation) and the start's component are the
    reached cells; and the set touches no side of the lattice it could have grown past."""
    from scipy.sparse.csgraph import connected_components

    from handsynth.engines import workspace

    r = lattice_reach
    L = r.lattice.lattice
    res = workspace(SYMMETRIC_HAND, SYMMETRIC_PARAMS, L, DEFAULT_OPTIONS)
    idx = res.kinematics.pose_index[res.under]
    valid = np.zeros(L.n_poses, bool)
    valid[idx[res.stability().held(KP)]] = True
    _, labels = connected_components(mp.neighbour_graph(L, valid), directed=False)
    start = r.lattice.cells[0]
    assert set(np.flatnonzero(valid & (labels == labels[start])).tolist()) == set(r.lattice.cells.tolist())
    pos, o = r.lattice.cells // L.n_orientations, r.lattice.cells % L.n_orientations
    tilt, _, spin = L.orientation_angles
    assert L.ring_index[pos].max() < L.ring_index.max()
    z = L.positions[pos, 2]
    assert L.positions[:, 2].min() < z.min() and z.max() < L.positions[:, 2].max()
    assert tilt[o].max() < tilt.max() and np.abs(spin[o]).max() < np.abs(spin).max()
    assert r.lattice.capped == [] and r.lattice.rounds >= 2


def test_every_reached_cell_is_reached_by_a_continuation_path_and_the_ends_are_named(lattice_reach):
    """check=None: a continuation path to every cell, outward from the start (issue 30 item 1);
    each direction's end is named by the path checks' reasons one lattice step beyond."""
    lat = lattice_reach.lattice
    assert lat.checked == len(lat.cells) and lat.confirmed == lat.checked
    assert set(lat.limits) == {"+x", "-x", "+y", "-y", "+z", "-z", "tilt", "+spin", "-spin"}
    for d, reasons in lat.limits.items():
        assert reasons and set(reasons) <= set(LIMIT_KINDS), (d, reasons)
    per = lat.per_position()
    assert len(per["p"]) == len(np.unique(lat.cells // lat.lattice.n_orientations))
    assert per["tilt_max"].max() == pytest.approx(lattice_reach.ranges()["tilt"][1])
    assert (per["spin_min"] <= per["spin_max"]).all() and (per["orientation_share"] > 0).all()


def test_cli_reach_without_walls_reports_the_librarys_numbers(capsys, lattice_reach):
    code, out, err = run_cli(capsys, "reach", "--grid", "coarse", "--method", "lattice", "--check", "40", "--json")
    assert code == 0, err
    data = json.loads(out)
    lat = data["lattice"]
    assert data["method"] == "lattice" and data["reached"] == lattice_reach.n
    assert lat["inside_base_grid"] == lattice_reach.lattice.inside and lat["checked"] == 40
    assert lat["confirmed"] == 40 and lat["limits"] == lattice_reach.lattice.limits
    assert lat["lattice"]["positions"] == lattice_reach.lattice.lattice.n_positions
    code, out, err = run_cli(capsys, "reach", "--grid", "coarse", "--method", "lattice", "--check", "0")
    assert code == 0, err
    assert "without the grid's walls" in out and "ends tilt" in out and "inside" in out
    for argv, needle in ((["--hand", "yale-model-o-coupled"], "method = 'lattice' needs six independent inputs"),
                         (["--check", "x"], "is not a whole number >= 0 or 'all'")):  # fmt: skip
        code, out, err = run_cli(capsys, "reach", "--grid", "coarse", "--method", "lattice", *argv)
        assert code == 2 and needle in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_reachable_refuses_a_bad_check():
    with pytest.raises(ParameterError, match="check = -1"):
        mp.reachable(SYMMETRIC_HAND, grid=get_grid("tiny"), kp=KP, method="lattice", check=-1)


# -- the dexterous and constant-orientation workspaces (issue 30 item 2) ------------------------------
def _brute_dexterous(reach, tilt, spin):
    """The dexterous positions by enumeration: every orientation of the lattice whose tilt
    (from ``R``'s third column) and spin (``spin_angle``) are within the set, reached at the
    position."""
    g = reach.grid
    t = np.degrees(np.arccos(np.clip(g.rotations[:, 2, 2], -1, 1)))
    s = np.degrees(mp.spin_angle(g.rotations))
    want = set(np.flatnonzero((t <= tilt + 1e-6) & (np.abs(s) <= spin + 1e-6)).tolist())
    by_pos: dict[int, set[int]] = {}
    for c in reach.grid_cells.tolist():
        by_pos.setdefault(c // g.n_orientations, set()).add(c % g.n_orientations)
    return {p for p, o in by_pos.items() if want <= o}


@pytest.mark.parametrize(("tilt", "spin"), [(0.0, 0.0), (22.5, 0.0), (22.5, 30.0), (45.0, 30.0), (90.0, 60.0)])
def test_the_dexterous_workspace_is_where_every_orientation_of_the_set_is_reached(lattice_reach, tilt, spin):
    d = lattice_reach.dexterous(tilt, spin)
    g = lattice_reach.grid
    got = {int(k) for k in np.flatnonzero((g.positions[:, None, :] == d["p"][None]).all(axis=2).any(axis=1))}
    assert got == _brute_dexterous(lattice_reach, tilt, spin) and d["positions"] == len(got)
    if tilt == 0.0 and spin == 0.0:  # one orientation: the constant-orientation workspace of the upright object
        c = lattice_reach.constant_orientation(0.0, 0.0)
        assert c["positions"] == d["positions"] and (c["tilt"], c["spin"]) == (0.0, 0.0)
    if tilt == 90.0:  # past what the hand reaches (45 deg): no position holds all of them
        assert d["positions"] == 0


def test_the_dexterous_workspace_shrinks_as_the_set_grows_and_the_grid_refuses_what_it_cannot_see(lattice_reach):
    sizes = [lattice_reach.dexterous(t, s)["positions"] for t, s in ((0, 0), (22.5, 0), (22.5, 30), (45, 30))]
    assert sizes == sorted(sizes, reverse=True) and sizes[0] > sizes[1] > 0  # measured: 93, 24, 0, 0
    grid = mp.reachable(SYMMETRIC_HAND, grid=COARSE, kp=KP, method="grid", rays=0)
    assert grid.dexterous(22.5, 0)["positions"] == lattice_reach.dexterous(22.5, 0)["positions"]
    with pytest.raises(ParameterError, match="past the grid 'coarse'"):
        grid.dexterous(60, 30)
    c = lattice_reach.constant_orientation(20.0, 10.0, 5.0)  # the nearest lattice orientation
    assert (c["tilt"], c["azimuth"], c["spin"]) == pytest.approx((22.5, 0.0, 0.0), abs=1e-9)


def test_cli_reach_gives_the_dexterous_and_constant_orientation_workspaces(capsys, lattice_reach, tmp_path):
    png = tmp_path / "reach.png"
    code, out, err = run_cli(capsys, "reach", "--grid", "coarse", "--method", "lattice", "--check", "0",
                             "--dexterous", "tilt=22.5,spin=0", "--orientation", "tilt=0,spin=0", "--json")  # fmt: skip
    assert code == 0, err
    data = json.loads(out)
    want = lattice_reach.dexterous(22.5, 0)
    assert data["dexterous"]["positions"] == want["positions"] > 0 and data["dexterous"]["orientations"] == 7
    assert data["dexterous"]["volume"] == pytest.approx(want["volume"])
    assert data["constant_orientation"]["positions"] == lattice_reach.constant_orientation()["positions"]
    code, out, err = run_cli(capsys, "reach", "--grid", "coarse", "--method", "lattice", "--check", "0",
                             "--dexterous", "tilt=22.5,spin=0", "--plot", str(png))  # fmt: skip
    assert code == 0, err
    assert f"dexterous (tilt <= 22.5, |spin| <= 0 deg, 7 orientations) {want['positions']:,} positions" in out
    assert png.read_bytes()[:4] == b"\x89PNG"
    for bad, needle in (("tilt=200,spin=0", "tilt = 200 is outside the allowed range [0, 180]"),
                        ("tilt=20", "lacks spin=DEG"),
                        ("roll=3,spin=1", "is not one of tilt=DEG, spin=DEG")):  # fmt: skip
        code, out, err = run_cli(capsys, "reach", "--grid", "coarse", "--dexterous", bad)
        assert code == 2 and needle in err and len(err.strip().splitlines()) == 1, err


def test_the_lattices_own_cap_is_said(monkeypatch):
    """Where the lattice may not grow (its pose cap), the sides the set still touches are named
    ``capped``, and their ends ``lattice cap``, not a limit of the hand."""
    from handsynth.manipulate import lattice

    monkeypatch.setattr(lattice, "MAX_LATTICE_POSES", COARSE.n_poses + 1)
    r = mp.reachable(SYMMETRIC_HAND, grid=COARSE, kp=KP, method="lattice", check=0)
    lat = r.lattice
    assert lat.rounds == 1 and lat.lattice.n_poses == COARSE.n_poses and "below" in lat.capped
    assert lat.limits["-z"] == {"lattice cap": lat.limits["-z"]["lattice cap"]}
    assert set(lat.cells.tolist()) == set(mp.reachable(SYMMETRIC_HAND, grid=COARSE, kp=KP, method="grid",
                                                       rays=0).grid_cells.tolist())  # fmt: skip


def test_the_orientations_grow_only_within_180_degrees_and_a_grid_without_spacing_is_refused():
    """A grid whose tilt spacing (25 deg) does not divide 180 grows its tilt rings while one more
    stays within 180 degrees, and ends (no endless growth); a grid with no tilt rings or one spin
    has no orientation spacing to grow at: one line."""
    from handsynth.manipulate.lattice import _touching

    odd = PoseGrid("odd", step=0.1, n_tilt=2, max_tilt=math.radians(50), n_spin=3, max_spin=math.radians(35))
    top = LatticeGrid.around(odd, tilt_rings=5, spins=4)  # tilt to 175 deg, spin to +-175 deg: no step more fits
    tilt, _, spin = top.orientation_angles
    edge = np.flatnonzero((tilt >= tilt.max() - 1e-9) | (np.abs(spin) >= np.abs(spin).max() - 1e-9))
    touch = _touching(top, edge)
    assert math.degrees(tilt.max()) == pytest.approx(175) and not touch["tilt"] and not touch["spin"]
    r = mp.reachable(SYMMETRIC_HAND, grid=odd, kp=KP, method="lattice", check=0)
    tilt, _, spin = r.lattice.lattice.orientation_angles
    assert tilt.max() <= math.pi and np.abs(spin).max() <= math.pi and r.lattice.rounds <= 5
    with pytest.raises(ParameterError, match="needs n_tilt >= 1 and n_spin >= 3"):
        mp.reachable(SYMMETRIC_HAND, grid=PoseGrid("flat", step=0.1, n_tilt=0, n_spin=1), kp=KP, method="lattice")


def test_the_boundary_cells_are_reached_by_the_models_path_and_by_mujocos_object(lattice_reach):
    """Issue 30 item 6, by something that is not us: in each of the nine directions the reached
    cell farthest that way (its coordinate, tilt or spin the set's extreme, counted here from the
    cells' poses) is the end of the model's continuation path from the grasp (path_to), and the
    path's commands replayed in MuJoCo bring the object within 2 % L and 2 deg of the cell
    (benchmarks/replay_lattice.py runs 10 cells a direction on the paper grid)."""
    from handsynth.hands.actuation import INDEPENDENT
    from handsynth.manipulate.lattice import DIRECTIONS, chain, extreme_cells

    r = lattice_reach
    lat = r.lattice
    tilt = np.degrees(np.arccos(np.clip(r.R[:, 2, 2], -1, 1)))
    spin = np.degrees(mp.spin_angle(r.R))
    key = {"+x": r.p[:, 0], "-x": -r.p[:, 0], "+y": r.p[:, 1], "-y": -r.p[:, 1], "+z": r.p[:, 2], "-z": -r.p[:, 2],
           "tilt": tilt, "+spin": spin, "-spin": -spin}  # fmt: skip
    ends = {}
    for d in DIRECTIONS:
        (k,) = extreme_cells(lat, d, 1)
        assert key[d][k] == pytest.approx(key[d].max(), abs=1e-9), d
        traj = mp.path_to(SYMMETRIC_HAND, r, int(k), params=SYMMETRIC_PARAMS, steps=25)
        # the check's confirmed path (the fixture checks every cell), from the grasp straight on
        assert traj.stop == "end of path" and traj.steps == 25 * (len(chain(lat, int(k), confirmed=True)) - 1), d
        assert np.abs(traj.p[-1] - r.p[k]).max() < 1e-6 and np.abs(traj.R[-1] - r.R[k]).max() < 1e-6, d
        ends[d] = traj
    pytest.importorskip("mujoco", reason="mujoco (the sim extra): make test installs it")
    from handsynth.interop.mujoco_replay import replay_path

    for d in ("+x", "-x", "-y", "-z", "tilt", "+spin"):  # six of the nine, as the benchmark replays them
        res = replay_path(SYMMETRIC_HAND, ends[d], SYMMETRIC_PARAMS, DEFAULT_OPTIONS, KP, INDEPENDENT,
                          seconds_per_step=0.03, contacts="rigid", tip_radius=0.001)  # fmt: skip
        assert res.pos_error[-1] <= 0.02 and math.degrees(res.angle_error[-1]) <= 2.0, (d, res.pos_error[-1])
    with pytest.raises(ParameterError, match=r"k = 100000 is outside the allowed range \[0, "):
        mp.path_to(SYMMETRIC_HAND, r, 100_000)


def test_the_held_cells_the_set_leaves_out_are_walled_off_by_failing_poses(lattice_reach):
    """Issue 30 item 6: every held cell of the lattice outside the set is found (counted here from
    the engine's held poses), its island holds no reached cell, the island's lattice neighbours
    that are not held fail the path checks (re-run here by the reference statics' reasons), and a
    direct continuation path from the nearest reached cell does not arrive."""
    from handsynth.engines import workspace
    from handsynth.manipulate.lattice import _expand
    from handsynth.manipulate.reach import _System

    r = lattice_reach
    L = r.lattice.lattice
    res = workspace(SYMMETRIC_HAND, SYMMETRIC_PARAMS, L, DEFAULT_OPTIONS, engine="numpy")
    idx = res.kinematics.pose_index[res.under]
    valid = np.zeros(L.n_poses, bool)
    valid[idx[res.stability().held(KP)]] = True
    outside = np.flatnonzero(valid & ~np.isin(np.arange(L.n_poses), r.lattice.cells))
    found = mp.left_out(SYMMETRIC_HAND, r, 20, params=SYMMETRIC_PARAMS)
    assert 1 <= len(outside) <= 20 and {x["cell"] for x in found} == set(outside.tolist())
    from handsynth.hands.actuation import INDEPENDENT
    from handsynth.manipulate.checks import _validate

    sys = _System(SYMMETRIC_HAND, SYMMETRIC_PARAMS, DEFAULT_OPTIONS, KP, INDEPENDENT, "numpy", rolling=False)
    for x in found:
        assert x["cell"] not in set(r.lattice.cells.tolist()) and not x["direct"]["arrived"]
        nb, _ = _expand(np.array([x["cell"]]), L.n_orientations, *L.neighbours)
        wall = nb[~valid[nb]]
        v = _validate(sys, L.positions[wall // L.n_orientations], L.rotations[wall % L.n_orientations], np.zeros(6))
        assert (v["reason"] != "").all() and sum(x["wall"].values()) <= x["wall_cells"]
        assert x["wall"] and "held (not connected on the lattice)" not in x["wall"]
        assert x["cells"] >= 1 and x["wall_cells"] >= len(wall) > 0


def test_the_lattices_progress_names_its_stages_and_counts_the_check_cell_by_cell():
    """Issue 39 item 16: the bar counted the lattice's rounds as "rays" and stood still through the
    check. Its stages are named (rounds, then cells), the check's counts reach the number of cells
    checked, and the bar draws the check's unit."""
    import io

    from handsynth.progress import ProgressBar

    class Recorder(ProgressBar):
        def __init__(self):
            super().__init__("reach", "rays", enabled=True, stream=io.StringIO())
            self.calls = []

        def __call__(self, done, total):
            self.calls.append((self.label, self.unit, done, total))
            super().__call__(done, total)

    bar = Recorder()
    r = mp.reachable(SYMMETRIC_HAND, grid=COARSE, kp=KP, method="lattice", check=60, progress=bar)
    bar.close()
    check = [c for c in bar.calls if c[0] == "reach check"]
    assert {c[1] for c in check} == {"cells"} and [c for c in bar.calls if c[0] == "reach lattice"]
    done = [c[2] for c in check]
    assert done == sorted(done) and len(done) >= r.lattice.checked - 1  # one call a cell tried, in order
    assert check[-1][2] == check[-1][3] >= r.lattice.checked - 1
    assert all(d <= t for _, _, d, t in check)
    assert "reach check [" in bar.stream.getvalue() and " cells " in bar.stream.getvalue()
