"""The fast engine agrees with the NumPy reference engine pose by pose."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handsynth import (
    SYMMETRIC_HAND,
    HandDesign,
    JointLimits,
    ManipulationParams,
    ModelOptions,
    PoseGrid,
    evaluate,
    get_grid,
)
from handsynth.report.paper import paper_cases

PARAMS = [ManipulationParams(Kr=kr, Tr=tr, mu=mu) for kr, tr, mu in [(4, 0.8, 0.7), (7, 0.9, 0.7), (70, 1.2, 0.3)]]

DESIGNS = [c.design for c in paper_cases()] + [
    HandDesign(Pr=1.0, l=0.5, Or=1.0),  # Pr = Or: singular at the centre (§6)
    HandDesign(Pr=0.6, l=0.35, Or=0.6, alpha=0.7, beta=1.4),
    HandDesign(Pr=0.8, l=0.5, Or=1.2),  # object wider than the palm
]

# The product of the conventions (issue 8): every theta1 branch x limit preset (with a
# binding theta1 range) x spring rest angles x contact angle, each with k2 != 0.5 and two Kr
# per Tr, on coarse grids of both orientation parameterizations.
MODES = ["toward", "front", "any"]
LIMITS = {
    "paper": JointLimits.preset("paper"),
    "stated": JointLimits.preset("stated"),
    "theta1-bound": JointLimits(theta1=(-0.3, 0.25), theta2=(-0.3, 1.2), theta3=(0.2, 2.5), name="bound"),
}
RESTS = [(0.0, 0.0), (-math.pi / 2, 0.1)]
CONTACT = [2 * math.pi / 3, math.radians(105)]
PRODUCT_PARAMS = [ManipulationParams(Kr=kr, Tr=tr, k2=k2) for tr, k2 in ((0.8, 0.5), (1.2, 2.5)) for kr in (4, 40)]
GRIDS = {
    "coarse": get_grid("coarse"),
    "coarse-ryrx": PoseGrid("coarse-ryrx", step=0.1, n_tilt=2, n_spin=3, parameterization="ryrx"),
}
SKEWED = HandDesign(Pr=1.25, l=0.45, Or=0.4, alpha=1.2, beta=0.9)


def _assert_same(fast, ref):
    for f, r in zip(fast, ref, strict=True):
        assert np.array_equal(f.kinematics.pose_index, r.kinematics.pose_index)
        assert np.array_equal(f.kinematics.fully, r.kinematics.fully)
        assert np.array_equal(f.under, r.under)
        assert f.counts() == r.counts()
        if r.kinematics.q is not None:
            assert np.allclose(f.kinematics.q, r.kinematics.q, atol=1e-10, equal_nan=True)
            sel = r.kinematics.fully
            assert np.allclose(f.kinematics.kappa[sel], r.kinematics.kappa[sel], rtol=1e-8)
            solved = ~np.isnan(r.tau_a).any(axis=1)
            assert np.array_equal(solved, ~np.isnan(f.tau_a).any(axis=1))
            assert np.allclose(f.tau_a[solved], r.tau_a[solved], rtol=1e-6, atol=1e-9)
            assert np.allclose(f.det_Ja[sel], r.det_Ja[sel], rtol=1e-8)
        both = ~np.isnan(r.torque)
        assert np.array_equal(both, ~np.isnan(f.torque))
        assert np.allclose(f.torque[both], r.torque[both], rtol=1e-6)


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: f"Pr{d.Pr}-l{d.l}-Or{d.Or}-a{d.alpha:.2f}")
def test_fast_equals_reference_coarse(design):
    grid = get_grid("coarse")
    fast = evaluate(design, PARAMS, grid, engine="fast", detail=False)
    ref = evaluate(design, PARAMS, grid, engine="numpy", detail=False)
    _assert_same(fast, ref)


@pytest.mark.parametrize("grid_name", list(GRIDS))
@pytest.mark.parametrize("contact", CONTACT, ids=["120deg", "105deg"])
@pytest.mark.parametrize("rest", RESTS, ids=["rest-up", "rest-flat"])
@pytest.mark.parametrize("limits", list(LIMITS))
@pytest.mark.parametrize("mode", MODES)
def test_fast_equals_reference_product_of_options_with_detail(mode, limits, rest, contact, grid_name):
    design = SYMMETRIC_HAND if limits == "stated" else SKEWED  # the stated limits leave the skewed hand ~nothing
    opts = ModelOptions(theta1_mode=mode, limits=LIMITS[limits], spring_rest=rest, contact_angle=contact)
    grid = GRIDS[grid_name]
    fast = evaluate(design, PRODUCT_PARAMS, grid, opts, engine="fast", detail=True)
    ref = evaluate(design, PRODUCT_PARAMS, grid, opts, engine="numpy", detail=True)
    assert ref[0].kinematic > 0
    _assert_same(fast, ref)


def test_the_theta1_range_binds():
    """The binding range of the product removes poses in every branch: a kernel that
    ignored theta1 limits would disagree with the reference above."""
    for mode in MODES:
        free = ModelOptions(theta1_mode=mode, limits=JointLimits(theta2=(-0.3, 1.2), theta3=(0.2, 2.5)))
        bound = ModelOptions(theta1_mode=mode, limits=LIMITS["theta1-bound"])
        a = evaluate(SKEWED, PRODUCT_PARAMS[:1], GRIDS["coarse"], free, engine="numpy", detail=False)[0]
        b = evaluate(SKEWED, PRODUCT_PARAMS[:1], GRIDS["coarse"], bound, engine="numpy", detail=False)[0]
        assert 0 < b.kinematic < a.kinematic, mode


@pytest.mark.parametrize("contact", [0.0, math.pi / 2, math.pi], ids=["0", "90deg", "pi"])
def test_fast_equals_reference_at_extreme_contact_angles(contact):
    grid = get_grid("coarse")
    opts = ModelOptions(contact_angle=contact)
    fast = evaluate(SYMMETRIC_HAND, PARAMS, grid, opts, engine="fast", detail=True)
    ref = evaluate(SYMMETRIC_HAND, PARAMS, grid, opts, engine="numpy", detail=True)
    _assert_same(fast, ref)


def _angles_on_the_grid(design, opts, grid, finger=0, joint=1):
    """Joint angles that kinematic poses of the grid take, to put a limit exactly on one."""
    res = evaluate(design, PARAMS[:1], grid, opts, engine="numpy", detail=True)[0]
    return np.unique(res.kinematics.q[:, finger, joint])


@pytest.mark.parametrize("joint", [0, 1, 2])
def test_fast_equals_reference_with_limits_exactly_on_poses(joint):
    """Limits placed exactly at angles some grid poses take (and at theta2 = 0, the
    stated preset's edge): both engines apply the one boundary rule the same way."""
    grid = get_grid("coarse")
    base = ModelOptions()
    angles = _angles_on_the_grid(SKEWED, base, grid, joint=joint)
    lo, hi = angles[len(angles) // 4], angles[3 * len(angles) // 4]
    ranges = [(-math.inf, math.inf), (-math.pi / 2, math.pi / 2), (0.0, math.pi)]
    ranges[joint] = (float(lo), float(hi))
    opts = ModelOptions(limits=JointLimits(*ranges))
    fast = evaluate(SKEWED, PARAMS, grid, opts, engine="fast", detail=True)
    ref = evaluate(SKEWED, PARAMS, grid, opts, engine="numpy", detail=True)
    assert 0 < ref[0].kinematic < evaluate(SKEWED, PARAMS[:1], grid, base, engine="numpy", detail=False)[0].kinematic
    _assert_same(fast, ref)


def test_stated_limits_agree_on_the_paper_grid_edge():
    """The stated preset's theta2 = 0 edge: poses exactly on it (the old 81 vs 85 case)."""
    grid = get_grid("coarse")
    opts = ModelOptions(limits=JointLimits.preset("stated"))
    fast = evaluate(SYMMETRIC_HAND, PARAMS, grid, opts, engine="fast", detail=False)
    ref = evaluate(SYMMETRIC_HAND, PARAMS, grid, opts, engine="numpy", detail=False)
    ref_q = evaluate(SYMMETRIC_HAND, PARAMS[:1], grid, opts, engine="numpy", detail=True)[0].kinematics.q
    assert (np.abs(ref_q[:, :, 1]) < 1e-12).any()  # some poses sit on theta2 = 0
    _assert_same(fast, ref)


@pytest.mark.parametrize("which", ["ja_tol", "finger_tol"])
def test_fast_equals_reference_with_a_binding_singularity_threshold(which):
    """Near-singular poses: the threshold set at a quantile of |det| on this grid, so that
    it removes a third of the poses, which both engines must remove alike."""
    grid = get_grid("coarse")
    ref0 = evaluate(SKEWED, PARAMS[:1], grid, ModelOptions(), engine="numpy", detail=True)[0]
    if which == "ja_tol":
        dets = np.abs(ref0.det_Ja[ref0.kinematics.fully])
    else:
        from handsynth.model import jacobian as jac
        from handsynth.model.kinematics import solve_fingers

        idx = ref0.kinematics.pose_index
        p, R = grid.positions[idx // grid.n_orientations], grid.rotations[idx % grid.n_orientations]
        sol = solve_fingers(SKEWED, ModelOptions(), p, R)
        dets = np.abs(np.linalg.det(jac.finger_jacobians(SKEWED, sol.q, sol.b, sol.c))).min(axis=1)
    tol = float(np.quantile(dets, 0.33))
    opts = ModelOptions(**{which: tol})
    fast = evaluate(SKEWED, PARAMS, grid, opts, engine="fast", detail=True)
    ref = evaluate(SKEWED, PARAMS, grid, opts, engine="numpy", detail=True)
    removed = (ref0.under_actuated - ref[0].under_actuated) if which == "ja_tol" else (
        ref0.fully_actuated - ref[0].fully_actuated)  # fmt: skip
    assert removed > 0.1 * ref0.fully_actuated * (0.3 if which == "ja_tol" else 1)
    _assert_same(fast, ref)


def test_fast_detail_false_keeps_counts_drops_arrays():
    grid = get_grid("tiny")
    res = evaluate(HandDesign(), PARAMS[:1], grid, engine="fast", detail=False)[0]
    assert res.tau_a is None and res.kinematics.q is None and res.kinematics.kappa is None
    assert res.summary()["torque_median"] > 0


@settings(max_examples=25, deadline=None)  # derandomized in CI (conftest.py)
@given(
    Pr=st.floats(0.6, 2.5),
    l=st.floats(0.25, 0.75),
    Or=st.floats(0.2, 1.5),
    alpha=st.floats(0.4, 2.0),
    beta=st.floats(0.4, 2.0),
    Kr=st.floats(0.0, 70.0),
    Tr=st.floats(0.3, 1.5),
)
def test_fast_equals_reference_random_designs(Pr, l, Or, alpha, beta, Kr, Tr):
    design = HandDesign(Pr=Pr, l=l, Or=Or, alpha=alpha, beta=beta)
    params = [ManipulationParams(Kr=Kr, Tr=Tr)]
    grid = get_grid("tiny")
    fast = evaluate(design, params, grid, engine="fast", detail=False)
    ref = evaluate(design, params, grid, engine="numpy", detail=False)
    _assert_same(fast, ref)


@pytest.mark.parametrize("detail", [False, True])
def test_progress_is_real_and_chunking_changes_nothing(detail):
    grid = get_grid("coarse")
    calls = []
    with_bar = evaluate(SKEWED, PARAMS, grid, engine="fast", detail=detail, progress=lambda d, t: calls.append((d, t)))
    plain = evaluate(SKEWED, PARAMS, grid, engine="fast", detail=detail)
    _assert_same(with_bar, plain)
    done = [d for d, _ in calls]
    assert len(calls) >= 30 and all(t == grid.n_poses for _, t in calls)
    assert done == sorted(done) and done[-1] == grid.n_poses
    assert sum(0 < d < grid.n_poses for d in done) >= 28  # steps in between, not 50 % then 100 %
