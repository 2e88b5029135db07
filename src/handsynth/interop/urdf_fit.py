"""A maker's hand fitted to the model's class by its structure (issue 31): the palm frame, and
per finger the base, the link lengths, the joint-1 axis and each joint's sign and zero.

The model's finger (docs/model.md "General hands", :class:`~handsynth.hands.hand.Finger`) at
``q = 0``: joint 1 at the base ``a`` in the palm plane ``z = 0``, its axis ``k = cos psi z +
sin psi u`` (``u`` from the base toward the palm centre, ``psi`` in ``[0, pi/2]``); joint 2's
axis ``w0 = z x u`` through ``a - offset v0`` (``v0 = sin psi z - cos psi u``, the common normal);
joint 3's axis parallel to it, ``l`` further along the proximal link; the tip ``d`` further along
the distal link; both links pointing up (``z``). A file's finger is of this class when, at the
file's zero pose and in some palm frame, the same holds up to each joint's sign and zero:

    ``theta_model = s q_file + q0``   (``s = +-1``, ``q0`` the model's angle at the file's zero).

A finger of two revolute joints is the model's finger with joint 1 fixed (at its ``q0``). Every
test here is a measured angle or distance against :data:`ANGLE_TOL` / :data:`LENGTH_TOL`, and a
finger outside the class is refused in one line that names the joint, the assumption and the
deviation.

Everything here is plain NumPy on the file's joint frames at ``q = 0`` (metres, the file's root
frame); :mod:`~handsynth.interop.urdf_import` reads the file and builds the hand.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..design import ParameterError

__all__ = ["ANGLE_TOL", "LENGTH_TOL", "FileJoint", "FileFinger", "JointMap", "FittedFinger", "PalmFrame",
           "fit_palm", "fit_finger"]  # fmt: skip

ANGLE_TOL = 1e-6
"""Largest deviation of an axis from the model's direction (rad) that is still the model's."""
LENGTH_TOL = 1e-6
"""Largest deviation of a point from the model's place (metres; 1 um) that is still the model's."""
SIDE_FRACTION = 0.05
"""The fingers' tips over their flexion ranges must lie this share of their length off the bases'
plane on average, for the palm's up side to be decided (else the palm frame must be given)."""


class FitError(ParameterError):
    """A finger outside the model's class (one line: the joint, the assumption, the deviation)."""


@dataclass(frozen=True)
class FileJoint:
    """One revolute joint of the file at its zero pose, in the file's root frame (metres).

    ``point`` lies on the axis (the joint frame's origin); ``axis`` is a unit vector in the sense
    the file turns it; ``limits`` the file's range (rad; infinite for a continuous joint)."""

    name: str
    point: np.ndarray
    axis: np.ndarray
    limits: tuple[float, float]


@dataclass(frozen=True)
class FileFinger:
    """A finger's chain as the file has it: two or three revolute joints and the tip point."""

    joints: tuple[FileJoint, ...]
    tip: np.ndarray
    tip_name: str


@dataclass(frozen=True)
class JointMap:
    """How one of the model's joints reads the file's: ``theta = sign q + zero``. ``joint`` is
    None for a joint the file does not have (a fixed joint 1: ``theta = zero``)."""

    joint: str | None
    sign: float
    zero: float

    def model(self, q: float | np.ndarray) -> float | np.ndarray:
        """The model's angle for the file's ``q``."""
        return self.zero if self.joint is None else self.sign * q + self.zero

    def file(self, theta: float | np.ndarray) -> float | np.ndarray:
        """The file's angle for the model's ``theta``."""
        return self.sign * (theta - self.zero)


@dataclass(frozen=True)
class PalmFrame:
    """The palm frame in the file's root frame: origin (metres), rotation (columns x, y, z), and
    where it came from (``"root link 'base'"``, ``"link 'palm'"``, ``"fitted to the finger bases"``)."""

    origin: np.ndarray
    rotation: np.ndarray
    source: str

    def point(self, p: np.ndarray) -> np.ndarray:
        return self.rotation.T @ (np.asarray(p, float) - self.origin)

    def vector(self, v: np.ndarray) -> np.ndarray:
        return self.rotation.T @ np.asarray(v, float)

    @property
    def matrix(self) -> np.ndarray:
        """(4, 4) homogeneous placement of the palm frame in the file's root frame."""
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = self.rotation, self.origin
        return T


@dataclass(frozen=True)
class FittedFinger:
    """One finger in the model's terms (metres; angles in rad)."""

    gamma: float
    radius: float
    l: float  # noqa: E741 - the paper's name
    d: float
    psi: float
    offset: float
    maps: tuple[JointMap, JointMap, JointMap]
    limits: tuple[tuple[float, float], tuple[float, float], tuple[float, float]] | None
    """The model's three ranges from the file's; joint 1's is None where the file has no joint 1."""


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 0 else v


_AT = f"tolerance {math.degrees(ANGLE_TOL):.2g} deg"
_LT = f"tolerance {1e3 * LENGTH_TOL:.2g} mm"


def _deg(x: float) -> str:
    return f"{math.degrees(x):.4g} deg"


def _mm(x: float) -> str:
    return f"{1e3 * x:.4g} mm"


def _closest(p1: np.ndarray, k1: np.ndarray, p2: np.ndarray, k2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The feet of the common normal of two skew (or intersecting) lines: the point of each line
    nearest the other."""
    w = p1 - p2
    b = float(k1 @ k2)
    den = 1.0 - b * b
    s = (b * (k2 @ w) - (k1 @ w)) / den
    t = ((k2 @ w) - b * (k1 @ w)) / den
    return p1 + s * k1, p2 + t * k2


def _plane_point(p: np.ndarray, k: np.ndarray, origin: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Where the line ``p + s k`` meets the plane through ``origin`` normal to ``normal``."""
    return p + k * float((origin - p) @ normal) / float(k @ normal)


def base_point(f: FileFinger) -> np.ndarray:
    """The finger's base ``a`` (file frame): on joint 1's axis, at the foot of its common normal
    with joint 2's; a finger with no joint 1: joint 2's axis where it meets the plane normal to it
    through the tip (the finger's plane)."""
    if len(f.joints) == 3:
        j1, j2 = f.joints[0], f.joints[1]
        if np.linalg.norm(np.cross(j1.axis, j2.axis)) < ANGLE_TOL:
            raise FitError(f"joint {j2.name!r}'s axis is parallel to joint {j1.name!r}'s: the model's joint 1 "
                           "turns the finger's flexion plane")  # fmt: skip
        return _closest(j1.point, j1.axis, j2.point, j2.axis)[0]
    j2 = f.joints[0]
    return _plane_point(j2.point, j2.axis, f.tip, j2.axis)


def fit_palm(fingers: list[FileFinger], mid_tips: np.ndarray, frame: PalmFrame | None, given: bool,
             scale: float) -> PalmFrame:  # fmt: skip
    """The palm frame.

    Parameters
    ----------
    fingers : three :class:`FileFinger`
    mid_tips : (n, 3) array
        The tips over the fingers' flexion ranges (file frame): the side of the palm the fingers
        work on is where they are on average.
    frame : PalmFrame or None
        A link's frame (the root link's, or ``--palm-frame``'s), its z the palm's normal as it
        is; None: fit one, its normal's sense the side the fingers work on.
    given : bool
        ``frame`` was asked for (``--palm-frame``): its origin moves along its z onto the bases'
        plane, its x turns so that finger 1's base is on -x (the presets' convention). Not
        given (the root link's frame): used as it is, where the bases lie in its ``z = 0``.
    scale : float
        The fingers' mean length (metres), for the side test.

    Raises
    ------
    FitError
        The bases off the frame's palm plane, or on one line, or no side decided.
    """
    bases = np.array([base_point(f) for f in fingers])
    names = [f.joints[0].name for f in fingers]
    if frame is not None:
        z = frame.rotation[:, 2]
        h = (bases - frame.origin) @ z
        if given:
            off = h - h.mean()
        else:
            off = h
        worst = int(np.argmax(np.abs(off)))
        if abs(off[worst]) > LENGTH_TOL:
            raise FitError(f"finger {worst + 1}'s base (joint {names[worst]!r}) sits {_mm(float(off[worst]))} off "
                           f"the palm plane of {frame.source} ({_LT}); the model's bases lie in it")  # fmt: skip
        side = float(np.mean((mid_tips - bases[0]) @ z))
        if side < -SIDE_FRACTION * scale:  # the side test of the fitted frame, for every frame (issue 39 item 5)
            raise FitError(f"the fingers work on the -z side of {frame.source} (their tips over the flexion ranges "
                           f"lie {_mm(-side)} below its palm plane on average): its z is not the palm's up; give a "
                           "palm link whose z points toward the fingers with --palm-frame LINK")  # fmt: skip
        if not given:
            return frame
        origin = frame.origin + h.mean() * z
        return PalmFrame(origin, _finger1_on_minus_x(bases[0], origin, z, frame.rotation[:, 0]), frame.source)
    n = np.cross(bases[1] - bases[0], bases[2] - bases[0])
    if np.linalg.norm(n) < LENGTH_TOL * max(scale, LENGTH_TOL):
        raise FitError("the three fingers' bases lie on one line: no palm plane; give it with --palm-frame LINK")
    n = _unit(n)
    side = float(np.mean((mid_tips - bases[0]) @ n))
    if abs(side) < SIDE_FRACTION * scale:
        raise FitError(f"the fingers' tips over their flexion ranges lie {_mm(abs(side))} from the bases' plane "
                       "on average: "
                       "which side is up is not clear; give the palm with --palm-frame LINK")  # fmt: skip
    z = n if side > 0 else -n
    origin = _palm_centre(fingers, bases, z)
    return PalmFrame(origin, _finger1_on_minus_x(bases[0], origin, z, None), "fitted to the finger bases")


def _finger1_on_minus_x(base1: np.ndarray, origin: np.ndarray, z: np.ndarray, x_hint: np.ndarray | None) -> np.ndarray:
    """Columns x, y, z with finger 1's base on -x (where it is at the centre: ``x_hint`` in the plane)."""
    x = origin - base1
    x = x - (x @ z) * z
    if np.linalg.norm(x) < LENGTH_TOL:
        x = x_hint if x_hint is not None else np.eye(3)[int(np.argmin(np.abs(z)))]
        x = x - (x @ z) * z
    x = _unit(x)
    return np.column_stack([x, np.cross(z, x), z])


def _palm_centre(fingers: list[FileFinger], bases: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The fitted palm's centre: on the line toward which every tilted joint-1 axis leans (the
    model's ``k`` lies in the plane of ``z`` and ``u``); with no such line, the circumcentre of
    the bases (the paper's palm circle), and with one, the circumcentre's foot on it."""
    c = bases.mean(axis=0)
    x = _unit(bases[1] - bases[0] - ((bases[1] - bases[0]) @ z) * z)
    y = np.cross(z, x)
    P = np.column_stack([(bases - c) @ x, (bases - c) @ y])
    A = 2 * (P[1:] - P[0])
    rhs = (P[1:] ** 2).sum(1) - (P[0] ** 2).sum()
    try:
        cc = np.linalg.solve(A, rhs)
    except np.linalg.LinAlgError:
        cc = P.mean(axis=0)
    lines = []
    for f, a in zip(fingers, (bases - c) @ np.column_stack([x, y]), strict=True):
        if len(f.joints) == 3:
            k = f.joints[0].axis
            kh = np.array([k @ x, k @ y])
            if np.linalg.norm(kh) > ANGLE_TOL:
                lines.append((a, _unit(kh)))
    if len(lines) == 1:
        a, e = lines[0]
        cc = a + ((cc - a) @ e) * e
    elif len(lines) >= 2:
        M = sum(np.eye(2) - np.outer(e, e) for _, e in lines)
        b = sum((np.eye(2) - np.outer(e, e)) @ a for a, e in lines)
        cc = np.linalg.lstsq(M, b, rcond=None)[0]
    return c + cc[0] * x + cc[1] * y


def _angle_about(axis: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """The angle turning ``a`` to ``b`` about ``axis`` (both normal to it)."""
    return math.atan2(float(axis @ np.cross(a, b)), float(a @ b))


def _rot(k: np.ndarray, th: float) -> np.ndarray:
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * (K @ K)


def _wrap(x: float) -> float:
    return (x + math.pi) % (2 * math.pi) - math.pi


def _range(lim: tuple[float, float], s: float, q0: float) -> tuple[float, float]:
    lo, hi = s * lim[0] + q0, s * lim[1] + q0
    lo, hi = min(lo, hi), max(lo, hi)
    return (-math.inf if math.isinf(lo) else lo, math.inf if math.isinf(hi) else hi)


def _pick_branch(th: float, limits: tuple[float, float] | None, s1: float) -> float:
    """Joint 1's angle at the file's zero: the flexion axis is the model's either way round, at
    ``th`` or ``th + pi`` (the finger's plane facing the centre or away, the flexion angles'
    signs reversed). The branch whose range (the file's, read as the model's) holds the model's
    zero, facing the centre; else, and for a fixed joint 1, the one nearer zero."""
    cands = [_wrap(th), _wrap(th + math.pi)]

    def score(t: float) -> tuple[int, float]:
        if limits is None:
            return (0, abs(t))
        lo, hi = _range(limits, s1, t)
        return (0 if lo - 1e-9 <= 0.0 <= hi + 1e-9 else 1, abs(t))

    return min(cands, key=score)


def fit_finger(f: FileFinger, palm: PalmFrame, index: int) -> FittedFinger:
    """One finger in the palm frame, in the model's terms, or :class:`FitError` (one line)."""
    e_z = np.array([0.0, 0.0, 1.0])
    J = [(j.name, palm.point(j.point), palm.vector(j.axis)) for j in f.joints]
    tip = palm.point(f.tip)
    full = len(J) == 3
    a = palm.point(base_point(f))
    if abs(a[2]) > LENGTH_TOL:
        raise FitError(f"joint {J[0][0]!r} (finger {index + 1}'s base) sits {_mm(float(a[2]))} off the palm plane "
                       f"({_LT}); the model's bases lie in it")  # fmt: skip
    radius = float(math.hypot(a[0], a[1]))
    n2, p2, w = J[1] if full else J[0]
    n3, p3, w3 = J[2] if full else J[1]
    if radius > LENGTH_TOL:
        u = -np.array([a[0], a[1], 0.0]) / radius
    else:  # a finger at the palm centre: its flexion plane's horizontal direction
        h = np.cross(w, e_z)
        u = _unit(h) if np.linalg.norm(h) > ANGLE_TOL else np.array([1.0, 0.0, 0.0])
    gamma = math.atan2(a[1], a[0]) if radius > LENGTH_TOL else math.atan2(-u[1], -u[0])
    w0 = np.cross(e_z, u)
    if full:
        n1, _, k_file = J[0]
        s1 = 1.0 if (k_file @ e_z > ANGLE_TOL or (abs(k_file @ e_z) <= ANGLE_TOL and k_file @ u > 0)) else -1.0
        k = s1 * k_file
        out = math.asin(min(1.0, abs(float(k @ w0))))
        if out > ANGLE_TOL or k @ u < -ANGLE_TOL:
            raise FitError(f"joint {n1!r}'s axis ({k[0]:.4g}, {k[1]:.4g}, {k[2]:.4g}) in the palm frame is not "
                           "cos(psi) z + sin(psi) u with psi in [0, pi/2] (u toward the palm centre): it leans "
                           f"{_deg(out)} out of the plane of the palm normal and u ({_AT})"
                           + ("" if out > ANGLE_TOL else ", away from the centre"))  # fmt: skip
        psi = math.atan2(max(float(k @ u), 0.0), max(float(k @ e_z), 0.0))
        dev = abs(math.pi / 2 - math.acos(max(-1.0, min(1.0, float(k @ w)))))
        if dev > ANGLE_TOL:
            raise FitError(f"joint {n2!r}'s axis is {_deg(dev)} off perpendicular to joint {n1!r}'s ({_AT}): "
                           "the model's flexion axis is normal to joint 1's")  # fmt: skip
    else:
        n1, s1 = None, 1.0
        tilt = float(w @ e_z)
        if abs(tilt) <= ANGLE_TOL:
            k, psi = e_z, 0.0
        else:  # a fixed, tilted joint 1: the direction of the z-u plane normal to the flexion axis
            k = _unit(float(w @ u) * e_z - tilt * u)
            if k @ e_z < 0:
                k = -k
            if k @ u < -ANGLE_TOL:
                raise FitError(f"joint {n2!r}'s axis tilts {_deg(math.asin(min(1.0, abs(tilt))))} out of the palm "
                               "plane away from the centre: no joint-1 axis cos(psi) z + sin(psi) u with psi in "
                               "[0, pi/2] carries it")  # fmt: skip
            psi = math.atan2(max(float(k @ u), 0.0), max(float(k @ e_z), 0.0))
    # joint 1 at the file's zero: the turn about k that takes w0 to the flexion axis (either
    # sense of it); the one within a quarter turn of the model's zero
    th1 = _pick_branch(_angle_about(k, w0, w), f.joints[0].limits if full else None, s1)
    R1 = _rot(k, th1)
    w_m, up, inward = R1 @ w0, R1 @ e_z, R1 @ u
    if np.linalg.norm(np.cross(w3, w_m)) > ANGLE_TOL:
        dev = math.asin(min(1.0, float(np.linalg.norm(np.cross(w3, w_m)))))
        raise FitError(f"joint {n3!r}'s axis is not parallel to joint {n2!r}'s ({_deg(dev)} off, {_AT}): the "
                       "model's two flexion axes are")  # fmt: skip
    s3 = float(np.sign(w3 @ w_m))
    # the finger's plane: normal to the flexion axis through the tip
    lateral = float((tip - a) @ w_m)
    if abs(lateral) > LENGTH_TOL:
        raise FitError(f"tip {f.tip_name!r} sits {_mm(lateral)} off the plane of finger {index + 1}'s base normal to "
                       f"joint {n2!r}'s axis ({_LT}): the model's finger is planar, through its joint-1 "
                       "axis")  # fmt: skip
    b = _closest(a, k, p2, w)[1] if full else a
    c = p3 + w3 * float((tip - p3) @ w_m) / float(w3 @ w_m)
    v = R1 @ (math.sin(psi) * e_z - math.cos(psi) * u)  # the common normal at the file's zero
    offset = -float((b - a) @ v)
    miss = float(np.linalg.norm(b - a + offset * v))
    if miss > LENGTH_TOL:
        raise FitError(f"joint {n2!r}'s axis passes {_mm(miss)} from the common normal of joint {n1!r}'s axis at the "
                       f"base ({_LT}): the model's joint 2 is the base, or a DH offset along that normal")  # fmt: skip
    e, g = c - b, tip - c
    l, d = float(np.linalg.norm(e)), float(np.linalg.norm(g))
    if l < LENGTH_TOL or d < LENGTH_TOL:
        short = n3 if l < LENGTH_TOL else f.tip_name
        raise FitError(f"finger {index + 1}: {short!r} sits on the joint before it (a link of length 0); the model's "
                       "links have l, d > 0: where the tip link is the distal joint's own frame, give the fingertip's "
                       "point in it with --tips LINK:x,y,z")  # fmt: skip
    ang_e = math.atan2(float(e @ inward), float(e @ up))
    ang_g = math.atan2(float(g @ inward), float(g @ up))
    th2, th3 = ang_e, _wrap(ang_g - ang_e)
    maps = (JointMap(n1, s1, th1), JointMap(n2, float(np.sign(w @ w_m)), th2), JointMap(n3, s3, th3))
    lims = [f.joints[0].limits if full else None, (f.joints[1] if full else f.joints[0]).limits, f.joints[-1].limits]
    limits = tuple(None if lim is None else _range(lim, m.sign, m.zero) for lim, m in zip(lims, maps, strict=True))
    return FittedFinger(gamma=gamma, radius=radius, l=l, d=d, psi=psi, offset=offset, maps=maps,
                        limits=limits)  # type: ignore[arg-type]  # fmt: skip
