"""``handsynth explore``: the design explorer, a local Dash app on the fast engine.

Every design and manipulation parameter has a text box (numbers or ``pi`` expressions, the
command line's rules and messages) and a slider; a preset menu holds the paper's published
designs and the hand files that ship; a hand file can be uploaded. Releasing a slider (or
leaving a box) evaluates the design on the chosen grid and redraws the 3-D views, the three
counts (beside the paper's when the design is a published one) and the torque distribution.
A click on the cloud or the section draws the hand holding the object there. The results
browser opens a sweep or optimization folder as a sortable, filterable table; a click on a
row loads that design.

The server is safe to run for others to reach, within what it is meant to do:

- it never opens a path a client names: the preset menu takes the shipped names only, and
  the results browser opens folders under the roots given on the command line
  (``--results DIR ...``) and nothing else (no ``..``, no symlink out), with one message;
- uploads are capped (:data:`MAX_UPLOAD_BYTES`, so their parsing is bounded too), and so
  is a request's body (:data:`MAX_REQUEST_BYTES`);
- it answers only requests addressed to its own names (Flask's ``TRUSTED_HOSTS``: loopback
  and the ``--host`` given), so that a web page cannot drive it through DNS rebinding;
- the results table is paged, sorted and filtered on the server (a page a request);
- a bad value, a malformed request or a bug inside a callback is a message on the page
  (and, for a bug, a log line), never an HTTP 500 and never the end of the server.
"""

from __future__ import annotations

import base64
import functools
import logging
import math
import os
import re
import threading
from collections import OrderedDict
from pathlib import Path
from typing import Any

from ..design import HandDesign, ManipulationParams, ModelOptions, ParameterError
from ..expr import parse_number
from ..grid import NAMED_GRIDS, get_grid
from ..hand import Hand

__all__ = ["make_app", "evaluate_design", "PARAMETERS", "serve", "ResultsRoots", "MAX_UPLOAD_BYTES"]

log = logging.getLogger("handsynth.explore")

MAX_UPLOAD_BYTES = 256 * 1024
"""The largest hand file the explorer takes (256 KiB; a hand file is a few KiB), which also
bounds the time to parse one."""
MAX_REQUEST_BYTES = 32 * 1024 * 1024
"""The largest request body the server reads (Flask's ``MAX_CONTENT_LENGTH``; larger: HTTP
413, unread). Larger than an upload needs, so that a file of up to 20 MB or so still gets
the upload cap's message in the page."""
PAGE_SIZE = 12
MOVE_INPUTS = 6
"""Actuator sliders of the moving view (a hand has at most six inputs)."""
MOVE_RANGE = 0.2
"""Each slider's range (rad of command from the grasp's)."""
MOVE_STEP = 0.002
"""Command change of one continuation step (rad): a slider at its end is 100 steps."""
MOVE_FRAMES = 25
"""Frames of the moving view's "play the path" (the hand drawn step by step)."""
"""Rows of the results table a page (one request each)."""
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
}
"""Every input of the explorer: label, slider range and step, default (the symmetric hand;
``kp``: the servos the holding view is for, docs/model.md "Stability"; its box starts empty,
the holding view off: it costs an update about 0.2 s on the paper grid)."""
GEOMETRY = ("pr", "l", "or", "alpha", "beta")
MANIPULATION = ("kr", "tr", "k2", "mu")
_NAMES = {"pr": "Pr", "l": "l", "or": "Or", "alpha": "alpha", "beta": "beta",
          "kr": "Kr", "tr": "Tr", "k2": "k2", "mu": "mu"}  # fmt: skip


class _Cache:
    """The last few evaluations' views, server side (a click needs them, a browser need not)."""

    def __init__(self, size: int = 16):
        self.size, self.items, self.lock, self.n = size, OrderedDict(), threading.Lock(), 0

    def put(self, value: Any) -> str:
        with self.lock:
            self.n += 1
            key = f"v{self.n}"
            self.items[key] = value
            while len(self.items) > self.size:
                self.items.popitem(last=False)
            return key

    def get(self, key: str | None) -> Any:
        with self.lock:
            return self.items.get(key) if key else None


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


class ResultsRoots:
    """The folders the results browser may open: those under the roots given to
    ``handsynth explore --results DIR ...`` (symlinks resolved), and nothing else.

    A folder is typed as a path under a root, relative to one or absolute; ``..``, a path
    out of every root (through a symlink too), a missing folder and a folder without
    results all get the same one-line message, so a client learns nothing of the rest of
    the server's disk.
    """

    def __init__(self, roots: tuple[str | Path, ...] = ()):
        self.roots = tuple(Path(os.path.realpath(Path(r).expanduser())) for r in roots)

    def refuse(self, text: object) -> ParameterError:
        if not self.roots:
            return ParameterError("the results browser is off: start the explorer with --results DIR to browse DIR")
        return ParameterError(
            f"results folder = {str(text)[:200]!r} is not a sweep or optimize folder under the explorer's --results "
            "folders (a path relative to one of them, or absolute; no '..')"
        )

    def resolve(self, text: object) -> Path:
        """The real path of the folder ``text`` names, or :class:`ParameterError`."""
        if not isinstance(text, str) or not text.strip() or "\0" in text or len(text) > 4096:
            raise self.refuse(text)
        given = Path(text.strip())
        if ".." in given.parts or text.strip().startswith("~"):
            raise self.refuse(text)
        candidates = [given] if given.is_absolute() else [r / given for r in self.roots]
        for c in candidates:
            real = Path(os.path.realpath(c))
            if any(real == r or real.is_relative_to(r) for r in self.roots) and real.is_dir():
                return real
        raise self.refuse(text)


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
    (:func:`handsynth.paper.published_case`)."""
    from ..paper import published_case

    return published_case(design, params)


def parse_servo(text: Any) -> float | None:
    """The ``kp`` box: a servo stiffness (units of ``k2``, > 0), or None where it is empty (no
    holding view); :class:`ParameterError` names it."""
    from ..stability import check_servo_stiffness

    if text is None or (isinstance(text, str) and not text.strip()):
        return None
    try:
        value = parse_number(text.strip() if isinstance(text, str) else text)
    except (ValueError, TypeError) as exc:
        raise ParameterError(f"kp = {exc}") from None
    return check_servo_stiffness(value, name="kp")


def evaluate_design(
    hand: HandDesign | Hand,
    params: ManipulationParams,
    grid: str,
    options: ModelOptions,
    servo_stiffness: float | None = None,
):
    """The whole update of one design: evaluation, views (with what servos of stiffness
    ``servo_stiffness`` hold, when given), figures. Returns a dict."""
    from ..engines import workspace
    from .figures import torque_figure, workspace_figure
    from .views import workspace_views

    res = workspace(hand, params, get_grid(grid), options, engine="fast", detail=False)
    # The counts of what is held, not the margins (2.7 evaluations more a change: --html has them).
    views = workspace_views(res, hand, params, options, servo_stiffness=servo_stiffness, margins=False)
    return {"result": res, "views": views, "figure": workspace_figure(views, title=""),
            "torque": torque_figure(views)}  # fmt: skip


def _counts_table(res, case, same, views=None) -> Any:
    from dash import html

    rows = [html.Tr([html.Th("workspace"), html.Th("ours"), html.Th("paper"), html.Th("difference")])]
    for key, label in (("kinematic", "kinematic"), ("fully_actuated", "fully actuated"),
                       ("under_actuated", "under-actuated")):  # fmt: skip
        ours = getattr(res, key)
        paper = None
        if case is not None and key == "fully_actuated":
            paper = case.fa
        if case is not None and key == "under_actuated" and same:
            paper = case.ua
        cells = [html.Td(label), html.Td(f"{ours:,}", id=f"count-{key}")]
        if paper is None:
            cells += [html.Td(""), html.Td("")]
        else:
            cells += [html.Td(f"{paper:,}"), html.Td(f"{(ours - paper) / paper:+.1%}")]
        rows.append(html.Tr(cells))
    hold = getattr(views, "holding", None)
    if hold is not None:  # docs/model.md "Stability": no published numbers to compare
        kp = hold["servo_stiffness"]
        for key, label in (("stable", "stable (force control)"), ("held", f"held at kp = {kp:g} k2")):
            rows.append(html.Tr([html.Td(label), html.Td(f"{int(hold[key].sum()):,}", id=f"count-{key}"),
                                 html.Td(""), html.Td("")]))  # fmt: skip
    note = (
        f"published design {case.label}"
        if case is not None
        else "no published counts to compare (a design of the paper on its grid has them)"
    )
    if case is not None and not same:
        note += f" (the paper's Kr {case.params.Kr:g}, Tr {case.params.Tr:g} give its under-actuated count)"
    return [html.Table(rows, className="counts"), html.Div(f"{note}; {res.seconds:.2f} s on the fast engine",
                                                           id="counts-note")]  # fmt: skip


def _load_results(folder: str, roots: ResultsRoots) -> tuple[Any, dict[str, float]]:
    """A sweep's ``results.parquet`` or an optimization's ``history.parquet`` and its fixed
    values, from a folder under ``roots``."""
    import json

    import pandas as pd

    p = roots.resolve(folder)
    for name in ("results.parquet", "history.parquet"):
        f = p / name
        if f.is_file() and not f.is_symlink():
            df = pd.read_parquet(f)
            fixed: dict[str, float] = {}
            spec = p / "spec.json"
            if name == "history.parquet" and spec.is_file():
                stored = json.loads(spec.read_text())
                fixed = {**stored.get("fixed", {}), "grid": stored.get("grid")}
            return df, fixed
    raise roots.refuse(folder)


_FILTER_PART = re.compile(
    r"^\{(?P<col>[^{}]+)\}\s+(?P<op>[si]?(?:>=|<=|!=|>|<|=|eq|ne|lt|le|gt|ge|contains|datestartswith))\s+(?P<value>.+)$"
)
_COMPARE = {">=": "ge", "<=": "le", "!=": "ne", ">": "gt", "<": "lt", "=": "eq"}


def table_page(df: Any, page: Any, size: Any, sort_by: Any, filter_query: Any) -> tuple[list[dict], int]:
    """One page of the results table, filtered and sorted on the server: ``(rows, pages)``.

    ``filter_query`` is the DataTable's (``{pr} > 1.2 && {l} = 0.5``, ``{engine} contains
    fa``); ``sort_by`` its list of ``{"column_id", "direction"}``. Anything malformed is a
    :class:`ParameterError` naming it.
    """
    import pandas as pd

    if isinstance(filter_query, str) and filter_query.strip():
        for part in filter_query.split(" && "):
            m = _FILTER_PART.match(part.strip())
            if m is None or m["col"] not in df.columns:
                raise ParameterError(f"table filter {part.strip()[:80]!r} is not understood (e.g. > 1.2, = 0.5)")
            op = m["op"][1:] if m["op"][0] in "si" else m["op"]  # s> / i>: case-(in)sensitive forms
            op = _COMPARE.get(op, op)
            value = m["value"].strip()
            if len(value) > 1 and value[0] == value[-1] and value[0] in "'\"`":
                value = value[1:-1]
            col = df[m["col"]]
            if op in ("contains", "datestartswith"):
                df = df[col.astype(str).str.contains(value, regex=False)] if op == "contains" else df[
                    col.astype(str).str.startswith(value)]  # fmt: skip
                continue
            if col.dtype.kind in "biuf":
                try:
                    value = float(value)
                except ValueError:
                    raise ParameterError(
                        f"table filter {part.strip()[:80]!r}: {value[:40]!r} is not a number"
                    ) from None
            df = df[getattr(col, op)(value)]
    if sort_by:
        if not isinstance(sort_by, list) or not all(isinstance(s, dict) and s.get("column_id") in df.columns
                                                    for s in sort_by):  # fmt: skip
            raise ParameterError("table sort: not a list of the table's columns")
        columns = [s["column_id"] for s in sort_by]
        df = df.sort_values(columns, ascending=[s.get("direction") != "desc" for s in sort_by], kind="stable")
    size = size if isinstance(size, int) and 1 <= size <= 100 else PAGE_SIZE
    pages = max(1, -(-len(df) // size))
    page = page if isinstance(page, int) and 0 <= page < pages else 0
    part = df.iloc[page * size : (page + 1) * size]
    rows = part.astype(object).where(pd.notna(part), None).to_dict("records")
    return rows, pages


def make_app(grid: str = "paper", results: tuple[str | Path, ...] = (), hosts: tuple[str, ...] = ()):
    """The Dash app (not started): :func:`serve` runs it.

    Parameters
    ----------
    grid : str
        The grid selected at start.
    results : tuple of str or Path
        The folders whose sweep and optimize outputs the results browser may open
        (:class:`ResultsRoots`); none turns it off.
    hosts : tuple of str
        Host names the server answers to besides loopback's (the ``--host`` it binds).
    """
    import dash
    from dash import Input, Output, State, ctx, dash_table, dcc, html

    from ..handfile import load_hand, parse_hand, presets
    from ..paper import paper_cases
    from .figures import hand_data

    if grid not in NAMED_GRIDS:
        raise ParameterError(f"--grid = {grid!r} is not a named grid; allowed: {', '.join(NAMED_GRIDS)}")
    cache = _Cache()  # the views of the last evaluations (a click needs them)
    hands = _Cache(size=64)  # uploaded or chosen hand files, apart: views never push one out
    tables = _Cache(size=8)  # opened results tables, paged from here
    moves = _Cache(size=16)  # grasps the moving view starts from
    roots = ResultsRoots(tuple(results))
    app = dash.Dash(__name__, title="handsynth explorer", update_title=None)
    app.server.config["TRUSTED_HOSTS"] = sorted({*LOOPBACK, *hosts})  # any other Host header: 400
    app.server.config["MAX_CONTENT_LENGTH"] = MAX_REQUEST_BYTES  # a larger body: 413, unread
    cases = {f"paper {c.label}": c for c in paper_cases()}
    shipped = presets()  # name -> the package's own file: the only hand files the menu opens
    files = sorted(shipped)
    options = [{"label": "custom", "value": "custom"}] + [{"label": k, "value": k} for k in cases] + [
        {"label": f"hand file {k}", "value": f"file:{k}"} for k in files]  # fmt: skip

    def row(key: str):
        label, lo, hi, step, default = PARAMETERS[key]
        return html.Div([
            html.Label(label, htmlFor=f"in-{key}", style={"width": "170px", "display": "inline-block"}),
            dcc.Input(id=f"in-{key}", type="text", value="" if key == "kp" else show(default), debounce=True,
                      size="8"),  # fmt: skip
            html.Div(dcc.Slider(lo, hi, step, value=default, id=f"sl-{key}", marks=None, updatemode="mouseup",
                                tooltip={"placement": "bottom"}), style={"width": "180px", "display": "inline-block",
                                                                         "verticalAlign": "middle"}),
        ], style={"margin": "2px 0"})  # fmt: skip

    app.layout = html.Div([
        html.H3("handsynth explorer", style={"margin": "4px 0"}),
        html.Div([
            html.Div([
                html.Div([html.Label("preset ", htmlFor="preset"),
                          dcc.Dropdown(options, "custom", id="preset", clearable=False,
                                       style={"width": "300px", "display": "inline-block"})]),
                dcc.Upload(html.A("upload a hand file (.toml)"), id="upload",
                           style={"border": "1px dashed #999", "padding": "4px", "margin": "4px 0",
                                  "width": "300px"}),
                html.Div([html.Label("grid ", htmlFor="grid"),
                          dcc.Dropdown(list(NAMED_GRIDS), grid, id="grid", clearable=False,
                                       style={"width": "200px", "display": "inline-block"})]),
                *[row(k) for k in PARAMETERS],
                html.Div(id="message", style={"color": "#b00020", "minHeight": "1.2em", "whiteSpace": "pre-wrap"}),
                html.Div(id="hand-note", style={"color": "#555"}),
                html.Div(id="counts"),
            ], id="controls", style={"flex": "0 0 400px", "maxWidth": "400px", "overflow": "hidden"}),
            html.Div([
                dcc.Graph(id="views", style={"height": "720px"}),
                dcc.Graph(id="torque", style={"height": "300px"}),
                html.H4("move the object by the actuators (docs/manipulation.md)", style={"margin": "4px 0"}),
                html.Div([html.Button("grasp", id="mv-start"),
                          html.Span(id="mv-status", style={"marginLeft": "8px", "whiteSpace": "pre-wrap"})]),
                *[html.Div([html.Label(id=f"mv-label-{j}", htmlFor=f"mv-{j}",
                                       style={"width": "90px", "display": "inline-block"}),
                            html.Div(dcc.Slider(-MOVE_RANGE, MOVE_RANGE, 0.005, value=0.0, id=f"mv-{j}", marks=None,
                                                updatemode="mouseup", tooltip={"placement": "bottom"}),
                                     style={"width": "360px", "display": "inline-block", "verticalAlign": "middle"})],
                           id=f"mv-row-{j}", style={"display": "none"}) for j in range(MOVE_INPUTS)],
                dcc.Graph(id="motion", style={"height": "520px"}),
            ], style={"flex": "1 1 720px", "minWidth": "720px"}),
        ], style={"display": "flex", "flexWrap": "wrap", "gap": "16px", "alignItems": "flex-start"}),  # a narrow
        # window puts the views under the inputs rather than over them
        html.H4("results browser"),
        html.Div([dcc.Input(id="folder", type="text", placeholder="a sweep or optimize --out folder", size="60"),
                  html.Button("open", id="open"), html.Span(id="folder-message", style={"color": "#b00020",
                                                                                         "marginLeft": "8px"})]),
        dash_table.DataTable(id="table", page_size=PAGE_SIZE, page_current=0, page_action="custom",
                             sort_action="custom", sort_mode="multi", sort_by=[], filter_action="custom",
                             filter_query="", row_selectable=False, style_table={"overflowX": "auto"},
                             style_cell={"fontSize": "12px", "padding": "2px 6px"}),
        dcc.Store(id="views-key"),
        dcc.Store(id="mv-key"),
        html.Div(id="update-id", style={"display": "none"}),  # changes with every evaluation (tests, benchmark)
        dcc.Store(id="general-key"),
        dcc.Store(id="table-fixed"),
        dcc.Store(id="table-key"),
    ], style={"fontFamily": "sans-serif", "margin": "8px"})  # fmt: skip

    # Slider <-> box, one circular callback a parameter (the box may hold pi/3).
    for key in PARAMETERS:

        @app.callback(Output(f"in-{key}", "value"), Output(f"sl-{key}", "value"),
                      Input(f"in-{key}", "value"), Input(f"sl-{key}", "value"), prevent_initial_call=True)  # fmt: skip
        @guarded(2, None, "the slider")
        def sync(text, slider, key=key):
            if ctx.triggered_id == f"sl-{key}":
                return show(slider), dash.no_update
            try:
                v = parse_number(text.strip())
            except (ValueError, TypeError, AttributeError):
                return dash.no_update, dash.no_update  # the message comes from the update
            lo, hi = PARAMETERS[key][1:3]
            return dash.no_update, min(max(v, lo), hi)

    inputs = [Input(f"in-{k}", "value") for k in PARAMETERS]

    @app.callback(
        *[Output(f"in-{k}", "value", allow_duplicate=True) for k in PARAMETERS],
        Output("general-key", "data"), Output("hand-note", "children"), Output("message", "children",
                                                                                allow_duplicate=True),
        Input("preset", "value"), Input("upload", "contents"), State("upload", "filename"),
        prevent_initial_call=True,
    )  # fmt: skip
    @guarded(len(PARAMETERS) + 3, len(PARAMETERS) + 2, "choosing a hand")
    def choose(preset, contents, filename):
        keep = [dash.no_update] * len(PARAMETERS)
        name = filename if isinstance(filename, str) else "uploaded"
        if ctx.triggered_id == "upload" and contents:
            hf = parse_hand(_uploaded_toml(contents, name), default_name=Path(name).stem[:100] or "uploaded")
            return _hand_choice(hf, keep, hands)
        if preset == "custom" or preset is None:
            return (*keep, None, "", "")
        if isinstance(preset, str) and preset in cases:
            c = cases[preset]
            d, m = c.design, c.params
            values = {"pr": d.Pr, "l": d.l, "or": d.Or, "alpha": d.alpha, "beta": d.beta, "kr": m.Kr,
                      "tr": m.Tr, "k2": m.k2, "mu": m.mu}  # fmt: skip
            return (*[show(values[k]) if k in values else dash.no_update for k in PARAMETERS], None,
                    f"{preset}: published FA {c.fa:,}, "
                    f"UA {c.ua:,}", "")  # fmt: skip
        if isinstance(preset, str) and preset.startswith("file:") and preset[5:] in shipped:
            return _hand_choice(load_hand(shipped[preset[5:]]), keep, hands)
        raise ParameterError(f"preset = {str(preset)[:80]!r} is not one of the menu's presets")

    def resolve(texts, grid_name, general):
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
        chosen = hands.get(general) if general else None  # a hand file: its hand, limits, actuation
        if general and chosen is None:
            raise ParameterError("the hand file chosen earlier is no longer held by the server: choose it again")
        hand = chosen["hand"] if chosen and chosen["hand"] is not None else design
        limits = chosen["limits"] if chosen else None
        return hand, design, params, limits, kp, (chosen or {}).get("actuation")

    @app.callback(
        Output("views", "figure"), Output("torque", "figure"), Output("counts", "children"),
        Output("message", "children"), Output("views-key", "data"), Output("update-id", "children"),
        *inputs, Input("grid", "value"), Input("general-key", "data"),
    )  # fmt: skip
    @guarded(6, 3, "the evaluation")
    def update(*args):
        *texts, grid_name, general = args
        hand, design, params, limits, kp, _ = resolve(texts, grid_name, general)
        out = evaluate_design(hand, params, grid_name, ModelOptions(limits=limits) if limits else ModelOptions(), kp)
        key = cache.put(out["views"])
        # The paper's counts are for its grid only: elsewhere there is nothing to compare.
        case, same = published(design, params) if isinstance(hand, HandDesign) and grid_name == "paper" and (
            limits is None) else (
            None, False)  # fmt: skip
        return out["figure"], out["torque"], _counts_table(out["result"], case, same, out["views"]), "", key, key

    @app.callback(Output("views", "figure", allow_duplicate=True), Input("views", "clickData"),
                  State("views-key", "data"), prevent_initial_call=True)  # fmt: skip
    @guarded(1, None, "the click")
    def click(data, key):
        from .figures import TRACES, section_marker

        views = cache.get(key) if isinstance(key, str) else None
        try:
            custom = data["points"][0]["customdata"]
            k = int(custom[0] if isinstance(custom, list) else custom)  # holding traces carry [k, counts...]
        except (TypeError, KeyError, IndexError, ValueError):
            return dash.no_update
        if views is None or not 0 <= k < views.n:
            return dash.no_update
        patch = dash.Patch()
        for name, d in hand_data(views, k).items():
            for axis in ("x", "y", "z"):
                patch["data"][TRACES[name]][axis] = d[axis]
        px, pz = section_marker(views, k)
        patch["data"][TRACES["picked"]]["x"] = px
        patch["data"][TRACES["picked"]]["y"] = pz
        return patch

    @app.callback(
        Output("motion", "figure"), Output("mv-status", "children"), Output("mv-key", "data"),
        *[Output(f"mv-label-{j}", "children") for j in range(MOVE_INPUTS)],
        *[Output(f"mv-row-{j}", "style") for j in range(MOVE_INPUTS)],
        *[Output(f"mv-{j}", "value") for j in range(MOVE_INPUTS)],
        Input("mv-start", "n_clicks"), *[State(f"in-{k}", "value") for k in PARAMETERS], State("grid", "value"),
        State("general-key", "data"), prevent_initial_call=True,
    )  # fmt: skip
    @guarded(3 + 3 * MOVE_INPUTS, 1, "the grasp")
    def grasp(_, *args):
        import numpy as np

        from ..actuation import INDEPENDENT
        from ..manipulate import DEFAULT_KP, follow, start_grasp
        from .motion import motion_figure

        *texts, grid_name, general = args
        hand, _, params, limits, kp, actuation = resolve(texts, grid_name, general)
        act = actuation or INDEPENDENT
        kp = kp if kp is not None else (act.kp if act.kp is not None else DEFAULT_KP)
        options = ModelOptions(limits=limits) if limits else ModelOptions()
        g = start_grasp(hand, "auto", params=params, options=options, kp=kp, actuation=act, grid=get_grid(grid_name))
        traj = follow(hand, g, "", params=params, options=options, kp=kp, actuation=act,
                      commands=np.empty((0, act.n_inputs)))  # fmt: skip
        key = moves.put({"hand": hand, "params": params, "options": options, "kp": kp, "act": act, "grasp": g})
        names = list(act.names)
        shown = [{"margin": "2px 0"} if j < len(names) else {"display": "none"} for j in range(MOVE_INPUTS)]
        labels = [names[j] if j < len(names) else "" for j in range(MOVE_INPUTS)]
        p = g.p
        status = (f"grasp at ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}), servos kp {kp:g} k2 on {', '.join(names)} "
                  f"({act.describe()}): move a slider")  # fmt: skip
        return (motion_figure(hand, traj, title="the grasp"), status, key, *labels, *shown,
                *([0.0] * MOVE_INPUTS))  # fmt: skip

    @app.callback(
        Output("motion", "figure", allow_duplicate=True), Output("mv-status", "children", allow_duplicate=True),
        *[Input(f"mv-{j}", "value") for j in range(MOVE_INPUTS)], State("mv-key", "data"), prevent_initial_call=True,
    )  # fmt: skip
    @guarded(2, 1, "the move")
    def move(*args):
        import numpy as np

        from ..manipulate import follow
        from .motion import motion_figure

        *values, key = args
        entry = moves.get(key) if isinstance(key, str) else None
        if entry is None:
            raise ParameterError("press grasp first (the server no longer holds the grasp, or none was taken)")
        act, g = entry["act"], entry["grasp"]
        du = np.zeros(act.n_inputs)
        for j, name in enumerate(act.names):
            v = values[j]
            if isinstance(v, bool) or not isinstance(v, int | float) or not -MOVE_RANGE <= v <= MOVE_RANGE:
                raise ParameterError(f"{name} = {str(v)[:20]} is outside the slider's range [-{MOVE_RANGE:g}, "
                                     f"{MOVE_RANGE:g}] (rad)")  # fmt: skip
            du[j] = v
        if not du.any():  # the sliders at the grasp's commands (the grasp button sets them so)
            p = g.p
            return dash.no_update, (f"at the grasp ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}), servos kp "
                                    f"{entry['kp']:g} k2 ({act.describe()}): move a slider")  # fmt: skip
        n = max(1, int(math.ceil(float(np.abs(du).max()) / MOVE_STEP)))
        U = g.u + np.outer(np.arange(1, n + 1) / n, du)
        traj = follow(entry["hand"], g, "", params=entry["params"], options=entry["options"], kp=entry["kp"],
                      actuation=act, commands=U)  # fmt: skip
        change = ", ".join(f"{nm} {d:+.3f}" for nm, d in zip(act.names, du, strict=True) if d) or "no change"
        turn = float(np.degrees(np.linalg.norm(traj.rotation_vectors[-1])))
        moved = float(np.linalg.norm(traj.p[-1] - traj.p[0]))
        status = (f"{change}: {traj.steps} of {traj.requested} steps, {traj.stop}; the object moved {moved:.4f} "
                  f"finger lengths and turned {turn:.2f} deg")  # fmt: skip
        title = "the path's end" if traj.completed else f"stopped: {traj.stop}"
        return motion_figure(entry["hand"], traj, title=title, frames=MOVE_FRAMES), status

    @app.callback(Output("table-key", "data"), Output("table", "columns"), Output("table-fixed", "data"),
                  Output("table", "page_current"), Output("folder-message", "children"), Input("open", "n_clicks"),
                  State("folder", "value"), prevent_initial_call=True)  # fmt: skip
    @guarded(5, 4, "opening results")
    def open_folder(_, folder):
        try:
            df, fixed = _load_results(folder, roots)
        except ParameterError:
            raise
        except Exception as exc:  # noqa: BLE001 - an unreadable file is a message
            raise ParameterError(f"cannot read the results in {str(folder)[:200]!r}: {type(exc).__name__}") from None
        keep = [c for c in df.columns if df[c].dtype.kind in "biufO" and c not in ("session", "key", "unit")]
        df = df[keep].reset_index(drop=True)
        cols = [{"name": c, "id": c, "type": "numeric" if df[c].dtype.kind in "biuf" else "text"} for c in keep]
        return tables.put(df), cols, fixed, 0, f"{len(df):,} rows"

    @app.callback(Output("table", "data"), Output("table", "page_count"),
                  Output("folder-message", "children", allow_duplicate=True), Input("table-key", "data"),
                  Input("table", "page_current"), Input("table", "page_size"), Input("table", "sort_by"),
                  Input("table", "filter_query"), prevent_initial_call=True)  # fmt: skip
    @guarded(3, 2, "the results table")
    def page(key, current, size, sort_by, filter_query):
        df = tables.get(key) if isinstance(key, str) else None
        if df is None:
            raise ParameterError("the results table is no longer held by the server: open the folder again")
        rows, pages = table_page(df, current, size, sort_by, filter_query)
        return rows, pages, dash.no_update

    @app.callback(*[Output(f"in-{k}", "value", allow_duplicate=True) for k in PARAMETERS],
                  Output("grid", "value"), Output("folder-message", "children", allow_duplicate=True),
                  Input("table", "active_cell"), State("table", "derived_viewport_data"), State("table-fixed", "data"),
                  prevent_initial_call=True)  # fmt: skip
    @guarded(len(PARAMETERS) + 2, len(PARAMETERS) + 1, "loading a row")
    def load_row(cell, rows, fixed):
        keep = [dash.no_update] * len(PARAMETERS)
        if not cell or not rows:
            return (*keep, dash.no_update, dash.no_update)
        k = cell.get("row") if isinstance(cell, dict) else None
        if not isinstance(rows, list) or isinstance(k, bool) or not isinstance(k, int) or not 0 <= k < len(rows):
            raise ParameterError(f"row {str(k)[:20]} is not a row of this page of the table")
        row = rows[k]
        if not isinstance(row, dict) or not isinstance(fixed or {}, dict):
            raise ParameterError(f"row {k + 1} of the table cannot be read")
        r = {**(fixed or {}), **row}
        if any(str(c).startswith("finger") for c in r):
            return (*keep, dash.no_update, "a general hand's design loads through its best.toml (upload it above)")
        values = []
        for p in PARAMETERS:
            v = r.get(p)
            if v is None:
                values.append(dash.no_update)
                continue
            try:
                values.append(show(parse_number(v)))
            except (ValueError, TypeError):
                raise ParameterError(f"row {k + 1}: {p} = {str(v)[:40]!r} is not a number") from None
        grid_value = r["grid"] if isinstance(r.get("grid"), str) and r["grid"] in NAMED_GRIDS else dash.no_update
        return (*values, grid_value, f"loaded row {k + 1} (on its grid, {r.get('grid') or 'unknown'})")

    return app


def _uploaded_toml(contents: Any, filename: str) -> dict:
    """An upload's TOML table; :class:`ParameterError` for one over :data:`MAX_UPLOAD_BYTES`
    (checked before it is decoded), not base64, not UTF-8 or not TOML."""
    from ..io import parse_toml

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


def _hand_choice(hf, keep, cache):
    """Inputs and note for a hand file: the shorthand fills the boxes (its ``[limits]`` kept
    server side, as ``handsynth workspace --hand`` applies them), a general hand is cached."""
    own = {k: v for k, v in (hf.manipulation or {}).items()}  # [manipulation] fills its boxes too
    manip = {"kr": own.get("Kr"), "tr": own.get("Tr"), "k2": own.get("k2"), "mu": own.get("mu")}
    keep = [show(manip[k]) if manip.get(k) is not None else v for k, v in zip(PARAMETERS, keep, strict=True)]
    if isinstance(hf.hand, HandDesign):
        d = hf.hand
        values = {"pr": d.Pr, "l": d.l, "or": d.Or, "alpha": d.alpha, "beta": d.beta}
        key = (cache.put({"hand": None, "limits": hf.limits, "actuation": hf.actuation})
               if hf.limits is not None or hf.actuation is not None else None)  # fmt: skip
        note = f"hand file {hf.name}: {hf.description}"
        if hf.limits is not None:
            note += "; its joint limits apply (preset 'custom' drops them)"
        return (*[show(values[k]) if k in values else v for k, v in zip(PARAMETERS, keep, strict=True)], key,
                note, "")  # fmt: skip
    key = cache.put({"hand": hf.hand, "limits": None, "actuation": hf.actuation})
    return (*keep, key, f"general hand {hf.name}: geometry from the file (the geometry boxes are ignored; "
            "the manipulation boxes apply)", "")  # fmt: skip


def serve(host: str = "127.0.0.1", port: int = 8050, grid: str = "paper", results: tuple[str | Path, ...] = (),
          out: Any = None, verbose: bool = False) -> None:  # fmt: skip
    """Start the explorer (blocks). Refuses a port in use with one line; warns on stderr when
    ``host`` is not loopback, saying what is then reachable. Quiet unless ``verbose``: no
    development-server banner and no line a request from the web server (Werkzeug); the
    explorer's own lines and errors still go to stderr."""
    import socket
    import sys

    if not 0 < port < 65536:
        raise ParameterError(f"--port = {port} is not a port number (1-65535)")
    for r in results:
        if not Path(r).expanduser().is_dir():
            raise ParameterError(f"--results = {str(r)!r} is not a folder")
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((host, port))
        except OSError as exc:
            raise ParameterError(f"--host {host} --port {port}: cannot listen there ({exc.strerror})") from None
    app = make_app(grid, results=tuple(results), hosts=(host,))
    from ..engines.fast_engine import warm_up

    warm_up()
    if host not in LOOPBACK:
        where = ", ".join(str(r) for r in results) or "none (no --results)"
        print(f"handsynth explore: warning: --host {host} is not loopback: anyone who can reach {host}:{port} can "
              f"use the explorer (evaluate designs on this machine's CPU, upload hand files) and browse the results "
              f"folders under: {where}. There is no login; requests must name {host} as their host.",
              file=out or sys.stderr, flush=True)  # fmt: skip
    print(f"handsynth explorer on http://{host}:{port}/  (Ctrl-C stops it)", flush=True)
    if not verbose:
        import logging

        import flask.cli

        logging.getLogger("werkzeug").setLevel(logging.ERROR)  # the line a request, the banner's warning
        flask.cli.show_server_banner = lambda *args, **kwargs: None  # " * Serving Flask app ..."
    app.run(host=host, port=port, debug=False)
