import math

import numpy as np
import pytest

from handsynth import HandDesign, ManipulationParams, ModelOptions, get_grid, workspace
from handsynth.model import jacobian as jac
from handsynth.model import statics
from handsynth.model.kinematics import solve_fingers


def _jacobians(design, p, R):
    sol = solve_fingers(design, ModelOptions(), p, R)
    Jf = jac.finger_jacobians(design, sol.q, sol.b, sol.c)
    G = jac.finger_wrenches(Jf)
    return sol, G, jac.system_jacobian_T(G, sol.c)


def _solve_ua(design, params, p, R):
    sol, G, JT = _jacobians(design, p, R)
    JaT = jac.actuation_jacobian_T(JT, params.Tr)
    u, v = statics.spring_rhs(JT, sol.q, params.k2, ModelOptions())
    tau_a, _ = statics.solve_actuation(JaT, u + params.Kr * v, 1e-9)
    tau = statics.joint_torques(tau_a, sol.q, params, ModelOptions())
    f = statics.fingertip_forces(G, tau)
    return sol, JT, tau_a, tau, f


@pytest.mark.parametrize("z", [0.35, 0.5, 0.65, 0.8])
@pytest.mark.parametrize(("Kr", "Tr"), [(7.0, 0.9), (4.0, 0.6), (0.5, 1.2), (20.0, 0.5)])
def test_symmetric_central_pose_closed_form(symmetric, z, Kr, Tr):
    """Level object on the axis of the symmetric hand: by symmetry every fingertip force is
    lambda times the inward normal, the base motors idle, and
    lambda = k2 (Tr th2 - Kr th3) / (d cos(th2 + th3) - Tr dz)."""
    params = ManipulationParams(Kr=Kr, Tr=Tr)
    p = np.array([[0.0, 0.0, z]])
    R = np.eye(3)[None]
    sol, _, tau_a, tau, f = _solve_ua(symmetric, params, p, R)
    th2, th3 = sol.q[0, 0, 1], sol.q[0, 0, 2]
    lam = params.k2 * (Tr * th2 - Kr * th3) / (symmetric.d * math.cos(th2 + th3) - Tr * z)
    n = (p[:, None, :] - sol.c)[0] / symmetric.ro
    assert np.allclose(f[0], lam * n, atol=1e-10)
    assert np.allclose(tau_a[0, 0::2], 0.0, atol=1e-10)
    tendon = lam * z + params.k2 * th2
    assert np.allclose(tau_a[0, 1::2], tendon)
    # The test of the model: accepted exactly when the fingers push and the tendons pull.
    accepted = statics.friction_ok(f, _inward(sol.c, p), 0.7)[0] & statics.tendon_ok(tau_a)[0]
    assert accepted == ((lam > 0) and (tendon > 0))


def _inward(c, p):
    """Inward unit normals of a sphere centred at p."""
    n = p[:, None, :] - c
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def test_friction_cone_hand_made():
    p = np.zeros((1, 3))
    c = np.array([[[1.0, 0, 0], [0, 1.0, 0], [-1.0, 0, 0]]])  # inward normals -x, -y, +x
    push = np.array([[[-1.0, 0.5, 0], [0.3, -1.0, 0], [1.0, 0, 0.69]]])
    n_in = _inward(c, p)
    assert statics.friction_ok(push, n_in, 0.7)[0]
    assert not statics.friction_ok(push, n_in, 0.6)[0]  # 0.69 > 0.6
    assert not statics.friction_ok(-push, n_in, 0.7)[0]  # pulling
    slip = push.copy()
    slip[0, 0] = [-1.0, 0.71, 0]
    assert not statics.friction_ok(slip, n_in, 0.7)[0]


def test_tendon_sign():
    assert statics.tendon_ok(np.array([[-5.0, 0.1, 3.0, 2.0, 0.0, 1.0]]))[0]
    assert not statics.tendon_ok(np.array([[0.0, 0.1, 0.0, -2.0, 0.0, 1.0]]))[0]
    assert not statics.tendon_ok(np.array([[0.0, 0.1, 0.0, 0.0, 0.0, 1.0]]))[0]


@pytest.mark.parametrize("which", ["symmetric", "skewed"])
def test_equilibrium_residual_on_every_accepted_pose(which, request):
    design = request.getfixturevalue(which)
    params = ManipulationParams(Kr=7.0, Tr=0.9)
    grid = get_grid("coarse")
    res = workspace(design, params, grid)
    assert res.under_actuated > 0
    idx = res.pose_indices("under_actuated")
    p, R = grid.poses(0, grid.n_poses)
    p, R = p[idx], R[idx]
    sol, G, JT = _jacobians(design, p, R)
    tau_a = res.tau_a[res.under]
    tau = statics.joint_torques(tau_a, sol.q, params, ModelOptions())
    residual = np.einsum("nkj,nj->nk", JT, tau.reshape(-1, 9))
    scale = np.abs(JT).max(axis=(1, 2)) * np.abs(tau).max(axis=(1, 2))
    assert (np.abs(residual).max(axis=1) <= 1e-9 * scale).all()
    f = statics.fingertip_forces(G, tau)
    # Zero net force and moment on the object, every fingertip pushing, every tendon pulling.
    assert np.allclose(f.sum(axis=1), 0.0, atol=1e-8 * scale.max())
    assert statics.friction_ok(f, _inward(sol.c, p), params.mu).all()
    assert (tau_a[:, 1::2] > 0).all()


def test_kr_linearity(skewed):
    p = np.array([[0.05, 0.02, 0.55]])
    R = get_grid("tiny").rotations[4:5]
    sol, G, JT = _jacobians(skewed, p, R)
    JaT = jac.actuation_jacobian_T(JT, 0.9)
    u, v = statics.spring_rhs(JT, sol.q, 0.5, ModelOptions())
    tu, _ = statics.solve_actuation(JaT, u, 1e-9)
    tv, _ = statics.solve_actuation(JaT, v, 1e-9)
    t7, _ = statics.solve_actuation(JaT, u + 7 * v, 1e-9)
    assert np.allclose(t7, tu + 7 * tv)


def test_k2_scales_torques_not_workspace():
    d = HandDesign(Pr=1.25, l=0.5, Or=0.3)
    grid = get_grid("coarse")
    a = workspace(d, ManipulationParams(Kr=4, Tr=0.8, k2=0.5), grid)
    b = workspace(d, ManipulationParams(Kr=4, Tr=0.8, k2=2.0), grid)
    assert np.array_equal(a.under, b.under)
    sel = a.under
    assert np.allclose(b.tau_a[sel], 4 * a.tau_a[sel])
