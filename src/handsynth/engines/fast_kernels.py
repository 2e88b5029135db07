"""Numba kernels of the fast engine: the model of ``kinematics``, ``jacobian`` and
``statics``, pose by pose, with early exit and no per-pose allocation, for any hand of
:mod:`handsynth.hands.hand` (the paper's hand is one).

Two passes. :func:`kinematic_mask` runs over every pose of the grid (positions in a
shuffled order, so the feasible poses, which cluster at low ``z``, spread over the
threads). Per position, a branch-free reach pre-filter of all three fingers over every
orientation (no square root, no trigonometry; contiguous per-finger rows of the contact
offsets, so it vectorizes), then the exact path on the survivors only, stopping at the first
test that fails: per finger the contact angle (square roots) and the joint limits (on
cosines, see below).
:func:`evaluate_kinematic` runs over the kinematic poses only: the pose by
:func:`handsynth.engines.pose_kernel.solve_pose` (joint angles, finger Jacobians by closed-form
3x3 inverses, the joint wrenches), then ``J_a`` reduced once a pose on its joint-1 columns
and finished by a 3x3 Schur complement for each unique ``Tr`` (two right-hand sides ``u``
and ``v``, so that ``aτ = k2 (u + Kr v)`` costs one multiply-add per ``Kr``), friction
cones and tendon signs.

The helpers are compiled once each and inlined by LLVM (``forceinline``), not by Numba
(``inline="always"`` types the inlined code again at every call site: inlining that way
made three quarters of a 25-33 s first compile, against 9 s now). They take no reference
counts (``_nrt=False``: they allocate nothing and return no array), without which every
call would count its array arguments up and down atomically, 15-20 % of the second pass.

The scalars of the hand come in one float64 array ``geo``, and a pose in the packed ``V``
and ``J``, as ``pose_kernel``'s module docstring lays them out (the slot names are its).

In the first pass the joint limits are tested on cosines (``theta2`` in ``[-pi/2, pi/2]``
iff ``cos theta2 >= 0``; ``theta3 = acos(c3)`` against ``cos`` of its limits) and the exact
``atan2``/``acos`` run only within ``MARGIN`` of a limit, so both passes, and the reference
engine, take the same decisions.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .pose_kernel import (
    F_AX,
    F_AY,
    F_D,
    F_K2S,
    F_KRS,
    F_L,
    F_OFF,
    F_TIP,
    F_TRS,
    FSTRIDE,
    G_DELTA2,
    G_DELTA3,
    G_JA_TOL,
    J_S,
    NGLOBAL,
    NJ_POSE,
    NV_POSE,
    POSE_SINGULAR,
    V_G,
    V_N,
    V_TH,
    _solve_finger,
    solve_pose,
)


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
        summed as :func:`handsynth.model.kinematics.contact_points` sums it.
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
    lo2, hi2, bx, by, tip = np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for i in range(3):
        f = NGLOBAL + FSTRIDE * i
        tip[i] = geo[f + F_TIP]
        l, d, off = geo[f + F_L], geo[f + F_D], abs(geo[f + F_OFF])
        lo2[i], hi2[i] = (l - d) * (l - d), (l + d) * (l + d)
        if off != 0.0:  # joint 2 within off of the base: a looser bound, the exact test in _finger
            lo2[i] = max(0.0, abs(l - d) - off) ** 2
            hi2[i] = (l + d + off) ** 2
        bx[i], by[i] = geo[f + F_AX], geo[f + F_AY]
    for kk in prange(order.shape[0]):
        ip = order[kk]
        V = np.empty((NV_POSE, 3))  # the finger solve's rows (written only with angles > 0)
        px, py, pz = positions[ip, 0], positions[ip, 1], positions[ip, 2]
        # Branch-free reach of all three fingers over the orientations (vectorizes), then
        # the exact path on the survivors only.
        reach = mask[ip * n_or : (ip + 1) * n_or]
        reach[:] = 1
        for i in range(3):
            ox, oy, oz = offsets_t[3 * i], offsets_t[3 * i + 1], offsets_t[3 * i + 2]
            ax, ay, lo, hi = bx[i], by[i], lo2[i], hi2[i]
            r = tip[i]
            if r == 0.0:
                for io in range(n_or):  # the arithmetic of _solve_finger's reach test, exactly
                    hx = (px + ox[io]) - ax
                    hy = (py + oy[io]) - ay
                    dz = pz + oz[io]
                    D2 = hx * hx + hy * hy + dz * dz
                    reach[io] &= (D2 >= lo) & (D2 <= hi)
            else:  # a pad: its centre t = c + r n, as _solve_finger forms it
                for io in range(n_or):
                    hx = ((px + ox[io]) + r * normals[io, i, 0]) - ax
                    hy = ((py + oy[io]) + r * normals[io, i, 1]) - ay
                    dz = (pz + oz[io]) + r * normals[io, i, 2]
                    D2 = hx * hx + hy * hy + dz * dz
                    reach[io] &= (D2 >= lo) & (D2 <= hi)
        n_ok = 0
        for io in range(n_or):
            if reach[io]:
                Rc = offsets[io]
                Nc = normals[io]
                ok = True
                for i in range(3):
                    if not _solve_finger(geo, i, px, py, pz, Rc, Nc, mode, 0, V):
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
def _ja_eliminate(geo, J, u0, v0, E):
    """The part of the ``J_a`` solve (eqs. 11 and 12) that does not depend on ``Tr``, once a pose.

    With the unknowns ordered ``(aτ_11, aτ_21, aτ_31, aτ_12, aτ_22, aτ_32)``, ``J_a^T`` is
    ``[P | Q + Tr R]``: ``P`` the joint-1 wrenches ``s_i1`` (the pose's ``J_S`` rows), ``Q`` the ``s_i2``, ``R`` the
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
            E[a, i] = J[J_S + 3 * i, a]
            E[a, 3 + i] = J[J_S + 3 * i + 1, a]
            E[a, 6 + i] = geo[f + F_TRS] * J[J_S + 3 * i + 2, a]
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
def _spring_terms(geo, V, J, d2, d3, u, v):
    """The spring terms of eq. 12 into ``u``, ``v`` (6,), once per pose (they do not depend on
    ``Tr``), from the pose's ``V`` and ``J`` (``pose_kernel``). With ``k2 = 1``,
    ``J_a^T aτ = u + Kr v``: ``u`` holds the proximal springs
    ``Σ_i k2s_i (θ_i2 - δ2) s_i2``, ``v`` the distal ones ``Σ_i k2s_i krs_i (θ_i3 - δ3) s_i3``."""
    for a in range(6):
        su, sv = 0.0, 0.0
        for i in range(3):
            f = NGLOBAL + FSTRIDE * i
            su += (V[V_TH + i, 1] - d2) * geo[f + F_K2S] * J[J_S + 3 * i + 1, a]
            sv += (V[V_TH + i, 2] - d3) * (geo[f + F_K2S] * geo[f + F_KRS]) * J[J_S + 3 * i + 2, a]
        u[a], v[a] = su, sv


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def _force_bases(geo, tr, u, v, V, d2, d3, FN, FT):
    """Fingertip forces ``f_i = k2 (F_u + Kr F_v)`` (eqs. 6 and 13), split along the normal.

    ``u``, ``v`` (6,): the solved actuation parts (``aτ = u + Kr v`` at ``k2 = 1``); the joint
    torques ``τ_i = (aτ_i1, aτ_i2 - k2 (θ_i2 - δ2), Tr aτ_i2 - k2 Kr (θ_i3 - δ3))`` (eq. 8)
    weigh the ``g_ij`` (the pose's ``V_G`` rows), split along the inward normals (``V_N``).
    Fills ``FN[i] = (n·F_u, n·F_v)`` and ``FT[i] = (F_u, F_v)`` less their normal parts (3 + 3).
    """
    for i in range(3):
        nu, nv = 0.0, 0.0
        f = NGLOBAL + FSTRIDE * i
        tri, ks = tr * geo[f + F_TRS], geo[f + F_K2S]
        for x in range(3):
            g0, g1, g2 = V[V_G + 3 * i, x], V[V_G + 3 * i + 1, x], V[V_G + 3 * i + 2, x]
            fu = u[2 * i] * g0 + u[2 * i + 1] * (g1 + tri * g2) - (V[V_TH + i, 1] - d2) * ks * g1
            fv = v[2 * i] * g0 + v[2 * i + 1] * (g1 + tri * g2) - (V[V_TH + i, 2] - d3) * (ks * geo[f + F_KRS]) * g2
            FT[i, x], FT[i, 3 + x] = fu, fv
            nu += fu * V[V_N + i, x]
            nv += fv * V[V_N + i, x]
        for x in range(3):
            FT[i, x] -= nu * V[V_N + i, x]
            FT[i, 3 + x] -= nv * V[V_N + i, x]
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
    jtol = geo[G_JA_TOL]
    d2, d3 = geo[G_DELTA2], geo[G_DELTA3]
    angles = 2 if detail else 1
    n_blocks = (n_k + block - 1) // block
    for bk in prange(n_blocks):
        V = np.empty((NV_POSE, 3))  # the pose (pose_kernel's slots)
        J = np.empty((NJ_POSE, 6))
        E = np.empty((6, 11))  # J_a^T and its right-hand sides, reduced on the joint-1 columns
        M = np.empty((3, 5))  # the Schur complement for one Tr
        u = np.empty((n_tr, 6))
        v = np.empty((n_tr, 6))
        u0 = np.empty(6)  # the spring terms, the same for every Tr
        v0 = np.empty(6)
        dets = np.empty(n_tr)
        FN = np.empty((n_tr, 3, 2))  # normal parts of the force bases F_u, F_v
        FT = np.empty((n_tr, 3, 6))  # tangential parts
        ready = np.empty(n_tr, dtype=np.bool_)  # FN, FT computed for this pose and Tr
        for k in range(bk * block, min(n_k, (bk + 1) * block)):
            pk = pose_index[k]
            ip, io = pk // n_or, pk % n_or
            px, py, pz = positions[ip, 0], positions[ip, 1], positions[ip, 2]
            Rc = offsets[io]
            Nc = normals[io]
            # kinematic poses: every finger passes (the mask's decisions), only singularity is new
            singular = solve_pose(geo, mode, px, py, pz, Rc, Nc, angles, V, J) == POSE_SINGULAR
            if detail:
                for i in range(3):
                    for j in range(3):
                        q_out[k, i, j] = V[V_TH + i, j]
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
            _spring_terms(geo, V, J, d2, d3, u0, v0)
            det_p = _ja_eliminate(geo, J, u0, v0, E)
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
                    _force_bases(geo, tr_unique[t], u[t], v[t], V, d2, d3, FN[t], FT[t])
                    ready[t] = True
                if ok:
                    ok = _in_friction_cones(FN[t], FT[t], kr, mu)
                under_out[m, k] = ok
