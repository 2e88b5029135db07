"""Numba kernels of the fast engine: the model of ``kinematics``, ``jacobian`` and
``statics``, pose by pose, with early exit and no per-pose allocation.

Two passes. :func:`kinematic_mask` runs over every pose of the grid (positions in a
shuffled order, so the feasible poses, which cluster at low ``z``, spread over the
threads) and stops at the first test that fails: the reach test of all three fingers first
(no square root, no trigonometry), then per finger the contact angle (square roots) and
the joint limits (on cosines, see below).
:func:`evaluate_kinematic` runs over the kinematic poses only: joint angles, finger
Jacobians (closed-form 3x3 inverses), ``J_a`` by unique ``Tr`` (a 6x6 LU with partial
pivoting, two right-hand sides ``u`` and ``v`` so that ``aτ = k2 (u + Kr v)`` costs one
multiply-add per ``Kr``), friction cones and tendon signs.

Scalars passed in ``geo`` (float64 array)::

    0 l, 1 d, 2 ro, 3..11 a (3x3 finger bases), 12..20 c~ (3x3 contact offsets; the kernels
    read ``R c~`` precomputed per orientation instead),
    21..26 theta1/2/3 (lo, hi) widened by the boundary rule (``ModelOptions.limit_tol``),
    27 cos(contact_angle) + contact_tol, 28 delta2, 29 delta3,
    30 finger_tol, 31 ja_tol, 32..37 u_i (3x2 zero directions of the finger planes),
    38 1.0 if the theta2 range holds [-pi/2, pi/2], 39 cos(max(theta3_lo, 0)),
    40 cos(min(theta3_hi, pi)), 41 1.0 if the theta1 range holds [-pi, pi]

In the first pass the joint limits are tested on cosines (``theta2`` in ``[-pi/2, pi/2]``
iff ``cos theta2 >= 0``; ``theta3 = acos(c3)`` against ``cos`` of its limits) and the exact
``atan2``/``acos`` run only within ``MARGIN`` of a limit, so both passes, and the reference
engine, take the same decisions.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

MODE_TOWARD, MODE_FRONT, MODE_ANY = 0, 1, 2
NGEO = 42
MARGIN = 1e-12


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _reach(geo, i, px, py, pz, Rc):
    """Reach test of finger ``i`` alone: ``|l - d| <= |c_i - a_i| <= l + d``."""
    l, d = geo[0], geo[1]
    hx = (px + Rc[i, 0]) - geo[3 + 3 * i]
    hy = (py + Rc[i, 1]) - geo[4 + 3 * i]
    dz = pz + Rc[i, 2]
    D2 = hx * hx + hy * hy + dz * dz
    return D2 >= (l - d) * (l - d) and D2 <= (l + d) * (l + d)


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _finger(geo, i, px, py, pz, Rc, sign, angles, out):
    """Solve finger ``i`` on the branch ``r = sign |h|`` and test it (``sign = 0``: the
    branch with ``|theta1| <= 90 deg``, i.e. ``h . u_i >= 0``).

    ``angles``: 0 tests only, computing an angle only where a limit is too close to decide
    on cosines; 1 also stores ``theta2`` and ``theta3`` exactly (``theta1`` only where it is
    limited, else NaN); 2 stores all three.
    ``out`` (12,) receives ``c (3), b (3), e (2), th1, th2, th3``.
    Returns True when reach, contact angle and joint limits pass.
    """
    l, d, ro = geo[0], geo[1], geo[2]
    ax, ay = geo[3 + 3 * i], geo[4 + 3 * i]
    # c - p = R c~  (outward normal times ro), precomputed per orientation
    nx, ny, nz = Rc[i, 0], Rc[i, 1], Rc[i, 2]
    cx, cy, cz = px + nx, py + ny, pz + nz
    hx, hy, dz = cx - ax, cy - ay, cz  # bases lie in the palm plane
    rho2 = hx * hx + hy * hy
    D2 = rho2 + dz * dz
    if D2 < (l - d) * (l - d) or D2 > (l + d) * (l + d):
        return False
    rho = math.sqrt(rho2)
    ux, uy = geo[32 + 2 * i], geo[33 + 2 * i]
    if sign == 0.0:  # "front": the branch whose finger plane stays within 90 deg of its zero
        sign = 1.0 if hx * ux + hy * uy >= 0.0 else -1.0
    if rho > 0.0:
        ex, ey = sign * hx / rho, sign * hy / rho
    else:
        ex, ey = ux, uy
    r = sign * rho
    D = math.sqrt(D2)
    if D == 0.0:
        return False
    # Proximal link direction: the target direction turned back by psi (theta3 >= 0 branch).
    cpsi = (l * l + D2 - d * d) / (2.0 * l * D)
    cpsi = min(1.0, max(-1.0, cpsi))
    spsi = math.sqrt(max(0.0, 1.0 - cpsi * cpsi))
    sphi, cphi = r / D, dz / D
    s2 = sphi * cpsi - cphi * spsi
    c2 = cphi * cpsi + sphi * spsi
    bx = ax + l * s2 * ex
    by = ay + l * s2 * ey
    bz = l * c2
    # Contact angle: (c - b) . (c - p) <= d ro cos(limit)
    if (cx - bx) * nx + (cy - by) * ny + (cz - bz) * nz > d * ro * geo[27]:
        return False
    th2 = th3 = th1 = np.nan
    if angles > 0 or not (geo[38] > 0.0 and c2 > MARGIN):
        th2 = math.atan2(s2, c2)
        if th2 < geo[23] or th2 > geo[24]:
            return False
    c3 = min(1.0, max(-1.0, (D2 - l * l - d * d) / (2.0 * l * d)))
    if angles > 0 or not (c3 < geo[39] - MARGIN and c3 > geo[40] + MARGIN):
        if angles == 0 and (c3 > geo[39] + MARGIN or c3 < geo[40] - MARGIN):
            return False
        th3 = math.acos(c3)
        if th3 < geo[25] or th3 > geo[26]:
            return False
    if angles == 2 or geo[41] == 0.0:
        th1 = math.atan2(ux * ey - uy * ex, ux * ex + uy * ey)
        if th1 < geo[21] or th1 > geo[22]:
            return False
    if angles == 0:
        return True
    out[0], out[1], out[2] = cx, cy, cz
    out[3], out[4], out[5] = bx, by, bz
    out[6], out[7] = ex, ey
    out[8], out[9], out[10] = th1, th2, th3
    return True


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _solve_finger(geo, i, px, py, pz, Rc, mode, angles, out):
    """Finger ``i`` on the branch(es) of ``mode``; True when it passes."""
    if mode == MODE_TOWARD:
        return _finger(geo, i, px, py, pz, Rc, 1.0, angles, out)
    if mode == MODE_FRONT:
        return _finger(geo, i, px, py, pz, Rc, 0.0, angles, out)
    if _finger(geo, i, px, py, pz, Rc, 1.0, angles, out):
        return True
    return _finger(geo, i, px, py, pz, Rc, -1.0, angles, out)


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True)
def kinematic_mask(geo, mode, positions, offsets, order, mask, counts):
    """Mark every kinematic pose: ``mask[k] = 1`` (pose ``k = pos * n_orient + orient``).

    Parameters
    ----------
    geo : (NGEO,) float64
        Design and options, see the module docstring.
    mode : int
        ``MODE_TOWARD``, ``MODE_FRONT`` or ``MODE_ANY``.
    positions : (n_pos, 3) float64
    offsets : (n_orient, 3, 3) float64
        ``R c~_i`` of every orientation (orient, finger, xyz),
        summed as :func:`handsynth.kinematics.contact_points` sums it.
    order : (n_pos,) int64
        The order in which positions are handed to the threads.
    mask : (n_pos * n_orient,) uint8
        Output.
    counts : (n_pos,) int64
        Output, kinematic poses at each position.
    """
    n_or = offsets.shape[0]
    for kk in prange(order.shape[0]):
        ip = order[kk]
        out = np.empty(12)
        px, py, pz = positions[ip, 0], positions[ip, 1], positions[ip, 2]
        n_ok = 0
        for io in range(n_or):
            Rc = offsets[io]
            ok = _reach(geo, 0, px, py, pz, Rc) and _reach(geo, 1, px, py, pz, Rc) and _reach(geo, 2, px, py, pz, Rc)
            if ok:
                for i in range(3):
                    if not _solve_finger(geo, i, px, py, pz, Rc, mode, 0, out):
                        ok = False
                        break
            mask[ip * n_or + io] = 1 if ok else 0
            n_ok += 1 if ok else 0
        counts[ip] = n_ok


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True)
def kinematic_index(mask, n_or, starts, pose_index):
    """``pose_index[starts[ip]:]`` = the kinematic poses of position ``ip``, ascending.

    ``starts`` is the exclusive prefix sum of :func:`kinematic_mask`'s ``counts``.
    """
    for ip in prange(starts.shape[0]):
        j = starts[ip]
        for io in range(n_or):
            if mask[ip * n_or + io]:
                pose_index[j] = ip * n_or + io
                j += 1


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _lu_solve2(A, b1, b2):
    """Solve ``A x = b`` for two right-hand sides in place (6x6, partial pivoting).

    Overwrites ``A`` (its diagonal ends up holding the pivots' reciprocals), ``b1``,
    ``b2``; returns ``det A``. Columns left of the pivot are never read again, so they are
    neither swapped nor zeroed.
    """
    n = 6
    det = 1.0
    for k in range(n):
        piv = k
        big = abs(A[k, k])
        for r in range(k + 1, n):
            if abs(A[r, k]) > big:
                big = abs(A[r, k])
                piv = r
        if big == 0.0:
            return 0.0
        if piv != k:
            det = -det
            for cidx in range(k, n):
                A[k, cidx], A[piv, cidx] = A[piv, cidx], A[k, cidx]
            b1[k], b1[piv] = b1[piv], b1[k]
            b2[k], b2[piv] = b2[piv], b2[k]
        det *= A[k, k]
        inv = 1.0 / A[k, k]
        A[k, k] = inv
        for r in range(k + 1, n):
            m = A[r, k] * inv
            if m != 0.0:
                for cidx in range(k + 1, n):
                    A[r, cidx] -= m * A[k, cidx]
                b1[r] -= m * b1[k]
                b2[r] -= m * b2[k]
    for r in range(n - 1, -1, -1):
        s1, s2 = b1[r], b2[r]
        for cidx in range(r + 1, n):
            s1 -= A[r, cidx] * b1[cidx]
            s2 -= A[r, cidx] * b2[cidx]
        b1[r] = s1 * A[r, r]
        b2[r] = s2 * A[r, r]
    return det


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True)
def evaluate_kinematic(
    geo,
    mode,
    positions,
    offsets,
    pose_index,
    tr_unique,
    par_tr,
    par_kr,
    par_k2,
    par_mu,
    block,
    detail,
    q_out,
    fully_out,
    under_out,
    torque_out,
    tau_out,
    det_out,
):
    """Fully and under-actuated tests of the kinematic poses.

    Parameters
    ----------
    pose_index : (n_k,) int64
        Kinematic poses.
    tr_unique : (n_tr,) float64
        The distinct ``Tr`` of the parameter list.
    par_tr : (n_par,) int64
        Index into ``tr_unique`` of each parameter set.
    par_kr, par_k2, par_mu : (n_par,) float64
    block : int
        Poses per parallel task.
    detail : bool
        Fill ``q_out``, ``tau_out`` and ``det_out`` (else they may be empty).
    q_out : (n_k, 3, 3)
        Joint angles.
    fully_out : (n_k,) bool
    under_out : (n_par, n_k) bool
    torque_out : (n_par, n_k)
        Largest ``|aτ|`` of the six motors, NaN where not solved.
    tau_out : (n_par, n_k, 6)
        Actuation torques, NaN where not solved.
    det_out : (n_par, n_k)
        ``det J_a``, NaN where not fully actuated.
    """
    n_k = pose_index.shape[0]
    n_or = offsets.shape[0]
    n_tr = tr_unique.shape[0]
    n_par = par_kr.shape[0]
    ro = geo[2]
    ftol, jtol = geo[30], geo[31]
    d2, d3 = geo[28], geo[29]
    angles = 2 if detail else 1
    n_blocks = (n_k + block - 1) // block
    for bk in prange(n_blocks):
        out = np.empty(12)
        C = np.empty((3, 3))  # contacts
        B = np.empty((3, 3))  # distal joints
        E = np.empty((3, 2))  # finger-plane directions
        G = np.empty((3, 3, 3))  # G[i, :, j] = g_ij
        S = np.empty((3, 3, 6))  # S[i, j] = s_ij
        th = np.empty((3, 3))
        A = np.empty((6, 6))
        u = np.empty((n_tr, 6))
        v = np.empty((n_tr, 6))
        dets = np.empty(n_tr)
        FN = np.empty((n_tr, 3, 2))  # normal parts of the force bases F_u, F_v
        FT = np.empty((n_tr, 3, 6))  # tangential parts
        N = np.empty((3, 3))  # inward unit normals
        ready = np.empty(n_tr, dtype=np.bool_)  # FN, FT computed for this pose and Tr
        for k in range(bk * block, min(n_k, (bk + 1) * block)):
            pk = pose_index[k]
            ip, io = pk // n_or, pk % n_or
            px, py, pz = positions[ip, 0], positions[ip, 1], positions[ip, 2]
            Rc = offsets[io]
            for i in range(3):
                _solve_finger(geo, i, px, py, pz, Rc, mode, angles, out)
                for j in range(3):
                    C[i, j] = out[j]
                    B[i, j] = out[3 + j]
                    th[i, j] = out[8 + j]
                    if detail:
                        q_out[k, i, j] = out[8 + j]
                E[i, 0], E[i, 1] = out[6], out[7]
            singular = False
            for i in range(3):
                cx, cy, cz = C[i, 0], C[i, 1], C[i, 2]
                ax, ay = geo[3 + 3 * i], geo[4 + 3 * i]
                wx, wy = -E[i, 1], E[i, 0]  # w = z x e
                rax, ray, raz = cx - ax, cy - ay, cz
                rbx, rby, rbz = cx - B[i, 0], cy - B[i, 1], cz - B[i, 2]
                # Columns of J_fi: z x (c - a), w x (c - a), w x (c - b)
                j1x, j1y, j1z = -ray, rax, 0.0
                j2x, j2y, j2z = wy * raz, -wx * raz, wx * ray - wy * rax
                j3x, j3y, j3z = wy * rbz, -wx * rbz, wx * rby - wy * rbx
                # Rows of J_fi^{-1} (columns of J_fi^{-T}): cross products / det
                k1x, k1y, k1z = j2y * j3z - j2z * j3y, j2z * j3x - j2x * j3z, j2x * j3y - j2y * j3x
                det = j1x * k1x + j1y * k1y + j1z * k1z
                if not abs(det) >= ftol:
                    singular = True
                    break
                k2x, k2y, k2z = j3y * j1z - j3z * j1y, j3z * j1x - j3x * j1z, j3x * j1y - j3y * j1x
                k3x, k3y, k3z = j1y * j2z - j1z * j2y, j1z * j2x - j1x * j2z, j1x * j2y - j1y * j2x
                inv = 1.0 / det
                G[i, 0, 0], G[i, 1, 0], G[i, 2, 0] = k1x * inv, k1y * inv, k1z * inv
                G[i, 0, 1], G[i, 1, 1], G[i, 2, 1] = k2x * inv, k2y * inv, k2z * inv
                G[i, 0, 2], G[i, 1, 2], G[i, 2, 2] = k3x * inv, k3y * inv, k3z * inv
                for j in range(3):
                    gx, gy, gz = G[i, 0, j], G[i, 1, j], G[i, 2, j]
                    S[i, j, 0], S[i, j, 1], S[i, j, 2] = gx, gy, gz
                    S[i, j, 3] = cy * gz - cz * gy
                    S[i, j, 4] = cz * gx - cx * gz
                    S[i, j, 5] = cx * gy - cy * gx
            if singular:
                fully_out[k] = False
                for m in range(n_par):
                    under_out[m, k] = False
                    torque_out[m, k] = np.nan
                    if detail:
                        det_out[m, k] = np.nan
                        for a in range(6):
                            tau_out[m, k, a] = np.nan
                continue
            fully_out[k] = True
            for i in range(3):
                for x in range(3):
                    N[i, x] = ((px, py, pz)[x] - C[i, x]) / ro
            for t in range(n_tr):
                tr = tr_unique[t]
                for a in range(6):
                    su, sv = 0.0, 0.0
                    for i in range(3):
                        A[a, 2 * i] = S[i, 0, a]
                        A[a, 2 * i + 1] = S[i, 1, a] + tr * S[i, 2, a]
                        su += (th[i, 1] - d2) * S[i, 1, a]
                        sv += (th[i, 2] - d3) * S[i, 2, a]
                    u[t, a], v[t, a] = su, sv
                dets[t] = _lu_solve2(A, u[t], v[t])
                ready[t] = False
            for m in range(n_par):
                t = par_tr[m]
                kr, k2, mu = par_kr[m], par_k2[m], par_mu[m]
                if detail:
                    det_out[m, k] = dets[t]
                if not (abs(dets[t]) >= jtol):
                    under_out[m, k] = False
                    torque_out[m, k] = np.nan
                    if detail:
                        for a in range(6):
                            tau_out[m, k, a] = np.nan
                    continue
                # Decisions use the normalized stiffness k2 = 1: the workspace does not
                # depend on k2 (eq. 13), only the torques scale with it.
                big = 0.0
                for a in range(6):
                    ta = u[t, a] + kr * v[t, a]
                    big = max(big, abs(ta))
                    if detail:
                        tau_out[m, k, a] = k2 * ta
                torque_out[m, k] = k2 * big
                ok = True
                for i in range(3):
                    if not (u[t, 2 * i + 1] + kr * v[t, 2 * i + 1]) > 0.0:
                        ok = False
                        break
                if ok and not ready[t]:
                    # Fingertip forces f_i = k2 (F_u + Kr F_v) (eq. 13), split along the
                    # normal; once per Tr, and only where some tendon set pulls.
                    tr = tr_unique[t]
                    for i in range(3):
                        nu, nv = 0.0, 0.0
                        for x in range(3):
                            fu = (
                                u[t, 2 * i] * G[i, x, 0]
                                + u[t, 2 * i + 1] * (G[i, x, 1] + tr * G[i, x, 2])
                                - (th[i, 1] - d2) * G[i, x, 1]
                            )
                            fv = (
                                v[t, 2 * i] * G[i, x, 0]
                                + v[t, 2 * i + 1] * (G[i, x, 1] + tr * G[i, x, 2])
                                - (th[i, 2] - d3) * G[i, x, 2]
                            )
                            FT[t, i, x], FT[t, i, 3 + x] = fu, fv
                            nu += fu * N[i, x]
                            nv += fv * N[i, x]
                        for x in range(3):
                            FT[t, i, x] -= nu * N[i, x]
                            FT[t, i, 3 + x] -= nv * N[i, x]
                        FN[t, i, 0], FN[t, i, 1] = nu, nv
                    ready[t] = True
                if ok:
                    for i in range(3):
                        fn = FN[t, i, 0] + kr * FN[t, i, 1]
                        tx = FT[t, i, 0] + kr * FT[t, i, 3]
                        ty = FT[t, i, 1] + kr * FT[t, i, 4]
                        tz = FT[t, i, 2] + kr * FT[t, i, 5]
                        if not (fn > 0.0 and math.sqrt(tx * tx + ty * ty + tz * tz) <= mu * fn):
                            ok = False
                            break
                under_out[m, k] = ok
