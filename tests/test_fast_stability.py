"""The fast engine's stability kernels against the reference (issue 20): the same decisions
pose by pose (stable, held at several servo stiffnesses) and the same numbers to rounding
(kp*, eigenvalues, modes, margins, weakest directions) on five hands, including ones whose
fingers differ (abduction axis, spring and pulley scales)."""

from __future__ import annotations

import numpy as np
import pytest

import handsynth as hs
from handsynth import ModelOptions
from handsynth.engines.fast_stability import grasp_stability_fast
from handsynth.model.stability import grasp_stability
from tests.test_stability import COARSE, HANDS

KP = 120.0


def _both(hand, params, options=None):
    options = options or ModelOptions()
    res = hs.workspace(hand, params, grid=COARSE, options=options, engine="fast", detail=False)
    idx = res.kinematics.pose_index[res.under]
    n_o = COARSE.n_orientations
    ref = grasp_stability(hand, params, options, COARSE.positions[idx // n_o], COARSE.rotations[idx % n_o], KP)
    fast = grasp_stability_fast(hand, params, options, COARSE, idx, KP, detail=True)
    return ref, fast


def _close(a, b, rtol=1e-9):
    """Equal to ``rtol`` relative (of the larger of 1 and the value), infinities and NaN alike."""
    same = (np.isnan(a) == np.isnan(b)) & (np.isinf(a) == np.isinf(b))
    fin = np.isfinite(a) & np.isfinite(b)
    return bool(same.all() and np.allclose(a[fin], b[fin], rtol=rtol, atol=rtol))


@pytest.mark.parametrize("name", sorted(HANDS))
def test_fast_stability_takes_the_reference_decisions_with_its_numbers(name):
    hand, params = HANDS[name]
    ref, fast = _both(hand, params)
    assert len(ref.stable) >= 30
    assert (fast.stable == ref.stable).all()
    for kp in (0.0, 30.0, 60.0, KP, 500.0):
        assert (fast.held(kp) == ref.held(kp)).all(), kp
    assert _close(fast.kp_star, ref.kp_star)
    assert _close(fast.min_eigenvalue, ref.min_eigenvalue)
    for a, b in ((fast.force_margin, ref.force_margin), (fast.moment_margin, ref.moment_margin),
                 (fast.force_margin_servo, ref.force_margin_servo),
                 (fast.moment_margin_servo, ref.moment_margin_servo)):  # fmt: skip
        assert _close(a, b)
    assert (ref.force_margin_servo > 0).sum() > 10  # the servo margins were exercised
    # The mode, where the smallest eigenvalue is a simple one (else it is not unique): where
    # the two engines' modes differ, the two smallest eigenvalues of H_r must coincide.
    dot = np.abs(np.einsum("ni,ni->n", fast.mode, ref.mode))
    bad = np.flatnonzero(dot < 1 - 1e-8)
    assert len(bad) <= 0.05 * len(dot)
    if len(bad):
        ev = _two_smallest(hand, params, ref_poses(hand, params)[bad])
        assert np.allclose(ev[:, 0], ev[:, 1], rtol=1e-8, atol=1e-8), ev


def ref_poses(hand, params) -> np.ndarray:
    res = hs.workspace(hand, params, grid=COARSE, engine="fast", detail=False)
    return res.kinematics.pose_index[res.under]


def _two_smallest(hand, params, idx) -> np.ndarray:
    from handsynth.model.stability import reduced_hessian
    from handsynth.model.statics import pose_statics

    n_o = COARSE.n_orientations
    p, R = COARSE.positions[idx // n_o], COARSE.rotations[idx % n_o]
    st = pose_statics(hand, params, ModelOptions(), p, R)
    return np.linalg.eigvalsh(reduced_hessian(hand, params, ModelOptions(), st, p)["H_r"])[:, :2]


@pytest.mark.parametrize("name", ["abduction-thumb", "scaled"])
def test_fast_weakest_direction_is_the_references(name):
    """The weakest force direction is the reference's, pose by pose, except where two directions
    tie exactly: the abduction-thumb hand is mirror-symmetric about the x-z plane (thumb at
    gamma = pi, the fingers at +-60 deg), so at a mirror-symmetric pose (``y = 0``, ``M R M = R``,
    ``M = diag(1, -1, 1)``) a weakest direction's mirror image is one too, and which of the two
    an engine names depends on rounding (numpy's and LAPACK's builds). There either one must be
    the reference's."""
    hand, params = HANDS[name]
    ref, fast = _both(hand, params)
    held = ref.force_margin_servo > 0
    assert held.sum() > 10
    a, b = fast.weakest_force_servo[held], ref.weakest_force_servo[held]
    d = np.abs(a - b).max(axis=1)
    mirror = np.array([1.0, -1.0, 1.0])
    idx = hs.workspace(hand, params, grid=COARSE, engine="fast", detail=False)
    idx = idx.kinematics.pose_index[idx.under][held]
    n_o = COARSE.n_orientations
    p, R = COARSE.positions[idx // n_o], COARSE.rotations[idx % n_o]
    symmetric = (np.abs(p[:, 1]) < 1e-12) & np.all(np.abs(R * np.outer(mirror, mirror) - R) < 1e-12, axis=(1, 2))
    assert (d[~symmetric] < 1e-6).mean() >= 0.98, np.sort(d[~symmetric])[-5:]
    d_mirror = np.abs(a * mirror - b).max(axis=1)
    assert (np.minimum(d, d_mirror)[symmetric] < 1e-6).all()


def test_fast_force_control_margins_where_a_pose_is_stable():
    """A soft distal spring and a long pulley (Kr 1, Tr 1.3 on a wide palm) make a few poses
    stable under force control: their margins (kp = 0, no servo terms) agree too."""
    hand, params = hs.HandDesign(Pr=1.5, l=0.5, Or=0.5), hs.ManipulationParams(Kr=1.0, Tr=1.3)
    ref, fast = _both(hand, params)
    assert ref.stable.sum() >= 2 and (fast.stable == ref.stable).all()
    assert (ref.force_margin[ref.stable] > 0).all() and (ref.moment_margin[ref.stable] > 0).all()
    assert _close(fast.force_margin, ref.force_margin) and _close(fast.moment_margin, ref.moment_margin)
    assert np.allclose(np.abs(np.einsum("ni,ni->n", fast.weakest_force, ref.weakest_force))[ref.stable], 1.0)
    assert (fast.kp_star[fast.stable] == 0).all()


def test_fast_stability_boundary_rule_is_the_options():
    """``stability_tol`` enters ``kp*`` in both engines alike (S10: ``H_r + kp P > tol``)."""
    hand, params = HANDS["symmetric"]
    ref, fast = _both(hand, params, ModelOptions(stability_tol=1e-3))
    ref0, fast0 = _both(hand, params)
    assert _close(fast.kp_star, ref.kp_star) and (fast.kp_star > fast0.kp_star).all()


def test_workspace_result_uses_its_engine_and_keeps_the_detail():
    hand, params = HANDS["table3-best"]
    fast = hs.workspace(hand, params, grid=COARSE, engine="fast")
    ref = hs.workspace(hand, params, grid=COARSE, engine="numpy")
    a, b = fast.stability(100.0), ref.stability(100.0)
    assert np.isnan(a.min_eigenvalue).all() and not np.isnan(b.min_eigenvalue).any()
    assert (a.held(100.0) == b.held(100.0)).all() and _close(a.kp_star, b.kp_star)
    c = fast.stability(100.0, detail=True)
    assert _close(c.min_eigenvalue, b.min_eigenvalue)
    assert fast.stability(100.0) is c  # the detailed result serves the plain request
