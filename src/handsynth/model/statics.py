"""Static equilibrium of the under-actuated hand (paper §3.2, §4; eqs. 7-13).

Joint 1 of every finger has its own motor; joints 2 and 3 share one tendon and carry
torsion springs. The joint torques are::

    tau_i1 = aτ_i1
    tau_i2 = aτ_i2      - k2      (theta_i2 - delta_2)
    tau_i3 = Tr aτ_i2   - k2 Kr   (theta_i3 - delta_3)

With no external wrench, ``J^T tau = 0`` becomes ``J_a^T aτ = k2 J^T K (q - delta)``
(eqs. 10-12, signs as in ``docs/model.md``: the spring resists flexion, the tendon pulls
to close). The right side is linear in ``Kr``: ``aτ = u + Kr v``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..design import HandDesign, ManipulationParams, ModelOptions
from ..hands.hand import Hand
from . import jacobian as jac
from .kinematics import as_hand, solve_fingers

__all__ = [
    "spring_rhs",
    "solve_actuation",
    "joint_torques",
    "fingertip_forces",
    "under_actuated_statics",
    "pose_statics",
    "friction_ok",
    "tendon_ok",
]


def spring_rhs(
    JT: np.ndarray,
    q: np.ndarray,
    k2: float,
    options: ModelOptions,
    k2_scale: np.ndarray | float = 1.0,
    kr_scale: np.ndarray | float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """The two parts of ``k2 J^T K (q - delta)``: ``rhs = rhs_u + Kr rhs_v``.

    Parameters
    ----------
    JT : (n, 6, 9) array
        System Jacobian transposed.
    q : (n, 3, 3) array
        Joint angles (pose, finger, joint).
    k2_scale, kr_scale : (3,) arrays or float
        Per-finger multipliers of ``k2`` and ``Kr`` (``Finger.k2_scale``, ``kr_scale``).

    Returns
    -------
    rhs_u, rhs_v : (n, 6) arrays
        Proximal-spring and distal-spring parts.
    """
    d2, d3 = options.spring_rest
    s_u = np.broadcast_to(k2_scale, (3,))
    s_v = s_u * np.broadcast_to(kr_scale, (3,))
    rhs_u = k2 * np.einsum("nki,ni->nk", JT[:, :, 1::3], (q[:, :, 1] - d2) * s_u)
    rhs_v = k2 * np.einsum("nki,ni->nk", JT[:, :, 2::3], (q[:, :, 2] - d3) * s_v)
    return rhs_u, rhs_v


def solve_actuation(JaT: np.ndarray, rhs: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Solve ``J_a^T aτ = rhs`` pose by pose (eq. 12).

    Parameters
    ----------
    JaT : (n, 6, 6) array
    rhs : (n, 6) or (n, 6, m) array
    tol : float
        Poses with ``|det J_a| < tol`` are singular.

    Returns
    -------
    tau_a : (n, 6) or (n, 6, m) array
        NaN on singular poses.
    det_Ja : (n,) array
    """
    det = np.linalg.det(JaT) if len(JaT) else np.empty(0)
    good = np.abs(det) >= tol
    tau = np.full(rhs.shape, np.nan)
    if good.any():
        b = rhs[good]
        vec = b.ndim == 2
        sol = np.linalg.solve(JaT[good], b[..., None] if vec else b)
        tau[good] = sol[..., 0] if vec else sol
    return tau, det


def joint_torques(
    tau_a: np.ndarray,
    q: np.ndarray,
    params: ManipulationParams,
    options: ModelOptions,
    scales: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """All nine joint torques from the six actuation torques (eq. 8).

    Parameters
    ----------
    tau_a : (n, 6) array
        ``(aτ_11, aτ_12, aτ_21, aτ_22, aτ_31, aτ_32)``.
    q : (n, 3, 3) array
    scales : three (3,) arrays, optional
        Per-finger ``(k2_scale, kr_scale, tr_scale)`` (``Hand.spring_scales``); default ones.

    Returns
    -------
    (n, 3, 3) array
        ``tau[n, i, j]``.
    """
    d2, d3 = options.spring_rest
    ta = tau_a.reshape(-1, 3, 2)
    tau = np.empty(q.shape)
    tau[:, :, 0] = ta[:, :, 0]
    ks, krs, trs = scales if scales is not None else (np.ones(3), np.ones(3), np.ones(3))
    tau[:, :, 1] = ta[:, :, 1] - params.k2 * ks * (q[:, :, 1] - d2)
    tau[:, :, 2] = params.Tr * trs * ta[:, :, 1] - params.k2 * params.Kr * ks * krs * (q[:, :, 2] - d3)
    return tau


def fingertip_forces(G: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Fingertip forces on the object ``f_i = sum_j tau_ij g_ij`` (eqs. 6 and 13).

    Parameters
    ----------
    G : (n, 3, 3, 3) array
        ``G[n, i, :, j] = g_ij``.
    tau : (n, 3, 3) array
        Joint torques.

    Returns
    -------
    (n, 3, 3) array
        ``f[n, i]``, palm frame.
    """
    return np.einsum("nikj,nij->nik", G, tau)


def friction_ok(f: np.ndarray, n_in: np.ndarray, mu: float) -> np.ndarray:
    """Every fingertip force lies in its friction cone about the inward normal (eq. 7).

    The force must push (``n_i . f_i > 0``) and ``|f_i - (n_i . f_i) n_i| <= mu n_i . f_i``.

    Parameters
    ----------
    f : (n, 3, 3) array
        Fingertip forces.
    n_in : (n, 3, 3) array
        Inward unit normals at the contacts (the paper's sphere: ``(p - c_i) / ro``).
    mu : float

    Returns
    -------
    (n,) bool array
    """
    fn = np.einsum("nik,nik->ni", f, n_in)
    ft = np.linalg.norm(f - fn[..., None] * n_in, axis=-1)
    return ((fn > 0.0) & (ft <= mu * fn)).all(axis=1)


def tendon_ok(tau_a: np.ndarray) -> np.ndarray:
    """Every tendon pulls: ``aτ_i2 > 0`` (§3.2 condition c).

    Parameters
    ----------
    tau_a : (n, 6) array

    Returns
    -------
    (n,) bool array
    """
    return (tau_a[:, 1::2] > 0.0).all(axis=1)


def under_actuated_statics(
    params: ManipulationParams,
    options: ModelOptions,
    JT: np.ndarray,
    G: np.ndarray,
    q: np.ndarray,
    n_in: np.ndarray,
    scales: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> dict[str, np.ndarray]:
    """Under-actuated test of fully actuated poses (§3.2 conditions a-c), with its statics.

    The tests run with the normalized stiffness ``k2 = 1``: forces and torques are linear
    in ``k2`` (eq. 13), so the workspace does not depend on it, and an extreme ``k2``
    cannot change a decision through overflow or underflow. The torques and forces
    returned are scaled by the real ``k2``. The one statics chain of the reference: the
    engine and :func:`pose_statics` both call it.

    Returns
    -------
    dict
        ``ok`` (n,), ``tau_a`` (n, 6) (eq. 12; NaN where ``J_a`` is singular), ``det_Ja``
        (n,), ``tau`` (n, 3, 3) joint torques (eq. 8) and ``f`` (n, 3, 3) fingertip forces
        (eq. 6), NaN where ``J_a`` is singular.
    """
    unit = replace(params, k2=1.0)
    ks, krs, trs = scales  # per-finger multipliers (Finger.k2_scale, kr_scale, tr_scale)
    JaT = jac.actuation_jacobian_T(JT, params.Tr * trs)
    rhs_u, rhs_v = spring_rhs(JT, q, 1.0, options, ks, krs)
    tau_a, det = solve_actuation(JaT, rhs_u + params.Kr * rhs_v, options.ja_tol)
    solved = ~np.isnan(tau_a).any(axis=1)
    ok = solved.copy()
    tau = np.full((len(q), 3, 3), np.nan)
    f = np.full((len(q), 3, 3), np.nan)
    if solved.any():
        s = np.flatnonzero(solved)
        tau[s] = joint_torques(tau_a[s], q[s], unit, options, scales)
        f[s] = fingertip_forces(G[s], tau[s])
        ok[s] = friction_ok(f[s], n_in[s], params.mu) & tendon_ok(tau_a[s])
    k2 = params.k2
    return {"ok": ok, "tau_a": k2 * tau_a, "det_Ja": det, "tau": k2 * tau, "f": k2 * f}


def pose_statics(
    hand: Hand | HandDesign,
    params: ManipulationParams,
    options: ModelOptions,
    p: np.ndarray,
    R: np.ndarray,
    contacts: tuple[np.ndarray, np.ndarray] | None = None,
) -> dict[str, np.ndarray]:
    """The model's statics at given object poses (model units; torques with ``params.k2``).

    Parameters
    ----------
    p : (n, 3) array
    R : (n, 3, 3) array
    contacts : ((n, 3, 3), (n, 3, 3)) arrays, optional
        Each pose's own contacts and normals in the object frame (rolling pads whose contacts
        have moved, docs/model.md M8), instead of the hand's.

    Returns
    -------
    dict of arrays, each with the poses first: ``q`` (n, 3, 3), ``c`` (n, 3, 3) the contacts,
    ``t`` (n, 3, 3) the distal links' ends (the pads' centres, P1; ``c`` without pads), ``b``,
    ``G`` (n, 3, 3, 3) the force parts ``g_ij`` (eq. 5), ``tau_a`` (n, 6) (eq. 12; NaN where
    ``J_a`` or a ``J_fi`` is singular), ``tau`` (n, 3, 3) (eq. 8), ``f`` (n, 3, 3) (eq. 6),
    ``n_in`` (n, 3, 3) inward normals, and the flags ``kinematic``, ``fully``, ``under`` (n,)
    and ``margin`` (n,).
    """
    h = as_hand(hand)
    sol = solve_fingers(h, options, p, R, contacts=contacts)
    n = len(p)
    kin = sol.kinematic
    q = np.where(kin[:, None, None], sol.q, np.nan)
    out = {
        "q": q, "c": sol.c, "t": sol.tip, "b": sol.b, "n_in": -sol.normal, "kinematic": kin,
        "G": np.full((n, 3, 3, 3), np.nan), "tau_a": np.full((n, 6), np.nan), "tau": np.full((n, 3, 3), np.nan),
        "f": np.full((n, 3, 3), np.nan), "fully": np.zeros(n, bool), "under": np.zeros(n, bool),
        "margin": np.full(n, -np.inf),
    }  # fmt: skip
    k = np.flatnonzero(kin)
    if len(k) == 0:
        return out
    Jf = jac.finger_jacobians(h, sol.q[k], sol.b[k], sol.c[k], sol.w[k])
    fully = (np.abs(np.linalg.det(Jf)) >= options.finger_tol).all(axis=1)
    out["fully"][k] = fully
    k = k[fully]
    if len(k) == 0:
        return out
    G = jac.finger_wrenches(Jf[fully])
    JT = jac.system_jacobian_T(G, sol.c[k])
    n_in = -sol.normal[k]
    st = under_actuated_statics(params, options, JT, G, sol.q[k], n_in, h.spring_scales)  # the engines' chain
    f = st["f"]
    fn = np.einsum("nik,nik->ni", f, n_in)
    ft = np.linalg.norm(f - fn[..., None] * n_in, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        margin = np.where(fn > 0, params.mu - ft / fn, -np.inf).min(axis=1)
    solved = ~np.isnan(st["tau_a"]).any(axis=1)
    out["G"][k], out["tau_a"][k], out["tau"][k], out["f"][k] = G, st["tau_a"], st["tau"], f
    out["under"][k] = st["ok"]
    out["margin"][k] = np.where(solved, margin, -np.inf)
    return out
