"""Numba kernel of the manipulation solver's linearization (docs/model.md "Manipulation", M2):
the gradient of the energy (M1) along the object twist at a pose and at its twelve central
difference neighbours, the Newton/KKT matrix from them, in one call with no allocation per
pose. The reference is :meth:`handsynth.manipulate.system._System.newton` (NumPy); the tests hold
the two to the same trajectories.

The pose is solved by :func:`handsynth.engines.pose_kernel.solve_pose`, the routine of the
workspace and stability kernels, so the branch choices, limits and contact-angle decisions are
the fast engine's.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .pose_kernel import J_P, NJ_POSE, NV_POSE, POSE_OK, V_TH, pose_jacobian, solve_pose


@njit(cache=True, fastmath=False, error_model="numpy", nogil=True)
def linearize(geo, mode, p, R, ct, nt, u, nu, Bm, Cm, c0, kdiag, rest, kp, h, K, rhs, q0, Jp0, scratch, sym):
    """Fill ``K`` ((6 + n_c)^2), ``rhs`` (6 + n_c) of the Newton step at pose ``(p, R)``, and
    ``q0`` (9), ``Jp0`` (9, 6) there; False where a finger fails at any of the 13 poses.

    ``ct``, ``nt``: contacts and normals in the object frame (3, 3). ``scratch`` (13, 6): the
    gradients. ``sym``: the difference quotients' symmetric part (point contacts, whose residual
    is the energy's gradient), else the quotients as they are (pads:
    :meth:`handsynth.manipulate.system._System._linearize`).
    """
    m, nc = Bm.shape[0], Cm.shape[0]
    Rs = np.empty(9)
    Rc, Nc = np.empty((3, 3)), np.empty((3, 3))
    V, J = np.empty((NV_POSE, 3)), np.empty((NJ_POSE, 6))  # the pose (pose_kernel's slots)
    q, gq, y = np.empty(9), np.empty(9), np.empty(m)
    for s in range(13):
        # the perturbed pose: p + h e_k or exp(h [e_k]x) R (s = 1..6 plus, 7..12 minus)
        for a in range(3):
            for b in range(3):
                Rs[3 * a + b] = R[a, b]
        px, py, pz = p[0], p[1], p[2]
        if s > 0:
            k = (s - 1) % 6
            sg = h if s <= 6 else -h
            if k < 3:
                if k == 0:
                    px += sg
                elif k == 1:
                    py += sg
                else:
                    pz += sg
            else:
                _rotate(Rs, k - 3, sg)
        for i in range(3):
            for a in range(3):
                Rc[i, a] = Rs[3 * a] * ct[i, 0] + Rs[3 * a + 1] * ct[i, 1] + Rs[3 * a + 2] * ct[i, 2]
                Nc[i, a] = Rs[3 * a] * nt[i, 0] + Rs[3 * a + 1] * nt[i, 1] + Rs[3 * a + 2] * nt[i, 2]
        if solve_pose(geo, mode, px, py, pz, Rc, Nc, 2, V, J) != POSE_OK:
            return False
        pose_jacobian(px, py, pz, V, J)
        for i in range(3):
            for j in range(3):
                q[3 * i + j] = V[V_TH + i, j]
        # grad_q E + C^T nu (M2)
        for a in range(m):
            t = -u[a]
            for r in range(9):
                t += Bm[a, r] * q[r]
            y[a] = t
        for r in range(9):
            t = kdiag[r] * (q[r] - rest[r])
            for a in range(m):
                t += kp * Bm[a, r] * y[a]
            for c in range(nc):
                t += Cm[c, r] * nu[c]
            gq[r] = t
        for a in range(6):
            t = 0.0
            for r in range(9):
                t += J[J_P + r, a] * gq[r]
            scratch[s, a] = t
        if s == 0:
            for r in range(9):
                q0[r] = q[r]
                for a in range(6):
                    Jp0[r, a] = J[J_P + r, a]
    n = 6 + nc
    for a in range(n):
        rhs[a] = 0.0
        for b in range(n):
            K[a, b] = 0.0
    for a in range(6):
        for b in range(6):
            if sym:
                K[a, b] = 0.25 * ((scratch[1 + b, a] - scratch[7 + b, a]) + (scratch[1 + a, b] - scratch[7 + a, b])) / h
            else:
                K[a, b] = 0.5 * (scratch[1 + b, a] - scratch[7 + b, a]) / h
        rhs[a] = -scratch[0, a]
    for c in range(nc):
        t = -c0[c]
        for r in range(9):
            t += Cm[c, r] * q0[r]
        rhs[6 + c] = -t
        for a in range(6):
            t = 0.0
            for r in range(9):
                t += Cm[c, r] * Jp0[r, a]
            K[6 + c, a] = K[a, 6 + c] = t
    return True


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def _rotate(Rs, axis, angle):
    """``Rs <- exp(angle [e_axis]x) Rs`` (row-major 3 x 3 in a flat buffer)."""
    c, s = math.cos(angle), math.sin(angle)
    a1, a2 = (axis + 1) % 3, (axis + 2) % 3
    for col in range(3):
        x1, x2 = Rs[3 * a1 + col], Rs[3 * a2 + col]
        Rs[3 * a1 + col] = c * x1 - s * x2
        Rs[3 * a2 + col] = s * x1 + c * x2
