"""A URDF hand in: three chains of three revolute joints off one palm link become a
:class:`~handsynth.hands.hand.Hand`, or one line says which joint breaks which assumption.

Parsed with ``yourdfpy`` (the ``interop`` extra). The model's class, checked at ``q = 0`` in
the palm (root) frame, lengths over ``finger_length``:

- each tip link's chain up to the palm holds exactly three revolute (or continuous) joints,
  and fixed joints only besides;
- joint 1 sits in the palm plane (``z = 0``); joint 2 at the same point; joint 2's axis
  ``w0`` is horizontal and ``u = w0 x z`` points from the base toward the palm centre;
- joint 3's axis is parallel to joint 2's (same sense); joint 3 lies ``l > 0`` straight above
  the base and the tip ``d > 0`` straight above joint 3 (the finger points up at zero);
- joint 1's axis is ``cos psi z + sin psi u`` with ``psi`` in ``[0, pi/2]``.

Refused besides: a mimic joint on a finger's chain (the model's joints are independent), a
tip named twice, a link that is two joints' child or a cycle of joints, malformed XML and
any DOCTYPE (no lenient re-parse, no entities). Per-finger spring and pulley scales come
from ``<handsynth_actuation>`` elements (:data:`~handsynth.interop.export.ACTUATION_ELEMENT`).

A tip link's collision sphere, centred on the tip frame, is the finger's pad (``tip_radius``,
docs/model.md "Pads"), as the export writes it.

The contacts come from fixed frames ``object_contact{i}`` of the object link (origin = the
contact point, ``z`` = the outward normal, as :func:`~handsynth.interop.to_urdf` writes them),
else from the ``contacts`` / ``normals`` arguments.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..design import JointLimits, ParameterError
from ..hands.hand import Finger, Hand
from .export import ACTUATION_ELEMENT, DEFAULT_FINGER_LENGTH, UNBOUNDED, check_finger_length

__all__ = ["UrdfError", "load_urdf", "DEFAULT_TIPS"]

DEFAULT_TIPS = ("finger1_tip", "finger2_tip", "finger3_tip")
TOL = 1e-9
"""Geometric tolerance of the class checks, in reference finger lengths (and radians)."""


class UrdfError(ParameterError):
    """A URDF that cannot be read, or that lies outside the model's class (one line)."""


MAX_URDF_BYTES = 16 * 1024 * 1024
"""The largest URDF read (16 MiB; a hand's is a few KiB, meshes are files of their own)."""


def _strict_xml(data: bytes, path: str | Path):
    """``data`` parsed as plain XML, or :class:`UrdfError`: malformed XML, and any DOCTYPE (a
    DTD, entities: a URDF has none) are refused, so that no lenient re-parse (yourdfpy's
    ``recover`` fallback) or entity expansion ever changes what the file says."""
    import xml.etree.ElementTree as ET
    import xml.parsers.expat as expat

    def doctype(*_: object) -> None:
        raise UrdfError(f"URDF {str(path)!r} has a DOCTYPE (a DTD or entities); a URDF has none")

    probe = expat.ParserCreate()
    probe.StartDoctypeDeclHandler = doctype
    try:
        probe.Parse(data, True)
        return ET.fromstring(data)
    except (expat.ExpatError, ET.ParseError) as exc:
        raise UrdfError(f"URDF {str(path)!r} cannot be read: {' '.join(str(exc).split())[:200]}") from None


def _parse(path: str | Path):
    """The yourdfpy robot and the plain XML root of a URDF file, read once."""
    import io

    try:
        import yourdfpy
    except ImportError:  # pragma: no cover - the extra is installed by make test
        raise UrdfError("reading URDF needs yourdfpy: pip install 'handsynth[interop]'") from None
    p = Path(path)
    if not p.is_file():
        raise UrdfError(f"URDF {str(path)!r} is not a readable file")
    try:
        with p.open("rb") as f:
            data = f.read(MAX_URDF_BYTES + 1)
    except OSError as exc:
        raise UrdfError(f"URDF {str(path)!r} cannot be read: {exc.strerror or exc}") from None
    if len(data) > MAX_URDF_BYTES:
        raise UrdfError(f"URDF {str(path)!r} is over {MAX_URDF_BYTES:,} bytes")
    root = _strict_xml(data, path)
    try:
        urdf = yourdfpy.URDF.load(io.BytesIO(data), build_scene_graph=False, load_meshes=False,
                                  build_collision_scene_graph=False, load_collision_meshes=False)  # fmt: skip
    except Exception as exc:  # lxml syntax errors, missing attributes, ...: all one line
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise UrdfError(f"URDF {str(path)!r} cannot be read: {msg[:200]}") from None
    return urdf.robot, root


def _actuation(root, path: str | Path) -> dict[int, dict[str, float]]:
    """Per finger, the spring and pulley scales of ``<handsynth_actuation>`` elements."""
    out: dict[int, dict[str, float]] = {}
    for el in root.findall(ACTUATION_ELEMENT):
        where = f"URDF {str(path)!r}: <{ACTUATION_ELEMENT} finger={el.get('finger')!r}>"
        if el.get("finger") not in ("1", "2", "3") or int(el.get("finger")) in out:
            raise UrdfError(f"{where}: finger must be 1, 2 or 3, once each")
        scales = {}
        for key in ("k2_scale", "kr_scale", "tr_scale"):
            try:
                scales[key] = float(el.get(key, "1"))
            except ValueError:
                raise UrdfError(f"{where}: {key} = {el.get(key)!r} is not a number") from None
        out[int(el.get("finger"))] = scales
    return out


def _check_tree(robot, path: str | Path) -> dict:
    """The joints by child link, after refusing a link that is two joints' child and a cycle
    (either would make the walk up to the palm wrong or endless)."""
    by_child: dict = {}
    for j in robot.joints:
        if j.child in by_child:
            raise UrdfError(f"URDF {str(path)!r}: link {j.child!r} is the child of two joints "
                            f"({by_child[j.child].name!r}, {j.name!r}); a URDF is a tree")  # fmt: skip
        by_child[j.child] = j
    for start in by_child:
        seen, link = {start}, by_child[start].parent
        while link in by_child:
            if link in seen:
                raise UrdfError(f"URDF {str(path)!r}: the joints form a cycle through link {link!r}; a URDF is a tree")
            seen.add(link)
            link = by_child[link].parent
    return by_child


def _limits(joint, name: str) -> tuple[float, float]:
    if joint.type == "continuous":
        return (-math.inf, math.inf)
    lim = joint.limit
    if lim is None or lim.lower is None or lim.upper is None:
        raise UrdfError(f"joint {name!r} is revolute but has no <limit lower upper>")
    lo, hi = float(lim.lower), float(lim.upper)
    lo = -math.inf if lo <= -UNBOUNDED + 1e-9 else lo
    hi = math.inf if hi >= UNBOUNDED - 1e-9 else hi
    return lo, hi


def load_urdf(
    path: str | Path,
    tips: tuple[str, str, str] | list[str] = DEFAULT_TIPS,
    *,
    finger_length: float = DEFAULT_FINGER_LENGTH,
    contacts=None,
    normals=None,
    default_contacts=None,
    name: str | None = None,
) -> Hand:
    """The general hand a URDF describes.

    Parameters
    ----------
    path : str or Path
    tips : three link names
        The fingertip frames, finger 1 first.
    finger_length : float
        Metres per reference finger length (the unit of the hand), > 0.
    contacts, normals : (3, 3) array-like, optional
        Contact points and outward normals (None: through the object's origin) in the object
        frame, model units, for a URDF without ``object_contact{i}`` frames; refused where the
        URDF has its own.
    default_contacts : (3, 3) array-like, optional
        Contacts (normals through the origin) taken silently where the URDF has none and
        ``contacts`` is not given.

    Returns
    -------
    Hand
        Every finger with its own joint limits from the URDF.

    Raises
    ------
    UrdfError
        One line: the file, the joint and the assumption it breaks.
    """
    L = check_finger_length(finger_length)
    robot, xml_root = _parse(path)
    if not isinstance(tips, list | tuple) or len(tips) != 3 or not all(isinstance(t, str) for t in tips):
        raise UrdfError(f"tips = {tips!r} must be three link names")
    if len(set(tips)) != 3:
        twice = next(t for t in tips if list(tips).count(t) > 1)
        raise UrdfError(f"tips: {twice!r} is named twice; give three different tip links, finger 1 first")
    links = {lk.name for lk in robot.links}
    link_by_name = {lk.name: lk for lk in robot.links}
    by_child = _check_tree(robot, path)
    scales = _actuation(xml_root, path)
    roots = [lk for lk in links if lk not in by_child]
    if len(roots) != 1:
        raise UrdfError(f"URDF {str(path)!r} has {len(roots)} root links; a hand has one (the palm)")
    palm = roots[0]
    for t in tips:
        if t not in links:
            raise UrdfError(f"tip frame {t!r} is missing from {str(path)!r} (links: {', '.join(sorted(links))[:160]})")

    def world(link: str) -> np.ndarray:
        """Placement of ``link`` in the palm frame at q = 0, (4, 4)."""
        T = np.eye(4)
        while link != palm:
            j = by_child[link]
            T = (j.origin if j.origin is not None else np.eye(4)) @ T
            link = j.parent
        return T

    fingers, lims = [], []
    for i, tip in enumerate(tips):
        chain, link = [], tip
        while link != palm:
            j = by_child[link]
            if j.type in ("prismatic", "planar", "floating"):
                raise UrdfError(f"joint {j.name!r} on the chain of {tip!r} is {j.type}: the model's fingers have "
                                "three revolute joints")  # fmt: skip
            if j.type in ("revolute", "continuous"):
                if getattr(j, "mimic", None) is not None:
                    raise UrdfError(f"joint {j.name!r} on the chain of {tip!r} mimics {j.mimic.joint!r}: the model's "
                                    "fingers have three independent joints")  # fmt: skip
                chain.append(j)
            link = j.parent
        chain.reverse()
        if len(chain) != 3:
            raise UrdfError(f"the chain from the palm to {tip!r} has {len(chain)} revolute joints; the model's "
                            "fingers have three")  # fmt: skip
        T = [world(j.child) for j in chain]  # joint frames (a joint's frame is its child's at q = 0)
        pos = [t[:3, 3] / L for t in T]
        axes = []
        for j, t in zip(chain, T, strict=True):
            ax = np.asarray(j.axis if j.axis is not None else (1.0, 0.0, 0.0), dtype=float)
            if ax.shape != (3,) or not np.isfinite(ax).all():
                raise UrdfError(f"joint {j.name!r}: <axis xyz> must be three finite numbers (got {ax.size})")
            n = float(np.linalg.norm(ax))
            if not n > 0:
                raise UrdfError(f"joint {j.name!r} has an axis of zero length")
            axes.append(t[:3, :3] @ (ax / n))
        tip_pos = world(tip)[:3, 3] / L
        j1, j2, j3 = (j.name for j in chain)
        z = np.array([0.0, 0.0, 1.0])
        a, k, w0 = pos[0], axes[0], axes[1]
        if abs(a[2]) > TOL:
            raise UrdfError(f"joint {j1!r} sits {a[2] * L:.4g} m off the palm plane; the model's bases lie in it")
        v0 = np.cross(k, w0)  # the common normal of joints 1 and 2 at zero (hand.Finger.offset)
        offset = -float((pos[1] - a) @ v0)
        if np.linalg.norm(pos[1] - a + offset * v0) > TOL:
            raise UrdfError(f"joint {j2!r} does not sit on joint {j1!r}'s axis or on the common normal of the two "
                            "axes: the model's joint 2 is the base, or a DH offset along that normal")  # fmt: skip
        if abs(w0[2]) > TOL:
            raise UrdfError(f"joint {j2!r}'s axis is not horizontal at zero: the model's flexion axis is "
                            "z x u, u toward the palm centre")  # fmt: skip
        if np.linalg.norm(np.cross(axes[2], w0)) > TOL or axes[2] @ w0 < 0:
            raise UrdfError(f"joint {j3!r}'s axis is not parallel to joint {j2!r}'s (same sense): the model's "
                            "two flexion axes are")  # fmt: skip
        u = np.cross(w0, z)
        radius = float(np.hypot(a[0], a[1]))
        if radius > TOL and np.linalg.norm(u + a / radius) > 1e-7:
            raise UrdfError(f"joint {j2!r}'s axis is not perpendicular to the direction from the base to the "
                            "palm centre (or flexes away from it): the model's fingers flex toward it")  # fmt: skip
        gamma = math.atan2(a[1], a[0]) if radius > TOL else math.atan2(-u[1], -u[0])
        l_vec, d_vec = pos[2] - pos[1], tip_pos - pos[2]
        l, d = float(l_vec @ z), float(d_vec @ z)
        if np.linalg.norm(l_vec - l * z) > TOL or l <= 0:
            raise UrdfError(f"joint {j3!r} is not straight above joint {j2!r} at zero: the model's finger points "
                            "up (z) at q = 0")  # fmt: skip
        if np.linalg.norm(d_vec - d * z) > TOL or d <= 0:
            raise UrdfError(f"tip {tip!r} is not straight above joint {j3!r} at zero: the model's finger points "
                            "up (z) at q = 0")  # fmt: skip
        if abs(k @ w0) > TOL or k @ z < -TOL or k @ u < -TOL:
            raise UrdfError(f"joint {j1!r}'s axis ({k[0]:.4g}, {k[1]:.4g}, {k[2]:.4g}) in the palm frame is not "
                            "cos(psi) z + sin(psi) u with psi "
                            "in [0, pi/2] (u toward the palm centre): neither vertical nor tilted toward the centre "
                            "in the palm-normal plane")  # fmt: skip
        psi = math.atan2(max(float(k @ u), 0.0), max(float(k @ z), 0.0))
        pad = _pad(link_by_name[tip], L)
        try:
            limits = JointLimits(*(_limits(j, j.name) for j in chain), name="urdf")
            fingers.append(
                Finger(
                    gamma=gamma,
                    radius=radius,
                    l=l,
                    d=d,
                    psi=psi,
                    limits=limits,
                    offset=offset,
                    tip_radius=pad,
                    **scales.get(i + 1, {}),
                )
            )
        except ParameterError as exc:
            raise UrdfError(f"finger {i + 1} ({j1}): {exc}") from None
        lims.append(limits)

    ct, nm = _contacts(robot, by_child, world, L)
    if ct is not None and contacts is not None:
        raise UrdfError(f"URDF {str(path)!r} has its own object_contact1..3 frames; contacts given besides do not "
                        "apply")  # fmt: skip
    if ct is None:
        if contacts is None and default_contacts is None:
            raise UrdfError(f"URDF {str(path)!r} has no object_contact1..3 frames; give the contacts")
        ct, nm = (contacts, normals) if contacts is not None else (default_contacts, None)
    return Hand(fingers=tuple(fingers), contacts=tuple(map(tuple, np.asarray(ct, float))),
                normals=None if nm is None else tuple(map(tuple, np.asarray(nm, float))),
                name=name or robot.name)  # fmt: skip


def _pad(link, L: float) -> float:
    """The fingertip pad of a tip link (docs/model.md "Pads"): the radius of its collision sphere,
    in finger lengths, as :func:`~handsynth.interop.to_urdf` writes it (centred on the tip frame);
    0 where it has none."""
    spheres = [c for c in (link.collisions or []) if c.geometry is not None and c.geometry.sphere is not None]
    if not spheres:
        return 0.0
    if len(spheres) > 1:
        raise UrdfError(f"tip link {link.name!r} has {len(spheres)} collision spheres; a pad is one")
    c = spheres[0]
    off = 0.0 if c.origin is None else float(np.linalg.norm(np.asarray(c.origin)[:3, 3]))
    if off > TOL * L:
        raise UrdfError(f"tip link {link.name!r}: its collision sphere sits off the tip frame by {off:.4g} m; a pad "
                        "is centred on the distal link's end (the tip frame)")  # fmt: skip
    return float(c.geometry.sphere.radius) / L


def _contacts(robot, by_child, world, L):
    """``object_contact{i}`` frames relative to their (common) parent link, or (None, None)."""
    names = [f"object_contact{i}" for i in (1, 2, 3)]
    if not all(n in by_child for n in names):
        return None, None
    parents = {by_child[n].parent for n in names}
    if len(parents) != 1:
        raise UrdfError("object_contact1..3 hang off different links; they are frames of one object")
    obj = parents.pop()
    T_obj = world(obj)
    inv = np.linalg.inv(T_obj)
    ct, nm = [], []
    for n in names:
        T = inv @ world(n)
        ct.append(T[:3, 3] / L)
        nm.append(T[:3, 2])
    return np.array(ct), np.array(nm)
