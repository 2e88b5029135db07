"""The general hand: every finger its own base, links, joint-1 axis and limits; every
contact its own point and normal (issue 9, first part: the description and its kinematics).

``HandDesign(Pr, l, Or, alpha, beta)`` is the paper's shorthand; :meth:`Hand.from_design`
turns it into a :class:`Hand` without loss and :meth:`Hand.to_design` back.

Lengths are in units of the **reference finger length**, the unit of the pose grid: the
paper's shorthand gives every finger ``l + d = 1``, so there the reference is the finger
length; a general hand may give each finger its own ``l`` and ``d`` (a longer thumb has
``l + d > 1``).

Finger ``i`` (palm frame, ``z`` the palm normal): base ``a_i = radius (cos gamma, sin gamma, 0)``;
``u_i = -(cos gamma, sin gamma, 0)`` the horizontal direction toward the palm centre. At zero
the finger points up (``z``) and flexes about ``w0 = z x u_i``. Joint 1 turns about
``k = cos psi z + sin psi u_i`` through the base, ``psi`` in ``[0, pi/2]``, so the flexion axes
``w = R_k(theta1) w0`` stay perpendicular to it: ``psi = 0`` is the paper's vertical axis
(``vertical``), ``psi = pi/2`` the anthropomorphic abduction/adduction axis in the palm plane
(``abduction``). ``theta2 > 0`` tilts the proximal link from ``e_z = R_k(theta1) z`` toward
``e_u = R_k(theta1) u_i``; ``theta3 > 0`` flexes the distal link further the same way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..design import HandDesign, JointLimits, ParameterError, _check, _real

__all__ = ["AXIS_TYPES", "Finger", "Hand", "finger_bases", "contact_offsets", "base_angles"]

AXIS_TYPES: dict[str, float] = {"vertical": 0.0, "abduction": math.pi / 2}
"""Named joint-1 axes: the tilt ``psi`` of the axis from the palm normal toward the palm centre."""


def base_angles(design: HandDesign) -> np.ndarray:
    """Polar angles ``gamma_i`` of the paper hand's finger bases, ``(3,)``."""
    return np.array([np.pi, design.alpha, -design.alpha])


def finger_bases(design: HandDesign) -> np.ndarray:
    """The paper hand's finger bases ``a_i``, ``(3, 3)`` (finger, xyz), palm frame."""
    g = base_angles(design)
    return design.rp * np.stack([np.cos(g), np.sin(g), np.zeros(3)], axis=-1)


def contact_offsets(design: HandDesign) -> np.ndarray:
    """The paper hand's contact points in the object frame ``c~_i``, ``(3, 3)`` (finger, xyz)."""
    h = np.array([np.pi, design.beta, -design.beta])
    return design.ro * np.stack([np.cos(h), np.sin(h), np.zeros(3)], axis=-1)


def _vector(name: str, value: object) -> tuple[float, float, float]:
    if isinstance(value, str | bytes | dict) or not hasattr(value, "__len__") or len(value) != 3:
        raise ParameterError(f"{name} = {value!r:.60} must be three numbers (x, y, z)")
    out = tuple(_real(name, v) for v in value)
    if not all(math.isfinite(v) for v in out):
        raise ParameterError(f"{name} = {out!r} must be finite")
    return out  # type: ignore[return-value]


@dataclass(frozen=True)
class Finger:
    """One finger of a general hand (see the module docstring for the frames).

    Parameters
    ----------
    gamma : float
        Polar angle of the base on the palm, rad, in [-2 pi, 2 pi].
    radius : float
        Distance of the base from the palm centre, reference finger lengths, in [0, 50]
        (a different radius per finger makes a non-circular palm).
    l, d : float
        Proximal and distal link lengths, reference finger lengths, each in [0.01, 10].
    psi : float or {"vertical", "abduction"}
        Tilt of the joint-1 axis from the palm normal toward the palm centre, in [0, pi/2].
    limits : JointLimits or None
        This finger's joint ranges; None takes ``ModelOptions.limits``.
    k2_scale, kr_scale, tr_scale : float
        This finger's multipliers of ``ManipulationParams``' ``k2`` (both its springs),
        ``Kr`` and ``Tr``, each in (0, 1e3]: its springs are ``k2 k2_scale`` and
        ``k2 k2_scale Kr kr_scale``, its pulley ratio ``Tr tr_scale``. Multipliers, so that a
        sweep over ``(Kr, Tr)`` still moves every finger; 1 is the paper's identical fingers.
    offset : float
        The DH ``a`` between joint 1 and joint 2, reference finger lengths, in [-2, 2]: joint 2's
        axis passes through ``o2 = a - offset v(theta1)``, on the common normal ``v`` of the two
        axes (``v = R_k(theta1) v0``, so ``-v`` points the way the finger flexes: toward the
        palm centre at ``theta1 = 0`` on a vertical axis). 0 is the paper's (joint 2 on joint
        1's axis); the Barrett's knuckle is ``-50 mm`` (outward).
    tip_radius : float
        The fingertip pad's radius, reference finger lengths, in [0, 1] (and smaller than the
        object's radius at the contact, :class:`Hand` checks): the pad is a sphere about the
        distal link's end, so the finger reaches ``t_i = c_i + r_i n_i`` to touch the object at
        ``c_i`` (docs/model.md "Pads"). 0 is the paper's point contact.
    tip_arc : float or None
        The pad's usable arc, rad, in (0, pi]: the contact is allowed where the direction from
        the pad's centre to the contact, ``-n_i``, lies within this angle of the distal link's
        direction (the paper's contact-angle test, §3.2 condition 3, is this test with the arc
        ``pi - contact_angle``). None takes ``pi - ModelOptions.contact_angle``.
    """

    gamma: float
    radius: float
    l: float  # noqa: E741 - the paper's name
    d: float
    psi: float = 0.0
    limits: JointLimits | None = None
    k2_scale: float = 1.0
    kr_scale: float = 1.0
    tr_scale: float = 1.0
    offset: float = 0.0
    tip_radius: float = 0.0
    tip_arc: float | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        psi = self.psi
        if isinstance(psi, str):
            if psi not in AXIS_TYPES:
                raise ParameterError(f"psi = {psi!r} is not a number or one of: {', '.join(AXIS_TYPES)}")
            psi = AXIS_TYPES[psi]
        set_(self, "psi", _check("psi", psi, 0.0, math.pi / 2, lo_open=False, hi_open=False))
        set_(self, "gamma", _check("gamma", self.gamma, -2 * math.pi, 2 * math.pi, lo_open=False, hi_open=False))
        set_(self, "radius", _check("radius", self.radius, 0.0, 50.0, lo_open=False, hi_open=False))
        set_(self, "l", _check("l", self.l, 0.01, 10.0, lo_open=False, hi_open=False))
        set_(self, "d", _check("d", self.d, 0.01, 10.0, lo_open=False, hi_open=False))
        for name in ("k2_scale", "kr_scale", "tr_scale"):
            set_(self, name, _check(name, getattr(self, name), 0.0, 1e3, lo_open=True, hi_open=False))
        set_(self, "offset", _check("offset", self.offset, -2.0, 2.0, lo_open=False, hi_open=False))
        set_(self, "tip_radius", _check("tip_radius", self.tip_radius, 0.0, 1.0, lo_open=False, hi_open=False))
        if self.tip_arc is not None:
            set_(self, "tip_arc", _check("tip_arc", self.tip_arc, 0.0, math.pi, lo_open=True, hi_open=False))
        if self.limits is not None and not isinstance(self.limits, JointLimits):
            raise ParameterError(f"limits = {self.limits!r:.60} is not a JointLimits or None")

    def contact_cos_bound(self, options) -> float:
        """The contact-angle test passes where ``cos angle(t - b, n) <= `` this (``n`` the outward
        normal, ``t - b`` the distal link): ``options.contact_cos_bound`` without an arc of
        its own, else ``cos(pi - tip_arc)`` with ``options.contact_tol`` applied."""
        if self.tip_arc is None:
            return options.contact_cos_bound
        return math.cos(math.pi - self.tip_arc) + options.contact_tol

    def widened_limits(self, options) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
        """This finger's joint ranges (its own, else ``options.limits``) with the boundary rule
        of ``options.limit_tol`` applied: what both engines test the angles against."""
        return options.effective_limits if self.limits is None else self.limits.widened(options.limit_tol)

    @property
    def u(self) -> np.ndarray:
        """Horizontal unit vector from the base toward the palm centre, ``(3,)``."""
        return -np.array([math.cos(self.gamma), math.sin(self.gamma), 0.0])

    @property
    def k(self) -> np.ndarray:
        """Joint-1 axis ``cos psi z + sin psi u``, ``(3,)``."""
        return math.cos(self.psi) * np.array([0.0, 0.0, 1.0]) + math.sin(self.psi) * self.u

    @property
    def w0(self) -> np.ndarray:
        """Flexion axis at ``theta1 = 0``: ``z x u``, ``(3,)``."""
        u = self.u
        return np.array([-u[1], u[0], 0.0])

    @property
    def v0(self) -> np.ndarray:
        """``k x w0 = sin psi z - cos psi u``: with ``w0`` and ``k`` an orthonormal frame, ``(3,)``."""
        return math.sin(self.psi) * np.array([0.0, 0.0, 1.0]) - math.cos(self.psi) * self.u


@dataclass(frozen=True, eq=False)
class Hand:
    """A general three-fingered hand and the contacts on its object.

    Parameters
    ----------
    fingers : sequence of three Finger
    contacts : (3, 3) array-like
        Contact point of each finger in the object frame (origin at the object's reference
        point, the ``p`` of a pose), reference finger lengths.
    normals : (3, 3) array-like or None
        Outward unit normal of the object surface at each contact, object frame; None (the
        paper's sphere): through the object's centre, ``contacts / |contacts|``, or with an
        ``object`` its shape's. Normalized.
    name : str
    object : handsynth.hands.objects.Shape or None
        The object's shape (issue 40; docs/model.md "Objects"). None: the contacts and normals
        alone, as before (the static model needs no more; rolling pads take the contacts' sphere).
        With a shape every contact must lie on its surface (within ``objects.ON_SURFACE``; it is
        then moved onto it), away from an unrounded edge, and the normals are the shape's: given
        normals that disagree by more than ``objects.NORMAL_AGREE`` are refused. A
        :class:`~handsynth.hands.objects.Sphere` keeps the contacts and the radial normals exactly
        as without one (its numbers are today's to the bit).
    """

    fingers: tuple[Finger, Finger, Finger]
    contacts: tuple[tuple[float, float, float], ...]
    normals: tuple[tuple[float, float, float], ...] | None = None
    name: str = "custom"
    design: HandDesign | None = None
    """The paper's shorthand this hand was made from (:meth:`from_design`), if any."""
    object: Any = None
    """The object's shape (:mod:`handsynth.hands.objects`), or None."""

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        fingers = tuple(self.fingers) if isinstance(self.fingers, list | tuple) else None
        if fingers is None or len(fingers) != 3 or not all(isinstance(f, Finger) for f in fingers):
            raise ParameterError(f"fingers = {self.fingers!r:.80} must be three Finger")
        set_(self, "fingers", fingers)
        if isinstance(self.contacts, str | bytes | dict) or len(self.contacts) != 3:
            raise ParameterError(f"contacts = {self.contacts!r:.80} must be three points")
        contacts = tuple(_vector(f"contacts[{i}]", c) for i, c in enumerate(self.contacts))
        raw = self.normals
        if self.object is not None:
            contacts, raw = self._on_object(contacts, raw)
        set_(self, "contacts", contacts)
        if raw is None:
            raw = contacts
        if isinstance(raw, str | bytes | dict) or len(raw) != 3:
            raise ParameterError(f"normals = {raw!r:.80} must be three vectors")
        normals = []
        for i, n in enumerate(raw):
            v = np.array(_vector(f"normals[{i}]", n))
            length = float(np.linalg.norm(v))
            if not length > 1e-12:
                raise ParameterError(
                    f"normals[{i}] = {tuple(float(x) for x in v)!r} has zero length (a contact at the object's centre?)"
                )
            normals.append(tuple(float(x) for x in v / length))
        set_(self, "normals", tuple(normals))
        if not isinstance(self.name, str):
            raise ParameterError(f"name = {self.name!r} is not a string")
        if self.design is not None and not isinstance(self.design, HandDesign):
            raise ParameterError(f"design = {self.design!r:.60} is not a HandDesign or None")
        if self.design is not None and any(f.tip_radius or f.tip_arc is not None for f in fingers):
            set_(self, "design", None)  # pads: no longer the paper's hand
        if self.design is not None and self.object is not None:
            from .objects import Sphere

            if not isinstance(self.object, Sphere):
                set_(self, "design", None)  # another object: no longer the paper's hand
        if self.design is not None and self.contacts != tuple(map(tuple, contact_offsets(self.design))):
            set_(self, "design", None)  # contacts moved (another ball): the shorthand no longer describes it
        self._check_reach()
        self._check_pads()

    def _on_object(self, contacts, given):
        """The contacts on the object's surface and its normals there (O1), or a ParameterError
        naming the contact that is off the surface, on an unrounded edge, or whose given normal
        disagrees with the shape's."""
        from .objects import NORMAL_AGREE, ON_SURFACE, Shape, Sphere

        shape = self.object
        if not isinstance(shape, Shape):
            raise ParameterError(f"object = {shape!r:.60} is not a shape (handsynth.hands.objects)")
        out, normals = [], []
        for i, c in enumerate(contacts):
            y, n = shape.closest(c)
            gap = float(np.linalg.norm(np.asarray(c) - y))
            if gap > ON_SURFACE:
                raise ParameterError(f"contacts[{i}] = {tuple(round(x, 6) for x in c)} is {gap:.4g} finger lengths "
                                     f"off the surface of {shape.describe()} (allowed {ON_SURFACE:g}); give a point on "
                                     f"it, or the contact by direction (angles, heights) or by a point to project "
                                     f"(points)")  # fmt: skip
            where = shape.sharp(y)
            if where:
                raise ParameterError(f"contacts[{i}] = {tuple(round(x, 6) for x in c)} is on {where}: the surface "
                                     "has no normal there")  # fmt: skip
            if isinstance(shape, Sphere):  # the paper's ball: the contacts and radial normals as without it
                out.append(c)
                normals.append(c)
            else:
                out.append(c if gap <= 1e-15 else tuple(float(x) for x in y))
                normals.append(tuple(float(x) for x in n))
            if given is not None:
                g = np.asarray(_vector(f"normals[{i}]", given[i]))
                m = np.asarray(normals[-1], float)
                cos = float(np.dot(g, m) / (np.linalg.norm(g) * np.linalg.norm(m))) if np.linalg.norm(g) > 0 else -1.0
                angle = math.acos(max(-1.0, min(1.0, cos)))
                if angle > NORMAL_AGREE:
                    raise ParameterError(f"normals[{i}] disagrees with the shape's normal at contact {i} by "
                                         f"{math.degrees(angle):.4g} deg ({shape.describe()}; allowed "
                                         f"{NORMAL_AGREE:g} rad): leave object.normals out to take the "
                                         "shape's")  # fmt: skip
        return tuple(out), tuple(normals)

    def _check_reach(self) -> None:
        """Refuse contacts no pose can bring under the fingertips together.

        The contacts move as one rigid body, so fingers ``i`` and ``j`` can touch them only if
        ``|c~_i - c~_j| <= |a_i - a_j| + (l_i + d_i + |o_i|) + (l_j + d_j + |o_j|)`` (the tips lie
        within their finger's length and offset of its base): a necessary condition, checked for
        every pair.
        """
        bases, ct = self.bases, np.array(self.contacts)
        for i in range(3):
            for j in range(i + 1, 3):
                gap = float(np.linalg.norm(ct[i] - ct[j]))
                span = float(np.linalg.norm(bases[i] - bases[j])) + sum(
                    f.l + f.d + abs(f.offset) for f in (self.fingers[i], self.fingers[j])
                )
                if gap > span:
                    raise ParameterError(
                        f"contacts[{i}] and contacts[{j}] are {gap:.4g} apart, but fingers {i + 1} and {j + 1} "
                        f"can bring their tips at most {span:.4g} apart: no pose touches both"
                    )

    def _check_pads(self) -> None:
        """A pad must be smaller than the object at its contact (its distance from the object's
        reference point, the sphere's radius): a pad as large would touch the object's far side."""
        from .objects import Sphere

        shaped = self.object is not None and not isinstance(self.object, Sphere)
        for i, f in enumerate(self.fingers):
            if shaped and f.tip_radius > 0:
                k1 = self.object.curvatures(self.contacts[i])[0]
                if k1 > 0 and f.tip_radius >= 1.0 / k1:
                    raise ParameterError(
                        f"finger {i + 1}: tip_radius = {f.tip_radius:g} must be smaller than the surface's smallest "
                        f"radius of curvature at its contact ({1.0 / k1:.4g} finger lengths, {self.object.describe()})"
                    )
                continue
            rho = float(np.linalg.norm(self.contacts[i]))
            if f.tip_radius >= rho:
                raise ParameterError(
                    f"finger {i + 1}: tip_radius = {f.tip_radius:g} must be smaller than the object's radius at its "
                    f"contact ({rho:.4g} finger lengths)"
                )

    def with_pads(self, tip_radius: float | tuple[float, ...], tip_arc: float | None = None) -> Hand:
        """This hand with fingertip pads: one radius for every finger or three (finger lengths),
        and the pads' arc (rad; None: the options'). Radii 0 and no arc give the point contacts:
        this hand where it has no pads, else its fingers with their pads taken off (``--tip-radius
        0`` on a padded hand file kept the file's pads before issue 39)."""
        from dataclasses import replace

        radii = tuple(tip_radius) if isinstance(tip_radius, list | tuple) else (tip_radius,) * 3
        if len(radii) != 3:
            raise ParameterError(f"tip_radius = {tip_radius!r}: one radius, or three (fingers 1-3)")
        if all(r == 0 for r in radii) and tip_arc is None:
            if not self.has_pads and all(f.tip_arc is None for f in self.fingers):
                return self
            return replace(self, fingers=tuple(replace(f, tip_radius=0.0, tip_arc=None) for f in self.fingers))
        fingers = tuple(replace(f, tip_radius=r, tip_arc=tip_arc) for f, r in zip(self.fingers, radii, strict=True))
        return replace(self, fingers=fingers, design=None)

    def with_object(self, shape) -> Hand:
        """This hand holding ``shape`` (:mod:`handsynth.hands.objects`; issue 40): each contact where
        the ray from the object's axis at that contact's polar angle and height meets the shape
        (O2), the normals the shape's. A :class:`~handsynth.hands.objects.Sphere` through the
        contacts keeps them as they are, to the bit. ParameterError where a contact lands on an
        unrounded edge or a pad is too large for the surface there."""
        from dataclasses import replace

        from .objects import Sphere

        if isinstance(shape, Sphere) and self.design is not None:  # the paper's hand on this ball, as --or gives it
            d = replace(self.design, Or=2 * shape.radius)
            return replace(Hand.from_design(d), name=self.name, object=shape)
        contacts = []
        for c in self.contact_array:
            if isinstance(shape, Sphere) and abs(float(np.linalg.norm(c)) - shape.radius) <= 1e-15 * shape.radius:
                contacts.append(tuple(float(x) for x in c))  # the same ball
                continue
            a, z = math.atan2(c[1], c[0]), float(c[2])
            contacts.append(tuple(float(x) for x in shape.ray((math.cos(a), math.sin(a), 0.0), (0.0, 0.0, z))))
        return replace(self, contacts=tuple(contacts), normals=None, object=shape)

    @property
    def tip_radii(self) -> np.ndarray:
        """The pads' radii ``r_i``, ``(3,)``, finger lengths (0: a point contact)."""
        return np.array([f.tip_radius for f in self.fingers])

    @property
    def has_pads(self) -> bool:
        """Some finger has a pad (``tip_radius > 0``)."""
        return any(f.tip_radius > 0 for f in self.fingers)

    def refuse_pads(self, what: str) -> None:
        """One line where ``what`` does not model pads: with a rolling contact the object's
        motion and the second-order terms of holding need the contact's curvature (docs/model.md
        M7-M9), which the point contact's formulas leave out."""
        if self.has_pads:
            radii = ", ".join(f"{r:g}" for r in self.tip_radii)
            raise ParameterError(
                f"hand {self.name!r} has fingertip pads (tip_radius {radii}): {what} is the point contact's; "
                "with rolling pads use handsynth.model.rolling (WorkspaceResult.stability, manipulate and reach "
                "take pads), or give tip_radius 0 for the point contact"
            )

    # -- the paper's shorthand -------------------------------------------------------
    @classmethod
    def from_design(cls, design: HandDesign) -> Hand:
        """The paper's hand as a general one, exactly: the same bases, contacts and normals."""
        g = base_angles(design)
        fingers = tuple(Finger(gamma=float(g[i]), radius=design.rp, l=design.l, d=design.d) for i in range(3))
        ct = contact_offsets(design)
        eta = np.array([np.pi, design.beta, -design.beta])
        normals = np.stack([np.cos(eta), np.sin(eta), np.zeros(3)], axis=-1)
        return cls(fingers=fingers, contacts=tuple(map(tuple, ct)), normals=tuple(map(tuple, normals)),
                   name="paper", design=design)  # fmt: skip

    def to_design(self, tol: float = 1e-12) -> HandDesign:
        """The paper's shorthand of this hand (the one it was made from, if any).

        Raises :class:`ParameterError` unless the hand is of the paper's family to ``tol``:
        three equal vertical-axis fingers on one circle at ``(pi, alpha, -alpha)`` with the
        default limits, contacts on the equator at ``(pi, beta, -beta)``, normals through
        the centre.
        """
        if self.design is not None:
            return self.design
        f = self.fingers
        design = None
        try:
            beta = math.atan2(self.contacts[1][1], self.contacts[1][0])
            Or = 2 * float(np.linalg.norm(self.contacts[0]))
            design = HandDesign(Pr=2 * f[0].radius, l=f[0].l, Or=Or, alpha=float(f[1].gamma), beta=beta)
        except ParameterError:
            pass
        if design is None or not self.close_to(Hand.from_design(design), tol):
            raise ParameterError(
                "this hand is not of the paper's family (three equal vertical-axis fingers on one "
                "circle at (pi, alpha, -alpha), contacts on the equator at (pi, beta, -beta))"
            )
        return design

    def close_to(self, other: Hand, tol: float = 1e-12) -> bool:
        """Same geometry to ``tol`` (fingers, contacts, normals)."""
        for a, b in zip(self.fingers, other.fingers, strict=True):
            if a.limits != b.limits:
                return False
            if not np.allclose([a.gamma, a.radius, a.l, a.d, a.psi, a.offset, a.tip_radius], [b.gamma, b.radius, b.l,
                               b.d, b.psi, b.offset, b.tip_radius], atol=tol) or a.tip_arc != b.tip_arc:  # fmt: skip
                return False
        from .objects import Sphere

        shapes = [h.object for h in (self, other) if h.object is not None and not isinstance(h.object, Sphere)]
        if shapes and self.object != other.object:  # a sphere's shape adds nothing to its contacts
            return False
        return bool(np.allclose(self.contact_array, other.contact_array, atol=tol)
                    and np.allclose(self.normal_array, other.normal_array, atol=tol))  # fmt: skip

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Hand):
            return NotImplemented
        return (self.fingers, self.contacts, self.normals, self.object) == (other.fingers, other.contacts,
                                                                          other.normals, other.object)  # fmt: skip

    def __hash__(self) -> int:
        return hash((self.fingers, self.contacts, self.normals, self.object))

    # -- arrays the kinematics use ------------------------------------------------------
    @property
    def bases(self) -> np.ndarray:
        """Finger bases ``a_i``, ``(3, 3)`` (finger, xyz), palm frame.

        Computed as :func:`finger_bases` computes the paper's, so that the paper hand's
        bases are the same to the last bit whichever description they come from.
        """
        g = np.array([f.gamma for f in self.fingers])
        r = np.array([f.radius for f in self.fingers])
        if np.all(r == r[0]):
            return r[0] * np.stack([np.cos(g), np.sin(g), np.zeros(3)], axis=-1)
        return r[:, None] * np.stack([np.cos(g), np.sin(g), np.zeros(3)], axis=-1)

    @property
    def spring_scales(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-finger multipliers ``(k2_scale, kr_scale, tr_scale)``, each ``(3,)``."""
        f = self.fingers
        return tuple(np.array([getattr(x, n) for x in f]) for n in ("k2_scale", "kr_scale", "tr_scale"))  # type: ignore[return-value]

    @property
    def contact_array(self) -> np.ndarray:
        """Contact points ``c~_i`` in the object frame, ``(3, 3)``."""
        return np.array(self.contacts)

    @property
    def normal_array(self) -> np.ndarray:
        """Outward unit normals ``n~_i`` in the object frame, ``(3, 3)``."""
        return np.array(self.normals)


def angles_in_degrees(hand: Hand) -> tuple[str, str]:
    """The fingers' base angles ``gamma_i`` and the contacts' polar angles on the object, in
    degrees, each as ``"180/60/-60"`` (finger 1, 2, 3): what ``workspace``, ``hands`` and
    ``compare`` print, so that a misread angle (``--alpha 2*pi/3`` for bases "at 120 deg") shows."""
    bases = "/".join(f"{math.degrees(f.gamma):.0f}" for f in hand.fingers)
    c = np.asarray(hand.contact_array)
    contacts = "/".join(f"{math.degrees(math.atan2(y, x)):.0f}" for x, y in c[:, :2])
    return bases, contacts
