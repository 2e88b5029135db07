"""Hand files: a hand, its object and its joint limits in TOML, and the presets that ship.

Two forms. The paper's shorthand::

    name = "my-hand"
    description = "one line"
    source = "where the numbers come from"
    [design]                 # HandDesign: pr, l, or, alpha, beta (pi expressions allowed)
    pr = 1.25
    l = 0.5
    or = 0.3
    alpha = "pi/3"
    beta = "pi/3"
    [limits]                 # optional: joint ranges of every finger (rad), else the options'
    theta2 = [-1.5708, 1.5708]
    [manipulation]           # optional (both forms): the hand's own Kr, Tr, k2, mu, the defaults of
    kr = 4                   #   --kr, --tr, --k2, --mu (given options still win)
    tr = 0.8
    [actuation]              # optional (both forms): how joint 1 is driven (handsynth.hands.actuation);
    fixed = {1 = 0.0}        #   finger 1's joint 1 fixed at 0 rad (no joint 1)
    [[actuation.motor]]      #   one motor turning fingers 2 and 3 in opposite senses;
    name = "spread"          #   fingers not named get a motor of their own, m1, m2, m3
    fingers = [2, 3]
    ratios = [1, -1]

and a general hand (:class:`~handsynth.hands.hand.Hand`)::

    [[finger]]               # exactly three, finger 1 first
    gamma = "pi"             # polar angle of the base (rad)
    radius = 0.7             # distance of the base from the palm centre
    l = 0.55
    d = 0.6
    axis = "abduction"       # "vertical" (default), "abduction" or the tilt psi in rad
    offset = -0.4            # optional: the DH offset from joint 1 to joint 2 (the Barrett's knuckle)
    theta1 = [-0.5, 0.5]     # optional per-finger limits (rad)
    k2_scale = 2.0           # optional: this finger's springs are k2 k2_scale and k2 k2_scale Kr kr_scale,
    kr_scale = 1.0           #   its pulley ratio Tr tr_scale (default 1: the paper's identical fingers)
    tr_scale = 1.0
    [object]
    contacts = [[-0.15, 0, 0], [0.08, 0.13, 0], [0.08, -0.13, 0]]
    normals = [[-1, 0, 0], [0.5, 0.87, 0], [0.5, -0.87, 0]]   # optional: through the centre

Every mistake is refused before any work with :class:`HandFileError`, naming the key, its
value and what is allowed.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from ..design import HandDesign, JointLimits, ManipulationParams, ParameterError, refuse_renamed
from ..expr import parse_number
from ..io import input_path, read_toml
from .actuation import Actuation, Motor
from .hand import Finger, Hand

__all__ = ["HandFileError", "HandFile", "dump_hand", "load_hand", "parse_hand", "presets"]

_TOP = {"name", "description", "source", "design", "limits", "finger", "object", "manipulation", "actuation", "units"}
_MANIPULATION = {"kr": "Kr", "tr": "Tr", "k2": "k2", "mu": "mu"}
_DESIGN = {"pr": "Pr", "l": "l", "or": "Or", "alpha": "alpha", "beta": "beta"}
_LIMITS = ("theta1", "theta2", "theta3")
_SCALES = ("k2_scale", "kr_scale", "tr_scale")
_PADS = ("tip_radius", "tip_arc")
_FINGER = {"gamma", "radius", "l", "d", "axis", "offset", *_LIMITS, *_SCALES, *_PADS}


class HandFileError(ParameterError):
    """A hand file is malformed: the message names the key."""


@dataclass(frozen=True)
class HandFile:
    """What a hand file holds.

    Attributes
    ----------
    name, description, source : str
    hand : HandDesign or Hand
        The shorthand when the file has ``[design]``, else the general hand.
    limits : JointLimits or None
        ``[limits]``: every finger's ranges (None: the options' own).
    manipulation : dict or None
        ``[manipulation]``: the parameters it gives (``Kr``, ``Tr``, ``k2``, ``mu`` by their
        :class:`~handsynth.design.ManipulationParams` names), the defaults of the command
        line's options (None: none given).
    actuation : Actuation or None
        ``[actuation]``: the motors and fixed joints 1 (None: the paper's, a motor on each).
    units : dict or None
        ``[units]``: ``finger_length`` (metres per finger length, the default of
        ``--finger-length``) and ``pulley_radius`` (each tendon's pulley at joint 2, finger
        lengths; three values), what ``--si`` turns the model's numbers into SI with
        (:class:`~handsynth.hands.units.PhysicalScale`). None: not given.
    """

    name: str
    description: str
    source: str
    hand: HandDesign | Hand
    limits: JointLimits | None = None
    manipulation: dict[str, float] | None = None
    actuation: Actuation | None = None
    units: dict[str, Any] | None = None
    notes: tuple[str, ...] = ()
    """What reading the file found worth saying (a non-convex mesh, where projected contacts land)."""

    @property
    def coupled(self) -> bool:
        """The file gives gears or fixed joints 1 (not the paper's independent motors; its ``kp`` aside)."""
        return self.actuation is not None and not self.actuation.is_independent

    def params(self, base: ManipulationParams | None = None) -> ManipulationParams:
        """``base`` (default :data:`~handsynth.design.SYMMETRIC_PARAMS`) with the file's
        ``[manipulation]`` over it."""
        from dataclasses import replace

        from ..design import SYMMETRIC_PARAMS

        return replace(base or SYMMETRIC_PARAMS, **(self.manipulation or {}))


def _num(where: str, value: Any) -> float:
    try:
        return parse_number(value)
    except ValueError as exc:
        raise HandFileError(f"hand: {where} = {exc}") from None


def _pair(where: str, value: Any) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise HandFileError(f"hand: {where} = {value!r:.60} must be a pair [lo, hi] (rad)")
    return _num(f"{where}[0]", value[0]), _num(f"{where}[1]", value[1])


def _limits(where: str, table: dict[str, Any], name: str) -> JointLimits | None:
    ranges = {k: _pair(f"{where}{k}", table[k]) for k in _LIMITS if k in table}
    if not ranges:
        return None
    try:
        return JointLimits(**ranges, name=name)
    except ParameterError as exc:
        raise HandFileError(f"hand: {where.rstrip('.') or 'limits'}: {exc}") from None


def parse_hand(data: dict[str, Any], default_name: str = "hand", base_dir: str | None = None) -> HandFile:
    """Validate a parsed hand file; :class:`HandFileError` names the key. ``base_dir``: where a
    mesh object's relative ``file`` is found (the hand file's folder)."""
    unknown = set(data) - _TOP
    if unknown:
        raise HandFileError(f"hand: unknown key {sorted(unknown)[0]!r}; allowed: {', '.join(sorted(_TOP))}")
    texts = {}
    for key in ("name", "description", "source"):
        v = data.get(key, default_name if key == "name" else "")
        if not isinstance(v, str):
            raise HandFileError(f"hand: {key} = {v!r:.60} must be a string")
        texts[key] = v
    has_design, has_fingers = "design" in data, "finger" in data
    if has_design == has_fingers:
        raise HandFileError("hand: give either [design] (the paper's shorthand) or three [[finger]] and [object]")
    limits_table = data.get("limits", {})
    if not isinstance(limits_table, dict) or set(limits_table) - set(_LIMITS):
        raise HandFileError(f"hand: [limits] holds {', '.join(_LIMITS)} only (pairs [lo, hi] in rad)")
    limits = _limits("limits.", limits_table, f"{texts['name']}-limits")
    manipulation = _manipulation(data.get("manipulation"))
    actuation = _actuation(data.get("actuation"))
    units = _units(data.get("units"))
    if has_design:
        table = data["design"]
        if not isinstance(table, dict):
            raise HandFileError("hand: [design] must be a table")
        bad = set(table) - set(_DESIGN)
        if bad:
            raise HandFileError(f"hand: unknown key design.{sorted(bad)[0]}; allowed: {', '.join(_DESIGN)}")
        values = {_DESIGN[k]: _num(f"design.{k}", v) for k, v in table.items()}
        try:
            hand: HandDesign | Hand = HandDesign(**values)
        except ParameterError as exc:
            raise HandFileError(f"hand: design: {exc}") from None
        notes: tuple[str, ...] = ()
        if "object" in data:  # the shorthand's fingers holding another object (issue 40)
            obj = data["object"]
            if not isinstance(obj, dict) or "shape" not in obj:
                raise HandFileError("hand: [object] with [design] needs object.shape (the design's Or and beta "
                                    "give the sphere's contacts)")  # fmt: skip
            table = dict(obj)
            if not {"contacts", "points", "angles"} & set(table):
                table["angles"] = [math.pi, hand.beta, -hand.beta]  # the design's contact angles, at height 0
            try:
                shape, contacts, normals, notes = object_from_table(table, units, base_dir)
                from dataclasses import replace

                hand = replace(Hand.from_design(hand), contacts=tuple(map(tuple, contacts)), normals=normals,
                               object=shape, name=texts["name"])  # fmt: skip
            except HandFileError:
                raise
            except ParameterError as exc:
                raise HandFileError(f"hand: object: {exc}") from None
        return HandFile(texts["name"], texts["description"], texts["source"], hand, limits, manipulation, actuation,
                        units, notes)  # fmt: skip
    fingers_raw = data["finger"]
    if not isinstance(fingers_raw, list) or not all(isinstance(t, dict) for t in fingers_raw):
        got = "a list of values" if isinstance(fingers_raw, list) else f"a {type(fingers_raw).__name__}"
        raise HandFileError(f"hand: finger = {fingers_raw!r:.40} must be three [[finger]] tables, not {got}")
    if len(fingers_raw) != 3:
        raise HandFileError(f"hand: [[finger]] must appear exactly three times (found {len(fingers_raw)})")
    fingers = []
    for i, table in enumerate(fingers_raw):
        where = f"finger[{i}]."
        bad = set(table) - _FINGER
        if bad:
            raise HandFileError(f"hand: unknown key {where}{sorted(bad)[0]}; allowed: {', '.join(sorted(_FINGER))}")
        missing = {"gamma", "radius", "l", "d"} - set(table)
        if missing:
            raise HandFileError(f"hand: {where}{sorted(missing)[0]} is missing")
        axis = table.get("axis", "vertical")
        psi = axis if isinstance(axis, str) else _num(f"{where}axis", axis)
        try:
            fingers.append(
                Finger(
                    gamma=_num(f"{where}gamma", table["gamma"]),
                    radius=_num(f"{where}radius", table["radius"]),
                    l=_num(f"{where}l", table["l"]),
                    d=_num(f"{where}d", table["d"]),
                    psi=psi,
                    offset=_num(f"{where}offset", table["offset"]) if "offset" in table else 0.0,
                    limits=_limits(where, table, f"{texts['name']}-finger{i + 1}") or limits,
                    **{k: _num(f"{where}{k}", table[k]) for k in (*_SCALES, *_PADS) if k in table},
                )
            )
        except HandFileError:
            raise
        except ParameterError as exc:
            raise HandFileError(f"hand: finger[{i}]: {exc}") from None
    obj = data.get("object")
    if not isinstance(obj, dict) or not ({"contacts", "points", "angles"} & set(obj)):
        raise HandFileError("hand: a general hand needs [object] with contacts = [[x, y, z], ...] (three points)")
    try:
        shape, contacts, normals, notes = object_from_table(obj, units, base_dir)
        general = Hand(fingers=tuple(fingers), contacts=contacts, normals=normals, name=texts["name"], object=shape)
    except HandFileError:
        raise
    except ParameterError as exc:
        raise HandFileError(f"hand: object: {exc}") from None
    return HandFile(texts["name"], texts["description"], texts["source"], general, None, manipulation, actuation,
                    units, notes)  # fmt: skip


_OBJECT_SHAPE_KEYS = {"shape", "diameter", "semi_axes", "radius", "length", "rounding", "sides", "file", "scale"}
"""``[object]``'s keys of the shape (:func:`handsynth.hands.objects.shape_from_table`)."""
_OBJECT_CONTACT_KEYS = {"contacts", "normals", "points", "angles", "heights"}
"""... and of the contacts."""


def object_from_table(obj: dict[str, Any], units: dict[str, Any] | None = None, base_dir: str | None = None):
    """A hand file's ``[object]`` (issue 40): its shape (None without ``shape``) and the three
    contacts, by one of

    - ``contacts = [[x, y, z], ...]``: points on the surface (within ``objects.ON_SURFACE``);
    - ``points = [[x, y, z], ...]``: points projected onto the surface (O1; the note says where
      they land);
    - ``angles = [a1, a2, a3]`` (rad) and optionally ``heights = [z1, z2, z3]``: where the ray
      from ``(0, 0, z_i)`` along ``(cos a_i, sin a_i, 0)`` meets the surface (O2), today's polar
      angles plus a height for long objects;

    and ``normals`` (optional: they must agree with the shape's). Sizes may carry units (``"66mm"``)
    through ``[units] finger_length``. Returns ``(shape, contacts, normals, notes)``.
    """
    from .objects import shape_from_table
    from .units import LENGTH_UNITS, length_to_finger_lengths, split_unit

    bad = set(obj) - _OBJECT_SHAPE_KEYS - _OBJECT_CONTACT_KEYS
    if bad:
        allowed = ", ".join(sorted(_OBJECT_SHAPE_KEYS | _OBJECT_CONTACT_KEYS))
        raise HandFileError(f"hand: unknown key object.{sorted(bad)[0]}; allowed: {allowed}")
    finger_length = (units or {}).get("finger_length")

    def length(value: Any, where: str) -> float:
        if isinstance(value, str) and split_unit(value, LENGTH_UNITS, where)[1] is not None:
            return length_to_finger_lengths(value, finger_length, f"hand: {where}")
        return _num(where, value)

    shape, notes = None, []
    if "shape" in obj:
        shape, note = shape_from_table({k: v for k, v in obj.items() if k in _OBJECT_SHAPE_KEYS}, "object", base_dir,
                                       length)  # fmt: skip
        notes += [note] if note else []
    elif set(obj) & (_OBJECT_SHAPE_KEYS - {"shape"}):
        raise HandFileError(f"hand: object.{sorted(set(obj) & _OBJECT_SHAPE_KEYS)[0]} needs object.shape")

    def points(key: str) -> list[list[float]] | None:
        raw = obj.get(key)
        if raw is None:
            return None
        if not isinstance(raw, list) or len(raw) != 3 or not all(isinstance(p, list) and len(p) == 3 for p in raw):
            raise HandFileError(f"hand: object.{key} = {raw!r:.60} must be three [x, y, z]")
        return [[length(v, f"object.{key}[{i}][{j}]") for j, v in enumerate(p)] for i, p in enumerate(raw)]

    def three(key: str, default: float | None = None) -> list[float]:
        raw = obj.get(key)
        if raw is None and default is not None:
            return [default] * 3
        if not isinstance(raw, list) or len(raw) != 3:
            raise HandFileError(f"hand: object.{key} = {raw!r:.60} must be three numbers (fingers 1-3)")
        if key == "angles":
            return [_num(f"object.{key}[{i}]", v) for i, v in enumerate(raw)]
        return [length(v, f"object.{key}[{i}]") for i, v in enumerate(raw)]

    given = [k for k in ("contacts", "points", "angles") if k in obj]
    if len(given) != 1:
        raise HandFileError("hand: object: give the contacts one way: contacts (on the surface), points (projected "
                            f"onto it) or angles (and heights); got {', '.join(given)}")  # fmt: skip
    if "heights" in obj and given[0] != "angles":
        raise HandFileError("hand: object.heights goes with object.angles")
    how = given[0]
    if how != "contacts" and shape is None:
        raise HandFileError(f"hand: object.{how} needs object.shape (the surface they are found on)")
    if how == "contacts":
        contacts = points("contacts")
    elif how == "points":
        raw = points("points")
        contacts = [tuple(float(x) for x in shape.closest(p)[0]) for p in raw]
        notes.append("object.points projected onto the surface land at "
                     + "; ".join(f"({c[0]:.6g}, {c[1]:.6g}, {c[2]:.6g})" for c in contacts))  # fmt: skip
    else:
        import math

        angles, heights = three("angles"), three("heights", 0.0)
        contacts = [tuple(float(x) for x in shape.ray((math.cos(a), math.sin(a), 0.0), (0.0, 0.0, z)))
                    for a, z in zip(angles, heights, strict=True)]  # fmt: skip
    return shape, contacts, points("normals"), tuple(notes)


def _manipulation(table: Any) -> dict[str, float] | None:
    """``[manipulation]``, checked as :class:`~handsynth.design.ManipulationParams` checks it."""
    if table is None:
        return None
    if not isinstance(table, dict):
        raise HandFileError("hand: [manipulation] must be a table (kr, tr, k2, mu)")
    refuse_renamed(table, "manipulation.", HandFileError, lead="hand: ")
    bad = set(table) - set(_MANIPULATION)
    if bad:
        raise HandFileError(f"hand: unknown key manipulation.{sorted(bad)[0]}; allowed: {', '.join(_MANIPULATION)}")
    values = {_MANIPULATION[k]: _num(f"manipulation.{k}", v) for k, v in table.items()}
    try:
        ManipulationParams(**values)
    except ParameterError as exc:
        raise HandFileError(f"hand: manipulation: {exc}") from None
    return values or None


def _units(table: Any) -> dict[str, Any] | None:
    """``[units]``: ``finger_length`` (m) and ``pulley_radius`` (finger lengths: one, or three)."""
    from .units import check_finger_length, parse_pulley_radius

    if table is None:
        return None
    if not isinstance(table, dict) or set(table) - {"finger_length", "pulley_radius"}:
        raise HandFileError("hand: [units] holds finger_length (metres per finger length) and pulley_radius (each "
                            "tendon's pulley at joint 2, finger lengths: one, or three) only")  # fmt: skip
    out: dict[str, Any] = {}
    try:
        if "finger_length" in table:
            out["finger_length"] = check_finger_length(_num("units.finger_length", table["finger_length"]))
        if "pulley_radius" in table:
            raw = table["pulley_radius"]
            values = [_num("units.pulley_radius", v) for v in raw] if isinstance(raw, list) else \
                _num("units.pulley_radius", raw)  # fmt: skip
            out["pulley_radius"] = parse_pulley_radius(values, "units.pulley_radius")
    except HandFileError:
        raise
    except ParameterError as exc:
        raise HandFileError(f"hand: {exc}") from None
    return out or None


def _actuation(table: Any) -> Actuation | None:
    """``[actuation]``: ``fixed = {finger = angle}`` and ``[[actuation.motor]]`` tables (name,
    fingers, ratios); fingers not named get their own motor ``m<finger>``."""
    if table is None:
        return None
    if isinstance(table, dict):
        refuse_renamed(table, "actuation.", HandFileError, lead="hand: ")
    if not isinstance(table, dict) or set(table) - {"fixed", "motor", "kp"}:
        raise HandFileError("hand: [actuation] holds fixed = {finger = angle}, kp (the servos' stiffness, units of "
                            "k2) and [[actuation.motor]] tables only")  # fmt: skip
    fixed_raw = table.get("fixed", {})
    if not isinstance(fixed_raw, dict):
        raise HandFileError(f"hand: actuation.fixed = {fixed_raw!r:.60} must be a table {{finger = angle (rad)}}")
    fixed = []
    for key, v in fixed_raw.items():
        if key not in ("1", "2", "3"):
            raise HandFileError(f"hand: actuation.fixed.{key} is not a finger (1, 2 or 3)")
        fixed.append((int(key) - 1, _num(f"actuation.fixed.{key}", v)))
    motors_raw = table.get("motor", [])
    if not isinstance(motors_raw, list) or not all(isinstance(t, dict) for t in motors_raw):
        raise HandFileError("hand: actuation.motor must be [[actuation.motor]] tables (name, fingers, ratios)")
    motors = []
    for k, t in enumerate(motors_raw):
        where = f"actuation.motor[{k}]"
        bad = set(t) - {"name", "fingers", "ratios"}
        if bad or "fingers" not in t:
            raise HandFileError(f"hand: {where} needs fingers = [...] and takes name, fingers, ratios only")
        fingers = t["fingers"]
        if not isinstance(fingers, list) or not all(  # a bool is an int to Python: true is no finger
            isinstance(i, int) and not isinstance(i, bool) and 1 <= i <= 3 for i in fingers
        ):
            raise HandFileError(f"hand: {where}.fingers = {fingers!r:.40} must be a list of fingers 1-3")
        ratios = t.get("ratios", [1.0] * len(fingers))
        if not isinstance(ratios, list):
            raise HandFileError(f"hand: {where}.ratios = {ratios!r:.40} must be a list, one per finger")
        ratios = [_num(f"{where}.ratios[{j}]", r) for j, r in enumerate(ratios)]
        try:
            motors.append(Motor(str(t.get("name", f"motor{k + 1}")), tuple(i - 1 for i in fingers), tuple(ratios)))
        except ParameterError as exc:
            raise HandFileError(f"hand: {where}: {exc}") from None
    named = {i for m in motors for i in m.fingers} | {i for i, _ in fixed}
    motors += [Motor(f"m{i + 1}", (i,), (1.0,)) for i in range(3) if i not in named]
    kp = _num("actuation.kp", table["kp"]) if "kp" in table else None
    try:
        return Actuation(tuple(motors), tuple(fixed), kp)
    except ParameterError as exc:
        raise HandFileError(f"hand: actuation: {exc}") from None


VARIANT_SUFFIX = "-paper-ranges"
"""A preset named ``X-paper-ranges`` is preset ``X`` with the paper's joint ranges in place of the
real hand's (issue 39 item 33): the examples and checks of methods measured on ``X`` before it
took its real ranges. The report's tables leave the variants out (:func:`presets`)."""


def presets(variants: bool = True) -> dict[str, Path]:
    """The hand files that ship with the package, by name; ``variants=False`` leaves out the
    ``-paper-ranges`` variants (:data:`VARIANT_SUFFIX`)."""
    folder = resources.files("handsynth").joinpath("data", "hands")
    out = {Path(str(f)).stem: Path(str(f)) for f in folder.iterdir() if str(f).endswith(".toml")}
    return out if variants else {k: v for k, v in out.items() if not k.endswith(VARIANT_SUFFIX)}


def load_hand(name_or_path: str | Path) -> HandFile:
    """Read a hand file, or a preset by name (``handsynth hands`` lists them)."""
    p = input_path(name_or_path, "hand", HandFileError)
    if not p.exists():
        shipped = presets()
        if str(name_or_path) in shipped:
            p = shipped[str(name_or_path)]
        else:
            raise HandFileError(
                f"hand: {str(name_or_path)!r} is neither a file nor a preset; presets: {', '.join(sorted(shipped))}"
            )
    data = read_toml(p, "hand", HandFileError)
    return parse_hand(data, default_name=p.stem, base_dir=str(Path(p).parent))


def _toml_float(x: float) -> str:
    """``x`` as TOML writes a float: ``inf`` and ``-inf`` as they are (TOML has them), the
    rest by ``repr`` (it reads back to the same float)."""
    return "inf" if x == math.inf else "-inf" if x == -math.inf else repr(float(x))


def _toml_text(value: str) -> str:
    """``value`` as a TOML basic string: every quote, backslash and control character escaped
    (JSON's escapes are TOML's; DEL too), so that no name read from a file becomes TOML."""
    import json

    return json.dumps(str(value), ensure_ascii=False).replace("\x7f", "\\u007f")


def _toml_comment(text: str) -> str:
    """``text`` as one TOML comment line: a line break or any other character that is not
    printable is written as its escape (a name from a maker's file may hold ``&#10;``)."""
    return "# " + "".join(ch if ch.isprintable() else ch.encode("unicode_escape").decode("ascii") for ch in str(text))


def dump_hand(hand: HandDesign | Hand, name: str, description: str = "", source: str = "",
              comments: tuple[str, ...] = (), params: ManipulationParams | None = None,
              actuation: Actuation | None = None, units: dict[str, Any] | None = None) -> str:  # fmt: skip
    """A hand file (TOML text) that :func:`load_hand` reads back as ``hand``.

    Numbers are written with ``repr`` (they read back to the same float); ``comments``
    become ``#`` lines at the top (what the file is for, how to run it); ``params``, when
    given, become its ``[manipulation]`` (so that the file alone reproduces a result);
    ``actuation``, when given and not the paper's, its ``[actuation]``; ``units`` (a
    :attr:`HandFile.units`), its ``[units]``.
    """
    lines = [_toml_comment(c) for c in comments]
    lines += [f"name = {_toml_text(name)}", f"description = {_toml_text(description)}",
              f"source = {_toml_text(source)}", ""]  # fmt: skip
    if params is not None:
        lines.append("[manipulation]")
        lines += [f"{key} = {float(getattr(params, attr))!r}" for key, attr in _MANIPULATION.items()]
        lines.append("")
    if actuation is not None and (not actuation.is_independent or actuation.kp is not None):
        lines.append("[actuation]")
        if actuation.kp is not None:
            lines.append(f"kp = {actuation.kp!r}")
        if actuation.fixed:
            lines.append("fixed = {" + ", ".join(f"{i + 1} = {v!r}" for i, v in actuation.fixed) + "}")
        for m in actuation.motors:
            lines += ["[[actuation.motor]]", f"name = {_toml_text(m.name)}",
                      f"fingers = {[i + 1 for i in m.fingers]}", f"ratios = {list(m.ratios)!r}"]  # fmt: skip
        lines.append("")
    if units:
        lines.append("[units]")
        if "finger_length" in units:
            lines.append(f"finger_length = {float(units['finger_length'])!r}")
        if "pulley_radius" in units:
            lines.append(f"pulley_radius = {[float(r) for r in units['pulley_radius']]!r}")
        lines.append("")
    if isinstance(hand, HandDesign):
        lines.append("[design]")
        lines += [f"{key} = {getattr(hand, attr)!r}" for key, attr in _DESIGN.items()]
        return "\n".join(lines) + "\n"
    for f in hand.fingers:
        lines.append("[[finger]]")
        lines += [f"{k} = {float(getattr(f, k))!r}" for k in ("gamma", "radius", "l", "d")]
        lines.append(f"axis = {float(f.psi)!r}")
        if f.offset != 0.0:
            lines.append(f"offset = {float(f.offset)!r}")
        if f.limits is not None:  # every range, unbounded ones too (a range left out reads as the options')
            for k in _LIMITS:
                lo, hi = getattr(f.limits, k)
                lines.append(f"{k} = [{_toml_float(lo)}, {_toml_float(hi)}]")
        lines += [f"{k} = {float(getattr(f, k))!r}" for k in _SCALES if getattr(f, k) != 1.0]
        if f.tip_radius != 0.0:
            lines.append(f"tip_radius = {float(f.tip_radius)!r}")
        if f.tip_arc is not None:
            lines.append(f"tip_arc = {float(f.tip_arc)!r}")
        lines.append("")

    def points(rows) -> str:
        return "[" + ", ".join("[" + ", ".join(repr(float(x)) for x in p) + "]" for p in rows) + "]"

    lines += ["[object]"]
    if hand.object is not None:  # its shape (issue 40), each key as shape_from_table reads it
        for key, value in hand.object.to_table().items():
            if isinstance(value, str):
                lines.append(f"{key} = {json.dumps(value)}")
            elif isinstance(value, list):
                rows = value if value and isinstance(value[0], list) else None
                lines.append(f"{key} = {points(rows) if rows else points([value])[1:-1]}")
            else:
                lines.append(f"{key} = {float(value)!r}")
    lines += [f"contacts = {points(hand.contacts)}", f"normals = {points(hand.normals)}"]
    return "\n".join(lines) + "\n"
