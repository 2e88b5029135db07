"""Paths: following actuator commands from a grasp (M4): the grasp, the path's commands, the
continuation and its trajectory."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..design import DEFAULT_OPTIONS, SYMMETRIC_PARAMS, HandDesign, ManipulationParams, ModelOptions, ParameterError
from ..expr import parse_number
from ..hands.actuation import Actuation
from ..hands.hand import Hand
from ..model.stability import check_servo_stiffness
from .checks import _failure_reason, _holding_commands, _validate
from .system import DEFAULT_KP, _check_actuation, _expm, _expm1, _log, _System

CHUNK = 64
"""Steps continued before they are checked together (batched statics and stability)."""
MAX_STEP = 0.05
"""Largest command change of one step (rad): longer segments are split."""
START_BOUND = 100.0
"""Largest ``|x|`` of a start's numbers (finger lengths for the centre, rad for the rotation
vector): a hand reaches no farther than its fingers, and 1e308 overflowed into warnings."""


class NoHeldStartError(ParameterError):
    """No held equilibrium to start from (the start pose is not held, or no upright pose of the
    grid is): the hand reaches nothing from there."""


@dataclass(frozen=True, eq=False)
class Grasp:
    """An equilibrium of the hand: the object pose, the commands that hold it there, the gears'
    reactions. ``u`` is in the order of ``Actuation.names``. ``contacts`` ``(3, 3)``: with rolling
    pads, the contacts' directions on the object (object frame) where the grasp holds it, None
    for the hand's own (a pose alone does not fix a rolling hand's state, M8)."""

    p: np.ndarray
    R: np.ndarray
    u: np.ndarray
    nu: np.ndarray
    contacts: np.ndarray | None = None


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
        ``"singular finger i"``, ``"singular (J_a)"``, ``"unstable"``, ``"no convergence"``, or
        with pads on a shape ``"edge"`` (a contact reached an unrounded edge or vertex, R3).
    requested : int
        Steps the path asked for.
    stop_detail : str
        For a limit, which condition: the joint, its angle and its limit in degrees (or the reach,
        or the contact angle); ``""`` otherwise.
    contacts : (n, 3, 3) array or None
        With rolling pads (M7-M8): the contacts' states on the object at every step, object frame
        (they move as the pads roll): on the sphere their unit directions, on another shape the
        contact points (R1); None for point contacts, whose contacts stay.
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
    stop_detail: str = ""
    contacts: np.ndarray | None = None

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
            "steps": self.steps, "requested": self.requested, "stop": self.stop, "stop_detail": self.stop_detail,
            "start": {"p": self.p[0].tolist()}, "end": {"p": self.p[-1].tolist(), "rotation": rv[-1].tolist()},
            "travel": float(np.linalg.norm(np.diff(self.p, axis=0), axis=1).sum()),
            "turn_deg": float(np.degrees(np.linalg.norm(rv[-1]))),
            "min_margin": float(self.margin.min()), "min_eigenvalue": float(self.min_eigenvalue.min()),
            "contacts_rolled_deg": None if self.contacts is None else [
                float(np.degrees(np.arccos(np.clip(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)), -1, 1))))
                for a, b in zip(self.contacts[0], self.contacts[-1], strict=True)],
        }  # fmt: skip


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
    return _grasp(_System(hand, params, options, kp, _check_actuation(actuation), engine, rolling=True), start, grid)


def _grasp(sys: _System, start, grid=None) -> Grasp:
    """:func:`start_grasp` on a built system (``follow`` and ``reachable`` pass theirs)."""
    if isinstance(start, Grasp):
        return start
    kp = sys.kp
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
        if not all(abs(x) <= START_BOUND for x in vals):  # past it the poses' arithmetic overflows
            raise ParameterError(f"start = {list(start)!r}: every number must lie in [-{START_BOUND:g}, "
                                 f"{START_BOUND:g}] (finger lengths, rad)")  # fmt: skip
        candidates = [_pose(vals)]
    why = "no candidate"
    for p, R in candidates:
        if len(sys.c0):
            p, R, why = _project(sys, p, R)
            if why:
                continue
        v, held_at = _holding_commands(sys, p[None], R[None])
        if v["reason"][0]:
            why = str(v["reason"][0])
            continue
        q, u = v["q"][0].reshape(9), held_at[0]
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
    raise NoHeldStartError(f"start = {start!r}: no held equilibrium there at kp = {kp:g} ({why})")


def _central_candidates(sys: _System, grid) -> list[tuple[np.ndarray, np.ndarray]]:
    """Upright held poses of the grid, nearest the centroid of the upright held poses first;
    where none is upright (the Barrett), the grid's held poses, nearest their centroid first."""
    from ..grid import PAPER_GRID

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
    from ..engines import workspace

    res = workspace(sys.h, sys.params, g, sys.options, engine=sys.engine, detail=False)
    idx = res.kinematics.pose_index[res.under]
    if len(sys.c0) == 0:
        idx = idx[res.stability().held(sys.kp)]
    if len(idx) == 0:
        raise NoHeldStartError(f"hand {sys.h.name!r}: no under-actuated pose held at kp = {sys.kp:g} on the grid "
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
            if not tail.strip().isdecimal() or not tail.strip().isascii():  # int() would read '1_0' as 10
                raise ParameterError(f"path: '@{tail}' must be a step count, e.g. '@200'")
            n = int(tail)
            if not 1 <= n <= 1_000_000:
                raise ParameterError(f"path: step count {n} is outside the allowed range [1, 1000000]")
        changes: dict[str, float] = {}
        for item in seg.split(","):
            name, eq, val = item.partition("=")
            name = name.strip()
            if not eq or name not in names:
                raise ParameterError(f"path: {item.strip()!r} must be NAME=CHANGE with NAME one of: {', '.join(names)}")
            try:
                x = parse_number(val.strip())  # the command line's numbers: no '1_0' read as 10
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
    sys = _System(hand, params, options, kp, act, engine, rolling=True)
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
    if sys.rolling:
        return _continue_rolling(sys, grasp, U)
    p, R, nu, lin, _, err = sys.newton(U[0], grasp.p.copy(), grasp.R.copy(), grasp.nu.copy())
    if err is not None:
        raise ParameterError(f"the start is not an equilibrium of its commands ({err})")
    ps, Rs, its, nus = [p], [R], [0], [nu]
    rows: dict[str, list] = {"reason": [], "detail": [], "margin": [], "min_eigenvalue": [], "tau_a": [], "f": [],
                             "q": []}  # fmt: skip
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
    if first_bad is not None:
        stop, detail = rows["reason"][first_bad], rows["detail"][first_bad]
    else:
        stop, detail = newton_fail or ("end of path", "")
    q = np.array(rows["q"][:n]).reshape(n, 9)
    uu = U[:n]
    return Trajectory(
        names=sys.actuation.names, u=uu, p=np.array(ps[:n]), R=np.array(Rs[:n]), q=q.reshape(n, 3, 3),
        servo=sys.servo_forces(q, uu), tau_a=np.array(rows["tau_a"][:n]), f=np.array(rows["f"][:n]),
        margin=np.array(rows["margin"][:n]), min_eigenvalue=np.array(rows["min_eigenvalue"][:n]),
        iterations=np.array(its[:n]), reaction=np.array(nus[:n]).reshape(n, -1), stop=str(stop),
        requested=len(U) - 1, stop_detail=str(detail),
    )  # fmt: skip


ROLL_TOL = 1e-10
"""The rolling step's fixed point (M8) stops when the contacts' directions move less than this
(the contacts then stand within ``1e-10 rho`` of their rolled place; Newton's own poses are good
to about its ``STEP_TOL`` squared, and the fixed point's last changes are of order 1e-11)."""
MAX_ROLL = 60
"""... or after this many equilibria (30 before issue 39: see :data:`ROLL_FLOOR`); a step that
does not settle ends the path ("no convergence") unless its last change is below
:data:`ROLL_FLOOR`."""
ROLL_FLOOR = 1e-8
"""A step whose fixed point is still moving the contacts after :data:`MAX_ROLL` equilibria, but by
less than this (1e-8 rho), is taken: it contracts, slowly, near the equilibria's own noise. Issue 39
item 11: the Barrett's padded start (servos at 10,000 k2) turns the fixed point's error about in
a 2-cycle that Aitken's scalar step does not remove (its ratio flips sign, +-0.6), and 54 of 192
runs ended "no convergence" at their first step after 30 equilibria, with a last change of 1e-10
to 4e-8. With 60 they settle below ``ROLL_TOL``; a step of a worse 2-cycle that is within this
floor after 60 is taken rather than called a stop."""


def _roll(sys: _System, nu: np.ndarray, q0: np.ndarray, q1: np.ndarray, R0: np.ndarray, R1: np.ndarray) -> np.ndarray:
    """The contacts' states ``nu`` (object frame, ``(3, 3)``; on the sphere their directions)
    after a step from joint angles ``q0`` and orientation ``R0`` to ``q1``, ``R1``, by rolling
    without slipping (M7, R2): on the sphere ``d nu_i = R^T (r_i (dtheta_f,i - dtheta_o) x n_i) /
    (rho_i + r_i)``, with the object's turn ``dtheta_o = log(R1 R0^T)``, finger ``i``'s distal
    link's ``dtheta_f,i = k_i dtheta_i1 + w_i (dtheta_i2 + dtheta_i3)``, ``R`` and
    ``w_i = R_k(theta_i1) w0_i`` at the step's midpoint and ``n_i`` at its start (first order in
    the contact's place, docs/model.md R2; today's arithmetic, kept to the bit); on another shape
    the contact point's move ``(S + I/r)^-1`` of the relative turn across ``n``, all at the
    step's midpoint (second order, R2). A finger without a pad keeps its contact."""
    d_o = _log(R1 @ R0.T)
    Rm = _expm1(0.5 * d_o) @ R0
    a, b = q0.reshape(3, 3).tolist(), q1.reshape(3, 3).tolist()
    ox, oy, oz = d_o.tolist()
    turns: list[tuple[float, float, float] | None] = []
    radii = []
    for i, (r, k, w0, v0) in enumerate(sys.pad_frames):
        radii.append(r)
        if r == 0.0:
            turns.append(None)
            continue
        t1 = 0.5 * (a[i][0] + b[i][0])
        c1, s1 = math.cos(t1), math.sin(t1)  # w = R_k(theta1) w0 (kinematics.finger_axes)
        d1, d23 = b[i][0] - a[i][0], (b[i][1] + b[i][2]) - (a[i][1] + a[i][2])
        turns.append((k[0] * d1 + (c1 * w0[0] + s1 * v0[0]) * d23 - ox,
                      k[1] * d1 + (c1 * w0[1] + s1 * v0[1]) * d23 - oy,
                      k[2] * d1 + (c1 * w0[2] + s1 * v0[2]) * d23 - oz))  # fmt: skip
    return sys.surface.roll(nu, turns, Rm, radii)


def _extrapolate(rolled: list[np.ndarray]) -> np.ndarray | float:
    """The next step's roll of the contacts on a steady command path, from the last (up to three)
    steps' rolls ``(3, 3)`` each: cubic extrapolation of a smooth sequence, ``3 a - 3 b + c``
    (the fixed point's first guess: 4.9 equilibria a step on bench_pads.py's path, against 8.6
    with the last roll alone); zero at a path's start or corner."""
    if not rolled:
        return 0.0
    if len(rolled) == 1:
        return rolled[-1]
    if len(rolled) == 2:
        return 2 * rolled[-1] - rolled[-2]
    return 3 * rolled[-1] - 3 * rolled[-2] + rolled[-3]


def _continue_rolling(sys: _System, grasp: Grasp, U: np.ndarray) -> Trajectory:
    """Continuation with rolling pads (M8): at each step the equilibrium at the contacts' present
    directions, the contacts rolled by the step's motion (:func:`_roll`), the equilibrium again
    at the rolled contacts, to a fixed point; the steps checked ``CHUNK`` at a time, each at its
    own contacts, and the path cut at the first one refused."""
    if grasp.contacts is None:  # the start's own contacts: the hand's, or where a rolling path left them
        sys.reset_contacts()
    else:
        sys.set_contacts(grasp.contacts)
    nu_c = sys.contact_dirs
    p, R, nu, lin, _, err = sys.newton(U[0], grasp.p.copy(), grasp.R.copy(), grasp.nu.copy())
    if err is not None:
        raise ParameterError(f"the start is not an equilibrium of its commands ({err})")
    v = _validate(sys, p[None], R[None], U[:1])
    if v["reason"][0]:
        raise ParameterError(f"the start is not a grasp the hand holds ({v['reason'][0]})")
    rows = {key: [v[key][0]] for key in ("reason", "detail", "margin", "min_eigenvalue", "tau_a", "f", "q")}
    ps, Rs, its, nus, dirs = [p], [R], [0], [nu], [nu_c]
    stop, detail = "end of path", ""
    checked, first_bad = 1, None

    def check(start: int) -> tuple[int, int | None]:
        """The checks of steps ``start:`` in one batch, each at its own contacts."""
        v = _validate(sys, np.array(ps[start:]), np.array(Rs[start:]), U[start : len(ps)],
                      contacts=np.array(dirs[start:]))  # fmt: skip
        for key in rows:
            rows[key].extend(list(v[key]))
        bad = np.flatnonzero(v["reason"] != "")
        return len(ps), (start + int(bad[0]) if len(bad) else None)

    history: list[np.ndarray] = []  # the last steps' rolls on a steady command path (newest last)
    for k in range(1, len(U)):
        d = sys.predictor(lin, U[k] - U[k - 1])
        p_try, R_try = p + d[:3], _expm1(d[3:6]) @ R
        guess = sys.surface.project(nu_c + _extrapolate(history))
        total, settled, step, last, change, where = 0, False, None, None, None, ""
        for _ in range(MAX_ROLL):
            where = sys.surface.stuck(guess)
            if where:  # R3: the contacts would roll onto an unrounded edge or vertex
                break
            sys.set_contacts(guess, hand=False)
            p2, R2, nu2, lin2, it, err = sys.newton(U[k], p_try, R_try, nu + d[6:])
            total += it
            if err is not None:
                break
            rolled = _roll(sys, nu_c, lin["q"], lin2["q"], R, R2)
            step = (p2, R2, nu2, lin2)
            change = rolled - guess
            if np.abs(change).max() < ROLL_TOL:
                settled = True
                break
            # The fixed point contracts by a steady factor (about r / (rho + r)): Aitken's
            # extrapolation along the last two changes removes most of what is left.
            nxt = rolled
            if last is not None:
                lam = float(np.vdot(change, last) / np.vdot(last, last))
                if abs(lam) < 0.9:
                    nxt = rolled + lam / (1.0 - lam) * change
            last = change
            guess, p_try, R_try = sys.surface.project(nxt), p2, R2
        if not settled and not where and err is None and change is not None and np.abs(change).max() < ROLL_FLOOR:
            settled, guess = True, rolled - change  # the contacts the step was solved at
        if where:  # R3: an unrounded edge or vertex, a sharp rim: no normal to roll over (every
            # guess is checked before it is solved at, the settled one too)
            sys.set_contacts(nu_c)
            stop, detail = "edge", where
            break
        if not settled:
            sys.set_contacts(nu_c)
            if err is not None:
                stop, detail = _failure_reason(sys, p, R, nu, lin, U[k - 1], U[k])
            else:
                stop, detail = "no convergence", "the contacts' rolling did not settle within the step"
            break
        p, R, nu, lin = step
        steady = np.abs(U[k] - U[k - 1] - (U[k - 1] - U[k - 2] if k > 1 else 0)).max() < 1e-12
        history = [*history[-2:], guess - nu_c] if steady else []
        nu_c = guess
        ps.append(p)
        Rs.append(R)
        its.append(total)
        nus.append(nu)
        dirs.append(nu_c)
        if len(ps) - checked >= CHUNK:
            checked, first_bad = check(checked)
            if first_bad is not None:
                break
    if first_bad is None and checked < len(ps):
        checked, first_bad = check(checked)
    if first_bad is not None:  # the first step the checks refuse ends the path
        stop, detail = str(rows["reason"][first_bad]), str(rows["detail"][first_bad])
        for seq in (ps, Rs, its, nus, dirs):
            del seq[first_bad:]
        for key in rows:
            del rows[key][first_bad:]
    n = len(ps)
    q = np.array(rows["q"]).reshape(n, 9)
    uu = U[:n]
    return Trajectory(
        names=sys.actuation.names, u=uu, p=np.array(ps), R=np.array(Rs), q=q.reshape(n, 3, 3),
        servo=sys.servo_forces(q, uu), tau_a=np.array(rows["tau_a"]), f=np.array(rows["f"]),
        margin=np.array(rows["margin"]), min_eigenvalue=np.array(rows["min_eigenvalue"], dtype=float),
        iterations=np.array(its), reaction=np.array(nus).reshape(n, -1), stop=str(stop), requested=len(U) - 1,
        stop_detail=str(detail), contacts=np.array(dirs),
    )  # fmt: skip
