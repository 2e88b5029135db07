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
from dataclasses import dataclass, field

import numpy as np

from ..design import DEFAULT_OPTIONS, SYMMETRIC_PARAMS, HandDesign, ManipulationParams, ModelOptions, ParameterError
from ..grid import PoseGrid, get_grid
from ..hand import Hand
from ..kinematics import as_hand
from .export import DEFAULT_FINGER_LENGTH, TIP_RADIUS, check_finger_length, to_mjcf
from .samples import workspace_samples

__all__ = ["HOLD_DRIFT", "HOLD_ANGLE", "GroupResult", "MujocoCheck", "check_mujoco", "simulate_pose"]

HOLD_DRIFT = 0.01
"""A pose is held when the object moves less than this share of the finger length ..."""
HOLD_ANGLE = math.radians(2.0)
"""... and turns less than this (rad)."""
SETTLE = 0.1
"""Simulated seconds per pose."""


@dataclass
class GroupResult:
    """One group's poses: drift (finger lengths), rotation (rad), friction margin, held flags."""

    name: str
    drift: np.ndarray
    angle: np.ndarray
    margin: np.ndarray
    held: np.ndarray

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
    hand_name: str
    groups: list[GroupResult] = field(default_factory=list)
    settle: float = SETTLE
    finger_length: float = DEFAULT_FINGER_LENGTH

    def table(self) -> str:
        rows = [f"{'group':<34}{'poses':>6}{'held':>8}{'median drift':>15}{'median turn':>13}"]
        for g in self.groups:
            rows.append(f"{g.name:<34}{g.n:>6}{g.held_share:>8.0%}{g.median_drift:>14.2%}L"
                        f"{math.degrees(g.median_angle):>12.2f}°")  # fmt: skip
        return "\n".join(rows)


def _mujoco():
    try:
        import mujoco
    except ImportError:  # pragma: no cover - the extra is installed by make test
        raise ParameterError("the MuJoCo check needs mujoco: pip install 'handsynth[interop]'") from None
    return mujoco


def _check_sphere(hand: Hand) -> None:
    """The MJCF object is a sphere with central normals: refuse hands it cannot represent."""
    ct, nm = hand.contact_array, hand.normal_array
    r = np.linalg.norm(ct, axis=1)
    if np.ptp(r) > 1e-9 * max(r.max(), 1.0) or not np.allclose(nm, ct / r[:, None], atol=1e-9):
        raise ParameterError(
            f"hand {hand.name!r}: the MuJoCo check models the object as a sphere, so its contacts must lie on one "
            "sphere about the object's origin with normals through it"
        )


def simulate_pose(model, data, sample: dict, settle: float, finger_length: float) -> tuple[float, float]:
    """Put the model in ``sample``'s pose, apply its actuation, run ``settle`` s; returns the
    object's drift (finger lengths) and rotation (rad)."""
    mujoco = _mujoco()
    mujoco.mj_resetData(model, data)
    q = np.asarray(sample["q"]).reshape(3, 3)
    for i in range(3):
        for j in range(3):
            data.qpos[model.joint(f"finger{i + 1}_joint{j + 1}").qposadr[0]] = q[i, j]
    adr = model.joint("object_joint").qposadr[0]
    p0 = np.asarray(sample["p"], dtype=float)
    quat0 = np.empty(4)
    mujoco.mju_mat2Quat(quat0, np.asarray(sample["R"], dtype=float).reshape(9))
    data.qpos[adr : adr + 3] = p0
    data.qpos[adr + 3 : adr + 7] = quat0
    ta = np.asarray(sample["actuation"], dtype=float)
    for i in range(3):
        data.ctrl[model.actuator(f"finger{i + 1}_motor1").id] = ta[2 * i]
        data.ctrl[model.actuator(f"finger{i + 1}_tendon_motor").id] = max(ta[2 * i + 1], 0.0)  # a tendon pulls
    mujoco.mj_forward(model, data)
    for _ in range(int(round(settle / model.opt.timestep))):
        mujoco.mj_step(model, data)
    p1 = data.qpos[adr : adr + 3].copy()
    quat1 = data.qpos[adr + 3 : adr + 7].copy()
    dot = abs(float(np.dot(quat0, quat1)) / (np.linalg.norm(quat0) * np.linalg.norm(quat1)))
    angle = 2.0 * math.acos(min(1.0, dot))
    drift = float(np.linalg.norm(p1 - p0)) / finger_length
    if not (math.isfinite(drift) and math.isfinite(angle)):  # the simulation blew up: not held
        return math.inf, math.pi
    return drift, angle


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
    progress=None,
) -> MujocoCheck:
    """Simulate ``samples`` under-actuated poses and as many fully actuated poses outside the
    under-actuated workspace (where ``J_a`` is solvable), and measure the drift of each.

    Returns
    -------
    MujocoCheck
        Groups ``under-actuated workspace`` and ``fully actuated, not under``.
    """
    mujoco = _mujoco()
    from ..engines import workspace

    h = as_hand(hand)
    _check_sphere(h)
    L = check_finger_length(finger_length)
    if not (isinstance(settle, int | float) and 0.0 < settle <= 10.0):
        raise ParameterError(f"settle = {settle!r} is outside the allowed range (0, 10] (seconds)")
    g = get_grid(grid) if isinstance(grid, str) else grid
    res = workspace(h, params, g, options, detail=False)
    ua = workspace_samples(h, samples, params, options, g, seed=seed, finger_length=L, result=res)
    try:
        # oversample: poses whose J_a is singular have no actuation to apply
        pool = workspace_samples(h, 4 * samples, params, options, g, kind="fully_not_under", seed=seed,
                                 finger_length=L, result=res)  # fmt: skip
    except ParameterError:
        pool = []
    fail = [s for s in pool if all(math.isfinite(x) for x in s["actuation"])][:samples]
    model = mujoco.MjModel.from_xml_string(to_mjcf(h, params, options, finger_length=L, tip_radius=tip_radius))
    data = mujoco.MjData(model)
    out = MujocoCheck(hand_name=h.name, settle=settle, finger_length=L)
    total, done = len(ua) + len(fail), 0
    for name, group in (("under-actuated workspace", ua), ("fully actuated, not under-actuated", fail)):
        drift, angle = np.empty(len(group)), np.empty(len(group))
        for m, s in enumerate(group):
            drift[m], angle[m] = simulate_pose(model, data, s, settle, L)
            done += 1
            if progress is not None:
                progress(done, total)
        margin = np.array([s["friction_margin"] for s in group], dtype=float)
        held = (drift < HOLD_DRIFT) & (angle < HOLD_ANGLE)
        out.groups.append(GroupResult(name, drift, angle, margin, held))
    return out


def plot_drift(check: MujocoCheck, path: str) -> None:
    """Drift against friction margin, one colour per group (log drift), written atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..io import atomic_path

    fig, ax = plt.subplots(figsize=(6.4, 4.2), constrained_layout=True)
    for g, colour in zip(check.groups, ("tab:blue", "tab:red"), strict=False):
        x = np.where(np.isfinite(g.margin), g.margin, np.nan)
        y = np.clip(g.drift, 1e-6, 10.0)
        ax.scatter(x, y, s=14, c=colour, alpha=0.7, label=f"{g.name} ({g.held_share:.0%} held)")
        n_pull = int(np.sum(~np.isfinite(g.margin)))
        if n_pull:
            ax.scatter(np.full(n_pull, np.nanmin(x) if np.isfinite(np.nanmin(x)) else -1.0), y[~np.isfinite(g.margin)],
                       s=14, marker="x", c=colour, alpha=0.7)  # fmt: skip
    ax.axhline(HOLD_DRIFT, color="k", lw=0.8, ls="--", label="held: drift < 1 % L (and < 2°)")
    ax.axvline(0.0, color="0.5", lw=0.8)
    ax.set_yscale("log")
    ax.set_xlabel("friction margin  min_i (mu - |f_t| / f_n)")
    ax.set_ylabel(f"object drift after {check.settle:g} s / finger length")
    ax.set_title(f"MuJoCo: {check.hand_name}")
    ax.legend(fontsize=8, loc="best")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.rsplit(".", 1)[-1], dpi=130)
    plt.close(fig)
