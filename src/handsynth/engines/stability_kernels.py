"""Numba kernels of the fast engine's stability (docs/model.md "Stability", S1-S12): the
arithmetic of :mod:`handsynth.model.stability`, pose by pose, with no per-pose allocation.

For every under-actuated pose of one parameter set, :func:`stability` solves the pose with
:func:`handsynth.engines.pose_kernel.solve_pose` (the fingers, their wrenches and the joint
motion per object twist ``J_p``, 9 x 6, S3) and the ``J_a`` system with ``fast_kernels``' own
helpers (so the statics are those the workspace decision used), then builds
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
  search over the cone (:data:`handsynth.model.stability.CONE_ANGLES` angles, then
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

from .fast_kernels import _eliminate, _ja_eliminate, _ja_solve, _spring_terms
from .pose_kernel import (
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
    G_JA_TOL,
    J_P,
    NGLOBAL,
    NJ_POSE,
    NV_POSE,
    POSE_SINGULAR,
    V_B,
    V_C,
    V_G,
    V_N,
    V_R,
    V_TH,
    V_W,
    pose_jacobian,
    solve_pose,
)

JACOBI_SWEEPS = 60
"""Most sweeps of the cyclic Jacobi method (a 6 x 6 matrix needs 6-10)."""
JACOBI_TOL = 1e-30
"""Jacobi stops when the off-diagonal sum of squares is below this share of the matrix's."""

# The scratch of one pose, in four packed arrays with named slots. V and J extend the pose's
# own (pose_kernel's V_*, J_*): rows of 3-vectors (finger i's at V_* + i) and of 6-vectors.
V_LAM, V_T1, V_T2 = NV_POSE, NV_POSE + 3, NV_POSE + 6  # fingertip forces, the cone's tangents
V_HQQ = NV_POSE + 9  # the joint Hessian: Hqq[i, j, m] at V[V_HQQ + 3 i + j, m]
V_TRS = NV_POSE + 18  # Tr tr_scale_i at V[V_TRS, i]
V_CONE = NV_POSE + 19  # (distance, psi) of the force-load cone search of finger i at V[V_CONE + a, i]
NV = NV_POSE + 21
J_U, J_V, J_U0, J_V0, J_TA = NJ_POSE, NJ_POSE + 1, NJ_POSE + 2, NJ_POSE + 3, NJ_POSE + 4  # eq. 12's parts, aτ
J_DQ = NJ_POSE + 5  # the joint motion per unit load (9 rows)
J_DLAM = NJ_POSE + 14  # the contact force per unit load: finger i, axis x at J_DLAM + 3 i + x
J_DTAU = NJ_POSE + 23  # the tendon tension per unit load (3 rows)
J_RES = NJ_POSE + 26  # one margin result (5 of 6)
J_TRI = NJ_POSE + 27  # the tridiagonal's d and e (2 rows)
NJ = NJ_POSE + 29
# 6 x 6 matrices: H_r, BJ, a work copy, a Cholesky factor, an inverse, eigenvectors, a product
K_H, K_BJ, K_SX, K_L, K_X, K_EV, K_Y = 0, 1, 2, 3, 4, 5, 6
NK = 7
# eliminations: the J_a system (6 x 11), its Schur complement (3 x 5), BJ^T | I (6 x 12)
X_E, X_M3, X_INV = 0, 1, 2
NX = 3
# a pose's results, one row of the (n, NRES) output
R_STABLE, R_KP, R_EIG, R_MODE, R_MARGIN, R_SERVO = 0, 1, 2, 3, 9, 14
NRES = 19
# the parameter set
P_TR, P_KR, P_MU, P_TOL, P_KP, P_DETAIL = 0, 1, 2, 3, 4, 5
NPAR = 6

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


@njit(**_OPTS)
def _softest_mode(H, Sx, Ve):
    """The smallest eigenvalue of the symmetric ``H`` (6 x 6) and its eigenvector, by cyclic Jacobi
    into ``Sx`` (the eigenvalues on its diagonal) and ``Ve`` (the vectors in its columns): returns
    ``(lo, sgn)``, the eigenvalue ``Sx[lo, lo]`` and the mode ``sgn Ve[:, lo]`` (a sign convention:
    its largest component positive)."""
    for a in range(6):
        for b in range(6):
            Sx[a, b] = H[a, b]
    _jacobi(Sx, Ve, True)
    lo = 0
    for a in range(1, 6):
        if Sx[a, a] < Sx[lo, lo]:
            lo = a
    big = 0
    for a in range(1, 6):
        if abs(Ve[a, lo]) > abs(Ve[big, lo]):
            big = a
    return lo, (-1.0 if Ve[big, lo] < 0.0 else 1.0)


@njit(**_OPTS)
def _critical_stiffness(H, BJ, tol, A, Xi, Y, Sx, d, e):
    """S10 where S8 fails: the largest eigenvalue of ``BJ^-T (tol I - H) BJ^-1`` (0 at least), inf
    where ``BJ`` is singular. ``A`` (6, 12), ``Xi``, ``Y``, ``Sx`` (6, 6), ``d``, ``e`` (6) are
    scratch."""
    if not _inverse_transpose(BJ, A, Xi):
        return np.inf
    for a in range(6):  # Sx = (tol I - H) BJ^-1 = (BJ^-T (tol I - H))^T
        for b in range(6):
            t = 0.0
            for m in range(6):
                t += ((tol if a == m else 0.0) - H[a, m]) * Xi[b, m]
            Y[a, b] = t
    for a in range(6):
        for b in range(6):
            t = 0.0
            for m in range(6):
                t += Xi[a, m] * Y[m, b]
            Sx[a, b] = t
    for a in range(6):
        for b in range(a + 1, 6):
            h = 0.5 * (Sx[a, b] + Sx[b, a])
            Sx[a, b] = Sx[b, a] = h
    return max(_largest_eigenvalue(Sx, d, e), 0.0)


@njit(**_CALLED)
def _cone_distance(mu, V, J, i, col, cos0, sin0, cosf, sinf):
    """Contact ``i``: ``min over psi of (h_psi . lambda_i) / |D^T h_psi|`` (S12) and its ``psi``,
    ``D[s, l] = J[J_DLAM + 3 i + s, col + l]`` the contact force's change per unit load ``l``;
    the reference's search (:func:`handsynth.model.stability._cone_distance`) on squared distances.
    ``cos0``, ``sin0``: the first grid; ``cosf``, ``sinf`` (levels, 33): the offsets of the
    finer ones."""
    n, t1, t2, lm, d = V_N + i, V_T1 + i, V_T2 + i, V_LAM + i, J_DLAM + 3 * i
    nx, ny, nz = V[n, 0], V[n, 1], V[n, 2]
    a0 = mu * (V[lm, 0] * nx + V[lm, 1] * ny + V[lm, 2] * nz)
    a1 = V[lm, 0] * V[t1, 0] + V[lm, 1] * V[t1, 1] + V[lm, 2] * V[t1, 2]
    a2 = V[lm, 0] * V[t2, 0] + V[lm, 1] * V[t2, 1] + V[lm, 2] * V[t2, 2]
    # D^T h = d0 - cos(psi) d1 - sin(psi) d2
    d0x = mu * (nx * J[d, col] + ny * J[d + 1, col] + nz * J[d + 2, col])
    d0y = mu * (nx * J[d, col + 1] + ny * J[d + 1, col + 1] + nz * J[d + 2, col + 1])
    d0z = mu * (nx * J[d, col + 2] + ny * J[d + 1, col + 2] + nz * J[d + 2, col + 2])
    d1x = V[t1, 0] * J[d, col] + V[t1, 1] * J[d + 1, col] + V[t1, 2] * J[d + 2, col]
    d1y = V[t1, 0] * J[d, col + 1] + V[t1, 1] * J[d + 1, col + 1] + V[t1, 2] * J[d + 2, col + 1]
    d1z = V[t1, 0] * J[d, col + 2] + V[t1, 1] * J[d + 1, col + 2] + V[t1, 2] * J[d + 2, col + 2]
    d2x = V[t2, 0] * J[d, col] + V[t2, 1] * J[d + 1, col] + V[t2, 2] * J[d + 2, col]
    d2y = V[t2, 0] * J[d, col + 1] + V[t2, 1] * J[d + 1, col + 1] + V[t2, 2] * J[d + 2, col + 1]
    d2z = V[t2, 0] * J[d, col + 2] + V[t2, 1] * J[d + 1, col + 2] + V[t2, 2] * J[d + 2, col + 2]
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
def _margins(S, kp, mu, V, J, L, Y, cos0, sin0, cosf, sinf):
    """Force and moment margins and the weakest force direction under stiffness ``S`` (S11-S12)
    into ``J[J_RES]`` (force, moment, wx, wy, wz); False where ``S`` is not positive definite.
    Reads the pose's ``J_p``, ``g_ij``, normals, the forces ``V_LAM``, the cone's tangents,
    ``Tr tr_scale_i`` and ``aτ``; ``L``, ``Y`` and the rows ``J_DQ``, ``J_DLAM``, ``J_DTAU``,
    ``V_CONE`` are scratch."""
    if not _cholesky(S, 0.0, L):
        return False
    _cholesky_inverse(L, Y)  # S11: the twist per unit load, one column per load
    for r in range(9):
        for c in range(6):
            t = 0.0
            for k in range(6):
                t += J[J_P + r, k] * Y[k, c]
            J[J_DQ + r, c] = t
    for i in range(3):
        tri = V[V_TRS, i]
        hq, gq = V_HQQ + 3 * i, V_G + 3 * i
        for c in range(6):
            # Joint generalized force the contacts must take: springs + preload + servos.
            q0, q1, q2 = J[J_DQ + 3 * i, c], J[J_DQ + 3 * i + 1, c], J[J_DQ + 3 * i + 2, c]
            lt = q1 + tri * q2  # the tendon length's change
            g0 = V[hq, 0] * q0 + V[hq, 1] * q1 + V[hq, 2] * q2 + kp * q0
            g1 = V[hq + 1, 0] * q0 + V[hq + 1, 1] * q1 + V[hq + 1, 2] * q2 + kp * lt
            g2 = V[hq + 2, 0] * q0 + V[hq + 2, 1] * q1 + V[hq + 2, 2] * q2 + kp * tri * lt
            for x in range(3):  # lambda_i = J_fi^-T tau_i (eq. 6)
                J[J_DLAM + 3 * i + x, c] = -(V[gq, x] * g0 + V[gq + 1, x] * g1 + V[gq + 2, x] * g2)
            J[J_DTAU + i, c] = -kp * lt  # the tendon's tension change (position control)
    _load_margins(mu, V, J, cos0, sin0, cosf, sinf)
    return True


@njit(**_CALLED)
def _load_margins(mu, V, J, cos0, sin0, cosf, sinf):
    """S12 from a load response into ``J[J_RES]`` (force, moment, wx, wy, wz): the contact forces'
    change per unit load at ``J_DLAM``, the tendons' at ``J_DTAU``, the forces ``V_LAM``, the
    normals and the cone's tangents, and the tendon tensions in ``J[J_TA]``; ``V_CONE`` is
    scratch. Shared by the point contact's margins and the rolling kernels'."""
    tendon_force, tendon_arg = np.inf, 0
    for load in range(2):
        col = 3 * load
        tb, targ = np.inf, 0
        for i in range(3):
            dt = J_DTAU + i
            tn = math.sqrt(J[dt, col] ** 2 + J[dt, col + 1] ** 2 + J[dt, col + 2] ** 2)
            per = max(J[J_TA, 2 * i + 1], 0.0) / tn if tn > 0.0 else np.inf
            if per < tb:
                tb, targ = per, i
        if load == 0:
            tendon_force, tendon_arg = tb, targ
        cb = np.inf
        for i in range(3):
            d, psi = _cone_distance(mu, V, J, i, col, cos0, sin0, cosf, sinf)
            if load == 0:
                V[V_CONE, i], V[V_CONE + 1, i] = d, psi
            cb = min(cb, d)
        J[J_RES, load] = min(cb, tb)
    ci = 0
    for i in range(1, 3):
        if V[V_CONE, i] < V[V_CONE, ci]:
            ci = i
    if V[V_CONE, ci] <= tendon_force:  # the binding half-space's normal mapped to the load
        c, s = math.cos(V[V_CONE + 1, ci]), math.sin(V[V_CONE + 1, ci])
        n, t1, t2, dl = V_N + ci, V_T1 + ci, V_T2 + ci, J_DLAM + 3 * ci
        h0 = mu * V[n, 0] - c * V[t1, 0] - s * V[t2, 0]
        h1 = mu * V[n, 1] - c * V[t1, 1] - s * V[t2, 1]
        h2 = mu * V[n, 2] - c * V[t1, 2] - s * V[t2, 2]
        gx = h0 * J[dl, 0] + h1 * J[dl + 1, 0] + h2 * J[dl + 2, 0]
        gy = h0 * J[dl, 1] + h1 * J[dl + 1, 1] + h2 * J[dl + 2, 1]
        gz = h0 * J[dl, 2] + h1 * J[dl + 1, 2] + h2 * J[dl + 2, 2]
    else:  # the load that slackens the binding tendon fastest
        dt = J_DTAU + tendon_arg
        gx, gy, gz = J[dt, 0], J[dt, 1], J[dt, 2]
    g = max(math.sqrt(gx * gx + gy * gy + gz * gz), 1e-300)
    J[J_RES, 2], J[J_RES, 3], J[J_RES, 4] = -gx / g, -gy / g, -gz / g


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True, nogil=True)
def stability(geo, mode, positions, offsets, normals, pose_index, par, cos0, sin0, cosf, sinf, block, res):
    """Stability, ``kp*`` and margins of under-actuated poses, with ``k2 = 1``.

    Parameters
    ----------
    geo, mode, positions, offsets, normals
        As :func:`handsynth.engines.fast_kernels.evaluate_kinematic`.
    pose_index : (n,) int64
        Grid indices of under-actuated poses of this parameter set.
    par : (NPAR,) float64
        The parameter set at ``P_TR``, ``P_KR``, ``P_MU``; ``P_TOL`` the
        ``ModelOptions.stability_tol``; ``P_KP`` the servo stiffness of the position-control
        margins (0 for none); ``P_DETAIL`` 1.0 to fill the eigenvalue and its mode.
    cos0, sin0 : (CONE_ANGLES,) float64
        The cone search's first grid.
    cosf, sinf : (CONE_REFINE + 1, 33) float64
        Cosines and sines of the finer grids' offsets.
    block : int
        Poses per parallel task.
    res : (n, NRES) float64
        Out, one row a pose: ``R_STABLE`` (1.0 or 0.0), ``R_KP`` (``kp*``), ``R_EIG`` and
        ``R_MODE`` (6: the smallest eigenvalue and its mode, with ``P_DETAIL``), ``R_MARGIN``
        (5: force control's force margin, moment margin, weakest force direction; NaN where not
        stable) and ``R_SERVO`` (5: the same at ``P_KP``, not written where it is 0).
    """
    n = pose_index.shape[0]
    n_blocks = (n + block - 1) // block
    for bk in prange(n_blocks):
        V = np.empty((NV, 3))
        J = np.empty((NJ, 6))
        M = np.empty((NK, 6, 6))
        X = np.empty((NX, 6, 12))
        for k in range(bk * block, min(n, (bk + 1) * block)):
            pk = pose_index[k]
            _pose(geo, mode, positions, offsets, normals, pk, par, cos0, sin0, cosf, sinf, res[k], V, J, M, X)


@njit(**_CALLED)
def _pose_forces(geo, mode, px, py, pz, Rc, Nc, par, out, V, J, X):
    """The statics of one under-actuated pose that S5-S12 build on, for the point contact's
    :func:`_pose` and the rolling pads' kernel: the pose solved (``Rc``, ``Nc``: the contacts'
    offsets and outward normals), ``J_p``, eq. 12's actuation ``J[J_TA]``, each tendon's
    ``Tr t_i`` at ``V[V_TRS]``, the contact forces ``V_LAM`` (S5, from the torques of eq. 8) and
    the cone's tangents; ``out``'s results set to "nothing to say". False where the pose is not
    an under-actuated pose of this parameter set (a finger or ``J_a`` singular)."""
    tr, kr, kp = par[P_TR], par[P_KR], par[P_KP]
    d2, d3 = geo[G_DELTA2], geo[G_DELTA3]
    # under-actuated poses: every finger passes (the workspace's decisions)
    ok = solve_pose(geo, mode, px, py, pz, Rc, Nc, 1, V, J) != POSE_SINGULAR
    if ok:
        pose_jacobian(px, py, pz, V, J)
    u, v, ta = J[J_U], J[J_V], J[J_TA]
    if ok:
        _spring_terms(geo, V, J, d2, d3, J[J_U0], J[J_V0])
        det = _ja_solve(X[X_E], _ja_eliminate(geo, J, J[J_U0], J[J_V0], X[X_E]), tr, X[X_M3], u, v)
        ok = abs(det) >= geo[G_JA_TOL]
    out[R_STABLE] = 0.0
    out[R_KP] = out[R_EIG] = np.nan
    for a in range(5):
        out[R_MARGIN + a] = np.nan
        if kp > 0.0:
            out[R_SERVO + a] = np.nan
    for a in range(6):
        out[R_MODE + a] = np.nan
    if not ok:  # not an under-actuated pose of this parameter set: nothing to say
        return False
    for a in range(6):
        ta[a] = u[a] + kr * v[a]
    # Fingertip forces (the Lagrange multipliers, S5) from the torques of eq. 8.
    for i in range(3):
        f = NGLOBAL + FSTRIDE * i
        ks, krs, tri = geo[f + F_K2S], geo[f + F_KRS], tr * geo[f + F_TRS]
        V[V_TRS, i] = tri
        th, g, lm, n = V_TH + i, V_G + 3 * i, V_LAM + i, V_N + i
        t0 = ta[2 * i]
        t1 = ta[2 * i + 1] - ks * (V[th, 1] - d2)
        t2 = tri * ta[2 * i + 1] - kr * ks * krs * (V[th, 2] - d3)
        for x in range(3):
            V[lm, x] = V[g, x] * t0 + V[g + 1, x] * t1 + V[g + 2, x] * t2
        # tangent directions of the cone, as the reference picks them
        ax, ay, az = 0.0, V[n, 2], -V[n, 1]  # n x (1, 0, 0)
        if math.sqrt(ax * ax + ay * ay + az * az) < 0.5:
            ax, ay, az = -V[n, 2], 0.0, V[n, 0]  # n x (0, 1, 0)
        nrm = math.sqrt(ax * ax + ay * ay + az * az)
        t1r, t2r = V_T1 + i, V_T2 + i
        V[t1r, 0], V[t1r, 1], V[t1r, 2] = ax / nrm, ay / nrm, az / nrm
        V[t2r, 0] = V[n, 1] * V[t1r, 2] - V[n, 2] * V[t1r, 1]
        V[t2r, 1] = V[n, 2] * V[t1r, 0] - V[n, 0] * V[t1r, 2]
        V[t2r, 2] = V[n, 0] * V[t1r, 1] - V[n, 1] * V[t1r, 0]
    return True


@njit(**_CALLED)
def _pose(geo, mode, positions, offsets, normals, pk, par, cos0, sin0, cosf, sinf, out, V, J, M, X):
    """One pose of :func:`stability` (``pk``: its grid index) into ``out`` (NRES,); ``V``,
    ``J``, ``M``, ``X`` the scratch (slots above). Called, not inlined: the parallel loop's
    analysis of a body this long took most of a 20 s first compile."""
    kr, mu, tol, kp = par[P_KR], par[P_MU], par[P_TOL], par[P_KP]
    detail = par[P_DETAIL] > 0.0
    H, BJ, Sx, L, Xi, Ve, Y = M[K_H], M[K_BJ], M[K_SX], M[K_L], M[K_X], M[K_EV], M[K_Y]
    n_or = offsets.shape[0]
    ip, io = pk // n_or, pk % n_or
    px, py, pz = positions[ip, 0], positions[ip, 1], positions[ip, 2]
    if not _pose_forces(geo, mode, px, py, pz, offsets[io], normals[io], par, out, V, J, X):
        return
    for i in range(3):
        f = NGLOBAL + FSTRIDE * i
        ks, krs, lm = geo[f + F_K2S], geo[f + F_KRS], V_LAM + i
        # S6: springs and lambda_i . d2 c_i / dq_j dq_k = lambda_i . u_j x (u_k x (c_i - o_k))
        hq = V_HQQ + 3 * i
        for j in range(3):
            for m in range(3):
                V[hq + j, m] = 0.0
        V[hq + 1, 1] = ks
        V[hq + 2, 2] = kr * ks * krs
        vc, vb, w = V_C + i, V_B + i, V_W + i
        for j in range(3):
            if j == 0:
                ujx, ujy, ujz = geo[f + F_KX], geo[f + F_KY], geo[f + F_KZ]
            else:
                ujx, ujy, ujz = V[w, 0], V[w, 1], V[w, 2]
            for m in range(j, 3):
                if m == 0:
                    ukx, uky, ukz = geo[f + F_KX], geo[f + F_KY], geo[f + F_KZ]
                else:
                    ukx, uky, ukz = V[w, 0], V[w, 1], V[w, 2]
                if m == 2:
                    ex, ey, ez = V[vc, 0] - V[vb, 0], V[vc, 1] - V[vb, 1], V[vc, 2] - V[vb, 2]
                else:
                    ex, ey, ez = V[vc, 0] - geo[f + F_AX], V[vc, 1] - geo[f + F_AY], V[vc, 2]
                    off = geo[f + F_OFF]
                    if m == 1 and off != 0.0:  # joint 2 through a - off v, v = k x w
                        kx, ky, kz = geo[f + F_KX], geo[f + F_KY], geo[f + F_KZ]
                        ex += off * (ky * V[w, 2] - kz * V[w, 1])
                        ey += off * (kz * V[w, 0] - kx * V[w, 2])
                        ez += off * (kx * V[w, 1] - ky * V[w, 0])
                wx, wy, wz = uky * ez - ukz * ey, ukz * ex - ukx * ez, ukx * ey - uky * ex
                dx, dy, dz = ujy * wz - ujz * wy, ujz * wx - ujx * wz, ujx * wy - ujy * wx
                val = V[lm, 0] * dx + V[lm, 1] * dy + V[lm, 2] * dz
                V[hq + j, m] += val
                if m != j:
                    V[hq + m, j] += val
    # S7: H_r = sum_i Jp_i^T Hqq_i Jp_i, plus the object block.
    for a in range(6):
        for b in range(6):
            H[a, b] = 0.0
    for i in range(3):
        for j in range(3):
            for b in range(6):
                hq, jr = V_HQQ + 3 * i + j, J_P + 3 * i
                t = V[hq, 0] * J[jr, b] + V[hq, 1] * J[jr + 1, b] + V[hq, 2] * J[jr + 2, b]
                for a in range(6):
                    H[a, b] += J[jr + j, a] * t
    lr = 0.0
    for i in range(3):
        lr += V[V_LAM + i, 0] * V[V_R + i, 0] + V[V_LAM + i, 1] * V[V_R + i, 1] + V[V_LAM + i, 2] * V[V_R + i, 2]
    for x in range(3):
        for y in range(3):
            sym = 0.0
            for i in range(3):
                sym += 0.5 * (V[V_LAM + i, x] * V[V_R + i, y] + V[V_R + i, x] * V[V_LAM + i, y])
            H[3 + x, 3 + y] += (lr if x == y else 0.0) - sym
    for a in range(6):
        for b in range(a + 1, 6):
            h = 0.5 * (H[a, b] + H[b, a])
            H[a, b] = H[b, a] = h
    # S9: servo coordinates theta_i1 and L_i = theta_i2 + Tr t_i theta_i3.
    for i in range(3):
        for a in range(6):
            BJ[2 * i, a] = J[J_P + 3 * i, a]
            BJ[2 * i + 1, a] = J[J_P + 3 * i + 1, a] + V[V_TRS, i] * J[J_P + 3 * i + 2, a]
    stable = _cholesky(H, tol, L)  # S8
    out[R_STABLE] = 1.0 if stable else 0.0
    if detail:
        lo, sgn = _softest_mode(H, Sx, Ve)
        out[R_EIG] = Sx[lo, lo]
        for a in range(6):
            out[R_MODE + a] = sgn * Ve[a, lo]
    # S10
    if stable:
        out[R_KP] = 0.0
    else:
        out[R_KP] = _critical_stiffness(H, BJ, tol, X[X_INV], Xi, Y, Sx, J[J_TRI], J[J_TRI + 1])
    # S11-S12
    for a in range(5):
        out[R_MARGIN + a] = 0.0
        if kp > 0.0:
            out[R_SERVO + a] = 0.0
    if stable and _margins(H, 0.0, mu, V, J, L, Y, cos0, sin0, cosf, sinf):
        for a in range(5):
            out[R_MARGIN + a] = J[J_RES, a]
    else:
        for a in range(2, 5):
            out[R_MARGIN + a] = np.nan
    if kp > 0.0:
        held = out[R_KP] < kp
        if held:
            for a in range(6):
                for b in range(6):
                    t = 0.0
                    for m in range(6):
                        t += BJ[m, a] * BJ[m, b]
                    Sx[a, b] = H[a, b] + kp * t
        if held and _margins(Sx, kp, mu, V, J, L, Y, cos0, sin0, cosf, sinf):
            for a in range(5):
                out[R_SERVO + a] = J[J_RES, a]
        else:
            for a in range(2, 5):
                out[R_SERVO + a] = np.nan
