"""Numba kernels of the rolling pads' holding (docs/model.md M9-M10): the fast engine's version of
:func:`handsynth.model.rolling.rolling_stability`, pose by pose, with no allocation per pose.

For each under-actuated pose, as the point contact's :func:`~handsynth.engines.stability_kernels.stability`:
the pose solved by the one pose routine (:func:`~handsynth.engines.pose_kernel.solve_pose`, the
pads' centres reached, the forces at the contacts) and the ``J_a`` system of eq. 12 by the
workspace kernels' own helpers; the contact forces ``lambda_i = G_i tau_i``. Then M9a (docs/model.md):
``K`` and ``dlambda/dy``, the residual's and the forces' derivatives along the rolling motion, in
closed form from the pose's own kinematics (the NumPy reference takes them by central differences
of twelve rolled neighbours, each solved by inverse kinematics). S8 and S10 with ``K``'s symmetric
part, the softest mode with ``detail``, and M10's margins (the load response through ``K`` whole,
S12's cone search of the point contact's kernel).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .pose_kernel import (
    F_AX,
    F_AY,
    F_K2S,
    F_KRS,
    F_KX,
    F_KY,
    F_KZ,
    F_OFF,
    FSTRIDE,
    J_P,
    NGLOBAL,
    V_B,
    V_C,
    V_G,
    V_R,
    V_W,
)
from .stability_kernels import (
    _CALLED,
    J_DLAM,
    J_DTAU,
    J_RES,
    J_TA,
    J_TRI,
    K_BJ,
    K_EV,
    K_H,
    K_L,
    K_SX,
    K_X,
    K_Y,
    NJ,
    NRES,
    NV,
    NX,
    P_DETAIL,
    P_KP,
    P_KR,
    P_MU,
    P_TOL,
    R_EIG,
    R_KP,
    R_MARGIN,
    R_MODE,
    R_SERVO,
    R_STABLE,
    V_LAM,
    V_TRS,
    X_INV,
    _cholesky,
    _critical_stiffness,
    _inverse_transpose,
    _load_margins,
    _pose_forces,
    _softest_mode,
)

# 6 x 6 matrices beyond the point kernel's: K whole, the load response S^-1
K_K, K_DY = 7, 8
NK = 9
# W: rows of 6-vectors, per twist (columns): dlambda_i/dy at W_DLAM + 3 i + x, and the servos'
# part per unit kp at W_SERVO + 3 i + x
W_DLAM, W_SERVO = 0, 9
NW = 18


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True, nogil=True)
def rolling_stability(geo, mode, positions, offsets, normals, pose_index, rho, coef, shape_T, own, par, cos0, sin0,
                      cosf, sinf, block, res):  # fmt: skip
    """Stability, ``kp*`` and margins of under-actuated poses of a hand with pads, with ``k2 = 1``:
    the point contact's :func:`~handsynth.engines.stability_kernels.stability` with M9-M10 for
    S7-S12.

    Parameters
    ----------
    geo, mode, positions, offsets, normals, pose_index, par, cos0, sin0, cosf, sinf, block
        As :func:`handsynth.engines.stability_kernels.stability` (``offsets``: the contacts on the
        object, ``rho n_i``).
    rho : (3,) float64
        The object's radius at each contact.
    coef : (3,) float64
        ``r_i / (rho_i + r_i)`` of each pad (M7; 0 without).
    shape_T : (n_or, 3, 3, 3) float64
        On a shape other than the sphere (R1, R4): each contact's ``R (S_i + I/r_i)^-1 R^T`` (world
        frame) per orientation (of ``offsets``), its contact's move over the object per relative
        turn across the normal; ``rho`` and ``coef`` are then 0 and ``own`` 1. The sphere's:
        zeros (broadcast), ``own`` 0 (its closed form in ``rho`` and ``coef``).
    own : (3,) float64
        1 where the contact's move is ``shape_T``'s (a shape), 0 the sphere's closed form.
    res : (n, NRES) float64
        Out, the point kernel's rows.
    """
    n = pose_index.shape[0]
    n_blocks = (n + block - 1) // block
    for bk in prange(n_blocks):
        V, J = np.empty((NV, 3)), np.empty((NJ, 6))
        M, X, W = np.empty((NK, 6, 6)), np.empty((NX, 6, 12)), np.empty((NW, 6))
        n_or = offsets.shape[0]
        for k in range(bk * block, min(n, (bk + 1) * block)):
            pk = pose_index[k]
            ip, io = pk // n_or, pk % n_or
            _rolling_pose(geo, mode, positions[ip, 0], positions[ip, 1], positions[ip, 2], offsets[io], normals[io],
                          rho, coef, shape_T[io], own, par, cos0, sin0, cosf, sinf, res[k], V, J, M, X, W)  # fmt: skip


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True, nogil=True)
def rolling_terms(geo, mode, P, R, nu, nrm, scale, rho, coef, shape_T, own, par, cos0, sin0, cosf, sinf, ok, K, dlam,
                  lam, tau_a, Jp):  # fmt: skip
    """M9a's terms at arbitrary poses (a rolling path's checks, and the tests' comparison with the
    NumPy reference's differences): per pose ``m`` of ``P`` (n, 3), ``R`` (n, 3, 3) with the
    contacts at ``scale_i nu[m, i]`` with the normals ``nrm[m]`` (3, 3, object frame; on the sphere
    ``nrm`` is ``nu``, the directions, and ``scale`` the radii; on a shape ``nu`` the points,
    ``scale`` 1), ``shape_T`` (n, 3, 3, 3) and ``own`` as :func:`rolling_stability`'s per
    pose: ``K[m]`` (6, 6; column ``j`` the
    derivative along twist ``j``), ``dlam[m]`` (3, 3, 6), ``lam[m]`` (3, 3), ``tau_a[m]`` (6,
    eq. 12 at ``k2 = 1``, in the order ``theta_i1, L_i``), ``Jp[m]`` (9, 6) and ``ok[m]`` (the
    fingers solved and ``J_a`` regular)."""
    for m in prange(P.shape[0]):
        V, J = np.empty((NV, 3)), np.empty((NJ, 6))
        M, X, W = np.empty((NK, 6, 6)), np.empty((NX, 6, 12)), np.empty((NW, 6))
        Rc, Nc, out = np.empty((3, 3)), np.empty((3, 3)), np.empty(NRES)
        for i in range(3):
            for a in range(3):
                x = R[m, a, 0] * nu[m, i, 0] + R[m, a, 1] * nu[m, i, 1] + R[m, a, 2] * nu[m, i, 2]
                Nc[i, a] = R[m, a, 0] * nrm[m, i, 0] + R[m, a, 1] * nrm[m, i, 1] + R[m, a, 2] * nrm[m, i, 2]
                Rc[i, a] = scale[i] * x
        _rolling_pose(geo, mode, P[m, 0], P[m, 1], P[m, 2], Rc, Nc, rho, coef, shape_T[m], own, par, cos0, sin0, cosf,
                      sinf, out, V, J, M, X, W)  # fmt: skip
        ok[m] = not math.isnan(out[R_KP])
        for a in range(6):
            tau_a[m, a] = J[J_TA, a]
            for b in range(6):
                K[m, a, b] = M[K_K, a, b]
            for r in range(9):
                Jp[m, r, a] = J[J_P + r, a]
        for i in range(3):
            for x in range(3):
                lam[m, i, x] = V[V_LAM + i, x]
                for j in range(6):
                    dlam[m, i, x, j] = W[W_DLAM + 3 * i + x, j]


@njit(**_CALLED)
def _rolling_pose(geo, mode, px, py, pz, Rc, Nc, rho, coef, T, own, par, cos0, sin0, cosf, sinf, out, V, J, M, X, W):
    """One pose of :func:`rolling_stability` into ``out`` (NRES,): the object at ``p``, the
    contacts' offsets ``Rc`` and outward normals ``Nc`` (3, 3); ``V``, ``J``, ``M``, ``X``, ``W``
    the scratch (``M[K_K]`` and ``W`` keep ``K`` and ``dlambda/dy``)."""
    kr, mu, tol, kp = par[P_KR], par[P_MU], par[P_TOL], par[P_KP]
    detail = par[P_DETAIL] > 0.0
    H, BJ, Sx, L, Xi, Ve, Y, K, Dy = M[K_H], M[K_BJ], M[K_SX], M[K_L], M[K_X], M[K_EV], M[K_Y], M[K_K], M[K_DY]
    if not _pose_forces(geo, mode, px, py, pz, Rc, Nc, par, out, V, J, X):  # the point contact's statics
        return
    for i in range(3):
        f = NGLOBAL + FSTRIDE * i
        ks = geo[f + F_K2S]
        _rolling_derivatives(geo, i, V, J, Nc, rho[i], coef[i], T[i], own[i], ks, kr * ks * geo[f + F_KRS], K, W)
    for i in range(3):  # S9: servo coordinates theta_i1 and L_i = theta_i2 + Tr t_i theta_i3
        tri = V[V_TRS, i]
        for a in range(6):
            BJ[2 * i, a] = J[J_P + 3 * i, a]
            BJ[2 * i + 1, a] = J[J_P + 3 * i + 1, a] + tri * J[J_P + 3 * i + 2, a]
        g = V_G + 3 * i
        for a in range(6):  # the servos' torques per unit kp and twist, -B^T B J_pc, as forces
            s0, s1 = -BJ[2 * i, a], -BJ[2 * i + 1, a]
            for x in range(3):
                W[W_SERVO + 3 * i + x, a] = V[g, x] * s0 + (V[g + 1, x] + tri * V[g + 2, x]) * s1
    for a in range(6):
        for b in range(6):
            H[a, b] = 0.5 * (K[a, b] + K[b, a])
    stable = _cholesky(H, tol, L)  # S8 with K's symmetric part (M9)
    out[R_STABLE] = 1.0 if stable else 0.0
    if detail:
        lo, sgn = _softest_mode(H, Sx, Ve)
        out[R_EIG] = Sx[lo, lo]
        for a in range(6):
            out[R_MODE + a] = sgn * Ve[a, lo]
    out[R_KP] = 0.0 if stable else _critical_stiffness(H, BJ, tol, X[X_INV], Xi, Y, Sx, J[J_TRI], J[J_TRI + 1])
    for a in range(5):  # M10: the margins of the poses held under each actuation
        out[R_MARGIN + a] = 0.0
        if kp > 0.0:
            out[R_SERVO + a] = 0.0
    for case in range(2):
        kc = 0.0 if case == 0 else kp
        row = R_MARGIN if case == 0 else R_SERVO
        if case == 1 and kp <= 0.0:
            break
        held = stable if case == 0 else out[R_KP] < kp
        if held and _load_response(K, BJ, W, kc, X[X_INV], Sx, Dy, J):
            _load_margins(mu, V, J, cos0, sin0, cosf, sinf)
            for a in range(5):
                out[row + a] = J[J_RES, a]
        else:
            for a in range(2, 5):
                out[row + a] = np.nan


@njit(**_CALLED)
def _load_response(K, BJ, W, kp, A, S, Dy, J):
    """M10's response to a unit load into ``J``'s rows for S12: the object's motion
    ``y = S^-1 w``, ``S = K + kp BJ^T BJ`` (``K`` whole), the contact forces'
    ``(dlambda/dy + kp dlambda_s/dy) y`` at ``J_DLAM`` and the tendons' ``-kp (B J_pc y)_L``
    at ``J_DTAU``. False where ``S`` is singular. ``A`` (6, 12) and ``S`` are scratch."""
    for a in range(6):
        for b in range(6):
            t = 0.0
            for m in range(6):
                t += BJ[m, a] * BJ[m, b]
            S[a, b] = K[a, b] + kp * t
    if not _inverse_transpose(S, A, Dy):  # Dy = S^-T: the load response is its transpose
        return False
    for r in range(9):
        for c in range(6):
            t = 0.0
            for j in range(6):
                t += (W[W_DLAM + r, j] + kp * W[W_SERVO + r, j]) * Dy[c, j]
            J[J_DLAM + r, c] = t
    for i in range(3):
        for c in range(6):
            t = 0.0
            for j in range(6):
                t += BJ[2 * i + 1, j] * Dy[c, j]
            J[J_DTAU + i, c] = -kp * t
    return True


@njit(**_CALLED)
def _rolling_derivatives(geo, i, V, J, Nc, rho, coef, T, own, k2, k3, K, W):
    """M9a for finger ``i``: its contact force's change per twist into ``W[W_DLAM + 3 i + x]``
    and its part of the residual's into ``K`` (6, 6; zeroed by finger 0), from the pose's
    kinematics (``V``, ``J``: the contact, the distal joint, the flexion axis, ``g_ij``, ``J_pc``,
    the force ``V_LAM``), its outward normal ``Nc[i]``, the object's radius ``rho``, the pad's
    ``coef = r / (rho + r)`` and the springs ``k2``, ``k3`` of joints 2 and 3. On a shape (R4)
    ``rho`` and ``coef`` are 0, ``own`` 1 and ``T`` (3, 3) the contact's ``R (S + I/r)^-1 R^T``:
    ``r_i' = w_o x r_i + T ((w_f - w_o) x n_i)``; on the sphere ``T`` is 0 and ``own`` 0, and the
    terms they add are zeros."""
    f = NGLOBAL + FSTRIDE * i
    if i == 0:
        for a in range(6):
            for b in range(6):
                K[a, b] = 0.0
    lx0, ly0, lz0 = V[V_LAM + i, 0], V[V_LAM + i, 1], V[V_LAM + i, 2]
    kx, ky, kz = geo[f + F_KX], geo[f + F_KY], geo[f + F_KZ]
    wx, wy, wz = V[V_W + i, 0], V[V_W + i, 1], V[V_W + i, 2]
    cx, cy, cz = V[V_C + i, 0], V[V_C + i, 1], V[V_C + i, 2]
    bx, by, bz = V[V_B + i, 0], V[V_B + i, 1], V[V_B + i, 2]
    rx, ry, rz = V[V_R + i, 0], V[V_R + i, 1], V[V_R + i, 2]
    nx, ny, nz = Nc[i, 0], Nc[i, 1], Nc[i, 2]
    off, ax, ay = geo[f + F_OFF], geo[f + F_AX], geo[f + F_AY]
    vx, vy, vz = ky * wz - kz * wy, kz * wx - kx * wz, kx * wy - ky * wx  # v = k x w
    ox, oy, oz = ax - off * vx, ay - off * vy, -off * vz  # joint 2's origin, a - off v
    g = V_G + 3 * i
    for j in range(6):  # twist j
        q0, q1, q2 = J[J_P + 3 * i, j], J[J_P + 3 * i + 1, j], J[J_P + 3 * i + 2, j]
        # the contact's turn (M7): Omega = (1 - coef) w_o + coef w_f, w_f = k q0' + w (q1' + q2')
        q12 = q1 + q2
        gx, gy, gz = coef * (kx * q0 + wx * q12), coef * (ky * q0 + wy * q12), coef * (kz * q0 + wz * q12)
        if j == 3:
            gx += 1.0 - coef
        elif j == 4:
            gy += 1.0 - coef
        elif j == 5:
            gz += 1.0 - coef
        # r_i' = rho Omega x n (the contact about the centre), c_i' = v + r_i'
        drx, dry, drz = rho * (gy * nz - gz * ny), rho * (gz * nx - gx * nz), rho * (gx * ny - gy * nx)
        # a shape's (R4): + w_o x r_i + T ((w_f - w_o) x n), zeros on the sphere
        wox, woy, woz = (1.0 if j == 3 else 0.0), (1.0 if j == 4 else 0.0), (1.0 if j == 5 else 0.0)
        ux, uy, uz = kx * q0 + wx * q12 - wox, ky * q0 + wy * q12 - woy, kz * q0 + wz * q12 - woz
        ex, ey, ez = uy * nz - uz * ny, uz * nx - ux * nz, ux * ny - uy * nx
        drx += own * (woy * rz - woz * ry) + T[0, 0] * ex + T[0, 1] * ey + T[0, 2] * ez
        dry += own * (woz * rx - wox * rz) + T[1, 0] * ex + T[1, 1] * ey + T[1, 2] * ez
        drz += own * (wox * ry - woy * rx) + T[2, 0] * ex + T[2, 1] * ey + T[2, 2] * ez
        dcx = drx + (1.0 if j == 0 else 0.0)
        dcy = dry + (1.0 if j == 1 else 0.0)
        dcz = drz + (1.0 if j == 2 else 0.0)
        # joint 1 turns the flexion axis, w' = q0' k x w = q0' v; joint 2's origin moves along w
        # (o2' = -off k x w' = off q0' w), which leaves w x (c - o2) as it is
        dwx, dwy, dwz = q0 * vx, q0 * vy, q0 * vz
        # b' = q0' k x (b - a) + q1' w x (b - o2)
        ex, ey, ez, hx, hy, hz = bx - ax, by - ay, bz, bx - ox, by - oy, bz - oz
        dbx = q0 * (ky * ez - kz * ey) + q1 * (wy * hz - wz * hy)
        dby = q0 * (kz * ex - kx * ez) + q1 * (wz * hx - wx * hz)
        dbz = q0 * (kx * ey - ky * ex) + q1 * (wx * hy - wy * hx)
        # J_ci's columns' change dotted with lambda_i: k x c', w' x (c - o2) + w x c',
        # w' x (c - b) + w x (c' - b')
        a0 = lx0 * (ky * dcz - kz * dcy) + ly0 * (kz * dcx - kx * dcz) + lz0 * (kx * dcy - ky * dcx)
        ex, ey, ez, hx, hy, hz = cx - ox, cy - oy, cz - oz, dcx, dcy, dcz
        a1 = (lx0 * (dwy * ez - dwz * ey + wy * hz - wz * hy) + ly0 * (dwz * ex - dwx * ez + wz * hx - wx * hz)
              + lz0 * (dwx * ey - dwy * ex + wx * hy - wy * hx))  # fmt: skip
        ex, ey, ez, hx, hy, hz = cx - bx, cy - by, cz - bz, dcx - dbx, dcy - dby, dcz - dbz
        a2 = (lx0 * (dwy * ez - dwz * ey + wy * hz - wz * hy) + ly0 * (dwz * ex - dwx * ez + wz * hx - wx * hz)
              + lz0 * (dwx * ey - dwy * ex + wx * hy - wy * hx))  # fmt: skip
        # lambda_i' = G_i (tau_i' - J_ci'^T lambda_i), tau_i' = -(0, k2 q1', k3 q2') (the springs)
        s0, s1, s2 = -a0, -k2 * q1 - a1, -k3 * q2 - a2
        lx = V[g, 0] * s0 + V[g + 1, 0] * s1 + V[g + 2, 0] * s2
        ly = V[g, 1] * s0 + V[g + 1, 1] * s1 + V[g + 2, 1] * s2
        lz = V[g, 2] * s0 + V[g + 1, 2] * s1 + V[g + 2, 2] * s2
        W[W_DLAM + 3 * i, j], W[W_DLAM + 3 * i + 1, j], W[W_DLAM + 3 * i + 2, j] = lx, ly, lz
        # the residual -sum_i (lambda_i, r_i x lambda_i): its change
        K[0, j] -= lx
        K[1, j] -= ly
        K[2, j] -= lz
        K[3, j] -= dry * lz0 - drz * ly0 + ry * lz - rz * ly
        K[4, j] -= drz * lx0 - drx * lz0 + rz * lx - rx * lz
        K[5, j] -= drx * ly0 - dry * lx0 + rx * ly - ry * lx
