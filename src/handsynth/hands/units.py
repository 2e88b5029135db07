"""The model's numbers in SI, on request (``--si``, a hand file's ``[units]``; docs/glossary.md "SI units").

The model measures lengths in finger lengths ``L`` and torques in units of the proximal spring
``k2`` (N·m/rad; a torque "in units of k2" is ``k2 × rad``). Three numbers turn its results
into a servo setting and forces a designer can order parts for:

- ``finger_length``: ``L`` in metres;
- ``k2`` (N·m/rad, :class:`~handsynth.design.ManipulationParams`);
- ``pulley_radius``: each tendon's pulley radius ``r_i`` at joint 2, in finger lengths (its
  pulley at joint 3 is ``Tr tr_scale`` times it, eq. 8). A tendon's coordinate in the model is
  its excursion over that radius, ``L_i = theta_i2 + Tr t_i theta_i3`` (rad), and its force
  the torque it puts on joint 2, ``a_i2 = T_i r_i L``.

Conversions (model value -> SI):

=========================  =============================  ==================
quantity                   model unit                     SI
=========================  =============================  ==================
length, position           ``L``                          ``x L`` (m)
torque, motor torque       ``k2``                         ``t k2`` (N·m)
force, force margin        ``k2 / L``                     ``f k2 / L`` (N)
moment margin              ``k2``                         ``m k2`` (N·m)
tendon tension             ``k2`` (its joint-2 torque)    ``a k2 / (r_i L)`` (N)
servo stiffness, motor     ``k2``                         ``kp k2`` (N·m/rad)
servo stiffness, tendon    ``k2`` per rad of ``L_i``      ``kp k2 / (r_i L)^2`` (N/m)
=========================  =============================  ==================
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..design import ParameterError

__all__ = ["PhysicalScale", "DEFAULT_FINGER_LENGTH", "check_finger_length", "parse_pulley_radius", "split_unit",
           "length_to_finger_lengths", "servo_to_k2", "LENGTH_UNITS", "SERVO_UNITS"]  # fmt: skip

DEFAULT_FINGER_LENGTH = 0.1
"""Metres per finger length where none is given (the exports' and MuJoCo's default)."""
MIN_FINGER_LENGTH = 1e-4
"""The smallest finger length (m) accepted: 0.1 mm (below it the SI conversions' squares of
lengths leave floating point; issue 39 item 12)."""
MAX_FINGER_LENGTH = 100.0
"""The largest finger length (m) accepted."""
MIN_PULLEY_RADIUS = 1e-3
"""The smallest pulley radius (finger lengths)."""
MAX_PULLEY_RADIUS = 1.0
"""The largest pulley radius (finger lengths): a pulley no larger than the finger."""
FINGER_LENGTH_RANGE = f"[{MIN_FINGER_LENGTH:g}, {MAX_FINGER_LENGTH:g}]"
"""The allowed finger lengths as the messages write them (metres)."""


def check_finger_length(finger_length: float) -> float:
    """``finger_length`` as a float, or ParameterError unless it is in :data:`FINGER_LENGTH_RANGE` (metres)."""
    import numpy as np

    if isinstance(finger_length, bool) or not isinstance(finger_length, int | float | np.floating):
        raise ParameterError(f"finger_length = {finger_length!r} is not a number (metres)")
    v = float(finger_length)
    if not (math.isfinite(v) and MIN_FINGER_LENGTH <= v <= MAX_FINGER_LENGTH):
        raise ParameterError(f"finger_length = {v!r} is outside the allowed range {FINGER_LENGTH_RANGE} (metres)")
    return v


LENGTH_UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}
"""The units a length may carry on the command line (``--tip-radius 6mm``, ``--or 66mm``), in metres."""
SERVO_UNITS = {"n/mm": ("tendon", 1e3), "n/m": ("tendon", 1.0), "nm/rad": ("motor", 1.0),
               "nmm/rad": ("motor", 1e-3)}  # fmt: skip
"""The units a servo stiffness may carry (``--kp 220N/mm``; spaces, ``*`` and ``·`` between N
and m are dropped): N/mm or N/m of tendon, or N·m/rad (N·mm/rad) on a joint-1 motor, each with
its factor to N/m or N·m/rad."""


def split_unit(text: str, units: Any, name: str | None = None) -> tuple[str, str | None]:
    """``text`` as its number and its unit, one of ``units``' keys (None where it ends in none).

    The unit is matched without case and without spaces, ``*`` or ``·`` in it (``N m/rad``,
    ``N*m/rad``, ``Nm/rad`` are one unit); the longest unit that ends ``text`` wins (``mm``
    before ``m``). A text ending in letters that are no unit of ``units`` raises ParameterError
    naming the units allowed (and ``name``, the option, where given).
    """
    raw = text.strip()
    squashed = "".join(ch for ch in raw if ch not in " *\u00b7").lower()
    for unit in sorted(units, key=len, reverse=True):
        if squashed.endswith(unit):
            # The number is what comes before the unit's first character in the raw text.
            body = squashed[: -len(unit)]
            return body, unit
    plain = squashed[-2:] == "pi" or squashed[-3:] in ("inf", "nan")  # a number's own letters
    numeric = any(ch.isdigit() for ch in squashed)  # "abc" is no number with a unit: not a number at all
    if numeric and (squashed[-1].isalpha() or squashed[-1] == "/") and not plain:
        allowed = ", ".join(units)
        what = f"{name} = {text!r}" if name else repr(text)
        raise ParameterError(f"{what} ends in a unit that is not one of: {allowed} (or give a plain number)")
    return raw, None


def _value_and_unit(text: str, units: Any, name: str) -> tuple[float, str | None]:
    """``text``'s number (``pi`` expressions too) and its unit, one of ``units``' keys or None
    (:func:`split_unit`); ParameterError naming ``name`` where the number is none."""
    from ..expr import parse_number

    body, unit = split_unit(text, units, name)
    try:
        return parse_number(body), unit
    except ValueError as exc:
        raise ParameterError(f"{name} = {text!r}: {exc}") from None


def finger_length_in_metres(raw: str | float, name: str) -> float:
    """A finger length as a spec writes it (``optimize.finger_length``, ``sweep.finger_length``):
    metres, or a length with a unit of :data:`LENGTH_UNITS` (``"100mm"``), in
    :data:`FINGER_LENGTH_RANGE`; ParameterError naming ``name`` otherwise."""
    from ..expr import parse_number

    if not isinstance(raw, str):
        try:
            return check_finger_length(parse_number(raw))
        except ValueError as exc:
            raise ParameterError(f"{name} = {raw!r}: {exc}") from None
    value, unit = _value_and_unit(raw, LENGTH_UNITS, name)
    return check_finger_length(value * (LENGTH_UNITS[unit] if unit else 1.0))


def length_to_finger_lengths(text: str | float, finger_length: float | None, name: str) -> float:
    """A length in finger lengths: a plain number (already finger lengths), or a number with a
    unit of :data:`LENGTH_UNITS` (``6mm``) divided by ``finger_length`` (metres; None: not
    known, a ParameterError naming ``name`` and how to give one). Issue 39 item 32."""
    if not isinstance(text, str):
        return float(text)
    value, unit = _value_and_unit(text, LENGTH_UNITS, name)
    if unit is None:
        return value
    if finger_length is None:
        raise ParameterError(f"{name} = {text!r} is a length in SI; it needs the hand's finger length: "
                             "--finger-length METRES or a hand file's [units] finger_length (the real hands' "
                             "presets carry theirs)")  # fmt: skip
    return value * LENGTH_UNITS[unit] / check_finger_length(finger_length)


def servo_to_k2(text: str | float, scale: PhysicalScale | None, name: str) -> float:
    """A servo stiffness in units of ``k2`` (the model's): a plain number, or one with a unit of
    :data:`SERVO_UNITS` through ``scale`` (the hand's finger length, ``k2`` and pulley radii).

    On a joint-1 motor ``kp k2`` is N·m/rad, so ``kp = K / k2``; on a tendon of pulley radius
    ``r L`` it is ``kp k2 / (r L)^2`` N/m (the module table), so ``kp = K (r L)^2 / k2``. The
    model's one ``kp`` holds every tendon, so a tendon stiffness needs one pulley radius for all
    three (ParameterError otherwise, and without a radius). Issue 39 item 32.
    """
    if not isinstance(text, str):
        return float(text)
    value, unit = _value_and_unit(text, SERVO_UNITS, name)
    if unit is None:
        return value
    if scale is None:
        raise ParameterError(f"{name} = {text!r} is a stiffness in SI; it needs the hand's k2 and finger length "
                             "(a hand file's [units] and [manipulation], or --finger-length and --k2)")  # fmt: skip
    kind, factor = SERVO_UNITS[unit]
    if kind == "motor":
        return value * factor / scale.k2
    radii = scale.pulley_radius
    if radii is None:
        raise ParameterError(f"{name} = {text!r} is a tendon's stiffness; it needs the tendons' pulley radius "
                             "(--pulley-radius R or a hand file's [units] pulley_radius), or give N m/rad "
                             "of a joint-1 motor")  # fmt: skip
    if len(set(radii)) != 1:
        differ = "/".join(f"{r:g}" for r in radii)
        raise ParameterError(f"{name} = {text!r}: the tendons' pulley radii differ ({differ} finger lengths), so "
                             "one tendon stiffness is three servo settings; give kp in units of k2 or "
                             "N m/rad")  # fmt: skip
    r = radii[0] * scale.finger_length
    return value * factor * r**2 / scale.k2


def _positive(name: str, value: Any, hi: float, unit: str, lo: float = 0.0) -> float:
    number = not isinstance(value, bool) and isinstance(value, int | float) and math.isfinite(value)
    ok = number and (lo < value <= hi if lo == 0.0 else lo <= value <= hi)
    if not ok:
        rng = f"(0, {hi:g}]" if lo == 0.0 else f"[{lo:g}, {hi:g}]"
        raise ParameterError(f"{name} = {value!r} is outside the allowed range {rng} ({unit})")
    return float(value)


def parse_pulley_radius(value: Any, name: str = "pulley_radius") -> tuple[float, float, float]:
    """One radius for every finger, or three (finger lengths), each in [0.001, 1]."""
    values = list(value) if isinstance(value, list | tuple) else [value]
    if len(values) not in (1, 3):
        raise ParameterError(f"{name} = {value!r}: one radius, or three (fingers 1-3), in finger lengths")
    radii = [_positive(name, v, MAX_PULLEY_RADIUS, "finger lengths", MIN_PULLEY_RADIUS) for v in values]
    return (radii[0],) * 3 if len(radii) == 1 else (radii[0], radii[1], radii[2])


@dataclass(frozen=True)
class PhysicalScale:
    """What one finger length, one ``k2`` and each pulley are in SI (module docstring).

    Parameters
    ----------
    finger_length : float
        Metres per finger length, :data:`FINGER_LENGTH_RANGE`.
    k2 : float
        The proximal spring, N·m/rad, > 0.
    pulley_radius : (3,) tuple of float or None
        Each tendon's pulley radius at joint 2, finger lengths, [0.001, 1]; None: not given (the
        tendons' forces stay joint-2 torques, their servos N·m/rad).
    k2_placeholder : bool
        ``k2`` is the default, not the hand's (no ``--k2``, no file's ``[manipulation] k2``): the
        lines that show it say so, since every force and tension scales with it (issue 39 item 32:
        0.5 N·m/rad gave a 110 mm finger tendon tensions of 1-1.4 kN).
    """

    finger_length: float = DEFAULT_FINGER_LENGTH
    k2: float = 0.5
    pulley_radius: tuple[float, float, float] | None = None
    k2_placeholder: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "finger_length", check_finger_length(self.finger_length))
        object.__setattr__(self, "k2", _positive("k2", self.k2, math.inf, "N m/rad"))
        if self.pulley_radius is not None:
            object.__setattr__(self, "pulley_radius", parse_pulley_radius(self.pulley_radius))

    def mm(self, x: float) -> float:
        """A length in finger lengths, in millimetres."""
        return x * self.finger_length * 1e3

    def torque(self, t: float) -> float:
        """A torque (or a moment margin) in units of ``k2``, in N·m."""
        return t * self.k2

    def force(self, f: float) -> float:
        """A force (or a force margin) in units of ``k2 / L``, in N."""
        return f * self.k2 / self.finger_length

    def tension(self, a: float, finger: int) -> float | None:
        """Tendon ``finger``'s (0-based) force in units of ``k2`` (its joint-2 torque), in N;
        None without pulley radii."""
        if self.pulley_radius is None:
            return None
        return a * self.k2 / (self.pulley_radius[finger] * self.finger_length)

    def motor_stiffness(self, kp: float) -> float:
        """A servo stiffness in units of ``k2`` on a joint-1 motor, in N·m/rad."""
        return kp * self.k2

    def tendon_stiffness(self, kp: float, finger: int) -> float | None:
        """A servo stiffness in units of ``k2`` on tendon ``finger``'s (0-based) coordinate, in
        N/mm of tendon; None without pulley radii."""
        if self.pulley_radius is None:
            return None
        r = self.pulley_radius[finger] * self.finger_length
        return kp * self.k2 / r**2 * 1e-3

    def describe(self) -> str:
        """One line: the finger length in mm, ``k2`` and the pulley radii in mm."""
        text = f"finger length {self.mm(1.0):.4g} mm, k2 {self.k2:g} N m/rad"
        if self.k2_placeholder:
            text += " (a placeholder, not this hand's spring: forces scale with it, give --k2)"
        if self.pulley_radius is None:
            return text + ", no pulley radius (--pulley-radius for the tendons in N and N/mm)"
        radii = sorted(set(self.pulley_radius))
        if len(radii) == 1:
            return text + f", pulley radius {self.mm(radii[0]):.4g} mm"
        return text + ", pulley radii " + "/".join(f"{self.mm(r):.4g}" for r in self.pulley_radius) + " mm"

    def servo_text(self, kp: float) -> str:
        """``kp`` (units of ``k2``) as a servo setting: N·m/rad on a joint-1 motor, N/mm of tendon."""
        text = f"{self.motor_stiffness(kp):.4g} N m/rad on a joint-1 motor"
        if self.pulley_radius is None:
            return text + " and per rad of tendon coordinate (no pulley radius)"
        per = [self.tendon_stiffness(kp, i) for i in range(3)]
        if len(set(self.pulley_radius)) == 1:
            return text + f", {per[0]:.4g} N/mm of tendon"
        return text + ", " + "/".join(f"{x:.4g}" for x in per) + " N/mm of tendons 1/2/3"

    def summary(self, kp: float | None = None) -> dict[str, Any]:
        """The scale and, with ``kp``, the servo setting, for ``--json``."""
        out: dict[str, Any] = {"finger_length_m": self.finger_length, "k2_Nm_per_rad": self.k2,
                               "pulley_radius_mm": None if self.pulley_radius is None
                               else [self.mm(r) for r in self.pulley_radius]}  # fmt: skip
        if kp is not None:
            out["kp_motor_Nm_per_rad"] = self.motor_stiffness(kp)
            out["kp_tendon_N_per_mm"] = (None if self.pulley_radius is None
                                         else [self.tendon_stiffness(kp, i) for i in range(3)])  # fmt: skip
        return out
