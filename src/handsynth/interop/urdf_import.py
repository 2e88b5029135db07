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
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..design import JointLimits, ParameterError
from ..hands.actuation import Actuation, Motor
from ..hands.hand import Finger, Hand
from ..hands.units import FINGER_LENGTH_RANGE
from .export import (
    ACTUATION_ELEMENT,
    FINGER_ELEMENT,
    MOTOR_ELEMENT,
    OBJECT_ELEMENT,
    UNBOUNDED,
    UNITS_ELEMENT,
    check_finger_length,
)
from .urdf_fit import ANGLE_TOL, PalmFrame, _rot

__all__ = ["UrdfError", "UrdfImport", "load_urdf", "import_urdf", "parse_tips", "check_kinematics", "DEFAULT_TIPS"]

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


def _xacro(path: Path, args: dict[str, str] | None, package_dirs) -> bytes:
    """A xacro file compiled to URDF without ROS (``xacrodoc``) in a child process whose
    expressions are arithmetic only, under memory, time and output limits
    (:mod:`~handsynth.interop.xacro_safe`): its ``$(arg NAME)`` from ``args``, its ``$(find PKG)``
    from ``package_dirs`` (folders holding the packages); one line otherwise."""
    import json
    import subprocess
    import sys

    from . import xacro_safe

    try:
        import xacrodoc  # noqa: F401
    except ImportError:  # pragma: no cover - the extra is installed by make test
        raise UrdfError("reading xacro needs xacrodoc: pip install 'handsynth[interop]'") from None
    dirs = [str(Path(d).resolve()) for d in (package_dirs or [])]
    for d in dirs:
        if not Path(d).is_dir():
            raise UrdfError(f"package folder {d!r} is not a folder")
    request = {"path": str(path.resolve()), "args": dict(args or {}), "package_dirs": dirs,
               "max_bytes": MAX_URDF_BYTES}  # fmt: skip
    try:
        run = subprocess.run([sys.executable, xacro_safe.__file__], input=json.dumps(request).encode(),
                             capture_output=True, timeout=xacro_safe.TIME_LIMIT, check=False)  # fmt: skip
    except subprocess.TimeoutExpired:
        raise UrdfError(f"xacro {str(path)!r} did not compile within {xacro_safe.TIME_LIMIT:g} s") from None
    if run.returncode == 0:
        return run.stdout
    try:
        err = json.loads(run.stderr.decode(errors="replace"))
    except ValueError:  # the child died (the memory limit outside Python's reach, a signal)
        tail = " ".join(run.stderr.decode(errors="replace").split())[-200:]
        raise UrdfError(f"xacro {str(path)!r} cannot be compiled (exit status {run.returncode}): "
                        f"{tail or 'no message'}") from None  # fmt: skip
    msg = err["error"][:240]
    if err["kind"] == "package":
        where = f" in {', '.join(dirs)}" if dirs else ""
        raise UrdfError(f"xacro {str(path)!r}: {msg}{where}; give the folder that holds it with --package-dir DIR")
    if err["kind"] in ("memory", "size"):
        raise UrdfError(f"xacro {str(path)!r} is refused: {msg}")
    raise UrdfError(f"xacro {str(path)!r} cannot be compiled: {msg}")


XACRO_NAMESPACE = b"ros.org/wiki/xacro"


def _is_xacro(path: Path, xacro: bool | None) -> bool:
    """Compile with xacro only when asked: ``xacro=True``, or ``None`` and a ``.xacro`` name.
    A ``.urdf`` is XML, never run through xacro (issue 39 item 1)."""
    return path.name.endswith(".xacro") if xacro is None else bool(xacro)


def _parse(path: str | Path, xacro_args: dict[str, str] | None = None, package_dirs=None, xacro: bool | None = None):
    """The yourdfpy robot and the plain XML root of a URDF (or xacro) file, read once."""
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
    if _is_xacro(p, xacro):
        data = _xacro(p, xacro_args, package_dirs)
    elif xacro_args or package_dirs:
        what = f"the xacro arguments {sorted(xacro_args)}" if xacro_args else "--package-dir"
        raise UrdfError(f"{str(path)!r} is read as plain URDF (not a .xacro name): {what} do not apply; give "
                        "--xacro to compile it with xacro")  # fmt: skip
    root = _strict_xml(data, path)
    if not _is_xacro(p, xacro) and XACRO_NAMESPACE in data and _uses_xacro(root):
        raise UrdfError(f"URDF {str(path)!r} uses xacro (its namespace and ${{...}} or xacro: elements); a .urdf "
                        "is read as plain XML: give --xacro (Python: xacro=True) to compile it, with its "
                        "expressions limited to arithmetic")  # fmt: skip
    try:
        with warnings.catch_warnings():  # a non-finite <origin> is refused by name below, not warned of here
            warnings.simplefilter("ignore", RuntimeWarning)
            urdf = yourdfpy.URDF.load(io.BytesIO(data), build_scene_graph=False, load_meshes=False,
                                      build_collision_scene_graph=False, load_collision_meshes=False)  # fmt: skip
    except Exception as exc:  # lxml syntax errors, missing attributes, ...: all one line
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise UrdfError(f"URDF {str(path)!r} cannot be read: {msg[:200]}") from None
    return urdf.robot, root, data


def _uses_xacro(root) -> bool:
    """Whether a plain-XML read of the file would see xacro's elements or expressions."""
    for el in root.iter():
        if isinstance(el.tag, str) and XACRO_NAMESPACE.decode() in el.tag:
            return True
        if any("${" in v or "$(" in v for v in el.attrib.values()) or "${" in (el.text or ""):
            return True
    return False


def _per_finger(root, path: str | Path, element: str, keys: tuple[str, ...],
                default: str | None = None) -> dict[int, dict[str, float]]:  # fmt: skip
    """Per finger, the numbers ``keys`` of the ``element`` elements (one a finger, ``finger="1"``
    to ``"3"``); a key the element does not give is ``default``, or left out without one."""
    out: dict[int, dict[str, float]] = {}
    for el in root.findall(element):
        where = f"URDF {str(path)!r}: <{element} finger={el.get('finger')!r}>"
        if el.get("finger") not in ("1", "2", "3") or int(el.get("finger")) in out:
            raise UrdfError(f"{where}: finger must be 1, 2 or 3, once each")
        vals = {}
        for key in keys:
            raw = el.get(key, default)
            if raw is None:
                continue
            try:
                vals[key] = float(raw)
            except ValueError:
                raise UrdfError(f"{where}: {key} = {raw!r} is not a number") from None
        out[int(el.get("finger"))] = vals
    return out


def _actuation(root, path: str | Path) -> dict[int, dict[str, float]]:
    """Per finger, the spring and pulley scales of ``<handsynth_actuation>`` elements (1 where not given)."""
    return _per_finger(root, path, ACTUATION_ELEMENT, ("k2_scale", "kr_scale", "tr_scale"), default="1")


def _finger_extras(root, path: str | Path) -> dict[int, dict[str, float]]:
    """Per finger, what :data:`~handsynth.interop.export.FINGER_ELEMENT` records: ``tip_arc``
    and a fixed joint 1's counted range ``theta1_lower`` / ``theta1_upper`` (rad)."""
    return _per_finger(root, path, FINGER_ELEMENT, ("tip_arc", "theta1_lower", "theta1_upper"))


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


def _names(items, n: int = 8) -> str:
    """Whole names, ``n`` at most, then how many more (never a name cut in two)."""
    items = list(items)
    more = f", and {len(items) - n} more" if len(items) > n else ""
    return ", ".join(items[:n]) + more


def _missing_tips(tip: str, path, robot, by_child: dict, root: str) -> str:
    """The refusal of a missing tip, after the structure (issue 39 item 23): where no chain from
    the root to a leaf link has two or three revolute joints, that is what the file breaks; else
    the leaves that could be tips."""
    parents = {j.parent for j in robot.joints}
    leaves = sorted(lk.name for lk in robot.links if lk.name not in parents and lk.name != root)
    counts = {}
    for leaf in leaves:
        k, link = 0, leaf
        while link in by_child:
            k += by_child[link].type in ("revolute", "continuous")
            link = by_child[link].parent
        counts[leaf] = k
    fits = [lf for lf in leaves if counts[lf] in (2, 3)]
    if not fits:
        seen = sorted({c for c in counts.values()})
        return (f"URDF {str(path)!r} has no chain of two or three revolute joints from its root {root!r} to a leaf "
                f"link (the leaves' chains have {'/'.join(map(str, seen)) or 'no'} revolute joints: "
                f"{_names(f'{lf} ({counts[lf]})' for lf in leaves)}); the model's fingers have three, or two with "
                "joint 1 fixed")  # fmt: skip
    return (
        f"tip frame {tip!r} is missing from {str(path)!r}; links at the end of a chain of two or three revolute "
        f"joints: {_names(fits)}; give the tips with --tips T1,T2,T3 (LINK or LINK:x,y,z)"
    )


def _finite(lim: tuple[float, float]) -> tuple[float, float]:
    """A range with its infinite ends at +-pi (a continuous joint's turn)."""
    return (max(lim[0], -math.pi), min(lim[1], math.pi))


def _limits(joint, name: str) -> tuple[float, float]:
    if joint.type == "continuous":
        return (-math.inf, math.inf)
    lim = joint.limit
    if lim is None or lim.lower is None or lim.upper is None:
        raise UrdfError(f"joint {name!r} is revolute but has no <limit lower upper>")
    lo, hi = float(lim.lower), float(lim.upper)
    if not lo <= hi:  # reversed, or not a number: never sorted into a range the file does not give
        raise UrdfError(f"joint {name!r}: <limit lower={lo:g} upper={hi:g}> is not a range (lower must be <= "
                        "upper, both numbers)")  # fmt: skip
    lo = -math.inf if lo <= -UNBOUNDED + 1e-9 else lo
    hi = math.inf if hi >= UNBOUNDED - 1e-9 else hi
    return lo, hi


@dataclass(frozen=True, eq=False)
class UrdfImport:
    """A file's hand, and how the model reads the file (:func:`import_urdf`).

    Attributes
    ----------
    hand : Hand
        The model's hand (lengths in finger lengths).
    actuation : Actuation
        Its joint 1s: fixed where the file's finger has two joints, geared where the file has
        ``mimic`` joints, else a motor each.
    maps : tuple of three (JointMap, JointMap, JointMap)
        Per finger and joint, ``theta_model = sign q_file + zero`` (:class:`~handsynth.interop.urdf_fit.JointMap`).
    palm : PalmFrame
        The model's palm frame in the file's root frame.
    finger_length : float
        Metres per finger length.
    tips : tuple of three str
        The tip links; ``tip_offsets`` ``(3, 3)`` their points in those links (metres).
    root : str
        The file's root link.
    urdf : bytes
        The URDF read (a xacro file's, compiled).
    unit_source : str
        Where ``finger_length`` came from (given, the file's ``<handsynth_units>``, or finger 1).
    """

    hand: Hand
    actuation: Actuation
    maps: tuple
    palm: PalmFrame
    finger_length: float
    tips: tuple[str, str, str]
    tip_offsets: np.ndarray
    root: str
    path: str
    urdf: bytes = b""
    unit_source: str = ""

    def model_angles(self, q: dict[str, float]) -> np.ndarray:
        """The model's nine joint angles ``(3, 3)`` for the file's joint values ``q`` (name ->
        rad; a joint not given is at the file's zero)."""
        return np.array([[m.model(q.get(m.joint, 0.0)) for m in f] for f in self.maps])

    @property
    def is_convention(self) -> bool:
        """The file is in handsynth's own convention: the root frame is the palm and every joint
        reads as the model's (sign 1, zero 0); a joint 1 the hand fixes is a fixed joint at its
        value (as :func:`~handsynth.interop.to_urdf` writes it)."""
        return self.palm.source.startswith("root") and all(
            (k == 0 and m.joint is None) or (m.joint is not None and m.sign == 1.0 and abs(m.zero) <= ANGLE_TOL)
            for f in self.maps
            for k, m in enumerate(f)
        )


def parse_tips(tips) -> tuple[tuple[str, str, str], np.ndarray]:
    """``tips``: three entries ``LINK`` or ``LINK:x,y,z`` (the tip point in the link's frame,
    metres). Returns the links and the offsets ``(3, 3)``."""
    if isinstance(tips, str):
        tips = _split_tips(tips)
    if not isinstance(tips, list | tuple) or len(tips) != 3 or not all(isinstance(t, str) for t in tips):
        raise UrdfError(f"tips = {tips!r} must be three link names (LINK or LINK:x,y,z)")
    names, offsets = [], np.zeros((3, 3))
    for i, t in enumerate(tips):
        name, _, off = t.partition(":")
        names.append(name.strip())
        if off:
            try:
                vals = [float(x) for x in off.split(",")]
            except ValueError:
                vals = []
            if len(vals) != 3 or not all(math.isfinite(x) for x in vals):
                raise UrdfError(f"tip {t!r}: the offset after ':' must be three numbers x,y,z (metres in the link's "
                                "frame)")  # fmt: skip
            offsets[i] = vals
    if len(set(names)) != 3:
        twice = next(t for t in names if names.count(t) > 1)
        raise UrdfError(f"tips: {twice!r} is named twice; give three different tip links, finger 1 first")
    return tuple(names), offsets  # type: ignore[return-value]


def _split_tips(text: str) -> list[str]:
    """``a:0,0,1,b,c:1,2,3`` -> three entries: a comma separates tips except inside an offset."""
    out, parts = [], text.split(",")
    k = 0
    while k < len(parts):
        p = parts[k].strip()
        if ":" in p:
            out.append(",".join(x.strip() for x in parts[k : k + 3]))
            k += 3
        else:
            out.append(p)
            k += 1
    return out


def _rotation(axis: np.ndarray, q: float) -> np.ndarray:
    """A revolute joint's turn ``q`` about its unit ``axis`` as a (4, 4) placement."""
    T = np.eye(4)
    T[:3, :3] = _rot(axis, q)
    return T


def _joint_axis(j) -> np.ndarray:
    ax = np.asarray(j.axis if j.axis is not None else (1.0, 0.0, 0.0), dtype=float)
    if ax.shape != (3,) or not np.isfinite(ax).all():
        raise UrdfError(f"joint {j.name!r}: <axis xyz> must be three finite numbers (got {ax.size})")
    big = float(np.max(np.abs(ax)))
    if not big > 0:
        raise UrdfError(f"joint {j.name!r} has an axis of zero length")
    ax = ax / big  # scaled first: an axis of 1e308s normalizes without overflowing
    return ax / float(np.linalg.norm(ax))


def _check_origins(robot, path) -> None:
    """Every joint's ``<origin>`` finite (an infinite one would turn into NaN joint ranges)."""
    for j in robot.joints:
        T = j.origin if j.origin is not None else np.eye(4)
        if not np.isfinite(np.asarray(T, dtype=float)).all():
            raise UrdfError(f"URDF {str(path)!r}: joint {j.name!r} has an <origin> that is not finite (xyz and rpy "
                            "must be finite numbers)")  # fmt: skip


def import_urdf(
    path: str | Path,
    tips=DEFAULT_TIPS,
    *,
    finger_length: float | None = None,
    palm_frame: str | None = None,
    contacts=None,
    normals=None,
    default_contacts=None,
    name: str | None = None,
    xacro_args: dict[str, str] | None = None,
    package_dirs=None,
    xacro: bool | None = None,
) -> UrdfImport:
    """A maker's URDF or xacro hand, read by its structure (issue 31; docs/interop.md).

    Parameters
    ----------
    path : str or Path
        A URDF (read as plain XML), or a xacro file (a ``.xacro`` name, or ``xacro=True``).
    tips : three entries, finger 1 first
        ``LINK`` (the link's origin is the fingertip) or ``LINK:x,y,z`` (the fingertip at that
        point of the link's frame, metres); a string is split at commas.
    finger_length : float, optional
        Metres per finger length (the model's unit). Default: what a handsynth export records,
        else finger 1's own length ``l + d``.
    palm_frame : str, optional
        The link whose frame is the palm (its origin moved along its z onto the bases' plane,
        finger 1 turned onto -x). Default: the root link's frame where the bases lie in its
        ``z = 0``, else a frame fitted to the bases (:func:`~handsynth.interop.urdf_fit.fit_palm`).
    contacts, normals, default_contacts
        As :func:`load_urdf`; ``"bases"`` (or ``("bases", radius)``): on the equator of an object
        of radius :data:`BASES_CONTACT_RADIUS` (or ``radius``) at the bases' polar angles.
    xacro_args : dict, optional
        A xacro file's ``$(arg NAME)`` values.
    package_dirs : list of paths, optional
        Folders holding the packages a xacro's ``$(find PKG)`` names.
    xacro : bool, optional
        Compile the file with xacro (its expressions limited to arithmetic on numbers and its
        properties, :mod:`~handsynth.interop.xacro_safe`). Default: only a ``.xacro`` name; a
        ``.urdf`` is read as plain XML, and one that uses xacro is refused with this hint.

    Raises
    ------
    UrdfError
        One line: the file, the joint and the assumption it breaks, with the deviation.
    """
    from .urdf_fit import FileFinger, FileJoint, FitError, PalmFrame, fit_finger, fit_palm

    robot, xml_root, text = _parse(path, xacro_args, package_dirs, xacro)
    names, offsets = parse_tips(tips)
    links = {lk.name for lk in robot.links}
    link_by_name = {lk.name: lk for lk in robot.links}
    by_child = _check_tree(robot, path)
    _check_origins(robot, path)
    scales = _actuation(xml_root, path)
    roots = [lk for lk in links if lk not in by_child]
    if len(roots) != 1:
        raise UrdfError(f"URDF {str(path)!r} has {len(roots)} root links; a hand has one (the palm)")
    root = roots[0]
    missing = [t for t in names if t not in links]
    if missing:
        raise UrdfError(_missing_tips(missing[0], path, robot, by_child, root))
    if palm_frame is not None and palm_frame not in links:
        raise UrdfError(f"palm frame {palm_frame!r} is not a link of {str(path)!r}")

    def world(link: str, q: dict[str, float] | None = None) -> np.ndarray:
        """Placement of ``link`` in the root frame (4, 4), at the file's zero or at ``q``."""
        T = np.eye(4)
        while link != root:
            j = by_child[link]
            if q is not None and j.type in ("revolute", "continuous"):
                T = _rotation(_joint_axis(j), q.get(j.name, 0.0)) @ T
            T = (j.origin if j.origin is not None else np.eye(4)) @ T
            link = j.parent
        return T

    base = palm_frame or root
    chains, file_fingers = [], []
    for i, tip in enumerate(names):
        chain, link = [], tip
        while link != base:
            if link not in by_child:
                raise UrdfError(f"tip {tip!r} does not hang off the palm frame {base!r}")
            j = by_child[link]
            if j.type in ("prismatic", "planar", "floating"):
                raise UrdfError(f"joint {j.name!r} on the chain of {tip!r} is {j.type}: the model's fingers have "
                                "revolute joints only")  # fmt: skip
            if j.type in ("revolute", "continuous"):
                chain.append(j)
            link = j.parent
        chain.reverse()
        for k, other in enumerate(chains):
            shared = [j.name for j in chain if any(j is o for o in other)]
            if shared:
                raise UrdfError(f"tips {names[k]!r} and {tip!r} hang off the same joint {shared[0]!r}: each finger "
                                "is a chain of its own; give one tip per finger")  # fmt: skip
        if len(chain) not in (2, 3):
            raise UrdfError(f"the chain from the palm to {tip!r} has {len(chain)} revolute joints; the model's "
                            "fingers have three (or two, joint 1 fixed)")  # fmt: skip
        joints = []
        for j in chain:
            T = world(j.child)
            lim = _limits(j, j.name)
            joints.append(FileJoint(j.name, T[:3, 3].copy(), T[:3, :3] @ _joint_axis(j), lim))
        tip_T = world(tip)
        point = tip_T[:3, :3] @ offsets[i] + tip_T[:3, 3]
        chains.append(chain)
        file_fingers.append(FileFinger(tuple(joints), point, tip))
    # where the tips go over the flexion ranges (9 x 9 values of the last two joints, the rest at
    # zero): the side of the palm the fingers work on
    reach = []
    for i, t in enumerate(names):
        last = chains[i][-2:]
        grids = [np.linspace(*(_finite(_limits(j, j.name))), 9) for j in last]
        for a_ in grids[0]:
            for b_ in grids[1]:
                reach.append((world(t, {last[0].name: a_, last[1].name: b_}) @ np.r_[offsets[i], 1.0])[:3])
    mid_tips = np.array(reach)
    scale = float(np.mean([np.linalg.norm(f.tip - f.joints[0].point) for f in file_fingers]))

    def fit(frame, given):
        palm = fit_palm(file_fingers, mid_tips, frame, given, scale)
        return palm, [fit_finger(f, palm, i) for i, f in enumerate(file_fingers)]

    try:
        if palm_frame is not None:
            T = world(palm_frame)
            palm, fitted = fit(PalmFrame(T[:3, 3], T[:3, :3], f"link {palm_frame!r}"), True)
        else:
            own = PalmFrame(np.zeros(3), np.eye(3), f"root link {root!r}")
            try:  # the root frame where it is a palm frame (handsynth's own files), else one fitted
                palm, fitted = fit(own, False)
            except FitError as first:
                try:
                    palm, fitted = fit(None, False)
                except FitError as fitted_error:
                    try:
                        fit_palm(file_fingers, mid_tips, own, False, scale)
                    except FitError:
                        raise fitted_error from None  # the root frame is no palm frame: the fitted frame's reason
                    raise first from None  # it is one: its finger's reason
    except FitError as exc:
        raise UrdfError(f"URDF {str(path)!r}: {exc}") from None
    L, unit_source = _finger_length(finger_length, xml_root, fitted[0], path)
    fingers = []
    extras = _finger_extras(xml_root, path)
    for i, (f, tip) in enumerate(zip(fitted, names, strict=True)):
        pad = _pad(link_by_name[tip], L, offsets[i])
        extra = extras.get(i + 1, {})
        lo, hi = extra.get("theta1_lower", PAPER_THETA1[0]), extra.get("theta1_upper", PAPER_THETA1[1])
        theta1 = (-math.inf if lo <= -UNBOUNDED + 1e-9 else lo, math.inf if hi >= UNBOUNDED - 1e-9 else hi)
        lims = f.limits if f.limits[0] is not None else (theta1, *f.limits[1:])
        try:
            limits = JointLimits(*lims, name="urdf")
            fingers.append(Finger(gamma=f.gamma, radius=f.radius / L, l=f.l / L, d=f.d / L, psi=f.psi, limits=limits,
                                  offset=f.offset / L, tip_radius=pad, tip_arc=extra.get("tip_arc"),
                                  **scales.get(i + 1, {})))  # fmt: skip
        except ParameterError as exc:
            raise UrdfError(f"finger {i + 1} ({chains[i][0].name}): {exc}") from None
    motor_names = {el.get("joint"): el.get("name") for el in xml_root.findall(MOTOR_ELEMENT)}
    actuation = _couplings(chains, fitted, path, motor_names)
    ct, nm, obj_link = _contacts(robot, by_child, world, L)
    shape = _object_shape(robot, xml_root, obj_link, L, path) if obj_link is not None else None
    if ct is not None and contacts is not None:
        raise UrdfError(f"URDF {str(path)!r} has its own object_contact1..3 frames; contacts given besides do not "
                        "apply")  # fmt: skip
    if ct is None:
        if contacts is None and default_contacts is None:
            raise UrdfError(f"URDF {str(path)!r} has no object_contact1..3 frames; give the contacts")
        ct, nm = (contacts, normals) if contacts is not None else (default_contacts, None)
        if isinstance(ct, str) or (isinstance(ct, tuple) and len(ct) == 2 and ct[0] == "bases"):
            if isinstance(ct, str) and ct != "bases":
                raise UrdfError(f"contacts = {ct!r}: give points, or 'bases' (at the bases' polar angles)")
            radius = BASES_CONTACT_RADIUS if isinstance(ct, str) else float(ct[1])
            g = np.array([f.gamma for f in fingers])
            ct = radius * np.column_stack([np.cos(g), np.sin(g), np.zeros(3)])
    try:
        hand = Hand(fingers=tuple(fingers), contacts=tuple(map(tuple, np.asarray(ct, float))),
                    normals=None if nm is None else tuple(map(tuple, np.asarray(nm, float))),
                    name=name or robot.name, object=shape)  # fmt: skip
    except ParameterError as exc:
        if shape is None:
            raise
        raise UrdfError(f"URDF {str(path)!r}: the object link {obj_link!r} ({shape.describe()}): {exc}") from None
    return UrdfImport(hand=hand, actuation=actuation, maps=tuple(f.maps for f in fitted), palm=palm,
                      finger_length=L, tips=names, tip_offsets=offsets, root=root, path=str(path),
                      urdf=text, unit_source=unit_source)  # fmt: skip


BASES_CONTACT_RADIUS = 0.25
"""``default_contacts="bases"``: the contacts on the object's equator at the bases' polar angles,
the object's diameter the paper's 0.5 finger lengths (the symmetric hand's ``Or``)."""
PAPER_THETA1 = (-math.inf, math.inf)
"""Joint 1's range for a finger the file gives no joint 1 (the paper's: the static workspace lets
it turn, as the presets with ``[actuation] fixed`` do; manipulation and reach hold it fixed)."""


def _finger_length(given, xml_root, finger1, path) -> tuple[float, str]:
    """Metres per finger length, and where it came from (for ``hands --urdf``'s unit line)."""
    if given is not None:
        return check_finger_length(given), "given (--finger-length)"
    el = xml_root.find(UNITS_ELEMENT)
    if el is not None:
        try:
            return check_finger_length(float(el.get("finger_length", "nan"))), f"the file's <{UNITS_ELEMENT}>"
        except (ValueError, ParameterError):
            raise UrdfError(f"URDF {str(path)!r}: <{UNITS_ELEMENT} finger_length={el.get('finger_length')!r}> is "
                            f"not a length in {FINGER_LENGTH_RANGE} m") from None  # fmt: skip
    return check_finger_length(finger1.l + finger1.d), "finger 1's l + d; --finger-length sets it"


def _motor_name(joint: str, taken: set[str]) -> str:
    import re

    base = re.sub(r"\W", "_", joint).strip("_") or "motor"
    if not base.isidentifier() or re.match(r"finger\d", base) or base in ("t1", "t2", "t3"):
        base = "m_" + base
    out, k = base, 2
    while out in taken:
        out, k = f"{base}_{k}", k + 1
    return out


def _couplings(chains, fitted, path, motor_names: dict | None = None) -> Actuation:
    """The file's joint 1s as the model's actuation: ``mimic`` joints as gears (``theta_b = rho
    theta_a`` in the model's angles), two-joint fingers fixed; refused: a mimic on a flexion
    joint, a leader off the fingers' joint 1s, or a gear with an offset in the model's angles."""
    first = {f.maps[0].joint: i for i, f in enumerate(fitted) if f.maps[0].joint is not None}
    groups: dict[int, list[tuple[int, float]]] = {}
    followers: set[int] = set()
    for i, chain in enumerate(chains):
        for k, j in enumerate(chain):
            mim = getattr(j, "mimic", None)
            if mim is None:
                continue
            if not (k == 0 and len(chain) == 3):
                raise UrdfError(f"URDF {str(path)!r}: joint {j.name!r} on the chain of finger {i + 1} mimics "
                                f"{mim.joint!r}: the model's flexion joints are driven by the tendon and springs, "
                                "only joints 1 may be coupled")  # fmt: skip
            if mim.joint not in first:
                raise UrdfError(f"URDF {str(path)!r}: joint {j.name!r} mimics {mim.joint!r}, which is not a "
                                "finger's joint 1: the model's gears join joints 1")  # fmt: skip
            a = first[mim.joint]
            ma, mb = fitted[a].maps[0], fitted[i].maps[0]
            mult = 1.0 if mim.multiplier is None else float(mim.multiplier)
            off = 0.0 if mim.offset is None else float(mim.offset)
            if not (math.isfinite(mult) and math.isfinite(off)):
                raise UrdfError(f"URDF {str(path)!r}: joint {j.name!r}: <mimic multiplier={mult:g} offset={off:g}> "
                                "must be finite numbers")  # fmt: skip
            rho = mb.sign * mult / ma.sign
            c = mb.sign * off + mb.zero - rho * ma.zero
            if not abs(c) <= ANGLE_TOL:
                raise UrdfError(f"URDF {str(path)!r}: joint {j.name!r} mimics {mim.joint!r} with an offset of "
                                f"{math.degrees(c):.4g} deg in the model's angles (tolerance "
                                f"{math.degrees(ANGLE_TOL):.2g} deg): the model's gears have none")  # fmt: skip
            groups.setdefault(a, []).append((i, rho))
            followers.add(i)
    if followers & set(groups):
        raise UrdfError(f"URDF {str(path)!r}: a joint 1 both mimics and is mimicked: give each gear one leader")
    motors, taken, fixed = [], set(), []
    for i, f in enumerate(fitted):
        if f.maps[0].joint is None:
            fixed.append((i, f.maps[0].zero))
        elif i in groups:
            given = (motor_names or {}).get(f.maps[0].joint)
            nm = given if given and given == _motor_name(given, taken) else _motor_name(f.maps[0].joint, taken)
            taken.add(nm)
            motors.append(Motor(nm, (i, *(b for b, _ in groups[i])), (1.0, *(r for _, r in groups[i]))))
        elif i not in followers:
            motors.append(Motor(f"m{i + 1}", (i,), (1.0,)))
            taken.add(f"m{i + 1}")
    return Actuation(tuple(motors), tuple(fixed))


def load_urdf(
    path: str | Path,
    tips=DEFAULT_TIPS,
    *,
    finger_length: float | None = None,
    contacts=None,
    normals=None,
    default_contacts=None,
    name: str | None = None,
    palm_frame: str | None = None,
    xacro_args: dict[str, str] | None = None,
    package_dirs=None,
    xacro: bool | None = None,
) -> Hand:
    """The general hand a URDF (or xacro) describes: :func:`import_urdf`'s ``hand``.

    Parameters
    ----------
    path : str or Path
    tips : three link names (or ``LINK:x,y,z``)
        The fingertip frames, finger 1 first.
    finger_length : float, optional
        Metres per reference finger length (the unit of the hand), > 0 (default as
        :func:`import_urdf`).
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
    return import_urdf(path, tips, finger_length=finger_length, contacts=contacts, normals=normals,
                       default_contacts=default_contacts, name=name, palm_frame=palm_frame, xacro_args=xacro_args,
                       package_dirs=package_dirs, xacro=xacro).hand  # fmt: skip


def _pad(link, L: float, offset=None) -> float:
    """The fingertip pad of a tip link (docs/model.md "Pads"): the radius of its collision sphere,
    in finger lengths, centred on the tip point (the tip frame, or its ``offset`` in the link);
    0 where it has none."""
    spheres = [c for c in (link.collisions or []) if c.geometry is not None and c.geometry.sphere is not None]
    if not spheres:
        return 0.0
    if len(spheres) > 1:
        raise UrdfError(f"tip link {link.name!r} has {len(spheres)} collision spheres; a pad is one")
    c = spheres[0]
    at = np.zeros(3) if c.origin is None else np.asarray(c.origin)[:3, 3]
    off = float(np.linalg.norm(at - (np.zeros(3) if offset is None else np.asarray(offset, float))))
    if off > TOL * L:
        where = "the tip frame" if offset is None or not np.any(offset) else "the tip point"
        raise UrdfError(f"tip link {link.name!r}: its collision sphere sits off {where} by {off:.4g} m; a pad "
                        "is centred on the distal link's end (the tip point)")  # fmt: skip
    return float(c.geometry.sphere.radius) / L


def _contacts(robot, by_child, world, L):
    """``object_contact{i}`` frames relative to their (common) parent link, and that link (the
    object's), or (None, None, None)."""
    names = [f"object_contact{i}" for i in (1, 2, 3)]
    if not all(n in by_child for n in names):
        return None, None, None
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
    return np.array(ct), np.array(nm), obj


def _object_shape(robot, xml_root, link: str, L: float, path):
    """The object's shape (issue 40 item 5), or None for the ball through the contacts: the
    file's :data:`~handsynth.interop.export.OBJECT_ELEMENT` (exact, as the export writes it),
    else the object link's collision (or visual) geometry: a box, a cylinder along its z, or a
    mesh file read by trimesh (its hull; a path relative to the URDF's folder). A sphere, or no
    geometry, is the ball. The geometry must sit at the link's origin, unrotated (the shape's
    frame is the object's); one line otherwise."""
    from ..hands.objects import Box, ConvexMesh, Cylinder, shape_from_table

    el = xml_root.find(OBJECT_ELEMENT)
    if el is not None:
        table: dict = {"shape": el.get("shape")}
        for key, value in el.attrib.items():
            if key == "shape":
                continue
            try:
                nums = [float(x) / L for x in value.split()]
            except ValueError:
                raise UrdfError(f"URDF {str(path)!r}: <{OBJECT_ELEMENT} {key}={value!r}> is not numbers") from None
            table[key] = [nums[i : i + 3] for i in range(0, len(nums), 3)] if key == "vertices" else (
                nums if len(nums) > 1 else nums[0])  # fmt: skip
        try:
            return shape_from_table(table, f"<{OBJECT_ELEMENT}>")[0]
        except ParameterError as exc:
            raise UrdfError(f"URDF {str(path)!r}: {exc}") from None
    lk = {x.name: x for x in robot.links}.get(link)
    elements = [*(lk.collisions or []), *(lk.visuals or [])] if lk is not None else []
    if not elements:
        return None
    g = elements[0]
    if g.origin is not None and not np.allclose(g.origin, np.eye(4), atol=1e-12):
        raise UrdfError(f"URDF {str(path)!r}: the object link {link!r}'s geometry is moved or turned from the "
                        "link's frame; the model's object is centred on its frame: put the geometry at the link's "
                        "origin")  # fmt: skip
    geo = g.geometry
    try:
        if geo.box is not None:
            return Box(sides=tuple(float(x) / L for x in geo.box.size))
        if geo.cylinder is not None:
            return Cylinder(radius=float(geo.cylinder.radius) / L, length=float(geo.cylinder.length) / L)
        if geo.mesh is not None:
            name = str(geo.mesh.filename)
            if "://" in name and not name.startswith("file://"):
                raise UrdfError(f"URDF {str(path)!r}: the object's mesh {name!r}: only files beside the URDF (a "
                                "relative path or file://) are read")  # fmt: skip
            file = Path(name.removeprefix("file://"))
            file = file if file.is_absolute() else Path(path).parent / file
            scale = np.asarray(geo.mesh.scale if geo.mesh.scale is not None else 1.0, dtype=float).reshape(-1)
            if np.ptp(scale) > 0:
                raise UrdfError(f"URDF {str(path)!r}: the object's mesh has an unequal scale {scale.tolist()}")
            return ConvexMesh.from_file(str(file), scale=float(scale[0]) / L)[0]
    except ParameterError as exc:
        raise UrdfError(f"URDF {str(path)!r}: the object link {link!r}: {exc}") from None
    return None  # a sphere: the ball through the contacts


def check_kinematics(imp: UrdfImport, n: int = 200, seed: int = 0) -> dict[str, float]:
    """The imported model's forward kinematics against Pinocchio's reading of the file itself
    (issue 31 item 4): at ``n`` random joint vectors within the file's ranges (a mimic joint at
    its leader's value, a continuous joint within +-pi), each fingertip from Pinocchio (the tip
    link's frame and offset, file root frame) against the model's
    (:func:`~handsynth.model.kinematics.forward_kinematics` at ``theta = sign q + zero``, carried
    by the palm frame and the finger length into the file's frame). Returns ``{"n", "max_error"}``
    (metres)."""
    import pinocchio as pin

    from ..model.kinematics import forward_kinematics

    model = pin.buildModelFromXML(imp.urdf.decode())
    data = model.createData()
    rng = np.random.default_rng(seed)
    joints = {}
    for jid in range(1, model.njoints):
        joints[model.names[jid]] = jid
    mimic = _mimics(imp.urdf)
    worst = 0.0
    frames = [model.getFrameId(t) for t in imp.tips]
    for _ in range(n):
        qd: dict[str, float] = {}
        for name, jid in joints.items():
            i = model.idx_qs[jid]
            lo, hi = float(model.lowerPositionLimit[i]), float(model.upperPositionLimit[i])
            if model.nqs[jid] == 2 or not (np.isfinite(lo) and np.isfinite(hi)) or hi - lo > 1e6:
                lo, hi = -math.pi, math.pi
            qd[name] = float(rng.uniform(lo, hi))
        for name, (leader, mult, off) in mimic.items():
            qd[name] = mult * qd[leader] + off
        q = pin.neutral(model)
        for name, jid in joints.items():
            i = model.idx_qs[jid]
            if model.nqs[jid] == 2:
                q[i], q[i + 1] = math.cos(qd[name]), math.sin(qd[name])
            else:
                q[i] = qd[name]
        pin.framesForwardKinematics(model, data, q)
        theta = imp.model_angles(qd)
        for i, fid in enumerate(frames):
            M = data.oMf[fid]
            ref = M.rotation @ imp.tip_offsets[i] + M.translation
            c = forward_kinematics(imp.hand, i, theta[i][None])[1][0] * imp.finger_length
            got = imp.palm.rotation @ c + imp.palm.origin
            worst = max(worst, float(np.linalg.norm(got - ref)))
    return {"n": n, "max_error": worst}


def _mimics(urdf: bytes) -> dict[str, tuple[str, float, float]]:
    """The file's mimic joints: name -> (leader, multiplier, offset)."""
    import xml.etree.ElementTree as ET

    out = {}
    for j in ET.fromstring(urdf).iter("joint"):
        m = j.find("mimic")
        if m is not None:
            out[j.get("name")] = (m.get("joint"), float(m.get("multiplier", "1")), float(m.get("offset", "0")))
    return out
