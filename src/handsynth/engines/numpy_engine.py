"""The reference engine: the model written plainly in vectorized NumPy.

It evaluates the grid in fixed-size chunks of poses, so its memory stays bounded whatever
the grid size; per chunk it solves the fingers' inverse kinematics for every pose and
runs the Jacobians and the equilibrium solve on the kinematic poses only.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np

from ..design import HandDesign, ManipulationParams, ModelOptions
from ..grid import PoseGrid
from ..hands.hand import Hand
from ..model import jacobian as jac
from ..model import statics
from ..model.kinematics import as_hand, solve_fingers
from .result import Kinematics, WorkspaceResult, make_results

__all__ = ["evaluate", "DEFAULT_CHUNK"]

DEFAULT_CHUNK = 1 << 16
"""Poses per chunk: about 60 MB of temporaries."""


def evaluate(
    design: HandDesign | Hand,
    params_list: Sequence[ManipulationParams],
    grid: PoseGrid,
    options: ModelOptions,
    *,
    detail: bool = True,
    chunk: int = DEFAULT_CHUNK,
    progress: Callable[[int, int], None] | None = None,
) -> list[WorkspaceResult]:
    """Evaluate one geometry for several sets of manipulation parameters.

    Parameters
    ----------
    design : HandDesign
    params_list : sequence of ManipulationParams
        Evaluated on the same kinematics.
    grid : PoseGrid
    options : ModelOptions
    detail : bool
        Keep joint angles, actuation torques, ``det J_a`` and ``kappa``.
    chunk : int
        Poses per chunk.
    progress : callable(done, total), optional
        Called after each chunk.

    Returns
    -------
    list of WorkspaceResult, one per ``params_list`` entry.
    """
    t0 = time.perf_counter()
    hand = as_hand(design)  # the paper's hand is one general hand (exactly: hand.py)
    n_par = len(params_list)
    idx_parts, q_parts, fa_parts, kappa_parts = [], [], [], []
    ua_parts: list[list[np.ndarray]] = [[] for _ in range(n_par)]
    torque_parts: list[list[np.ndarray]] = [[] for _ in range(n_par)]
    tau_parts: list[list[np.ndarray]] = [[] for _ in range(n_par)]
    det_parts: list[list[np.ndarray]] = [[] for _ in range(n_par)]
    total = grid.n_poses
    for start in range(0, total, chunk):
        stop = min(start + chunk, total)
        p, R = grid.poses(start, stop)
        sol = solve_fingers(hand, options, p, R)
        kin = np.flatnonzero(sol.kinematic)
        p, c, b, q, n_out = p[kin], sol.c[kin], sol.b[kin], sol.q[kin], sol.normal[kin]
        Jf = jac.finger_jacobians(hand, q, b, c, sol.w[kin])
        fully = (np.abs(np.linalg.det(Jf)) >= options.finger_tol).all(axis=1)
        fa = np.flatnonzero(fully)
        G = jac.finger_wrenches(Jf[fa])
        JT = jac.system_jacobian_T(G, c[fa])
        idx_parts.append(start + kin)
        fa_parts.append(fully)
        if detail:
            kappa = np.full(len(kin), np.nan)
            kappa[fa] = jac.condition_number(JT)
            q_parts.append(q)
            kappa_parts.append(kappa)
        for k, prm in enumerate(params_list):
            st = statics.under_actuated_statics(prm, options, JT, G, q[fa], -n_out[fa], hand.spring_scales)
            ua, tau, det = st["ok"], st["tau_a"], st["det_Ja"]
            ua_full = np.zeros(len(kin), dtype=bool)
            ua_full[fa] = ua
            tau_full = np.full((len(kin), 6), np.nan)
            tau_full[fa] = tau
            det_full = np.full(len(kin), np.nan)
            det_full[fa] = det
            ua_parts[k].append(ua_full)
            torque_parts[k].append(np.abs(tau_full).max(axis=1))
            if detail:
                tau_parts[k].append(tau_full)
                det_parts[k].append(det_full)
        if progress is not None:
            progress(stop, total)
    kinematics = Kinematics(
        pose_index=np.concatenate(idx_parts).astype(np.int64),
        fully=np.concatenate(fa_parts),
        q=np.concatenate(q_parts) if detail else None,
        kappa_source=np.concatenate(kappa_parts) if detail else None,
    )
    seconds = time.perf_counter() - t0
    cat = np.concatenate
    return make_results(
        "numpy", design, list(params_list), grid, options, kinematics,
        [cat(u) for u in ua_parts], [cat(t) for t in torque_parts],
        [cat(t) for t in tau_parts] if detail else None, [cat(d) for d in det_parts] if detail else None, seconds,
    )  # fmt: skip
