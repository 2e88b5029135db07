"""Jacobians of the hand-plus-object system (paper §3.1, eqs. 3-6 and 11; §5.4 indices).

Twists are ordered ``v = (v_O, omega)``: ``v_O`` the velocity of the object point at the
palm origin, ``omega`` the angular velocity. Wrenches are ``s = (g, h)``, a force ``g`` and
its moment ``h`` about the palm origin, so that their reciprocal product is
``s o v = g . v_O + h . omega``.
"""

from __future__ import annotations

import numpy as np

from ..design import HandDesign
from ..hands.hand import Hand
from .kinematics import as_hand, finger_axes, joint2_origin

__all__ = [
    "finger_jacobians",
    "finger_wrenches",
    "system_jacobian_T",
    "actuation_jacobian_T",
    "condition_number",
]


def finger_jacobians(
    hand: Hand | HandDesign, q: np.ndarray, b: np.ndarray, c: np.ndarray, w: np.ndarray | None = None
) -> np.ndarray:
    """Fingertip-position Jacobians ``J_fi = d c_i / d q_i``.

    Columns are ``k x (c - a)``, ``w x (c - o2)``, ``w x (c - b)`` (joint axes ``k``, ``w``,
    ``w`` through ``a``, ``o2``, ``b``; ``k = z`` in the paper's hand; ``o2 = a`` but for a
    finger with a DH offset, :func:`~handsynth.model.kinematics.joint2_origin`). For the vertical axis
    ``det J_fi = r l d sin(theta_i3)``, ``r`` the horizontal reach.

    Parameters
    ----------
    hand : Hand or HandDesign
    q : (n, 3, 3) array
        Joint angles (pose, finger, joint).
    b : (n, 3, 3) array
        Distal joints (pose, finger, xyz).
    c : (n, 3, 3) array
        Contact points (pose, finger, xyz).
    w : (n, 3, 3) array, optional
        Flexion axes (``FingerSolution.w``); computed from ``theta_i1`` when not given.

    Returns
    -------
    (n, 3, 3, 3) array
        ``Jf[n, i]`` is the 3x3 Jacobian of finger ``i`` (xyz, joint).
    """
    h = as_hand(hand)
    a = h.bases
    Jf = np.empty(q.shape[:2] + (3, 3))
    for i in range(3):
        wi = w[:, i] if w is not None else finger_axes(h, i, q[:, i, 0])[2]
        ca = c[:, i] - a[i]
        Jf[:, i, :, 0] = np.cross(h.fingers[i].k, ca)
        if h.fingers[i].offset == 0.0:
            Jf[:, i, :, 1] = np.cross(wi, ca)
        else:  # joint 2's axis through o2 = a - offset v (kinematics.joint2_origin)
            e_u, e_z, _ = finger_axes(h, i, q[:, i, 0])
            Jf[:, i, :, 1] = np.cross(wi, c[:, i] - joint2_origin(h, i, e_u, e_z))
        Jf[:, i, :, 2] = np.cross(wi, c[:, i] - b[:, i])
    return Jf


def finger_wrenches(Jf: np.ndarray) -> np.ndarray:
    """Force parts ``g_ij`` of the joint wrenches: the columns of ``J_fi^{-T}`` (eq. 5).

    ``g_ij`` is the force through ``c_i`` reciprocal to the twists of the other joints of
    finger ``i`` (and to the contact's spherical joint), with unit reciprocal product with
    joint ``j``: ``g_ij . (J_fi)_k = delta_jk``.

    Parameters
    ----------
    Jf : (n, 3, 3, 3) array
        Finger Jacobians, all nonsingular.

    Returns
    -------
    (n, 3, 3, 3) array
        ``G[n, i, :, j] = g_ij``.
    """
    return np.swapaxes(np.linalg.inv(Jf), -1, -2)


def system_jacobian_T(G: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``J^T = (... s_i1 s_i2 s_i3 ...)`` with ``s_ij = (g_ij, c_i x g_ij)`` (eqs. 4-5).

    Parameters
    ----------
    G : (n, 3, 3, 3) array
        ``G[n, i, :, j] = g_ij``.
    c : (n, 3, 3) array
        Contact points.

    Returns
    -------
    (n, 6, 9) array
        Column ``3 i + j`` is ``s_ij``; ``J v = q_dot`` (eq. 3).
    """
    n = len(G)
    JT = np.empty((n, 6, 9))
    for i in range(3):
        g = G[:, i]  # (n, 3, 3): xyz, joint
        JT[:, :3, 3 * i : 3 * i + 3] = g
        JT[:, 3:, 3 * i : 3 * i + 3] = np.cross(c[:, i, :, None], g, axis=1)
    return JT


def actuation_jacobian_T(JT: np.ndarray, Tr: float) -> np.ndarray:
    """``J_a^T = (... s_i1, s_i2 + Tr s_i3 ...)`` (eq. 11).

    Parameters
    ----------
    JT : (n, 6, 9) array
    Tr : float or (3,) array
        Transmission ratio, or one per finger.

    Returns
    -------
    (n, 6, 6) array
        Column ``2 i`` multiplies ``aτ_i1``, column ``2 i + 1`` ``aτ_i2``.
    """
    JaT = np.empty(JT.shape[:1] + (6, 6))
    JaT[:, :, 0::2] = JT[:, :, 0::3]
    JaT[:, :, 1::2] = JT[:, :, 1::3] + Tr * JT[:, :, 2::3]
    return JaT


def condition_number(JT: np.ndarray) -> np.ndarray:
    """``kappa(J^T) = lambda_max(J^T J) / lambda_min(J^T J)`` (§5.4).

    Parameters
    ----------
    JT : (n, 6, 9) array

    Returns
    -------
    (n,) array
        ``sigma_max^2 / sigma_min^2`` of ``J^T``; inf where rank-deficient.
    """
    if len(JT) == 0:
        return np.empty(0)
    s = np.linalg.svd(JT, compute_uv=False)
    with np.errstate(divide="ignore"):
        return (s[:, 0] / s[:, -1]) ** 2
