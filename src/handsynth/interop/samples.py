"""Workspace poses with their statics, for other tools to check (``--samples``, the
Pinocchio tests and the MuJoCo check).

Every quantity is recomputed pose by pose with the reference functions (``kinematics``,
``jacobian``, ``statics``), in SI units: lengths in metres (model lengths times
``finger_length``), torques in N m (``k2`` in N m/rad), forces in N.
"""

from __future__ import annotations

import numpy as np

from .. import jacobian as jac
from ..design import DEFAULT_OPTIONS, SYMMETRIC_PARAMS, HandDesign, ManipulationParams, ModelOptions, ParameterError
from ..engines.numpy_engine import under_actuated_statics
from ..grid import PoseGrid, get_grid
from ..hand import Hand
from ..kinematics import as_hand, solve_fingers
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


def pose_statics(
    hand: Hand | HandDesign,
    params: ManipulationParams,
    options: ModelOptions,
    p: np.ndarray,
    R: np.ndarray,
) -> dict[str, np.ndarray]:
    """The model's statics at given object poses (model units; torques with ``params.k2``).

    Parameters
    ----------
    p : (n, 3) array
    R : (n, 3, 3) array

    Returns
    -------
    dict of arrays, each with the poses first: ``q`` (n, 3, 3), ``c`` (n, 3, 3), ``b``,
    ``G`` (n, 3, 3, 3) the force parts ``g_ij`` (eq. 5), ``tau_a`` (n, 6) (eq. 12; NaN where
    ``J_a`` or a ``J_fi`` is singular), ``tau`` (n, 3, 3) (eq. 8), ``f`` (n, 3, 3) (eq. 6),
    ``n_in`` (n, 3, 3) inward normals, and the flags ``kinematic``, ``fully``, ``under`` (n,)
    and ``margin`` (n,).
    """
    h = as_hand(hand)
    sol = solve_fingers(h, options, p, R)
    n = len(p)
    kin = sol.kinematic
    q = np.where(kin[:, None, None], sol.q, np.nan)
    out = {
        "q": q, "c": sol.c, "b": sol.b, "n_in": -sol.normal, "kinematic": kin,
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
    st = under_actuated_statics(params, options, JT, G, sol.q[k], n_in, h.spring_scales)  # the engine's chain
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
