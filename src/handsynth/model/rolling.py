"""Holding with rolling pads (docs/model.md M9, issue 29 item 4): the second-order test of an
equilibrium whose contacts roll.

With pads the contacts are not fixed points of the object and the fingers: a motion of the
object rolls them (M7). The energy's second derivative along an admissible motion, the one
that holding asks to be positive, is therefore taken along the rolling kinematics:

    (M9)  d^2 E / ds^2 = v^T K v,   K = d g / d y along the rolling motion,

with ``g = J_pc^T grad_q E`` the equilibrium's residual (M2 with the contact points' Jacobian,
P3) and ``v`` the object's twist. ``K`` holds, besides the point contact's terms (S7), the
contacts' curvature: as the object turns, the contact moves over the object by
``rho r / (rho + r)`` times the relative turn, and over the pad, so the forces' points and
their moment arms move (Howard & Kumar 1996; Montana 1988). Here ``K`` is computed by
central differences of ``g`` along the rolling motion of each of the six twists: the object
moved by ``+-h`` of the twist, the joints by ``+-h J_pc`` of it, and the contacts rolled by
``+-h`` of the rate (M7). At ``r = 0`` nothing rolls, and ``K`` is the reduced Hessian ``H_r``
of S7 (the tests compare the two).

The holding tests are then the point contact's with ``H_r`` replaced by ``K``'s symmetric part
(only it enters ``v^T K v``): stable under force control where it is positive definite (S8),
held by servos of ``kp`` where ``K + kp P`` is (S9, ``P = (B J_pc)^T (B J_pc)``), and ``kp*``
(S10). The actuator forces are the equilibrium's own (force control: constant torques and
tensions), the servos add ``kp P``.

This is the NumPy reference, pose by pose; the object must be a sphere with radial normals
(the paper's object), on which the contacts roll.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial.transform import Rotation

from ..design import HandDesign, ManipulationParams, ModelOptions, ParameterError
from ..hands.actuation import INDEPENDENT, Actuation
from ..hands.hand import Hand
from . import jacobian as jac
from .kinematics import as_hand, finger_axes, solve_fingers
from .stability import critical_stiffness, object_jacobian

__all__ = ["RollingHolding", "rolling_hessian", "rolling_holding", "rolling_rate", "FD_STEP"]

FD_STEP = 1e-5
"""Twist step of the central differences along the rolling motion."""


def _radii(h: Hand) -> np.ndarray:
    """The object's radius at each contact; the contacts must lie on one sphere with radial normals."""
    ct, nm = h.contact_array, h.normal_array
    rho = np.linalg.norm(ct, axis=1)
    if np.ptp(rho) > 1e-9 * rho.max() or not np.allclose(nm, ct / rho[:, None], atol=1e-9):
        raise ParameterError(f"hand {h.name!r}: rolling holding needs the contacts on one sphere about the object's "
                             "origin, with radial normals")  # fmt: skip
    return rho


def _at(h: Hand, rho: np.ndarray, nu: np.ndarray) -> Hand:
    """The hand with its contacts at the directions ``nu`` (object frame, ``(3, 3)``)."""
    return replace(h, contacts=tuple(map(tuple, rho[:, None] * nu)), normals=tuple(map(tuple, nu)))


def _kinematics(h: Hand, options: ModelOptions, p: np.ndarray, R: np.ndarray):
    """``q`` (9,), ``J_pc`` (9, 6) and whether every finger reaches, at one pose."""
    sol = solve_fingers(h, options, p[None], R[None])
    Jf = jac.finger_jacobians(h, np.nan_to_num(sol.q), sol.b, sol.c, sol.w)
    Jp = object_jacobian(jac.finger_wrenches(Jf), sol.c - p[None, None, :])[0]
    return sol.q[0].reshape(9), Jp, bool(sol.kinematic[0])


def rolling_rate(h: Hand, q: np.ndarray, Jp: np.ndarray, R: np.ndarray, nu: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """How the contacts' directions move per object twist (M7): ``(6, 3, 3)``, ``[j, i]`` the rate
    of ``nu_i`` (object frame) for the unit twist ``j``, ``R^T (r_i (w_f,i - w_o) x n_i) / (rho_i +
    r_i)`` with the joints moving by ``J_pc`` of the twist."""
    qd = Jp.T.reshape(6, 3, 3)  # (twist, finger, joint)
    w_o = np.zeros((6, 3))
    w_o[3:] = np.eye(3)
    out = np.zeros((6, 3, 3))
    for i, f in enumerate(h.fingers):
        if f.tip_radius == 0.0:
            continue
        w = finger_axes(h, i, q[3 * i : 3 * i + 1])[2][0]
        rel = qd[:, i, :1] * f.k + (qd[:, i, 1:2] + qd[:, i, 2:3]) * w - w_o  # (6, 3): w_f - w_o per twist
        cross = np.cross(rel, R @ nu[i])
        out[:, i] = (f.tip_radius / (rho[i] + f.tip_radius)) * cross @ R  # R^T applied to each row
    return out


def _forces(act: Actuation, tau_a: np.ndarray) -> np.ndarray:
    """The actuators' forces (tendons, then motors, in ``act.names``' order) of the static model's
    actuation ``tau_a`` (6,): the tendon tensions and each motor's ``r . tau_1``."""
    out = np.empty(act.n_inputs)
    out[:3] = tau_a[1::2]
    for a, m in enumerate(act.motors):
        out[3 + a] = sum(r * tau_a[2 * i] for i, r in zip(m.fingers, m.ratios, strict=True))
    return out


def rolling_hessian(
    hand: Hand | HandDesign,
    params: ManipulationParams,
    options: ModelOptions,
    p: np.ndarray,
    R: np.ndarray,
    tau_a: np.ndarray,
    actuation: Actuation | None = None,
    h: float = FD_STEP,
) -> dict[str, np.ndarray]:
    """``K`` of M9 under force control at one equilibrium, and the servos' ``P``.

    Parameters
    ----------
    p : (3,) array
    R : (3, 3) array
    tau_a : (6,) array
        The static model's actuation at the equilibrium (eq. 12, units of ``k2``): held constant
        on every joint 1 and tendon (a gear's reaction included, as in S7).
    actuation : Actuation, optional
        The hand's motors, whose servos give ``P`` (default the paper's).

    Returns
    -------
    dict
        ``K`` (6, 6) (not symmetrized), ``H`` its symmetric part, ``P`` (6, 6), ``Jp`` (9, 6)
        the contact points' ``J_pc``, ``rate`` (6, 3, 3) the contacts' rolling (M7), all in
        units of ``k2`` (``params.k2 = 1``).
    """
    hd = as_hand(hand)
    rho = _radii(hd)
    act = INDEPENDENT if actuation is None else actuation
    ks, krs, trs = hd.spring_scales
    B, _, _ = act.matrices(params, trs)
    B_own, _, _ = INDEPENDENT.matrices(params, trs)
    kdiag = np.zeros(9)
    kdiag[1::3], kdiag[2::3] = ks, params.Kr * ks * krs
    rest = np.zeros(9)
    rest[1::3], rest[2::3] = options.spring_rest
    load = B_own.T @ _forces(INDEPENDENT, np.asarray(tau_a, dtype=float))  # the constant joint torques

    nu = hd.normal_array
    q0, Jp0, ok = _kinematics(hd, options, p, R)
    if not ok:
        raise ParameterError("the pose is not in the kinematic workspace")
    rate = rolling_rate(hd, q0, Jp0, R, nu, rho)
    # The twelve neighbours along the rolling motion, solved in one batch (each its own contacts).
    steps = h * np.vstack([np.eye(6), -np.eye(6)])  # (12, 6)
    P_n = p + steps[:, :3]
    R_n = Rotation.from_rotvec(steps[:, 3:]).as_matrix() @ R
    nu_n = nu + np.concatenate([rate, -rate]) * h  # (12, 3, 3)
    nu_n /= np.linalg.norm(nu_n, axis=2)[..., None]
    sol = solve_fingers(hd, options, P_n, R_n, contacts=(rho[None, :, None] * nu_n, nu_n))
    if not sol.kinematic.all():
        raise ParameterError("a finger leaves its reach within the rolling difference step")
    Jf = jac.finger_jacobians(hd, sol.q, sol.b, sol.c, sol.w)
    Jp_n = object_jacobian(jac.finger_wrenches(Jf), sol.c - P_n[:, None, :])
    q_n = sol.q.reshape(12, 9)
    g = np.einsum("nkj,nk->nj", Jp_n, kdiag * (q_n - rest) - load)
    K = ((g[:6] - g[6:]) / (2 * h)).T
    BJ = B @ Jp0
    return {"K": K, "H": 0.5 * (K + K.T), "P": BJ.T @ BJ, "Jp": Jp0, "rate": rate}


@dataclass(frozen=True)
class RollingHolding:
    """The holding of one equilibrium with rolling pads (M9).

    Attributes
    ----------
    min_eigenvalue : float
        The smallest eigenvalue of ``K``'s symmetric part (force control), units of ``k2``.
    stable : bool
        Stable under force control (S8 with ``K``).
    kp_star : float
        The smallest servo stiffness that holds it (S10 with ``K``), units of ``k2``.
    """

    min_eigenvalue: float
    stable: bool
    kp_star: float

    def held(self, kp: float) -> bool:
        return bool(self.stable or self.kp_star < kp)


def rolling_holding(
    hand: Hand | HandDesign,
    params: ManipulationParams,
    options: ModelOptions,
    p: np.ndarray,
    R: np.ndarray,
    actuation: Actuation | None = None,
) -> RollingHolding:
    """Stability and ``kp*`` of the static model's equilibrium at one pose, with its pads rolling
    (M9): the actuators' forces are the static model's (eq. 12) at the pose.

    Raises
    ------
    ParameterError
        Where the pose is not an equilibrium of the static model (outside the under-actuated
        workspace).
    """
    from .statics import pose_statics

    unit = ManipulationParams(Kr=params.Kr, Tr=params.Tr, k2=1.0, mu=params.mu)
    p, R = np.asarray(p, dtype=float).reshape(3), np.asarray(R, dtype=float).reshape(3, 3)
    st = pose_statics(hand, unit, options, p[None], R[None])
    if not st["under"][0]:
        raise ParameterError("the pose is not in the under-actuated workspace: no equilibrium to hold")
    terms = rolling_hessian(hand, unit, options, p, R, st["tau_a"][0], actuation)
    tol = options.stability_tol
    lo = float(np.linalg.eigvalsh(terms["H"])[0])
    kp_star = float(critical_stiffness(terms["H"][None], terms["P"][None], tol)[0])
    return RollingHolding(min_eigenvalue=lo, stable=lo > tol, kp_star=kp_star)
