"""Geometry and inverse kinematics of the three fingers (paper §3, §3.2 conditions 1-3).

Palm frame: origin at the palm centre, ``z`` along the palm normal. Finger ``i`` has its
base ``a_i = rp (cos gamma_i, sin gamma_i, 0)`` with ``gamma = (pi, alpha, -alpha)`` and
touches the object at ``c_i = p + R c~_i`` (eq. 1), ``c~_i = ro (cos eta_i, sin eta_i, 0)``
with ``eta = (pi, beta, -beta)``.

Joint 1 turns the finger plane about the vertical through ``a_i``; its zero faces the palm
centre, ``u_i = -(cos gamma_i, sin gamma_i, 0)``, so the plane's horizontal direction is
``e_i = Rz(theta_i1) u_i``. Joints 2 (at ``a_i``) and 3 (at ``b_i``) turn about
``w_i = z x e_i``; ``theta_i2`` tilts the proximal link from vertical toward ``e_i`` and
``theta_i3`` flexes the distal link further the same way::

    b_i = a_i + l (sin th2 e_i + cos th2 z)
    c_i = b_i + d (sin(th2 + th3) e_i + cos(th2 + th3) z)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .design import HandDesign, ModelOptions

__all__ = [
    "finger_bases",
    "contact_offsets",
    "contact_points",
    "forward_kinematics",
    "FingerSolution",
    "solve_fingers",
]


def finger_bases(design: HandDesign) -> np.ndarray:
    """Finger base points ``a_i``, ``(3, 3)`` (finger, xyz), palm frame."""
    g = np.array([np.pi, design.alpha, -design.alpha])
    return design.rp * np.stack([np.cos(g), np.sin(g), np.zeros(3)], axis=-1)


def base_angles(design: HandDesign) -> np.ndarray:
    """Polar angles ``gamma_i`` of the finger bases, ``(3,)``."""
    return np.array([np.pi, design.alpha, -design.alpha])


def contact_offsets(design: HandDesign) -> np.ndarray:
    """Contact points in the object frame ``c~_i``, ``(3, 3)`` (finger, xyz)."""
    h = np.array([np.pi, design.beta, -design.beta])
    return design.ro * np.stack([np.cos(h), np.sin(h), np.zeros(3)], axis=-1)


def contact_points(design: HandDesign, p: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Contact points ``c_i = p + R c~_i`` (eq. 1).

    Parameters
    ----------
    p : (n, 3) array
        Object centre, palm frame.
    R : (n, 3, 3) array
        Object orientation, palm frame.

    Returns
    -------
    (n, 3, 3) array
        Contact point of each finger (pose, finger, xyz), palm frame.
    """
    ct = contact_offsets(design)
    # Written out (not einsum) so that the summation order is fixed: the fast engine sums
    # the same way, and poses exactly on a reach limit fall on the same side in both.
    Rc = R[:, None, :, 0] * ct[None, :, None, 0] + R[:, None, :, 1] * ct[None, :, None, 1]
    Rc = Rc + R[:, None, :, 2] * ct[None, :, None, 2]
    return p[:, None, :] + Rc


def finger_frames(design: HandDesign, theta1: np.ndarray, finger: int) -> tuple[np.ndarray, np.ndarray]:
    """Horizontal direction ``e_i`` and joint 2/3 axis ``w_i = z x e_i`` of one finger.

    Parameters
    ----------
    theta1 : (n,) array
        Joint-1 angle of finger ``finger``.

    Returns
    -------
    e, w : (n, 3) arrays
    """
    eps = base_angles(design)[finger] + np.pi + theta1
    ce, se = np.cos(eps), np.sin(eps)
    zero = np.zeros_like(ce)
    return np.stack([ce, se, zero], axis=-1), np.stack([-se, ce, zero], axis=-1)


def forward_kinematics(design: HandDesign, finger: int, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distal joint ``b_i`` and fingertip ``c_i`` of one finger.

    Parameters
    ----------
    finger : int
        0, 1 or 2.
    q : (n, 3) array
        ``(theta_i1, theta_i2, theta_i3)``.

    Returns
    -------
    b, c : (n, 3) arrays, palm frame.
    """
    a = finger_bases(design)[finger]
    e, _ = finger_frames(design, q[:, 0], finger)
    t2, t23 = q[:, 1], q[:, 1] + q[:, 2]
    z = np.array([0.0, 0.0, 1.0])
    b = a + design.l * (np.sin(t2)[:, None] * e + np.cos(t2)[:, None] * z)
    c = b + design.d * (np.sin(t23)[:, None] * e + np.cos(t23)[:, None] * z)
    return b, c


@dataclass(frozen=True)
class FingerSolution:
    """Inverse kinematics of the three fingers for a batch of ``n`` object poses.

    Attributes
    ----------
    c : (n, 3, 3) array
        Contact points (pose, finger, xyz).
    b : (n, 3, 3) array
        Distal joints.
    q : (n, 3, 3) array
        Joint angles (pose, finger, joint); NaN where unreachable.
    ok : (n, 3) bool array
        Finger reaches its contact within the joint limits and the
        contact-angle limit (§3.2 conditions 1-3).
    """

    c: np.ndarray
    b: np.ndarray
    q: np.ndarray
    ok: np.ndarray

    @property
    def kinematic(self) -> np.ndarray:
        """``(n,)`` bool — every finger ok: the pose is in the kinematic workspace."""
        return self.ok.all(axis=1)


def _within(x: np.ndarray, rng: tuple[float, float]) -> np.ndarray:
    return (x >= rng[0]) & (x <= rng[1])


def _planar_ik(
    design: HandDesign, r: np.ndarray, dz: np.ndarray, D2: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Two-link inverse kinematics in the finger plane, branch ``theta3 >= 0``.

    ``D2 = r^2 + dz^2`` is passed in, computed once from the contact's coordinates.
    Returns ``(theta2, theta3, reachable)``, each ``(n,)``; angles are NaN where unreachable.
    """
    l, d = design.l, design.d
    reach = (D2 >= (l - d) * (l - d)) & (D2 <= (l + d) * (l + d))
    cos3 = np.clip((D2 - l * l - d * d) / (2.0 * l * d), -1.0, 1.0)
    t3 = np.arccos(cos3)
    t2 = np.arctan2(r, dz) - np.arctan2(d * np.sin(t3), l + d * np.cos(t3))
    t2 = (t2 + np.pi) % (2.0 * np.pi) - np.pi
    t2 = np.where(reach, t2, np.nan)
    t3 = np.where(reach, t3, np.nan)
    return t2, t3, reach


def _branch(
    design: HandDesign,
    options: ModelOptions,
    finger: int,
    p: np.ndarray,
    c: np.ndarray,
    h: np.ndarray,
    dz: np.ndarray,
    sign: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solve one finger on the branch ``e = sign * h / |h|`` (``r = sign |h|``).

    Returns ``(q (n, 3), b (n, 3), ok (n,))``.
    """
    rho = np.hypot(h[:, 0], h[:, 1])
    gamma = base_angles(design)[finger]
    u = -np.array([np.cos(gamma), np.sin(gamma)])
    # Direction of the finger plane: along h (or -h); at rho = 0 any direction works,
    # take the zero direction u.
    safe = rho > 0.0
    eh = np.where(safe[:, None], sign[:, None] * h / np.where(safe, rho, 1.0)[:, None], u)
    theta1 = np.arctan2(u[0] * eh[:, 1] - u[1] * eh[:, 0], u[0] * eh[:, 0] + u[1] * eh[:, 1])
    r = sign * rho
    D2 = (h[:, 0] * h[:, 0] + h[:, 1] * h[:, 1]) + dz * dz
    t2, t3, reach = _planar_ik(design, r, dz, D2)
    q = np.stack([theta1, t2, t3], axis=-1)
    # The boundary rule (ModelOptions.limit_tol): the ranges widened by the tolerance.
    lim1, lim2, lim3 = options.effective_limits
    ok = reach & _within(theta1, lim1) & _within(t2, lim2) & _within(t3, lim3)
    a = finger_bases(design)[finger]
    e = np.concatenate([eh, np.zeros((len(eh), 1))], axis=-1)
    z = np.array([0.0, 0.0, 1.0])
    b = a + design.l * (np.sin(t2)[:, None] * e + np.cos(t2)[:, None] * z)
    # Contact angle (§3.2 condition 3): angle(c - b, c - p) >= contact_angle, on the
    # cosine with the boundary rule (ModelOptions.contact_tol).
    cos_angle = np.einsum("ni,ni->n", c - b, c - p) / (design.d * design.ro)
    ok &= cos_angle <= options.contact_cos_bound
    return q, b, ok


def solve_fingers(design: HandDesign, options: ModelOptions, p: np.ndarray, R: np.ndarray) -> FingerSolution:
    """Inverse kinematics of all fingers for a batch of object poses.

    Parameters
    ----------
    p : (n, 3) array
        Object centre, palm frame.
    R : (n, 3, 3) array
        Object orientation.

    Returns
    -------
    FingerSolution
    """
    c = contact_points(design, p, R)
    a = finger_bases(design)
    n = len(p)
    q = np.empty((n, 3, 3))
    b = np.empty((n, 3, 3))
    ok = np.empty((n, 3), dtype=bool)
    for i in range(3):
        ci = c[:, i]
        delta = ci - a[i]
        h, dz = delta[:, :2], delta[:, 2]
        gamma = base_angles(design)[i]
        u = -np.array([np.cos(gamma), np.sin(gamma)])
        ahead = h @ u >= 0.0
        toward = np.ones(n)
        if options.theta1_mode == "toward":
            qi, bi, oki = _branch(design, options, i, p, ci, h, dz, toward)
        elif options.theta1_mode == "front":
            qi, bi, oki = _branch(design, options, i, p, ci, h, dz, np.where(ahead, 1.0, -1.0))
        else:  # "any": toward preferred, the other branch where it fails
            qi, bi, oki = _branch(design, options, i, p, ci, h, dz, toward)
            qj, bj, okj = _branch(design, options, i, p, ci, h, dz, -toward)
            use_j = ~oki & okj
            qi = np.where(use_j[:, None], qj, qi)
            bi = np.where(use_j[:, None], bj, bi)
            oki = oki | okj
        q[:, i], b[:, i], ok[:, i] = qi, bi, oki
    return FingerSolution(c=c, b=b, q=q, ok=ok)
