"""Workspace poses with their statics, for other tools to check (``--samples``, the
Pinocchio tests and the MuJoCo check).

Every quantity is recomputed pose by pose with the reference functions (``kinematics``,
``jacobian``, ``statics``), in SI units: lengths in metres (model lengths times
``finger_length``), torques in N m (``k2`` in N m/rad), forces in N.
"""

from __future__ import annotations

import numpy as np

from ..design import DEFAULT_OPTIONS, SYMMETRIC_PARAMS, HandDesign, ManipulationParams, ModelOptions, ParameterError
from ..grid import PoseGrid, get_grid
from ..hands.hand import Hand
from ..model.statics import pose_statics
from .export import DEFAULT_FINGER_LENGTH, check_finger_length

__all__ = ["pose_statics", "workspace_samples", "SAMPLE_KEYS"]

SAMPLE_KEYS = {
    "p": "object position, palm frame, m (3)",
    "R": "object rotation, object to palm frame (3 x 3, rows)",
    "q": "joint angles theta_ij, rad, finger-major (9)",
    "contacts": "contact points c_i, palm frame, m (3 x 3, finger-major)",
    "forces": "fingertip force of finger i on the object, palm frame, N (3 x 3)",
    "torques": "joint torques tau_ij = actuation + spring, N m, finger-major (9)",
    "actuation": "actuator torques (a_tau_i1, a_tau_i2) per finger, N m (6); a_tau_i2 is the tendon's",
    "kinematic": "in the kinematic workspace",
    "fully_actuated": "in the fully actuated workspace",
    "under_actuated": "in the under-actuated workspace",
    "friction_margin": "min over fingers of mu - |f_t| / f_n (negative: outside a cone; -inf: pulls)",
}


def workspace_samples(
    hand: Hand | HandDesign,
    n: int,
    params: ManipulationParams = SYMMETRIC_PARAMS,
    options: ModelOptions = DEFAULT_OPTIONS,
    grid: PoseGrid | str = "paper",
    *,
    kind: str = "under_actuated",
    seed: int = 0,
    finger_length: float = DEFAULT_FINGER_LENGTH,
    result=None,
) -> list[dict[str, object]]:
    """``n`` poses drawn (seeded, without replacement) from one workspace, with their statics.

    Parameters
    ----------
    kind : {"under_actuated", "fully_actuated", "fully_not_under"}
        The workspace drawn from; ``fully_not_under``: fully actuated poses outside the
        under-actuated workspace.
    result : WorkspaceResult, optional
        A result of this hand, params, options and grid, if already computed.

    Returns
    -------
    list of dict
        One per pose, keys :data:`SAMPLE_KEYS` (plain lists and floats, JSON-ready). Fewer
        than ``n`` where the workspace holds fewer poses.

    Raises
    ------
    ParameterError
        The workspace is empty, or ``n`` < 1.
    """
    from ..engines import workspace

    L = check_finger_length(finger_length)
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ParameterError(f"samples = {n!r} is outside the allowed range [1, inf)")
    if kind not in ("under_actuated", "fully_actuated", "fully_not_under"):
        raise ParameterError(f"kind = {kind!r} is not one of: under_actuated, fully_actuated, fully_not_under")
    g = get_grid(grid) if isinstance(grid, str) else grid
    res = result if result is not None else workspace(hand, params, g, options, detail=False)
    if kind == "fully_not_under":
        pool = np.setdiff1d(res.pose_indices("fully_actuated"), res.pose_indices("under_actuated"))
    else:
        pool = res.pose_indices(kind)
    if len(pool) == 0:
        label = kind.replace("_", " ").replace("fully not under", "fully actuated but not under-actuated")
        raise ParameterError(f"the {label} workspace of this hand is empty on the {g.name} grid: nothing to sample")
    rng = np.random.default_rng(seed)
    pick = np.sort(rng.choice(pool, size=min(int(n), len(pool)), replace=False))
    no = g.n_orientations
    p, R = g.positions[pick // no], g.rotations[pick % no]
    st = pose_statics(hand, params, options, p, R)
    out = []
    for m in range(len(pick)):
        out.append({
            "pose_index": int(pick[m]),
            "p": (p[m] * L).tolist(),
            "R": R[m].tolist(),
            "q": st["q"][m].reshape(9).tolist(),
            "contacts": (st["c"][m] * L).tolist(),
            "forces": (st["f"][m] / L).tolist(),
            "torques": st["tau"][m].reshape(9).tolist(),
            "actuation": (st["tau_a"][m]).tolist(),
            "kinematic": bool(st["kinematic"][m]),
            "fully_actuated": bool(st["fully"][m]),
            "under_actuated": bool(st["under"][m]),
            "friction_margin": float(st["margin"][m]),
        })  # fmt: skip
    return out
