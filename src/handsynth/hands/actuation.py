"""How a hand's motors drive its joints: the actuators as a linear map (issue 22,
docs/model.md "Manipulation").

Every finger has its tendon (``t1``, ``t2``, ``t3``): it pulls on joints 2 and 3 through
pulleys, and its coordinate is the tendon's excursion ``L_i = theta_i2 + Tr t_i theta_i3``
(docs/model.md S4), the springs deciding how it is shared. Joint 1 of every finger is either

- driven by a **motor**: one motor may drive the joints 1 of several fingers through a rigid
  gear, ``theta_j1 = r_j m`` (``r`` its ratios; ``r = (1, -1)`` turns two fingers in opposite
  senses), or
- **fixed** at a value (a finger with no joint 1, as the SDH-2's thumb).

Written as matrices over the nine joint angles ``q`` (finger-major): the actuator coordinates
are ``y = B q`` (``B`` ``m x 9``: a tendon's row holds ``1`` and ``Tr t_i``; a motor's holds
``r / |r|^2`` on its joints, so that ``y = m`` when the gear holds), and the gears and fixed
joints are the constraints ``C q = c0`` (``C`` ``n_c x 9``: for a motor the directions
orthogonal to ``r`` among its joints; for a fixed joint its unit row). The paper's hand is
the case "three tendons, three motors each on its own joint 1": ``n_c = 0`` and ``B`` is the
stability model's ``B`` (S9).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from ..design import BOUNDS, ManipulationParams, ParameterError

__all__ = ["Motor", "Actuation", "INDEPENDENT", "TENDON_NAMES"]

TENDON_NAMES = ("t1", "t2", "t3")


@dataclass(frozen=True)
class Motor:
    """One motor driving the joints 1 of ``fingers`` (0-based) as ``theta_j1 = ratios_j m``."""

    name: str
    fingers: tuple[int, ...]
    ratios: tuple[float, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier() or self.name in TENDON_NAMES:
            raise ParameterError(
                f"motor name = {self.name!r} must be a word of letters, digits and _ (not t1, t2, t3: the tendons)"
            )
        if re.match(r"finger\d", self.name):
            raise ParameterError(  # the exports name the fingers' own joints, tendons and motors so
                f"motor name = {self.name!r}: names starting finger1, finger2, finger3 are the exports' own "
                "(their joints, tendons and motors); choose another"
            )
        f, r = tuple(self.fingers), tuple(self.ratios)
        if not f or len(f) != len(r) or len(set(f)) != len(f) or not all(isinstance(i, int) and 0 <= i < 3 for i in f):
            raise ParameterError(
                f"motor {self.name!r}: fingers = {[i + 1 for i in f] if all(isinstance(i, int) for i in f) else f!r} "
                f"and ratios = {list(r)!r} must be distinct fingers 1-3, one ratio each"
            )
        for x in r:
            number = not isinstance(x, bool) and isinstance(x, int | float) and math.isfinite(x)
            if not (number and 1e-6 <= abs(x) <= 1e6):  # past 1e6 the gear's arithmetic overflows
                raise ParameterError(f"motor {self.name!r}: ratio {x!r} must be a finite number, "
                                     "1e-6 <= |ratio| <= 1e6")  # fmt: skip
        object.__setattr__(self, "fingers", f)
        object.__setattr__(self, "ratios", tuple(float(x) for x in r))

    @property
    def single(self) -> bool:
        """One joint 1 with ratio 1: the paper's motor (the MJCF's ``finger{i}_motor1``)."""
        return len(self.fingers) == 1 and self.ratios == (1.0,)


@dataclass(frozen=True)
class Actuation:
    """The motors and fixed joints 1 of a hand (the tendons are always one per finger).

    Parameters
    ----------
    motors : tuple of Motor
    fixed : tuple of (finger, value)
        Joints 1 held at ``value`` rad (0-based finger). Every finger's joint 1 is driven by
        exactly one motor or fixed.
    kp : float or None
        The hand's own servo stiffness (units of ``k2``), the default of ``--kp`` (None: the
        manipulation module's default).
    """

    motors: tuple[Motor, ...]
    fixed: tuple[tuple[int, float], ...] = ()
    kp: float | None = None

    def __post_init__(self) -> None:
        motors, fixed = tuple(self.motors), tuple((int(i), float(v)) for i, v in self.fixed)
        if not all(isinstance(m, Motor) for m in motors):
            raise ParameterError(f"motors = {self.motors!r:.60} must be Motor")
        names = [m.name for m in motors]
        if len(set(names)) != len(names):
            raise ParameterError(f"motor names {names!r} must differ")
        seen = [i for m in motors for i in m.fingers] + [i for i, _ in fixed]
        for i, v in fixed:
            if not (0 <= i < 3 and math.isfinite(v)):
                raise ParameterError(f"fixed joint 1 of finger {i + 1} = {v!r}: fingers 1-3, a finite angle (rad)")
        if sorted(seen) != [0, 1, 2]:
            raise ParameterError(
                "every finger's joint 1 must be driven by exactly one motor or fixed: "
                f"motors drive fingers {sorted(i + 1 for m in motors for i in m.fingers)}, "
                f"fixed {sorted(i + 1 for i, _ in fixed)}"
            )
        object.__setattr__(self, "motors", motors)
        object.__setattr__(self, "fixed", tuple(sorted(fixed)))
        if self.kp is not None:
            kp = self.kp
            if isinstance(kp, bool) or not isinstance(kp, int | float) or not BOUNDS["kp"].contains(kp):
                raise ParameterError(
                    f"kp = {kp!r} is outside the allowed range {BOUNDS['kp'].describe()} (units of k2)"
                )
            object.__setattr__(self, "kp", float(kp))

    @classmethod
    def independent(cls) -> Actuation:
        """The paper's actuation: a motor ``m1``, ``m2``, ``m3`` on each joint 1."""
        return cls(tuple(Motor(f"m{i + 1}", (i,), (1.0,)) for i in range(3)))

    @property
    def is_independent(self) -> bool:
        """Three motors, each on one joint 1 with ratio 1 (the paper's hand; names and ``kp`` aside)."""
        return not self.fixed and len(self.motors) == 3 and all(m.single for m in self.motors)

    def uncoupled(self) -> Actuation:
        """The paper's actuation with this one's ``kp``: a motor on every joint 1."""
        return Actuation(INDEPENDENT.motors, (), self.kp)

    @property
    def names(self) -> tuple[str, ...]:
        """The actuators in the order of ``B``'s rows: the tendons, then the motors."""
        return TENDON_NAMES + tuple(m.name for m in self.motors)

    @property
    def n_inputs(self) -> int:
        return 3 + len(self.motors)

    @property
    def n_constraints(self) -> int:
        return len(self.fixed) + sum(len(m.fingers) - 1 for m in self.motors)

    def matrices(self, params: ManipulationParams, tr_scale: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``B`` (m, 9), ``C`` (n_c, 9) and ``c0`` (n_c,) of the module docstring.

        Parameters
        ----------
        tr_scale : (3,) array
            Per-finger pulley multipliers (``Hand.spring_scales[2]``).
        """
        B = np.zeros((self.n_inputs, 9))
        for i in range(3):
            B[i, 3 * i + 1], B[i, 3 * i + 2] = 1.0, params.Tr * tr_scale[i]
        rows, c0 = [], []
        for a, m in enumerate(self.motors):
            r = np.array(m.ratios)
            cols = [3 * i for i in m.fingers]
            B[3 + a, cols] = r / (r @ r)
            if len(cols) > 1:  # the gear: the directions orthogonal to r among its joints
                _, _, vt = np.linalg.svd(r[None, :])
                for v in vt[1:]:
                    row = np.zeros(9)
                    row[cols] = v
                    rows.append(row)
                    c0.append(0.0)
        for i, v in self.fixed:
            row = np.zeros(9)
            row[3 * i] = 1.0
            rows.append(row)
            c0.append(v)
        C = np.array(rows).reshape(-1, 9)
        return B, C, np.array(c0)

    def forces(self, tau_a: np.ndarray) -> np.ndarray:
        """The actuators' forces, in the order of :attr:`names`, that give the static model's
        actuation ``tau_a`` ``(6,)`` (``(aτ_11, aτ_12, aτ_21, ...)``, eq. 12): each tendon's
        tension ``aτ_i2`` and each motor's ``r . tau_1`` over its fingers' joint-1 torques (the
        part along its gear; the gears' and fixed joints' reactions carry the rest). A batch
        ``(n, 6)`` gives ``(n, n_inputs)``."""
        tau_a = np.asarray(tau_a, dtype=float)
        out = np.empty(tau_a.shape[:-1] + (self.n_inputs,))
        out[..., :3] = tau_a[..., 1::2]
        for a, m in enumerate(self.motors):
            out[..., 3 + a] = sum(r * tau_a[..., 2 * i] for i, r in zip(m.fingers, m.ratios, strict=True))
        return out

    def describe(self) -> str:
        """One line: ``"joint 1: m1 (f1), m2 (f2), m3 (f3)"`` or the couplings."""
        parts = []
        for m in self.motors:
            if m.single:
                parts.append(f"{m.name} (f{m.fingers[0] + 1})")
            else:
                pairs = zip(m.fingers, m.ratios, strict=True)
                parts.append(m.name + " (" + ", ".join(f"{r:+g} f{i + 1}" for i, r in pairs) + ")")
        parts += [f"f{i + 1} fixed at {v:g}" for i, v in self.fixed]
        return "joint 1: " + ", ".join(parts) + (f"; servos kp {self.kp:g} k2" if self.kp is not None else "")


INDEPENDENT = Actuation.independent()
"""The paper's actuation."""
