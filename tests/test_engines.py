import math

import numpy as np
import pytest

from handsynth import HandDesign, ManipulationParams, ModelOptions, ParameterError, evaluate, get_grid, workspace


def _mirror_map(grid):
    """Index of the mirror image (y -> -y) of every pose of the grid."""
    M = np.diag([1.0, -1.0, 1.0])
    pos = grid.positions
    key = {tuple(np.round(x, 9)): k for k, x in enumerate(pos)}
    pos_m = np.array([key[tuple(np.round(M @ x, 9))] for x in pos])
    R = grid.rotations
    keyR = {tuple(np.round(r, 9).ravel()): k for k, r in enumerate(R)}
    # The mirrored pose M R M carries contact 2 where contact 3 was (beta -> -beta).
    rot_m = np.array([keyR[tuple(np.round(M @ r @ M, 9).ravel())] for r in R])
    n_o = grid.n_orientations
    k = np.arange(grid.n_poses)
    return pos_m[k // n_o] * n_o + rot_m[k % n_o]


@pytest.mark.parametrize("grid_name", ["coarse", "tiny"])
@pytest.mark.parametrize("mode", ["toward", "front"])
def test_mirror_symmetry_pose_by_pose(skewed, grid_name, mode):
    grid = get_grid(grid_name)
    res = workspace(skewed, ManipulationParams(Kr=7, Tr=0.9), grid, ModelOptions(theta1_mode=mode))
    mirror = _mirror_map(grid)
    for kind in ("kinematic", "fully_actuated", "under_actuated"):
        m = res.mask(kind)
        assert m.any()
        assert np.array_equal(m, m[mirror])


def test_evaluate_many_params_matches_one_by_one(skewed):
    grid = get_grid("coarse")
    plist = [ManipulationParams(Kr=kr, Tr=tr) for kr in (0.5, 4, 70) for tr in (0.6, 1.0)]
    many = evaluate(skewed, plist, grid)
    for prm, res in zip(plist, many, strict=True):
        one = workspace(skewed, prm, grid)
        assert np.array_equal(one.under, res.under)
        assert res.kinematics is many[0].kinematics


def test_result_accessors(symmetric):
    grid = get_grid("coarse")
    res = workspace(symmetric, ManipulationParams(), grid)
    assert res.kinematic >= res.fully_actuated >= res.under_actuated > 0
    assert res.mask("under_actuated").sum() == res.under_actuated
    assert not (res.mask("under_actuated") & ~res.mask("fully_actuated")).any()
    c = res.centroid("fully_actuated")
    assert abs(c[1]) < 1e-9  # mirror symmetry
    pos, n = res.positions_count("kinematic")
    assert n.sum() == res.kinematic and (n <= grid.n_orientations).all()
    assert (res.motor_torque() > 0).all()
    assert np.isnan(res.kinematics.kappa[~res.kinematics.fully]).all()
    assert (res.kinematics.kappa[res.kinematics.fully] >= 1).all()
    with pytest.raises(ValueError, match="kind"):
        res.mask("partly")


def test_singular_palm_equals_object_centre_excluded():
    # Pr = Or: at the centre positions with the object level, every fingertip lies above
    # its base (zero horizontal reach) and J_fi is singular (§6).
    d = HandDesign(Pr=0.8, l=0.5, Or=0.8)
    grid = get_grid("coarse")
    res = workspace(d, ManipulationParams(), grid)
    centre = np.flatnonzero(np.abs(grid.positions[:, :2]).sum(axis=1) < 1e-12)
    level = 0  # orientation 0: theta = 0, psi = -max_spin; find the untilted, unspun one
    level = int(np.flatnonzero([np.allclose(r, np.eye(3)) for r in grid.rotations])[0])
    poses = centre * grid.n_orientations + level
    kin = res.mask("kinematic")[poses]
    assert kin.any()
    assert not res.mask("fully_actuated")[poses].any()


def test_chunking_does_not_change_result(skewed):
    from handsynth.engines.numpy_engine import evaluate as np_eval

    grid = get_grid("coarse")
    prm = [ManipulationParams()]
    a = np_eval(skewed, prm, grid, ModelOptions(), chunk=1000)[0]
    b = np_eval(skewed, prm, grid, ModelOptions(), chunk=1 << 20)[0]
    assert np.array_equal(a.mask(), b.mask()) and np.array_equal(a.kinematics.pose_index, b.kinematics.pose_index)


def test_unknown_engine():
    with pytest.raises(ParameterError, match="engine"):
        workspace(engine="gpu")


def test_centroids_and_counts_kept_per_result_and_right(symmetric):
    """The results of one call share their kinematics; the memoized counts and centroids
    must still be each parameter set's own (checked against the whole-grid masks)."""
    grid = get_grid("coarse")
    many = evaluate(symmetric, [ManipulationParams(Kr=0.5, Tr=0.6), ManipulationParams(Kr=70, Tr=1.2)], grid)
    assert many[0].under_actuated != many[1].under_actuated
    for res in many * 2:  # twice: the second time from the memo
        for kind in ("kinematic", "fully_actuated", "under_actuated"):
            held = res.mask(kind).reshape(len(grid.positions), grid.n_orientations).sum(axis=1)
            expected = [math.fsum(held * grid.positions[:, j]) / held.sum() for j in range(3)]
            assert np.allclose(res.centroid(kind), expected, rtol=0, atol=1e-14)
            assert res.counts()[kind] == held.sum()
    assert not np.allclose(many[0].centroid(), many[1].centroid())
    c = many[0].centroid()
    c[0] = 99.0  # a copy: the kept one does not change
    assert many[0].centroid()[0] != 99.0
    with pytest.raises(ValueError, match="read-only"):
        many[0].under[0] = True  # what the memo was computed from cannot change under it
    with pytest.raises(ValueError, match="read-only"):
        many[0].kinematics.fully[0] = False


def test_a_result_shows_and_plots_itself(tmp_path):
    """In a notebook (issue 21): ``_repr_html_`` gives the design, the counts and, on the paper
    grid for a published design, the paper's counts (from the paper's table) and the
    difference; ``plot()`` the matplotlib figure (and a file), ``figure()`` the Plotly one."""
    import tomllib
    from importlib import resources

    import handsynth as hs

    sym = tomllib.loads(resources.files("handsynth").joinpath("data/paper-numbers.toml").read_text())["symmetric"]
    res = hs.workspace(hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS)  # the paper grid
    page = res._repr_html_()
    assert f"{sym['fa']:,}" in page and f"{sym['ua']:,}" in page and f"{res.under_actuated:,}" in page
    assert f"{(res.fully_actuated - sym['fa']) / sym['fa']:+.1%}" in page and "published design symmetric" in page
    coarse = hs.workspace(hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, grid=hs.get_grid("coarse"))
    assert "paper" not in coarse._repr_html_().replace("paper's", "")
    fig = coarse.plot(tmp_path / "ws.png")
    assert (tmp_path / "ws.png").read_bytes()[:4] == b"\x89PNG" and len(fig.axes) == 2  # the cloud and its colour bar
    pytest.importorskip("plotly", reason="Plotly (the viz extra) is not installed: pip install -e '.[viz]'")
    assert len(coarse.figure().data) == 13 and len(coarse.figure(kp=80).data) == 19
