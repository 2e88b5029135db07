"""The scalars the compiled kernels read (``pose_kernel``'s module docstring): one float64
array per hand and options, shared by the workspace and the stability kernels."""

from __future__ import annotations

import numpy as np

from ..design import HandDesign, ModelOptions
from ..hands.hand import Hand
from ..model.kinematics import as_hand
from ._numba_cache import kernels

__all__ = ["pack_geometry"]

_MODES = {"toward": 0, "front": 1, "any": 2}


def pack_geometry(hand: Hand | HandDesign, options: ModelOptions) -> np.ndarray:
    """The scalars of the compiled kernels, ``(NGEO,)``: the global slots ``G_*``, then ``FSTRIDE``
    slots per finger (offsets ``F_*``), as the kernels' module docstring describes."""
    kernels()  # the cache folder chosen before the kernel modules are imported
    from . import pose_kernel as fk

    hand = as_hand(hand)
    geo = np.zeros(fk.NGEO)
    geo[fk.G_COS_CONTACT] = options.contact_cos_bound
    geo[fk.G_DELTA2], geo[fk.G_DELTA3] = options.spring_rest
    geo[fk.G_FINGER_TOL], geo[fk.G_JA_TOL] = options.finger_tol, options.ja_tol
    bases = hand.bases
    for i, f in enumerate(hand.fingers):
        o = fk.NGLOBAL + fk.FSTRIDE * i
        lim1, lim2, lim3 = f.widened_limits(options)  # the boundary rule, as the reference applies it
        k, w0, v0 = f.k, f.w0, f.v0
        geo[o + fk.F_AX], geo[o + fk.F_AY] = bases[i, 0], bases[i, 1]
        geo[o + fk.F_L], geo[o + fk.F_D] = f.l, f.d
        geo[o + fk.F_SPSI], geo[o + fk.F_CPSI] = np.sin(f.psi), np.cos(f.psi)
        geo[o + fk.F_KX], geo[o + fk.F_KY], geo[o + fk.F_KZ] = k
        geo[o + fk.F_W0X], geo[o + fk.F_W0Y] = w0[0], w0[1]
        geo[o + fk.F_V0X], geo[o + fk.F_V0Y], geo[o + fk.F_V0Z] = v0
        geo[o + fk.F_TH1LO], geo[o + fk.F_TH1HI] = lim1
        geo[o + fk.F_TH2LO], geo[o + fk.F_TH2HI] = lim2
        geo[o + fk.F_TH3LO], geo[o + fk.F_TH3HI] = lim3
        geo[o + fk.F_TH2_HALF] = float(lim2[0] <= -np.pi / 2 and lim2[1] >= np.pi / 2)
        geo[o + fk.F_COS3_LO] = np.cos(min(max(lim3[0], 0.0), np.pi))
        geo[o + fk.F_COS3_HI] = np.cos(max(min(lim3[1], np.pi), 0.0))
        geo[o + fk.F_TH1_FREE] = float(lim1[0] <= -np.pi and lim1[1] >= np.pi)
        geo[o + fk.F_K2S], geo[o + fk.F_KRS], geo[o + fk.F_TRS] = f.k2_scale, f.kr_scale, f.tr_scale
        geo[o + fk.F_OFF] = f.offset
        geo[o + fk.F_TIP] = f.tip_radius
        geo[o + fk.F_COSC] = f.contact_cos_bound(options)
    return geo
