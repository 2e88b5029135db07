"""Hand design, manipulation parameters and model options (paper §4, Table 1).

Every length is a fraction of the finger length (``l + d = 1``); every angle is in
radians. The objects here are frozen dataclasses validated on creation: a bad value
raises :class:`ParameterError` naming the parameter, its value and the allowed range,
before any work is done.
"""

from __future__ import annotations

import functools
import math
import numbers
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any, Literal, TypeVar

__all__ = [
    "ParameterError",
    "RENAMED",
    "refuse_renamed",
    "renamed_keywords",
    "HandDesign",
    "ManipulationParams",
    "JointLimits",
    "ModelOptions",
    "JOINT_LIMIT_PRESETS",
    "SYMMETRIC_HAND",
    "SYMMETRIC_PARAMS",
    "DEFAULT_OPTIONS",
    "THETA1_MODES",
    "BOUNDS",
    "Bound",
]


class ParameterError(ValueError):
    """A model parameter is non-finite, out of range or otherwise impossible."""


RENAMED = {"servo_stiffness": "kp"}
"""Old spellings of a quantity's name and the one name that replaced each (docs/glossary.md,
"One name per quantity"). An old spelling is refused everywhere with one line that names the new
one: as a Python keyword (:func:`renamed_keywords`), a spec or hand-file key
(:func:`refuse_renamed`) and a command-line option (``--servo-stiffness``: ``--kp``)."""

_F = TypeVar("_F", bound=Callable[..., Any])


def refuse_renamed(keys: Iterable[str], where: str = "", error: type[Exception] = ParameterError,
                   lead: str = "") -> None:  # fmt: skip
    """Raise ``error`` naming the new key where ``keys`` holds an old spelling of :data:`RENAMED`
    (``where``: the table's prefix, ``"sweep."``; ``lead``: what the message starts with)."""
    for key in keys:
        if key in RENAMED:
            raise error(f"{lead}{where}{key} is now {where}{RENAMED[key]} (docs/glossary.md: one name per "
                        "quantity)")  # fmt: skip


def renamed_keywords(fn: _F) -> _F:
    """``fn`` refusing the old spellings of :data:`RENAMED` as keywords, with one line that names
    the new keyword (rather than Python's "unexpected keyword argument")."""

    @functools.wraps(fn)
    def inner(*args: Any, **kwargs: Any) -> Any:
        for old, new in RENAMED.items():
            if old in kwargs:
                raise ParameterError(f"{fn.__qualname__}({old}=...) is now {new}=... (docs/glossary.md: one name "
                                     "per quantity)")  # fmt: skip
        return fn(*args, **kwargs)

    return inner  # type: ignore[return-value]


def _real(name: str, value: object) -> float:
    """``value`` as a float, or :class:`ParameterError` if it is not a real number.

    Booleans and strings are refused: ``True`` is not a length, and ``"1.5"`` is most
    likely a parsing slip upstream (the command line and spec readers parse numbers).
    """
    if isinstance(value, bool | str | bytes) or not isinstance(value, numbers.Real):
        raise ParameterError(f"{name} = {value!r} is not a number (got {type(value).__name__})")
    return float(value)


def _check(name: str, value: object, lo: float, hi: float, *, lo_open: bool, hi_open: bool) -> float:
    """Return ``value`` as a float, or raise :class:`ParameterError` naming the range."""
    x = _real(name, value)
    if not _inside(x, lo, hi, lo_open, hi_open):
        interval = f"{'(' if lo_open else '['}{_fmt(lo)}, {_fmt(hi)}{')' if hi_open else ']'}"
        raise ParameterError(f"{name} = {_fmt(x)} is outside the allowed range {interval}")
    return x


def _inside(x: float, lo: float, hi: float, lo_open: bool, hi_open: bool) -> bool:
    """Whether ``x`` is finite and within ``[lo, hi]`` (an end excluded where open)."""
    return math.isfinite(x) and (x > lo if lo_open else x >= lo) and (x < hi if hi_open else x <= hi)


def _fmt(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if math.isnan(x):
        return "nan"
    return f"{x:g}"


@dataclass(frozen=True)
class Bound:
    """The allowed range of one model parameter.

    The ranges are wide enough for any real hand and narrow enough that the arithmetic of
    both engines stays exact to far below the model's tolerances: a link shorter than 1 %
    of the finger, a stiffness ratio above a million or a friction coefficient above a
    thousand would only buy overflow, underflow or cancellation, not a different hand.
    """

    lo: float
    hi: float
    lo_open: bool = False
    hi_open: bool = False

    def check(self, name: str, value: object, *, hi: float | None = None) -> float:
        """``value`` as a float within the range (``hi`` overrides the upper end)."""
        top = self.hi if hi is None else min(self.hi, hi)
        return _check(name, value, self.lo, top, lo_open=self.lo_open, hi_open=self.hi_open)

    def contains(self, value: float) -> bool:
        """Whether ``value`` (a finite number) lies within the range."""
        return _inside(float(value), self.lo, self.hi, self.lo_open, self.hi_open)

    def describe(self, hi: str | None = None) -> str:
        """``[lo, hi]`` / ``(lo, hi)`` as in the error messages."""
        top = hi if hi is not None else _fmt(self.hi)
        return f"{'(' if self.lo_open else '['}{_fmt(self.lo)}, {top}{')' if self.hi_open else ']'}"


BOUNDS: dict[str, Bound] = {
    "Pr": Bound(0.01, 100.0),
    "l": Bound(0.01, 0.99),
    "Or": Bound(0.01, 100.0, hi_open=True),  # and below Pr + 2: checked with Pr
    "alpha": Bound(0.0, math.pi, lo_open=True, hi_open=True),
    "beta": Bound(0.0, math.pi, lo_open=True, hi_open=True),
    "Kr": Bound(0.0, 1e6),
    "Tr": Bound(1e-3, 1e3),
    "k2": Bound(1e-9, 1e9),
    "mu": Bound(0.0, 1e3),
    "kp": Bound(0.0, 1e6, lo_open=True),
}
"""Allowed range of every design and manipulation parameter: the one place the command
line, the spec reader and the dataclasses take them from. ``kp``, the servo stiffness (units of
``k2``), stops at a million as ``Kr`` does: stiffer servos hold every pose the way rigid ones
do, and past it the servo term swamps the springs' in the Hessian (at 1e308 the margins came
out 0 and the solver's linear algebra failed)."""


@dataclass(frozen=True)
class HandDesign:
    """Geometry of the three-fingered hand and of the held object (paper Table 1, Fig. 2).

    Parameters
    ----------
    Pr : float
        Palm diameter / finger length, in [0.01, 100]. The palm radius is ``Pr / 2``.
    l : float
        Proximal link length, in [0.01, 0.99]; the distal link is ``d = 1 - l``.
    Or : float
        Object diameter / finger length, in [0.01, Pr + 2). An object wider than the palm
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
        set_(self, "Pr", BOUNDS["Pr"].check("Pr", self.Pr))
        set_(self, "l", BOUNDS["l"].check("l", self.l))
        set_(self, "Or", BOUNDS["Or"].check("Or", self.Or, hi=self.Pr + 2.0))
        set_(self, "alpha", BOUNDS["alpha"].check("alpha", self.alpha))
        set_(self, "beta", BOUNDS["beta"].check("beta", self.beta))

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
        Stiffness ratio ``k3 / k2`` of the distal to the proximal joint spring, in [0, 1e6].
    Tr : float
        Transmission (pulley) ratio ``r3 / r2``, in [1e-3, 1e3].
    k2 : float
        Stiffness of the proximal joint springs, in [1e-9, 1e9]. Forces and torques
        scale with it; the workspace does not (eq. 13): both engines decide with the
        normalized stiffness ``k2 = 1`` and scale the torques by ``k2`` afterwards.
    mu : float
        Coulomb friction coefficient at the fingertips, in [0, 1e3] (eq. 7).
    """

    Kr: float = 7.0
    Tr: float = 0.9
    k2: float = 0.5
    mu: float = 0.7

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in ("Kr", "Tr", "k2", "mu"):
            set_(self, name, BOUNDS[name].check(name, getattr(self, name)))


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
        if not isinstance(self.name, str):
            raise ParameterError(f"limits name = {self.name!r} is not a string")
        for joint in ("theta1", "theta2", "theta3"):
            rng = getattr(self, joint)
            if isinstance(rng, str | bytes | dict) or not hasattr(rng, "__len__") or len(rng) != 2:
                raise ParameterError(f"{joint} limits = {rng!r} must be a pair (lo, hi)")
            lo, hi = (_real(f"{joint} limit", v) for v in rng)
            for v in (lo, hi):
                if math.isfinite(v) and abs(v) > 2 * math.pi:
                    raise ParameterError(
                        f"{joint} limit = {_fmt(v)} is outside the allowed range [-2pi, 2pi] "
                        "(limits are in radians; -inf or inf for none)"
                    )
            if lo == math.inf or hi == -math.inf:
                raise ParameterError(f"{joint} limits = ({_fmt(lo)}, {_fmt(hi)}) hold no angle; lo < inf and hi > -inf")
            if math.isnan(lo) or math.isnan(hi) or lo > hi:
                raise ParameterError(f"{joint} limits = ({_fmt(lo)}, {_fmt(hi)}) must satisfy lo <= hi, no NaN")
            object.__setattr__(self, joint, (lo, hi))

    def widened(self, tol: float) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
        """The three ranges with the boundary rule applied: ``(lo - tol, hi + tol)`` each.

        This is the one boundary rule of the model (see :class:`ModelOptions`,
        ``limit_tol``): both engines test joint angles against these ranges.
        """
        return tuple((lo - tol, hi + tol) for lo, hi in (self.theta1, self.theta2, self.theta3))  # type: ignore[return-value]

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
THETA1_MODES: tuple[str, ...] = ("toward", "front", "any")
"""The joint-1 branches (see :class:`ModelOptions`), the default first."""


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
    limit_tol : float
        The boundary rule of the joint limits, in radians: a joint angle counts as within
        ``[lo, hi]`` when ``lo - limit_tol <= theta <= hi + limit_tol``. Two correct ways
        of computing one angle differ by a few ulps, so a pose exactly on a limit (the
        ``stated`` preset's ``theta2 = 0``, for one) would otherwise fall on either side
        depending on the formula; default 1e-9, in [0, 1e-3].
    contact_tol : float
        The same rule for the contact angle, on its cosine: the test passes when
        ``cos angle(c - b, c - p) <= cos(contact_angle) + contact_tol``; default 1e-12,
        in [0, 1e-3]. On the cosine, because at ``contact_angle = pi`` a tolerance on the
        angle would vanish in rounding.
    stability_tol : float
        The boundary rules of holding (:mod:`handsynth.model.stability`, docs/model.md
        "Stability"): an equilibrium is stable when the smallest eigenvalue of its reduced
        Hessian, in units of ``k2``, exceeds ``stability_tol`` (a zero eigenvalue is not
        stable); the critical servo stiffness ``kp*`` is the one at which it reaches it; a
        disturbance margin is zero where the pose is not stable. Default 1e-9, in [0, 1e-3].
    """

    limits: JointLimits = field(default_factory=lambda: JOINT_LIMIT_PRESETS["paper"])
    contact_angle: float = 2.0 * math.pi / 3.0
    theta1_mode: Theta1Mode = "toward"
    spring_rest: tuple[float, float] = (0.0, 0.0)
    finger_tol: float = 1e-6
    ja_tol: float = 1e-9
    limit_tol: float = 1e-9
    contact_tol: float = 1e-12
    stability_tol: float = 1e-9

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if not isinstance(self.limits, JointLimits):
            raise ParameterError(
                f"limits = {self.limits!r} is not a JointLimits; use JointLimits.preset(name) or JointLimits(...)"
            )
        set_(
            self,
            "contact_angle",
            _check("contact_angle", self.contact_angle, 0.0, math.pi, lo_open=False, hi_open=False),
        )
        if not isinstance(self.theta1_mode, str) or self.theta1_mode not in THETA1_MODES:
            raise ParameterError(f"theta1_mode = {self.theta1_mode!r} is not one of: {', '.join(THETA1_MODES)}")
        rest = self.spring_rest
        if isinstance(rest, str | bytes | dict) or not hasattr(rest, "__len__") or len(rest) != 2:
            raise ParameterError(f"spring_rest = {rest!r} must be a pair (delta2, delta3)")
        d2, d3 = rest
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
        set_(self, "limit_tol", _check("limit_tol", self.limit_tol, 0.0, 1e-3, lo_open=False, hi_open=False))
        set_(self, "contact_tol", _check("contact_tol", self.contact_tol, 0.0, 1e-3, lo_open=False, hi_open=False))
        set_(self, "stability_tol", _check("stability_tol", self.stability_tol, 0.0, 1e-3, lo_open=False,
                                           hi_open=False))  # fmt: skip

    @property
    def effective_limits(self) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
        """Joint ranges with the boundary rule applied (``limit_tol``), as both engines test them."""
        return self.limits.widened(self.limit_tol)

    def widened(self, slack: float) -> ModelOptions:
        """These options with the joint limits and the contact angle's boundary rule widened to at
        least ``slack`` (rad; on the cosine for the contact angle): what a solver's difference
        neighbours of a pose on a limit are solved with (the steps are checked against these)."""
        from dataclasses import replace

        return replace(self, limit_tol=max(self.limit_tol, slack), contact_tol=max(self.contact_tol, slack))

    @property
    def contact_cos_bound(self) -> float:
        """The contact test passes when ``cos angle <= contact_cos_bound`` (``contact_tol`` applied)."""
        return math.cos(self.contact_angle) + self.contact_tol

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
            "limit_tol": self.limit_tol,
            "contact_tol": self.contact_tol,
            "stability_tol": self.stability_tol,
        }


SYMMETRIC_HAND = HandDesign(Pr=1.5, l=0.5, Or=0.5, alpha=math.pi / 3, beta=math.pi / 3)
"""The symmetric hand of §5.4 (Figure 13)."""

SYMMETRIC_PARAMS = ManipulationParams(Kr=7.0, Tr=0.9)
"""Its manipulation parameters (§5.4)."""

DEFAULT_OPTIONS = ModelOptions()
"""The default conventions (the ``paper`` reading): the command line and the spec reader
take their defaults from here."""
