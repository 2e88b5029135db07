"""The fast engine's holding with rolling pads (docs/model.md M9-M10): the terms of
:func:`handsynth.model.rolling.rolling_hessian` (``forces``) and the margins' cone search of
:func:`handsynth.model.stability.load_margins` in compiled kernels (``rolling_kernels``), for
:func:`handsynth.model.rolling.rolling_stability`. The same decisions and the same numbers as
the NumPy reference to the differences' rounding (tests/test_rolling.py)."""

from __future__ import annotations

import numpy as np

from ..design import HandDesign, ManipulationParams, ModelOptions, ParameterError
from ..hands.actuation import INDEPENDENT
from ..hands.hand import Hand
from ..model.kinematics import as_hand
from ..model.rolling import FD_STEP, SERVO_ORDER, _radii, springs
from ..model.stability import margin_arrays
from ._numba_cache import call, compile_notice, rolling_kernels
from .fast_stability import _cone_tables
from .packing import _MODES, pack_geometry

__all__ = ["rolling_terms_fast", "load_margins_fast", "COMPILE_SECONDS"]

COMPILE_SECONDS = 15
"""About how long the rolling kernels' first compile takes on the 2-core development VM."""


def rolling_terms_fast(hand: Hand | HandDesign, params: ManipulationParams, options: ModelOptions, p: np.ndarray,
                       R: np.ndarray, tau_a: np.ndarray) -> dict[str, np.ndarray]:  # fmt: skip
    """:func:`handsynth.model.rolling.rolling_hessian` with ``forces`` (the hand's own contacts,
    the static actuation ``tau_a`` (n, 6) held), by the compiled kernel: the same keys but
    ``rate``, and ``kp_star`` (n,), S10 in the kernel (the point contact's kernel's arithmetic,
    with ``options.stability_tol``)."""
    hd = as_hand(hand)
    rho = _radii(hd)
    p = np.ascontiguousarray(p, dtype=float).reshape(-1, 3)
    R = np.ascontiguousarray(R, dtype=float).reshape(-1, 3, 3)
    n = len(p)
    _, _, trs = hd.spring_scales
    B_own, _, _ = INDEPENDENT.matrices(params, trs)
    kdiag, rest = springs(hd, params, options)
    load = np.ascontiguousarray(INDEPENDENT.forces(np.asarray(tau_a, dtype=float).reshape(n, 6)) @ B_own)
    radii = hd.tip_radii
    coef = np.where(radii > 0, radii / (rho + radii), 0.0)
    kax = np.ascontiguousarray([f.k for f in hd.fingers], dtype=float)
    ok = np.zeros(n, np.bool_)
    K, dlam = np.empty((n, 6, 6)), np.empty((n, 3, 3, 6))
    lam, Jp0, G0 = np.empty((n, 3, 3)), np.empty((n, 9, 6)), np.empty((n, 3, 3, 3))
    kps, stb, eig, mode = np.empty(n), np.empty(n), np.empty(n), np.empty((n, 6))
    mk = rolling_kernels()
    with compile_notice("the rolling kernels", COMPILE_SECONDS):
        call(mk.rolling_terms, pack_geometry(hd, options), _MODES[options.theta1_mode], p, R,
             np.ascontiguousarray(hd.normal_array), rho, coef, kax, load, kdiag, rest, FD_STEP,
             np.ascontiguousarray(params.Tr * np.asarray(trs, dtype=float)), float(options.stability_tol), ok, K, dlam,
             lam, Jp0, G0, kps, stb, eig, mode)  # fmt: skip
    if not ok.all():
        raise ParameterError("a finger leaves its reach within the rolling difference step")
    Bt = B_own[SERVO_ORDER]
    BJ = Bt @ Jp0
    servo = -(Bt.T @ BJ).reshape(n, 3, 3, 6)
    return {"K": K, "H": 0.5 * (K + np.swapaxes(K, 1, 2)), "P": np.swapaxes(BJ, 1, 2) @ BJ, "Jp": Jp0,
            "dlam": dlam, "lam": lam, "dlam_servo": np.einsum("nixy,niyj->nixj", G0, servo), "BJ": BJ,
            "kp_star": kps, "stable": stb > 0.0, "min_eigenvalue": eig, "mode": mode}  # fmt: skip


def load_margins_fast(dlam: np.ndarray, dtau: np.ndarray, lam: np.ndarray, n_in: np.ndarray, tau_a: np.ndarray,
                      mu: float, held: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """:func:`handsynth.model.stability.load_margins` by the compiled cone search."""
    force, moment, weakest, k = margin_arrays(held)
    if len(k) == 0:
        return force, moment, weakest
    res = np.empty((len(k), 5))
    cos0, sin0, cosf, sinf = _cone_tables()
    mk = rolling_kernels()
    with compile_notice("the rolling kernels", COMPILE_SECONDS):
        call(mk.cone_margins, *(np.ascontiguousarray(a, dtype=float) for a in (dlam, dtau, lam, n_in, tau_a)),
             float(mu), cos0, sin0, cosf, sinf, res)  # fmt: skip
    force[k], moment[k], weakest[k] = res[:, 0], res[:, 1], res[:, 2:]
    return force, moment, weakest
