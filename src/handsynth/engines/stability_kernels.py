"""Numba kernels of the fast engine's stability (docs/model.md "Stability", S1-S12): the
arithmetic of :mod:`handsynth.stability`, pose by pose, with no per-pose allocation.

For every under-actuated pose of one parameter set, :func:`stability` solves the fingers
and the ``J_a`` system again with ``fast_kernels``' own helpers (so the statics are those
the workspace decision used), then builds

- the joint motion per object twist ``Jp`` (9 x 6, S3): row ``3i + j`` is the wrench
  ``(g_ij, r_i x g_ij)`` with its moment about the object centre;
- the joint block of the Lagrangian Hessian ``Hqq`` (S6, three 3 x 3 blocks), the reduced
  Hessian ``H_r = Jp^T Hqq Jp + H_ww`` (S7) and the servo coordinates' motion per twist
  ``BJ`` (6 x 6, S9; ``P = BJ^T BJ``);
- ``stable`` (S8) by a Cholesky factorization of ``H_r - tol I`` (it succeeds exactly when
  ``lambda_min(H_r) > tol``, up to rounding);
- ``kp*`` (S10) as the largest eigenvalue of ``BJ^-T (tol I - H_r) BJ^-1``, which has the
  eigenvalues of the reference's ``L^-1 (tol I - H_r) L^-T`` (``P = L L^T``; ``BJ = U L^T``
  with ``U`` orthogonal); ``BJ`` is ``J_a``'s transpose with the moments taken about the
  object centre, so it is invertible wherever ``J_a`` is;
- with ``detail``, the smallest eigenvalue of ``H_r`` and its unit eigenvector (cyclic
  Jacobi, :func:`_jacobi`);
- the margins (S11-S12) on the poses held under each actuation, with the reference's own
  search over the cone (:data:`handsynth.stability.CONE_ANGLES` angles, then
  ``CONE_REFINE`` grids of 33 about the best), on squared distances (no square root per
  angle: the minimum is the same).

The 6 x 6 eigenproblems are written out (Jacobi rotations) rather than calls to LAPACK: a
LAPACK call per pose costs more than the whole under-actuated evaluation of that pose
(``np.linalg.eigvalsh`` in a Numba loop: 1.6 us per 6 x 6 matrix on the development VM).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .fast_kernels import (
    F_AX,
    F_AY,
    F_K2S,
    F_KRS,
    F_KX,
    F_KY,
    F_KZ,
    F_OFF,
    F_TRS,
    FSTRIDE,
    G_DELTA2,
    G_DELTA3,
    G_FINGER_TOL,
    G_JA_TOL,
    NGLOBAL,
    NOUT,
    _eliminate,
    _finger_wrenches,
    _ja_eliminate,
    _ja_solve,
    _solve_finger,
    _spring_terms,
)

JACOBI_SWEEPS = 60
"""Most sweeps of the cyclic Jacobi method (a 6 x 6 matrix needs 6-10)."""
JACOBI_TOL = 1e-30
"""Jacobi stops when the off-diagonal sum of squares is below this share of the matrix's."""

_OPTS = dict(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
_CALLED = dict(cache=True, fastmath=False, error_model="numpy", _nrt=False)
"""For the long helpers called at several places (the margins, the cone search): compiled
once, called, not inlined at every call site (inlining them doubled the first compile)."""


@njit(**_OPTS)
def _jacobi(A, V, vectors):
    """Eigenvalues of the symmetric 6 x 6 ``A`` onto its diagonal (in place, cyclic Jacobi);
    with ``vectors``, the unit eigenvectors into ``V``'s columns."""
    n = 6
    if vectors:
        for a in range(n):
            for b in range(n):
                V[a, b] = 1.0 if a == b else 0.0
    total = 0.0
    for a in range(n):
        for b in range(n):
            total += A[a, b] * A[a, b]
    for _ in range(JACOBI_SWEEPS):
        off = 0.0
        for a in range(n - 1):
            for b in range(a + 1, n):
                off += A[a, b] * A[a, b]
        if not off > JACOBI_TOL * total:
            return
        for p in range(n - 1):
            for q in range(p + 1, n):
                apq = A[p, q]
                if apq == 0.0:
                    continue
                theta = (A[q, q] - A[p, p]) / (2.0 * apq)
                if abs(theta) > 1e150:
                    t = 0.5 / theta
                else:
                    t = 1.0 / (abs(theta) + math.sqrt(theta * theta + 1.0))
                    if theta < 0.0:
                        t = -t
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for k in range(n):
                    akp, akq = A[k, p], A[k, q]
                    A[k, p], A[k, q] = c * akp - s * akq, s * akp + c * akq
                for k in range(n):
                    apk, aqk = A[p, k], A[q, k]
                    A[p, k], A[q, k] = c * apk - s * aqk, s * apk + c * aqk
                A[p, q] = A[q, p] = 0.0
                if vectors:
                    for k in range(n):
                        vkp, vkq = V[k, p], V[k, q]
                        V[k, p], V[k, q] = c * vkp - s * vkq, s * vkp + c * vkq


@njit(**_OPTS)
def _largest_eigenvalue(A, d, e):
    """The largest eigenvalue of the symmetric 6 x 6 ``A`` (destroyed): Householder reduction
    to a tridiagonal ``(d, e)`` (scratch, 6 each), then bisection on Sturm counts from
    Gershgorin's bound, to the last bit."""
    n = 6
    for k in range(n - 2):
        s2 = 0.0
        for r in range(k + 1, n):
            s2 += A[r, k] * A[r, k]
        x0 = A[k + 1, k]
        norm = math.sqrt(s2)
        alpha = -norm if x0 >= 0.0 else norm
        d[k] = A[k, k]
        e[k] = alpha
        vv = s2 - x0 * x0 + (x0 - alpha) * (x0 - alpha)  # |x - alpha e1|^2
        if not vv > 0.0:
            e[k] = x0
            continue
        A[k + 1, k] = x0 - alpha  # v, kept in column k below the diagonal
        beta = 2.0 / vv
        vp = 0.0
        for r in range(k + 1, n):  # p = beta A22 v, kept in row k right of the diagonal
            t = 0.0
            for c in range(k + 1, n):
                t += A[r, c] * A[c, k]
            A[k, r] = beta * t
            vp += A[r, k] * A[k, r]
        K = 0.5 * beta * vp
        for r in range(k + 1, n):  # w = p - K v
            A[k, r] -= K * A[r, k]
        for r in range(k + 1, n):  # A22 -= v w^T + w v^T
            for c in range(k + 1, n):
                A[r, c] -= A[r, k] * A[k, c] + A[k, r] * A[c, k]
    d[n - 2], d[n - 1], e[n - 2] = A[n - 2, n - 2], A[n - 1, n - 1], A[n - 1, n - 2]
    e[n - 1] = 0.0
    lo, hi = np.inf, -np.inf
    for i in range(n):
        r = abs(e[i]) + (abs(e[i - 1]) if i > 0 else 0.0)
        lo, hi = min(lo, d[i] - r), max(hi, d[i] + r)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if not (lo < mid < hi):
            break
        below = 0  # eigenvalues below mid (Sturm)
        q = d[0] - mid
        for i in range(n):
            if i > 0:
                q = d[i] - mid - e[i - 1] * e[i - 1] / q
            if q == 0.0:
                q = -1e-300
            below += q < 0.0
        if below == n:
            hi = mid
        else:
            lo = mid
    return hi


@njit(**_OPTS)
def _cholesky(A, shift, L):
    """``A - shift I = L L^T`` (6 x 6, lower ``L``); False where a pivot is not positive."""
    for j in range(6):
        s = A[j, j] - shift
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, 6):
            t = A[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / d
        for i in range(j):
            L[i, j] = 0.0
    return True


@njit(**_OPTS)
def _cholesky_inverse(L, X):
    """``X = (L L^T)^-1`` from the lower factor ``L`` (6 x 6)."""
    for c in range(6):  # column c of the inverse: L y = e_c, then L^T x = y
        for r in range(6):
            s = 1.0 if r == c else 0.0
            for k in range(r):
                s -= L[r, k] * X[k, c]
            X[r, c] = s / L[r, r]
        for r in range(5, -1, -1):
            s = X[r, c]
            for k in range(r + 1, 6):
                s -= L[k, r] * X[k, c]
            X[r, c] = s / L[r, r]


@njit(**_OPTS)
def _inverse_transpose(BJ, A, X):
    """``X = BJ^-T`` (6 x 6) by Gaussian elimination with partial pivoting on
    ``A = [BJ^T | I]`` (6 x 12, scratch); False where a pivot is exactly zero."""
    for r in range(6):
        for c in range(6):
            A[r, c] = BJ[c, r]
            A[r, 6 + c] = 1.0 if r == c else 0.0
    if _eliminate(A, 6, 6, 12, 1.0) == 0.0:
        return False
    for c in range(6):
        for r in range(5, -1, -1):
            s = A[r, 6 + c]
            for k in range(r + 1, 6):
                s -= A[r, k] * X[k, c]
            X[r, c] = s * A[r, r]  # the pivot's reciprocal
    return True


@njit(**_CALLED)
def _cone_distance(mu, N, T1, T2, i, lam, D, col, cos0, sin0, cosf, sinf):
    """Contact ``i``: ``min over psi of (h_psi . lambda_i) / |D^T h_psi|`` (S12) and its ``psi``,
    ``D[i, s, col + l]`` the contact force's change per unit load ``l``; the reference's search
    (:func:`handsynth.stability._cone_distance`) on squared distances. ``cos0``, ``sin0``: the
    first grid; ``cosf``, ``sinf`` (levels, 33): the offsets of the finer ones."""
    nx, ny, nz = N[i, 0], N[i, 1], N[i, 2]
    a0 = mu * (lam[i, 0] * nx + lam[i, 1] * ny + lam[i, 2] * nz)
    a1 = lam[i, 0] * T1[i, 0] + lam[i, 1] * T1[i, 1] + lam[i, 2] * T1[i, 2]
    a2 = lam[i, 0] * T2[i, 0] + lam[i, 1] * T2[i, 1] + lam[i, 2] * T2[i, 2]
    # D^T h = d0 - cos(psi) d1 - sin(psi) d2
    d0x = mu * (nx * D[i, 0, col] + ny * D[i, 1, col] + nz * D[i, 2, col])
    d0y = mu * (nx * D[i, 0, col + 1] + ny * D[i, 1, col + 1] + nz * D[i, 2, col + 1])
    d0z = mu * (nx * D[i, 0, col + 2] + ny * D[i, 1, col + 2] + nz * D[i, 2, col + 2])
    d1x = T1[i, 0] * D[i, 0, col] + T1[i, 1] * D[i, 1, col] + T1[i, 2] * D[i, 2, col]
    d1y = T1[i, 0] * D[i, 0, col + 1] + T1[i, 1] * D[i, 1, col + 1] + T1[i, 2] * D[i, 2, col + 1]
    d1z = T1[i, 0] * D[i, 0, col + 2] + T1[i, 1] * D[i, 1, col + 2] + T1[i, 2] * D[i, 2, col + 2]
    d2x = T2[i, 0] * D[i, 0, col] + T2[i, 1] * D[i, 1, col] + T2[i, 2] * D[i, 2, col]
    d2y = T2[i, 0] * D[i, 0, col + 1] + T2[i, 1] * D[i, 1, col + 1] + T2[i, 2] * D[i, 2, col + 1]
    d2z = T2[i, 0] * D[i, 0, col + 2] + T2[i, 1] * D[i, 1, col + 2] + T2[i, 2] * D[i, 2, col + 2]
    n0 = cos0.shape[0]
    best, bc, bs, bpsi = np.inf, 1.0, 0.0, 0.0
    for a in range(n0):
        v = _dist2(a0, a1, a2, d0x, d0y, d0z, d1x, d1y, d1z, d2x, d2y, d2z, cos0[a], sin0[a])
        if v < best:
            best, bc, bs, bpsi = v, cos0[a], sin0[a], a * (2.0 * np.pi / n0)
    step = 2.0 * np.pi / n0
    n_f = cosf.shape[1]
    for lev in range(cosf.shape[0]):
        c0, s0, p0 = bc, bs, bpsi
        best = np.inf
        for m in range(n_f):
            c = c0 * cosf[lev, m] - s0 * sinf[lev, m]
            s = s0 * cosf[lev, m] + c0 * sinf[lev, m]
            v = _dist2(a0, a1, a2, d0x, d0y, d0z, d1x, d1y, d1z, d2x, d2y, d2z, c, s)
            if v < best:
                best, bc, bs = v, c, s
                bpsi = p0 + step * (2.0 * m / (n_f - 1) - 1.0)
        step /= 16.0
    return math.sqrt(best), bpsi


@njit(**_OPTS)
def _dist2(a0, a1, a2, d0x, d0y, d0z, d1x, d1y, d1z, d2x, d2y, d2z, c, s):
    """The squared distance ``(max(h . lambda, 0) / |D^T h|)^2`` at one angle (inf where the
    load does not move the contact force against ``h``)."""
    x = d0x - c * d1x - s * d2x
    y = d0y - c * d1y - s * d2y
    z = d0z - c * d1z - s * d2z
    den = x * x + y * y + z * z
    if not den > 0.0:
        return np.inf
    num = a0 - c * a1 - s * a2
    if num <= 0.0:
        return 0.0
    return num * num / den


@njit(**_CALLED)
def _margins(
    S, kp, Jp, Hqq, G, lam, N, T1, T2, ta, trs_tr, mu, cos0, sin0, cosf, sinf, L, Y, dq, dlam, dtau, cone, out
):
    """Force and moment margins and the weakest force direction under stiffness ``S`` (S11-S12)
    into ``out`` (force, moment, wx, wy, wz); False where ``S`` is not positive definite.
    ``L``, ``Y``, ``dq``, ``dlam``, ``dtau`` and ``cone`` (2, 3) are scratch."""
    if not _cholesky(S, 0.0, L):
        return False
    _cholesky_inverse(L, Y)  # S11: the twist per unit load, one column per load
    for r in range(9):
        for c in range(6):
            t = 0.0
            for k in range(6):
                t += Jp[r, k] * Y[k, c]
            dq[r, c] = t
    for i in range(3):
        tri = trs_tr[i]
        for c in range(6):
            # Joint generalized force the contacts must take: springs + preload + servos.
            q0, q1, q2 = dq[3 * i, c], dq[3 * i + 1, c], dq[3 * i + 2, c]
            lt = q1 + tri * q2  # the tendon length's change
            g0 = Hqq[i, 0, 0] * q0 + Hqq[i, 0, 1] * q1 + Hqq[i, 0, 2] * q2 + kp * q0
            g1 = Hqq[i, 1, 0] * q0 + Hqq[i, 1, 1] * q1 + Hqq[i, 1, 2] * q2 + kp * lt
            g2 = Hqq[i, 2, 0] * q0 + Hqq[i, 2, 1] * q1 + Hqq[i, 2, 2] * q2 + kp * tri * lt
            for x in range(3):  # lambda_i = J_fi^-T tau_i (eq. 6)
                dlam[i, x, c] = -(G[i, x, 0] * g0 + G[i, x, 1] * g1 + G[i, x, 2] * g2)
            dtau[i, c] = -kp * lt  # the tendon's tension change (position control)
    tendon_force, tendon_arg = np.inf, 0
    for load in range(2):
        col = 3 * load
        tb, targ = np.inf, 0
        for i in range(3):
            tn = math.sqrt(dtau[i, col] ** 2 + dtau[i, col + 1] ** 2 + dtau[i, col + 2] ** 2)
            per = max(ta[2 * i + 1], 0.0) / tn if tn > 0.0 else np.inf
            if per < tb:
                tb, targ = per, i
        if load == 0:
            tendon_force, tendon_arg = tb, targ
        cb = np.inf
        for i in range(3):
            d, psi = _cone_distance(mu, N, T1, T2, i, lam, dlam, col, cos0, sin0, cosf, sinf)
            if load == 0:
                cone[0, i], cone[1, i] = d, psi
            cb = min(cb, d)
        out[load] = min(cb, tb)
    ci = 0
    for i in range(1, 3):
        if cone[0, i] < cone[0, ci]:
            ci = i
    if cone[0, ci] <= tendon_force:  # the binding half-space's normal mapped to the load
        c, s = math.cos(cone[1, ci]), math.sin(cone[1, ci])
        h0 = mu * N[ci, 0] - c * T1[ci, 0] - s * T2[ci, 0]
        h1 = mu * N[ci, 1] - c * T1[ci, 1] - s * T2[ci, 1]
        h2 = mu * N[ci, 2] - c * T1[ci, 2] - s * T2[ci, 2]
        gx = h0 * dlam[ci, 0, 0] + h1 * dlam[ci, 1, 0] + h2 * dlam[ci, 2, 0]
        gy = h0 * dlam[ci, 0, 1] + h1 * dlam[ci, 1, 1] + h2 * dlam[ci, 2, 1]
        gz = h0 * dlam[ci, 0, 2] + h1 * dlam[ci, 1, 2] + h2 * dlam[ci, 2, 2]
    else:  # the load that slackens the binding tendon fastest
        gx, gy, gz = dtau[tendon_arg, 0], dtau[tendon_arg, 1], dtau[tendon_arg, 2]
    g = max(math.sqrt(gx * gx + gy * gy + gz * gz), 1e-300)
    out[2], out[3], out[4] = -gx / g, -gy / g, -gz / g
    return True


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True, nogil=True)
def stability(
    geo,
    mode,
    positions,
    offsets,
    normals,
    pose_index,
    tr,
    kr,
    mu,
    tol,
    kp,
    detail,
    cos0,
    sin0,
    cosf,
    sinf,
    block,
    stable_out,
    kp_out,
    eig_out,
    mode_out,
    margin_out,
    servo_out,
):
    """Stability, ``kp*`` and margins of under-actuated poses, with ``k2 = 1``.

    Parameters
    ----------
    pose_index : (n,) int64
        Grid indices of under-actuated poses of this parameter set.
    tr, kr, mu : float
        The parameter set.
    tol : float
        ``ModelOptions.stability_tol``.
    kp : float
        Servo stiffness of the position-control margins; 0 for none.
    detail : bool
        Fill ``eig_out`` and ``mode_out``.
    cos0, sin0 : (CONE_ANGLES,) float64
        The cone search's first grid.
    cosf, sinf : (CONE_REFINE + 1, 33) float64
        Cosines and sines of the finer grids' offsets.
    stable_out : (n,) bool
    kp_out : (n,) float64
    eig_out : (n,) float64
    mode_out : (n, 6) float64
    margin_out : (n, 5) float64
        Force control: force margin, moment margin, weakest force direction (NaN where not stable).
    servo_out : (n, 5) float64
        The same at ``kp`` (not written where ``kp`` is 0).
    """
    n = pose_index.shape[0]
    n_blocks = (n + block - 1) // block
    for bk in prange(n_blocks):
        out = np.empty(NOUT)
        C = np.empty((3, 3))
        B = np.empty((3, 3))
        W = np.empty((3, 3))
        G = np.empty((3, 3, 3))
        S = np.empty((3, 3, 6))
        th = np.empty((3, 3))
        E = np.empty((6, 11))
        M3 = np.empty((3, 5))
        u, v, u0, v0, ta = np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6)
        lam = np.empty((3, 3))
        R = np.empty((3, 3))
        N, T1, T2 = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
        Jp = np.empty((9, 6))
        Hqq = np.empty((3, 3, 3))
        H = np.empty((6, 6))
        BJ = np.empty((6, 6))
        Sx = np.empty((6, 6))
        L = np.empty((6, 6))
        X = np.empty((6, 6))
        A12 = np.empty((6, 12))
        V = np.empty((6, 6))
        Y = np.empty((6, 6))
        dq = np.empty((9, 6))
        dlam = np.empty((3, 3, 6))
        dtau = np.empty((3, 6))
        trs_tr = np.empty(3)
        res = np.empty(5)
        tri_d, tri_e = np.empty(6), np.empty(6)
        cone = np.empty((2, 3))
        for k in range(bk * block, min(n, (bk + 1) * block)):
            _pose(
                k,
                geo,
                mode,
                positions,
                offsets,
                normals,
                pose_index,
                tr,
                kr,
                mu,
                tol,
                kp,
                detail,
                cos0,
                sin0,
                cosf,
                sinf,
                stable_out,
                kp_out,
                eig_out,
                mode_out,
                margin_out,
                servo_out,
                out,
                C,
                B,
                W,
                G,
                S,
                th,
                E,
                M3,
                u,
                v,
                u0,
                v0,
                ta,
                lam,
                R,
                N,
                T1,
                T2,
                Jp,
                Hqq,
                H,
                BJ,
                Sx,
                L,
                X,
                A12,
                V,
                Y,
                dq,
                dlam,
                dtau,
                trs_tr,
                res,
                tri_d,
                tri_e,
                cone,
            )


@njit(**_CALLED)
def _pose(
    k,
    geo,
    mode,
    positions,
    offsets,
    normals,
    pose_index,
    tr,
    kr,
    mu,
    tol,
    kp,
    detail,
    cos0,
    sin0,
    cosf,
    sinf,
    stable_out,
    kp_out,
    eig_out,
    mode_out,
    margin_out,
    servo_out,
    out,
    C,
    B,
    W,
    G,
    S,
    th,
    E,
    M3,
    u,
    v,
    u0,
    v0,
    ta,
    lam,
    R,
    N,
    T1,
    T2,
    Jp,
    Hqq,
    H,
    BJ,
    Sx,
    L,
    X,
    A12,
    V,
    Y,
    dq,
    dlam,
    dtau,
    trs_tr,
    res,
    tri_d,
    tri_e,
    cone,
):
    """One pose of :func:`stability` (``k``: its place in ``pose_index``); the rest scratch.
    Called, not inlined: the parallel loop's analysis of a body this long took most of a
    20 s first compile."""
    n_or = offsets.shape[0]
    ftol, jtol = geo[G_FINGER_TOL], geo[G_JA_TOL]
    d2, d3 = geo[G_DELTA2], geo[G_DELTA3]
    pk = pose_index[k]
    ip, io = pk // n_or, pk % n_or
    px, py, pz = positions[ip, 0], positions[ip, 1], positions[ip, 2]
    Rc = offsets[io]
    Nc = normals[io]
    for i in range(3):
        _solve_finger(geo, i, px, py, pz, Rc, Nc, mode, 1, out)
        for j in range(3):
            C[i, j], B[i, j], th[i, j] = out[j], out[3 + j], out[12 + j]
        W[i, 0] = out[10] * out[8] - out[11] * out[7]
        W[i, 1] = out[11] * out[6] - out[9] * out[8]
        W[i, 2] = out[9] * out[7] - out[10] * out[6]
    ok = True
    for i in range(3):
        ok = ok and _finger_wrenches(geo, i, C, B, W, G, S, ftol)
    if ok:
        _spring_terms(geo, S, th, d2, d3, u0, v0)
        det = _ja_solve(E, _ja_eliminate(geo, S, u0, v0, E), tr, M3, u, v)
        ok = abs(det) >= jtol
    stable_out[k] = False
    kp_out[k] = eig_out[k] = np.nan
    for a in range(5):
        margin_out[k, a] = np.nan
        if kp > 0.0:
            servo_out[k, a] = np.nan
    for a in range(6):
        mode_out[k, a] = np.nan
    if not ok:  # not an under-actuated pose of this parameter set: nothing to say
        return
    for a in range(6):
        ta[a] = u[a] + kr * v[a]
    # Fingertip forces (the Lagrange multipliers, S5) from the torques of eq. 8.
    for i in range(3):
        f = NGLOBAL + FSTRIDE * i
        ks, krs, tri = geo[f + F_K2S], geo[f + F_KRS], tr * geo[f + F_TRS]
        trs_tr[i] = tri
        t0 = ta[2 * i]
        t1 = ta[2 * i + 1] - ks * (th[i, 1] - d2)
        t2 = tri * ta[2 * i + 1] - kr * ks * krs * (th[i, 2] - d3)
        for x in range(3):
            lam[i, x] = G[i, x, 0] * t0 + G[i, x, 1] * t1 + G[i, x, 2] * t2
            R[i, x] = C[i, x] - positions[ip, x]
            N[i, x] = -Nc[i, x]
        # tangent directions of the cone, as the reference picks them
        ax, ay, az = 0.0, N[i, 2], -N[i, 1]  # n x (1, 0, 0)
        if math.sqrt(ax * ax + ay * ay + az * az) < 0.5:
            ax, ay, az = -N[i, 2], 0.0, N[i, 0]  # n x (0, 1, 0)
        nrm = math.sqrt(ax * ax + ay * ay + az * az)
        T1[i, 0], T1[i, 1], T1[i, 2] = ax / nrm, ay / nrm, az / nrm
        T2[i, 0] = N[i, 1] * T1[i, 2] - N[i, 2] * T1[i, 1]
        T2[i, 1] = N[i, 2] * T1[i, 0] - N[i, 0] * T1[i, 2]
        T2[i, 2] = N[i, 0] * T1[i, 1] - N[i, 1] * T1[i, 0]
        # S3: Jp rows (g_ij, r_i x g_ij)
        for j in range(3):
            gx, gy, gz = G[i, 0, j], G[i, 1, j], G[i, 2, j]
            r = 3 * i + j
            Jp[r, 0], Jp[r, 1], Jp[r, 2] = gx, gy, gz
            Jp[r, 3] = R[i, 1] * gz - R[i, 2] * gy
            Jp[r, 4] = R[i, 2] * gx - R[i, 0] * gz
            Jp[r, 5] = R[i, 0] * gy - R[i, 1] * gx
        # S6: springs and lambda_i . d2 c_i / dq_j dq_k = lambda_i . u_j x (u_k x (c_i - o_k))
        for j in range(3):
            for m in range(3):
                Hqq[i, j, m] = 0.0
        Hqq[i, 1, 1] = ks
        Hqq[i, 2, 2] = kr * ks * krs
        for j in range(3):
            if j == 0:
                ujx, ujy, ujz = geo[f + F_KX], geo[f + F_KY], geo[f + F_KZ]
            else:
                ujx, ujy, ujz = W[i, 0], W[i, 1], W[i, 2]
            for m in range(j, 3):
                if m == 0:
                    ukx, uky, ukz = geo[f + F_KX], geo[f + F_KY], geo[f + F_KZ]
                else:
                    ukx, uky, ukz = W[i, 0], W[i, 1], W[i, 2]
                if m == 2:
                    ex, ey, ez = C[i, 0] - B[i, 0], C[i, 1] - B[i, 1], C[i, 2] - B[i, 2]
                else:
                    ex, ey, ez = C[i, 0] - geo[f + F_AX], C[i, 1] - geo[f + F_AY], C[i, 2]
                    off = geo[f + F_OFF]
                    if m == 1 and off != 0.0:  # joint 2 through a - off v, v = k x w
                        kx, ky, kz = geo[f + F_KX], geo[f + F_KY], geo[f + F_KZ]
                        ex += off * (ky * W[i, 2] - kz * W[i, 1])
                        ey += off * (kz * W[i, 0] - kx * W[i, 2])
                        ez += off * (kx * W[i, 1] - ky * W[i, 0])
                wx, wy, wz = uky * ez - ukz * ey, ukz * ex - ukx * ez, ukx * ey - uky * ex
                dx, dy, dz = ujy * wz - ujz * wy, ujz * wx - ujx * wz, ujx * wy - ujy * wx
                val = lam[i, 0] * dx + lam[i, 1] * dy + lam[i, 2] * dz
                Hqq[i, j, m] += val
                if m != j:
                    Hqq[i, m, j] += val
    # S7: H_r = sum_i Jp_i^T Hqq_i Jp_i, plus the object block.
    for a in range(6):
        for b in range(6):
            H[a, b] = 0.0
    for i in range(3):
        for j in range(3):
            for b in range(6):
                t = Hqq[i, j, 0] * Jp[3 * i, b] + Hqq[i, j, 1] * Jp[3 * i + 1, b] + Hqq[i, j, 2] * Jp[3 * i + 2, b]
                for a in range(6):
                    H[a, b] += Jp[3 * i + j, a] * t
    lr = 0.0
    for i in range(3):
        lr += lam[i, 0] * R[i, 0] + lam[i, 1] * R[i, 1] + lam[i, 2] * R[i, 2]
    for x in range(3):
        for y in range(3):
            sym = 0.0
            for i in range(3):
                sym += 0.5 * (lam[i, x] * R[i, y] + R[i, x] * lam[i, y])
            H[3 + x, 3 + y] += (lr if x == y else 0.0) - sym
    for a in range(6):
        for b in range(a + 1, 6):
            h = 0.5 * (H[a, b] + H[b, a])
            H[a, b] = H[b, a] = h
    # S9: servo coordinates theta_i1 and L_i = theta_i2 + Tr t_i theta_i3.
    for i in range(3):
        for a in range(6):
            BJ[2 * i, a] = Jp[3 * i, a]
            BJ[2 * i + 1, a] = Jp[3 * i + 1, a] + trs_tr[i] * Jp[3 * i + 2, a]
    stable = _cholesky(H, tol, L)  # S8
    stable_out[k] = stable
    if detail:
        for a in range(6):
            for b in range(6):
                Sx[a, b] = H[a, b]
        _jacobi(Sx, V, True)
        lo = 0
        for a in range(1, 6):
            if Sx[a, a] < Sx[lo, lo]:
                lo = a
        eig_out[k] = Sx[lo, lo]
        sgn = 1.0
        big = 0
        for a in range(1, 6):  # a sign convention: the largest component positive
            if abs(V[a, lo]) > abs(V[big, lo]):
                big = a
        if V[big, lo] < 0.0:
            sgn = -1.0
        for a in range(6):
            mode_out[k, a] = sgn * V[a, lo]
    # S10
    if stable:
        kp_out[k] = 0.0
    elif not _inverse_transpose(BJ, A12, X):
        kp_out[k] = np.inf
    else:
        for a in range(6):  # Sx = (tol I - H) BJ^-1 = (BJ^-T (tol I - H))^T
            for b in range(6):
                t = 0.0
                for m in range(6):
                    t += ((tol if a == m else 0.0) - H[a, m]) * X[b, m]
                Y[a, b] = t
        for a in range(6):
            for b in range(6):
                t = 0.0
                for m in range(6):
                    t += X[a, m] * Y[m, b]
                Sx[a, b] = t
        for a in range(6):
            for b in range(a + 1, 6):
                h = 0.5 * (Sx[a, b] + Sx[b, a])
                Sx[a, b] = Sx[b, a] = h
        kp_out[k] = max(_largest_eigenvalue(Sx, tri_d, tri_e), 0.0)
    # S11-S12
    for a in range(5):
        margin_out[k, a] = 0.0
        if kp > 0.0:
            servo_out[k, a] = 0.0
    if stable and _margins(H, 0.0, Jp, Hqq, G, lam, N, T1, T2, ta, trs_tr, mu, cos0, sin0, cosf, sinf,
                           L, Y, dq, dlam, dtau, cone, res):  # fmt: skip
        for a in range(5):
            margin_out[k, a] = res[a]
    else:
        for a in range(2, 5):
            margin_out[k, a] = np.nan
    if kp > 0.0:
        held = kp_out[k] < kp
        if held:
            for a in range(6):
                for b in range(6):
                    t = 0.0
                    for m in range(6):
                        t += BJ[m, a] * BJ[m, b]
                    Sx[a, b] = H[a, b] + kp * t
        if held and _margins(Sx, kp, Jp, Hqq, G, lam, N, T1, T2, ta, trs_tr, mu, cos0, sin0, cosf, sinf,
                             L, Y, dq, dlam, dtau, cone, res):  # fmt: skip
            for a in range(5):
                servo_out[k, a] = res[a]
        else:
            for a in range(2, 5):
                servo_out[k, a] = np.nan
