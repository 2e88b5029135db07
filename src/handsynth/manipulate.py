"""Moving the object: quasi-static manipulation by the actuators and the reachable workspace
(issue 22; docs/model.md "Manipulation", eqs. M1-M6).

The paper's equilibria say where the object *can* be held. Here the hand's actuators are
position servos of stiffness ``kp k2`` (the stability model's S9) on the coordinates
``y = B q`` of :mod:`handsynth.actuation` (tendon excursions, motor angles), commanded to
``u``; gears and fixed joints are the constraints ``C q = c0``. For given commands the
configuration is the minimum of (Odhner & Dollar's energy minimization)

    (M1) ``E(x; u) = sum_i 1/2 k2 s_i (theta_i2 - delta2)^2 + 1/2 k2 Kr s_i s'_i (theta_i3 - delta3)^2
                     + 1/2 kp k2 |B q - u|^2``

on the sticking contacts (S1) and ``C q = c0``. The contacts make ``q`` a function of the object
pose (the inverse kinematics), so the unknowns are the six pose coordinates: the object twist
``y = (dp, domega)`` with ``dq = J_p y`` (S3). The minimum solves

    (M2) ``J_p^T (grad_q E + C^T nu) = 0``, ``C q = c0``,

which is the paper's eq. 10 with the actuator forces ``a = kp k2 (u - B q)`` (tendon
tensions and motor torques) and the gears' reactions ``nu``. Newton's method solves it, with the
Hessian of the Lagrangian by central differences of the gradient along the six twists (one
batch of 13 poses). It is a minimum, and the hand holds it, when the stability model's
reduced Hessian with the servos (S9), restricted to the gears' tangent space ``null(C J_p)``, is
positive definite (M3).

A **path** of commands is followed by continuation (M4): the predictor is the tangent
``[H A^T; A 0] (dy, dnu) = (kp J_p^T B^T du, 0)`` (``A = C J_p``), the corrector Newton's
method. Each step is then checked as the static workspace checks a pose (the reference
statics of :func:`handsynth.statics.pose_statics`): within reach, limits and the contact
angle; nonsingular; every force in its friction cone; every tendon pulling; held (M3). The
path stops at the first step that fails, with that reason.

The **reachable workspace** (M5-M6): from a start grasp, the poses the hand reaches along
valid paths. With six independent inputs and no gear the map from commands to poses is
locally invertible (``B J_p`` nonsingular wherever ``J_a`` is), so every valid pose near a
reached one is reached: the reachable set is the connected part of the valid set (the
under-actuated workspace held at ``kp``) that holds the start, computed on the pose grid's
neighbour graph. A hand with gears or fixed joints has ``6 - n_c`` dimensions of poses and as
many inputs: its reachable set has no volume on the six-dimensional grid and is sampled by
continuation along rays in command space.

Everything is in units of ``k2`` (``k2 = 1``) and of the reference finger length; commands
are angles (rad of tendon excursion or of motor).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from . import jacobian as jac
from .actuation import INDEPENDENT, Actuation
from .design import DEFAULT_OPTIONS, SYMMETRIC_PARAMS, HandDesign, ManipulationParams, ModelOptions, ParameterError
from .hand import Hand
from .kinematics import as_hand, solve_fingers
from .stability import _skew, check_servo_stiffness, object_jacobian

__all__ = ["Grasp", "Trajectory", "Reach", "start_grasp", "follow", "reachable", "parse_path", "reverse_path",
           "DEFAULT_KP", "STEP_TOL"]  # fmt: skip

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
CHUNK = 64
"""Steps continued before they are checked together (batched statics and stability)."""
BISECTIONS = 24
"""Halvings of a failed step's command change (:func:`_failure_reason`)."""
FOLD_EIG = 0.05
"""Where Newton stops converging and the smallest eigenvalue of the restricted servo Hessian
has fallen below this share of its value a step before, the minimum ends in a fold."""
COMPILE_SECONDS = 8
"""About how long the kernel's first compile takes (2-core VM)."""
SOLVER_SLACK = 1e-3
"""How far (rad; cosine for the contact angle) the solver's inverse kinematics reaches past the
limits (``ModelOptions.limit_tol``, ``contact_tol``): only the linearization's neighbours use it."""
MAX_STEP = 0.05
"""Largest command change of one step (rad): longer segments are split."""


def _expm(w: np.ndarray) -> np.ndarray:
    """Rotation matrices ``exp([w]x)`` of rotation vectors ``w`` ``(n, 3)`` (Rodrigues)."""
    th = np.linalg.norm(w, axis=-1)
    small = th < 1e-12
    safe = np.where(small, 1.0, th)
    K = _skew(w / safe[:, None])
    s, c = np.sin(th)[:, None, None], np.cos(th)[:, None, None]
    R = np.eye(3) + s * K + (1 - c) * (K @ K)
    return np.where(small[:, None, None], np.eye(3) + _skew(w), R)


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
                 engine: str = "numpy"):  # fmt: skip
        if engine not in ("numpy", "fast"):
            raise ParameterError(f"engine = {engine!r} is not one of: fast, numpy")
        self.engine = engine
        self.h = as_hand(hand)
        self.params, self.options, self.kp = params, options, kp
        # The solver's inverse kinematics: the model's, with the joint limits and the contact
        # angle widened by SOLVER_SLACK, so that the difference neighbours of a pose on a limit
        # still solve (the steps are checked against the real limits afterwards).
        from dataclasses import replace

        self.solver_options = replace(options, limit_tol=max(options.limit_tol, SOLVER_SLACK),
                                      contact_tol=max(options.contact_tol, SOLVER_SLACK))  # fmt: skip
        self.actuation = actuation
        ks, krs, trs = self.h.spring_scales
        self.B, self.C, self.c0 = actuation.matrices(params, trs)
        self.kdiag = np.zeros(9)
        self.kdiag[1::3], self.kdiag[2::3] = ks, params.Kr * ks * krs
        d2, d3 = options.spring_rest
        self.rest = np.zeros(9)
        self.rest[1::3], self.rest[2::3] = d2, d3
        if engine == "fast":
            from .engines._numba_cache import manipulation_kernels
            from .engines.packing import _MODES, pack_geometry

            self._mk = manipulation_kernels()
            self._geo = pack_geometry(self.h, self.solver_options)
            self._mode = _MODES[options.theta1_mode]
            self._ct = np.ascontiguousarray(self.h.contact_array)
            self._nt = np.ascontiguousarray(self.h.normal_array)
            if self.h.design is not None:  # the paper's sphere: normals as the engines form them
                self._nt = self._ct / self.h.design.ro
            nc = len(self.c0)
            self._K, self._rhs = np.empty((6 + nc, 6 + nc)), np.empty(6 + nc)
            self._q0, self._Jp0, self._scratch = np.empty(9), np.empty((9, 6)), np.empty((13, 6))
            self._Bc, self._Cc = np.ascontiguousarray(self.B), np.ascontiguousarray(self.C.reshape(-1, 9))
            from .engines._numba_cache import compile_notice

            with compile_notice("the manipulation kernel", COMPILE_SECONDS):  # once; cached after that
                self._linearize(np.zeros(len(self.B)), np.array([0.0, 0.0, 0.5]), np.eye(3), np.zeros(nc))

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
            R = _expm(d[None, 3:6])[0] @ R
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
                                    self._q0, self._Jp0, self._scratch)  # fmt: skip
            if not ok:
                return None
            return {"K": self._K.copy(), "rhs": self._rhs.copy(), "q": self._q0.copy(), "Jp": self._Jp0.copy()}
        kin = self.kinematics(p + _FD_TWISTS[:, :3], _expm(_FD_TWISTS[:, 3:]) @ R)
        if not kin["ok"].all():
            return None
        g = self.gradient(kin["q"], kin["Jp"], u, nu)
        H = (g[1:7] - g[7:]).T / (2 * FD_STEP)
        H = 0.5 * (H + H.T)
        A = self.C @ kin["Jp"][0]
        K = np.zeros((6 + nc, 6 + nc))
        K[:6, :6], K[:6, 6:], K[6:, :6] = H, A.T, A
        rhs = -np.concatenate([g[0], kin["q"][0] @ self.C.T - self.c0])
        return {"K": K, "rhs": rhs, "q": kin["q"][0], "Jp": kin["Jp"][0]}

    def predictor(self, lin: dict, du: np.ndarray) -> np.ndarray:
        """The tangent step ``(dy, dnu)`` for a command change ``du`` (M4), from a linearization."""
        K = lin["K"]
        rhs = np.zeros(len(K))
        rhs[:6] = self.kp * (lin["Jp"].T @ (self.B.T @ du))
        return np.linalg.solve(K, rhs)


@dataclass(frozen=True, eq=False)
class Grasp:
    """An equilibrium of the hand: the object pose, the commands that hold it there, the gears'
    reactions. ``u`` is in the order of ``Actuation.names``."""

    p: np.ndarray
    R: np.ndarray
    u: np.ndarray
    nu: np.ndarray


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A followed path: one row per valid step (step 0 the start).

    Attributes
    ----------
    names : tuple of str
        The actuators (columns of ``u`` and ``servo``).
    u : (n, m) array
        Commands.
    p : (n, 3) array
        Object centre.
    R : (n, 3, 3) array
        Object orientation.
    q : (n, 3, 3) array
        Joint angles.
    servo : (n, m) array
        Actuator forces ``kp (u - B q)`` (units of ``k2``).
    tau_a : (n, 6) array
        The static model's actuation at the same poses (eq. 12, units of ``k2``): the tendon
        tensions equal ``servo``'s, and the joint-1 torques give the motors' (eq. 10 at every step).
    f : (n, 3, 3) array
        Fingertip forces (eq. 6).
    margin : (n,) array
        Smallest friction margin ``mu - |f_t| / f_n`` over the fingers.
    min_eigenvalue : (n,) array
        Smallest eigenvalue of the restricted servo Hessian (M3), units of ``k2``.
    iterations : (n,) int array
        Newton iterations of each step.
    reaction : (n, n_c) array
        The gears' and fixed joints' reactions ``nu`` (M2), units of ``k2``.
    stop : str
        ``"end of path"``, or why the next step failed: ``"slip at finger i"``, ``"tendon i
        slack"``, ``"limit at finger i"`` (reach, a joint limit or the contact angle),
        ``"singular finger i"``, ``"singular (J_a)"``, ``"unstable"``, ``"no convergence"``.
    requested : int
        Steps the path asked for.
    """

    names: tuple[str, ...]
    u: np.ndarray
    p: np.ndarray
    R: np.ndarray
    q: np.ndarray
    servo: np.ndarray
    tau_a: np.ndarray
    f: np.ndarray
    margin: np.ndarray
    min_eigenvalue: np.ndarray
    iterations: np.ndarray
    reaction: np.ndarray
    stop: str
    requested: int

    @property
    def steps(self) -> int:
        """Valid steps after the start."""
        return len(self.p) - 1

    @property
    def completed(self) -> bool:
        return self.stop == "end of path"

    @property
    def rotation_vectors(self) -> np.ndarray:
        """Object orientation as rotation vectors from the start's, ``(n, 3)``."""
        return np.array([_log(R @ self.R[0].T) for R in self.R])

    def to_dataframe(self):
        """One row per step: ``step``, the commands ``u_<name>``, ``x, y, z``, ``rx, ry, rz``
        (rotation from the start), ``q_<finger><joint>``, ``force_<name>``, ``margin``,
        ``min_eigenvalue``. Needs pandas."""
        import pandas as pd

        cols: dict[str, np.ndarray] = {"step": np.arange(len(self.p))}
        for k, nm in enumerate(self.names):
            cols[f"u_{nm}"] = self.u[:, k]
        for k, nm in enumerate("xyz"):
            cols[nm] = self.p[:, k]
        rv = self.rotation_vectors
        for k, nm in enumerate(("rx", "ry", "rz")):
            cols[nm] = rv[:, k]
        for i in range(3):
            for j in range(3):
                cols[f"q_{i + 1}{j + 1}"] = self.q[:, i, j]
        for k, nm in enumerate(self.names):
            cols[f"force_{nm}"] = self.servo[:, k]
        cols["margin"], cols["min_eigenvalue"] = self.margin, self.min_eigenvalue
        return pd.DataFrame(cols)

    def summary(self) -> dict[str, object]:
        rv = self.rotation_vectors
        return {
            "steps": self.steps, "requested": self.requested, "stop": self.stop,
            "start": {"p": self.p[0].tolist()}, "end": {"p": self.p[-1].tolist(), "rotation": rv[-1].tolist()},
            "travel": float(np.linalg.norm(np.diff(self.p, axis=0), axis=1).sum()),
            "turn_deg": float(np.degrees(np.linalg.norm(rv[-1]))),
            "min_margin": float(self.margin.min()), "min_eigenvalue": float(self.min_eigenvalue.min()),
        }  # fmt: skip


def _check_actuation(actuation: Actuation | None) -> Actuation:
    if actuation is None:
        return INDEPENDENT
    if not isinstance(actuation, Actuation):
        raise ParameterError(f"actuation = {actuation!r:.60} is not an Actuation")
    return actuation


def _validate(sys: _System, p: np.ndarray, R: np.ndarray, u: np.ndarray) -> dict[str, np.ndarray]:
    """The static workspace's tests at ``n`` poses (M3-M4), and the stop reason of each
    (``""`` where valid)."""
    from .stability import reduced_hessian
    from .statics import pose_statics

    h, params, options = sys.h, sys.params, sys.options
    unit = ManipulationParams(Kr=params.Kr, Tr=params.Tr, k2=1.0, mu=params.mu)
    st = pose_statics(h, unit, options, p, R)
    n = len(p)
    reason = np.full(n, "", dtype=object)
    f, n_in, tau_a = st["f"], st["n_in"], st["tau_a"]
    with np.errstate(invalid="ignore", divide="ignore"):
        fn = np.einsum("nik,nik->ni", f, n_in)
        ft = np.linalg.norm(f - fn[..., None] * n_in, axis=-1)
        per = np.where(fn > 0, params.mu - ft / fn, -np.inf)
    margin = np.where(np.isnan(per), -np.inf, per).min(axis=1)
    min_eig = np.full(n, np.nan)
    out = np.flatnonzero(~st["kinematic"])
    if len(out):  # which finger: solved again at those poses only
        sol = solve_fingers(h, options, p[out], R[out])
        for k, fingers_ok in zip(out, sol.ok, strict=True):
            reason[k] = f"limit at finger {int(np.flatnonzero(~fingers_ok)[0]) + 1}"
    for k in np.flatnonzero(st["kinematic"]):  # the first failing test names the reason
        if not st["fully"][k]:
            reason[k] = "singular finger"
        elif np.isnan(tau_a[k]).any():
            reason[k] = "singular (J_a)"
        elif (per[k] < 0).any():
            reason[k] = f"slip at finger {int(np.argmin(per[k])) + 1}"
        elif (tau_a[k, 1::2] <= 0).any():
            reason[k] = f"tendon {int(np.argmin(tau_a[k, 1::2])) + 1} slack"
    ok = reason == ""
    if ok.any():
        k = np.flatnonzero(ok)
        sub = {key: v[k] for key, v in st.items()}
        terms = reduced_hessian(h, unit, options, sub, p[k])
        BJ = sys.B @ terms["Jp"]  # (m, m_act x 6)
        S = terms["H_r"] + sys.kp * np.swapaxes(BJ, 1, 2) @ BJ
        if len(sys.c0):
            A = sys.C @ terms["Jp"]
            _, _, Vt = np.linalg.svd(A)
            Z = np.swapaxes(Vt[:, A.shape[1] :, :], 1, 2)
            S = np.swapaxes(Z, 1, 2) @ S @ Z
        min_eig[k] = np.linalg.eigvalsh(0.5 * (S + np.swapaxes(S, 1, 2)))[:, 0]
        unstable = min_eig[k] <= options.stability_tol
        reason[k[unstable]] = "unstable"
    return {"reason": reason, "margin": margin, "min_eigenvalue": min_eig, "tau_a": tau_a, "f": f,
            "q": st["q"]}  # fmt: skip


def _pose(start) -> tuple[np.ndarray, np.ndarray]:
    p = np.asarray(start[:3], dtype=float)
    w = np.zeros(3) if len(start) == 3 else np.asarray(start[3:6], dtype=float)
    return p, _expm(w[None])[0]


def start_grasp(
    hand: Hand | HandDesign,
    start: Sequence[float] | str = "auto",
    *,
    params: ManipulationParams = SYMMETRIC_PARAMS,
    options: ModelOptions = DEFAULT_OPTIONS,
    kp: float = DEFAULT_KP,
    actuation: Actuation | None = None,
    grid=None,
    engine: str = "fast",
) -> Grasp:
    """The grasp a path starts from: a held equilibrium and the commands that hold it.

    Parameters
    ----------
    start : "auto" or (x, y, z) or (x, y, z, rx, ry, rz)
        ``auto``: the held under-actuated pose of the grid with the object upright (``R = I``)
        nearest the centroid of those poses (the hand's central grasp); where no upright pose
        is held, the held pose nearest the centroid of the held poses. Otherwise the object
        centre and a rotation vector (rad). A hand with gears or fixed joints is first moved to
        the nearest pose that meets them (M6).
    grid : PoseGrid, optional
        For ``auto`` (default the paper grid).
    engine : {"fast", "numpy"}
        The solver's linearization: the compiled kernel or the NumPy reference.

    Returns
    -------
    Grasp
        Its commands are ``u = B q + a / kp`` with ``a`` the static model's tendon tensions and
        motor torques (eq. 12), so that it is an exact equilibrium of (M1).

    Raises
    ------
    ParameterError
        Where the pose is not an equilibrium the hand holds at ``kp`` (the reason named).
    """
    kp = check_servo_stiffness(kp, name="kp")
    return _grasp(_System(hand, params, options, kp, _check_actuation(actuation), engine), start, grid)


def _grasp(sys: _System, start, grid=None) -> Grasp:
    """:func:`start_grasp` on a built system (``follow`` and ``reachable`` pass theirs)."""
    if isinstance(start, Grasp):
        return start
    act, kp = sys.actuation, sys.kp
    if isinstance(start, str):
        if start != "auto":
            raise ParameterError(f"start = {start!r} is not 'auto' or numbers x,y,z[,rx,ry,rz]")
        candidates = _central_candidates(sys, grid)
    else:
        try:
            vals = [float(x) for x in start]
        except (TypeError, ValueError):
            raise ParameterError(f"start = {start!r:.60} must be 'auto' or 3 or 6 numbers x,y,z[,rx,ry,rz]") from None
        if len(vals) not in (3, 6) or not all(math.isfinite(x) for x in vals):
            raise ParameterError(f"start = {list(start)!r} must be 3 or 6 finite numbers: x,y,z[,rx,ry,rz]")
        candidates = [_pose(vals)]
    why = "no candidate"
    for p, R in candidates:
        if len(sys.c0):
            p, R, why = _project(sys, p, R)
            if why:
                continue
        v = _validate(sys, p[None], R[None], np.zeros(act.n_inputs))
        if v["reason"][0]:
            why = str(v["reason"][0])
            continue
        q = v["q"][0].reshape(9)
        tau_a = v["tau_a"][0]
        forces = np.empty(act.n_inputs)
        forces[:3] = tau_a[1::2]
        for a, m in enumerate(act.motors):
            forces[3 + a] = sum(r * tau_a[2 * i] for i, r in zip(m.fingers, m.ratios, strict=True))
        u = q @ sys.B.T + forces / kp
        # The gears' reactions: (M2) solved for nu, least squares (exact at an equilibrium).
        nu = np.zeros(len(sys.c0))
        if len(sys.c0):
            Jp = sys.kinematics(p[None], R[None])["Jp"][0]
            gq = sys.kdiag * (q - sys.rest) + kp * ((q @ sys.B.T - u) @ sys.B)
            nu = np.linalg.lstsq(Jp.T @ sys.C.T, -Jp.T @ gq, rcond=None)[0]
        p2, R2, nu, _, _, err = sys.newton(u, p, R, nu)
        if err is None and np.linalg.norm(p2 - p) < 1e-6:
            return Grasp(p=p2, R=R2, u=u, nu=nu)
        why = err or "the start does not converge"
    raise ParameterError(f"start = {start!r}: no held equilibrium there at kp = {kp:g} ({why})")


def _central_candidates(sys: _System, grid) -> list[tuple[np.ndarray, np.ndarray]]:
    """Upright held poses of the grid, nearest the centroid of the upright held poses first;
    where none is upright (the Barrett), the grid's held poses, nearest their centroid first."""
    from .grid import PAPER_GRID

    g = grid or PAPER_GRID
    pos = g.positions
    R = np.broadcast_to(np.eye(3), (len(pos), 3, 3))
    v = _validate(sys, pos, R, np.zeros(sys.actuation.n_inputs))
    ok = v["reason"] == ""
    if len(sys.c0):  # a coupled hand: the gears are met later; rank by the static workspace alone
        ok = ok | (v["reason"] == "unstable")
    if ok.any():
        pts = pos[ok]
        centre = pts.mean(axis=0)
        order = np.argsort(np.linalg.norm(pts - centre, axis=1), kind="stable")
        return [(pts[k].copy(), np.eye(3)) for k in order[:50]]
    from .engines import workspace

    res = workspace(sys.h, sys.params, g, sys.options, engine=sys.engine, detail=False)
    idx = res.kinematics.pose_index[res.under]
    if len(sys.c0) == 0:
        idx = idx[res.stability().held(sys.kp)]
    if len(idx) == 0:
        raise ParameterError(f"hand {sys.h.name!r}: no under-actuated pose held at kp = {sys.kp:g} on the grid "
                             "to start from; give --start X,Y,Z[,RX,RY,RZ]")  # fmt: skip
    P, RR = g.positions[idx // g.n_orientations], g.rotations[idx % g.n_orientations]
    order = np.argsort(np.linalg.norm(P - P.mean(axis=0), axis=1), kind="stable")
    return [(P[k].copy(), RR[k].copy()) for k in order[:50]]


def _project(sys: _System, p: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray, str]:
    """The pose nearest ``(p, R)`` (in twist coordinates) that meets the gears and fixed joints:
    Gauss-Newton on ``C q(y) = c0`` with the smallest twist. Returns ``(p, R, "")`` or a reason."""
    for _ in range(30):
        kin = sys.kinematics(p[None], R[None])
        if not kin["ok"][0]:
            return p, R, "out of reach"
        h = kin["q"][0] @ sys.C.T - sys.c0
        if np.abs(h).max() < 1e-12:
            return p, R, ""
        A = sys.C @ kin["Jp"][0]
        d = -np.linalg.lstsq(A, h, rcond=None)[0]
        p = p + d[:3]
        R = _expm(d[None, 3:])[0] @ R
    return p, R, "the gears cannot be met near the start"


def parse_path(text: str, names: Sequence[str], steps: int = 100) -> list[tuple[dict[str, float], int]]:
    """Segments ``"t1=+0.02,t2=-0.01;m1=0.05"`` as ``[({name: change}, steps), ...]``.

    Each segment changes the named commands by the given amounts (rad), linearly in ``steps``
    steps; a segment may end with ``@N`` to give its own step count (``"t1=0.1@500"``).
    """
    if not isinstance(text, str) or not text.strip():
        raise ParameterError("path = '' must name at least one change, e.g. 't1=+0.02,t2=-0.01;m1=0.05'")
    if isinstance(steps, bool) or not isinstance(steps, int) or not 1 <= steps <= 1_000_000:
        raise ParameterError(f"steps = {steps!r} is outside the allowed range [1, 1000000]")
    out = []
    for seg in text.split(";"):
        seg = seg.strip()
        n = steps
        if "@" in seg:
            seg, _, tail = seg.partition("@")
            try:
                n = int(tail)
            except ValueError:
                raise ParameterError(f"path: '@{tail}' must be a step count, e.g. '@200'") from None
            if not 1 <= n <= 1_000_000:
                raise ParameterError(f"path: step count {n} is outside the allowed range [1, 1000000]")
        changes: dict[str, float] = {}
        for item in seg.split(","):
            name, eq, val = item.partition("=")
            name = name.strip()
            if not eq or name not in names:
                raise ParameterError(f"path: {item.strip()!r} must be NAME=CHANGE with NAME one of: {', '.join(names)}")
            try:
                x = float(val)
            except ValueError:
                raise ParameterError(f"path: {item.strip()!r}: {val.strip()!r} is not a number (rad)") from None
            if not math.isfinite(x) or abs(x) > 10:
                raise ParameterError(f"path: {name} = {x!r} is outside the allowed range [-10, 10] (rad)")
            changes[name] = changes.get(name, 0.0) + x
        out.append((changes, n))
    return out


def reverse_path(path: Sequence[tuple[Mapping[str, float], int]]) -> list[tuple[dict[str, float], int]]:
    """The same segments backwards, each undone: following it returns to the start (test)."""
    return [({k: -v for k, v in seg.items()}, n) for seg, n in reversed(path)]


def _commands(path, names: Sequence[str], u0: np.ndarray) -> np.ndarray:
    """The command of every step, ``(n_steps + 1, m)``, start first."""
    rows = [u0]
    cur = u0.copy()
    for seg, n in path:
        du = np.zeros(len(names))
        for k, nm in enumerate(names):
            du[k] = seg.get(nm, 0.0)
        n = max(n, int(math.ceil(np.abs(du).max() / MAX_STEP)))
        for s in range(1, n + 1):
            rows.append(cur + du * (s / n))
        cur = cur + du
    return np.array(rows)


def follow(
    hand: Hand | HandDesign,
    start: Grasp | Sequence[float] | str,
    path: str | Sequence[tuple[Mapping[str, float], int]],
    *,
    params: ManipulationParams = SYMMETRIC_PARAMS,
    options: ModelOptions = DEFAULT_OPTIONS,
    kp: float = DEFAULT_KP,
    actuation: Actuation | None = None,
    steps: int = 100,
    commands: np.ndarray | None = None,
    engine: str = "fast",
) -> Trajectory:
    """Follow a path of actuator commands from a grasp by continuation (M4).

    Parameters
    ----------
    hand : Hand or HandDesign
    start : Grasp or str or sequence of float
        The grasp, or what :func:`start_grasp` takes to find it.
    path : str or list of (dict, int)
        The command changes (:func:`parse_path`); ignored when ``commands`` is given.
    kp : float
        Servo stiffness, units of ``k2`` (> 0).
    actuation : Actuation, optional
        Default the paper's (three tendons, a motor on each joint 1).
    steps : int
        Steps per segment of a string ``path`` without its own ``@N``.
    commands : (n, m) array, optional
        The commands of every step after the start, instead of ``path``.
    engine : {"fast", "numpy"}
        The solver's linearization: the compiled kernel (default) or the NumPy reference;
        the same trajectory to ``STEP_TOL``. The checks of every step are the reference's.

    Returns
    -------
    Trajectory
        The valid steps and why the path ended.
    """
    kp = check_servo_stiffness(kp, name="kp")
    act = _check_actuation(actuation)
    sys = _System(hand, params, options, kp, act, engine)
    grasp = _grasp(sys, start)
    if commands is None:
        if not isinstance(path, str | list | tuple):
            raise ParameterError(f"path = {path!r:.60} must be a string 't1=+0.02;m1=0.05' or a list of (dict, steps)")
        segs = parse_path(path, act.names, steps) if isinstance(path, str) else list(path)
        U = _commands(segs, act.names, grasp.u)
    else:
        C = np.asarray(commands, dtype=float)
        if C.ndim != 2 or C.shape[1] != act.n_inputs or not np.isfinite(C).all():
            raise ParameterError(f"commands: shape {C.shape} must be (steps, {act.n_inputs}) finite numbers, one "
                                 f"column per actuator ({', '.join(act.names)})")  # fmt: skip
        U = np.vstack([grasp.u, C])
    return _continue(sys, grasp, U)


def _continue(sys: _System, grasp: Grasp, U: np.ndarray) -> Trajectory:
    """Continuation (M4) through the commands ``U`` (row 0 the start's), checked in chunks."""
    p, R, nu, lin, _, err = sys.newton(U[0], grasp.p.copy(), grasp.R.copy(), grasp.nu.copy())
    if err is not None:
        raise ParameterError(f"the start is not an equilibrium of its commands ({err})")
    ps, Rs, its, nus = [p], [R], [0], [nu]
    rows: dict[str, list] = {"reason": [], "margin": [], "min_eigenvalue": [], "tau_a": [], "f": [], "q": []}
    checked, first_bad, newton_fail = 0, None, None

    def check() -> None:
        nonlocal checked, first_bad
        v = _validate(sys, np.array(ps[checked:]), np.array(Rs[checked:]), U[checked : len(ps)])
        for key in rows:
            rows[key].extend(list(v[key]))
        bad = np.flatnonzero(v["reason"] != "")
        if len(bad):
            first_bad = checked + int(bad[0])
        checked = len(ps)

    for k in range(1, len(U)):
        d = sys.predictor(lin, U[k] - U[k - 1])
        p_pred, R_pred = p + d[:3], _expm(d[None, 3:6])[0] @ R
        p2, R2, nu2, lin2, it, err = sys.newton(U[k], p_pred, R_pred, nu + d[6:])
        if err is not None:
            newton_fail = _failure_reason(sys, p, R, nu, lin, U[k - 1], U[k])
            break
        p, R, nu, lin = p2, R2, nu2, lin2
        ps.append(p)
        Rs.append(R)
        its.append(it)
        nus.append(nu)
        if len(ps) - checked >= CHUNK:
            check()
            if first_bad is not None:
                break
    if first_bad is None and checked < len(ps):
        check()
    if first_bad == 0:
        raise ParameterError(f"the start is not a grasp the hand holds ({rows['reason'][0]})")
    n = len(ps) if first_bad is None else first_bad
    stop = rows["reason"][first_bad] if first_bad is not None else newton_fail or "end of path"
    q = np.array(rows["q"][:n]).reshape(n, 9)
    uu = U[:n]
    return Trajectory(
        names=sys.actuation.names, u=uu, p=np.array(ps[:n]), R=np.array(Rs[:n]), q=q.reshape(n, 3, 3),
        servo=sys.servo_forces(q, uu), tau_a=np.array(rows["tau_a"][:n]), f=np.array(rows["f"][:n]),
        margin=np.array(rows["margin"][:n]), min_eigenvalue=np.array(rows["min_eigenvalue"][:n]),
        iterations=np.array(its[:n]), reaction=np.array(nus[:n]).reshape(n, -1), stop=str(stop),
        requested=len(U) - 1,
    )  # fmt: skip


def _failure_reason(sys: _System, p, R, nu, lin, u0: np.ndarray, u1: np.ndarray) -> str:
    """Why the step from ``u0`` (solved at ``(p, R)``) to ``u1`` failed: bisect the command
    toward ``u1`` (``BISECTIONS`` halvings) to the last pose Newton reaches, and name what the
    static checks find there (a limit, a slip, a slack tendon, an instability). Where they find
    nothing and the restricted servo Hessian's smallest eigenvalue has fallen below
    ``FOLD_EIG`` times its value at ``u0``, the minimum ends in a fold: ``unstable``."""
    lo, hi = 0.0, 1.0
    best = (p, R)
    cur = (p, R, nu, lin)
    for _ in range(BISECTIONS):
        t = 0.5 * (lo + hi)
        pc, Rc, nuc, linc = cur
        du = (u1 - u0) * (t - lo)
        d = sys.predictor(linc, du)
        p2, R2, nu2, lin2, _, e = sys.newton(u0 + (u1 - u0) * t, pc + d[:3], _expm(d[None, 3:6])[0] @ Rc, nuc + d[6:])
        if e is None:
            lo, best, cur = t, (p2, R2), (p2, R2, nu2, lin2)
        else:
            hi = t
    u_end = u0 + (u1 - u0) * hi
    # the first failing pose beyond the last reached one: the predictor's guess at hi
    d = sys.predictor(cur[3], (u1 - u0) * (hi - lo))
    pf, Rf = cur[0] + d[:3], _expm(d[None, 3:6])[0] @ cur[1]
    sol = solve_fingers(sys.h, sys.options, pf + _FD_TWISTS[:, :3], _expm(_FD_TWISTS[:, 3:]) @ Rf)
    bad = np.flatnonzero(~sol.ok.all(axis=0))
    if len(bad):
        return f"limit at finger {int(bad[0]) + 1}"
    end = _validate(sys, np.array([p, best[0]]), np.array([R, best[1]]), np.array([u0, u_end]))
    why = str(end["reason"][1])
    if why:
        return why
    e0, e1 = end["min_eigenvalue"]
    if e1 < FOLD_EIG * e0:
        return "unstable"
    return "no convergence"  # Newton's own failure (a step out of reach, a singular system)


# -- the reachable workspace ---------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Reach:
    """The reachable workspace from a grasp (M5-M6).

    Attributes
    ----------
    method : {"grid", "continuation"}
        ``grid``: the connected part of the grid's valid poses that holds the start (six
        independent inputs); ``continuation``: samples of the reachable manifold (gears).
    start : Grasp
    p, R : (n, 3) array, (n, 3, 3) array
        The reached poses (grid poses, or the continuation's samples).
    grid_cells : (k,) int array
        Grid poses reached (``grid``), or the nearest grid pose of each sample (``continuation``).
    valid : int
        Grid poses the hand holds at ``kp`` (``grid``; the static under-actuated workspace held).
    under_actuated, stable : int
        The static under-actuated workspace and its poses stable under force control, on the grid.
    rays : list of Trajectory
        The continuation runs (for ``grid``: the check; for ``continuation``: the samples).
    agreement : float or None
        ``grid``: of the rays' steps whose nearest grid pose is valid, the share whose nearest
        grid pose is in the reached set (the check of M5: 1 where the graph connects what the
        continuation connects).
    off_grid : float or None
        ``grid``: the share of the rays' steps whose nearest grid pose is not valid (they run
        along the valid set's boundary, between grid poses).
    """

    method: str
    start: Grasp
    p: np.ndarray
    R: np.ndarray
    grid_cells: np.ndarray
    valid: int
    under_actuated: int
    stable: int
    rays: list = field(default_factory=list)
    agreement: float | None = None
    off_grid: float | None = None

    @property
    def n(self) -> int:
        return len(self.p)

    def ranges(self) -> dict[str, tuple[float, float]]:
        """Ranges of ``x, y, z`` (finger lengths), ``tilt`` (deg, of the object's ``z`` axis from
        the palm normal) and ``spin`` (deg, about its ``z`` axis; :func:`spin_angle`)."""
        if self.n == 0:
            return {}
        tilt = np.degrees(np.arccos(np.clip(self.R[:, 2, 2], -1, 1)))
        spin = np.degrees(spin_angle(self.R))
        out = {nm: (float(self.p[:, k].min()), float(self.p[:, k].max())) for k, nm in enumerate("xyz")}
        out["tilt"] = (float(tilt.min()), float(tilt.max()))
        out["spin"] = (float(spin.min()), float(spin.max()))
        return out

    def summary(self) -> dict[str, object]:
        return {
            "method": self.method, "reached": self.n, "grid_cells": int(len(np.unique(self.grid_cells))),
            "valid": self.valid, "under_actuated": self.under_actuated, "stable": self.stable,
            "ranges": self.ranges(), "agreement": self.agreement, "off_grid": self.off_grid, "rays": len(self.rays),
            "ray_stops": _count([t.stop for t in self.rays]), "start": self.start.p.tolist(),
        }  # fmt: skip


def _count(items) -> dict[str, int]:
    out: dict[str, int] = {}
    for x in items:
        out[x] = out.get(x, 0) + 1
    return dict(sorted(out.items(), key=lambda kv: -kv[1]))


def spin_angle(R: np.ndarray) -> np.ndarray:
    """The spin ``psi`` of ``R = T(theta, phi) Rz(psi)`` (the grid's parametrization, grid.py):
    ``T`` takes ``z`` to ``R z`` about a horizontal axis, so ``Rz(psi) = T^T R``. ``(n,)`` rad."""
    k = R[:, :, 2]
    theta = np.arccos(np.clip(k[:, 2], -1, 1))
    phi = np.arctan2(k[:, 1], k[:, 0])
    from .grid import rotation_tilt

    T = rotation_tilt(theta, phi)
    Rz = np.swapaxes(T, 1, 2) @ R
    return np.arctan2(Rz[:, 1, 0], Rz[:, 0, 0])


def neighbour_graph(grid, valid: np.ndarray):
    """The grid's neighbour graph on its ``valid`` poses (M5), as a scipy sparse matrix.

    Two poses are neighbours when they share the orientation and their positions lie within
    ``2.1 step`` (the ring points of a layer are about ``2 step`` apart along the ring, ``step``
    across rings and layers), or share the position and their orientations differ by at most
    1.1 times the grid's largest orientation spacing (tilt rings, azimuths, spins).
    """
    from scipy.sparse import coo_matrix
    from scipy.spatial import cKDTree

    pos, rot = grid.positions, grid.rotations
    n_o = grid.n_orientations
    V = valid.reshape(len(pos), n_o)
    pairs = cKDTree(pos).query_pairs(2.1 * grid.step, output_type="ndarray")
    cos = (np.einsum("aij,bij->ab", rot, rot) - 1) / 2
    ang = np.arccos(np.clip(cos, -1, 1))
    spacing = max(grid.max_tilt / max(grid.n_tilt, 1), 2 * grid.max_spin / max(grid.n_spin - 1, 1))
    oa, ob = np.nonzero(np.triu(ang <= 1.1 * spacing + 1e-9, k=1))
    rows, cols = [], []
    if len(pairs):
        both = V[pairs[:, 0]] & V[pairs[:, 1]]  # (pairs, n_o)
        e, o = np.nonzero(both)
        rows.append(pairs[e, 0] * n_o + o)
        cols.append(pairs[e, 1] * n_o + o)
    if len(oa):
        both = V[:, oa] & V[:, ob]
        a, e = np.nonzero(both)
        rows.append(a * n_o + oa[e])
        cols.append(a * n_o + ob[e])
    r = np.concatenate(rows) if rows else np.empty(0, int)
    c = np.concatenate(cols) if cols else np.empty(0, int)
    n = grid.n_poses
    return coo_matrix((np.ones(len(r), bool), (r, c)), shape=(n, n)).tocsr()


def _nearest_cells(grid, p: np.ndarray, R: np.ndarray) -> np.ndarray:
    """The grid pose nearest each pose: the nearest position and the nearest orientation."""
    from scipy.spatial import cKDTree

    _, a = cKDTree(grid.positions).query(p)
    rot = grid.rotations
    cos = (np.einsum("nij,bij->nb", R, rot) - 1) / 2
    b = np.argmax(cos, axis=1)
    return a * grid.n_orientations + b


def _rays(sys: _System, grasp: Grasp, n_rays: int, length: float, step: float, seed: int, progress=None,
          generations: int = 1):  # fmt: skip
    """Continuation runs along ``n_rays`` directions of the command space (the ``2 m`` axes
    first, then random unit directions), each ``length`` rad long in steps of ``step``. Each
    further generation starts ``n_rays`` runs in random directions from steps the previous one
    reached (drawn at random), so that the samples spread over the reachable set rather than
    along a star of lines through the start."""
    m = sys.actuation.n_inputs
    rng = np.random.default_rng(seed)
    dirs = [s * e for e in np.eye(m) for s in (1.0, -1.0)]
    while len(dirs) < n_rays:
        v = rng.normal(size=m)
        dirs.append(v / np.linalg.norm(v))
    jobs = [(grasp, d) for d in dirs[:n_rays]]
    n_steps = max(1, int(round(length / step)))
    out: list[Trajectory] = []
    total = n_rays * generations
    for gen in range(generations):
        done = []
        for start, d in jobs:
            U = start.u + np.outer(np.arange(n_steps + 1) * step, d)
            done.append(_continue(sys, start, U))
            if progress is not None:
                progress(len(out) + len(done), total)
        out += done
        pool = [(t, k) for t in done for k in range(1, len(t.p))]
        if gen + 1 == generations or not pool:
            break
        jobs = []
        for _ in range(n_rays):
            t, k = pool[int(rng.integers(len(pool)))]
            v = rng.normal(size=m)
            jobs.append((Grasp(p=t.p[k], R=t.R[k], u=t.u[k], nu=t.reaction[k]), v / np.linalg.norm(v)))
    return out


def reachable(
    hand: Hand | HandDesign,
    start: Grasp | Sequence[float] | str = "auto",
    *,
    params: ManipulationParams = SYMMETRIC_PARAMS,
    options: ModelOptions = DEFAULT_OPTIONS,
    kp: float = DEFAULT_KP,
    actuation: Actuation | None = None,
    grid=None,
    rays: int | None = None,
    ray_length: float = 1.0,
    ray_step: float = 0.01,
    generations: int | None = None,
    engine: str = "fast",
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> Reach:
    """The reachable workspace from a start grasp (M5-M6).

    Parameters
    ----------
    grid : PoseGrid, optional
        Default the paper grid.
    rays : int, optional
        Continuation runs: the check of a six-input hand (default 12, its axes), the samples of
        a geared hand (default 64).
    ray_length, ray_step : float
        Each ray's command excursion and step (rad).
    generations : int, optional
        Rounds of runs: each round after the first starts ``rays`` runs from random steps the
        last one reached (default 1 for a six-input hand, whose runs only check the grid; 3 for
        a coupled one, whose runs are the samples).
    engine : {"fast", "numpy"}
        The static workspace's and the solver's engine.

    Returns
    -------
    Reach
    """
    from scipy.sparse.csgraph import connected_components

    from .engines import workspace
    from .grid import PAPER_GRID

    kp = check_servo_stiffness(kp, name="kp")
    act = _check_actuation(actuation)
    for name, v, lo, hi in (("ray_length", ray_length, 0.0, 10.0), ("ray_step", ray_step, 1e-5, 1.0)):
        if isinstance(v, bool) or not isinstance(v, int | float) or not (lo < v <= hi):
            raise ParameterError(f"{name} = {v!r} is outside the allowed range ({lo:g}, {hi:g}] (rad)")
    g = grid or PAPER_GRID
    sys = _System(hand, params, options, kp, act, engine)
    grasp = _grasp(sys, start, g)
    res = workspace(sys.h, params, g, options, engine=engine, detail=False)
    stab = res.stability()
    ua_idx = res.kinematics.pose_index[res.under]
    n_rays = rays if rays is not None else (2 * act.n_inputs if act.n_constraints == 0 else 64)
    if isinstance(n_rays, bool) or not isinstance(n_rays, int) or not 0 <= n_rays <= 10_000:
        raise ParameterError(f"rays = {n_rays!r} is outside the allowed range [0, 10000]")
    gens = generations if generations is not None else (1 if act.n_constraints == 0 else 3)
    if isinstance(gens, bool) or not isinstance(gens, int) or not 1 <= gens <= 100:
        raise ParameterError(f"generations = {gens!r} is outside the allowed range [1, 100]")
    traj = _rays(sys, grasp, n_rays, ray_length, ray_step, seed, progress, gens)
    common = {"start": grasp, "under_actuated": int(res.under_actuated), "stable": int(stab.stable.sum())}
    if act.n_constraints == 0:
        valid = np.zeros(g.n_poses, bool)
        valid[ua_idx[stab.held(kp)]] = True
        A = neighbour_graph(g, valid)
        _, labels = connected_components(A, directed=False)
        start_cell = _nearest_cells(g, grasp.p[None], grasp.R[None])[0]
        if not valid[start_cell]:  # the start is between grid poses: its nearest valid neighbour
            near = np.flatnonzero(valid)
            pos = g.positions[near // g.n_orientations]
            start_cell = near[np.argmin(np.linalg.norm(pos - grasp.p, axis=1))]
        cells = np.flatnonzero(valid & (labels == labels[start_cell]))
        P, RR = g.positions[cells // g.n_orientations], g.rotations[cells % g.n_orientations]
        agreement, off_grid = None, None
        samples = [t for t in traj if t.steps > 0]
        if samples:
            sp = np.concatenate([t.p[1:] for t in samples])
            sR = np.concatenate([t.R[1:] for t in samples])
            near = _nearest_cells(g, sp, sR)
            on_valid = valid[near]
            off_grid = float(1.0 - on_valid.mean())
            agreement = float(np.isin(near[on_valid], cells).mean()) if on_valid.any() else None
        return Reach(method="grid", p=P, R=RR, grid_cells=cells, valid=int(valid.sum()), rays=traj,
                     agreement=agreement, off_grid=off_grid, **common)  # fmt: skip
    P = np.concatenate([t.p for t in traj]) if traj else grasp.p[None]
    RR = np.concatenate([t.R for t in traj]) if traj else grasp.R[None]
    cells = _nearest_cells(g, P, RR)
    return Reach(method="continuation", p=P, R=RR, grid_cells=cells, valid=int(stab.held(kp).sum()), rays=traj,
                 **common)  # fmt: skip
