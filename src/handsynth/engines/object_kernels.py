"""The compiled twin of the object shapes (docs/model.md O1, O3 and R1-R2; issue 40 item 7):
the closest point, the normal, the curvature tensor and a pad's roll over an ellipsoid, a
cylinder (a capsule: one rounded by its radius) or a box, for the rolling model's hot path.

:mod:`handsynth.hands.objects` is the reference: each function here is its shape's method
written again in floats (the tests compare them at random points), and a shape without a twin
(a mesh) stays there. ``kind`` and ``par`` come from :meth:`~handsynth.hands.objects.Shape.kernel_shape`:

- ``KIND_ELLIPSOID``: ``par = (a, b, c)``, the semi-axes;
- ``KIND_CYLINDER``: ``par = (radius, length, e)``, along z, its rims rounded by ``e``;
- ``KIND_BOX``: ``par = (hx, hy, hz, e)``, the half-sides, its edges rounded by ``e``;
- ``KIND_MESH``: ``par = (F, e, extent, n_1 .. n_F (3 each), b_1 .. b_F, V, v_1 .. v_V (3 each))``,
  a convex hull's faces ``n_f . x <= b_f``, its edges rounded by ``e``, and its core's vertices;
  the core's nearest point by faces, then edges (two planes), then vertices, the nearest of
  the candidates inside the core (a hull of at most ``objects.MESH_TWIN_FACES`` faces).

``NEAR`` is the reference's ``_NEAR``: a point within it (relative to the shape's extent) of
the core is on it, and takes the face's normal.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

KIND_ELLIPSOID, KIND_CYLINDER, KIND_BOX, KIND_MESH = 1, 2, 3, 4
NEAR = 1e-9
EDGE = 1e-9
_JIT = {"cache": True, "fastmath": False, "error_model": "numpy", "nogil": True}


@njit(**_JIT)
def _extent(kind, par):
    if kind == KIND_MESH:
        return par[2]
    if kind == KIND_ELLIPSOID:
        return max(par[0], max(par[1], par[2]))
    if kind == KIND_CYLINDER:
        return math.hypot(par[0], par[1] / 2)
    return math.sqrt(par[0] * par[0] + par[1] * par[1] + par[2] * par[2])


@njit(**_JIT)
def _mesh_feasible(par, F, e, tol, y0, y1, y2):
    for f in range(F):
        if par[3 + 3 * f] * y0 + par[4 + 3 * f] * y1 + par[5 + 3 * f] * y2 - (par[3 + 3 * F + f] - e) > tol:
            return False
    return True


@njit(**_JIT)
def _mesh_core_closest(par, x0, x1, x2, y):
    """The core polytope's point nearest ``x`` (outside it) into ``y``: the nearest feasible of
    the face projections, the edge (two-plane) projections and the vertices."""
    F, e = int(par[0]), par[1]
    tol = 1e-12 * max(1.0, par[2])
    ob = 3 + 3 * F
    best = 1e300
    for f in range(F):
        a0, a1, a2 = par[3 + 3 * f], par[4 + 3 * f], par[5 + 3 * f]
        s_f = a0 * x0 + a1 * x1 + a2 * x2 - (par[ob + f] - e)
        if s_f > 0:
            z0, z1, z2 = x0 - s_f * a0, x1 - s_f * a1, x2 - s_f * a2
            if _mesh_feasible(par, F, e, tol, z0, z1, z2):
                d = s_f * s_f
                if d < best:
                    best, y[0], y[1], y[2] = d, z0, z1, z2
    for f in range(F):
        a0, a1, a2 = par[3 + 3 * f], par[4 + 3 * f], par[5 + 3 * f]
        sa = a0 * x0 + a1 * x1 + a2 * x2 - (par[ob + f] - e)
        for g in range(f + 1, F):
            c0, c1, c2 = par[3 + 3 * g], par[4 + 3 * g], par[5 + 3 * g]
            sc = c0 * x0 + c1 * x1 + c2 * x2 - (par[ob + g] - e)
            ac = a0 * c0 + a1 * c1 + a2 * c2
            det = 1.0 - ac * ac
            if det < 1e-12:
                continue  # parallel faces
            la, lc = (sa - ac * sc) / det, (sc - ac * sa) / det
            z0, z1, z2 = x0 - la * a0 - lc * c0, x1 - la * a1 - lc * c1, x2 - la * a2 - lc * c2
            if _mesh_feasible(par, F, e, tol, z0, z1, z2):
                d = (x0 - z0) ** 2 + (x1 - z1) ** 2 + (x2 - z2) ** 2
                if d < best:
                    best, y[0], y[1], y[2] = d, z0, z1, z2
    ov = ob + F
    V = int(par[ov])
    for v in range(V):
        z0, z1, z2 = par[ov + 1 + 3 * v], par[ov + 2 + 3 * v], par[ov + 3 + 3 * v]
        d = (x0 - z0) ** 2 + (x1 - z1) ** 2 + (x2 - z2) ** 2
        if d < best:
            best, y[0], y[1], y[2] = d, z0, z1, z2


@njit(**_JIT)
def _mesh_closest(par, x0, x1, x2, y, n):
    F, e = int(par[0]), par[1]
    ob = 3 + 3 * F
    inside, kmax, smax = True, 0, -1e300
    for f in range(F):
        t = par[3 + 3 * f] * x0 + par[4 + 3 * f] * x1 + par[5 + 3 * f] * x2
        if t - (par[ob + f] - e) > 0:
            inside = False
        if t - par[ob + f] > smax:
            smax, kmax = t - par[ob + f], f
    if not inside:
        _mesh_core_closest(par, x0, x1, x2, y)
        d0, d1, d2 = x0 - y[0], x1 - y[1], x2 - y[2]
        dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        if dist > NEAR * par[2]:
            n[0], n[1], n[2] = d0 / dist, d1 / dist, d2 / dist
            y[0], y[1], y[2] = y[0] + e * n[0], y[1] + e * n[1], y[2] + e * n[2]
            return
    # inside the core, or on its boundary: the face ``x`` is nearest (farthest out of)
    n[0], n[1], n[2] = par[3 + 3 * kmax], par[4 + 3 * kmax], par[5 + 3 * kmax]
    y[0], y[1], y[2] = x0 - smax * n[0], x1 - smax * n[1], x2 - smax * n[2]


@njit(**_JIT)
def closest(kind, par, x0, x1, x2, y, n):
    """(O1) The surface point nearest ``(x0, x1, x2)`` into ``y`` (3,) and its normal into ``n``."""
    if kind == KIND_MESH:
        _mesh_closest(par, x0, x1, x2, y, n)
        return
    if kind == KIND_ELLIPSOID:
        a, b, c = par[0] * par[0], par[1] * par[1], par[2] * par[2]
        if abs(x0 * x0 / a + x1 * x1 / b + x2 * x2 / c - 1.0) < 1e-15:
            y0, y1, y2 = x0, x1, x2
        else:
            lo = -min(a, min(b, c)) * (1 - 1e-15)
            hi = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2) * math.sqrt(max(a, max(b, c))) + 1.0
            p0, p1, p2 = a * x0 * x0, b * x1 * x1, c * x2 * x2
            t = 0.0
            for _ in range(200):
                ia, ib, ic = 1.0 / (a + t), 1.0 / (b + t), 1.0 / (c + t)
                g = p0 * ia * ia + p1 * ib * ib + p2 * ic * ic - 1.0
                if g > 0:
                    lo = t
                else:
                    hi = t
                dg = -2.0 * (p0 * ia**3 + p1 * ib**3 + p2 * ic**3)
                t_new = t - g / dg if dg != 0 else 0.5 * (lo + hi)
                if not (lo < t_new < hi):
                    t_new = 0.5 * (lo + hi)
                if abs(t_new - t) <= 1e-16 * max(1.0, abs(t)):
                    t = t_new
                    break
                t = t_new
            y0, y1, y2 = x0 * a / (a + t), x1 * b / (b + t), x2 * c / (c + t)
            k = 1.0 / math.sqrt(y0 * y0 / a + y1 * y1 / b + y2 * y2 / c)
            y0, y1, y2 = y0 * k, y1 * k, y2 * k
        g0, g1, g2 = y0 / a, y1 / b, y2 / c
        m = math.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
        y[0], y[1], y[2] = y0, y1, y2
        n[0], n[1], n[2] = g0 / m, g1 / m, g2 / m
        return
    if kind == KIND_CYLINDER:
        radius, length, e = par[0], par[1], par[2]
        rc, hc = radius - e, length / 2 - e
        rho = math.hypot(x0, x1)
        u0, u1 = (x0 / rho, x1 / rho) if rho > 0 else (1.0, 0.0)
        r_clip, z_clip = rho > rc, abs(x2) > hc
        r = min(rho, rc)
        c0, c1, c2 = r * u0, r * u1, min(max(x2, -hc), hc)
        d0, d1, d2 = x0 - c0, x1 - c1, x2 - c2
        dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        if dist > NEAR * _extent(kind, par) and (r_clip or z_clip):
            n[0], n[1], n[2] = d0 / dist, d1 / dist, d2 / dist
            y[0], y[1], y[2] = c0 + e * n[0], c1 + e * n[1], c2 + e * n[2]
            return
        if rc - rho <= hc - abs(x2):
            y[0], y[1], y[2] = radius * u0, radius * u1, x2
            n[0], n[1], n[2] = u0, u1, 0.0
            return
        sz = 1.0 if x2 >= 0 else -1.0
        y[0], y[1], y[2] = x0, x1, sz * length / 2
        n[0], n[1], n[2] = 0.0, 0.0, sz
        return
    # the box
    e = par[3]
    xs = (x0, x1, x2)
    dist2 = 0.0
    for k in range(3):
        h = par[k] - e
        v = min(max(xs[k], -h), h)
        y[k] = v
        dist2 += (xs[k] - v) ** 2
    dist = math.sqrt(dist2)
    if dist > NEAR * _extent(kind, par):
        for k in range(3):
            n[k] = (xs[k] - y[k]) / dist
            y[k] = y[k] + e * n[k]
        return
    best, kb = 1e300, 0
    for k in range(3):
        gap = par[k] - abs(xs[k])
        if gap < best:
            best, kb = gap, k
    for k in range(3):
        y[k] = xs[k]
        n[k] = 0.0
    n[kb] = 1.0 if xs[kb] >= 0 else -1.0
    y[kb] = n[kb] * par[kb]


@njit(**_JIT)
def shape_operator(kind, par, y, n, S):
    """(O3) The curvature tensor at the surface point ``y`` with normal ``n`` into ``S`` (3, 3)."""
    for i in range(3):
        for j in range(3):
            S[i, j] = 0.0
    if kind == KIND_ELLIPSOID:
        d0, d1, d2 = 2.0 / (par[0] * par[0]), 2.0 / (par[1] * par[1]), 2.0 / (par[2] * par[2])
        d = (d0, d1, d2)
        g = math.sqrt((d0 * y[0]) ** 2 + (d1 * y[1]) ** 2 + (d2 * y[2]) ** 2)
        ndn = n[0] * n[0] * d0 + n[1] * n[1] * d1 + n[2] * n[2] * d2
        for i in range(3):
            for j in range(3):
                S[i, j] = ((d[i] if i == j else 0.0) - n[i] * d[j] * n[j] - d[i] * n[i] * n[j] + ndn * n[i] * n[j]) / g
        return
    if kind == KIND_CYLINDER:
        radius, length, e = par[0], par[1], par[2]
        rc, hc = radius - e, length / 2 - e
        q0, q1, q2 = y[0] + 1e-12 * n[0], y[1] + 1e-12 * n[1], y[2] + 1e-12 * n[2]
        r_clip, z_clip = math.hypot(q0, q1) > rc, abs(q2) > hc
        rho = math.hypot(y[0], y[1])
        if z_clip and not r_clip and rc > 0:
            return  # a cap
        if not z_clip:  # the side: 1/radius around
            a0, a1 = (-y[1] / rho, y[0] / rho) if rho > 0 else (0.0, 1.0)
            S[0, 0], S[0, 1], S[1, 0], S[1, 1] = a0 * a0 / radius, a0 * a1 / radius, a1 * a0 / radius, a1 * a1 / radius
            return
        if rho <= 1e-12 * radius:  # a capsule's pole: a sphere of radius e
            for i in range(3):
                for j in range(3):
                    S[i, j] = ((1.0 if i == j else 0.0) - n[i] * n[j]) / e
            return
        # a rim (torus): 1/e across, n_r / rho around, projected on the tangent plane
        ar = (-y[1] / rho, y[0] / rho, 0.0)
        ac = (n[1] * ar[2] - n[2] * ar[1], n[2] * ar[0] - n[0] * ar[2], n[0] * ar[1] - n[1] * ar[0])
        n_r = (n[0] * y[0] + n[1] * y[1]) / rho
        M = np.empty((3, 3))
        for i in range(3):
            for j in range(3):
                M[i, j] = ac[i] * ac[j] / e + ar[i] * ar[j] * n_r / rho
        P = np.empty((3, 3))
        for i in range(3):
            for j in range(3):
                P[i, j] = (1.0 if i == j else 0.0) - n[i] * n[j]
        for i in range(3):
            for j in range(3):
                t = 0.0
                for a in range(3):
                    for b in range(3):
                        t += P[i, a] * M[a, b] * P[b, j]
                S[i, j] = t
        return
    if kind == KIND_MESH:  # a face 0, an edge 1/e across it, a vertex P / e
        F, e = int(par[0]), par[1]
        if e == 0:
            return
        ob = 3 + 3 * F
        tol = 1e-9 * max(1.0, par[2])
        q0, q1, q2 = y[0] - e * n[0], y[1] - e * n[1], y[2] - e * n[2]
        count, f0, f1 = 0, -1, -1
        for f in range(F):
            t = par[3 + 3 * f] * q0 + par[4 + 3 * f] * q1 + par[5 + 3 * f] * q2 - (par[ob + f] - e)
            if abs(t) <= tol:
                if count == 0:
                    f0 = f
                elif count == 1:
                    f1 = f
                count += 1
        if count <= 1:
            return
        t0, t1, t2 = 0.0, 0.0, 0.0
        if count == 2:
            a0, a1, a2 = par[3 + 3 * f0], par[4 + 3 * f0], par[5 + 3 * f0]
            c0, c1, c2 = par[3 + 3 * f1], par[4 + 3 * f1], par[5 + 3 * f1]
            t0, t1, t2 = a1 * c2 - a2 * c1, a2 * c0 - a0 * c2, a0 * c1 - a1 * c0
            m = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
            t0, t1, t2 = t0 / m, t1 / m, t2 / m
        tv = (t0, t1, t2)
        for i in range(3):
            for j in range(3):
                S[i, j] = ((1.0 if i == j else 0.0) - n[i] * n[j] - tv[i] * tv[j]) / e
        return
    # the box: a face 0, an edge 1/e across it, a vertex 1/e both ways (P D P / e)
    e = par[3]
    if e == 0:
        return
    clipped = np.zeros(3)
    count = 0
    for k in range(3):
        h = par[k] - e
        if not abs(y[k] - e * n[k]) < h * (1 - EDGE):
            clipped[k] = 1.0
            count += 1
    if count <= 1:
        return  # a face
    for i in range(3):
        for j in range(3):
            t = 0.0
            for a in range(3):
                t += ((1.0 if i == a else 0.0) - n[i] * n[a]) * clipped[a] * ((1.0 if a == j else 0.0) - n[a] * n[j])
            S[i, j] = t / e


@njit(**_JIT)
def _tangent_solve(S, n, r, w0, w1, w2, out):
    """``(S + I/r + (1 - 1/r) n n^T)^-1 w`` into ``out`` (Cramer's rule), R1's solve."""
    c, ir = 1.0 - 1.0 / r, 1.0 / r
    a = S[0, 0] + c * n[0] * n[0] + ir
    b = S[0, 1] + c * n[0] * n[1]
    e = S[0, 2] + c * n[0] * n[2]
    f = S[1, 0] + c * n[1] * n[0]
    g = S[1, 1] + c * n[1] * n[1] + ir
    h = S[1, 2] + c * n[1] * n[2]
    k = S[2, 0] + c * n[2] * n[0]
    m = S[2, 1] + c * n[2] * n[1]
    o = S[2, 2] + c * n[2] * n[2] + ir
    c0, c1, c2 = g * o - h * m, h * k - f * o, f * m - g * k
    det = a * c0 + b * c1 + e * c2
    out[0] = (w0 * c0 + b * (h * w2 - w1 * o) + e * (w1 * m - g * w2)) / det
    out[1] = (a * (w1 * o - h * w2) + w0 * c1 + e * (f * w2 - w1 * k)) / det
    out[2] = (a * (g * w2 - w1 * m) + b * (w1 * k - f * w2) + w0 * c2) / det


@njit(**_JIT)
def roll(kind, par, states, turns, active, Rm, radii, out):
    """(R2) Each active contact's state (its point, object frame) after a step whose relative
    turn is ``turns[i]`` (world frame), the object's orientation at the step's midpoint ``Rm``:
    the move ``(S + I/r)^-1 (d x n)`` at the midpoint, ``d = Rm^T turn``; ``out`` (3, 3)."""
    y, n, S, dx = np.empty(3), np.empty(3), np.empty((3, 3)), np.empty(3)
    for i in range(3):
        for k in range(3):
            out[i, k] = states[i, k]
        if not active[i]:
            continue
        r = radii[i]
        d0 = Rm[0, 0] * turns[i, 0] + Rm[1, 0] * turns[i, 1] + Rm[2, 0] * turns[i, 2]
        d1 = Rm[0, 1] * turns[i, 0] + Rm[1, 1] * turns[i, 1] + Rm[2, 1] * turns[i, 2]
        d2 = Rm[0, 2] * turns[i, 0] + Rm[1, 2] * turns[i, 1] + Rm[2, 2] * turns[i, 2]
        closest(kind, par, states[i, 0], states[i, 1], states[i, 2], y, n)
        x0, x1, x2 = y[0], y[1], y[2]
        shape_operator(kind, par, y, n, S)
        _tangent_solve(S, n, r, d1 * n[2] - d2 * n[1], d2 * n[0] - d0 * n[2], d0 * n[1] - d1 * n[0], dx)
        closest(kind, par, x0 + 0.5 * dx[0], x1 + 0.5 * dx[1], x2 + 0.5 * dx[2], y, n)  # the midpoint
        shape_operator(kind, par, y, n, S)
        _tangent_solve(S, n, r, d1 * n[2] - d2 * n[1], d2 * n[0] - d0 * n[2], d0 * n[1] - d1 * n[0], dx)
        closest(kind, par, x0 + dx[0], x1 + dx[1], x2 + dx[2], y, n)
        for k in range(3):
            out[i, k] = y[k]


@njit(**_JIT)
def closest_batch(kind, par, X, Y, N):
    """:func:`closest` of each row of ``X`` (m, 3) into ``Y`` and ``N``."""
    y, n = np.empty(3), np.empty(3)
    for m in range(X.shape[0]):
        closest(kind, par, X[m, 0], X[m, 1], X[m, 2], y, n)
        for k in range(3):
            Y[m, k], N[m, k] = y[k], n[k]


@njit(**_JIT)
def moves_batch(kind, par, X, radii, out):
    """(R1) ``(S + I/r)^-1`` on the tangent plane (object frame) at each contact of ``X``
    (m, 3, 3) into ``out`` (m, 3, 3, 3); zeros for a finger without a pad (``radii[i] = 0``)."""
    y, n, S, col = np.empty(3), np.empty(3), np.empty((3, 3)), np.empty(3)
    for m in range(X.shape[0]):
        for i in range(3):
            for a in range(3):
                for b in range(3):
                    out[m, i, a, b] = 0.0
            r = radii[i]
            if r <= 0:
                continue
            closest(kind, par, X[m, i, 0], X[m, i, 1], X[m, i, 2], y, n)
            shape_operator(kind, par, y, n, S)
            for b in range(3):  # the columns of A^-1 P, then P on the left
                p0 = (1.0 if b == 0 else 0.0) - n[0] * n[b]
                p1 = (1.0 if b == 1 else 0.0) - n[1] * n[b]
                p2 = (1.0 if b == 2 else 0.0) - n[2] * n[b]
                _tangent_solve(S, n, r, p0, p1, p2, col)
                dot = n[0] * col[0] + n[1] * col[1] + n[2] * col[2]
                for a in range(3):
                    out[m, i, a, b] = col[a] - n[a] * dot
