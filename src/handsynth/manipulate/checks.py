"""The checks of every step of a path (M3-M4): the static workspace's tests, the held test, and
why a step failed."""

from __future__ import annotations

import numpy as np

from ..design import ManipulationParams
from ..model.kinematics import finger_failure, solve_fingers
from .system import _FD_TWISTS, _expm, _System

BISECTIONS = 24
"""Halvings of a failed step's command change (:func:`_failure_reason`)."""
FOLD_EIG = 0.05
"""Where Newton stops converging and the smallest eigenvalue of the restricted servo Hessian
has fallen below this share of its value a step before, the minimum ends in a fold."""


def _validate(sys: _System, p: np.ndarray, R: np.ndarray, u: np.ndarray,
              contacts: np.ndarray | None = None) -> dict[str, np.ndarray]:  # fmt: skip
    """The static workspace's tests at ``n`` poses (M3-M4), the stop reason of each (``""`` where
    valid) and, for a limit, its ``detail`` (the joint, its angle and its limit, in degrees).

    A rolling system (pads, M7) takes the held test along the rolling motion (M9: the NumPy
    engine by :func:`handsynth.model.rolling.rolling_hessian`'s differences, the fast engine by
    the rolling kernel's closed form, M9a); ``contacts`` ``(n, 3, 3)``: each pose's contact
    directions on the object (a rolling path's steps), instead of the hand's."""
    from ..model.stability import reduced_hessian
    from ..model.statics import pose_statics

    h, params, options = sys.h, sys.params, sys.options
    unit = ManipulationParams(Kr=params.Kr, Tr=params.Tr, k2=1.0, mu=params.mu)
    own = None if contacts is None else sys.surface.surface(contacts)
    st = pose_statics(h, unit, options, p, R, contacts=own)
    n = len(p)
    reason = np.full(n, "", dtype=object)
    f, n_in, tau_a = st["f"], st["n_in"], st["tau_a"]
    with np.errstate(invalid="ignore", divide="ignore"):
        fn = np.einsum("nik,nik->ni", f, n_in)
        ft = np.linalg.norm(f - fn[..., None] * n_in, axis=-1)
        per = np.where(fn > 0, params.mu - ft / fn, -np.inf)
    margin = np.where(np.isnan(per), -np.inf, per).min(axis=1)
    min_eig = np.full(n, np.nan)
    detail = np.full(n, "", dtype=object)
    out = np.flatnonzero(~st["kinematic"])
    if len(out):  # which finger, and which of its conditions: solved again at those poses only
        sub_ct = None if own is None else (own[0][out], own[1][out])
        sol = solve_fingers(h, options, p[out], R[out], contacts=sub_ct)
        for j, (k, fingers_ok) in enumerate(zip(out, sol.ok, strict=True)):
            i = int(np.flatnonzero(~fingers_ok)[0])
            reason[k] = f"limit at finger {i + 1}"
            detail[k] = finger_failure(h, options, sol, j, i)
    for k in np.flatnonzero(st["kinematic"]):  # the first failing test names the reason
        if not st["fully"][k]:
            reason[k] = "singular finger"
        elif np.isnan(tau_a[k]).any():
            reason[k] = "singular (J_a)"
        elif (per[k] < 0).any():
            reason[k] = f"slip at finger {int(np.argmin(per[k])) + 1}"
        elif (tau_a[k, 1::2] <= 0).any():
            reason[k] = f"tendon {int(np.argmin(tau_a[k, 1::2])) + 1} slack"
    k = np.flatnonzero(reason == "")
    if len(k):  # the held test (M3): the restricted servo Hessian positive definite
        if sys.rolling and sys.engine == "fast":  # along the rolling motion, M9a's closed form
            from ..engines.fast_stability import rolling_terms_fast

            terms = rolling_terms_fast(h, unit, sys.solver_options, p[k], R[k],
                                       None if contacts is None else contacts[k])  # fmt: skip
            H = terms["H"]
        elif sys.rolling:  # along the rolling motion (M9)
            from ..model.rolling import rolling_hessian

            # the solver's widened limits, so that a pose on a limit keeps its difference neighbours
            terms = rolling_hessian(h, unit, sys.solver_options, p[k], R[k], tau_a[k], sys.actuation,
                                    contacts=None if contacts is None else contacts[k])  # fmt: skip
            H = terms["H"]
        else:
            terms = reduced_hessian(h, unit, options, {key: v[k] for key, v in st.items()}, p[k])
            H = terms["H_r"]
        BJ = sys.B @ terms["Jp"]  # (m, m_act x 6)
        S = H + sys.kp * np.swapaxes(BJ, 1, 2) @ BJ
        if len(sys.c0):
            _, _, Vt = np.linalg.svd(sys.C @ terms["Jp"])
            Z = np.swapaxes(Vt[:, len(sys.c0) :, :], 1, 2)
            S = np.swapaxes(Z, 1, 2) @ S @ Z
        min_eig[k] = np.linalg.eigvalsh(0.5 * (S + np.swapaxes(S, 1, 2)))[:, 0]
        reason[k[min_eig[k] <= options.stability_tol]] = "unstable"
    return {"reason": reason, "detail": detail, "margin": margin, "min_eigenvalue": min_eig, "tau_a": tau_a,
            "f": f, "q": st["q"]}  # fmt: skip


def _holding_commands(sys: _System, p: np.ndarray, R: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The static checks of ``n`` poses (:func:`_validate`, at zero commands) and the commands that
    hold each one, ``u = B q + a / kp`` (eq. 12: the servos' excursion for the pose's actuation
    forces ``a``), ``(n, m)``: a lattice cell's, a grasp's."""
    v = _validate(sys, p, R, np.zeros(sys.actuation.n_inputs))
    return v, v["q"].reshape(len(p), 9) @ sys.B.T + sys.actuation.forces(v["tau_a"]) / sys.kp


def _failure_reason(sys: _System, p, R, nu, lin, u0: np.ndarray, u1: np.ndarray) -> tuple[str, str]:
    """Why the step from ``u0`` (solved at ``(p, R)``) to ``u1`` failed: bisect the command
    toward ``u1`` (``BISECTIONS`` halvings) to the first pose that Newton does not reach or that
    the static checks refuse (a limit, a slip, a slack tendon, an instability), and name it. A
    check's failure inside the step is named as a finer step would name it: the reason does not
    depend on the step size. Where Newton's failure comes first and the reach test finds nothing,
    and the restricted servo Hessian's smallest eigenvalue has fallen below ``FOLD_EIG`` times
    its value at ``u0``, the minimum ends in a fold: ``unstable``. Returns ``(reason, detail)``
    (:func:`_validate`'s ``detail``: a limit's joint, angle and limit)."""
    lo, hi = 0.0, 1.0
    best = (p, R)
    cur = (p, R, nu, lin)
    checked = ("", "")  # the static checks' reason and detail at hi, where Newton reached it
    for _ in range(BISECTIONS):
        t = 0.5 * (lo + hi)
        pc, Rc, nuc, linc = cur
        du = (u1 - u0) * (t - lo)
        d = sys.predictor(linc, du)
        ut = u0 + (u1 - u0) * t
        p2, R2, nu2, lin2, _, e = sys.newton(ut, pc + d[:3], _expm(d[None, 3:6])[0] @ Rc, nuc + d[6:])
        v = _validate(sys, p2[None], R2[None], ut[None]) if e is None else None
        why = (str(v["reason"][0]), str(v["detail"][0])) if v is not None else ("", "")
        if e is None and not why[0]:
            lo, best, cur = t, (p2, R2), (p2, R2, nu2, lin2)
        else:
            hi, checked = t, why
    if checked[0]:  # the step fails at a pose Newton reaches: what the checks find there
        return checked
    # the first failing pose beyond the last reached one: the predictor's guess at hi
    d = sys.predictor(cur[3], (u1 - u0) * (hi - lo))
    pf, Rf = cur[0] + d[:3], _expm(d[None, 3:6])[0] @ cur[1]
    sol = solve_fingers(sys.h, sys.options, pf + _FD_TWISTS[:, :3], _expm(_FD_TWISTS[:, 3:]) @ Rf)
    bad = np.flatnonzero(~sol.ok.all(axis=0))
    if len(bad):
        i = int(bad[0])
        k = int(np.flatnonzero(~sol.ok[:, i])[0])  # the first of the 13 difference poses it fails at
        return f"limit at finger {i + 1}", finger_failure(sys.h, sys.options, sol, k, i)
    end = _validate(sys, np.array([p, best[0]]), np.array([R, best[1]]), np.array([u0, u0 + (u1 - u0) * lo]))
    e0, e1 = end["min_eigenvalue"]
    if e1 < FOLD_EIG * e0:
        return "unstable", ""
    return "no convergence", ""  # Newton's own failure (a step out of reach, a singular system)
