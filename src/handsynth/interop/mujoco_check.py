"""The model's equilibria in a simulator we did not write: MuJoCo (``handsynth validate --mujoco``).

For each sampled pose the exported MJCF (:func:`~handsynth.interop.to_mjcf`, under-actuated)
is put in the pose (joint angles ``q``, object at ``p``, ``R``), the model's actuator torques
are applied (joint-1 motors ``aτ_i1``, tendon motors ``aτ_i2``, a tendon only pulling: a
negative ``aτ_i2`` is applied as 0), and the system runs for ``settle`` simulated seconds
with damped joints and no gravity. The object's drift from the pose (position, over the
finger length; rotation angle) tells whether MuJoCo holds the pose.

Two groups: poses of the under-actuated workspace, and as many fully actuated poses that fail
only the under-actuated conditions (a cone, or a tendon that would have to push). What MuJoCo
adds over the model: soft contacts (a small penetration), a fingertip sphere of radius
``tip_radius`` instead of a point, and dynamics, so an equilibrium that exists but is
unstable drifts away (the paper only asks that an equilibrium exists).
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from ..design import DEFAULT_OPTIONS, SYMMETRIC_PARAMS, HandDesign, ManipulationParams, ModelOptions, ParameterError
from ..grid import PoseGrid, get_grid
from ..hands.hand import Hand
from ..model.kinematics import as_hand
from .export import DEFAULT_FINGER_LENGTH, TIP_RADIUS, check_finger_length, to_mjcf
from .samples import workspace_samples

__all__ = ["HOLD_DRIFT", "HOLD_ANGLE", "GroupResult", "MujocoCheck", "check_mujoco", "simulate_pose", "check_holding",
           "check_push", "check_growth", "predicted_growth", "HOLD_SECONDS", "contact_normal_error",
           "set_contacts", "CONTACTS"]  # fmt: skip

HOLD_DRIFT = 0.01
"""A pose is held when the object moves less than this share of the finger length ..."""
HOLD_ANGLE = math.radians(2.0)
"""... and turns less than this (rad)."""
SETTLE = 0.1
"""Simulated seconds per pose."""
HOLD_SECONDS = 1.0
"""Simulated seconds per pose of the stability check (:func:`check_holding`)."""
PIN_SECONDS = 0.1
"""... after this long with the object pinned and the hand servoed at ``PIN_SERVO kp*``."""
PIN_SERVO = 10.0
NOSLIP_ITERATIONS = 20
"""MuJoCo's no-slip solver iterations in the stability check (``opt.noslip_iterations``)."""


@dataclass
class GroupResult:
    """One group's poses: drift (finger lengths), rotation (rad), friction margin, held flags (and
    the model's prediction of them)."""

    name: str
    drift: np.ndarray
    angle: np.ndarray
    margin: np.ndarray
    held: np.ndarray
    predicted: np.ndarray | None = None
    """The model's held test of the same poses under the same control, where the check made one."""

    @property
    def n(self) -> int:
        return len(self.held)

    @property
    def held_share(self) -> float:
        return float(self.held.mean()) if self.n else math.nan

    @property
    def median_drift(self) -> float:
        return float(np.median(self.drift)) if self.n else math.nan

    @property
    def median_angle(self) -> float:
        return float(np.median(self.angle)) if self.n else math.nan


@dataclass
class MujocoCheck:
    """The groups of a check, and how many MuJoCo warnings (a simulation that blew up) it counted."""

    hand_name: str
    groups: list[GroupResult] = field(default_factory=list)
    settle: float = SETTLE
    finger_length: float = DEFAULT_FINGER_LENGTH
    unstable_simulations: int = 0
    hold: float | None = None
    """Simulated seconds of the servo group, where there is one."""

    def table(self) -> str:
        """One row per group: poses, MuJoCo's held share, the model's predicted share, the median
        drift and turn."""
        rows = [f"{'group':<42}{'poses':>6}{'held':>7}{'model':>7}{'median drift':>15}{'median turn':>13}"]
        for g in self.groups:
            model = f"{g.predicted.mean():.0%}" if g.predicted is not None and g.n else "-"
            rows.append(f"{g.name:<42}{g.n:>6}{g.held_share:>7.0%}{model:>7}{g.median_drift:>14.2%}L"
                        f"{math.degrees(g.median_angle):>12.2f}°")  # fmt: skip
        return "\n".join(rows)


def _mujoco():
    try:
        import mujoco
    except ImportError:  # pragma: no cover - the extra is installed by make test
        raise ParameterError("the MuJoCo check needs mujoco: pip install 'handsynth[interop]'") from None
    return mujoco


SPHERE_TOL = 1e-9
"""How far (relative to the largest radius) the contacts' distances from the object's origin,
and the normals from the radial directions, may differ for the MuJoCo check's sphere."""


def _check_sphere(hand: Hand) -> None:
    """The MJCF object is a sphere with central normals: refuse hands it cannot represent,
    saying the radii found, the tolerance and how to write contacts that meet it."""
    from ..hands.objects import Sphere

    if hand.object is not None and not isinstance(hand.object, Sphere):
        return  # its own geom (issue 40; the export refuses a contact it cannot represent)
    ct, nm = hand.contact_array, hand.normal_array
    r = np.linalg.norm(ct, axis=1)
    radii = ", ".join(f"{x:.10g}" for x in r)
    tol = f"{SPHERE_TOL:g} of the largest"
    if np.ptp(r) > SPHERE_TOL * max(r.max(), 1.0):
        raise ParameterError(
            f"hand {hand.name!r}: the MuJoCo check models the object as a sphere, so its contacts must lie on one "
            f"sphere about the object's origin: their distances are {radii} (they may differ by {tol}); contacts "
            'rounded to a few decimals miss that: write them as expressions, e.g. "0.15*cos(pi/3)"'
        )
    if not np.allclose(nm, ct / r[:, None], rtol=1e-5, atol=SPHERE_TOL):
        bad = np.abs(nm - ct / r[:, None]).max()
        raise ParameterError(
            f"hand {hand.name!r}: the MuJoCo check models the object as a sphere, so its normals must point from "
            f"the contacts to the object's origin: they differ from that by up to {bad:.3g} (allowed 1e-5 "
            "relative); leave object.normals out to take the radial ones"
        )


_BASE: dict[int, tuple[object, np.ndarray, np.ndarray]] = {}
"""Per model in use: the model itself (so that its id is not reused while it is listed), its
compiled armature and damping (what :func:`_servo` raises and restores). :func:`_release`
removes it."""


def _release(model) -> None:
    """Plain motors and the compiled armature and damping again; forget the model."""
    _servo(model, None)
    _BASE.pop(id(model), None)


def _servo(model, stiffness: float | None) -> None:
    """Make the six motors position servos of ``stiffness`` (N m/rad, on joint 1 and on the
    tendon length; the tendon's force limited to pulling), or plain motors again (None).
    MuJoCo's own affine actuator: force = K ctrl - K length.

    A stiff servo on a light finger oscillates faster than the time step resolves (joint 1
    of a vertical finger has almost no inertia about its axis), and explicit stiffness is
    not integrated implicitly: the finger joints get armature ``25 K dt^2`` (so that
    ``omega dt <= 0.2``) and damping ``sqrt(K I)``. Both change the dynamics, not the
    equilibria or their stability (an energy minimum with damping stays one)."""
    mujoco = _mujoco()
    entry = _BASE.get(id(model))
    if entry is None or entry[0] is not model:
        entry = _BASE[id(model)] = (model, model.dof_armature.copy(), model.dof_damping.copy())
    _, armature, damping = entry
    model.dof_armature[:], model.dof_damping[:] = armature, damping
    if stiffness is not None:
        fingers = [model.joint(f"finger{i}_joint{j}").dofadr[0] for i in (1, 2, 3) for j in (1, 2, 3)]
        arm = max(25.0 * stiffness * model.opt.timestep**2, 0.0)
        model.dof_armature[fingers] = np.maximum(armature[fingers], arm)
        model.dof_damping[fingers] = np.maximum(damping[fingers], np.sqrt(stiffness * model.dof_armature[fingers]))
    for a in range(model.nu):
        name = model.actuator(a).name
        if stiffness is None:
            model.actuator_biastype[a] = mujoco.mjtBias.mjBIAS_NONE
            model.actuator_gainprm[a, 0] = 1.0
            model.actuator_biasprm[a, :3] = 0.0
            model.actuator_forcelimited[a] = 0
        else:
            model.actuator_biastype[a] = mujoco.mjtBias.mjBIAS_AFFINE
            model.actuator_gainprm[a, 0] = stiffness
            model.actuator_biasprm[a, :3] = (0.0, -stiffness, 0.0)
            if name in _TENDON_MOTORS:
                model.actuator_forcelimited[a] = 1
                model.actuator_forcerange[a] = (0.0, 1e12)


def _place(model, data, sample: dict) -> int:
    """Joint angles and object pose of ``sample``; returns the object joint's qpos address."""
    mujoco = _mujoco()
    mujoco.mj_resetData(model, data)
    q = np.asarray(sample["q"]).reshape(3, 3)
    for i in range(3):
        for j in range(3):
            data.qpos[model.joint(f"finger{i + 1}_joint{j + 1}").qposadr[0]] = q[i, j]
    adr = model.joint("object_joint").qposadr[0]
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.asarray(sample["R"], dtype=float).reshape(9))
    data.qpos[adr : adr + 3] = np.asarray(sample["p"], dtype=float)
    data.qpos[adr + 3 : adr + 7] = quat
    mujoco.mj_forward(model, data)
    return adr


_TENDON_MOTORS = tuple(f"finger{i}_tendon_motor" for i in (1, 2, 3))
"""The MJCF's tendon motors (:func:`~handsynth.interop.export.to_mjcf`): they only pull."""


def _targets(model, sample: dict, couplings=None) -> np.ndarray:
    """The force of each of ``model``'s actuators (``model.nu``) that gives ``sample``'s actuation:
    each tendon's tension (a tendon only pulling: a negative one as 0), and for each joint-1
    motor ``r . tau_1`` over its fingers' joint-1 torques (``r`` its ratios). The MJCF drives a
    geared motor through a coupling tendon of coefficients ``r / |r|^2``, so that force gives
    the joints the part of ``tau_1`` along ``r``; the gears' and fixed joints' equality
    constraints carry the rest, as the reactions ``nu`` (M2) do in the model.

    ``couplings``: the :class:`~handsynth.hands.actuation.Actuation` the MJCF was written with
    (None: the paper's, a motor on every joint 1)."""
    from ..hands.actuation import INDEPENDENT
    from .export import xml_name

    act = INDEPENDENT if couplings is None else couplings
    forces = act.forces(sample["actuation"])  # tendons t1-t3, then the motors
    out = np.zeros(model.nu)
    for i in range(3):
        out[model.actuator(_TENDON_MOTORS[i]).id] = max(forces[i], 0.0)
    for m, f in zip(act.motors, forces[3:], strict=True):
        out[model.actuator(f"finger{m.fingers[0] + 1}_motor1" if m.single else f"{xml_name(m.name)}_motor").id] = f
    return out


def _actuate(model, data, forces: np.ndarray, servo: float | None) -> None:
    """Set the actuators to give ``forces`` (one per actuator, :func:`_targets`) now: as constant
    forces (``servo`` None) or as the set point of servos of stiffness ``servo`` at the present
    lengths."""
    _servo(model, servo)
    for a in range(model.nu):
        data.ctrl[a] = forces[a] if servo is None else data.actuator_length[a] + forces[a] / servo


def _start(model, data, sample: dict, servo: float | None, pin: tuple[float, float] | None,
           couplings=None) -> int:  # fmt: skip
    """Put the model in ``sample``'s pose and set the actuators (:func:`_actuate`), after the
    pinned settling of :func:`simulate_pose` when ``pin`` is given; returns the object
    joint's qpos address. ``couplings`` as in :func:`_targets`."""
    adr = _place(model, data, sample)
    forces = _targets(model, sample, couplings)
    if pin is not None:
        _actuate(model, data, forces, pin[0])
        _pinned(model, data, adr, pin[1])
        forces = data.actuator_force.copy()
    _actuate(model, data, forces, servo)
    return adr


def _pinned(model, data, adr: int, seconds: float) -> None:
    """Run ``seconds`` with the object held still at its pose (qpos from ``adr``), so that the soft
    contacts take up their load; then forward once."""
    mujoco = _mujoco()
    vadr = model.joint("object_joint").dofadr[0]
    held = data.qpos[adr : adr + 7].copy()
    for _ in range(int(round(seconds / model.opt.timestep))):
        mujoco.mj_step(model, data)
        data.qpos[adr : adr + 7] = held
        data.qvel[vadr : vadr + 6] = 0.0
    mujoco.mj_forward(model, data)


def simulate_pose(model, data, sample: dict, settle: float, finger_length: float, servo: float | None = None,
                  pin: tuple[float, float] | None = None, couplings=None) -> tuple[float, float]:  # fmt: skip
    """Put the model in ``sample``'s pose, apply its actuation, run ``settle`` s; returns the
    object's drift (finger lengths) and rotation (rad).

    ``servo``: position control instead of force control: servos of this stiffness (N m/rad)
    on joint 1 and on each tendon's length, set to the pose, with the model's actuation as
    their feed-forward (so that the pose is an equilibrium of both).

    ``pin = (stiffness, seconds)``: first hold the object still for ``seconds`` with the hand
    on servos of ``stiffness``, so that the soft contacts take up their load (they start at
    zero penetration, that is, zero force); then release it, with the actuators giving the
    forces they had at that moment (constant under force control, as servo set points
    otherwise), and measure the drift from there.

    ``couplings``: the hand's :class:`~handsynth.hands.actuation.Actuation`, as the MJCF was
    written with it (None: the paper's).
    """
    mujoco = _mujoco()
    adr = _start(model, data, sample, servo, pin, couplings)
    p0 = data.qpos[adr : adr + 3].copy()
    quat0 = data.qpos[adr + 3 : adr + 7].copy()
    for _ in range(int(round(settle / model.opt.timestep))):
        mujoco.mj_step(model, data)
    p1 = data.qpos[adr : adr + 3].copy()
    quat1 = data.qpos[adr + 3 : adr + 7].copy()
    angle = _turn(quat0, quat1)
    drift = float(np.linalg.norm(p1 - p0)) / finger_length
    if not (math.isfinite(drift) and math.isfinite(angle)):  # the simulation blew up: not held
        return math.inf, math.pi
    return drift, angle


def _prepare(hand, params, options, grid, samples, seed, finger_length, settle=None, oversample=1):
    """What every check starts from: the hand (a sphere-object hand only), the finger length,
    the grid, its workspace result and ``oversample * samples`` under-actuated samples."""
    from ..engines import workspace

    h = as_hand(hand)
    _check_sphere(h)
    L = check_finger_length(finger_length)
    if settle is not None and not (isinstance(settle, int | float) and 0.0 < settle <= 10.0):
        raise ParameterError(f"settle = {settle!r} is outside the allowed range (0, 10] (seconds)")
    g = get_grid(grid) if isinstance(grid, str) else grid
    res = workspace(h, params, g, options, detail=False)
    ua = workspace_samples(h, oversample * samples, params, options, g, seed=seed, finger_length=L, result=res)
    return h, L, g, res, ua


def _turn(quat0: np.ndarray, quat1: np.ndarray) -> float:
    """The rotation angle (rad) between two orientation quaternions."""
    dot = abs(float(np.dot(quat0, quat1)) / float(np.linalg.norm(quat0) * np.linalg.norm(quat1)))
    return 2.0 * math.acos(min(1.0, dot))


STIFF_SOLREF = (0.0004, 1.0)
"""``replay_path(stiff_contacts=True)``'s contact ``solref``: the time constant at MuJoCo's floor of
two time steps (the export's is 0.002 s)."""
STIFF_SOLIMP = (0.999, 0.9999, 0.0001)
"""... and its ``solimp`` (the export's 0.99 0.999 0.0001)."""
RIGID_TIMESTEP = 2e-5
"""``replay_path(contacts="rigid")``'s time step (s; the export's is 0.0002): ten times finer, so
that the contacts can be ten times stiffer than :data:`STIFF_SOLREF` at MuJoCo's floor of two steps."""
RIGID_SOLREF = (4e-5, 4.0)
"""... its contact ``solref``: a time constant of two of those steps, damped at four times critical.
Damped at critical (MuJoCo's default), a lightly loaded tip chatters on so stiff a contact (with
:data:`STIFF_SOLREF`, Table 3's best at its +x boundary: finger 1's contact force 0 in 48 of 250
steps with the object pinned, 1 in 250 at four times critical), and these contacts leave that
boundary's cell 37469 3.4 deg off and lose 37072 within 0.3 s of holding (1.95 deg, and held, at
four times). Contact damping changes the dynamics, not the equilibria or their stability. With these contacts MuJoCo's
equilibria are the rigid model's limit: halving both again (1e-5 s, 2e-5 s) moved the ends of the
four boundary cells checked by at most 0.01 deg (benchmarks/README.md, replay_lattice.py)."""
CONTACTS = ("export", "stiff", "rigid")
"""The replays' contact settings: the export's own (soft: ``solref`` 0.002 s), :data:`STIFF_SOLREF`,
and nearly rigid (:data:`RIGID_TIMESTEP`, :data:`RIGID_SOLREF`)."""


def set_contacts(model, kind: str) -> None:
    """Give ``model``'s geoms the contact setting ``kind`` of :data:`CONTACTS` (``"export"``:
    as written, nothing changed); a ParameterError for any other name."""
    if kind not in CONTACTS:
        raise ParameterError(f"contacts = {kind!r} is not one of: {', '.join(CONTACTS)}")
    if kind == "stiff":
        model.geom_solref[:] = STIFF_SOLREF
        model.geom_solimp[:, :3] = STIFF_SOLIMP
    elif kind == "rigid":
        model.opt.timestep = RIGID_TIMESTEP
        model.geom_solref[:] = RIGID_SOLREF
        model.geom_solimp[:, :3] = STIFF_SOLIMP


def _sticking_model(h, params, options, L: float, tip_radius: float, couplings=None):
    """The stability checks' MJCF model and its data, with MuJoCo's no-slip solver on.

    MuJoCo's friction is soft: under a steady tangential load a contact creeps (1-9 % L in
    1 s even with servos at 100 kp*), which the model's sticking contacts do not. Its no-slip
    solver removes the creep (drift 1e-4 L at 1.05 kp*)."""
    mujoco = _mujoco()
    model = mujoco.MjModel.from_xml_string(to_mjcf(h, params, options, finger_length=L, tip_radius=tip_radius,
                                                   couplings=couplings))  # fmt: skip
    model.opt.noslip_iterations = NOSLIP_ITERATIONS
    return model, mujoco.MjData(model)


def _model_poses(ua: list[dict], L: float) -> tuple[np.ndarray, np.ndarray]:
    """The samples' object poses in model units."""
    p = np.array([s["p"] for s in ua], dtype=float) / L
    return p, np.array([s["R"] for s in ua], dtype=float).reshape(-1, 3, 3)


def check_mujoco(
    hand: Hand | HandDesign,
    params: ManipulationParams = SYMMETRIC_PARAMS,
    options: ModelOptions = DEFAULT_OPTIONS,
    grid: PoseGrid | str = "paper",
    *,
    samples: int = 50,
    seed: int = 0,
    finger_length: float = DEFAULT_FINGER_LENGTH,
    settle: float = SETTLE,
    tip_radius: float = TIP_RADIUS,
    couplings=None,
    kp: float | None = None,
    hold: float = HOLD_SECONDS,
    progress=None,
) -> MujocoCheck:
    """Simulate ``samples`` under-actuated poses and as many fully actuated poses outside the
    under-actuated workspace (where ``J_a`` is solvable) under force control, and, with ``kp``,
    the under-actuated poses again under servos; measure the drift of each.

    Parameters
    ----------
    couplings : handsynth.hands.actuation.Actuation, optional
        The hand's motors and fixed joints 1 (a hand file's ``[actuation]``): the MJCF carries
        them (:func:`~handsynth.interop.export.to_mjcf`), the actuators give the motors' forces
        (:func:`_targets`), and where the hand has gears or fixed joints the poses are the
        grid's fully actuated samples moved to the nearest pose that meets them (M6,
        :func:`_coupled_samples`): a grid pose does not.
    kp : float, optional
        The servo group: position servos of stiffness ``kp k2`` on every tendon and motor, set
        to the pose with the model's actuation as feed-forward, after the contacts took their
        load (pinned ``PIN_SECONDS`` at ``PIN_SERVO kp``), in the no-slip model of
        :func:`check_holding`, for ``hold`` simulated seconds: near ``kp*`` an unstable mode
        grows slowly, and 0.1 s does not show it (docs/interop.md).

    Returns
    -------
    MujocoCheck
        Groups ``force control: under-actuated workspace``, ``force control: fully actuated,
        not under-actuated`` and, with ``kp``, ``servos kp = ... k2: under-actuated
        workspace``. Each group's ``predicted`` is the model's held test of its poses under the
        same control (:func:`_predicted_held`).
    """
    mujoco = _mujoco()
    coupled = couplings is not None and couplings.n_constraints > 0
    if kp is not None:
        from ..model.stability import check_servo_stiffness

        kp = check_servo_stiffness(kp, name="kp")
    if not (isinstance(hold, int | float) and 0.0 < hold <= 10.0):
        raise ParameterError(f"hold = {hold!r} is outside the allowed range (0, 10] (seconds)")
    h, L, g, res, ua = _prepare(hand, params, options, grid, samples, seed, finger_length, settle,
                                oversample=8 if coupled else 1)  # fmt: skip
    if coupled:  # the grid's poses moved onto the gears: the under-actuated and the failing ones
        try:
            pool = workspace_samples(h, 8 * samples, params, options, g, kind="fully_actuated", seed=seed,
                                     finger_length=L, result=res)  # fmt: skip
        except ParameterError:
            pool = []
        ua, fail = _coupled_samples(h, params, options, couplings, pool, L)
        ua, fail = ua[:samples], fail[:samples]
        if not ua:
            raise ParameterError(f"hand {h.name!r}: no pose of the grid {g.name!r} moved onto its couplings "
                                 "is in the under-actuated workspace; a finer --grid")  # fmt: skip
    else:
        try:
            # oversample: poses whose J_a is singular have no actuation to apply
            pool = workspace_samples(h, 4 * samples, params, options, g, kind="fully_not_under", seed=seed,
                                     finger_length=L, result=res)  # fmt: skip
        except ParameterError:
            pool = []
        fail = [s for s in pool if all(math.isfinite(x) for x in s["actuation"])][:samples]
    model = mujoco.MjModel.from_xml_string(to_mjcf(h, params, options, finger_length=L, tip_radius=tip_radius,
                                                   couplings=couplings))  # fmt: skip
    data = mujoco.MjData(model)
    runs = [("force control: under-actuated workspace", ua, None, settle, model, data),
            ("force control: fully actuated, not under", fail, None, settle, model, data)]  # fmt: skip
    if kp is not None:
        sticking = _sticking_model(h, params, options, L, tip_radius, couplings)
        runs.append((f"servos kp = {kp:g} k2: under-actuated", ua, kp, hold, *sticking))
    out = MujocoCheck(hand_name=h.name, settle=settle, finger_length=L, hold=hold if kp is not None else None)
    total, done = sum(len(r[1]) for r in runs), 0
    with _quiet_warnings() as warned:
        for name, group, servo_kp, seconds, mdl, dat in runs:
            drift, angle = np.empty(len(group)), np.empty(len(group))
            K = None if servo_kp is None else servo_kp * params.k2
            pin = None if K is None else (PIN_SERVO * K, PIN_SECONDS)
            for m, s in enumerate(group):
                drift[m], angle[m] = simulate_pose(mdl, dat, s, seconds, L, servo=K, pin=pin, couplings=couplings)
                done += 1
                if progress is not None:
                    progress(done, total)
            margin = np.array([s["friction_margin"] for s in group], dtype=float)
            held = (drift < HOLD_DRIFT) & (angle < HOLD_ANGLE)
            predicted = _predicted_held(h, params, options, couplings, servo_kp, group, L)
            out.groups.append(GroupResult(name, drift, angle, margin, held, predicted))
    out.unstable_simulations = warned[0]
    for mdl in {id(r[4]): r[4] for r in runs}.values():
        _release(mdl)
    return out


def _coupled_samples(h, params, options, couplings, pool: list[dict], L: float) -> tuple[list[dict], list[dict]]:
    """``pool``'s poses (samples in metres) moved to the nearest pose that meets the hand's gears
    and fixed joints (M6, :func:`handsynth.manipulate.paths._project`), with the static model's
    statics there: those in the under-actuated workspace, and those that fail only its
    conditions (a cone, a tendon that would push) with a solvable ``J_a``. The samples of
    :func:`~handsynth.interop.samples.workspace_samples` (``q``, ``p``, ``R``,
    ``actuation`` in N m, ``friction_margin``)."""
    from ..manipulate.checks import _validate
    from ..manipulate.paths import _project
    from ..manipulate.system import _System

    sys = _System(h, params, options, 1.0, couplings, rolling=True)  # the static checks only: kp plays no part
    under, fail = [], []
    for s in pool:
        p, R, why = _project(sys, np.asarray(s["p"], dtype=float) / L, np.asarray(s["R"], dtype=float))
        if why:
            continue
        v = _validate(sys, p[None], R[None], np.zeros(couplings.n_inputs))
        reason, tau = str(v["reason"][0]), v["tau_a"][0]
        if not np.isfinite(tau).all():
            continue
        sample = {"p": p * L, "R": R, "q": np.asarray(v["q"][0]).reshape(9), "actuation": tau * params.k2,
                  "friction_margin": float(v["margin"][0])}  # fmt: skip
        if reason in ("", "unstable"):
            under.append(sample)
        elif reason.startswith(("slip", "tendon")):
            fail.append(sample)
    return under, fail


def _predicted_held(h, params, options, couplings, kp: float | None, group: list[dict], L: float) -> np.ndarray:
    """The model's held test of ``group``'s poses under the hand's own actuation: stable under
    force control (``kp`` None: the restricted Hessian alone, S7-S8, M3 at zero servo
    stiffness), or held by servos of ``kp`` (M3), with the gears' constraints where the hand
    has them; False outside the under-actuated workspace. ``(n,)`` bool."""
    from ..hands.actuation import INDEPENDENT
    from ..manipulate.checks import _validate
    from ..manipulate.system import _System

    if not group:
        return np.zeros(0, bool)
    acts = INDEPENDENT if couplings is None else couplings
    sys = _System(h, params, options, 0.0 if kp is None else kp, acts, rolling=True)  # pads: M9
    p, R = _model_poses(group, L)
    return _validate(sys, p, R, np.zeros(acts.n_inputs))["reason"] == ""


@contextmanager
def _quiet_warnings():
    """MuJoCo's warnings (``Nan, Inf or huge value in QACC``: a simulation that blew up) counted
    rather than printed: ``with _quiet_warnings() as n:`` leaves the count in ``n[0]``. A pose
    whose simulation blew up is not held (:func:`simulate_pose`)."""
    mujoco = _mujoco()
    count, before = [0], mujoco.get_mju_user_warning()

    def warn(message: str) -> None:
        count[0] += 1

    mujoco.set_mju_user_warning(warn)
    try:
        yield count
    finally:
        mujoco.set_mju_user_warning(before)


def check_holding(
    hand: Hand | HandDesign,
    params: ManipulationParams = SYMMETRIC_PARAMS,
    options: ModelOptions = DEFAULT_OPTIONS,
    grid: PoseGrid | str = "paper",
    *,
    samples: int = 50,
    seed: int = 0,
    finger_length: float = DEFAULT_FINGER_LENGTH,
    settle: float = HOLD_SECONDS,
    tip_radius: float = TIP_RADIUS,
    factors: tuple[float, ...] = (0.5, 2.0),
    contacts: str = "export",
    progress=None,
) -> MujocoCheck:
    """The stability predictions (:mod:`handsynth.model.stability`) against MuJoCo, for ``samples``
    under-actuated poses held for ``settle`` simulated seconds.

    Groups: the poses predicted stable and those predicted unstable under force control
    (the paper's actuation: constant joint-1 torques and tendon tensions), then, for each
    factor ``f``, the poses with a finite ``kp*`` under position servos of stiffness
    ``f kp* k2``. The prediction is "held" for the stable group and for ``f > 1``.

    ``contacts`` (:data:`CONTACTS`): the export's soft contacts move MuJoCo's holding threshold
    by up to a sixth either way (issue 39 item 36: of 12 coarse-grid poses of the symmetric hand
    placed with servos at 0.9 and 1.1 kp*, 6 were held at 0.9 and 2 lost at 1.1; started as here,
    1 held at 0.9), hence the default factors 0.5 and 2. With ``"rigid"`` every one was lost at
    0.9 kp* and held at 1.1 kp* (tips of 0.001 L), so ``factors=(0.9, 1.1)`` checks kp* to 10 %.

    Returns
    -------
    MujocoCheck
        Each group's ``margin`` holds the prediction (1 held, 0 gone).
    """
    _mujoco()  # the interop extra, or one line saying what to install
    from ..model.stability import grasp_stability

    h, L, _, _, ua = _prepare(hand, params, options, grid, samples, seed, finger_length, settle)
    from ..model.rolling import rolling_stability

    holding = rolling_stability if h.has_pads else grasp_stability  # pads roll: docs/model.md M9
    st = holding(h, params, options, *_model_poses(ua, L))
    model, data = _sticking_model(h, params, options, L, tip_radius)
    set_contacts(model, contacts)
    out = MujocoCheck(hand_name=h.name, settle=settle, finger_length=L)
    runs = [("force control, predicted stable", np.flatnonzero(st.stable), None, 1.0),
            ("force control, predicted unstable", np.flatnonzero(~st.stable), None, 0.0)]  # fmt: skip
    finite = np.flatnonzero(np.isfinite(st.kp_star) & (st.kp_star > 0))
    runs += [(f"servo {f:g} x kp*", finite, f, 1.0 if f > 1 else 0.0) for f in factors]
    total, done = sum(len(r[1]) for r in runs), 0
    with _quiet_warnings() as warned:  # a blown-up simulation is a pose not held, counted not printed
        for name, idx, factor, predicted in runs:
            drift, angle = np.empty(len(idx)), np.empty(len(idx))
            for m, k in enumerate(idx):
                servo = None if factor is None else factor * st.kp_star[k] * params.k2
                stiff = PIN_SERVO * (st.kp_star[k] if np.isfinite(st.kp_star[k]) and st.kp_star[k] > 0 else 100.0)
                drift[m], angle[m] = simulate_pose(model, data, ua[k], settle, L, servo=servo,
                                                   pin=(stiff * params.k2, PIN_SECONDS))  # fmt: skip
                done += 1
                if progress is not None:
                    progress(done, total)
            held = (drift < HOLD_DRIFT) & (angle < HOLD_ANGLE)
            out.groups.append(GroupResult(name, drift, angle, np.full(len(idx), predicted), held))
    out.unstable_simulations = warned[0]
    _release(model)
    return out


def contact_normal_error(hand: Hand | HandDesign, params: ManipulationParams = SYMMETRIC_PARAMS,
                         options: ModelOptions = DEFAULT_OPTIONS, grid: PoseGrid | str = "coarse", *,
                         poses: int = 20, finger_length: float = DEFAULT_FINGER_LENGTH,
                         tip_radius: float = 0.001) -> tuple[float, int, int]:  # fmt: skip
    """MuJoCo's contact normals against the model's (issue 40 item 6): about ``poses`` kinematic
    poses of ``grid`` (every k-th), each placed in the exported model (the object's own geom,
    rigid contacts, a 1e-5 m margin so that the tips touching at zero distance are found), and
    the angle between each contact's MuJoCo normal and the hand's ``R n_i``.

    Returns
    -------
    (worst, found, placed) : (float, int, int)
        The largest angle (deg), the contacts MuJoCo found and the poses placed (3 each expected).
    """
    mujoco = _mujoco()
    from ..engines import workspace
    from ..model.statics import pose_statics

    h = as_hand(hand)
    L = check_finger_length(finger_length)
    g = get_grid(grid) if isinstance(grid, str) else grid
    res = workspace(h, params, g, options, detail=False)
    idx = res.pose_indices("kinematic")[:: max(1, res.kinematic // poses)]
    model, data = _sticking_model(h, params, options, L, tip_radius)
    set_contacts(model, "rigid")
    model.geom_margin[:] = 1e-5
    worst, found = 0.0, 0
    try:
        for k in idx:
            p, R = g.positions[k // g.n_orientations][None], g.rotations[k % g.n_orientations][None]
            st = pose_statics(h, params, options, p, R)
            _place(model, data, {"q": st["q"][0].ravel(), "p": p[0] * L, "R": R[0]})
            mujoco.mj_forward(model, data)
            for c in range(data.ncon):
                con = data.contact[c]
                bodies = [model.body(model.geom_bodyid[x]).name for x in (con.geom1, con.geom2)]
                finger = int(next(b for b in bodies if b.startswith("finger"))[6]) - 1
                normal = con.frame[:3] if bodies[1] == "object" else -con.frame[:3]  # MuJoCo's: geom1 -> geom2
                cos = abs(float(normal @ (R[0] @ h.normal_array[finger])))
                worst = max(worst, math.degrees(math.acos(min(1.0, cos))))
                found += 1
    finally:
        _release(model)
    return worst, found, len(idx)


GROWTH_RANGE = (1e-4, 1e-2)
"""The drift (finger lengths) between which :func:`check_growth` fits MuJoCo's growth rate:
above the release's first steps, below where the motion is no longer small."""


def predicted_growth(model, data, Jp: np.ndarray, H_r: np.ndarray, R: np.ndarray, L: float, k2: float) -> float:
    """The growth rate (1/s) of a pose's fastest unstable mode in ``model``'s dynamics: the
    largest real part of ``det(s^2 M_r + s C_r + H) = 0`` on the contact null space (S3),
    ``M_r = Z^T M Z`` with MuJoCo's own mass matrix (``mj_fullM``, at ``data``'s state),
    ``C_r`` the joints' damping, ``H`` the reduced Hessian (S7) in MuJoCo's units (metres,
    N m; the free joint's angular velocity in the body frame); 0 where the pose is stable.

    Parameters
    ----------
    Jp : (9, 6) array
        Joint motion per object twist (model units), ``reduced_hessian``'s ``Jp``.
    H_r : (6, 6) array
        Reduced Hessian in units of ``k2``.
    R : (3, 3) array
        The object's orientation.
    """
    mujoco = _mujoco()
    mujoco.mj_forward(model, data)  # the mass matrix with this model's present armature
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    fingers = [model.joint(f"finger{i}_joint{j}").dofadr[0] for i in (1, 2, 3) for j in (1, 2, 3)]
    o = model.joint("object_joint").dofadr[0]
    T = np.diag([1.0 / L] * 3 + [1.0] * 3)  # model units per metre (rotations unchanged)
    Z = np.zeros((model.nv, 6))
    Z[fingers] = Jp @ T
    Z[o : o + 3, :3] = np.eye(3)
    Z[o + 3 : o + 6, 3:] = np.asarray(R).reshape(3, 3).T
    Mr, Cr, H = Z.T @ M @ Z, Z.T @ np.diag(model.dof_damping) @ Z, k2 * T @ H_r @ T
    A = np.block([[np.zeros((6, 6)), np.eye(6)], [-np.linalg.solve(Mr, H), -np.linalg.solve(Mr, Cr)]])
    return max(float(np.linalg.eigvals(A).real.max()), 0.0)


def check_growth(
    hand: Hand | HandDesign,
    params: ManipulationParams = SYMMETRIC_PARAMS,
    options: ModelOptions = DEFAULT_OPTIONS,
    grid: PoseGrid | str = "paper",
    *,
    samples: int = 20,
    seed: int = 0,
    finger_length: float = DEFAULT_FINGER_LENGTH,
    tip_radius: float = TIP_RADIUS,
) -> dict[str, np.ndarray]:
    """How fast MuJoCo's predicted-unstable poses leave under force control, against the
    model's growth rate (:func:`predicted_growth`).

    Each pose is started as in :func:`check_holding` (pinned 0.1 s with servos, then
    released with constant actuator forces); its drift ``d(t)`` (object translation over the
    finger length and rotation angle, combined) is recorded each step until it passes
    ``GROWTH_RANGE[1]``, and the measured rate is the least-squares slope of ``ln d`` between
    the two ends of ``GROWTH_RANGE``.

    Returns
    -------
    dict
        ``predicted``, ``measured`` (1/s) and ``ratio`` (measured / predicted) per pose, NaN
        where the drift never reached the range's top within 1 s.
    """
    mujoco = _mujoco()
    from ..model.stability import critical_stiffness, reduced_hessian
    from ..model.statics import pose_statics

    h, L, _, _, ua = _prepare(hand, params, options, grid, samples, seed, finger_length)
    p, R = _model_poses(ua, L)
    # The samples are under-actuated poses: their stability and kp* from the one reduced
    # Hessian the prediction needs anyway (S8, S10); with pads the rolling one (M9: K's symmetric
    # part, the contact points' J_pc).
    if h.has_pads:
        from ..model.rolling import SLACK, rolling_hessian

        unit = ManipulationParams(Kr=params.Kr, Tr=params.Tr, k2=1.0, mu=params.mu)
        st = pose_statics(h, unit, options, p, R)
        rt = rolling_hessian(h, unit, options.widened(SLACK), p, R, st["tau_a"])
        terms = {"H_r": rt["H"], "P": rt["P"], "Jp": rt["Jp"]}
    else:
        terms = reduced_hessian(h, params, options, pose_statics(h, params, options, p, R), p)
    kp_star = critical_stiffness(terms["H_r"], terms["P"], options.stability_tol)
    model, data = _sticking_model(h, params, options, L, tip_radius)
    unstable = np.flatnonzero(np.linalg.eigvalsh(terms["H_r"])[:, 0] <= options.stability_tol)
    predicted, measured = np.full(len(unstable), np.nan), np.full(len(unstable), np.nan)
    lo, hi = GROWTH_RANGE
    for m, k in enumerate(unstable):
        stiff = PIN_SERVO * (kp_star[k] if np.isfinite(kp_star[k]) else 100.0) * params.k2
        adr = _start(model, data, ua[k], None, (stiff, PIN_SECONDS))
        predicted[m] = predicted_growth(model, data, terms["Jp"][k], terms["H_r"][k], R[k], L, params.k2)
        p0, q0 = data.qpos[adr : adr + 3].copy(), data.qpos[adr + 3 : adr + 7].copy()
        t, d = [], []
        for n in range(int(round(1.0 / model.opt.timestep))):
            mujoco.mj_step(model, data)
            angle = _turn(q0, data.qpos[adr + 3 : adr + 7])
            d.append(math.hypot(float(np.linalg.norm(data.qpos[adr : adr + 3] - p0)) / L, angle))
            t.append((n + 1) * model.opt.timestep)
            if not math.isfinite(d[-1]) or d[-1] > hi:
                break
        tt, dd = np.array(t), np.array(d)
        inside = (dd >= lo) & (dd <= hi)
        if d and d[-1] > hi and inside.sum() >= 3:
            measured[m] = float(np.polyfit(tt[inside], np.log(dd[inside]), 1)[0])
    _release(model)
    return {"predicted": predicted, "measured": measured, "ratio": measured / predicted}


PUSH_RAMP = 0.2
"""Seconds over which the push of :func:`check_push` rises to its full force ..."""
PUSH_HOLD = 0.3
"""... and is then held."""


def _push(model, data, sample: dict, servo: float, pin: tuple[float, float], force: np.ndarray, mu: float,
          finger_length: float) -> bool:  # fmt: skip
    """Servoed, pinned, released (:func:`_start`), then pushed at the object's centre by
    ``force`` (N, ramped over ``PUSH_RAMP`` s, held ``PUSH_HOLD`` s); returns whether the grasp
    failed: a contact reached its friction limit (``|f_t| >= 0.995 mu f_n``) or was lost, or
    a tendon went slack."""
    mujoco = _mujoco()
    _start(model, data, sample, servo, pin)
    body = model.body("object").id
    tendons = [model.actuator(f"finger{i + 1}_tendon_motor").id for i in range(3)]
    ramp, hold = int(round(PUSH_RAMP / model.opt.timestep)), int(round(PUSH_HOLD / model.opt.timestep))
    f6 = np.zeros(6)
    failed = False
    for step in range(ramp + hold):
        data.xfrc_applied[body, :3] = force * min(1.0, (step + 1) / ramp)
        mujoco.mj_step(model, data)
        if step < ramp // 2:
            continue
        if data.ncon < 3 or (data.actuator_force[tendons] <= 1e-9).any():
            failed = True
        for c in range(data.ncon):
            mujoco.mj_contactForce(model, data, c, f6)
            if f6[0] > 0 and math.hypot(f6[1], f6[2]) >= 0.995 * mu * f6[0]:
                failed = True
        if failed:
            break
    data.xfrc_applied[body] = 0.0
    return failed


def check_push(
    hand: Hand | HandDesign,
    params: ManipulationParams = SYMMETRIC_PARAMS,
    options: ModelOptions = DEFAULT_OPTIONS,
    grid: PoseGrid | str = "paper",
    *,
    samples: int = 20,
    kp: float = 400.0,
    seed: int = 0,
    finger_length: float = DEFAULT_FINGER_LENGTH,
    factors: tuple[float, ...] = (0.8, 1.2),
    tip_radius: float = TIP_RADIUS,
) -> dict[float, np.ndarray]:
    """The disturbance margins (:mod:`handsynth.model.stability`, docs/model.md S11-S12; with pads
    :func:`handsynth.model.rolling.rolling_stability`, M10) against MuJoCo: each of ``samples``
    under-actuated poses that servos of ``kp`` k2 hold (``kp* < kp``) is pushed at the object's
    centre, in the predicted weakest direction, by ``factor`` times the predicted force margin.

    Returns
    -------
    dict
        Factor -> (m,) bool array: the grasp failed (a contact slipped or was lost, a tendon
        went slack). The prediction: held below 1, failed above. Key ``0.0`` is the control,
        the same run without a push: a pose that fails it (MuJoCo's soft contacts put it past
        ``0.995 mu`` unpushed, where the model leaves it a friction margin of a few per cent)
        tests nothing, and callers leave it out.
    """
    _mujoco()  # the interop extra, or one line saying what to install
    from ..model.rolling import rolling_stability
    from ..model.stability import grasp_stability

    h, L, _, _, ua = _prepare(hand, params, options, grid, samples, seed, finger_length, oversample=4)
    margins = rolling_stability if h.has_pads else grasp_stability  # with pads: M10
    st = margins(h, params, options, *_model_poses(ua, L), kp=kp)
    pick = np.flatnonzero(st.held(kp) & (st.force_margin_servo > 0))[:samples]
    model, data = _sticking_model(h, params, options, L, tip_radius)
    K = kp * params.k2
    out = {}
    for f in (0.0, *factors):
        failed = np.empty(len(pick), bool)
        for m, k in enumerate(pick):
            push = f * st.force_margin_servo[k] * params.k2 / L * st.weakest_force_servo[k]  # N
            failed[m] = _push(model, data, ua[k], K, (PIN_SERVO * K, PIN_SECONDS), push, params.mu, L)
        out[f] = failed
    _release(model)
    return out


DRIFT_PLOT_FLOOR = -1.0
"""The drift plot's friction-margin axis starts here; poses further outside a cone (margins
down to -20 and beyond) are drawn at it."""


def plot_drift(check: MujocoCheck, path: str) -> None:
    """:func:`drift_figure`, written atomically to ``path`` (.png or .pdf)."""
    import matplotlib.pyplot as plt

    from ..io import atomic_path

    fig = drift_figure(check)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.rsplit(".", 1)[-1], dpi=130)
    plt.close(fig)


def drift_figure(check: MujocoCheck):
    """Drift against friction margin, one colour per group (log drift); margins below
    :data:`DRIFT_PLOT_FLOOR` drawn at it. A matplotlib ``Figure``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2), constrained_layout=True)
    clipped = 0
    for g, colour in zip(check.groups, ("tab:blue", "tab:red", "tab:green", "tab:purple"), strict=False):
        x = np.where(np.isfinite(g.margin), g.margin, np.nan)
        y = np.clip(g.drift, 1e-6, 10.0)
        low = x < DRIFT_PLOT_FLOOR  # far outside a cone: drawn at the left edge, not stretching the axis
        clipped += int(low.sum())
        xs = np.where(low, DRIFT_PLOT_FLOOR, x)
        ax.scatter(xs[~low], y[~low], s=14, c=colour, alpha=0.7, label=f"{g.name} ({g.held_share:.0%} held)")
        if low.any():
            ax.scatter(xs[low], y[low], s=22, marker="<", c=colour, alpha=0.7)
        n_pull = int(np.sum(~np.isfinite(g.margin)))
        if n_pull:
            ax.scatter(np.full(n_pull, DRIFT_PLOT_FLOOR), y[~np.isfinite(g.margin)], s=14, marker="x", c=colour,
                       alpha=0.7)  # fmt: skip
    if clipped:
        ax.scatter([], [], s=22, marker="<", c="0.4", label=f"margin below {DRIFT_PLOT_FLOOR:g} ({clipped} poses)")
    ax.axhline(HOLD_DRIFT, color="k", lw=0.8, ls="--", label="held: drift < 1 % L (and < 2°)")
    ax.axvline(0.0, color="0.5", lw=0.8)
    ax.set_yscale("log")
    ax.set_xlabel("friction margin  min_i (mu - |f_t| / f_n)")
    after = f"{check.settle:g} s" + (f" (servos {check.hold:g} s)" if check.hold is not None else "")
    ax.set_ylabel(f"object drift after {after} / finger length")
    ax.set_title(f"MuJoCo: {check.hand_name}")
    ax.legend(fontsize=8, loc="best")
    return fig
