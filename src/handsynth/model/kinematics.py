"""Geometry and inverse kinematics of the three fingers (paper §3, §3.2 conditions 1-3),
for the paper's hand and for general hands (:mod:`handsynth.hands.hand`).

Palm frame: origin at the palm centre, ``z`` along the palm normal. Finger ``i`` has its
base ``a_i`` in the palm plane and touches the object at ``c_i = p + R c~_i`` (eq. 1); the
object's outward normal there is ``n_i = R n~_i``. In the paper's hand
``a_i = rp (cos gamma_i, sin gamma_i, 0)`` with ``gamma = (pi, alpha, -alpha)``,
``c~_i = ro (cos eta_i, sin eta_i, 0)`` with ``eta = (pi, beta, -beta)`` and ``n~_i = c~_i / ro``.

Joint 1 turns the finger about ``k_i`` through ``a_i`` (``k = z`` in the paper); joints 2 (at
``a_i``) and 3 (at ``b_i``) turn about ``w_i``, perpendicular to the finger's flexion plane,
which is spanned by ``e_z = R_k(theta1) z`` and ``e_u = R_k(theta1) u_i``::

    b_i = a_i + l (sin th2 e_u + cos th2 e_z)
    c_i = b_i + d (sin(th2 + th3) e_u + cos(th2 + th3) e_z)

Inverse kinematics, for any tilt ``psi`` of the joint-1 axis (``docs/model.md``): write
``h = c - a = H k + h_perp``, ``rho = |h_perp|``. Joint 1 must bring ``h`` into the flexion plane,
which holds ``k`` and the turned direction ``v(theta1) = R_k(theta1) v0`` (``v0 = k x w0``), so
``h_perp = s rho v`` with ``s = +1`` or ``-1``: two branches, ``v = s h_perp / rho`` and
``theta1 = atan2(-v . w0, v . v0)``. In the plane ``e_u = sin psi k - cos psi v`` and
``e_z = cos psi k + sin psi v``, so the target sits at ``r = h . e_u = sin psi H - s cos psi rho``
and ``dz = h . e_z = cos psi H + s sin psi rho``, and the planar two-link solution
(``theta3 >= 0``) gives ``theta2``, ``theta3``. For ``psi = 0`` these are the paper's
(``r = -s rho``, ``dz = H``), to the last bit.

A finger with a DH offset ``o`` between joints 1 and 2 (``Finger.offset``, the Barrett's
knuckle) has joint 2 at ``o2 = a - o v`` in the same plane, so the target seen from joint 2 is
``c - o2 = h + o v``: ``s rho`` becomes ``s rho + o`` in ``r``, ``dz`` and
``D^2 = H^2 + (s rho + o)^2``, and the solution stays closed-form. ``o = 0`` takes the lines
above, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..design import HandDesign, ModelOptions
from ..hands.hand import Hand, base_angles, contact_offsets, finger_bases

__all__ = [
    "as_hand",
    "finger_failure",
    "finger_bases",
    "contact_offsets",
    "base_angles",
    "contact_points",
    "contact_normals",
    "forward_kinematics",
    "finger_axes",
    "joint2_origin",
    "FingerSolution",
    "solve_fingers",
]


def as_hand(hand: Hand | HandDesign) -> Hand:
    """A :class:`~handsynth.hands.hand.Hand` (the paper's shorthand converted, exactly)."""
    return hand if isinstance(hand, Hand) else Hand.from_design(hand)


def contact_points(hand: Hand | HandDesign, p: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Contact points ``c_i = p + R c~_i`` (eq. 1).

    Parameters
    ----------
    hand : Hand or HandDesign
    p : (n, 3) array
        Object centre (reference point), palm frame.
    R : (n, 3, 3) array
        Object orientation, palm frame.

    Returns
    -------
    (n, 3, 3) array
        Contact point of each finger (pose, finger, xyz), palm frame.
    """
    ct = as_hand(hand).contact_array
    # Written out (not einsum) so that the summation order is fixed: the fast engine sums
    # the same way, and poses exactly on a reach limit fall on the same side in both.
    Rc = R[:, None, :, 0] * ct[None, :, None, 0] + R[:, None, :, 1] * ct[None, :, None, 1]
    Rc = Rc + R[:, None, :, 2] * ct[None, :, None, 2]
    return p[:, None, :] + Rc


def contact_normals(hand: Hand | HandDesign, R: np.ndarray, offsets: np.ndarray | None = None) -> np.ndarray:
    """Outward unit normals ``n_i = R n~_i`` at the contacts, ``(n, 3, 3)`` (pose, finger, xyz).

    For the paper's sphere (a hand made from a ``HandDesign``) they are ``R c~_i / ro``,
    formed from ``offsets = R c~_i`` (:func:`contact_points` at ``p = 0``) when given, so
    that both engines divide the same numbers.
    """
    h = as_hand(hand)
    if h.design is not None:
        if offsets is None:
            offsets = contact_points(h, np.zeros((len(R), 3)), R)
        return offsets / h.design.ro
    return np.einsum("nxy,iy->nix", R, h.normal_array)


def finger_axes(hand: Hand | HandDesign, finger: int, theta1: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The turned frame of one finger: ``e_u``, ``e_z`` and the flexion axis ``w = e_z x e_u``.

    Parameters
    ----------
    theta1 : (n,) array
        Joint-1 angle of finger ``finger``.

    Returns
    -------
    e_u, e_z, w : (n, 3) arrays
    """
    f = as_hand(hand).fingers[finger]
    k, w0, v0 = f.k, f.w0, f.v0
    c, s = np.cos(theta1)[:, None], np.sin(theta1)[:, None]
    v = c * v0 - s * w0  # R_k(theta1) v0
    w = c * w0 + s * v0  # R_k(theta1) w0
    e_u = np.sin(f.psi) * k - np.cos(f.psi) * v
    e_z = np.cos(f.psi) * k + np.sin(f.psi) * v
    return e_u, e_z, np.broadcast_to(w, e_u.shape)


def joint2_origin(hand: Hand | HandDesign, finger: int, e_u: np.ndarray, e_z: np.ndarray) -> np.ndarray:
    """The point ``o2 = a - offset v`` joint 2's axis passes through, from the turned frame
    (``v = sin psi e_z - cos psi e_u``); the base ``a`` itself where the offset is 0.

    Parameters
    ----------
    e_u, e_z : (n, 3) arrays
        :func:`finger_axes` of the finger.

    Returns
    -------
    (3,) or (n, 3) array
    """
    h = as_hand(hand)
    f = h.fingers[finger]
    a = h.bases[finger]
    if f.offset == 0.0:
        return a
    v = np.sin(f.psi) * e_z - np.cos(f.psi) * e_u
    return a - f.offset * v


def forward_kinematics(hand: Hand | HandDesign, finger: int, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distal joint ``b_i`` and fingertip ``c_i`` of one finger.

    Parameters
    ----------
    finger : int
        0, 1 or 2.
    q : (n, 3) array
        ``(theta_i1, theta_i2, theta_i3)``.

    Returns
    -------
    b, c : (n, 3) arrays
        Palm frame.
    """
    h = as_hand(hand)
    f = h.fingers[finger]
    e_u, e_z, _ = finger_axes(h, finger, q[:, 0])
    a = joint2_origin(h, finger, e_u, e_z)
    t2, t23 = q[:, 1], q[:, 1] + q[:, 2]
    b = a + f.l * (np.sin(t2)[:, None] * e_u + np.cos(t2)[:, None] * e_z)
    c = b + f.d * (np.sin(t23)[:, None] * e_u + np.cos(t23)[:, None] * e_z)
    return b, c


@dataclass(frozen=True, eq=False)
class FingerSolution:
    """Inverse kinematics of the three fingers for a batch of ``n`` object poses.

    Attributes
    ----------
    c : (n, 3, 3) array
        Contact points (pose, finger, xyz): where the forces act.
    b : (n, 3, 3) array
        Distal joints.
    q : (n, 3, 3) array
        Joint angles (pose, finger, joint); NaN where unreachable.
    ok : (n, 3) bool array
        Finger reaches its contact within the joint limits and the contact-angle limit
        (§3.2 conditions 1-3).
    w : (n, 3, 3) array
        Flexion axis of each finger (pose, finger, xyz).
    normal : (n, 3, 3) array
        Outward unit normal of the object at each contact.
    tip : (n, 3, 3) array
        The distal links' ends, which the fingers reach: the pads' centres ``t_i = c_i + r_i
        n_i`` (docs/model.md P1), ``c`` itself where a finger has no pad.
    """

    c: np.ndarray
    b: np.ndarray
    q: np.ndarray
    ok: np.ndarray
    w: np.ndarray
    normal: np.ndarray
    tip: np.ndarray

    @property
    def kinematic(self) -> np.ndarray:
        """``(n,)`` bool — every finger ok: the pose is in the kinematic workspace."""
        return self.ok.all(axis=1)


def _within(x: np.ndarray, rng: tuple[float, float]) -> np.ndarray:
    return (x >= rng[0]) & (x <= rng[1])


def _planar_ik(l: float, d: float, r: np.ndarray, dz: np.ndarray, D2: np.ndarray) -> tuple[np.ndarray, ...]:
    """Two-link inverse kinematics in the finger plane, branch ``theta3 >= 0``.

    ``D2 = r^2 + dz^2`` is passed in, computed once from the contact's coordinates.
    Returns ``(theta2, theta3, reachable)``, each ``(n,)``; angles are NaN where unreachable.
    """
    reach = (D2 >= (l - d) * (l - d)) & (D2 <= (l + d) * (l + d))
    cos3 = np.clip((D2 - l * l - d * d) / (2.0 * l * d), -1.0, 1.0)
    t3 = np.arccos(cos3)
    t2 = np.arctan2(r, dz) - np.arctan2(d * np.sin(t3), l + d * np.cos(t3))
    t2 = (t2 + np.pi) % (2.0 * np.pi) - np.pi
    t2 = np.where(reach, t2, np.nan)
    t3 = np.where(reach, t3, np.nan)
    return t2, t3, reach


def _frame(hand: Hand, finger: int, c: np.ndarray) -> tuple[np.ndarray, ...]:
    """``delta = c - a``, ``H = delta . k``, ``h_perp`` and ``rho = |h_perp|`` of one finger, each ``(n, ...)``."""
    k = hand.fingers[finger].k
    delta = c - hand.bases[finger]
    H = _dot3(delta, k)
    perp = delta - H[:, None] * k
    rho = np.sqrt(_dot3(perp, perp))
    return delta, H, perp, rho


def _dot3(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``x . y`` over the last axis, summed left to right as the fast kernels sum it."""
    return (x[..., 0] * y[..., 0] + x[..., 1] * y[..., 1]) + x[..., 2] * y[..., 2]


def _branch_signs(hand: Hand, finger: int, mode: str, frame: tuple[np.ndarray, ...]) -> np.ndarray:
    """The branch ``s`` (``-1`` or ``+1``) ``mode`` takes at each pose (``any``: its first try).

    From the in-plane reach ``r_s = sin psi H - cos psi (s rho + o)`` and ``cos theta1_s = v_s . v0``
    with ``v_s = s h_perp / rho`` (``v0`` where ``rho = 0``), before any angle is computed.
    """
    f = hand.fingers[finger]
    _, H, perp, rho = frame
    sp, cp = np.sin(f.psi), np.cos(f.psi)
    safe = rho > 0.0
    cos_minus = np.where(safe, -_dot3(perp, f.v0) / np.where(safe, rho, 1.0), 1.0)
    cos_plus = np.where(safe, -cos_minus, 1.0)
    shift = cp * f.offset  # the DH offset moves joint 2 along -v: r_s = sin psi H - cos psi (s rho + o)
    ahead1, ahead2 = sp * H + cp * rho - shift >= 0, sp * H - cp * rho - shift >= 0
    front1, front2 = cos_minus >= 0, cos_plus >= 0
    if mode == "front":
        use2 = np.where(front1 == front2, ~ahead1 & ahead2, front2 & ~front1)
    else:  # "toward" (and the first try of "any")
        use2 = np.where(ahead1 == ahead2, ~front1 & front2, ahead2 & ~ahead1)
    return np.where(use2, 1.0, -1.0)


def _branch(hand: Hand, options: ModelOptions, finger: int, c: np.ndarray, nrm: np.ndarray, s: np.ndarray, frame):
    """Solve one finger on branch ``s`` (``h_perp = s rho v``, see the module docstring) to the
    point ``c`` its distal link's end reaches (the contact, or a pad's centre).

    Returns ``(q (n, 3), b (n, 3), w (n, 3), ok (n,))``.
    """
    f = hand.fingers[finger]
    a = hand.bases[finger]
    k, w0, v0 = f.k, f.w0, f.v0
    delta, H, perp, rho = frame
    # Direction of the flexion plane; at rho = 0 any turn works: take theta1 = 0 (v = v0).
    safe = rho > 0.0
    v = np.where(safe[:, None], s[:, None] * perp / np.where(safe, rho, 1.0)[:, None], v0)
    theta1 = np.arctan2(-(v[:, 0] * w0[0] + v[:, 1] * w0[1]), _dot3(v, v0))  # w0 is horizontal
    sp, cp = np.sin(f.psi), np.cos(f.psi)
    e_u = sp * k - cp * v
    e_z = cp * k + sp * v
    o = f.offset
    r = sp * H - s * cp * rho
    dz = cp * H + s * sp * rho
    if o == 0.0:
        D2 = (delta[:, 0] * delta[:, 0] + delta[:, 1] * delta[:, 1]) + delta[:, 2] * delta[:, 2]
    else:  # seen from joint 2 at a - o v: s rho + o for s rho
        r, dz = r - cp * o, dz + sp * o
        D2 = H * H + (s * rho + o) * (s * rho + o)
    t2, t3, reach = _planar_ik(f.l, f.d, r, dz, D2)
    q = np.stack([theta1, t2, t3], axis=-1)
    # The boundary rule (ModelOptions.limit_tol): the ranges widened by the tolerance.
    lim1, lim2, lim3 = f.widened_limits(options)
    ok = reach & _within(theta1, lim1) & _within(t2, lim2) & _within(t3, lim3)
    o2 = a if o == 0.0 else a - o * v
    b = o2 + f.l * (np.sin(t2)[:, None] * e_u + np.cos(t2)[:, None] * e_z)
    # Contact angle (§3.2 condition 3; with a pad, the contact within its arc, P2): angle(t - b,
    # n) >= the bound, n the outward normal, on the cosine with the boundary rule (contact_tol).
    cos_angle = np.einsum("ni,ni->n", c - b, nrm) / f.d
    ok &= cos_angle <= f.contact_cos_bound(options)
    return q, b, np.cross(e_z, e_u), ok


def solve_fingers(hand: Hand | HandDesign, options: ModelOptions, p: np.ndarray, R: np.ndarray,
                  contacts: tuple[np.ndarray, np.ndarray] | None = None) -> FingerSolution:  # fmt: skip
    """Inverse kinematics of all fingers for a batch of object poses.

    Branches (``ModelOptions.theta1_mode``): ``toward`` takes the branch whose in-plane reach
    ``r`` is not negative, and where both or neither are, the one with ``cos theta1 >= 0``;
    ``front`` takes the branch with ``cos theta1 >= 0`` (``|theta1| <= 90 deg``; at a tie the one
    with ``r >= 0``); ``any`` takes ``toward`` and, where that fails, the other. For the
    paper's vertical axis these are the branches of ``docs/model.md`` (``toward``: the plane
    turns to face the contact; ``front``: it stays within 90 deg of its zero).

    Parameters
    ----------
    hand : Hand or HandDesign
    options : ModelOptions
    p : (n, 3) array
        Object centre, palm frame.
    R : (n, 3, 3) array
        Object orientation.
    contacts : ((n, 3, 3), (n, 3, 3)) arrays, optional
        Each pose's own contact points and outward normals in the object frame, instead of the
        hand's (the rolling model's perturbed contacts, :mod:`handsynth.model.rolling`).

    Returns
    -------
    FingerSolution
    """
    h = as_hand(hand)
    if contacts is None:
        c = contact_points(h, p, R)
        nrm = contact_normals(h, R)
    else:
        ct, nt = contacts
        c = p[:, None, :] + np.einsum("nxy,niy->nix", R, ct)
        nrm = np.einsum("nxy,niy->nix", R, nt)
    tip = c
    if h.has_pads:  # the fingers reach the pads' centres t = c + r n (P1); c where r = 0, as it is
        tip = c.copy()
        for i, r in enumerate(h.tip_radii):
            if r > 0:
                tip[:, i] = c[:, i] + r * nrm[:, i]
    n = len(p)
    q = np.empty((n, 3, 3))
    b = np.empty((n, 3, 3))
    w = np.empty((n, 3, 3))
    ok = np.empty((n, 3), dtype=bool)
    for i in range(3):
        frame = _frame(h, i, tip[:, i])
        s = _branch_signs(h, i, options.theta1_mode, frame)
        qi, bi, wi, oki = _branch(h, options, i, tip[:, i], nrm[:, i], s, frame)
        if options.theta1_mode == "any":  # the other branch where the first fails
            qj, bj, wj, okj = _branch(h, options, i, tip[:, i], nrm[:, i], -s, frame)
            use_j = ~oki & okj
            qi = np.where(use_j[:, None], qj, qi)
            bi = np.where(use_j[:, None], bj, bi)
            wi = np.where(use_j[:, None], wj, wi)
            oki = oki | okj
        q[:, i], b[:, i], w[:, i], ok[:, i] = qi, bi, wi, oki
    return FingerSolution(c=c, b=b, q=q, ok=ok, w=w, normal=nrm, tip=tip)


def finger_failure(hand: Hand | HandDesign, options: ModelOptions, sol: FingerSolution, k: int, i: int) -> str:
    """Which of §3.2's conditions finger ``i`` fails at pose ``k`` of ``sol`` (the joint, its
    angle and its limit; or the reach; or the contact angle), in words and degrees; ``""``
    where it passes."""
    h = as_hand(hand)
    f = h.fingers[i]
    q = sol.q[k, i]
    if not np.isfinite(q[1:]).all():
        return f"finger {i + 1} cannot reach its contact (the object is beyond its links)"
    for j, (lo, hi) in enumerate(f.widened_limits(options)):
        if np.isfinite(q[j]) and not (lo <= q[j] <= hi):
            side, lim = ("upper", hi) if q[j] > hi else ("lower", lo)
            return (f"joint {j + 1} of finger {i + 1} reached its {side} limit {np.degrees(lim):.2f} deg "
                    f"(at {np.degrees(q[j]):.2f} deg)")  # fmt: skip
    cos_angle = float(np.dot(sol.tip[k, i] - sol.b[k, i], sol.normal[k, i]) / f.d)
    if cos_angle > f.contact_cos_bound(options):
        bound = np.degrees(np.arccos(np.clip(f.contact_cos_bound(options), -1, 1)))
        angle = np.degrees(np.arccos(np.clip(cos_angle, -1, 1)))
        return (f"the distal link of finger {i + 1} reached the contact-angle bound {bound:.2f} deg from the "
                f"outward normal (at {angle:.2f} deg)")  # fmt: skip
    return ""
