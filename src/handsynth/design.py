"""Hand design, manipulation parameters and model options (paper §4, Table 1).

Every length is a fraction of the finger length (``l + d = 1``); every angle is in
radians. The objects here are frozen dataclasses validated on creation: a bad value
raises :class:`ParameterError` naming the parameter, its value and the allowed range,
before any work is done.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

__all__ = [
    "ParameterError",
    "HandDesign",
    "ManipulationParams",
    "JointLimits",
    "ModelOptions",
    "JOINT_LIMIT_PRESETS",
    "SYMMETRIC_HAND",
    "SYMMETRIC_PARAMS",
]


class ParameterError(ValueError):
    """A model parameter is non-finite, out of range or otherwise impossible."""


def _check(name: str, value: float, lo: float, hi: float, *, lo_open: bool, hi_open: bool) -> float:
    """Return ``value`` as a float, or raise :class:`ParameterError` naming the range."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {value!r} is not a number") from None
    lo_ok = x > lo if lo_open else x >= lo
    hi_ok = x < hi if hi_open else x <= hi
    if not math.isfinite(x) or not (lo_ok and hi_ok):
        interval = f"{'(' if lo_open else '['}{_fmt(lo)}, {_fmt(hi)}{')' if hi_open else ']'}"
        raise ParameterError(f"{name} = {_fmt(x)} is outside the allowed range {interval}")
    return x


def _fmt(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if math.isnan(x):
        return "nan"
    return f"{x:g}"


@dataclass(frozen=True)
class HandDesign:
    """Geometry of the three-fingered hand and of the held object (paper Table 1, Fig. 2).

    Parameters
    ----------
    Pr : float
        Palm diameter / finger length, in (0, inf). The palm radius is ``Pr / 2``.
    l : float
        Proximal link length, in (0, 1); the distal link is ``d = 1 - l``.
    Or : float
        Object diameter / finger length, in (0, Pr + 2). An object wider than the palm
        is allowed. Its contacts then lie outside the finger bases: a finger whose plane
        faces the palm centre reaches them by leaning outward (``theta_i2 < 0``, allowed by
        the ``paper`` limits, not by ``stated``) with ``theta1_mode="front"`` or ``"any"``;
        with the default ``"toward"`` the plane turns to face the contact and the 120 deg
        contact test then rejects the pose. Beyond ``Pr + 2`` no contact is reachable.
    alpha : float
        Polar angle of finger bases 2 and 3 on the palm (finger 1 sits at ``pi``), in (0, pi).
    beta : float
        Polar angle of contacts 2 and 3 on the object (contact 1 at ``pi``), in (0, pi).
    """

    Pr: float = 1.5
    l: float = 0.5  # noqa: E741 - the paper's name
    Or: float = 0.5
    alpha: float = math.pi / 3
    beta: float = math.pi / 3

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "Pr", _check("Pr", self.Pr, 0.0, math.inf, lo_open=True, hi_open=True))
        set_(self, "l", _check("l", self.l, 0.0, 1.0, lo_open=True, hi_open=True))
        set_(self, "Or", _check("Or", self.Or, 0.0, self.Pr + 2.0, lo_open=True, hi_open=True))
        set_(self, "alpha", _check("alpha", self.alpha, 0.0, math.pi, lo_open=True, hi_open=True))
        set_(self, "beta", _check("beta", self.beta, 0.0, math.pi, lo_open=True, hi_open=True))

    @property
    def d(self) -> float:
        """Distal link length ``1 - l``."""
        return 1.0 - self.l

    @property
    def DPr(self) -> float:
        """Distal / proximal ratio ``d / l`` (Table 1)."""
        return self.d / self.l

    @property
    def rp(self) -> float:
        """Palm radius ``Pr / 2``."""
        return self.Pr / 2.0

    @property
    def ro(self) -> float:
        """Object radius ``Or / 2``."""
        return self.Or / 2.0


@dataclass(frozen=True)
class ManipulationParams:
    """Manipulation parameters of the under-actuated hand (paper §3.2, §4).

    Parameters
    ----------
    Kr : float
        Stiffness ratio ``k3 / k2`` of the distal to the proximal joint spring, in [0, inf).
    Tr : float
        Transmission (pulley) ratio ``r3 / r2``, in (0, inf).
    k2 : float
        Stiffness of the proximal joint springs, in (0, inf). Forces and torques scale
        with it; the workspace does not (eq. 13).
    mu : float
        Coulomb friction coefficient at the fingertips, in [0, inf) (eq. 7).
    """

    Kr: float = 7.0
    Tr: float = 0.9
    k2: float = 0.5
    mu: float = 0.7

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "Kr", _check("Kr", self.Kr, 0.0, math.inf, lo_open=False, hi_open=True))
        set_(self, "Tr", _check("Tr", self.Tr, 0.0, math.inf, lo_open=True, hi_open=True))
        set_(self, "k2", _check("k2", self.k2, 0.0, math.inf, lo_open=True, hi_open=True))
        set_(self, "mu", _check("mu", self.mu, 0.0, math.inf, lo_open=False, hi_open=True))


_HALF_PI = math.pi / 2


@dataclass(frozen=True)
class JointLimits:
    """Closed ranges ``(lo, hi)`` in radians for the three joints of every finger.

    ``theta1`` is the rotation of the finger plane about the vertical axis from its zero
    (the plane facing the palm centre), ``theta2`` the tilt of the proximal link from
    vertical toward the palm centre, ``theta3`` the flexion of the distal link relative to
    the proximal one (see ``docs/model.md``).
    """

    theta1: tuple[float, float] = (-math.inf, math.inf)
    theta2: tuple[float, float] = (-_HALF_PI, _HALF_PI)
    theta3: tuple[float, float] = (0.0, math.pi)
    name: str = "custom"

    def __post_init__(self) -> None:
        for joint in ("theta1", "theta2", "theta3"):
            rng = getattr(self, joint)
            if len(rng) != 2:
                raise ParameterError(f"{joint} limits = {rng!r} must be a pair (lo, hi)")
            lo, hi = (float(v) for v in rng)
            if math.isnan(lo) or math.isnan(hi) or lo > hi:
                raise ParameterError(f"{joint} limits = ({_fmt(lo)}, {_fmt(hi)}) must satisfy lo <= hi, no NaN")
            object.__setattr__(self, joint, (lo, hi))

    @classmethod
    def preset(cls, name: str) -> JointLimits:
        """Return a named preset: ``paper`` (default) or ``stated`` (see module docs)."""
        try:
            return JOINT_LIMIT_PRESETS[name]
        except KeyError:
            allowed = ", ".join(sorted(JOINT_LIMIT_PRESETS))
            raise ParameterError(f"limits = {name!r} is not a preset; allowed: {allowed}") from None


JOINT_LIMIT_PRESETS: dict[str, JointLimits] = {
    # What the body allows: the proximal link stays above the palm plane, the distal
    # link flexes inward only. Reproduces the published counts (MODEL.md).
    "paper": JointLimits(name="paper"),
    # The paper's literal text (§3.2 condition 2): both flexions in [0, 90 deg].
    "stated": JointLimits(theta2=(0.0, _HALF_PI), theta3=(0.0, _HALF_PI), name="stated"),
}

Theta1Mode = Literal["toward", "front", "any"]


@dataclass(frozen=True)
class ModelOptions:
    """Conventions of the model that the paper leaves open (see ``docs/model.md``).

    Parameters
    ----------
    limits : JointLimits
        Joint ranges; default the ``paper`` preset.
    contact_angle : float
        Minimum angle (rad) between the distal phalanx ``c_i - b_i`` and the outward
        object normal ``c_i - p`` (§3.2 condition 3); default 120 deg, in [0, pi].
    theta1_mode : {"toward", "front", "any"}
        Inverse-kinematics branch of joint 1. ``toward``: the finger plane turns to face
        the contact (horizontal reach ``r >= 0``). ``front``: the plane stays within
        90 deg of its zero and a contact behind the base is reached by leaning back
        (``r < 0``). ``any``: either, whichever passes the limits and the contact test
        (``toward`` preferred).
    spring_rest : (float, float)
        Rest angles ``(delta_2, delta_3)`` of the joint springs (eq. 8); default (0, 0),
        the straight-up finger. ``(-pi/2, 0)`` is the flat, opened-outward hand.
    finger_tol : float
        A pose whose finger Jacobian has ``|det J_fi| < finger_tol`` is singular and
        discarded (fully actuated workspace).
    ja_tol : float
        A pose with ``|det J_a| < ja_tol`` is singular for the under-actuated hand.
    """

    limits: JointLimits = field(default_factory=lambda: JOINT_LIMIT_PRESETS["paper"])
    contact_angle: float = 2.0 * math.pi / 3.0
    theta1_mode: Theta1Mode = "toward"
    spring_rest: tuple[float, float] = (0.0, 0.0)
    finger_tol: float = 1e-6
    ja_tol: float = 1e-9

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(
            self,
            "contact_angle",
            _check("contact_angle", self.contact_angle, 0.0, math.pi, lo_open=False, hi_open=False),
        )
        if self.theta1_mode not in ("toward", "front", "any"):
            raise ParameterError(f"theta1_mode = {self.theta1_mode!r} is not one of: toward, front, any")
        d2, d3 = self.spring_rest
        set_(
            self,
            "spring_rest",
            (
                _check("delta2", d2, -math.pi, math.pi, lo_open=False, hi_open=False),
                _check("delta3", d3, -math.pi, math.pi, lo_open=False, hi_open=False),
            ),
        )
        set_(self, "finger_tol", _check("finger_tol", self.finger_tol, 0.0, 1.0, lo_open=False, hi_open=True))
        set_(self, "ja_tol", _check("ja_tol", self.ja_tol, 0.0, 1.0, lo_open=False, hi_open=True))

    def describe(self) -> dict[str, object]:
        """Plain-data description, for JSON output and result stores."""
        return {
            "limits": self.limits.name,
            "theta1_limits": list(self.limits.theta1),
            "theta2_limits": list(self.limits.theta2),
            "theta3_limits": list(self.limits.theta3),
            "contact_angle": self.contact_angle,
            "theta1_mode": self.theta1_mode,
            "spring_rest": list(self.spring_rest),
            "finger_tol": self.finger_tol,
            "ja_tol": self.ja_tol,
        }


SYMMETRIC_HAND = HandDesign(Pr=1.5, l=0.5, Or=0.5, alpha=math.pi / 3, beta=math.pi / 3)
"""The symmetric hand of §5.4 (Figure 13)."""

SYMMETRIC_PARAMS = ManipulationParams(Kr=7.0, Tr=0.9)
"""Its manipulation parameters (§5.4)."""
