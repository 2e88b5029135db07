"""What the explorer's views share: its inputs, their parsing, the server-side caches and the
guard that keeps a callback from raising."""

from __future__ import annotations

import base64
import functools
import logging
import math
import re
import secrets
import threading
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

from ...design import HandDesign, ManipulationParams, ParameterError
from ...expr import parse_number
from ...grid import NAMED_GRIDS

log = logging.getLogger("handsynth.explore")

MAX_UPLOAD_BYTES = 256 * 1024
"""The largest hand file the explorer takes (256 KiB; a hand file is a few KiB), which also
bounds the time to parse one."""
MAX_REQUEST_BYTES = 32 * 1024 * 1024
"""The largest request body the server reads (Flask's ``MAX_CONTENT_LENGTH``; larger: HTTP
413, unread). Larger than an upload needs, so that a file of up to 20 MB or so still gets
the upload cap's message in the page."""
PAGE_SIZE = 12
"""Rows of the results table a page (one request each)."""
MOVE_INPUTS = 6
"""Actuator sliders of the moving view (a hand has at most six inputs)."""
AXIS_REACH = 1.0
"""The farthest a slider reaches (rad of command from the grasp's). Each slider's range is its
actuator's own: from the grasp along that actuator alone, in each direction, to one step past
the stop it meets there (:func:`~handsynth.viz.explore.motion_view.axis_ranges`), up to this."""
AXIS_STEP = 0.01
"""Command step of the runs that find the sliders' ranges (rad) ..."""
AXIS_STEP_PADS = 0.05
"""... and with rolling pads, whose steps cost some 50 times a point contact's (docs/model.md M8-M9)."""
MOVE_STEP = 0.002
"""Command change of one continuation step (rad): a slider at its end is 100 steps."""
MOVE_FRAMES = 25
"""Frames of the moving view's "play the path" (the hand drawn step by step)."""
LOOPBACK = ("127.0.0.1", "localhost", "::1", "[::1]")

PARAMETERS = {
    # key: (label, slider min, slider max, step, default)
    "pr": ("Pr (palm diameter)", 0.5, 2.5, 0.01, 1.5),
    "l": ("l (proximal link)", 0.2, 0.8, 0.01, 0.5),
    "or": ("Or (object diameter)", 0.1, 1.5, 0.01, 0.5),
    "alpha": ("alpha (finger bases, rad)", 0.3, 1.6, 0.01, math.pi / 3),
    "beta": ("beta (contacts, rad)", 0.3, 1.6, 0.01, math.pi / 3),
    "kr": ("Kr (stiffness ratio)", 0.0, 20.0, 0.1, 7.0),
    "tr": ("Tr (transmission ratio)", 0.5, 1.5, 0.01, 0.9),
    "k2": ("k2 (N m/rad)", 0.05, 5.0, 0.05, 0.5),
    "mu": ("mu (friction)", 0.1, 1.5, 0.01, 0.7),
    "kp": ("kp (servo stiffness, k2; empty: no holding view)", 5.0, 500.0, 5.0, 100.0),
    "tip": ("pad radius (tip_radius, finger lengths; 0: point contact)", 0.0, 0.2, 0.005, 0.0),
    "object": ("object (as --object; empty: the ball of Or)", None, None, None, ""),
}
"""Every input of the explorer: label, slider range and step, default (the symmetric hand;
``kp``: the servos the holding view is for, docs/model.md "Stability"; its box starts empty,
the holding view off: it costs an update about 0.2 s on the paper grid; ``tip``: every
finger's pad radius, docs/model.md "Pads", added to a hand file's own; ``object``: a box without
a slider, ``--object``'s text, docs/model.md "Objects": the hand holds that shape at its contacts'
polar angles and heights, sizes in mm through a hand file's ``[units]``)."""
TEXT_ONLY = tuple(k for k, v in PARAMETERS.items() if v[1] is None)
"""The inputs without a slider."""
GEOMETRY = ("pr", "l", "or", "alpha", "beta")
MANIPULATION = ("kr", "tr", "k2", "mu")
_NAMES = {"pr": "Pr", "l": "l", "or": "Or", "alpha": "alpha", "beta": "beta",
          "kr": "Kr", "tr": "Tr", "k2": "k2", "mu": "mu"}  # fmt: skip


class _Cache:
    """What the server holds for its pages (views, hand files, tables, grasps), each under a key
    that cannot be guessed and that only the page that made it may use: an entry is stored with
    its page's client token (:func:`new_client`) and a request carrying another page's token, or
    none, gets nothing.

    Each page has its own share (issue 39 item 17: one LRU for all pages let another page's 64
    uploads push this page's hand file out): a page keeps its ``size`` most recent entries, and
    where all pages together hold more than ``total`` (default ``4 size``), the oldest entry of
    the page that holds the most goes first. A page that holds no more than its fair share
    (``total`` over the pages holding entries) loses nothing to another page's work.
    """

    def __init__(self, size: int = 16, total: int | None = None):
        self.size, self.total, self.lock = size, 4 * size if total is None else total, threading.Lock()
        self.items: dict[str, tuple[str, Any]] = {}  # key -> (owner, value)
        self.pages: OrderedDict[str, OrderedDict[str, None]] = OrderedDict()  # owner -> its keys, oldest first

    def put(self, value: Any, client: Any) -> str:
        owner = check_client(client)
        with self.lock:
            key = secrets.token_urlsafe(KEY_BYTES)
            self.items[key] = (owner, value)
            mine = self.pages.setdefault(owner, OrderedDict())
            mine[key] = None
            self.pages.move_to_end(owner)
            while len(mine) > self.size:
                self._drop(owner)
            while len(self.items) > self.total:
                # the page with the most entries; among equals the least recently used (first in order)
                self._drop(max(self.pages, key=lambda o: len(self.pages[o])))
            return key

    def _drop(self, owner: str) -> None:
        keys = self.pages[owner]
        key, _ = keys.popitem(last=False)
        del self.items[key]
        if not keys:
            del self.pages[owner]

    def get(self, key: Any, client: Any) -> Any:
        owner = check_client(client)
        with self.lock:
            item = self.items.get(key) if isinstance(key, str) and key else None
            if item is None or not secrets.compare_digest(item[0], owner):
                return None
            self.pages[owner].move_to_end(key)  # a used entry is this page's most recent
            self.pages.move_to_end(owner)
            return item[1]


KEY_BYTES = 18
"""Random bytes of a cache key and of a page's client token (24 characters of URL-safe base64)."""
_CLIENT = re.compile(r"[A-Za-z0-9_-]{24}")


def new_client() -> str:
    """A page's client token: made by the layout each time the page is loaded, sent back with
    every request of that page (a ``dcc.Store``), so that the server's entries are the page's."""
    return secrets.token_urlsafe(KEY_BYTES)


def check_client(client: Any) -> str:
    """``client`` if it is a client token, else :class:`ParameterError` (the page is not one this
    server made, or was made before it started: reload it)."""
    if not isinstance(client, str) or not _CLIENT.fullmatch(client):
        raise ParameterError("this page is not one the explorer served (no client token): reload the page")
    return client


def guarded(n_outputs: int, message: int | None, what: str):
    """A callback that never raises: a :class:`ParameterError` (or any exception: a crafted
    request, a bug) becomes its message in output ``message`` (``None``: nowhere) and no
    change in the others; a bug is logged."""
    import dash

    def wrap(fn):
        @functools.wraps(fn)
        def inner(*args):
            try:
                return fn(*args)
            except ParameterError as exc:
                text = str(exc)
            except Exception as exc:  # noqa: BLE001 - a request must not take the server down
                log.exception("%s failed", what)
                text = f"internal error in {what}: {type(exc).__name__}: {str(exc)[:200]}"
            out = [dash.no_update] * n_outputs
            if message is not None:
                out[message] = text
            return out[0] if n_outputs == 1 else tuple(out)

        return inner

    return wrap


def show(v: float) -> str:
    """A value for a text box, exactly: ``pi/3`` for pi/3, else 12 significant digits."""
    for text, x in (("pi/3", math.pi / 3), ("pi/6", math.pi / 6), ("pi/4", math.pi / 4), ("pi/2", math.pi / 2)):
        if abs(v - x) < 1e-12:
            return text
    return f"{v:.12g}"


def parse_inputs(values: dict[str, Any]) -> tuple[HandDesign, ManipulationParams]:
    """The design and parameters of the text boxes; :class:`ParameterError` names the box."""
    nums = {}
    for k, v in values.items():
        if k not in _NAMES:
            continue
        try:
            nums[k] = parse_number(v if not isinstance(v, str) else v.strip())
        except (ValueError, TypeError) as exc:
            raise ParameterError(f"{k} = {exc}") from None
    design = HandDesign(**{_NAMES[k]: nums[k] for k in GEOMETRY})
    params = ManipulationParams(**{_NAMES[k]: nums[k] for k in MANIPULATION})
    return design, params


def published(design: HandDesign, params: ManipulationParams):
    """The paper's case this design is, if any: ``(case, same_params)``
    (:func:`handsynth.report.paper.published_case`)."""
    from ...report.paper import published_case

    return published_case(design, params)


def parse_servo(text: Any) -> float | None:
    """The ``kp`` box: a servo stiffness (units of ``k2``, > 0), or None where it is empty (no
    holding view); :class:`ParameterError` names it."""
    from ...model.stability import check_servo_stiffness

    if text is None or (isinstance(text, str) and not text.strip()):
        return None
    try:
        value = parse_number(text.strip() if isinstance(text, str) else text)
    except (ValueError, TypeError) as exc:
        raise ParameterError(f"kp = {exc}") from None
    return check_servo_stiffness(value, name="kp")


def parse_pad(text: Any) -> float:
    """The pad box: every finger's ``tip_radius`` (finger lengths, >= 0; empty: 0);
    :class:`ParameterError` names it."""
    if text is None or (isinstance(text, str) and not text.strip()):
        return 0.0
    try:
        value = parse_number(text.strip() if isinstance(text, str) else text)
    except (ValueError, TypeError) as exc:
        raise ParameterError(f"tip = {exc}") from None
    if not (math.isfinite(value) and 0.0 <= value <= 1.0):
        raise ParameterError(f"tip = {value!r} is outside the allowed range [0, 1] (finger lengths)")
    return value


def parse_object(text: Any, finger_length: float | None):
    """The object box: a shape (:func:`~handsynth.hands.objects.shape_from_spec`, ``--object``'s
    text), or None where it is empty (the hand's own object); sizes in mm need the hand file's
    ``[units]`` finger length. :class:`ParameterError` names it."""
    from ...hands.objects import shape_from_spec
    from ...hands.units import length_to_finger_lengths

    if text is None or (isinstance(text, str) and not text.strip()):
        return None
    if not isinstance(text, str) or len(text) > 400:
        raise ParameterError("object = the box holds no object text (a preset or KIND:KEY=VALUE,..., 400 characters)")

    def length(value: Any, name: str) -> float:
        try:
            return length_to_finger_lengths(value, finger_length, name)
        except ParameterError as exc:
            if finger_length is None and "length in SI" in str(exc):
                raise ParameterError(f"object: {name} = {value!r} is in SI units; choose a hand file with [units] "
                                     "finger_length, or give the sizes in finger lengths") from None  # fmt: skip
            raise

    try:
        return shape_from_spec(text.strip(), length)[0]
    except ParameterError as exc:
        raise ParameterError(f"object: {exc}".replace("object: object:", "object:")) from None


def _uploaded_toml(contents: Any, filename: str) -> dict:
    """An upload's TOML table; :class:`ParameterError` for one over :data:`MAX_UPLOAD_BYTES`
    (checked before it is decoded), not base64, not UTF-8 or not TOML."""
    from ...io import parse_toml

    if not isinstance(contents, str) or "," not in contents:
        raise ParameterError(f"hand file {filename[:100]}: the upload is not a file's contents")
    body = contents.split(",", 1)[1]
    size = len(body) * 3 // 4
    if size > MAX_UPLOAD_BYTES + 3:
        raise ParameterError(f"hand file {filename[:100]}: {size:,} bytes is over the explorer's upload cap of "
                             f"{MAX_UPLOAD_BYTES:,} bytes ({MAX_UPLOAD_BYTES // 1024} KiB)")  # fmt: skip
    try:
        text = base64.b64decode(body, validate=True).decode("utf-8")
    except UnicodeDecodeError:
        raise ParameterError(f"hand file {filename[:100]}: not a text (UTF-8) file") from None
    except ValueError:
        raise ParameterError(f"hand file {filename[:100]}: the upload is not base64") from None
    return parse_toml(text, "hand file", filename[:100], ParameterError)


def _hand_choice(hf, keep, cache, client):
    """Inputs and note for a hand file: the shorthand fills the boxes (its ``[limits]`` kept
    server side, as ``handsynth workspace --hand`` applies them), a general hand is cached."""
    own = {k: v for k, v in (hf.manipulation or {}).items()}  # [manipulation] fills its boxes too
    manip = {"kr": own.get("Kr"), "tr": own.get("Tr"), "k2": own.get("k2"), "mu": own.get("mu")}
    keep = [show(manip[k]) if manip.get(k) is not None else v for k, v in zip(PARAMETERS, keep, strict=True)]
    if isinstance(hf.hand, HandDesign):
        d = hf.hand
        values = {"pr": d.Pr, "l": d.l, "or": d.Or, "alpha": d.alpha, "beta": d.beta}
        key = (cache.put({"hand": None, "limits": hf.limits, "actuation": hf.actuation, "units": hf.units}, client)
               if hf.limits is not None or hf.actuation is not None or hf.units else None)  # fmt: skip
        note = f"hand file {hf.name}: {hf.description}"
        if hf.limits is not None:
            note += "; its joint limits apply (preset 'custom' drops them)"
        return (*[show(values[k]) if k in values else v for k, v in zip(PARAMETERS, keep, strict=True)], key,
                note, "")  # fmt: skip
    key = cache.put({"hand": hf.hand, "limits": None, "actuation": hf.actuation, "units": hf.units}, client)
    return (*keep, key, f"general hand {hf.name}: geometry from the file (the geometry boxes are ignored; "
            "the manipulation boxes apply)", "")  # fmt: skip


@dataclass
class Server:
    """One explorer's state, held on the server: the caches of its views, hand files, results
    tables and grasps, the folders the results browser may open, the menu's presets."""

    roots: Any
    cases: dict
    shipped: dict
    # each page its own share of each (_Cache); the totals bound the server's memory
    cache: _Cache = field(default_factory=lambda: _Cache(size=8, total=32))  # the last evaluations' views
    hands: _Cache = field(default_factory=lambda: _Cache(size=32, total=256))  # hand files: views never push one out
    tables: _Cache = field(default_factory=lambda: _Cache(size=4, total=8))  # opened results tables, paged from here
    moves: _Cache = field(default_factory=lambda: _Cache(size=8, total=32))  # grasps the moving view starts from

    def resolve(self, texts, grid_name, general, client):
        """The hand the boxes and the chosen hand file describe: ``(hand, design, params, limits,
        kp, actuation)``."""
        if not isinstance(grid_name, str) or grid_name not in NAMED_GRIDS:
            allowed = ", ".join(NAMED_GRIDS)
            raise ParameterError(f"grid = {str(grid_name)[:40]!r} is not a named grid; allowed: {allowed}")
        if general is not None and not isinstance(general, str):
            raise ParameterError("the hand file chosen earlier is no longer held by the server: choose it again")
        values = dict(zip(PARAMETERS, texts, strict=True))
        design, params = parse_inputs(values)
        kp = parse_servo(values["kp"])
        chosen = self.hands.get(general, client) if general else None  # a hand file: its hand, limits, actuation
        if general and chosen is None:
            raise ParameterError("the hand file chosen earlier is no longer held by the server: choose it again")
        hand = chosen["hand"] if chosen and chosen["hand"] is not None else design
        shape = parse_object(values["object"], ((chosen or {}).get("units") or {}).get("finger_length"))
        if shape is not None:  # the hand holding it (issue 40), before any pad
            from ...model.kinematics import as_hand

            try:
                hand = as_hand(hand).with_object(shape)
            except ParameterError as exc:
                raise ParameterError(f"object: {exc}") from None
        pad = parse_pad(values["tip"])
        if pad > 0:  # every finger's pad (a hand file's own stay where the box is 0)
            from ...model.kinematics import as_hand

            try:
                hand = as_hand(hand).with_pads(pad)
            except ParameterError as exc:
                raise ParameterError(f"tip: {exc}") from None
        limits = chosen["limits"] if chosen else None
        return hand, design, params, limits, kp, (chosen or {}).get("actuation")

    def resolve_motion(self, texts, grid_name, general, client):
        """:meth:`resolve` for the views that move the object: ``(hand, params, options, kp,
        actuation)``, the actuation the paper's where the hand file has none, ``kp`` the box's, else
        the hand file's ``[actuation] kp``, else :data:`~handsynth.manipulate.DEFAULT_KP`."""
        from ...design import ModelOptions
        from ...hands.actuation import INDEPENDENT
        from ...manipulate import DEFAULT_KP

        hand, _, params, limits, kp, actuation = self.resolve(texts, grid_name, general, client)
        act = actuation or INDEPENDENT
        kp = kp if kp is not None else (act.kp if act.kp is not None else DEFAULT_KP)
        return hand, params, ModelOptions(limits=limits) if limits else ModelOptions(), kp, act
