"""A hand as URDF and as MJCF (frames, names and units in ``docs/interop.md``).

Per finger ``i`` (1..3) three revolute joints ``finger{i}_joint{j}`` are the model's
``theta_ij`` with the same zeros, axes and signs, and a fixed frame ``finger{i}_tip`` sits on
the fingertip. Each finger's chain starts in its **zero frame** at the base ``a_i``: ``x`` is
``u_i`` (toward the palm centre), ``y`` is ``w0_i = z x u_i`` (the flexion axis at zero),
``z`` the palm normal. In it joint 1 turns about ``(sin psi, 0, cos psi)``, joints 2 and 3
about ``y``; joint 3 sits ``l`` up the proximal link and the tip ``d`` up the distal one, so
at ``q = 0`` the finger points straight up, as in :mod:`handsynth.hands.hand`.

Lengths are the model's (reference finger lengths) times ``finger_length`` metres. A joint
range end that is unbounded in the model is written as ``±UNBOUNDED`` (``2 pi``): every angle
the model produces lies in ``[-pi, pi]``, so the range is the same, and
:func:`~handsynth.interop.load_urdf` reads it back as unbounded.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET

import numpy as np

from ..design import DEFAULT_OPTIONS, SYMMETRIC_PARAMS, HandDesign, ManipulationParams, ModelOptions, ParameterError
from ..hands.hand import Hand
from ..hands.units import DEFAULT_FINGER_LENGTH, check_finger_length
from ..model.kinematics import as_hand

__all__ = [
    "DEFAULT_FINGER_LENGTH",
    "UNBOUNDED",
    "TIP_RADIUS",
    "finger_frame",
    "finger_limits",
    "object_radius",
    "object_mesh",
    "to_urdf",
    "to_mjcf",
    "check_finger_length",
]

UNBOUNDED = 2 * math.pi
"""What an unbounded joint-range end is written as (URDF revolute joints need finite limits)."""
TIP_RADIUS = 0.02
"""MJCF fingertip sphere radius, in reference finger lengths."""
LINK_MASS = 0.02
"""Link mass (MJCF and URDF), kg per 0.1 m of link."""
BASE_MASS = 0.002
"""URDF mass of a finger's base link (between joints 1 and 2), kg per 0.1 m of finger length."""
LINK_RADIUS = 0.02
"""URDF link (and base) radius, in finger lengths: the visual cylinders and the inertias."""
OBJECT_DENSITY = 500.0
"""The object's density (kg/m^3), MJCF and URDF."""
VISUAL_LINK_RADIUS = 0.035
"""MJCF: radius (finger lengths) of the massless, contact-free capsules that show the links
(the geoms that carry the mass stay thin, so the dynamics do not depend on the looks)."""


def finger_frame(hand: Hand | HandDesign, finger: int) -> tuple[np.ndarray, np.ndarray]:
    """Finger ``finger``'s zero frame in the palm frame: origin ``a_i`` ``(3,)`` (model units)
    and rotation ``(3, 3)`` with columns ``u_i``, ``w0_i``, ``z``."""
    h = as_hand(hand)
    f = h.fingers[finger]
    return h.bases[finger].copy(), np.column_stack([f.u, f.w0, [0.0, 0.0, 1.0]])


def knuckle(finger) -> np.ndarray:
    """Joint 2's place in the finger's zero frame (:func:`finger_frame`, model units): the DH
    offset along the common normal, ``-offset v0`` with ``v0 = sin psi z - cos psi u``; 0 but
    for a finger with ``Finger.offset``."""
    return np.array([finger.offset * math.cos(finger.psi), 0.0, -finger.offset * math.sin(finger.psi)])


def finger_limits(hand: Hand, options: ModelOptions, finger: int) -> tuple[tuple[float, float], ...]:
    """The finger's three joint ranges (its own, else ``options.limits``), unbounded ends as ``±UNBOUNDED``."""
    lim = hand.fingers[finger].limits or options.limits
    out = []
    for lo, hi in (lim.theta1, lim.theta2, lim.theta3):
        out.append((max(lo, -UNBOUNDED), min(hi, UNBOUNDED)))
    return tuple(out)


def _urdf_kind(shape) -> str:
    """``shape``'s kind as the URDF writes it (a capsule is a cylinder rounded by its radius)."""
    if shape.kind == "cylinder" and shape.rounding == shape.radius:
        return "capsule"
    return shape.kind


def object_mesh(shape, finger_length: float):
    """A trimesh of ``shape`` in metres for a URDF's mesh file (:data:`URDF_MESH_SHAPES`): an
    ellipsoid as a 4-times subdivided icosphere scaled to its semi-axes, a capsule as trimesh's,
    a mesh as its hull (its rounding is in :data:`OBJECT_ELEMENT`, not in the file)."""
    from .._extras import require

    require("the URDF export of this object", "objects", "trimesh")
    import trimesh

    L = finger_length
    kind = _urdf_kind(shape)
    if kind == "ellipsoid":
        m = trimesh.creation.icosphere(subdivisions=4)
        m.apply_scale(np.asarray(shape.semi_axes) * L)
        return m
    if kind == "capsule":
        return trimesh.creation.capsule(height=(shape.length - 2 * shape.radius) * L, radius=shape.radius * L)
    return trimesh.Trimesh(vertices=np.asarray(shape.vertices) * L).convex_hull


def object_radius(hand: Hand) -> float:
    """Radius of the exported object sphere (model units): the shorthand's ``Or / 2``, else the
    farthest contact from the object's reference point."""
    if hand.design is not None:
        return hand.design.ro
    return float(np.linalg.norm(hand.contact_array, axis=1).max())


CCD_SHAPES = ("ellipsoid", "mesh")
"""The object shapes MuJoCo collides with its general convex collider (the others have their own)."""
CCD_TOLERANCE = 1e-12
"""The convex collider's tolerance (m) in an export with such an object ..."""
CCD_ITERATIONS = 500
"""... and its iterations."""


def _mjcf_shape(hand: Hand, tip_radius: float):
    """The hand's object shape for the MJCF (issue 40), or None for the paper's ball (a sphere,
    or no shape). A ParameterError where MuJoCo's geom cannot be that shape at the contacts: a
    contact on a rounded edge (MuJoCo's box and cylinder are sharp), or tips larger than the
    shape's thinnest part."""
    from ..hands.objects import Sphere

    shape = hand.object
    if shape is None or isinstance(shape, Sphere):
        return None
    for i, c in enumerate(hand.contacts):
        if shape.on_rounding(c):
            raise ParameterError(f"hand {hand.name!r}: contact {i + 1} lies on the rounding of {shape.describe()}, "
                                 "which MuJoCo's sharp-edged geom does not have: move it onto a face or side, or "
                                 "leave MuJoCo out")  # fmt: skip
    return shape


def _palm_radius(hand: Hand) -> float:
    """Radius of the drawn palm disc (model units): the farthest base, at least 0.01."""
    return max(float(np.linalg.norm(hand.bases[:, :2], axis=1).max()), 0.01)


def _frame_with_z(n: np.ndarray) -> np.ndarray:
    """A rotation whose third column is the unit vector ``n``."""
    n = n / np.linalg.norm(n)
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = helper - (helper @ n) * n
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(n, x), n])


def _rpy(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw of ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if math.hypot(R[0, 0], R[1, 0]) < 1e-12:  # gimbal lock: put it all in yaw
        return 0.0, pitch, math.atan2(-R[0, 1], R[1, 1])
    return math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])


def _num(x: float) -> str:
    """A float exactly (``repr``): the geometry the model reads back. Rounded to 15 digits,
    0.07500000000000001 would read as 0.075, a neighbouring float, and on the coarse grid 7 of
    the symmetric hand's 34,371 poses, on a boundary to rounding, change workspace in the round
    trip (with the exact value: none beyond the import's own rounding)."""
    return repr(float(x))


def _short(x: float) -> str:
    """A float as people read it (6 significant digits): what the model never reads back
    (masses, inertias, visual sizes)."""
    return f"{float(x):.6g}"


def _rod(length: float, radius: float) -> tuple[float, tuple[float, float, float], tuple[float, float, float]]:
    """A link as a solid cylinder along its z axis from 0 to ``length`` (metres), of
    :data:`LINK_MASS` per 0.1 m: mass, centre, principal inertias about the centre."""
    m = LINK_MASS * length / 0.1
    side = m * (3 * radius**2 + length**2) / 12
    return m, (0.0, 0.0, length / 2), (side, side, m * radius**2 / 2)


def _vec(v) -> str:
    return " ".join(_num(x) for x in v)


_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f\ud800-\udfff\ufffe\uffff]")


def xml_name(text: str) -> str:
    """``text`` with every character XML 1.0 cannot hold (control characters, lone
    surrogates) as ``_``: names come from hand files and paths, and the file must stay
    well-formed."""
    return _NOT_XML.sub("_", text)


ACTUATION_ELEMENT = "handsynth_actuation"
"""The URDF extension element that carries a finger's spring and pulley scales
(``<handsynth_actuation finger="1" k2_scale=".." kr_scale=".." tr_scale=".."/>``, a child of
``<robot>``). URDF parsers ignore elements they do not know (urdfdom, Pinocchio, yourdfpy,
as they do ``<gazebo>``); :func:`~handsynth.interop.load_urdf` reads it back."""


UNITS_ELEMENT = "handsynth_units"
"""The URDF extension element that records the export's finger length
(``<handsynth_units finger_length="0.1"/>``): the default unit when the file is read back."""
FINGER_ELEMENT = "handsynth_finger"
"""The URDF extension element of what a finger has that URDF cannot say (issue 39 item 8):
its pad's usable arc (``tip_arc``, rad) and, for a joint 1 the hand fixes (a ``fixed`` joint in
the file), the range the static workspace counts it over (``theta1_lower``, ``theta1_upper``)."""
MOTOR_ELEMENT = "handsynth_motor"
"""The URDF extension element that names a geared joint-1 motor (``<handsynth_motor
name="spread" joint="finger2_joint1"/>``: the motor that drives the leader joint ``joint`` and,
through ``<mimic>``, its followers)."""
OBJECT_ELEMENT = "handsynth_object"
"""The URDF extension element of the object's exact shape (issue 40 item 5), its hand-file keys
in metres (``<handsynth_object shape="box" sides="0.05 0.05 0.05" rounding="0.002"/>``; a mesh's
hull ``vertices``): URDF's box and cylinder are sharp and it has no ellipsoid or capsule, so the
object link's geometry is the nearest URDF has (a box, a cylinder, or a mesh file) and this
element is what :func:`~handsynth.interop.load_urdf` reads back."""
URDF_MESH_SHAPES = ("ellipsoid", "capsule", "mesh")
"""The shapes whose URDF geometry is a mesh file (:func:`object_mesh`): URDF has no primitive for them."""
JOINT_MAP_ELEMENT = "handsynth_joint_map"
"""The URDF extension element of an imported hand's export (issue 31): per model joint, the maker's
file's joint and how the model's angle reads it, ``theta = sign q + zero``
(``<handsynth_joint_map finger="1" joint="2" file_joint="base_to_prox_t" sign="1" zero="-1.58"/>``;
no ``file_joint`` where the maker's finger has no joint 1: fixed at ``zero``)."""


def _pretty(root: ET.Element) -> str:
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def to_urdf(
    hand: Hand | HandDesign,
    options: ModelOptions = DEFAULT_OPTIONS,
    *,
    finger_length: float = DEFAULT_FINGER_LENGTH,
    name: str | None = None,
    joint_maps=None,
    couplings=None,
    object_mesh_file: str | None = None,
) -> str:
    """The hand, its object and the contact frames as URDF text.

    Parameters
    ----------
    hand : Hand or HandDesign
    options : ModelOptions
        Joint limits of fingers that have none of their own.
    finger_length : float
        Metres per reference finger length, > 0 (recorded in :data:`UNITS_ELEMENT`).
    joint_maps : three triples of JointMap, optional
        An imported hand's reading of its maker's file (:attr:`~handsynth.interop.UrdfImport.maps`),
        written as :data:`JOINT_MAP_ELEMENT` elements.
    couplings : handsynth.hands.actuation.Actuation, optional
        The hand's joint 1s (issue 39 item 7): a fixed joint 1 is a ``fixed`` joint turned to its
        value (its counted range in :data:`FINGER_ELEMENT`); a motor on several fingers drives
        its first finger's joint 1, the others ``<mimic>`` it with the ratio of their ratios (the
        motor's name in :data:`MOTOR_ELEMENT`).
    object_mesh_file : str, optional
        For an object of :data:`URDF_MESH_SHAPES`: the mesh file the object link's geometry names
        (the caller writes it, :func:`object_mesh`; ``handsynth export`` writes it beside the URDF).

    Returns
    -------
    str
        A ``palm`` root link (a disc of the palm's diameter); per finger the joints
        ``finger{i}_joint{1,2,3}`` and the fixed frame ``finger{i}_tip``; the object on a
        floating joint ``object_joint`` (a sphere; another shape (issue 40) as a box, a
        cylinder or its mesh file, for viewing and contact, and exactly in
        :data:`OBJECT_ELEMENT`), with fixed frames ``object_contact{i}`` at the contact points
        whose ``z`` axis is the outward normal.
    """
    from ..hands.actuation import INDEPENDENT
    from .urdf_fit import _rot

    h = as_hand(hand)
    from ..hands.objects import Sphere

    shape = None if h.object is None or isinstance(h.object, Sphere) else h.object
    if shape is not None and _urdf_kind(shape) in URDF_MESH_SHAPES and not object_mesh_file:
        raise ParameterError(f"hand {h.name!r}: URDF has no {_urdf_kind(shape)} geometry; the object link names a "
                             "mesh file: give object_mesh_file (handsynth export writes FILE.object.stl)")  # fmt: skip
    L = check_finger_length(finger_length)
    acts = couplings if couplings is not None else INDEPENDENT
    fixed = dict(acts.fixed)
    mimic = {b: (m.fingers[0], r / m.ratios[0]) for m in acts.motors if not m.single
             for b, r in zip(m.fingers[1:], m.ratios[1:], strict=True)}  # fmt: skip
    default = h.name if h.name.startswith("handsynth_") else f"handsynth_{h.name}"  # an import's own, once
    robot = ET.Element("robot", name=xml_name(name or default))
    robot.append(ET.Comment(
        f" written by handsynth; lengths in metres, finger_length {_num(L)} m per model unit; "
        "an unbounded joint range end is written as +-2pi "
    ))  # fmt: skip
    palm_r = _palm_radius(h) * L

    def link(nm: str, geometry: ET.Element | None = None, origin=None, inertial=None,
             collision: bool = False) -> ET.Element:  # fmt: skip
        el = ET.SubElement(robot, "link", name=nm)
        if inertial is not None:  # (mass, centre of mass, (ixx, iyy, izz)) about the centre, link frame
            mass, com, (ixx, iyy, izz) = inertial
            ine = ET.SubElement(el, "inertial")
            ET.SubElement(ine, "origin", xyz=_vec(com), rpy="0 0 0")
            ET.SubElement(ine, "mass", value=_short(mass))
            ET.SubElement(ine, "inertia", ixx=_short(ixx), ixy="0", ixz="0", iyy=_short(iyy), iyz="0",
                          izz=_short(izz))  # fmt: skip
        if geometry is not None:
            vis = ET.SubElement(el, "visual")
            if origin is not None:
                ET.SubElement(vis, "origin", xyz=_vec(origin), rpy="0 0 0")
            g = ET.SubElement(vis, "geometry")
            g.append(geometry)
        if geometry is not None and collision:  # the same shape for contact (a pad)
            col = ET.SubElement(el, "collision")
            ET.SubElement(ET.SubElement(col, "geometry"), geometry.tag, dict(geometry.attrib))
        return el

    def joint(nm: str, kind: str, parent: str, child: str, xyz, rpy=(0.0, 0.0, 0.0), axis=None, limit=None):
        el = ET.SubElement(robot, "joint", name=nm, type=kind)
        ET.SubElement(el, "origin", xyz=_vec(xyz), rpy=_vec(rpy))
        ET.SubElement(el, "parent", link=parent)
        ET.SubElement(el, "child", link=child)
        if axis is not None:
            ET.SubElement(el, "axis", xyz=_vec(axis))
        if limit is not None:
            ET.SubElement(el, "limit", lower=_num(limit[0]), upper=_num(limit[1]), effort="1000", velocity="10")
        return el

    link("palm", ET.Element("cylinder", radius=_num(palm_r), length=_num(0.02 * L)), origin=(0, 0, -0.01 * L))
    for i, f in enumerate(h.fingers):
        n = i + 1
        a, R = finger_frame(h, i)
        lims = finger_limits(h, options, i)
        rl = LINK_RADIUS * L
        mb = BASE_MASS * L / 0.1
        link(f"finger{n}_base", inertial=(mb, (0, 0, 0), (0.4 * mb * rl**2,) * 3))  # a small sphere
        link(f"finger{n}_proximal", ET.Element("cylinder", radius=_short(rl), length=_num(f.l * L)),
             origin=(0, 0, f.l * L / 2), inertial=_rod(f.l * L, rl))  # fmt: skip
        link(f"finger{n}_distal", ET.Element("cylinder", radius=_short(rl), length=_num(f.d * L)),
             origin=(0, 0, f.d * L / 2), inertial=_rod(f.d * L, rl))  # fmt: skip
        # the fingertip frame; with a pad (docs/model.md "Pads") its sphere, for viewers and contact
        # (massless: MuJoCo would give a shape without an inertial the density's mass)
        link(f"finger{n}_tip", ET.Element("sphere", radius=_num(f.tip_radius * L)) if f.tip_radius else None,
             inertial=(0.0, (0, 0, 0), (0.0, 0.0, 0.0)) if f.tip_radius else None,
             collision=bool(f.tip_radius))  # fmt: skip
        axis1 = (math.sin(f.psi), 0.0, math.cos(f.psi))
        if i in fixed:  # a joint 1 the hand fixes: the base turned to its value, no joint
            R1 = R @ _rot(np.asarray(axis1), fixed[i])
            joint(f"finger{n}_joint1", "fixed", "palm", f"finger{n}_base", a * L, _rpy(R1))
        else:
            j1 = joint(f"finger{n}_joint1", "revolute", "palm", f"finger{n}_base", a * L, _rpy(R), axis1, lims[0])
            if i in mimic:
                ET.SubElement(j1, "mimic", joint=f"finger{mimic[i][0] + 1}_joint1", multiplier=_num(mimic[i][1]),
                              offset="0")  # fmt: skip
        extra = {}
        if f.tip_arc is not None:
            extra["tip_arc"] = _num(f.tip_arc)
        if i in fixed:
            extra["theta1_lower"], extra["theta1_upper"] = _num(lims[0][0]), _num(lims[0][1])
        if extra:
            ET.SubElement(robot, FINGER_ELEMENT, finger=str(n), **extra)
        joint(f"finger{n}_joint2", "revolute", f"finger{n}_base", f"finger{n}_proximal", knuckle(f) * L,
              axis=(0, 1, 0), limit=lims[1])  # fmt: skip
        joint(f"finger{n}_joint3", "revolute", f"finger{n}_proximal", f"finger{n}_distal", (0, 0, f.l * L),
              axis=(0, 1, 0), limit=lims[2])  # fmt: skip
        joint(f"finger{n}_tip_joint", "fixed", f"finger{n}_distal", f"finger{n}_tip", (0, 0, f.d * L))
        if (f.k2_scale, f.kr_scale, f.tr_scale) != (1.0, 1.0, 1.0):  # docs/interop.md: the extension element
            ET.SubElement(robot, ACTUATION_ELEMENT, finger=str(n), k2_scale=_num(f.k2_scale), kr_scale=_num(f.kr_scale),
                          tr_scale=_num(f.tr_scale))  # fmt: skip
    for m in acts.motors:
        if not m.single:
            ET.SubElement(robot, MOTOR_ELEMENT, name=xml_name(m.name), joint=f"finger{m.fingers[0] + 1}_joint1")
    ET.SubElement(robot, UNITS_ELEMENT, finger_length=_num(L))
    for i, maps in enumerate(joint_maps or ()):
        for j, m in enumerate(maps):
            attrs = {"finger": str(i + 1), "joint": str(j + 1), "sign": _num(m.sign), "zero": _num(m.zero)}
            if m.joint is not None:
                attrs["file_joint"] = m.joint
            ET.SubElement(robot, JOINT_MAP_ELEMENT, attrs)
    ro = object_radius(h) * L
    mo = OBJECT_DENSITY * 4.0 / 3.0 * math.pi * ro**3
    if shape is None:
        link("object", ET.Element("sphere", radius=_num(ro)), inertial=(mo, (0, 0, 0), (0.4 * mo * ro**2,) * 3))
    else:  # its shape (issue 40): URDF's nearest geometry, the exact one in OBJECT_ELEMENT
        kind = _urdf_kind(shape)
        if kind == "box":
            geometry = ET.Element("box", size=_vec(np.asarray(shape.sides) * L))
        elif kind == "cylinder":
            geometry = ET.Element("cylinder", radius=_num(shape.radius * L), length=_num(shape.length * L))
        else:
            geometry = ET.Element("mesh", filename=str(object_mesh_file))
        re_ = shape.extent * L  # the inertia of a ball of its extent (the model is quasi-static)
        link("object", geometry, inertial=(mo, (0, 0, 0), (0.4 * mo * re_**2,) * 3), collision=True)
        attrs = {"shape": kind}
        for key, value in shape.to_table().items():
            if key == "shape" or (kind == "capsule" and key == "rounding"):
                continue
            flat = np.asarray(value, dtype=float).reshape(-1) * L
            attrs[key] = " ".join(_num(x) for x in flat)
        ET.SubElement(robot, OBJECT_ELEMENT, attrs)
    joint("object_joint", "floating", "palm", "object", (0, 0, 0))
    for i in range(3):
        link(f"object_contact{i + 1}")
        Rn = _frame_with_z(h.normal_array[i])
        joint(f"object_contact{i + 1}_joint", "fixed", "object", f"object_contact{i + 1}", h.contact_array[i] * L,
              _rpy(Rn))  # fmt: skip
    return _pretty(robot)


def to_mjcf(
    hand: Hand | HandDesign,
    params: ManipulationParams = SYMMETRIC_PARAMS,
    options: ModelOptions = DEFAULT_OPTIONS,
    *,
    finger_length: float = DEFAULT_FINGER_LENGTH,
    actuation: str = "under",
    tip_radius: float = TIP_RADIUS,
    gravity: bool = False,
    name: str | None = None,
    couplings=None,
) -> str:
    """The hand and its object as a MuJoCo model (MJCF text).

    Parameters
    ----------
    params : ManipulationParams
        Springs (joint 2: stiffness ``k2 k2_scale``, joint 3: ``k2 Kr k2_scale kr_scale``, N m/rad,
        rest angles ``options.spring_rest``), transmission ``Tr`` and friction ``mu``.
    actuation : {"under", "full"}
        ``under``: a motor on joint 1 (``finger{i}_motor1``) and one fixed tendon per finger
        (``finger{i}_tendon``, length ``q2 + Tr tr_scale q3``) with a motor on it
        (``finger{i}_tendon_motor``): a tendon force ``F`` gives ``tau_2 = F``,
        ``tau_3 = Tr F`` (eq. 8). ``full``: a motor on every joint, no springs.
    tip_radius : float
        Fingertip sphere radius of a hand without pads, reference finger lengths, in (0, 0.2].
        The sphere is centred on the model's fingertip point and the object's collision sphere
        is ``tip_radius`` smaller than the object, so that at a model pose each tip touches the
        object where the model's contact is, along the model's normal. A hand with pads
        (``Finger.tip_radius``, every finger) is exported as it is: each tip sphere is its pad,
        centred on the distal link's end, and the object's sphere has the object's radius.
    gravity : bool
        Off by default (the paper's equilibria carry no external load).
    couplings : handsynth.hands.actuation.Actuation, optional
        With ``actuation="under"``: the hand's joint-1 motors and fixed joints (its hand file's
        ``[actuation]``). A motor on one joint with ratio 1 stays ``finger{i}_motor1``; any other
        motor ``NAME`` becomes a fixed tendon ``NAME_coupling`` (coefficients ``r / |r|^2``, its
        length the motor coordinate) with a motor ``NAME_motor`` on it, and its gear equality
        constraints ``theta_j1 = (r_j / r_0) theta_01``; a fixed joint 1 an equality constraint
        holding it at its value, and no motor.

    Returns
    -------
    str
        Bodies ``palm``, ``finger{i}_base|proximal|distal`` with hinge joints
        ``finger{i}_joint{j}``, sites ``finger{i}_tip``, the free body ``object`` (joint
        ``object_joint``) with sites ``object_contact{i}``; elliptic friction cones with ``mu``.
    """
    h = as_hand(hand)
    L = check_finger_length(finger_length)
    if actuation not in ("under", "full"):
        raise ParameterError(f"actuation = {actuation!r} is not one of: under, full")
    if not (isinstance(tip_radius, int | float) and 0.0 < tip_radius <= 0.2):
        raise ParameterError(f"tip_radius = {tip_radius!r} is outside the allowed range (0, 0.2]")
    ro = object_radius(h)
    shape = _mjcf_shape(h, tip_radius)
    if shape is None and tip_radius >= ro:
        raise ParameterError(f"tip_radius = {tip_radius!r} must be smaller than the object's radius {ro:.4g}")
    pads = h.has_pads
    if pads and not all(f.tip_radius > 0 for f in h.fingers):
        raise ParameterError(f"hand {h.name!r}: the MJCF's object is one sphere, so either every finger has a pad "
                             f"or none (tip_radius {', '.join(f'{r:g}' for r in h.tip_radii)})")  # fmt: skip
    d2, d3 = options.spring_rest
    mu = params.mu
    root = ET.Element("mujoco", model=xml_name(name or f"handsynth_{h.name}"))
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    option = ET.SubElement(root, "option", timestep="0.0002", gravity="0 0 -9.81" if gravity else "0 0 0",
                           cone="elliptic", integrator="implicitfast")  # fmt: skip
    if shape is not None and shape.kind in CCD_SHAPES:
        # MuJoCo meets an ellipsoid or a mesh with its general convex collider, whose default tolerance
        # (1e-6 m, 35 iterations) held 10 of 50 of Table 3's best's ellipsoid grasps at 0.8 kp*, all
        # lost at 1e-12 and 500 (issue 40, benchmarks/README.md "Objects")
        option.set("ccd_tolerance", _num(CCD_TOLERANCE))
        option.set("ccd_iterations", str(CCD_ITERATIONS))
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "joint", damping=_num(0.002 * params.k2), armature=_num(1e-6 * params.k2))
    ET.SubElement(default, "geom", contype="0", conaffinity="0", condim="3", friction=f"{_num(mu)} 0 0",
                  solref="0.002 1", solimp="0.99 0.999 0.0001")  # fmt: skip
    # What a viewer shows: a headlight and a light over the hand, a checkered floor under the
    # palm (visual only), a camera on the hand. None of it takes part in the dynamics.
    vis = ET.SubElement(root, "visual")
    ET.SubElement(vis, "headlight", ambient="0.35 0.35 0.35", diffuse="0.5 0.5 0.5", specular="0.1 0.1 0.1")
    ET.SubElement(vis, "global", offwidth="1280", offheight="960")
    asset = ET.SubElement(root, "asset")
    ET.SubElement(asset, "texture", name="floor", type="2d", builtin="checker", rgb1="0.82 0.84 0.86",
                  rgb2="0.68 0.7 0.74", width="256", height="256")  # fmt: skip
    ET.SubElement(asset, "material", name="floor", texture="floor", texrepeat="8 8", reflectance="0.05")
    ET.SubElement(asset, "texture", name="sky", type="skybox", builtin="gradient", rgb1="0.93 0.95 0.98",
                  rgb2="0.75 0.8 0.88", width="64", height="64")  # fmt: skip
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "light", name="key", pos=_vec((0.6 * L, -0.8 * L, 2.5 * L)), dir="-0.2 0.3 -1",
                  diffuse="0.6 0.6 0.6", castshadow="true")  # fmt: skip
    ET.SubElement(world, "geom", name="floor", type="plane", size=_vec((3 * L, 3 * L, 0.1 * L)),
                  pos=_vec((0, 0, -0.03 * L)), material="floor", contype="0", conaffinity="0", group="1")  # fmt: skip
    ET.SubElement(world, "camera", name="overview", pos=_vec((1.4 * L, -1.6 * L, 2.1 * L)), mode="targetbody",
                  target="palm", fovy="40")  # fmt: skip
    palm_r = _palm_radius(h) * L
    palm = ET.SubElement(world, "body", name="palm", pos="0 0 0")
    ET.SubElement(palm, "geom", name="palm", type="cylinder", size=f"{_num(palm_r)} {_num(0.01 * L)}",
                  pos=_vec((0, 0, -0.01 * L)), rgba="0.5 0.5 0.55 1")  # fmt: skip
    lr = 0.5 * tip_radius * L  # link radius (visual; the links carry their mass explicitly)
    tendons, motors = [], []
    from ..hands.actuation import INDEPENDENT, Actuation

    acts = INDEPENDENT if couplings is None else couplings
    if not isinstance(acts, Actuation):
        raise ParameterError(f"couplings = {couplings!r:.60} is not an Actuation")
    own_motor = {m.fingers[0] for m in acts.motors if m.single}
    for i, f in enumerate(h.fingers):
        n = i + 1
        a, R = finger_frame(h, i)
        lims = finger_limits(h, options, i)
        ks, krs, trs = f.k2_scale, f.kr_scale, f.tr_scale
        base = ET.SubElement(palm, "body", name=f"finger{n}_base", pos=_vec(a * L),
                             xyaxes=_vec(np.r_[R[:, 0], R[:, 1]]))  # fmt: skip
        ET.SubElement(base, "joint", name=f"finger{n}_joint1", type="hinge",
                      axis=_vec((math.sin(f.psi), 0.0, math.cos(f.psi))), range=_vec(lims[0]))  # fmt: skip
        # the base's mass is its sphere's: no less than at tips of 0.005 L (below, MuJoCo refuses the
        # body's inertia as zero; the replays' tips of 0.001 L need it)
        ET.SubElement(base, "geom", type="sphere", size=_num(max(lr, 0.0025 * L)), rgba="0.3 0.3 0.3 1")
        if f.offset != 0.0:  # the knuckle link, drawn (its mass is the base's)
            ET.SubElement(base, "geom", type="capsule", fromto=_vec(np.r_[0, 0, 0, knuckle(f) * L]), size=_num(lr),
                          mass="0", group="1", rgba="0.3 0.3 0.3 1")  # fmt: skip
        prox = ET.SubElement(base, "body", name=f"finger{n}_proximal", **({"pos": _vec(knuckle(f) * L)}
                                                                          if f.offset != 0.0 else {}))  # fmt: skip
        spring2 = {"stiffness": _num(params.k2 * ks), "springref": _num(d2)} if actuation == "under" else {}
        ET.SubElement(prox, "joint", name=f"finger{n}_joint2", type="hinge", axis="0 1 0", range=_vec(lims[1]),
                      **spring2)  # fmt: skip
        ET.SubElement(prox, "geom", type="capsule", fromto=_vec((0, 0, 0, 0, 0, f.l * L)), size=_num(lr),
                      mass=_num(LINK_MASS * f.l * L / 0.1), rgba="0.2 0.45 0.8 1")  # fmt: skip
        ET.SubElement(prox, "geom", type="capsule", fromto=_vec((0, 0, 0, 0, 0, f.l * L)),
                      size=_short(VISUAL_LINK_RADIUS * L), mass="0", group="1", rgba="0.25 0.5 0.85 1")  # fmt: skip
        dist = ET.SubElement(prox, "body", name=f"finger{n}_distal", pos=_vec((0, 0, f.l * L)))
        k3 = params.k2 * params.Kr * ks * krs
        spring3 = {"stiffness": _num(k3), "springref": _num(d3)} if actuation == "under" else {}
        ET.SubElement(dist, "joint", name=f"finger{n}_joint3", type="hinge", axis="0 1 0", range=_vec(lims[2]),
                      **spring3)  # fmt: skip
        ET.SubElement(dist, "geom", type="capsule", fromto=_vec((0, 0, 0, 0, 0, f.d * L)), size=_num(lr),
                      mass=_num(LINK_MASS * f.d * L / 0.1), rgba="0.2 0.6 0.9 1")  # fmt: skip
        ET.SubElement(dist, "geom", type="capsule", fromto=_vec((0, 0, 0, 0, 0, f.d * L)),
                      size=_short(0.85 * VISUAL_LINK_RADIUS * L), mass="0", group="1",
                      rgba="0.3 0.65 0.95 1")  # fmt: skip
        ET.SubElement(dist, "geom", name=f"finger{n}_tip", type="sphere", pos=_vec((0, 0, f.d * L)),
                      size=_num((f.tip_radius if pads else tip_radius) * L), contype="1", conaffinity="2",
                      friction=f"{_num(mu)} 0 0",
                      rgba="0.9 0.4 0.2 1")  # fmt: skip
        ET.SubElement(dist, "site", name=f"finger{n}_tip", pos=_vec((0, 0, f.d * L)), size=_num(0.5 * lr))
        if actuation == "under":
            tendons.append((f"finger{n}_tendon", ((f"finger{n}_joint2", 1.0), (f"finger{n}_joint3", params.Tr * trs))))
            if i in own_motor:
                motors.append(("joint", f"finger{n}_motor1", f"finger{n}_joint1"))
            motors.append(("tendon", f"finger{n}_tendon_motor", f"finger{n}_tendon"))
        else:
            motors += [("joint", f"finger{n}_motor{j}", f"finger{n}_joint{j}") for j in (1, 2, 3)]
    obj = ET.SubElement(world, "body", name="object", pos=_vec((0, 0, 0.5 * L)))
    ET.SubElement(obj, "freejoint", name="object_joint")
    if shape is None:  # the paper's ball, as before
        geom = {"type": "sphere", "size": _num((ro if pads else ro - tip_radius) * L)}
    else:  # its shape (issue 40), shrunk by the point contacts' tip spheres
        geom = shape.mjcf_geom(0.0 if pads else tip_radius, L)
        if geom["type"] == "mesh":
            asset = root.find("asset")
            if asset is None:
                asset = ET.Element("asset")
                root.insert(list(root).index(world), asset)
            ET.SubElement(asset, "mesh", name="object_mesh", vertex=geom.pop("vertex"))
            geom["mesh"] = "object_mesh"
    ET.SubElement(obj, "geom", name="object", **geom, contype="2", conaffinity="1", friction=f"{_num(mu)} 0 0",
                  density=_num(OBJECT_DENSITY), rgba="0.85 0.75 0.2 0.6")  # fmt: skip
    for i in range(3):
        Rn = _frame_with_z(h.normal_array[i])
        ET.SubElement(obj, "site", name=f"object_contact{i + 1}", pos=_vec(h.contact_array[i] * L),
                      xyaxes=_vec(np.r_[Rn[:, 0], Rn[:, 1]]), size=_num(0.5 * lr))  # fmt: skip
    equalities = []
    if actuation == "under":
        for m in acts.motors:
            if m.single:
                continue  # finger{i}_motor1, made with its finger
            joints = [f"finger{i + 1}_joint1" for i in m.fingers]
            r = np.array(m.ratios)
            tendons.append((f"{xml_name(m.name)}_coupling", tuple(zip(joints, r / (r @ r), strict=True))))
            motors.append(("tendon", f"{xml_name(m.name)}_motor", f"{xml_name(m.name)}_coupling"))
            equalities += [(joints[j], joints[0], (0.0, r[j] / r[0])) for j in range(1, len(joints))]
        equalities += [(f"finger{i + 1}_joint1", None, (v, 0.0)) for i, v in acts.fixed]
    if tendons:
        ten = ET.SubElement(root, "tendon")
        for nm, parts in tendons:
            fx = ET.SubElement(ten, "fixed", name=nm)
            for joint, coef in parts:
                ET.SubElement(fx, "joint", joint=joint, coef="1" if coef == 1.0 else _num(coef))
    if equalities:  # joint1 = c0 + c1 joint2 (MuJoCo's polynomial joint equality), or fixed at c0
        eq = ET.SubElement(root, "equality")
        for j1, j2, (c0, c1) in equalities:
            extra = {"joint2": j2} if j2 is not None else {}
            ET.SubElement(eq, "joint", joint1=j1, polycoef=f"{_num(c0)} {_num(c1)} 0 0 0", solref="0.0005 1",
                          solimp="0.9999 0.9999 0.001",
                          **extra)  # fmt: skip
    act = ET.SubElement(root, "actuator")
    for kind, nm, target in motors:
        ET.SubElement(act, "motor", name=nm, gear="1", ctrllimited="false", **{kind: target})
    return _pretty(root)
