"""The fast engine's stability: :func:`handsynth.model.stability.grasp_stability` on the
under-actuated poses of a workspace result, in compiled kernels (``stability_kernels``).

Same inputs, same decisions (``stable``, ``held``) and the same numbers to rounding as the
reference; the smallest eigenvalue and its mode only with ``detail`` (a second 6 x 6
eigenproblem per pose).
"""

from __future__ import annotations

import numpy as np

from ..design import HandDesign, ManipulationParams, ModelOptions, renamed_keywords
from ..grid import PoseGrid
from ..hands.hand import Hand
from ..model.kinematics import as_hand, contact_normals, contact_points
from ..model.stability import CONE_ANGLES, CONE_REFINE, Stability, check_servo_stiffness
from ._numba_cache import call, compile_notice, stability_kernels
from .packing import _MODES, pack_geometry

__all__ = ["grasp_stability_fast", "COMPILE_SECONDS"]

BLOCK = 32
"""Poses per parallel task."""
COMPILE_SECONDS = 20
"""About how long the stability kernel's first compile takes on the 2-core development VM (17 s measured)."""


def _cone_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Cosines and sines of the cone search's first grid and of the finer grids' offsets,
    as :func:`handsynth.model.stability._cone_distance` places them."""
    step = 2 * np.pi / CONE_ANGLES
    first = np.arange(CONE_ANGLES) * step
    fine = np.array([np.linspace(-step / 16**k, step / 16**k, 33) for k in range(CONE_REFINE + 1)])
    return np.cos(first), np.sin(first), np.cos(fine), np.sin(fine)


@renamed_keywords
def grasp_stability_fast(
    hand: Hand | HandDesign,
    params: ManipulationParams,
    options: ModelOptions,
    grid: PoseGrid,
    pose_index: np.ndarray,
    kp: float | None = None,
    detail: bool = False,
) -> Stability:
    """Stability, ``kp*`` and margins (docs/model.md S1-S12) of under-actuated poses.

    Parameters
    ----------
    hand : Hand or HandDesign
    params : ManipulationParams
    options : ModelOptions
    grid : PoseGrid
    pose_index : (n,) int array
        Grid indices of poses in the under-actuated workspace of ``params`` (the fast
        engine's ``kinematics.pose_index[under]``).
    kp : float, optional
        ``kp`` (units of ``k2``, > 0) for the position-control margins.
    detail : bool
        Also the smallest eigenvalue of ``H_r`` and its mode (else NaN): a second 6 x 6
        eigenproblem per pose, about as long as the rest.

    Returns
    -------
    Stability
        ``equilibrium`` true where the pose solved (all, for under-actuated poses);
        eigenvalues and ``kp*`` in units of ``k2``, margins in
        units of ``k2 / L`` (forces) and ``k2`` (moments), as the reference gives them.
    """
    if kp is not None:
        kp = check_servo_stiffness(kp)
    sk = stability_kernels()
    h = as_hand(hand)
    h.refuse_pads("the stability model")
    geo = pack_geometry(h, options)
    offsets = np.ascontiguousarray(contact_points(h, np.zeros((grid.n_orientations, 3)), grid.rotations))
    normals = np.ascontiguousarray(contact_normals(h, grid.rotations, offsets))
    idx = np.ascontiguousarray(pose_index, dtype=np.int64)
    servo = 0.0 if kp is None else kp  # the kernel's: 0 for none
    par = np.zeros(sk.NPAR)
    par[sk.P_TR], par[sk.P_KR], par[sk.P_MU] = params.Tr, params.Kr, params.mu
    par[sk.P_TOL], par[sk.P_KP], par[sk.P_DETAIL] = options.stability_tol, servo, float(bool(detail))
    res = np.empty((len(idx), sk.NRES))
    cos0, sin0, cosf, sinf = _cone_tables()
    with compile_notice("the fast engine's stability kernel", COMPILE_SECONDS):
        call(sk.stability, geo, _MODES[options.theta1_mode], np.ascontiguousarray(grid.positions), offsets,
             normals, idx, par, cos0, sin0, cosf, sinf, BLOCK, res)  # fmt: skip
    margin, held = res[:, sk.R_MARGIN : sk.R_MARGIN + 5], res[:, sk.R_SERVO : sk.R_SERVO + 5]
    kp_star = res[:, sk.R_KP].copy()
    out = {
        "equilibrium": ~np.isnan(kp_star), "stable": res[:, sk.R_STABLE] == 1.0,
        "min_eigenvalue": res[:, sk.R_EIG].copy(), "mode": res[:, sk.R_MODE : sk.R_MODE + 6].copy(),
        "kp_star": kp_star, "force_margin": margin[:, 0].copy(), "moment_margin": margin[:, 1].copy(),
        "weakest_force": margin[:, 2:5].copy(),
    }  # fmt: skip
    if servo > 0:
        out.update(force_margin_servo=held[:, 0].copy(), moment_margin_servo=held[:, 1].copy(),
                   weakest_force_servo=held[:, 2:5].copy())  # fmt: skip
    return Stability(kp=kp, **out)
