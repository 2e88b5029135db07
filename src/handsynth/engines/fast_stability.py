"""The fast engine's stability: :func:`handsynth.model.stability.grasp_stability` on the
under-actuated poses of a workspace result, in compiled kernels (``stability_kernels``), and for
a hand with pads :func:`handsynth.model.rolling.rolling_stability` (M9-M10, ``rolling_kernels``).

Same inputs, same decisions (``stable``, ``held``) and the same numbers to rounding as the
reference (with pads, to the reference's differences' error: it takes M9's terms by central
differences, the kernel in closed form, M9a); the smallest eigenvalue and its mode only with
``detail`` (a second 6 x 6 eigenproblem per pose).
"""

from __future__ import annotations

import numpy as np

from ..design import HandDesign, ManipulationParams, ModelOptions, renamed_keywords
from ..grid import PoseGrid
from ..hands.hand import Hand
from ..model.kinematics import as_hand, contact_normals, contact_points
from ..model.rolling import rolling_surface
from ..model.stability import CONE_ANGLES, CONE_REFINE, Stability, check_servo_stiffness
from ._numba_cache import call, compile_notice, object_kernels, rolling_kernels, stability_kernels
from .packing import _MODES, pack_geometry

__all__ = ["grasp_stability_fast", "rolling_terms_fast", "COMPILE_SECONDS"]

BLOCK = 32
"""Poses per parallel task."""
COMPILE_SECONDS = 20
"""About how long the stability kernel's first compile takes on the 2-core development VM (17 s measured)."""
ROLLING_COMPILE_SECONDS = 15
"""The same for the rolling pads' kernel."""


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
    rolling: bool | None = None,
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
    rolling : bool, optional
        M9-M10's kernel (the contacts roll), default where the hand has pads; at ``r = 0`` it
        gives S7-S12's numbers (the tests' check of M9a).

    Returns
    -------
    Stability
        ``equilibrium`` true where the pose solved (all, for under-actuated poses);
        eigenvalues and ``kp*`` in units of ``k2``, margins in
        units of ``k2 / L`` (forces) and ``k2`` (moments), as the reference gives them
        (:func:`~handsynth.model.stability.grasp_stability`, or with pads
        :func:`~handsynth.model.rolling.rolling_stability`).
    """
    if kp is not None:
        kp = check_servo_stiffness(kp)
    sk = stability_kernels()
    h = as_hand(hand)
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
    positions = np.ascontiguousarray(grid.positions)
    if h.has_pads if rolling is None else rolling:  # the contacts roll (M9-M10)
        surface = rolling_surface(h, object_kernels())
        own = surface.states(h.contact_array, h.normal_array)[None]
        kt = surface.kernel_terms(own, h.tip_radii)
        if np.any(kt["T"]):  # a shape's moves, turned to each orientation's world frame (R4)
            T = np.ascontiguousarray(np.einsum("mxa,iab,myb->mixy", grid.rotations, kt["T"][0], grid.rotations))
        else:  # the sphere's: zeros, C-ordered as a shape's (one compiled specialization, not two)
            T = np.zeros((len(offsets), 3, 3, 3))
        with compile_notice("the fast engine's rolling stability kernel", ROLLING_COMPILE_SECONDS):
            call(rolling_kernels().rolling_stability, geo, _MODES[options.theta1_mode], positions, offsets, normals,
                 idx, kt["rho"], kt["coef"], T, kt["own"], par, cos0, sin0, cosf, sinf, BLOCK, res)  # fmt: skip
    else:
        with compile_notice("the fast engine's stability kernel", COMPILE_SECONDS):
            call(sk.stability, geo, _MODES[options.theta1_mode], positions, offsets, normals, idx, par, cos0, sin0,
                 cosf, sinf, BLOCK, res)  # fmt: skip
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


def rolling_terms_fast(hand: Hand | HandDesign, params: ManipulationParams, options: ModelOptions, p: np.ndarray,
                       R: np.ndarray, contacts: np.ndarray | None = None) -> dict[str, np.ndarray]:  # fmt: skip
    """M9a's closed-form terms at ``n`` poses ``p`` (n, 3), ``R`` (n, 3, 3) of a hand (pads or
    none), at the static actuation (eq. 12, units of ``k2``), by the rolling kernel: ``K``
    (n, 6, 6), ``H`` its symmetric part, ``dlam`` (n, 3, 3, 6), ``lam`` (n, 3, 3), ``tau_a``
    (n, 6) and ``Jp`` (n, 9, 6) as :func:`handsynth.model.rolling.rolling_hessian` with
    ``forces`` gives them, and ``ok`` (n,) where the fingers solved and ``J_a`` is regular.
    ``contacts`` (n, 3, 3): each pose's contact states (object frame: on the sphere the directions, on
    a shape the points, R1), default the hand's."""
    sk, h = stability_kernels(), as_hand(hand)
    p = np.ascontiguousarray(p, dtype=float).reshape(-1, 3)
    R = np.ascontiguousarray(R, dtype=float).reshape(-1, 3, 3)
    n = len(p)
    surface = rolling_surface(h, object_kernels())
    own = surface.states(h.contact_array, h.normal_array)
    nu = np.broadcast_to(own, (n, 3, 3)) if contacts is None else np.reshape(contacts, (n, 3, 3))
    par = np.zeros(sk.NPAR)
    par[sk.P_TR], par[sk.P_KR], par[sk.P_MU], par[sk.P_TOL] = params.Tr, params.Kr, params.mu, options.stability_tol
    kt = surface.kernel_terms(np.array(nu, dtype=float), h.tip_radii, R)
    out = {"ok": np.zeros(n, bool), "K": np.empty((n, 6, 6)), "dlam": np.empty((n, 3, 3, 6)),
           "lam": np.empty((n, 3, 3)), "tau_a": np.empty((n, 6)), "Jp": np.empty((n, 9, 6))}  # fmt: skip
    T = np.array(np.broadcast_to(kt["T"], (n, 3, 3, 3)), order="C")  # C-ordered, writable: one specialization
    with compile_notice("the fast engine's rolling stability kernel", ROLLING_COMPILE_SECONDS):
        call(rolling_kernels().rolling_terms, pack_geometry(h, options), _MODES[options.theta1_mode], p, R,
             kt["nu"], kt["nrm"], kt["scale"], kt["rho"], kt["coef"], T, kt["own"], par, *_cone_tables(), out["ok"],
             out["K"], out["dlam"], out["lam"], out["tau_a"], out["Jp"])  # fmt: skip
    out["H"] = 0.5 * (out["K"] + np.swapaxes(out["K"], 1, 2))
    return out
