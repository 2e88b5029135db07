"""The manipulation model's paths in MuJoCo (issue 22): the same actuator commands on the
exported MJCF, with position servos and the hand's couplings (equality constraints and a
coupling tendon per geared motor, :func:`~handsynth.interop.to_mjcf`), and the object's
trajectory against the prediction.

Per path: the model's start grasp is placed in MuJoCo, the object pinned for ``PIN_SECONDS``
while the servos (stiffness ``kp k2`` on every tendon and motor, set to the model's commands)
load the soft contacts, then released; the commands then move along the path, linearly within
each step, ``seconds_per_step`` simulated seconds a step (slow: quasi-static). The object's
pose is read at the end of every step and compared with the model's (position over the finger
length; rotation angle). Where the model's path ends for a slip, a slack tendon or an
instability, the commands go on along the last step for ``extra`` steps, and the step at which
MuJoCo's object departs from the model's extrapolated path by more than ``DEPART`` is reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..design import ParameterError
from ..model.kinematics import as_hand
from .export import DEFAULT_FINGER_LENGTH, check_finger_length
from .mujoco_check import (  # noqa: F401 (the contact settings' old home: importable from here too)
    CONTACTS,
    PIN_SECONDS,
    RIGID_SOLREF,
    RIGID_TIMESTEP,
    STIFF_SOLIMP,
    STIFF_SOLREF,
    _check_sphere,
    _mujoco,
    _pinned,
    _place,
    _release,
    _servo,
    _sticking_model,
    _turn,
    set_contacts,
)

__all__ = [
    "ReplayResult",
    "replay_path",
    "replay_table",
    "DEPART",
    "DEPART_ANGLE",
    "SECONDS_PER_STEP",
    "REPLAY_TIP_RADIUS",
    "padded_like",
]

SECONDS_PER_STEP = 0.004
"""Simulated seconds per path step."""
REPLAY_TIP_RADIUS = 0.005
"""Fingertip sphere radius of the replays (finger lengths). The model's contact is a point of the
finger fixed to a point of the object; MuJoCo's tip sphere rolls on the object instead, and the
object's rotation then differs in proportion to the tip's radius (measured on the Model O's spread
path, 18.8 deg of turn: 6.1 deg off at 0.02, 2.6 at 0.01, 1.1 at 0.005; the symmetric hand 1.27 /
0.61 / 0.30 deg). 0.005 is the smallest the exported model's link masses allow."""
DEPART = 0.02
"""MuJoCo's object has departed from the model's path when it is this share of the finger
length away ..."""
DEPART_ANGLE = math.radians(2.0)
"""... or turned this far from it (rad)."""


@dataclass
class ReplayResult:
    """One path in MuJoCo.

    Attributes
    ----------
    hand, path, stop : str
        The hand, the command path and why the model's path ended.
    steps : int
        The model's valid steps.
    pos_error : (steps + 1,) array
        ``|p_mujoco - p_model|`` over the finger length, at every step.
    angle_error : (steps + 1,) array
        Rotation between MuJoCo's object and the model's (rad).
    depart_after : int or None
        Where the model's path ended early: the steps past its end after which MuJoCo's object
        departed from the extrapolated path (None: it did not, within ``extra``).
    extra : int
        Steps run past the model's end.
    hold_pos_error, hold_angle_error : float or None
        With ``replay_path(hold=T)``: the object's distance (finger lengths) and turn (rad) from
        the model's last pose after the last commands were held ``T`` more seconds.
    """

    hand: str
    path: str
    stop: str
    steps: int
    pos_error: np.ndarray
    angle_error: np.ndarray
    depart_after: int | None
    extra: int
    hold_pos_error: float | None = None
    hold_angle_error: float | None = None

    @property
    def max_pos_error(self) -> float:
        return float(self.pos_error.max())

    @property
    def max_angle_error(self) -> float:
        return float(self.angle_error.max())

    def within(self, pos: float = 0.02, angle: float = math.radians(2.0)) -> bool:
        return self.max_pos_error <= pos and self.max_angle_error <= angle


def _actuator_ids(model, actuation) -> list[int]:
    """MuJoCo actuator ids in the order of ``actuation.names`` (to_mjcf's names)."""
    from .export import xml_name

    ids = [model.actuator(f"finger{i + 1}_tendon_motor").id for i in range(3)]
    for m in actuation.motors:
        ids.append(model.actuator(f"finger{m.fingers[0] + 1}_motor1" if m.single else f"{xml_name(m.name)}_motor").id)
    return ids


def replay_path(
    hand,
    traj,
    params,
    options,
    kp: float,
    actuation,
    *,
    path: str = "",
    finger_length: float = DEFAULT_FINGER_LENGTH,
    tip_radius: float = REPLAY_TIP_RADIUS,
    seconds_per_step: float = SECONDS_PER_STEP,
    extra: int = 40,
    name: str | None = None,
    stiff_contacts: bool = False,
    contacts: str | None = None,
    hold: float = 0.0,
) -> ReplayResult:
    """Replay one followed path (:func:`handsynth.manipulate.follow`) in MuJoCo.

    Parameters
    ----------
    traj : Trajectory
        The model's path (its commands, poses and stop).
    kp : float
        The servo stiffness it was followed at (units of ``k2``).
    actuation : Actuation
        Its actuation (the couplings go into the MJCF).
    extra : int
        Steps past the model's end where it ended early (not at the path's end or a limit).
    name : str, optional
        The hand's name in the result (default the hand's own).
    stiff_contacts : bool
        Stiffer MuJoCo contacts (:data:`STIFF_SOLREF`, :data:`STIFF_SOLIMP` on every geom) than
        the export's: near a fold, where the grasp's restoring stiffness goes to zero, the soft
        contacts' compliance moves MuJoCo's equilibrium off the rigid model's and its fold
        earlier (benchmarks/README.md, the Model O's ``t1=0.05@100``).
    contacts : {"export", "stiff", "rigid"}, optional
        The contact setting (:data:`CONTACTS`; default ``"stiff"`` with ``stiff_contacts``, else
        ``"export"``). ``"rigid"`` (ten times finer steps, ten times stiffer contacts) is the
        rigid model's limit: on the lattice's boundary cells the softer settings let the object
        creep off equilibria the model holds (issue 30 item 6), and cost ten times the time.
    hold : float
        Seconds to hold the last commands after the path (``hold_pos_error``,
        ``hold_angle_error``: the object's pose then; 0: not held).
    """
    mujoco = _mujoco()
    h = as_hand(hand)
    _check_sphere(h)
    L = check_finger_length(finger_length)
    if not (isinstance(seconds_per_step, int | float) and 0 < seconds_per_step <= 1):
        raise ParameterError(f"seconds_per_step = {seconds_per_step!r} is outside the allowed range (0, 1]")
    if not (isinstance(hold, int | float) and 0 <= hold <= 100):
        raise ParameterError(f"hold = {hold!r} is outside the allowed range [0, 100] (seconds)")
    kind = contacts if contacts is not None else ("stiff" if stiff_contacts else "export")
    model, data = _sticking_model(h, params, options, L, tip_radius, couplings=actuation)
    set_contacts(model, kind)
    ids = _actuator_ids(model, actuation)
    early = traj.stop != "end of path" and not traj.stop.startswith("limit")
    U = traj.u
    if early and len(U) >= 2:
        U = np.vstack([U, U[-1] + np.outer(np.arange(1, extra + 1), U[-1] - U[-2])])
    adr = _place(model, data, {"q": traj.q[0], "p": traj.p[0] * L, "R": traj.R[0]})
    _servo(model, kp * params.k2)
    data.ctrl[ids] = U[0]
    _pinned(model, data, adr, PIN_SECONDS)
    n_sub = max(1, int(round(seconds_per_step / model.opt.timestep)))
    quat = np.empty(4)
    pos, rot = [data.qpos[adr : adr + 3] / L], [data.qpos[adr + 3 : adr + 7].copy()]
    for k in range(1, len(U)):
        for s in range(1, n_sub + 1):
            data.ctrl[ids] = U[k - 1] + (U[k] - U[k - 1]) * (s / n_sub)
            mujoco.mj_step(model, data)
        pos.append(data.qpos[adr : adr + 3] / L)
        rot.append(data.qpos[adr + 3 : adr + 7].copy())
    held = None
    if hold > 0:
        for _ in range(int(round(hold / model.opt.timestep))):
            mujoco.mj_step(model, data)
        held = (data.qpos[adr : adr + 3] / L, data.qpos[adr + 3 : adr + 7].copy())
    _release(model)
    pos_a = np.array(pos)
    n = len(traj.p)
    pe = np.linalg.norm(pos_a[:n] - traj.p, axis=1)
    ae = np.empty(n)
    for k in range(n):
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(traj.R[k]).reshape(9))
        ae[k] = _turn(quat, rot[k])
    depart = None
    if early and len(U) > n:
        dp = traj.p[-1] - traj.p[-2] if n >= 2 else np.zeros(3)
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(traj.R[-1]).reshape(9))
        for j in range(1, len(U) - n + 1):
            gap = np.linalg.norm(pos_a[n - 1 + j] - (traj.p[-1] + j * dp))
            if gap > DEPART or not np.isfinite(gap) or _turn(quat, rot[n - 1 + j]) > DEPART_ANGLE + ae[-1]:
                depart = j
                break
    hp = ha = None
    if held is not None:
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(traj.R[-1]).reshape(9))
        hp, ha = float(np.linalg.norm(held[0] - traj.p[-1])), _turn(quat, held[1])
    return ReplayResult(hand=name or h.name, path=path, stop=traj.stop, steps=traj.steps, pos_error=pe, angle_error=ae,
                        depart_after=depart, extra=extra if early else 0, hold_pos_error=hp,
                        hold_angle_error=ha)  # fmt: skip


def padded_like(hand, tip_radius: float):
    """The hand whose MuJoCo model is the replay of ``hand`` (point contacts) with tip spheres of
    ``tip_radius``: pads of that radius (finger lengths) on an object ``tip_radius`` smaller, its
    contacts moved in along their normals, so that the pads' centres are ``hand``'s fingertips
    (the same joint angles at every pose). A :class:`~handsynth.hands.hand.Hand` whose pads roll
    (docs/model.md M7-M8)."""
    from dataclasses import replace

    h = as_hand(hand)
    _check_sphere(h)
    rho = float(np.linalg.norm(h.contact_array[0]))
    ct = h.contact_array * (rho - tip_radius) / rho
    return replace(h, contacts=tuple(map(tuple, ct)), design=None).with_pads(tip_radius)


def replay_table(results: list[ReplayResult]) -> str:
    """A Markdown table of replays."""
    lines = ["| hand | path | model steps | stop | max error (L) | max error (deg) | MuJoCo departs after |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in results:
        dep = "—" if not r.extra else (f"{r.depart_after} steps" if r.depart_after is not None else f"> {r.extra}")
        lines.append(f"| {r.hand} | `{r.path}` | {r.steps} | {r.stop} | {r.max_pos_error:.4f} | "
                     f"{math.degrees(r.max_angle_error):.2f} | {dep} |")  # fmt: skip
    return "\n".join(lines)
