"""What the hand can hold: second-order stability, critical servo stiffness and disturbance
margins of the under-actuated equilibria (docs/model.md, "Stability", eqs. S1-S12).

The paper's conditions (eqs. 10-13) say that an equilibrium *exists*. This module says
whether it is a minimum of the hand-object system's energy on the contact constraints:

- coordinates ``x = (q, p, omega)``: the nine joint angles, the object centre and a rotation
  vector, ``R = exp([omega]x) R0``; sticking point contacts ``phi_i = c_i(q) - p - R s~_i = 0``
  (S1) with Jacobian ``A`` (9 x 15) and null space ``Z`` (15 x 6, the object twist
  ``y = (dp, domega)`` as coordinates: ``Z = [J_p; I]``, S3);
- under **force control** (the paper's actuation: tendon tensions and joint-1 torques held)
  the potential is the springs' energy minus the actuators' work (S4); the equilibrium's
  Lagrange multipliers are the fingertip forces (S5), and it is stable when the reduced
  Hessian ``H_r = Z^T (grad^2 V + sum_i lambda_i . grad^2 phi_i) Z`` is positive definite (S6-S8);
- under **position control** a servo of stiffness ``kp k2`` on each tendon's length and each
  joint 1 adds ``kp P`` (S9); ``kp*`` is the smallest ``kp`` that makes ``H_r + kp P``
  positive definite, a 6 x 6 generalized eigenvalue problem (S10);
- the **disturbance margins** are the largest force at the object's centre, in any direction,
  and the largest pure moment, that the linearized response keeps inside every friction cone
  with every tendon pulling (S11-S12).

Every torque and force is proportional to ``k2`` (eq. 13), and so is every term of ``H_r``:
stability and ``kp*`` do not depend on ``k2``, and margins come in units of ``k2 / L``
(``k2`` for the moment margin). Everything here is computed with ``k2 = 1``.

This is the reference implementation (NumPy, pose by pose in batches).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..design import BOUNDS, HandDesign, ManipulationParams, ModelOptions, ParameterError, renamed_keywords
from ..hands.hand import Hand
from .kinematics import as_hand, finger_axes, joint2_origin

__all__ = ["Stability", "grasp_stability", "reduced_hessian", "object_jacobian", "critical_stiffness", "held_curve",
           "load_margins", "squeeze_forces", "squeezed_grasps", "check_squeeze",
           "summarize", "fully_actuated_stiffness", "CONE_ANGLES", "CURVE_KP"]  # fmt: skip

CURVE_KP = (0.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0)
"""Servo stiffnesses (units of ``k2``) of the ``held(kp)`` curve that summaries report."""

CONE_ANGLES = 64
"""Tangent directions a friction cone's boundary is first sampled at for the margins (S12);
the best is then refined twice on a grid 16 times finer about it (``CONE_REFINE``), so the
minimum is resolved to ``2 pi / (64 * 16 * 16)`` rad, about 4e-4 rad."""
CONE_REFINE = 2
MARGIN_CHUNK = 4096
"""Poses a batch of the margin computation holds (memory: about 40 MB)."""
FA_CHUNK = 1 << 15
"""Poses a batch of :func:`fully_actuated_stiffness` holds (memory: about 70 MB)."""


@dataclass(frozen=True, eq=False)
class Stability:
    """Holding properties of ``n`` poses (NaN / False where a pose has no equilibrium).

    Attributes
    ----------
    equilibrium : (n,) bool
        In the under-actuated workspace: the first-order conditions hold (eqs. 10-13).
    stable : (n,) bool
        Held under force control: ``lambda_min(H_r) > stability_tol`` (S8).
    min_eigenvalue : (n,) array
        Smallest eigenvalue of ``H_r`` (units of ``k2``).
    mode : (n, 6) array
        Its unit eigenvector, an object twist ``(dp, domega)``: the direction the object leaves
        in (signed so that its largest component is positive; not unique where the smallest
        eigenvalue is repeated).
    kp_star : (n,) array
        Critical servo stiffness in units of ``k2`` (S10): 0 where stable under force
        control, ``inf`` where no servo stiffness holds the pose.
    force_margin, moment_margin : (n,) arrays
        Under force control (S11-S12): the largest external force (units of ``k2 / L``) and
        pure moment (units of ``k2``) at the object's centre, in any direction, that the pose
        resists to first order; 0 where not stable.
    force_margin_servo, moment_margin_servo : (n,) arrays or None
        The same under position control at ``kp``; 0 where not held there.
    weakest_force, weakest_force_servo : (n, 3) arrays
        The unit direction of the force at which ``force_margin`` (``force_margin_servo``) is
        reached: it brings a contact to its cone's boundary, or a tendon to zero tension.
    kp : float or None
        The ``kp`` the servo margins are for.
    undifferentiable : (n,) array or None
        With rolling pads, the equilibria within the difference step of a finger's reach, whose
        holding was not computed (``kp_star`` NaN: not held at any ``kp``); None where every
        equilibrium was.
    """

    equilibrium: np.ndarray
    stable: np.ndarray
    min_eigenvalue: np.ndarray
    mode: np.ndarray
    kp_star: np.ndarray
    force_margin: np.ndarray
    moment_margin: np.ndarray
    weakest_force: np.ndarray
    force_margin_servo: np.ndarray | None = None
    moment_margin_servo: np.ndarray | None = None
    weakest_force_servo: np.ndarray | None = None
    kp: float | None = None
    undifferentiable: np.ndarray | None = None

    def held(self, kp: float) -> np.ndarray:
        """``(n,)`` bool: held with servos of stiffness ``kp`` (units of ``k2``): ``kp > kp*``."""
        kp = check_servo_stiffness(kp, allow_zero=True)
        return self.stable.copy() if kp == 0 else self.equilibrium & (self.kp_star < kp)


def check_servo_stiffness(kp: object, allow_zero: bool = False, name: str = "--kp") -> float:
    """``kp`` as a float within ``BOUNDS["kp"]`` (units of ``k2``; 0 too with ``allow_zero``), or
    :class:`ParameterError` naming ``name`` and the range."""
    try:
        x = float(kp)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {kp!r} is not a number") from None
    top = BOUNDS["kp"].hi
    if isinstance(kp, bool) or not np.isfinite(x) or x < 0 or (x == 0 and not allow_zero) or x > top:
        low = "[0" if allow_zero else "(0"
        raise ParameterError(f"{name} = {kp!r} is outside the allowed range {low}, {top:g}] (units of k2)")
    return x


def _skew(v: np.ndarray) -> np.ndarray:
    """``[v]x`` for ``(..., 3)`` vectors: ``(..., 3, 3)``."""
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def object_jacobian(G: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``J_p`` (S3): joint motion per object twist ``y = (dp, domega)``,
    ``dq_i = J_fi^-1 (dp + domega x r_i) = G_i^T [I, -[r_i]x] y``.

    Parameters
    ----------
    G : (n, 3, 3, 3) array
        ``G[n, i, :, j] = g_ij`` (:func:`handsynth.model.jacobian.finger_wrenches`).
    r : (n, 3, 3) array
        Contact points about the object centre, ``c_i - p``.

    Returns
    -------
    (n, 9, 6) array
    """
    Jp = np.zeros((len(G), 9, 6))
    for i in range(3):
        GiT = np.swapaxes(G[:, i], 1, 2)
        Jp[:, 3 * i : 3 * i + 3, :3] = GiT
        Jp[:, 3 * i : 3 * i + 3, 3:] = -GiT @ _skew(r[:, i])
    return Jp


def reduced_hessian(
    hand: Hand | HandDesign,
    params: ManipulationParams,
    options: ModelOptions,
    st: dict[str, np.ndarray],
    p: np.ndarray,
    lam: np.ndarray | None = None,
    springs: bool = True,
) -> dict[str, np.ndarray]:
    """The second-order terms of ``n`` equilibria, with ``k2 = 1``.

    Parameters
    ----------
    st : dict
        :func:`handsynth.interop.samples.pose_statics` of the poses, all in the
        under-actuated workspace (``q``, ``b``, ``c``, ``G``, ``f``, ``tau_a``).
    p : (n, 3) array
        Object centres.
    lam : (n, 3, 3) array, optional
        Fingertip forces to take as the multipliers instead of ``st["f"] / k2`` (a fully
        actuated grasp's chosen internal force, :func:`fully_actuated_stiffness`).
    springs : bool
        Include the joint springs (S6's first term); False for a hand with a motor on every
        joint and no springs.

    Returns
    -------
    dict
        ``H_r`` (n, 6, 6) the reduced Hessian under force control (S7); ``P`` (n, 6, 6) the
        servo term per unit ``kp`` (S9); ``Jp`` (n, 9, 6) joint motion per object twist (S3);
        ``Hqq`` (n, 9, 9) the joint block of the Lagrangian Hessian (S6); ``Bt`` (n, 6, 9)
        the servo coordinates' gradients (joint 1 and tendon length of each finger);
        ``lam`` (n, 3, 3) the fingertip forces; ``H_ww`` (n, 3, 3) the object block.
    """
    h = as_hand(hand)
    h.refuse_pads("the stability model")
    k2 = params.k2
    q, b, c, G = st["q"], st["b"], st["c"], st["G"]
    lam = st["f"] / k2 if lam is None else lam  # the Lagrange multipliers: fingertip forces on the object (S5)
    n = len(q)
    ks, krs, trs = h.spring_scales
    a = h.bases
    r = c - p[:, None, :]  # contact points about the object centre
    # S3: dq_i = J_fi^-1 (dp + domega x r_i) = G_i^T [I, -[r_i]x] y.
    Jp = object_jacobian(G, r)
    Hqq = np.zeros((n, 9, 9))
    Bt = np.zeros((n, 6, 9))
    for i in range(3):
        # S6: springs (joints 2, 3; none on joint 1) and lambda_i . d2 c_i / dq_j dq_k.
        if springs:
            Hqq[:, 3 * i + 1, 3 * i + 1] = ks[i]
            Hqq[:, 3 * i + 2, 3 * i + 2] = params.Kr * ks[i] * krs[i]
        e_u, e_z, w = finger_axes(h, i, q[:, i, 0])
        axes = (np.broadcast_to(h.fingers[i].k, w.shape), w, w)
        o2 = np.broadcast_to(joint2_origin(h, i, e_u, e_z), w.shape)  # a, but for a DH offset
        origins = (np.broadcast_to(a[i], w.shape), o2, b[:, i])
        for j in range(3):
            for k in range(j, 3):  # joint j before joint k: d2c = u_j x (u_k x (c - o_k))
                d2c = np.cross(axes[j], np.cross(axes[k], c[:, i] - origins[k]))
                v = np.einsum("nx,nx->n", lam[:, i], d2c)
                Hqq[:, 3 * i + j, 3 * i + k] += v
                if k != j:
                    Hqq[:, 3 * i + k, 3 * i + j] += v
        # S9: servo coordinates y_i1 = theta_i1, L_i = theta_i2 + Tr t_i theta_i3.
        Bt[:, 2 * i, 3 * i] = 1.0
        Bt[:, 2 * i + 1, 3 * i + 1] = 1.0
        Bt[:, 2 * i + 1, 3 * i + 2] = params.Tr * trs[i]
    # S6: the object block, from R = exp([omega]x) R0: -lambda_i . d2(R s~_i)/domega^2.
    lr = np.einsum("nix,nix->n", lam, r)
    sym = 0.5 * (np.einsum("nix,niy->nxy", lam, r) + np.einsum("nix,niy->nxy", r, lam))
    H_ww = lr[:, None, None] * np.eye(3) - sym
    H_r = np.swapaxes(Jp, 1, 2) @ Hqq @ Jp
    H_r[:, 3:, 3:] += H_ww
    H_r = 0.5 * (H_r + np.swapaxes(H_r, 1, 2))  # symmetric by construction; rounding aside
    BJ = Bt @ Jp  # (n, 6, 6): servo coordinate motion per object twist
    P = np.swapaxes(BJ, 1, 2) @ BJ
    return {"H_r": H_r, "P": P, "Jp": Jp, "Hqq": Hqq, "Bt": Bt, "lam": lam, "H_ww": H_ww}


def critical_stiffness(H_r: np.ndarray, P: np.ndarray, tol: float) -> np.ndarray:
    """``kp*`` (S10): the smallest ``kp >= 0`` with ``lambda_min(H_r + kp P) > tol``.

    ``H_r + kp P - tol I`` is positive definite for every ``kp`` above the largest root of
    ``det(H_r - tol I + kp P) = 0``, the largest eigenvalue ``mu`` of ``(tol I - H_r) v = mu P v``
    (``P`` positive definite); 0 where ``H_r`` already passes; ``inf`` where ``P`` is
    singular (the servos do not lock the object) and ``H_r`` does not pass.

    Parameters
    ----------
    H_r, P : (n, 6, 6) arrays

    Returns
    -------
    (n,) array
    """
    n = len(H_r)
    out = np.full(n, np.inf)
    if n == 0:
        return out
    lo = np.linalg.eigvalsh(H_r)[:, 0]
    out[lo > tol] = 0.0
    todo = np.flatnonzero(lo <= tol)
    if len(todo):
        Pt = P[todo]
        scale = np.linalg.eigvalsh(Pt)
        locks = scale[:, 0] > 1e-12 * np.maximum(scale[:, -1], 1e-300)
        sel = todo[locks]
        if len(sel):
            L = np.linalg.cholesky(P[sel])
            M = tol * np.eye(6) - H_r[sel]
            Li = np.linalg.inv(L)
            S = Li @ M @ np.swapaxes(Li, 1, 2)
            mu = np.linalg.eigvalsh(0.5 * (S + np.swapaxes(S, 1, 2)))[:, -1]
            out[sel] = np.maximum(mu, 0.0)
    return out


def _margins(
    S: np.ndarray,
    terms: dict[str, np.ndarray],
    st: dict[str, np.ndarray],
    k2: float,
    mu: float,
    kp: float,
    held: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Force and moment margins and the weakest force direction under stiffness ``S`` (S11-S12),
    on the poses ``held`` there (S8 under force control, ``kp > kp*`` under servos; 0 elsewhere)."""
    n = len(S)
    k = np.flatnonzero(held)
    if len(k) == 0:
        return np.zeros(n), np.zeros(n), np.full((n, 3), np.nan)
    Jp, Hqq, Bt = terms["Jp"][k], terms["Hqq"][k], terms["Bt"][k]
    G = st["G"][k]
    dy = np.linalg.solve(S[k], np.broadcast_to(np.eye(6), (len(k), 6, 6)))  # S11: y per unit load (columns)
    dq = Jp @ dy  # (m, 9, 6)
    # Joint generalized force the contacts must take: springs + preload terms + servos.
    gen = (Hqq + kp * np.swapaxes(Bt, 1, 2) @ Bt) @ dq
    dlam = np.empty((len(k), 3, 3, 6))
    for i in range(3):
        dlam[:, i] = -G[:, i] @ gen[:, 3 * i : 3 * i + 3]  # lambda_i = J_fi^-T tau_i: eq. 6
    dtau = -kp * (Bt @ dq)  # actuator changes (position control); none under force control
    return load_margins(dlam, dtau, terms["lam"][k], st["n_in"][k], st["tau_a"][k] / k2, mu, held)


def load_margins(
    dlam: np.ndarray,
    dtau: np.ndarray,
    lam: np.ndarray,
    n_in: np.ndarray,
    tau_a: np.ndarray,
    mu: float,
    held: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """S12 from the linear response to a load, at the ``m`` poses ``held`` marks (of ``n``).

    Parameters
    ----------
    dlam : (m, 3, 3, 6) array
        The contact forces' change per unit load (finger, xyz, load ``(f_e, m_e)``).
    dtau : (m, 6, 6) array
        The actuators' change per unit load (rows ``theta_i1, L_i`` of each finger).
    lam : (m, 3, 3) array
        The contact forces, ``n_in`` (m, 3, 3) the inward normals, ``tau_a`` (m, 6) the actuation.
    held : (n,) bool array

    Returns
    -------
    force, moment : (n,) arrays
        The margins (units of the forces per unit load), 0 where not held.
    weakest : (n, 3) array
        The weakest force direction, NaN where not held.
    """
    n = len(held)
    force, moment = np.zeros(n), np.zeros(n)
    weakest = np.full((n, 3), np.nan)
    k = np.flatnonzero(held)
    if len(k) == 0:
        return force, moment, weakest
    # S12: the cone as the half-spaces h . f >= 0, h = mu n - cos(psi) t1 - sin(psi) t2.
    t1 = np.cross(n_in, np.array([1.0, 0.0, 0.0]))
    alt = np.cross(n_in, np.array([0.0, 1.0, 0.0]))
    t1 = np.where(np.linalg.norm(t1, axis=-1, keepdims=True) < 0.5, alt, t1)
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    t2 = np.cross(n_in, t1)
    tdist, targ = {}, {}
    for name, cols in (("force", slice(0, 3)), ("moment", slice(3, 6))):
        T = dtau[:, 1::2, cols]  # tendon tension change per unit load (m, 3, 3)
        tn = np.linalg.norm(T, axis=-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            per = np.where(tn > 0, np.maximum(tau_a[:, 1::2], 0.0) / tn, np.inf)
        tdist[name], targ[name] = per.min(axis=1), per.argmin(axis=1)
    fdist, fpsi = _cone_distance(mu, n_in, t1, t2, lam, dlam[..., :3])
    mdist, _ = _cone_distance(mu, n_in, t1, t2, lam, dlam[..., 3:])
    fc, mc = fdist.min(axis=1), mdist.min(axis=1)
    force[k], moment[k] = np.minimum(fc, tdist["force"]), np.minimum(mc, tdist["moment"])
    # The weakest force direction: the binding half-space's normal mapped to the load (a
    # cone), or the load that slackens the binding tendon fastest.
    m = np.arange(len(k))
    ci = fdist.argmin(axis=1)
    psi = fpsi[m, ci]
    h = mu * n_in[m, ci] - np.cos(psi)[:, None] * t1[m, ci] - np.sin(psi)[:, None] * t2[m, ci]
    g = np.einsum("ms,msl->ml", h, dlam[m, ci][..., :3])
    g_tendon = dtau[m, 2 * targ["force"] + 1, :3]
    g = np.where((fc <= tdist["force"])[:, None], g, g_tendon)
    weakest[k] = -g / np.maximum(np.linalg.norm(g, axis=-1, keepdims=True), 1e-300)
    return force, moment, weakest


def _cone_distance(mu, n_in, t1, t2, lam, D) -> tuple[np.ndarray, np.ndarray]:
    """Per pose and contact, ``min over psi of (h_psi . lambda) / |D^T h_psi|`` (S12) and the
    minimizing ``psi``: a grid of :data:`CONE_ANGLES`, then :data:`CONE_REFINE` finer grids
    about the best. Shapes: ``(m, 3, 3)`` vectors, ``D`` ``(m, 3, 3, 3)``; returns ``(m, 3)``."""

    def dist(psi):  # psi (m, 3, A)
        c, s_ = np.cos(psi)[..., None], np.sin(psi)[..., None]
        h = mu * n_in[:, :, None, :] - c * t1[:, :, None, :] - s_ * t2[:, :, None, :]  # (m, 3, A, 3)
        num = np.einsum("mias,mis->mia", h, lam)
        den = np.linalg.norm(np.einsum("mias,misl->mial", h, D), axis=-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(den > 0, np.maximum(num, 0.0) / den, np.inf)

    step = 2 * np.pi / CONE_ANGLES
    psi = np.broadcast_to(np.arange(CONE_ANGLES) * step, lam.shape[:2] + (CONE_ANGLES,))
    for _ in range(CONE_REFINE + 1):
        d = dist(psi)
        best = np.take_along_axis(psi, d.argmin(axis=-1)[..., None], axis=-1)
        fine = np.linspace(-step, step, 33)
        psi, step = best + fine, step / 16
    d = dist(psi)
    j = d.argmin(axis=-1)[..., None]
    return np.take_along_axis(d, j, axis=-1)[..., 0], np.take_along_axis(psi, j, axis=-1)[..., 0]


@renamed_keywords
def grasp_stability(
    hand: Hand | HandDesign,
    params: ManipulationParams,
    options: ModelOptions,
    p: np.ndarray,
    R: np.ndarray,
    kp: float | None = None,
) -> Stability:
    """Stability, ``kp*`` and disturbance margins of the equilibria at ``n`` object poses.

    Parameters
    ----------
    hand : Hand or HandDesign
    params : ManipulationParams
    options : ModelOptions
        ``stability_tol`` is the boundary rule (a zero eigenvalue is not stable).
    p : (n, 3) array
    R : (n, 3, 3) array
    kp : float, optional
        ``kp`` (units of ``k2``, > 0) for the position-control margins.

    Returns
    -------
    Stability
    """
    from .statics import pose_statics

    if kp is not None:
        kp = check_servo_stiffness(kp)
    p = np.asarray(p, dtype=float).reshape(-1, 3)
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    n = len(p)
    tol = options.stability_tol
    st = pose_statics(hand, params, options, p, R)
    eq = st["under"].copy()
    out = {
        "stable": np.zeros(n, bool), "min_eigenvalue": np.full(n, np.nan), "mode": np.full((n, 6), np.nan),
        "kp_star": np.full(n, np.nan), "force_margin": np.full(n, np.nan), "moment_margin": np.full(n, np.nan),
        "weakest_force": np.full((n, 3), np.nan),
    }  # fmt: skip
    servo = {"force_margin_servo": None, "moment_margin_servo": None, "weakest_force_servo": None}
    if kp is not None:
        servo = {"force_margin_servo": np.full(n, np.nan), "moment_margin_servo": np.full(n, np.nan),
                 "weakest_force_servo": np.full((n, 3), np.nan)}  # fmt: skip
    k = np.flatnonzero(eq)
    if len(k):
        sub = {key: v[k] for key, v in st.items()}
        terms = reduced_hessian(hand, params, options, sub, p[k])
        H_r, P = terms["H_r"], terms["P"]
        vals, vecs = np.linalg.eigh(H_r)
        out["min_eigenvalue"][k] = vals[:, 0]
        mode = vecs[:, :, 0]
        big = np.take_along_axis(mode, np.abs(mode).argmax(axis=1)[:, None], axis=1)
        out["mode"][k] = np.where(big < 0, -mode, mode)  # a sign convention: the largest component positive
        out["stable"][k] = vals[:, 0] > tol
        out["kp_star"][k] = critical_stiffness(H_r, P, tol)
        for c0 in range(0, len(k), MARGIN_CHUNK):
            c = slice(c0, c0 + MARGIN_CHUNK)
            part = {key: v[c] for key, v in terms.items()}
            sub_c = {key: v[c] for key, v in sub.items()}
            kc = k[c]
            fm, mm, wf = _margins(H_r[c], part, sub_c, params.k2, params.mu, 0.0, out["stable"][kc])
            out["force_margin"][kc], out["moment_margin"][kc], out["weakest_force"][kc] = fm, mm, wf
            if kp is not None:
                S = H_r[c] + kp * P[c]
                held = out["kp_star"][kc] < kp
                fs, ms, ws = _margins(S, part, sub_c, params.k2, params.mu, kp, held)
                servo["force_margin_servo"][kc], servo["moment_margin_servo"][kc] = fs, ms
                servo["weakest_force_servo"][kc] = ws
    return Stability(equilibrium=eq, kp=kp, **out, **servo)


def held_curve(kp_star: np.ndarray, kps: np.ndarray) -> np.ndarray:
    """``held(kp)``: how many of the poses with critical stiffnesses ``kp_star`` are held at
    each servo stiffness of ``kps`` (``kp > kp*``; at ``kp = 0``, the stable ones)."""
    ks = np.sort(np.asarray(kp_star, float)[np.isfinite(kp_star) | np.isinf(kp_star)])
    kps = np.asarray(kps, float)
    counts = np.searchsorted(ks, kps, side="left")  # kp* < kp
    stable0 = int((ks == 0).sum())
    return np.where(kps > 0, counts, stable0)


def summarize(s: Stability, kps: tuple[float, ...] = CURVE_KP) -> dict[str, object]:
    """Plain-data summary of the equilibria's holding, for JSON and tables.

    ``stable`` (force control), ``kp_star_median``, ``kp_for_50`` and ``kp_for_90`` (the
    servo stiffness above which half / 90 % of the equilibria are held: quantiles of
    ``kp*``), ``held_curve`` (``kp`` and ``held`` lists), and, with a servo stiffness, the
    poses ``held`` there and the median margins there.
    """
    eq = s.equilibrium
    skipped = s.undifferentiable if s.undifferentiable is not None else np.zeros_like(eq)
    k = s.kp_star[eq & ~skipped]  # an undifferentiated equilibrium is never held: in n, not in k's quantiles
    n = int(eq.sum())
    finite = k[np.isfinite(k)]
    out: dict[str, object] = {
        "equilibria": n,
        "undifferentiable": int((eq & skipped).sum()),
        "stable": int(s.stable.sum()),
        "kp_star_median": float(np.median(k)) if len(k) else float("nan"),
        "kp_for_50": float(np.quantile(k, 0.5, method="higher")) if len(k) else float("nan"),
        "kp_for_90": float(np.quantile(k, 0.9, method="higher")) if len(k) else float("nan"),
        "kp_star_unbounded": int(len(k) - len(finite)),
        "held_curve": {"kp": [float(x) for x in kps], "held": [int(x) for x in held_curve(k, np.array(kps))]},
        "kp": s.kp,
    }
    if s.kp is not None:
        out["held"] = int(s.held(s.kp).sum())
        out["force_margin_median"] = float(np.median(s.force_margin_servo[eq])) if n else float("nan")
        out["moment_margin_median"] = float(np.median(s.moment_margin_servo[eq])) if n else float("nan")
    return out


def squeeze_forces(r: np.ndarray, n_in: np.ndarray, mu: float, squeeze: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """S13's squeeze at ``m`` grasps: the inward normals projected onto the internal forces, scaled
    so that the smallest normal component is ``squeeze``.

    Parameters
    ----------
    r : (m, 3, 3) array
        The contact points about the object's centre; ``n_in`` (m, 3, 3) the inward normals.

    Returns
    -------
    lam : (m, 3, 3) array
        The squeeze forces on the object.
    grasped : (m,) bool array
        The squeeze pushes at every contact, inside the friction cones of ``mu``.
    """
    from .statics import friction_ok

    W = np.zeros((len(r), 6, 9))  # S13: the grasp map, lambda -> (force, moment about p)
    for i in range(3):
        W[:, :3, 3 * i : 3 * i + 3] = np.eye(3)
        W[:, 3:, 3 * i : 3 * i + 3] = _skew(r[:, i])
    _, _, Vt = np.linalg.svd(W)
    N = np.swapaxes(Vt[:, 6:, :], 1, 2)  # (m, 9, 3): the internal forces
    u = n_in.reshape(-1, 9)
    lam = (N @ (np.swapaxes(N, 1, 2) @ u[..., None]))[..., 0].reshape(-1, 3, 3)
    push = np.einsum("mix,mix->mi", lam, n_in).min(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = lam * (squeeze / push)[:, None, None]
    return lam, (push > 0) & friction_ok(lam, n_in, mu)


def squeezed_grasps(hand, params: ManipulationParams, options: ModelOptions, p: np.ndarray, R: np.ndarray,
                    squeeze: float) -> tuple[dict, dict, np.ndarray, np.ndarray]:  # fmt: skip
    """S13 at ``n`` poses: the static model there, the output of :func:`fully_actuated_stiffness`
    with ``fully``, ``grasped`` and ``lam`` filled (``kp_star`` NaN), and the grasped poses'
    indices ``(m,)`` with their squeeze forces ``(m, 3, 3)``."""
    from .statics import pose_statics

    n = len(p)
    st = pose_statics(hand, params, options, p, R)
    out = {"fully": st["fully"].copy(), "grasped": np.zeros(n, bool), "kp_star": np.full(n, np.nan),
           "lam": np.full((n, 3, 3), np.nan)}  # fmt: skip
    k = np.flatnonzero(st["fully"])
    if len(k) == 0:
        return st, out, k, np.empty((0, 3, 3))
    lam, grasped = squeeze_forces(st["c"][k] - p[k, None, :], st["n_in"][k], params.mu, squeeze)
    out["lam"][k], out["grasped"][k] = lam, grasped
    return st, out, k[grasped], lam[grasped]


def check_squeeze(squeeze: float) -> float:
    """``squeeze`` of S13, checked: finite and > 0."""
    if not (isinstance(squeeze, int | float) and math.isfinite(squeeze) and squeeze > 0):
        raise ParameterError(f"squeeze = {squeeze!r} is outside the allowed range (0, inf)")
    return float(squeeze)


def fully_actuated_stiffness(
    hand: Hand | HandDesign,
    params: ManipulationParams,
    options: ModelOptions,
    p: np.ndarray,
    R: np.ndarray,
    squeeze: float = 1.0,
) -> dict[str, np.ndarray]:
    """The critical servo stiffness of fully actuated poses (a motor on every joint, no
    springs; docs/model.md "Stability", S13-S14).

    A fully actuated hand holds any internal force, so its ``kp*`` needs one chosen. Here the
    **squeeze**: the inward contact normals projected onto the internal forces (the null
    space of the grasp map, forces and moments about the object centre), scaled so that the
    smallest normal component is ``squeeze`` (S13). With every joint on a servo of stiffness ``kp``
    the reduced Hessian is ``H_r(lambda) + kp J_p^T J_p`` (S14; no spring terms), and ``kp*``
    is :func:`critical_stiffness` of it. ``H_r`` is linear in ``lambda``: ``kp*`` is in units
    of (squeeze force x finger length) per radian, and scales with the squeeze.

    Parameters
    ----------
    p : (n, 3) array
    R : (n, 3, 3) array
    squeeze : float
        The smallest normal force of the squeeze (> 0; ``kp*`` is proportional to it).

    Returns
    -------
    dict
        ``fully`` (n,) bool, the pose is in the fully actuated workspace; ``grasped`` (n,)
        bool, its squeeze pushes at every contact inside the friction cone ``params.mu``;
        ``kp_star`` (n,) (NaN where not grasped); ``lam`` (n, 3, 3) the squeeze forces.
    """

    as_hand(hand).refuse_pads("the stability model")
    squeeze = check_squeeze(squeeze)
    p = np.asarray(p, dtype=float).reshape(-1, 3)
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    n = len(p)
    if n > FA_CHUNK:  # memory stays flat: about 2 kB a pose in flight
        parts = [fully_actuated_stiffness(hand, params, options, p[c : c + FA_CHUNK], R[c : c + FA_CHUNK], squeeze)
                 for c in range(0, n, FA_CHUNK)]  # fmt: skip
        return {key: np.concatenate([part[key] for part in parts]) for key in parts[0]}
    st, out, g, lam_g = squeezed_grasps(hand, params, options, p, R, squeeze)
    if len(g):
        sub = {key: v[g] for key, v in st.items()}
        terms = reduced_hessian(hand, params, options, sub, p[g], lam=lam_g, springs=False)
        Jp = terms["Jp"]
        out["kp_star"][g] = critical_stiffness(terms["H_r"], np.swapaxes(Jp, 1, 2) @ Jp, options.stability_tol)
    return out
