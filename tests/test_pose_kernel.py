"""The one compiled pose routine (``engines.pose_kernel``, issue 27) against the NumPy model,
pose by pose: the contacts, distal joints, joint angles, inward normals, ``g_ij`` and ``J_p``.
Every compiled kernel builds on it, so a change of the contact model is checked here first."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

import handsynth as hs
from handsynth import ModelOptions
from handsynth.engines._numba_cache import kernels
from handsynth.engines.packing import _MODES, pack_geometry
from handsynth.model import jacobian as jac
from handsynth.model.kinematics import contact_normals, contact_points, solve_fingers
from handsynth.model.stability import object_jacobian
from tests.test_stability import HANDS

from .conftest import kinematic_poses

kernels()  # the cache folder chosen before the kernel module is imported
from handsynth.engines import pose_kernel as pk  # noqa: E402


@njit(cache=False)
def _solve(geo, mode, p, Rc, Nc, V, J, status):
    for k in range(p.shape[0]):
        status[k] = pk.solve_pose(geo, mode, p[k, 0], p[k, 1], p[k, 2], Rc[k], Nc[k], 2, V[k], J[k])
        if status[k] != pk.POSE_SINGULAR:
            pk.pose_jacobian(p[k, 0], p[k, 1], p[k, 2], V[k], J[k])


@pytest.mark.parametrize("name", sorted(HANDS))
def test_the_pose_routine_is_the_numpy_model_pose_by_pose(name):
    hand, _ = HANDS[name]
    options = ModelOptions()
    h = hs.Hand.from_design(hand) if isinstance(hand, hs.HandDesign) else hand
    p, R = kinematic_poses(h, n=120)
    offsets = np.ascontiguousarray(contact_points(h, np.zeros((len(p), 3)), R))
    normals = np.ascontiguousarray(contact_normals(h, R, offsets))
    V = np.zeros((len(p), pk.NV_POSE, 3))
    J = np.zeros((len(p), pk.NJ_POSE, 6))
    status = np.zeros(len(p), np.int64)
    _solve(pack_geometry(h, options), _MODES[options.theta1_mode], np.ascontiguousarray(p), offsets, normals, V, J,
           status)  # fmt: skip
    sol = solve_fingers(h, options, p, R)
    assert (status != pk.POSE_UNREACHED).all()  # kinematic poses: every finger passes
    assert np.allclose(V[:, pk.V_C : pk.V_C + 3], sol.c, atol=1e-12)
    assert np.allclose(V[:, pk.V_B : pk.V_B + 3], sol.b, atol=1e-12)
    assert np.allclose(V[:, pk.V_TH : pk.V_TH + 3], sol.q, atol=1e-10)
    assert np.allclose(V[:, pk.V_W : pk.V_W + 3], sol.w, atol=1e-12)
    assert np.allclose(V[:, pk.V_N : pk.V_N + 3], -sol.normal, atol=1e-12)  # inward
    Jf = jac.finger_jacobians(h, sol.q, sol.b, sol.c, sol.w)
    singular = (np.abs(np.linalg.det(Jf)) < options.finger_tol).any(axis=1)
    assert ((status == pk.POSE_SINGULAR) == singular).all() and (~singular).sum() >= 30
    ok = ~singular
    V, J, p, sol_c = V[ok], J[ok], p[ok], sol.c[ok]
    G = jac.finger_wrenches(Jf[ok])
    ours = np.stack([V[:, pk.V_G + 3 * i : pk.V_G + 3 * i + 3].swapaxes(1, 2) for i in range(3)], axis=1)
    assert np.allclose(ours, G, rtol=1e-9, atol=1e-9)
    Jp = object_jacobian(G, sol_c - p[:, None, :])
    assert np.allclose(J[:, pk.J_P : pk.J_P + 9], Jp, rtol=1e-9, atol=1e-9)
    s = J[:, pk.J_S : pk.J_S + 9]  # s_ij = (g_ij, c_i x g_ij)
    assert np.allclose(s[:, :, 3:], np.cross(np.repeat(sol_c, 3, axis=1), s[:, :, :3]), atol=1e-12)


def test_a_pose_out_of_reach_is_said_so():
    h = hs.Hand.from_design(hs.SYMMETRIC_HAND)
    options = ModelOptions()
    p = np.array([[0.0, 0.0, 5.0]])  # far above the palm
    R = np.eye(3)[None]
    offsets = np.ascontiguousarray(contact_points(h, np.zeros((1, 3)), R))
    normals = np.ascontiguousarray(contact_normals(h, R, offsets))
    V, J, status = np.zeros((1, pk.NV_POSE, 3)), np.zeros((1, pk.NJ_POSE, 6)), np.zeros(1, np.int64)
    _solve(pack_geometry(h, options), _MODES[options.theta1_mode], p, offsets, normals, V, J, status)
    assert status[0] != pk.POSE_OK
