"""The fast engine agrees with the NumPy reference engine pose by pose."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handsynth import HandDesign, JointLimits, ManipulationParams, ModelOptions, evaluate, get_grid
from handsynth.paper import paper_cases

PARAMS = [ManipulationParams(Kr=kr, Tr=tr, mu=mu) for kr, tr, mu in [(4, 0.8, 0.7), (7, 0.9, 0.7), (70, 1.2, 0.3)]]

DESIGNS = [c.design for c in paper_cases()] + [
    HandDesign(Pr=1.0, l=0.5, Or=1.0),  # Pr = Or: singular at the centre (§6)
    HandDesign(Pr=0.6, l=0.35, Or=0.6, alpha=0.7, beta=1.4),
    HandDesign(Pr=0.8, l=0.5, Or=1.2),  # object wider than the palm
]

OPTIONS = {
    "paper": ModelOptions(),
    "front": ModelOptions(theta1_mode="front"),
    "any": ModelOptions(theta1_mode="any"),
    "stated": ModelOptions(limits=JointLimits.preset("stated")),
    "custom": ModelOptions(
        limits=JointLimits(theta1=(-1.0, 1.0), theta2=(-0.3, 1.2), theta3=(0.2, 2.5)),
        contact_angle=math.radians(110),
        spring_rest=(-math.pi / 2, 0.1),
    ),
}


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


@pytest.mark.parametrize("name", list(OPTIONS))
def test_fast_equals_reference_all_conventions_with_detail(name):
    grid = get_grid("coarse")
    design = HandDesign(Pr=1.25, l=0.45, Or=0.4, alpha=1.2, beta=0.9)
    fast = evaluate(design, PARAMS, grid, OPTIONS[name], engine="fast", detail=True)
    ref = evaluate(design, PARAMS, grid, OPTIONS[name], engine="numpy", detail=True)
    assert ref[0].kinematic > 0
    _assert_same(fast, ref)


def test_fast_detail_false_keeps_counts_drops_arrays():
    grid = get_grid("tiny")
    res = evaluate(HandDesign(), PARAMS[:1], grid, engine="fast", detail=False)[0]
    assert res.tau_a is None and res.kinematics.q is None and res.kinematics.kappa is None
    assert res.summary()["torque_median"] > 0


@settings(max_examples=25, deadline=None)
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
    r = ref[0]
    assert r.kinematic >= r.fully_actuated >= r.under_actuated
