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

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from ..design import HandDesign, ManipulationParams, ModelOptions, ParameterError
from ..hands.actuation import INDEPENDENT, Actuation
from ..hands.hand import Hand
from ..hands.objects import RollingContacts, rolling_contacts
from . import jacobian as jac
from .kinematics import as_hand, finger_axes, solve_fingers
from .stability import critical_stiffness, object_jacobian

__all__ = ["RollingHolding", "contact_kinematics", "rolling_hessian", "rolling_holding", "rolling_rate",
           "rolling_stability", "rolling_squeeze_stiffness", "rolling_surface", "FD_STEP", "CHUNK"]  # fmt: skip

FD_STEP = 1e-5
"""Twist step of the central differences along the rolling motion."""
CHUNK = 2048
"""Poses a batch of :func:`rolling_stability` (12 neighbours each in one inverse-kinematics call)."""
SERVO_ORDER = np.array([3, 0, 4, 1, 5, 2])
"""The rows of the paper's actuation matrix (tendons 1-3, then joints 1) in S9's servo order."""
SLACK = 1e-3
"""How far (rad; cosine for the contact angle) the differences' neighbours may pass a limit: a
pose on a limit keeps its neighbours (the manipulation solver's ``SOLVER_SLACK``)."""


def rolling_surface(h: Hand, kernels: Any = None) -> RollingContacts:
    """The object as the rolling model asks of it (:func:`handsynth.hands.objects.rolling_contacts`):
    the paper's sphere through the contacts, or the hand's shape (R1-R4); ``kernels`` the shapes'
    compiled twin (the fast engine's; None: the Python reference)."""
    try:
        return rolling_contacts(h.object, h.contact_array, h.normal_array, kernels)
    except ParameterError as exc:
        raise ParameterError(f"hand {h.name!r}: {exc}") from None


def springs(h: Hand, params: ManipulationParams, options: ModelOptions) -> tuple[np.ndarray, np.ndarray]:
    """The joints' spring stiffnesses ``(9,)`` (none on joint 1; ``k2`` = 1) and rest angles ``(9,)``
    (eq. 13), in the order ``theta_i1, theta_i2, theta_i3`` of each finger."""
    ks, krs, _ = h.spring_scales
    kdiag, rest = np.zeros(9), np.zeros(9)
    kdiag[1::3], kdiag[2::3] = ks, params.Kr * ks * krs
    rest[1::3], rest[2::3] = options.spring_rest
    return kdiag, rest


def contact_kinematics(h: Hand, options: ModelOptions, p: np.ndarray, R: np.ndarray, states: np.ndarray,
                       surface: RollingContacts, wrenches: bool = False) -> tuple[np.ndarray, ...]:  # fmt: skip
    """At ``n`` poses ``p`` ``(n, 3)``, ``R`` ``(n, 3, 3)`` with the contacts at ``states``
    ``(n, 3, 3)`` of ``surface`` (object frame; on the sphere the directions ``nu``): the joint
    angles ``(n, 9)``, the contact points' ``J_pc`` ``(n, 9, 6)`` (P3) and whether every finger
    reaches ``(n,)``; with ``wrenches``, also the force parts ``G`` ``(n, 3, 3, 3)`` (eq. 5 at the
    contact points: a finger's contact force is ``G_i tau_i``)."""
    sol = solve_fingers(h, options, p, R, contacts=surface.surface(states))
    Jf = jac.finger_jacobians(h, np.nan_to_num(sol.q), sol.b, sol.c, sol.w)
    G = jac.finger_wrenches(Jf)
    Jp = object_jacobian(G, sol.c - p[:, None, :])
    out = (sol.q.reshape(len(p), 9), Jp, sol.kinematic)
    return out + (G,) if wrenches else out


def rolling_rate(h: Hand, q: np.ndarray, Jp: np.ndarray, R: np.ndarray, states: np.ndarray,
                 surface: RollingContacts) -> np.ndarray:  # fmt: skip
    """How the contacts' states move per object twist (M7, R1), at ``n`` poses: ``(n, 6, 3, 3)``,
    ``[k, j, i]`` the rate of contact ``i``'s state (object frame) for the unit twist ``j`` at pose
    ``k``: on the sphere ``R^T (r_i (w_f,i - w_o) x n_i) / (rho_i + r_i)``, on a shape
    ``(S_i + I/r_i)^-1 R^T ((w_f,i - w_o) x n_i)`` (the contact point's), with the joints moving by
    ``J_pc`` of the twist. One pose's arrays without the leading axis give ``(6, 3, 3)``."""
    single = np.ndim(q) == 1
    q, Jp, R, states = (np.asarray(x, dtype=float)[None] if single else np.asarray(x, dtype=float)
                        for x in (q, Jp, R, states))  # fmt: skip
    n = len(q)
    qd = np.swapaxes(Jp, 1, 2).reshape(n, 6, 3, 3)  # (pose, twist, finger, joint)
    w_o = np.zeros((6, 3))
    w_o[3:] = np.eye(3)
    W = np.zeros((n, 6, 3, 3))
    normals = surface.surface(states)[1]
    for i, f in enumerate(h.fingers):
        if f.tip_radius == 0.0:
            continue
        w = finger_axes(h, i, q[:, 3 * i])[2]  # (n, 3)
        rel = (qd[:, :, i, :1] * f.k + (qd[:, :, i, 1:2] + qd[:, :, i, 2:3]) * w[:, None, :]) - w_o  # w_f - w_o
        nrm = np.einsum("nxy,ny->nx", R, normals[:, i])
        cross = np.cross(rel, nrm[:, None, :])
        W[:, :, i] = np.einsum("njx,nxy->njy", cross, R)  # R^T each
    out = surface.rates(states, W, h.tip_radii)
    return out[0] if single else out


def rolling_hessian(
    hand: Hand | HandDesign,
    params: ManipulationParams,
    options: ModelOptions,
    p: np.ndarray,
    R: np.ndarray,
    tau_a: np.ndarray,
    actuation: Actuation | None = None,
    h: float = FD_STEP,
    contacts: np.ndarray | None = None,
    forces: bool = False,
    torques: np.ndarray | None = None,
    strict: bool = True,
) -> dict[str, np.ndarray]:
    """``K`` of M9 under force control at ``n`` equilibria, and the servos' ``P``; with
    ``forces``, the contact forces' change along the rolling motion (M10).

    A pose within ``h`` of a finger's reach has a neighbour the differences cannot take: with
    ``strict`` that is a ParameterError; without, the pose's terms are NaN and ``ok`` (n,) says
    which poses were differentiated (issue 39 item 10: one boundary pose does not fail a batch).

    Parameters
    ----------
    p : (n, 3) array, or (3,) for one pose (the results then without the leading axis)
    R : (n, 3, 3) array
    tau_a : (n, 6) array
        The static model's actuation at the equilibria (eq. 12, units of ``k2``): held constant
        on every joint 1 and tendon (a gear's reaction included, as in S7).
    actuation : Actuation, optional
        The hand's motors, whose servos give ``P`` (default the paper's).
    contacts : (n, 3, 3) array, optional
        Each pose's contact directions on the object (object frame; a rolling path's), instead
        of the hand's.
    torques : (n, 9) array, optional
        Constant joint torques instead of the static actuation's and the springs (``tau_a`` is
        then ignored): a fully actuated grasp's squeeze (S13-S14 with rolling).

    Returns
    -------
    dict
        ``K`` (n, 6, 6) (not symmetrized), ``H`` its symmetric part, ``P`` (n, 6, 6), ``Jp``
        (n, 9, 6) the contact points' ``J_pc``, ``rate`` (n, 6, 3, 3) the contacts' rolling
        (M7), in units of ``k2`` (``params.k2 = 1``). With ``forces``: ``lam`` (n, 3, 3) the
        contact forces on the object, ``dlam`` (n, 3, 3, 6) their change per unit twist under
        force control (central differences of ``G_i tau_i`` along the rolling motion) and
        ``dlam_servo`` (n, 3, 3, 6) the servos' part per unit ``kp`` (``-G_i (B^T B J_pc)_i``
        with the paper's servos), and ``BJ`` (n, 6, 6) the servo coordinates per twist.
    """
    hd = as_hand(hand)
    surface = rolling_surface(hd)
    single = np.ndim(p) == 1
    p = np.asarray(p, dtype=float).reshape(-1, 3)
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    n = len(p)
    tau_a = np.asarray(tau_a, dtype=float).reshape(n, 6)
    own = surface.states(hd.contact_array, hd.normal_array)
    nu = np.broadcast_to(own, (n, 3, 3)) if contacts is None else np.asarray(contacts).reshape(n, 3, 3)
    act = INDEPENDENT if actuation is None else actuation
    _, _, trs = hd.spring_scales
    B, _, _ = act.matrices(params, trs)
    B_own, _, _ = INDEPENDENT.matrices(params, trs)
    kdiag, rest = springs(hd, params, options)
    if torques is None:
        load = np.array([B_own.T @ INDEPENDENT.forces(t) for t in tau_a])  # (n, 9): the constant joint torques
    else:  # a squeeze held by a servo on every joint: no springs
        load, kdiag = np.asarray(torques, dtype=float).reshape(n, 9), np.zeros(9)

    q0, Jp0, ok, G0 = contact_kinematics(hd, options, p, R, nu, surface, wrenches=True)
    if not ok.all():
        raise ParameterError("a pose is not in the kinematic workspace")
    rate = rolling_rate(hd, q0, Jp0, R, nu, surface)  # (n, 6, 3, 3)
    # The twelve neighbours of every pose along the rolling motion, in one batch, each with its
    # own contacts: pose k's +twist j at row 12 k + j, its -twist j at 12 k + 6 + j.
    steps = h * np.vstack([np.eye(6), -np.eye(6)])  # (12, 6)
    P_n = (p[:, None, :] + steps[None, :, :3]).reshape(-1, 3)
    R_n = (Rotation.from_rotvec(steps[:, 3:]).as_matrix()[None] @ R[:, None]).reshape(-1, 3, 3)
    nu_n = surface.project((nu[:, None] + h * np.concatenate([rate, -rate], axis=1)).reshape(-1, 3, 3))
    q_n, Jp_n, ok, G_n = contact_kinematics(hd, options, P_n, R_n, nu_n, surface, wrenches=True)
    if strict and not ok.all():
        raise ParameterError("a finger leaves its reach within the rolling difference step")
    differentiable = ok.reshape(n, 12).all(axis=1)  # (n,): every neighbour within reach
    torque = np.repeat(load, 12, axis=0) - kdiag * (q_n - rest)  # (12 n, 9): the joints' torques on the fingers
    g = np.einsum("mkj,mk->mj", Jp_n, -torque).reshape(n, 12, 6)
    K = np.swapaxes((g[:, :6] - g[:, 6:]) / (2 * h), 1, 2)  # column j: the difference along twist j
    BJ = B @ Jp0
    K[~differentiable] = np.nan
    out = {"K": K, "H": 0.5 * (K + np.swapaxes(K, 1, 2)), "P": np.swapaxes(BJ, 1, 2) @ BJ, "Jp": Jp0, "rate": rate,
           "ok": differentiable}  # fmt: skip
    if forces:  # M10: lambda_i = G_i tau_i (eq. 6 at the contact point), along the same neighbours
        lam_n = np.einsum("mixy,miy->mix", G_n, torque.reshape(-1, 3, 3)).reshape(n, 12, 3, 3)
        out["dlam"] = np.moveaxis((lam_n[:, :6] - lam_n[:, 6:]) / (2 * h), 1, -1)  # (n, 3, 3, 6)
        out["dlam"][~differentiable] = np.nan
        t0 = load - kdiag * (q0 - rest)
        out["lam"] = np.einsum("nixy,niy->nix", G0, t0.reshape(n, 3, 3))
        # The paper's servos (one on every joint 1 and tendon), as S11 takes them, in S9's order
        # (theta_i1, L_i of each finger; INDEPENDENT's rows are the three tendons, then the joints 1).
        Bt = B_own[SERVO_ORDER]
        BJo = Bt @ Jp0
        servo = -(Bt.T @ BJo).reshape(n, 3, 3, 6)  # servo torques per unit kp and twist
        out["dlam_servo"] = np.einsum("nixy,niyj->nixj", G0, servo)
        out["BJ"] = BJo
    return {key: v[0] for key, v in out.items()} if single else out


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


def rolling_stability(hand: Hand | HandDesign, params: ManipulationParams, options: ModelOptions, p: np.ndarray,
                      R: np.ndarray, kp: float | None = None):  # fmt: skip
    """:func:`handsynth.model.stability.grasp_stability` for a hand whose pads roll (M9-M10): the
    stability, ``kp*``, the softest mode and the disturbance margins of the equilibria at ``n``
    poses, with ``K``'s symmetric part for ``H_r`` and the paper's servos (a motor on every joint 1
    and the tendons) for ``P``.

    The NumPy reference: :func:`rolling_hessian`'s central differences. The fast engine's
    kernel (``engines.rolling_kernels``, through ``WorkspaceResult.stability``) takes the same
    terms in closed form (M9a).

    Returns
    -------
    handsynth.model.stability.Stability
    """
    from .stability import Stability, check_servo_stiffness
    from .statics import pose_statics

    if kp is not None:
        kp = check_servo_stiffness(kp)
    p = np.asarray(p, dtype=float).reshape(-1, 3)
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    n = len(p)
    unit = ManipulationParams(Kr=params.Kr, Tr=params.Tr, k2=1.0, mu=params.mu)
    st = pose_statics(hand, unit, options, p, R)
    eq = st["under"].copy()
    nan = np.full(n, np.nan)
    out = {"stable": np.zeros(n, bool), "min_eigenvalue": nan.copy(), "mode": np.full((n, 6), np.nan),
           "kp_star": nan.copy(), "force_margin": nan.copy(), "moment_margin": nan.copy(),
           "weakest_force": np.full((n, 3), np.nan)}  # fmt: skip
    servo = {}
    if kp is not None:
        servo = {"force_margin_servo": nan.copy(), "moment_margin_servo": nan.copy(),
                 "weakest_force_servo": np.full((n, 3), np.nan)}  # fmt: skip
    wide = options.widened(SLACK)
    tol = options.stability_tol
    k_all = np.flatnonzero(eq)
    undifferentiable = np.zeros(n, bool)
    for c0 in range(0, len(k_all), CHUNK):
        k = k_all[c0 : c0 + CHUNK]
        t = rolling_hessian(hand, unit, wide, p[k], R[k], st["tau_a"][k], forces=True, strict=False)
        undifferentiable[k[~t["ok"]]] = True
        t = {key: v[t["ok"]] for key, v in t.items()}
        k = k[t["ok"]]
        vals, vecs = np.linalg.eigh(t["H"])
        out["min_eigenvalue"][k] = vals[:, 0]
        mode = vecs[:, :, 0]
        big = np.take_along_axis(mode, np.abs(mode).argmax(axis=1)[:, None], axis=1)
        out["mode"][k] = np.where(big < 0, -mode, mode)
        stable = vals[:, 0] > tol
        out["stable"][k] = stable
        out["kp_star"][k] = critical_stiffness(t["H"], t["P"], tol)
        cases = {"": (0.0, stable)}
        if kp is not None:
            cases["_servo"] = (kp, out["kp_star"][k] < kp)
        for suffix, (kp_m, held) in cases.items():
            fm, mm, wf = _rolling_margins(t, st, k, kp_m, unit.mu, held)
            target = servo if suffix else out
            target[f"force_margin{suffix}"][k], target[f"moment_margin{suffix}"][k] = fm, mm
            target[f"weakest_force{suffix}"][k] = wf
    return Stability(equilibrium=eq, kp=kp, **out, **servo, undifferentiable=undifferentiable)


def _rolling_margins(terms: dict[str, np.ndarray], st: dict[str, np.ndarray], k: np.ndarray, kp: float, mu: float,
                     held: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """M10: S11-S12 with the pads rolling, at the poses ``k`` of ``st`` (``terms``: theirs, from
    :func:`rolling_hessian` with ``forces``). The load moves the object by ``y = (K + kp P)^-1 w``
    (``K`` whole: the equilibrium's residual along the rolling motion is ``K y``), the contact
    forces by ``(dlam + kp dlam_servo) y`` and the actuators by ``-kp B J_pc y``; S12 by
    :func:`~handsynth.model.stability.load_margins`."""
    from .stability import load_margins

    m = np.flatnonzero(held)
    S = terms["K"][m] + kp * terms["P"][m]
    dy = np.linalg.solve(S, np.broadcast_to(np.eye(6), (len(m), 6, 6)))  # (S11) y per unit load, columns
    dlam = (terms["dlam"][m] + kp * terms["dlam_servo"][m]) @ dy[:, None]  # (m, 3, 3, 6)
    dtau = -kp * terms["BJ"][m] @ dy
    km = k[m]
    return load_margins(dlam, dtau, st["f"][km], st["n_in"][km], st["tau_a"][km], mu, held)


def rolling_squeeze_stiffness(
    hand: Hand | HandDesign,
    params: ManipulationParams,
    options: ModelOptions,
    p: np.ndarray,
    R: np.ndarray,
    squeeze: float = 1.0,
) -> dict[str, np.ndarray]:
    """:func:`handsynth.model.stability.fully_actuated_stiffness` with the pads rolling (S13-S14
    with M9): the squeeze of S13 at the contact points, held by constant joint torques
    ``tau_i = J_ci^T lambda_i`` and a servo of stiffness ``kp`` on every joint; ``kp*`` is
    S10's with ``K``'s symmetric part along the rolling motion (no springs) and
    ``P = J_pc^T J_pc``.

    Returns
    -------
    dict
        As :func:`~handsynth.model.stability.fully_actuated_stiffness`: ``fully``, ``grasped``,
        ``kp_star`` (NaN where not grasped) and ``lam``; and ``undifferentiable``, the squeezed
        poses within the difference step of a finger's reach (not counted as grasped).
    """
    from .stability import FA_CHUNK, check_squeeze, squeezed_grasps

    squeeze = check_squeeze(squeeze)
    hd = as_hand(hand)
    surface = rolling_surface(hd)
    own = surface.states(hd.contact_array, hd.normal_array)
    p = np.asarray(p, dtype=float).reshape(-1, 3)
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    _, out, g_all, lam_g = squeezed_grasps(hd, params, options, p, R, squeeze)
    out["undifferentiable"] = np.zeros(len(p), bool)
    wide = options.widened(SLACK)
    for c0 in range(0, len(g_all), FA_CHUNK):
        g, lg = g_all[c0 : c0 + FA_CHUNK], lam_g[c0 : c0 + FA_CHUNK]
        nu = np.broadcast_to(own, (len(g), 3, 3))
        _, _, _, G = contact_kinematics(hd, wide, p[g], R[g], nu, surface, wrenches=True)
        torques = np.linalg.solve(G, lg[..., None])[..., 0].reshape(-1, 9)  # lambda_i = G_i tau_i (eq. 6)
        terms = rolling_hessian(hd, params, wide, p[g], R[g], np.zeros((len(g), 6)), torques=torques, strict=False)
        ok = terms["ok"]
        out["undifferentiable"][g[~ok]] = True
        Jp = terms["Jp"][ok]
        out["kp_star"][g[ok]] = critical_stiffness(terms["H"][ok], np.swapaxes(Jp, 1, 2) @ Jp, options.stability_tol)
    out["grasped"] &= ~out["undifferentiable"]
    return out
