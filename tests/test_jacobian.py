import numpy as np
import pytest

from handsynth import ModelOptions
from handsynth.model import jacobian as jac
from handsynth.model.kinematics import finger_axes, finger_bases, forward_kinematics, solve_fingers

from .conftest import kinematic_poses

H = 1e-6


def _solve(design, p, R):
    sol = solve_fingers(design, ModelOptions(), p, R)
    return sol, jac.finger_jacobians(design, sol.q, sol.b, sol.c)


@pytest.mark.parametrize("which", ["symmetric", "skewed"])
def test_finger_jacobian_central_differences(which, request):
    design = request.getfixturevalue(which)
    p, R = kinematic_poses(design, n=60)
    sol, Jf = _solve(design, p, R)
    for i in range(3):
        for j in range(3):
            dq = np.zeros(3)
            dq[j] = H
            _, cp = forward_kinematics(design, i, sol.q[:, i] + dq)
            _, cm = forward_kinematics(design, i, sol.q[:, i] - dq)
            assert np.allclose((cp - cm) / (2 * H), Jf[:, i, :, j], atol=1e-7)


def test_finger_determinant_closed_form(skewed):
    p, R = kinematic_poses(skewed, n=60)
    sol, Jf = _solve(skewed, p, R)
    a = finger_bases(skewed)
    for i in range(3):
        e, _, _ = finger_axes(skewed, i, sol.q[:, i, 0])
        r = np.einsum("nk,nk->n", sol.c[:, i] - a[i], e)
        expect = r * skewed.l * skewed.d * np.sin(sol.q[:, i, 2])
        assert np.allclose(np.linalg.det(Jf[:, i]), expect)


def _twist_rows(design, sol, i):
    """Joint twists of finger i as (omega, v_O) with v_O = r x omega for an axis through r."""
    a = finger_bases(design)[i]
    _, _, w = finger_axes(design, i, sol.q[:, i, 0])
    z = np.broadcast_to([0.0, 0.0, 1.0], w.shape)
    points = [np.broadcast_to(a, w.shape), np.broadcast_to(a, w.shape), sol.b[:, i]]
    axes = [z, w, w]
    return [(om, np.cross(r, om)) for om, r in zip(axes, points, strict=True)]


def test_reciprocal_screw_construction_equals_inverse_transpose(skewed):
    """s_ij is the force through c_i with s_ij o $_ik = delta_jk; that is J_fi^{-T}."""
    p, R = kinematic_poses(skewed, n=40)
    sol, Jf = _solve(skewed, p, R)
    G = jac.finger_wrenches(Jf)
    JT = jac.system_jacobian_T(G, sol.c)
    for i in range(3):
        twists = _twist_rows(skewed, sol, i)
        for j in range(3):
            s = JT[:, :, 3 * i + j]
            g, h = s[:, :3], s[:, 3:]
            # A pure force through c_i: moment c_i x g, reciprocal to the contact's spherical joint.
            assert np.allclose(h, np.cross(sol.c[:, i], g))
            for k, (om, vO) in enumerate(twists):
                prod = np.einsum("nk,nk->n", g, vO) + np.einsum("nk,nk->n", h, om)
                assert np.allclose(prod, 1.0 if j == k else 0.0, atol=1e-9)
            # Solving the reciprocity conditions directly gives the same force.
            A = np.stack(
                [
                    np.cross(om, sol.c[:, i] - r_pt)
                    for om, r_pt in zip(
                        [t[0] for t in twists], [finger_bases(skewed)[i]] * 2 + [sol.b[:, i]], strict=True
                    )
                ],
                axis=1,
            )
            rhs = np.zeros((len(p), 3))
            rhs[:, j] = 1.0
            g_direct = np.linalg.solve(A, rhs[..., None])[..., 0]
            assert np.allclose(g_direct, g)


def _rotvec(omega):
    th = np.linalg.norm(omega)
    k = omega / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def test_jacobian_maps_object_twist_to_joint_rates(skewed):
    """J v = q_dot (eq. 3), q_dot by central differences of the inverse kinematics."""
    p, R = kinematic_poses(skewed, n=30, seed=3)
    sol, Jf = _solve(skewed, p, R)
    JT = jac.system_jacobian_T(jac.finger_wrenches(Jf), sol.c)
    rng = np.random.default_rng(1)
    for n in range(len(p)):
        vO, om = rng.normal(size=3), rng.normal(size=3)
        pdot = vO + np.cross(om, p[n])
        qs = []
        for sgn in (1, -1):
            pp = p[n] + sgn * H * pdot
            RR = _rotvec(sgn * H * om) @ R[n]
            qs.append(solve_fingers(skewed, ModelOptions(), pp[None], RR[None]).q[0].reshape(9))
        qdot = (qs[0] - qs[1]) / (2 * H)
        assert np.allclose(JT[n].T @ np.concatenate([vO, om]), qdot, atol=1e-5)


def test_actuation_jacobian_eq11(skewed):
    p, R = kinematic_poses(skewed, n=10)
    sol, Jf = _solve(skewed, p, R)
    JT = jac.system_jacobian_T(jac.finger_wrenches(Jf), sol.c)
    JaT = jac.actuation_jacobian_T(JT, 0.8)
    for i in range(3):
        assert np.array_equal(JaT[:, :, 2 * i], JT[:, :, 3 * i])
        assert np.allclose(JaT[:, :, 2 * i + 1], JT[:, :, 3 * i + 1] + 0.8 * JT[:, :, 3 * i + 2])


def test_condition_number_definition(skewed):
    p, R = kinematic_poses(skewed, n=10)
    sol, Jf = _solve(skewed, p, R)
    JT = jac.system_jacobian_T(jac.finger_wrenches(Jf), sol.c)
    kappa = jac.condition_number(JT)
    lam = np.linalg.eigvalsh(JT @ np.swapaxes(JT, 1, 2))  # (J^T)(J^T)^T = J^T J, 6x6
    assert np.allclose(kappa, lam[:, -1] / lam[:, 0])
    assert (kappa >= 1).all()
