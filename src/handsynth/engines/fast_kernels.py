"""Numba kernels of the fast engine: the model of ``kinematics``, ``jacobian`` and
``statics``, pose by pose, with early exit and no per-pose allocation, for any hand of
:mod:`handsynth.hand` (the paper's hand is one).

Two passes. :func:`kinematic_mask` runs over every pose of the grid (positions in a
shuffled order, so the feasible poses, which cluster at low ``z``, spread over the
threads). Per position, a branch-free reach pre-filter of all three fingers over every
orientation (no square root, no trigonometry; contiguous per-finger rows of the contact
offsets, so it vectorizes), then the exact path on the survivors only, stopping at the first
test that fails: per finger the contact angle (square roots) and the joint limits (on
cosines, see below).
:func:`evaluate_kinematic` runs over the kinematic poses only: joint angles, finger
Jacobians (closed-form 3x3 inverses), ``J_a`` reduced once a pose on its joint-1 columns
and finished by a 3x3 Schur complement for each unique ``Tr`` (two right-hand sides ``u``
and ``v``, so that ``aτ = k2 (u + Kr v)`` costs one multiply-add per ``Kr``), friction
cones and tendon signs.

The helpers are compiled once each and inlined by LLVM (``forceinline``), not by Numba
(``inline="always"`` types the inlined code again at every call site: inlining that way
made three quarters of a 25-33 s first compile, against 9 s now). They take no reference
counts (``_nrt=False``: they allocate nothing and return no array), without which every
call would count its array arguments up and down atomically, 15-20 % of the second pass.

The scalars come in one float64 array ``geo`` (built by ``packing.pack_geometry``):
``NGLOBAL`` global slots (``G_*``), then ``FSTRIDE`` slots per finger, finger ``i``'s at
``NGLOBAL + FSTRIDE * i`` (offsets ``F_*``). Joint ranges are stored widened by the
boundary rule (``ModelOptions.limit_tol``), the contact bound with ``contact_tol`` applied.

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
MARGIN = 1e-12

# global slots
G_COS_CONTACT = 0  # cos(contact_angle) + contact_tol
G_DELTA2 = 1  # spring rest angles
G_DELTA3 = 2
G_FINGER_TOL = 3
G_JA_TOL = 4
NGLOBAL = 5
# per-finger slots, at NGLOBAL + FSTRIDE * i
F_AX, F_AY = 0, 1  # base (in the palm plane)
F_L, F_D = 2, 3  # link lengths
F_SPSI, F_CPSI = 4, 5  # sin, cos of the joint-1 axis tilt
F_KX, F_KY, F_KZ = 6, 7, 8  # joint-1 axis k
F_W0X, F_W0Y = 9, 10  # flexion axis at theta1 = 0 (horizontal)
F_V0X, F_V0Y, F_V0Z = 11, 12, 13  # v0 = k x w0
F_TH1LO, F_TH1HI, F_TH2LO, F_TH2HI, F_TH3LO, F_TH3HI = 14, 15, 16, 17, 18, 19
F_TH2_HALF = 20  # 1.0 if the theta2 range holds [-pi/2, pi/2]
F_COS3_LO, F_COS3_HI = 21, 22  # cos of the theta3 range's ends (clipped to [0, pi])
F_TH1_FREE = 23  # 1.0 if the theta1 range holds [-pi, pi]
F_K2S, F_KRS, F_TRS = 24, 25, 26  # multipliers of k2, Kr and Tr (Finger.k2_scale, ...)
F_OFF = 27  # the DH offset between joints 1 and 2 (Finger.offset): joint 2 at a - offset v
FSTRIDE = 28
NGEO = NGLOBAL + 3 * FSTRIDE
NOUT = 15  # out: c (3), b (3), e_u (3), e_z (3), th1, th2, th3


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def _branch_sign(geo, f, H, qx, qy, qz, rho, mode):
    """The branch ``s`` (``-1.0`` or ``+1.0``, ``h_perp = s rho v``) ``mode`` takes first.

    As :func:`handsynth.kinematics._branch_signs`: ``toward`` the branch whose in-plane
    reach ``r = sin psi H - cos psi (s rho + o)`` is not negative (``o`` the DH offset),
    ``front`` the one with ``cos theta1 >= 0``, each settling a tie by the other test. ``f`` is
    the finger's first slot.
    """
    sp, cp = geo[f + F_SPSI], geo[f + F_CPSI]
    shift = cp * geo[f + F_OFF]
    ahead1, ahead2 = sp * H + cp * rho - shift >= 0.0, sp * H - cp * rho - shift >= 0.0
    if mode != MODE_FRONT and ahead1 != ahead2:  # toward, no tie: no need for cos theta1
        return 1.0 if ahead2 else -1.0
    if rho > 0.0:
        cminus = -(qx * geo[f + F_V0X] + qy * geo[f + F_V0Y] + qz * geo[f + F_V0Z]) / rho
        cplus = -cminus
    else:
        cminus = cplus = 1.0
    front1, front2 = cminus >= 0.0, cplus >= 0.0
    if mode == MODE_FRONT:
        use2 = (ahead2 and not ahead1) if front1 == front2 else (front2 and not front1)
    else:
        use2 = front2 and not front1
    return 1.0 if use2 else -1.0


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def _solve_finger(geo, i, px, py, pz, Rc, Nc, mode, angles, out):
    """Finger ``i`` on the branch(es) of ``mode``; True when it passes.

    The reach test and the split ``h = H k + h_perp`` are done once for both branches.
    """
    f = NGLOBAL + FSTRIDE * i
    l, d = geo[f + F_L], geo[f + F_D]
    cx, cy, cz = px + Rc[i, 0], py + Rc[i, 1], pz + Rc[i, 2]
    hx, hy, hz = cx - geo[f + F_AX], cy - geo[f + F_AY], cz  # bases lie in the palm plane
    D2 = (hx * hx + hy * hy) + hz * hz
    if geo[f + F_OFF] == 0.0 and (D2 < (l - d) * (l - d) or D2 > (l + d) * (l + d)):
        return False  # (with a DH offset the reach depends on the branch: _finger tests it)
    # h = H k + h_perp; the flexion plane holds k and v = sign h_perp / rho
    if geo[f + F_SPSI] == 0.0:  # the vertical axis: the same numbers, fewer operations
        H, qx, qy, qz = hz, hx, hy, 0.0
        rho = math.sqrt(qx * qx + qy * qy)
    else:
        kx, ky, kz = geo[f + F_KX], geo[f + F_KY], geo[f + F_KZ]
        H = hx * kx + hy * ky + hz * kz
        qx, qy, qz = hx - H * kx, hy - H * ky, hz - H * kz
        rho = math.sqrt(qx * qx + qy * qy + qz * qz)
    sign = _branch_sign(geo, f, H, qx, qy, qz, rho, mode)
    if _finger(geo, f, cx, cy, cz, D2, H, qx, qy, qz, rho, i, Nc, sign, angles, out):
        return True
    if mode == MODE_ANY:
        return _finger(geo, f, cx, cy, cz, D2, H, qx, qy, qz, rho, i, Nc, -sign, angles, out)
    return False


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def _finger(geo, f, cx, cy, cz, D2, H, qx, qy, qz, rho, i, Nc, sign, angles, out):
    """Solve the finger whose slots start at ``f`` on the branch ``sign`` and test it, from
    its contact ``c``, ``D2 = |c - a|^2`` and the split ``h = H k + h_perp`` (``rho = |h_perp|``).

    ``Nc`` (3, 3): the outward unit normals at the contacts for this orientation.
    ``angles``: 0 tests only, computing an angle only where a limit is too close to decide
    on cosines; 1 also stores ``theta2`` and ``theta3`` exactly (``theta1`` only where it is
    limited, else NaN); 2 stores all three.
    ``out`` (NOUT,) receives ``c (3), b (3), e_u (3), e_z (3), th1, th2, th3``.
    Returns True when reach, contact angle and joint limits pass.
    """
    l, d = geo[f + F_L], geo[f + F_D]
    ax, ay = geo[f + F_AX], geo[f + F_AY]
    kx, ky, kz = geo[f + F_KX], geo[f + F_KY], geo[f + F_KZ]
    if rho > 0.0:
        vx, vy, vz = sign * qx / rho, sign * qy / rho, sign * qz / rho
    else:
        vx, vy, vz = geo[f + F_V0X], geo[f + F_V0Y], geo[f + F_V0Z]
    sp, cp = geo[f + F_SPSI], geo[f + F_CPSI]
    if sp == 0.0:  # the vertical axis (e_z = z): what the general lines below give, exactly
        eux, euy, euz = -vx, -vy, 0.0
        ezx, ezy, ezz = 0.0, 0.0, 1.0
        r = -(sign * rho)
        dz = H
    else:
        eux, euy, euz = sp * kx - cp * vx, sp * ky - cp * vy, sp * kz - cp * vz
        ezx, ezy, ezz = cp * kx + sp * vx, cp * ky + sp * vy, cp * kz + sp * vz
        r = sp * H - sign * cp * rho
        dz = cp * H + sign * sp * rho
    off = geo[f + F_OFF]
    if off != 0.0:  # joint 2 at a - off v: seen from it, s rho + off for s rho (kinematics._branch)
        r, dz = r - cp * off, dz + sp * off
        D2 = H * H + (sign * rho + off) * (sign * rho + off)
        if D2 < (l - d) * (l - d) or D2 > (l + d) * (l + d):
            return False
        ax, ay = ax - off * vx, ay - off * vy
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
    if sp == 0.0:  # e_z = z, e_u horizontal
        bx = ax + l * s2 * eux
        by = ay + l * s2 * euy
        bz = l * c2
    else:
        bx = ax + l * (s2 * eux + c2 * ezx)
        by = ay + l * (s2 * euy + c2 * ezy)
        bz = l * (s2 * euz + c2 * ezz)
    if off != 0.0:  # joint 2 off the palm plane where the joint-1 axis tilts
        bz -= off * vz
    # Contact angle: (c - b) . n <= d cos(limit), n the outward unit normal
    if (cx - bx) * Nc[i, 0] + (cy - by) * Nc[i, 1] + (cz - bz) * Nc[i, 2] > d * geo[G_COS_CONTACT]:
        return False
    th2 = th3 = th1 = np.nan
    if angles > 0 or not (geo[f + F_TH2_HALF] > 0.0 and c2 > MARGIN):
        th2 = math.atan2(s2, c2)
        if th2 < geo[f + F_TH2LO] or th2 > geo[f + F_TH2HI]:
            return False
    c3 = min(1.0, max(-1.0, (D2 - l * l - d * d) / (2.0 * l * d)))
    if angles > 0 or not (c3 < geo[f + F_COS3_LO] - MARGIN and c3 > geo[f + F_COS3_HI] + MARGIN):
        if angles == 0 and (c3 > geo[f + F_COS3_LO] + MARGIN or c3 < geo[f + F_COS3_HI] - MARGIN):
            return False
        th3 = math.acos(c3)
        if th3 < geo[f + F_TH3LO] or th3 > geo[f + F_TH3HI]:
            return False
    if angles == 2 or geo[f + F_TH1_FREE] == 0.0:
        vw0 = vx * geo[f + F_W0X] + vy * geo[f + F_W0Y]
        vv0 = vx * geo[f + F_V0X] + vy * geo[f + F_V0Y] + vz * geo[f + F_V0Z]
        th1 = math.atan2(-vw0, vv0)
        if th1 < geo[f + F_TH1LO] or th1 > geo[f + F_TH1HI]:
            return False
    if angles == 0:
        return True
    out[0], out[1], out[2] = cx, cy, cz
    out[3], out[4], out[5] = bx, by, bz
    out[6], out[7], out[8] = eux, euy, euz
    out[9], out[10], out[11] = ezx, ezy, ezz
    out[12], out[13], out[14] = th1, th2, th3
    return True


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True, nogil=True)
def kinematic_mask(geo, mode, positions, offsets, offsets_t, normals, order, mask, counts):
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
    offsets_t : (9, n_orient) float64
        The same, one contiguous row per finger and coordinate (for the reach pre-filter).
    order : (n_pos,) int64
        The order in which positions are handed to the threads.
    mask : (n_pos * n_orient,) uint8
        Output.
    counts : (n_pos,) int64
        Output, kinematic poses at each position.
    """
    n_or = offsets.shape[0]
    # reach bounds and bases of the three fingers, hoisted out of the pose loops
    lo2, hi2, bx, by = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for i in range(3):
        f = NGLOBAL + FSTRIDE * i
        l, d, off = geo[f + F_L], geo[f + F_D], abs(geo[f + F_OFF])
        lo2[i], hi2[i] = (l - d) * (l - d), (l + d) * (l + d)
        if off != 0.0:  # joint 2 within off of the base: a looser bound, the exact test in _finger
            lo2[i] = max(0.0, abs(l - d) - off) ** 2
            hi2[i] = (l + d + off) ** 2
        bx[i], by[i] = geo[f + F_AX], geo[f + F_AY]
    for kk in prange(order.shape[0]):
        ip = order[kk]
        out = np.empty(NOUT)
        px, py, pz = positions[ip, 0], positions[ip, 1], positions[ip, 2]
        # Branch-free reach of all three fingers over the orientations (vectorizes), then
        # the exact path on the survivors only.
        reach = mask[ip * n_or : (ip + 1) * n_or]
        reach[:] = 1
        for i in range(3):
            ox, oy, oz = offsets_t[3 * i], offsets_t[3 * i + 1], offsets_t[3 * i + 2]
            ax, ay, lo, hi = bx[i], by[i], lo2[i], hi2[i]
            for io in range(n_or):  # the arithmetic of _solve_finger's reach test, exactly
                hx = (px + ox[io]) - ax
                hy = (py + oy[io]) - ay
                dz = pz + oz[io]
                D2 = hx * hx + hy * hy + dz * dz
                reach[io] &= (D2 >= lo) & (D2 <= hi)
        n_ok = 0
        for io in range(n_or):
            if reach[io]:
                Rc = offsets[io]
                Nc = normals[io]
                ok = True
                for i in range(3):
                    if not _solve_finger(geo, i, px, py, pz, Rc, Nc, mode, 0, out):
                        ok = False
                        break
                reach[io] = 1 if ok else 0
                n_ok += 1 if ok else 0
        counts[ip] = n_ok


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True, nogil=True)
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


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def _eliminate(A, steps, rows, cols, det):
    """``steps`` steps of Gaussian elimination with partial pivoting on ``A`` in place
    (``rows`` x ``cols``, constants at each call so that LLVM unrolls the loops), the columns
    right of the pivots (the right-hand sides among them) carried along; ``A[k, k]`` ends up
    holding the pivots' reciprocals. Columns left of the pivot are never read again, so they
    are neither swapped nor zeroed. Returns ``det`` times the pivots and the row swaps'
    signs, or 0.0 at an exactly zero pivot.
    """
    for k in range(steps):
        piv = k
        big = abs(A[k, k])
        for r in range(k + 1, rows):
            if abs(A[r, k]) > big:
                big = abs(A[r, k])
                piv = r
        if big == 0.0:
            return 0.0
        if piv != k:
            det = -det
            for c in range(k, cols):
                A[k, c], A[piv, c] = A[piv, c], A[k, c]
        det *= A[k, k]
        inv = 1.0 / A[k, k]
        A[k, k] = inv
        for r in range(k + 1, rows):
            m = A[r, k] * inv
            if m != 0.0:
                for c in range(k + 1, cols):
                    A[r, c] -= m * A[k, c]
    return det


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def _ja_eliminate(geo, S, u0, v0, E):
    """The part of the ``J_a`` solve (eqs. 11 and 12) that does not depend on ``Tr``, once a pose.

    With the unknowns ordered ``(aτ_11, aτ_21, aτ_31, aτ_12, aτ_22, aτ_32)``, ``J_a^T`` is
    ``[P | Q + Tr R]``: ``P`` the joint-1 wrenches ``s_i1``, ``Q`` the ``s_i2``, ``R`` the
    ``tr_scale_i s_i3``. Three steps of Gaussian elimination with partial pivoting on ``P``'s
    columns (the pivots depend on ``P`` only) reduce ``E = [P | Q | R | u | v]`` (6, 11) in
    place; rows 3-5 then hold the Schur complement ``Q' + Tr R'`` and its right-hand sides,
    which :func:`_ja_solve` finishes for each ``Tr``. ``E[k, k]`` (k < 3) ends up holding the
    pivots' reciprocals. Returns ``det P``'s part of ``det J_a``: the product of the pivots,
    the row swaps' signs and the column order's (-1); 0.0 where a pivot is exactly zero
    (``J_a`` is then singular for every ``Tr``).
    """
    for a in range(6):
        for i in range(3):
            f = NGLOBAL + FSTRIDE * i
            E[a, i] = S[i, 0, a]
            E[a, 3 + i] = S[i, 1, a]
            E[a, 6 + i] = geo[f + F_TRS] * S[i, 2, a]
        E[a, 9], E[a, 10] = u0[a], v0[a]
    # (s_11, s_12 + Tr s_13, s_21, ...) -> (s_11, s_21, s_31, ...): three transpositions, det -1
    return _eliminate(E, 3, 6, 11, -1.0)


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def _ja_solve(E, det_p, tr, M, x_u, x_v):
    """Finish the ``J_a`` solve of :func:`_ja_eliminate` for one ``Tr``: ``J_a^T x_u = u`` and
    ``J_a^T x_v = v`` (eq. 12 at ``k2 = 1``), ``x`` in the interleaved motor order
    ``(aτ_11, aτ_12, aτ_21, ...)``. The 3x3 Schur complement ``M = Q' + Tr R'`` is solved by
    partial pivoting, the three ``P`` rows by back-substitution. Returns ``det J_a``;
    ``x_u``, ``x_v`` are not written where it is 0.0. ``M`` (3, 5) is scratch.
    """
    if det_p == 0.0:
        return 0.0
    for a in range(3):
        for b in range(3):
            M[a, b] = E[3 + a, 3 + b] + tr * E[3 + a, 6 + b]
        M[a, 3], M[a, 4] = E[3 + a, 9], E[3 + a, 10]
    det = _eliminate(M, 3, 3, 5, det_p)
    if det == 0.0:
        return 0.0
    for r in range(2, -1, -1):  # the tendon motors aτ_i2
        s1, s2 = M[r, 3], M[r, 4]
        for c in range(r + 1, 3):
            s1 -= M[r, c] * x_u[2 * c + 1]
            s2 -= M[r, c] * x_v[2 * c + 1]
        x_u[2 * r + 1] = s1 * M[r, r]
        x_v[2 * r + 1] = s2 * M[r, r]
    for r in range(2, -1, -1):  # the joint-1 motors aτ_i1
        s1, s2 = E[r, 9], E[r, 10]
        for c in range(r + 1, 3):
            s1 -= E[r, c] * x_u[2 * c]
            s2 -= E[r, c] * x_v[2 * c]
        for b in range(3):
            q = E[r, 3 + b] + tr * E[r, 6 + b]
            s1 -= q * x_u[2 * b + 1]
            s2 -= q * x_v[2 * b + 1]
        x_u[2 * r] = s1 * E[r, r]
        x_v[2 * r] = s2 * E[r, r]
    return det


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def _finger_wrenches(geo, i, C, B, W, G, S, ftol):
    """The joint wrenches ``s_ij = (g_ij, c_i x g_ij)`` of finger ``i`` (eqs. 3 and 5).

    ``J_fi`` (3x3) has the columns ``k x (c - a)``, ``w x (c - a)``, ``w x (c - b)``; the
    ``g_ij`` are the columns of ``J_fi^{-T}``, from cross products of those columns over
    ``det J_fi``. Fills ``G[i, :, j] = g_ij`` and ``S[i, j] = s_ij`` (moments about the palm
    origin); returns False, leaving them unfilled, where ``|det J_fi| < ftol`` (singular).
    """
    f = NGLOBAL + FSTRIDE * i
    cx, cy, cz = C[i, 0], C[i, 1], C[i, 2]
    kx, ky, kz = geo[f + F_KX], geo[f + F_KY], geo[f + F_KZ]
    wx, wy, wz = W[i, 0], W[i, 1], W[i, 2]
    rax, ray, raz = cx - geo[f + F_AX], cy - geo[f + F_AY], cz
    rbx, rby, rbz = cx - B[i, 0], cy - B[i, 1], cz - B[i, 2]
    # Columns of J_fi: k x (c - a), w x (c - o2), w x (c - b); o2 = a but for a DH offset
    j1x, j1y, j1z = ky * raz - kz * ray, kz * rax - kx * raz, kx * ray - ky * rax
    off = geo[f + F_OFF]
    if off != 0.0:  # o2 = a - off v, v = k x w (the plane's direction off the joint-1 axis)
        vx, vy, vz = ky * wz - kz * wy, kz * wx - kx * wz, kx * wy - ky * wx
        rax, ray, raz = rax + off * vx, ray + off * vy, raz + off * vz
    j2x, j2y, j2z = wy * raz - wz * ray, wz * rax - wx * raz, wx * ray - wy * rax
    j3x, j3y, j3z = wy * rbz - wz * rby, wz * rbx - wx * rbz, wx * rby - wy * rbx
    # Rows of J_fi^{-1} (columns of J_fi^{-T}): cross products / det
    k1x, k1y, k1z = j2y * j3z - j2z * j3y, j2z * j3x - j2x * j3z, j2x * j3y - j2y * j3x
    det = j1x * k1x + j1y * k1y + j1z * k1z
    if not abs(det) >= ftol:
        return False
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
    return True


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def _spring_terms(geo, S, th, d2, d3, u, v):
    """The spring terms of eq. 12 into ``u``, ``v`` (6,), once per pose (they do not depend on
    ``Tr``). With ``k2 = 1``, ``J_a^T aτ = u + Kr v``: ``u`` holds the proximal springs
    ``Σ_i k2s_i (θ_i2 - δ2) s_i2``, ``v`` the distal ones ``Σ_i k2s_i krs_i (θ_i3 - δ3) s_i3``."""
    for a in range(6):
        su, sv = 0.0, 0.0
        for i in range(3):
            f = NGLOBAL + FSTRIDE * i
            su += (th[i, 1] - d2) * geo[f + F_K2S] * S[i, 1, a]
            sv += (th[i, 2] - d3) * (geo[f + F_K2S] * geo[f + F_KRS]) * S[i, 2, a]
        u[a], v[a] = su, sv


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def _force_bases(geo, tr, u, v, G, th, d2, d3, N, FN, FT):
    """Fingertip forces ``f_i = k2 (F_u + Kr F_v)`` (eqs. 6 and 13), split along the normal.

    ``u``, ``v`` (6,): the solved actuation parts (``aτ = u + Kr v`` at ``k2 = 1``); the joint
    torques ``τ_i = (aτ_i1, aτ_i2 - k2 (θ_i2 - δ2), Tr aτ_i2 - k2 Kr (θ_i3 - δ3))`` (eq. 8)
    weigh the ``g_ij``. ``N`` (3, 3): inward unit normals. Fills ``FN[i] = (n·F_u, n·F_v)``
    and ``FT[i] = (F_u, F_v)`` less their normal parts (3 + 3).
    """
    for i in range(3):
        nu, nv = 0.0, 0.0
        f = NGLOBAL + FSTRIDE * i
        tri, ks = tr * geo[f + F_TRS], geo[f + F_K2S]
        for x in range(3):
            fu = (
                u[2 * i] * G[i, x, 0]
                + u[2 * i + 1] * (G[i, x, 1] + tri * G[i, x, 2])
                - (th[i, 1] - d2) * ks * G[i, x, 1]
            )
            fv = (
                v[2 * i] * G[i, x, 0]
                + v[2 * i + 1] * (G[i, x, 1] + tri * G[i, x, 2])
                - (th[i, 2] - d3) * (ks * geo[f + F_KRS]) * G[i, x, 2]
            )
            FT[i, x], FT[i, 3 + x] = fu, fv
            nu += fu * N[i, x]
            nv += fv * N[i, x]
        for x in range(3):
            FT[i, x] -= nu * N[i, x]
            FT[i, 3 + x] -= nv * N[i, x]
        FN[i, 0], FN[i, 1] = nu, nv


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def _in_friction_cones(FN, FT, kr, mu):
    """Every ``f_i = F_u + Kr F_v`` pushes (``n·f > 0``) inside its cone
    ``|f - (n·f) n| <= mu n·f`` (eq. 7), from :func:`_force_bases`' split."""
    for i in range(3):
        fn = FN[i, 0] + kr * FN[i, 1]
        tx = FT[i, 0] + kr * FT[i, 3]
        ty = FT[i, 1] + kr * FT[i, 4]
        tz = FT[i, 2] + kr * FT[i, 5]
        if not (fn > 0.0 and math.sqrt(tx * tx + ty * ty + tz * tz) <= mu * fn):
            return False
    return True


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True, nogil=True)
def evaluate_kinematic(
    geo,
    mode,
    positions,
    offsets,
    normals,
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
    ftol, jtol = geo[G_FINGER_TOL], geo[G_JA_TOL]
    d2, d3 = geo[G_DELTA2], geo[G_DELTA3]
    angles = 2 if detail else 1
    n_blocks = (n_k + block - 1) // block
    for bk in prange(n_blocks):
        out = np.empty(NOUT)
        C = np.empty((3, 3))  # contacts
        B = np.empty((3, 3))  # distal joints
        W = np.empty((3, 3))  # flexion axes w = e_z x e_u
        G = np.empty((3, 3, 3))  # G[i, :, j] = g_ij
        S = np.empty((3, 3, 6))  # S[i, j] = s_ij
        th = np.empty((3, 3))
        E = np.empty((6, 11))  # J_a^T and its right-hand sides, reduced on the joint-1 columns
        M = np.empty((3, 5))  # the Schur complement for one Tr
        u = np.empty((n_tr, 6))
        v = np.empty((n_tr, 6))
        u0 = np.empty(6)  # the spring terms, the same for every Tr
        v0 = np.empty(6)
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
            Nc = normals[io]
            for i in range(3):
                _solve_finger(geo, i, px, py, pz, Rc, Nc, mode, angles, out)
                for j in range(3):
                    C[i, j] = out[j]
                    B[i, j] = out[3 + j]
                    th[i, j] = out[12 + j]
                    if detail:
                        q_out[k, i, j] = out[12 + j]
                # w = e_z x e_u
                W[i, 0] = out[10] * out[8] - out[11] * out[7]
                W[i, 1] = out[11] * out[6] - out[9] * out[8]
                W[i, 2] = out[9] * out[7] - out[10] * out[6]
            singular = False
            for i in range(3):
                if not _finger_wrenches(geo, i, C, B, W, G, S, ftol):
                    singular = True
                    break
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
                    N[i, x] = -Nc[i, x]  # inward
            _spring_terms(geo, S, th, d2, d3, u0, v0)
            det_p = _ja_eliminate(geo, S, u0, v0, E)
            for t in range(n_tr):
                dets[t] = _ja_solve(E, det_p, tr_unique[t], M, u[t], v[t])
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
                    _force_bases(geo, tr_unique[t], u[t], v[t], G, th, d2, d3, N, FN[t], FT[t])
                    ready[t] = True
                if ok:
                    ok = _in_friction_cones(FN[t], FT[t], kr, mu)
                under_out[m, k] = ok
