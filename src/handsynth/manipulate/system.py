"""The solver system of quasi-static manipulation (docs/model.md "Manipulation", M1-M3): the
energy's gradient and Hessian along the object twist, Newton's method on the KKT system and the
continuation's predictor, by the compiled linearization or the NumPy reference."""

from __future__ import annotations

import math

import numpy as np

from ..design import ManipulationParams, ModelOptions, ParameterError
from ..hands.actuation import INDEPENDENT, Actuation
from ..model import jacobian as jac
from ..model.kinematics import as_hand, solve_fingers
from ..model.rolling import springs
from ..model.stability import _skew, object_jacobian

DEFAULT_KP = 100.0
"""Servo stiffness (units of ``k2``) when none is given: 100 k2 holds 80-85 % of the paper's
under-actuated poses (the stability issue's held counts)."""
STEP_TOL = 1e-9
"""Newton stops when its step is shorter than this (finger lengths and rad): the error left
is of the order of its square."""
MAX_NEWTON = 12
FD_STEP = 1e-5
"""Twist step of the central differences that give the Newton Hessian."""
_FD_TWISTS = np.vstack([np.zeros(6), FD_STEP * np.eye(6), -FD_STEP * np.eye(6)])
"""The pose and its twelve neighbours of one linearization (the kernel's order)."""
COMPILE_SECONDS = 8
"""About how long the kernel's first compile takes (2-core VM)."""
SOLVER_SLACK = 1e-3
"""How far (rad; cosine for the contact angle) the solver's inverse kinematics reaches past the
limits (``ModelOptions.limit_tol``, ``contact_tol``): only the linearization's neighbours use it."""


def _expm(w: np.ndarray) -> np.ndarray:
    """Rotation matrices ``exp([w]x)`` of rotation vectors ``w`` ``(n, 3)`` (Rodrigues)."""
    th = np.linalg.norm(w, axis=-1)
    small = th < 1e-12
    safe = np.where(small, 1.0, th)
    K = _skew(w / safe[:, None])
    s, c = np.sin(th)[:, None, None], np.cos(th)[:, None, None]
    R = np.eye(3) + s * K + (1 - c) * (K @ K)
    return np.where(small[:, None, None], np.eye(3) + _skew(w), R)


def _expm1(w: np.ndarray) -> np.ndarray:
    """``exp([w]x)`` of one rotation vector ``w`` ``(3,)`` (Rodrigues, in scalars: the rolling
    path's many small turns; the point-contact path keeps :func:`_expm`'s arithmetic)."""
    x, y, z = float(w[0]), float(w[1]), float(w[2])
    th = math.sqrt(x * x + y * y + z * z)
    if th < 1e-12:
        return np.array([[1.0, -z, y], [z, 1.0, -x], [-y, x, 1.0]])
    s, c = math.sin(th), math.cos(th)
    x, y, z = x / th, y / th, z / th
    t = 1.0 - c
    return np.array([[c + t * x * x, t * x * y - s * z, t * x * z + s * y],
                     [t * x * y + s * z, c + t * y * y, t * y * z - s * x],
                     [t * x * z - s * y, t * y * z + s * x, c + t * z * z]])  # fmt: skip


def _log(R: np.ndarray) -> np.ndarray:
    """Rotation vector of one rotation matrix ``(3, 3)``."""
    c = np.clip((np.trace(R) - 1) / 2, -1.0, 1.0)
    th = math.acos(c)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if th < 1e-9:
        return 0.5 * v
    if th > math.pi - 1e-6:  # near pi: from the symmetric part
        M = 0.5 * (R + np.eye(3))
        axis = M[np.argmax(np.diag(M))]
        return th * axis / np.linalg.norm(axis)
    return th / (2 * math.sin(th)) * v


class _System:
    """The hand, its actuation and servos as the energy (M1) and its derivatives."""

    def __init__(self, hand, params: ManipulationParams, options: ModelOptions, kp: float, actuation: Actuation,
                 engine: str = "numpy", rolling: bool = False):  # fmt: skip
        if engine not in ("numpy", "fast"):
            raise ParameterError(f"engine = {engine!r} is not one of: fast, numpy")
        self.engine = engine
        self.h = as_hand(hand)
        self.rolling = rolling and self.h.has_pads
        """Pads roll (M7-M8): the contacts move on the object, ``set_contacts`` between steps."""
        if self.h.has_pads and not rolling:
            self.h.refuse_pads("the manipulation model")
        if self.rolling:
            from ..model.rolling import rolling_surface

            twin = None
            if engine == "fast":  # the shapes' compiled twin; the reference engine asks them in Python
                from ..engines._numba_cache import object_kernels

                twin = object_kernels()
            self.surface = rolling_surface(self.h, twin)  # the object the pads roll on (M7, R1-R4)
            self.pad_frames = [(f.tip_radius, *map(tuple, np.array([f.k, f.w0, f.v0], dtype=float).tolist()))
                               for f in self.h.fingers]  # (r, k, w0, v0) of each finger, in floats  # fmt: skip
        self._own = self.h  # the hand as described: reset_contacts restores it
        self.params, self.options, self.kp = params, options, kp
        # The solver's inverse kinematics: the model's, with the joint limits and the contact
        # angle widened by SOLVER_SLACK, so that the difference neighbours of a pose on a limit
        # still solve (the steps are checked against the real limits afterwards).
        self.solver_options = options.widened(SOLVER_SLACK)
        self.actuation = actuation
        self.B, self.C, self.c0 = actuation.matrices(params, self.h.spring_scales[2])
        self.kdiag, self.rest = springs(self.h, params, options)
        if engine == "fast":
            from ..engines._numba_cache import manipulation_kernels
            from ..engines.packing import _MODES, pack_geometry

            self._mk = manipulation_kernels()
            self._geo = pack_geometry(self.h, self.solver_options)
            self._mode = _MODES[options.theta1_mode]
            self._ct = np.ascontiguousarray(self.h.contact_array)
            self._nt = np.ascontiguousarray(self.h.normal_array)
            if self.h.design is not None:  # the paper's sphere: normals as the engines form them
                self._nt = self._ct / self.h.design.ro
            self._ct0, self._nt0 = self._ct.copy(), self._nt.copy()
            nc = len(self.c0)
            self._K, self._rhs = np.empty((6 + nc, 6 + nc)), np.empty(6 + nc)
            self._q0, self._Jp0, self._scratch = np.empty(9), np.empty((9, 6)), np.empty((13, 6))
            self._Bc, self._Cc = np.ascontiguousarray(self.B), np.ascontiguousarray(self.C.reshape(-1, 9))
            from ..engines._numba_cache import compile_notice

            with compile_notice("the manipulation kernel", COMPILE_SECONDS):  # once; cached after that
                self._linearize(np.zeros(len(self.B)), np.array([0.0, 0.0, 0.5]), np.eye(3), np.zeros(nc))

    def reset_contacts(self) -> None:
        """Put the contacts back where the hand's description has them (a rolling path's start
        at the hand's own grasp), exactly as the system was built."""
        self.h = self._own
        if self.engine == "fast":
            self._ct = self._ct0.copy()
            self._nt = self._nt0.copy()

    @property
    def contact_dirs(self) -> np.ndarray:
        """The contacts' states on the object, object frame, ``(3, 3)``: on the sphere their unit
        directions (M7's ``nu_i``), on another shape the contact points (R1)."""
        return self.surface.states(self.h.contact_array, self.h.normal_array)

    def set_contacts(self, nu: np.ndarray, hand: bool = True) -> None:
        """Move the contacts on the object to the states ``nu`` ``(3, 3)`` (:attr:`contact_dirs`):
        the contacts and their normals, for both engines' linearizations.
        ``hand=False``: the compiled linearization's arrays only (the fast engine's inner loop;
        the reference's ``Hand`` is rebuilt with ``hand=True`` before a step is checked)."""
        from dataclasses import replace

        ct, nt = self.surface.surface(np.asarray(nu, dtype=float))
        if hand or self.engine != "fast":
            self.h = replace(self.h, contacts=tuple(map(tuple, ct)), normals=tuple(map(tuple, nt)))
        if self.engine == "fast":
            self._ct = np.ascontiguousarray(ct)
            self._nt = np.ascontiguousarray(nt)

    def kinematics(self, p: np.ndarray, R: np.ndarray) -> dict[str, np.ndarray]:
        """Inverse kinematics and ``J_p`` (S3) of ``n`` poses; ``ok`` (n,) where every finger
        reaches within its limits (widened by ``SOLVER_SLACK``) and no finger Jacobian is singular."""
        sol = solve_fingers(self.h, self.solver_options, p, R)
        q = sol.q.reshape(len(p), 9)
        Jf = np.nan_to_num(jac.finger_jacobians(self.h, np.nan_to_num(sol.q), sol.b, sol.c, sol.w))
        det = np.linalg.det(Jf)
        regular = np.abs(det) >= self.options.finger_tol
        ok = sol.ok.all(axis=1) & regular.all(axis=1)
        Jf = np.where(ok[:, None, None, None], Jf, np.eye(3))
        Jp = object_jacobian(jac.finger_wrenches(Jf), sol.c - p[:, None, :])
        return {"q": q, "Jp": Jp, "ok": ok, "finger_ok": sol.ok, "regular": regular}

    def gradient(self, q: np.ndarray, Jp: np.ndarray, u: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """``J_p^T (grad_q E + C^T nu)`` (M2) of ``n`` poses, ``(n, 6)``."""
        gq = self.kdiag * (q - self.rest) + self.kp * ((q @ self.B.T - u) @ self.B)
        if len(nu):
            gq = gq + nu @ self.C
        return np.einsum("nkj,nk->nj", Jp, gq)

    def servo_forces(self, q: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The actuator forces ``kp (u - B q)`` (tendon tensions, motor torques), ``(n, m)``."""
        return self.kp * (u - q @ self.B.T)

    def newton(self, u: np.ndarray, p: np.ndarray, R: np.ndarray, nu: np.ndarray):
        """Newton's method on (M2) from ``(p, R, nu)``. Returns ``(p, R, nu, lin, iterations, reason)``:
        ``lin`` the last linearization (``K`` the KKT matrix, ``q`` and ``Jp`` there), ``reason``
        None on convergence."""
        lin = None
        for it in range(1, MAX_NEWTON + 1):
            lin = self._linearize(u, p, R, nu)
            if lin is None:
                return p, R, nu, lin, it, "out of reach"  # the check names the finger
            K, rhs = lin["K"], lin["rhs"]
            try:
                d = np.linalg.solve(K, rhs)
            except np.linalg.LinAlgError:
                return p, R, nu, lin, it, "singular"
            p = p + d[:3]
            R = (_expm1(d[3:6]) if self.rolling else _expm(d[None, 3:6])[0]) @ R
            nu = nu + d[6:]
            if np.abs(d[:6]).max() < STEP_TOL:
                return p, R, nu, lin, it, None
        return p, R, nu, lin, MAX_NEWTON, "no convergence"

    def _linearize(self, u: np.ndarray, p: np.ndarray, R: np.ndarray, nu: np.ndarray) -> dict | None:
        """The Newton/KKT system of (M2) at ``(p, R)``: ``K``, ``rhs``, and ``q``, ``Jp`` there
        (None where a finger fails at the pose or a difference neighbour). One batch of 13
        poses (NumPy), or one kernel call (fast)."""
        nc = len(self.c0)
        if self.engine == "fast":
            ok = self._mk.linearize(self._geo, self._mode, p, R, self._ct, self._nt, u, nu, self._Bc, self._Cc,
                                    self.c0, self.kdiag, self.rest, float(self.kp), FD_STEP, self._K, self._rhs,
                                    self._q0, self._Jp0, self._scratch, not self.h.has_pads)  # fmt: skip
            if not ok:
                return None
            lin = {"K": self._K.copy(), "rhs": self._rhs.copy(), "q": self._q0.copy(), "Jp": self._Jp0.copy()}
            return self._pad_constraints(lin, p, R) if self.rolling and nc else lin
        kin = self.kinematics(p + _FD_TWISTS[:, :3], _expm(_FD_TWISTS[:, 3:]) @ R)
        if not kin["ok"].all():
            return None
        g = self.gradient(kin["q"], kin["Jp"], u, nu)
        H = (g[1:7] - g[7:]).T / (2 * FD_STEP)
        if not self.h.has_pads:
            # Point contacts: the residual J_p^T grad E is the energy's gradient (J_p = dq/dy), so
            # its Jacobian is symmetric at an equilibrium and the symmetric part drops the
            # differences' noise. With pads it is not a gradient (the forces act at the contacts,
            # J_p; the pads' centres move by J_t^-1, _pad_constraints): the symmetric part made
            # Newton linear and a path stop "no convergence" at a place that moved with the step
            # (issue 39 item 11: the padded Model O's spread=0.2 stopped after 67 of 100 steps
            # and 362 of 400; with the quotients as they are it ends both, at 40.0 deg).
            H = 0.5 * (H + H.T)
        A = self.C @ kin["Jp"][0]
        K = np.zeros((6 + nc, 6 + nc))
        K[:6, :6], K[:6, 6:], K[6:, :6] = H, A.T, A
        rhs = -np.concatenate([g[0], kin["q"][0] @ self.C.T - self.c0])
        lin = {"K": K, "rhs": rhs, "q": kin["q"][0], "Jp": kin["Jp"][0]}
        return self._pad_constraints(lin, p, R) if self.rolling and nc else lin

    def _pad_constraints(self, lin: dict, p: np.ndarray, R: np.ndarray) -> dict:
        """With pads and gears: the gears' rows of the KKT matrix as the derivative of their residual
        ``C q(y) - c0`` (M2). Within a solve the contacts are fixed on the object (M8), and the
        inverse kinematics holds each pad's centre ``t_i`` there, so ``dq/dy`` is the pad centres'
        map ``J_t^-1 (v + omega x (t - p))``; ``J_p`` (the forces' map, at the contact points, S3)
        differs from it by the pads' radii. With ``C J_p`` in those rows Newton converged only
        linearly (a factor 0.74 an iteration on the Model O with its couplings and pads of 0.05 L)
        and the paths along a tendon made no step. Point contacts (``t = c``) keep ``C J_p``."""
        # the contacts where the solve has them: the fast engine's arrays (set_contacts(hand=False)
        # leaves the Hand at the step's start), the Hand's own for the reference
        at = (self._ct[None], self._nt[None]) if self.engine == "fast" else None
        sol = solve_fingers(self.h, self.solver_options, p[None], R[None], contacts=at)
        Jt = jac.finger_jacobians(self.h, sol.q, sol.b, sol.tip, sol.w)
        J_ik = object_jacobian(jac.finger_wrenches(Jt), sol.tip - p[None, None, :])[0]
        K = lin["K"].copy()
        K[6:, :6] = self.C @ J_ik  # the rows of C q(y) = c0; its columns (the reactions' force) stay C J_p
        return {**lin, "K": K}

    def predictor(self, lin: dict, du: np.ndarray) -> np.ndarray:
        """The tangent step ``(dy, dnu)`` for a command change ``du`` (M4), from a linearization."""
        K = lin["K"]
        rhs = np.zeros(len(K))
        rhs[:6] = self.kp * (lin["Jp"].T @ (self.B.T @ du))
        return np.linalg.solve(K, rhs)


def _check_actuation(actuation: Actuation | None) -> Actuation:
    if actuation is None:
        return INDEPENDENT
    if not isinstance(actuation, Actuation):
        raise ParameterError(f"actuation = {actuation!r:.60} is not an Actuation")
    return actuation
