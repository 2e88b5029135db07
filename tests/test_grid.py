import math

import numpy as np
import pytest

from handsynth import PAPER_GRID, ParameterError, PoseGrid, get_grid
from handsynth.report.paper import paper_numbers


def test_paper_grid_counts_exact():
    g = PAPER_GRID
    assert (g.n_positions, g.n_orientations, g.n_poses) == (4879, 305, 1_488_095)
    num = paper_numbers()["grid"]
    assert (g.n_positions, g.n_orientations, g.n_poses) == (num["positions"], num["orientations"], num["poses"])


def test_paper_grid_positions_layout():
    pos = PAPER_GRID.positions
    zs = np.unique(np.round(pos[:, 2], 9))
    assert len(zs) == 17 and zs[0] == pytest.approx(0.2) and zs[-1] == pytest.approx(1.0)
    radii = np.hypot(pos[:287, 0], pos[:287, 1])
    assert radii.max() == pytest.approx(0.65)
    assert np.count_nonzero(np.isclose(radii, 0.05)) == 3
    assert np.count_nonzero(np.isclose(radii, 0.65)) == round(13 * math.pi)


@pytest.mark.parametrize("name", ["paper", "paper-ryrx", "fig5-1", "coarse"])
def test_orientations_are_rotations_and_k_axis_tilted(name):
    g = get_grid(name)
    R = g.rotations
    assert np.allclose(R @ np.swapaxes(R, 1, 2), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(R), 1.0)
    k = R[:, :, 2]
    tilt = np.arccos(np.clip(k[:, 2], -1, 1))
    assert tilt.max() <= g.max_tilt + 1e-9


def test_tilt_parameterization_k_axis():
    theta, phi = PAPER_GRID.directions
    k = PAPER_GRID.rotations.reshape(61, 5, 3, 3)[:, 0, :, 2]
    expect = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1)
    assert np.allclose(k, expect)


def test_figure5_grids_orientation_counts_exact():
    published = paper_numbers()["figure5"]
    names = ["fig5-1", "fig5-2", "fig5-3", "paper", "fig5-4", "fig5-5", "fig5-6"]
    for name, row in zip(names, published, strict=True):
        g = get_grid(name)
        assert g.step == pytest.approx(row["step"])
        assert g.n_orientations == row["orientations"]
        # Position counts: the ring rule reproduces 4,879 exactly; the others within 2.5 %.
        assert abs(g.n_positions - row["positions"]) / row["positions"] < 0.025


def test_pose_numbering_position_major():
    g = get_grid("tiny")
    p, R = g.poses(0, g.n_poses)
    k = 7 * g.n_orientations + 3
    assert np.array_equal(p[k], g.positions[7])
    assert np.array_equal(R[k], g.rotations[3])


def test_bad_grid():
    with pytest.raises(ParameterError, match="step"):
        PoseGrid(step=0.0)
    with pytest.raises(ParameterError, match="n_spin"):
        PoseGrid(n_spin=4)
    with pytest.raises(ParameterError, match="allowed: paper"):
        get_grid("huge")


def test_rotation_ryrx_against_matrices_built_by_hand():
    """``Ry(theta sin phi) Rx(theta cos phi)``: the product written out by hand; the other
    order ``Rx Ry`` differs in every off-diagonal corner."""
    from handsynth.grid import rotation_ryrx

    theta, phi = 0.7, 0.9
    a, b = theta * math.sin(phi), theta * math.cos(phi)
    ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    by_hand = np.array([[ca, sa * sb, sa * cb], [0.0, cb, -sb], [-sa, ca * sb, ca * cb]])
    got = rotation_ryrx(np.array([theta]), np.array([phi]))[0]
    assert np.allclose(got, by_hand, atol=1e-15)
    # pure cases: phi = 0 is Rx(theta), phi = pi/2 is Ry(theta)
    t = 0.4
    rx = np.array([[1, 0, 0], [0, math.cos(t), -math.sin(t)], [0, math.sin(t), math.cos(t)]])
    ry = np.array([[math.cos(t), 0, math.sin(t)], [0, 1, 0], [-math.sin(t), 0, math.cos(t)]])
    assert np.allclose(rotation_ryrx(np.array([t]), np.array([0.0]))[0], rx)
    assert np.allclose(rotation_ryrx(np.array([t]), np.array([math.pi / 2]))[0], ry, atol=1e-15)


def test_rotation_tilt_against_matrices_built_by_hand():
    from handsynth.grid import rotation_tilt

    # A quarter turn toward azimuth 0 is a quarter turn about y: z goes to x.
    quarter = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    assert np.allclose(rotation_tilt(np.array([math.pi / 2]), np.array([0.0]))[0], quarter, atol=1e-15)
    # toward azimuth pi/2 it is a quarter turn about -x: z goes to y.
    quarter_y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
    assert np.allclose(rotation_tilt(np.array([math.pi / 2]), np.array([math.pi / 2]))[0], quarter_y, atol=1e-15)
