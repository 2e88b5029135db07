"""Numba kernels of the rolling pads' holding (docs/model.md M9-M10): the fast engine's version of
:func:`handsynth.model.rolling.rolling_hessian` with ``forces`` and of the margins' cone search,
one pose per parallel task and no allocation per pose.

For each pose: the pose solved at the contacts' directions ``nu`` (the pose routine of the
workspace, stability and manipulation kernels, :func:`~handsynth.engines.pose_kernel.solve_pose`,
so the branch choices, limits and contact-angle decisions are the fast engine's); the contacts'
rolling rate per object twist (M7); the twelve neighbours along the rolling motion (the object
moved by ``+-h`` of a twist, the contacts by ``+-h`` of the rate), each solved at its own
contacts; the residual ``g = J_pc^T grad_q E`` and the contact forces ``G_i tau_i`` there. The
central differences give ``K`` and ``dlam``. The reference is the NumPy ``rolling_hessian``; the
tests hold the two to the same numbers.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .manipulation_kernels import _rotate
from .pose_kernel import J_P, NJ_POSE, NV_POSE, POSE_OK, V_G, V_TH, V_W, pose_jacobian, solve_pose
from .stability_kernels import (
    J_DLAM,
    J_DTAU,
    J_RES,
    J_TA,
    NJ,
    NV,
    V_LAM,
    V_N,
    V_T1,
    V_T2,
    _cholesky,
    _critical_stiffness,
    _load_margins,
    _softest_mode,
)


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True, nogil=True)
def rolling_terms(geo, mode, P, R, nu, rho, coef, kax, load, kdiag, rest, h, trs, tol,
                  ok, K, dlam, lam, Jp0, G0, kps, stb, eig, soft):  # fmt: skip
    """Fill, per pose ``n`` of ``P`` (n, 3), ``R`` (n, 3, 3): ``K[n]`` (6, 6, column ``j`` the
    difference along twist ``j``), ``dlam[n]`` (3, 3, 6), ``lam[n]`` (3, 3), ``Jp0[n]`` (9, 6) and
    ``G0[n]`` (3, 3, 3: finger, force axis, joint; eq. 5 at the contact points) and ``kps[n]`` the
    critical servo stiffness (S10 with ``K``'s symmetric part and the paper's servos, ``trs`` (3)
    each tendon's ``Tr t_i``; 0 where it passes ``tol`` under force control, the point contact's
    kernel's arithmetic), ``stb[n]`` 1.0 where it passes, ``eig[n]`` and ``soft[n]`` (6) the
    smallest eigenvalue of ``K``'s symmetric part and its unit eigenvector (the largest component
    positive); ``ok[n]`` False where a finger fails at the pose or a neighbour.

    ``nu`` (3, 3): the contacts' directions (object frame); ``rho`` (3): the object's radius at
    them; ``coef`` (3): ``r_i / (rho_i + r_i)`` of each pad (0 without); ``kax`` (3, 3): the
    joint-1 axes; ``load`` (n, 9): the joints' constant torques; ``kdiag``, ``rest`` (9): the
    springs.
    """
    for n in prange(P.shape[0]):
        V, J = np.empty((NV_POSE, 3)), np.empty((NJ_POSE, 6))
        Rc, Nc, Rs = np.empty((3, 3)), np.empty((3, 3)), np.empty(9)
        rate = np.empty((6, 3, 3))
        nus = np.empty((3, 3))
        gS, lS = np.empty((13, 6)), np.empty((13, 3, 3))
        H, BJ, L = np.empty((6, 6)), np.empty((6, 6)), np.empty((6, 6))
        Xi, Y, Sx = np.empty((6, 6)), np.empty((6, 6)), np.empty((6, 6))
        A, d, e = np.empty((6, 12)), np.empty(6), np.empty(6)
        good = True
        for s in range(13):
            for a in range(3):
                for b in range(3):
                    Rs[3 * a + b] = R[n, a, b]
            px, py, pz = P[n, 0], P[n, 1], P[n, 2]
            k = (s - 1) % 6
            sg = h if s <= 6 else -h
            if s > 0:
                if k == 0:
                    px += sg
                elif k == 1:
                    py += sg
                elif k == 2:
                    pz += sg
                else:
                    _rotate(Rs, k - 3, sg)
            for i in range(3):  # the contacts rolled by the neighbour's step (none at the pose)
                t = 0.0
                for x in range(3):
                    v = nu[i, x] + (sg * rate[k, i, x] if s > 0 else 0.0)
                    nus[i, x] = v
                    t += v * v
                t = math.sqrt(t)
                for x in range(3):
                    nus[i, x] /= t
            for i in range(3):
                for a in range(3):
                    nx = Rs[3 * a] * nus[i, 0] + Rs[3 * a + 1] * nus[i, 1] + Rs[3 * a + 2] * nus[i, 2]
                    Nc[i, a] = nx
                    Rc[i, a] = rho[i] * nx
            if solve_pose(geo, mode, px, py, pz, Rc, Nc, 2, V, J) != POSE_OK:
                good = False
                break
            pose_jacobian(px, py, pz, V, J)
            for i in range(3):  # the joints' torques, and the contact forces G_i tau_i (eq. 6)
                t0 = load[n, 3 * i] - kdiag[3 * i] * (V[V_TH + i, 0] - rest[3 * i])
                t1 = load[n, 3 * i + 1] - kdiag[3 * i + 1] * (V[V_TH + i, 1] - rest[3 * i + 1])
                t2 = load[n, 3 * i + 2] - kdiag[3 * i + 2] * (V[V_TH + i, 2] - rest[3 * i + 2])
                gq = V_G + 3 * i
                for x in range(3):
                    lS[s, i, x] = V[gq, x] * t0 + V[gq + 1, x] * t1 + V[gq + 2, x] * t2
                for a in range(6):
                    if i == 0:
                        gS[s, a] = 0.0
                    gS[s, a] -= J[J_P + 3 * i, a] * t0 + J[J_P + 3 * i + 1, a] * t1 + J[J_P + 3 * i + 2, a] * t2
            if s == 0:  # the pose: J_pc, the forces, the rolling rate per twist (M7)
                for r in range(9):
                    for a in range(6):
                        Jp0[n, r, a] = J[J_P + r, a]
                for i in range(3):
                    for x in range(3):
                        lam[n, i, x] = lS[0, i, x]
                        for j in range(3):
                            G0[n, i, x, j] = V[V_G + 3 * i + j, x]
                for j in range(6):
                    for i in range(3):
                        qa, qb = J[J_P + 3 * i, j], J[J_P + 3 * i + 1, j] + J[J_P + 3 * i + 2, j]
                        w0 = kax[i, 0] * qa + V[V_W + i, 0] * qb - (1.0 if j == 3 else 0.0)
                        w1 = kax[i, 1] * qa + V[V_W + i, 1] * qb - (1.0 if j == 4 else 0.0)
                        w2 = kax[i, 2] * qa + V[V_W + i, 2] * qb - (1.0 if j == 5 else 0.0)
                        # n_i = R nu_i: Nc at the pose
                        c0 = w1 * Nc[i, 2] - w2 * Nc[i, 1]
                        c1 = w2 * Nc[i, 0] - w0 * Nc[i, 2]
                        c2 = w0 * Nc[i, 1] - w1 * Nc[i, 0]
                        for y in range(3):  # R^T (w_f - w_o) x n, scaled
                            rate[j, i, y] = coef[i] * (Rs[y] * c0 + Rs[3 + y] * c1 + Rs[6 + y] * c2)
        ok[n] = good
        if not good:
            continue
        for a in range(6):
            for j in range(6):
                K[n, a, j] = (gS[1 + j, a] - gS[7 + j, a]) / (2.0 * h)
        for i in range(3):
            for x in range(3):
                for j in range(6):
                    dlam[n, i, x, j] = (lS[1 + j, i, x] - lS[7 + j, i, x]) / (2.0 * h)
        # S10 with K's symmetric part (stability_kernels' route): BJ, the servo coordinates per twist
        for a in range(6):
            for b in range(6):
                H[a, b] = 0.5 * (K[n, a, b] + K[n, b, a])
        for i in range(3):
            for a in range(6):
                BJ[2 * i, a] = Jp0[n, 3 * i, a]
                BJ[2 * i + 1, a] = Jp0[n, 3 * i + 1, a] + trs[i] * Jp0[n, 3 * i + 2, a]
        lo, sgn = _softest_mode(H, Sx, Y)  # the reference's eigh, by cyclic Jacobi
        eig[n] = Sx[lo, lo]
        for a in range(6):
            soft[n, a] = sgn * Y[a, lo]
        stb[n] = 1.0 if _cholesky(H, tol, L) else 0.0  # S8
        kps[n] = 0.0 if stb[n] > 0.0 else _critical_stiffness(H, BJ, tol, A, Xi, Y, Sx, d, e)  # S10


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True, nogil=True)
def cone_margins(dlam, dtau, lam, n_in, tau_a, mu, cos0, sin0, cosf, sinf, res):
    """S12 from a load response, per pose (the NumPy ``model.stability.load_margins``; the point
    contact's kernel's ``_load_margins`` on the pose's rows): ``res[m]`` (5) the force margin, the
    moment margin and the weakest force direction.

    ``dlam`` (m, 3, 3, 6): the contact forces' change per unit load; ``dtau`` (m, 6, 6): the
    actuators' (rows ``theta_i1, L_i``); ``lam``, ``n_in`` (m, 3, 3); ``tau_a`` (m, 6).
    """
    for m in prange(dlam.shape[0]):
        V, J = np.zeros((NV, 3)), np.zeros((NJ, 6))
        for i in range(3):
            nx, ny, nz = n_in[m, i, 0], n_in[m, i, 1], n_in[m, i, 2]
            V[V_N + i, 0], V[V_N + i, 1], V[V_N + i, 2] = nx, ny, nz
            # t1 = n x e_x (or n x e_y where that is short), t2 = n x t1: the reference's tangents
            ax, ay, az = 0.0, nz, -ny
            if math.sqrt(ax * ax + ay * ay + az * az) < 0.5:
                ax, ay, az = -nz, 0.0, nx
            t = math.sqrt(ax * ax + ay * ay + az * az)
            ax, ay, az = ax / t, ay / t, az / t
            V[V_T1 + i, 0], V[V_T1 + i, 1], V[V_T1 + i, 2] = ax, ay, az
            V[V_T2 + i, 0], V[V_T2 + i, 1], V[V_T2 + i, 2] = ny * az - nz * ay, nz * ax - nx * az, nx * ay - ny * ax
            for x in range(3):
                V[V_LAM + i, x] = lam[m, i, x]
                for c in range(6):
                    J[J_DLAM + 3 * i + x, c] = dlam[m, i, x, c]
        for i in range(3):  # the tendons: their tension change per unit load, and their tensions
            for c in range(6):
                J[J_DTAU + i, c] = dtau[m, 2 * i + 1, c]
        for a in range(6):
            J[J_TA, a] = tau_a[m, a]
        _load_margins(mu, V, J, cos0, sin0, cosf, sinf)
        for a in range(5):
            res[m, a] = J[J_RES, a]
