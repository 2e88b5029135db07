"""``handsynth explore``: the design explorer, a local Dash app on the fast engine.

Every design and manipulation parameter has a text box (numbers or ``pi`` expressions, the
command line's rules and messages) and a slider; a preset menu holds the paper's published
designs and the hand files that ship; a hand file can be uploaded. Releasing a slider (or
leaving a box) evaluates the design on the chosen grid and redraws the 3-D views, the three
counts (beside the paper's when the design is a published one) and the torque distribution.
A click on the cloud or the section draws the hand holding the object there. The results
browser opens a sweep or optimization folder as a sortable, filterable table; a click on a
row loads that design.

The server binds to loopback by default. A bad value shows its message under the inputs
and leaves the last good views in place; an exception inside a callback is reported the
same way (and logged), never taken down with the server.
"""

from __future__ import annotations

import base64
import logging
import math
import threading
import tomllib
from collections import OrderedDict
from pathlib import Path
from typing import Any

import numpy as np

from ..design import HandDesign, ManipulationParams, ModelOptions, ParameterError
from ..expr import parse_number
from ..grid import NAMED_GRIDS, get_grid
from ..hand import Hand

__all__ = ["make_app", "evaluate_design", "PARAMETERS", "serve"]

log = logging.getLogger("handsynth.explore")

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
}
"""Every input of the explorer: label, slider range and step, default (the symmetric hand)."""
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
        try:
            nums[k] = parse_number(v if not isinstance(v, str) else v.strip())
        except (ValueError, TypeError) as exc:
            raise ParameterError(f"{k} = {exc}") from None
    design = HandDesign(**{_NAMES[k]: nums[k] for k in GEOMETRY})
    params = ManipulationParams(**{_NAMES[k]: nums[k] for k in MANIPULATION})
    return design, params


def published(design: HandDesign, params: ManipulationParams):
    """The paper's case this design is, if any: ``(case, same_params)``."""
    from ..paper import paper_cases

    for case in paper_cases():
        d = case.design
        if np.allclose([d.Pr, d.l, d.Or, d.alpha, d.beta], [design.Pr, design.l, design.Or, design.alpha,
                                                            design.beta], rtol=0, atol=1e-9):  # fmt: skip
            same = np.allclose([case.params.Kr, case.params.Tr], [params.Kr, params.Tr], rtol=0, atol=1e-9)
            return case, same
    return None, False


def evaluate_design(hand: HandDesign | Hand, params: ManipulationParams, grid: str, options: ModelOptions):
    """The whole update of one design: evaluation, views, figures. Returns a dict."""
    from ..engines import workspace
    from .figures import torque_figure, workspace_figure
    from .views import workspace_views

    res = workspace(hand, params, get_grid(grid), options, engine="fast", detail=False)
    views = workspace_views(res, hand, params, options)
    return {"result": res, "views": views, "figure": workspace_figure(views, title=""),
            "torque": torque_figure(views)}  # fmt: skip


def _counts_table(res, case, same) -> Any:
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
    note = (
        f"published design {case.label}"
        if case is not None
        else "no published counts to compare (a design of the paper on its grid has them)"
    )
    if case is not None and not same:
        note += f" (the paper's Kr {case.params.Kr:g}, Tr {case.params.Tr:g} give its under-actuated count)"
    return [html.Table(rows, className="counts"), html.Div(f"{note}; {res.seconds:.2f} s on the fast engine",
                                                           id="counts-note")]  # fmt: skip


def _load_results(folder: str) -> tuple[Any, dict[str, float]]:
    """A sweep's ``results.parquet`` or an optimization's ``history.parquet`` and its fixed values."""
    import json

    import pandas as pd

    p = Path(folder.strip()).expanduser()
    if not p.is_dir():
        raise ParameterError(f"results folder = {folder!r} is not a folder")
    for name in ("results.parquet", "history.parquet"):
        if (p / name).exists():
            df = pd.read_parquet(p / name)
            fixed: dict[str, float] = {}
            spec = p / "spec.json"
            if name == "history.parquet" and spec.exists():
                stored = json.loads(spec.read_text())
                fixed = {**stored.get("fixed", {}), "grid": stored.get("grid")}
            return df, fixed
    raise ParameterError(f"results folder = {folder!r} holds no results.parquet (sweep) or history.parquet (optimize)")


def make_app(grid: str = "paper"):
    """The Dash app (not started): :func:`serve` runs it."""
    import dash
    from dash import Input, Output, State, ctx, dash_table, dcc, html

    from ..handfile import load_hand, parse_hand, presets
    from ..paper import paper_cases
    from .figures import hand_data

    if grid not in NAMED_GRIDS:
        raise ParameterError(f"--grid = {grid!r} is not a named grid; allowed: {', '.join(NAMED_GRIDS)}")
    cache = _Cache()  # the views of the last evaluations (a click needs them)
    hands = _Cache(size=64)  # uploaded or chosen hand files, apart: views never push one out
    app = dash.Dash(__name__, title="handsynth explorer", update_title=None)
    cases = {f"paper {c.label}": c for c in paper_cases()}
    files = sorted(presets())
    options = [{"label": "custom", "value": "custom"}] + [{"label": k, "value": k} for k in cases] + [
        {"label": f"hand file {k}", "value": f"file:{k}"} for k in files]  # fmt: skip

    def row(key: str):
        label, lo, hi, step, default = PARAMETERS[key]
        return html.Div([
            html.Label(label, htmlFor=f"in-{key}", style={"width": "200px", "display": "inline-block"}),
            dcc.Input(id=f"in-{key}", type="text", value=show(default), debounce=True, size="8"),
            html.Div(dcc.Slider(lo, hi, step, value=default, id=f"sl-{key}", marks=None, updatemode="mouseup",
                                tooltip={"placement": "bottom"}), style={"width": "260px", "display": "inline-block",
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
            ], style={"width": "500px", "display": "inline-block", "verticalAlign": "top"}),
            html.Div([
                dcc.Graph(id="views", style={"height": "700px"}),
                dcc.Graph(id="torque", style={"height": "300px"}),
            ], style={"width": "calc(100% - 520px)", "display": "inline-block", "verticalAlign": "top"}),
        ]),
        html.H4("results browser"),
        html.Div([dcc.Input(id="folder", type="text", placeholder="a sweep or optimize --out folder", size="60"),
                  html.Button("open", id="open"), html.Span(id="folder-message", style={"color": "#b00020",
                                                                                         "marginLeft": "8px"})]),
        dash_table.DataTable(id="table", page_size=12, sort_action="native", filter_action="native",
                             row_selectable=False, style_table={"overflowX": "auto"},
                             style_cell={"fontSize": "12px", "padding": "2px 6px"}),
        dcc.Store(id="views-key"),
        html.Div(id="update-id", style={"display": "none"}),  # changes with every evaluation (tests, benchmark)
        dcc.Store(id="general-key"),
        dcc.Store(id="table-fixed"),
    ], style={"fontFamily": "sans-serif", "margin": "8px"})  # fmt: skip

    # Slider <-> box, one circular callback a parameter (the box may hold pi/3).
    for key in PARAMETERS:

        @app.callback(Output(f"in-{key}", "value"), Output(f"sl-{key}", "value"),
                      Input(f"in-{key}", "value"), Input(f"sl-{key}", "value"), prevent_initial_call=True)  # fmt: skip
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
    def choose(preset, contents, filename):
        keep = [dash.no_update] * len(PARAMETERS)
        try:
            if ctx.triggered_id == "upload" and contents:
                text = base64.b64decode(contents.split(",", 1)[1]).decode("utf-8")
                try:
                    data = tomllib.loads(text)
                except tomllib.TOMLDecodeError as exc:
                    raise ParameterError(f"hand file {filename}: not TOML ({exc})") from None
                hf = parse_hand(data, default_name=Path(filename or "uploaded").stem)
                return _hand_choice(hf, keep, hands)
            if preset == "custom" or preset is None:
                return (*keep, None, "", "")
            if preset in cases:
                c = cases[preset]
                d, m = c.design, c.params
                values = {"pr": d.Pr, "l": d.l, "or": d.Or, "alpha": d.alpha, "beta": d.beta, "kr": m.Kr,
                          "tr": m.Tr, "k2": m.k2, "mu": m.mu}  # fmt: skip
                return (*[show(values[k]) for k in PARAMETERS], None, f"{preset}: published FA {c.fa:,}, "
                        f"UA {c.ua:,}", "")  # fmt: skip
            return _hand_choice(load_hand(preset.removeprefix("file:")), keep, hands)
        except ParameterError as exc:
            return (*keep, dash.no_update, dash.no_update, str(exc))
        except UnicodeDecodeError:
            return (*keep, dash.no_update, dash.no_update, f"hand file {filename}: not a text (UTF-8) file")
        except Exception as exc:  # noqa: BLE001 - a bug must not take the server down
            log.exception("choosing a hand failed")
            return (*keep, dash.no_update, dash.no_update, f"internal error: {type(exc).__name__}: {exc}")

    @app.callback(
        Output("views", "figure"), Output("torque", "figure"), Output("counts", "children"),
        Output("message", "children"), Output("views-key", "data"), Output("update-id", "children"),
        *inputs, Input("grid", "value"), Input("general-key", "data"),
    )  # fmt: skip
    def update(*args):
        *texts, grid_name, general = args
        try:
            design, params = parse_inputs(dict(zip(PARAMETERS, texts, strict=True)))
            chosen = hands.get(general) if general else None  # a hand file: its hand and/or its limits
            if general and chosen is None:
                raise ParameterError("the hand file chosen earlier is no longer held by the server: choose it again")
            hand = chosen["hand"] if chosen and chosen["hand"] is not None else design
            limits = chosen["limits"] if chosen else None
            out = evaluate_design(hand, params, grid_name, ModelOptions(limits=limits) if limits else ModelOptions())
            key = cache.put(out["views"])
            # The paper's counts are for its grid only: elsewhere there is nothing to compare.
            case, same = published(design, params) if isinstance(hand, HandDesign) and grid_name == "paper" and (
                limits is None) else (
                None, False)  # fmt: skip
            return out["figure"], out["torque"], _counts_table(out["result"], case, same), "", key, key
        except ParameterError as exc:
            return dash.no_update, dash.no_update, dash.no_update, str(exc), dash.no_update, dash.no_update
        except Exception as exc:  # noqa: BLE001 - a bug must not take the server down
            log.exception("update failed")
            keep = dash.no_update
            return keep, keep, keep, f"internal error: {type(exc).__name__}: {exc}", keep, keep

    @app.callback(Output("views", "figure", allow_duplicate=True), Input("views", "clickData"),
                  State("views-key", "data"), prevent_initial_call=True)  # fmt: skip
    def click(data, key):
        from .figures import TRACES, section_marker

        views = cache.get(key)
        try:
            k = int(data["points"][0]["customdata"])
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

    @app.callback(Output("table", "data"), Output("table", "columns"), Output("table-fixed", "data"),
                  Output("folder-message", "children"), Input("open", "n_clicks"), State("folder", "value"),
                  prevent_initial_call=True)  # fmt: skip
    def open_folder(_, folder):
        try:
            df, fixed = _load_results(folder or "")
        except ParameterError as exc:
            return dash.no_update, dash.no_update, dash.no_update, str(exc)
        except Exception as exc:  # noqa: BLE001 - an unreadable file is a message
            return dash.no_update, dash.no_update, dash.no_update, f"cannot read {folder}: {exc}"
        keep = [c for c in df.columns if df[c].dtype.kind in "biufO" and c not in ("session", "key", "unit")]
        df = df[keep]
        cols = [{"name": c, "id": c, "type": "numeric" if df[c].dtype.kind in "biuf" else "text"} for c in keep]
        return df.to_dict("records"), cols, fixed, f"{len(df):,} rows"

    @app.callback(*[Output(f"in-{k}", "value", allow_duplicate=True) for k in PARAMETERS],
                  Output("grid", "value"), Output("folder-message", "children", allow_duplicate=True),
                  Input("table", "active_cell"), State("table", "derived_viewport_data"), State("table-fixed", "data"),
                  prevent_initial_call=True)  # fmt: skip
    def load_row(cell, rows, fixed):
        keep = [dash.no_update] * len(PARAMETERS)
        if not cell or not rows:
            return (*keep, dash.no_update, dash.no_update)
        r = {**(fixed or {}), **rows[cell["row"]]}
        if any(k.startswith("finger") for k in r):
            return (*keep, dash.no_update, "a general hand's design loads through its best.toml (upload it above)")
        values = [show(float(r[k])) if k in r and r[k] is not None else dash.no_update for k in PARAMETERS]
        grid_value = r.get("grid") if r.get("grid") in NAMED_GRIDS else dash.no_update
        return (*values, grid_value, f"loaded row {cell['row'] + 1} (on its grid, {r.get('grid') or 'unknown'})")

    return app


def _hand_choice(hf, keep, cache):
    """Inputs and note for a hand file: the shorthand fills the boxes (its ``[limits]`` kept
    server side, as ``handsynth workspace --hand`` applies them), a general hand is cached."""
    if isinstance(hf.hand, HandDesign):
        d = hf.hand
        values = {"pr": d.Pr, "l": d.l, "or": d.Or, "alpha": d.alpha, "beta": d.beta}
        key = cache.put({"hand": None, "limits": hf.limits}) if hf.limits is not None else None
        note = f"hand file {hf.name}: {hf.description}"
        if hf.limits is not None:
            note += "; its joint limits apply (preset 'custom' drops them)"
        return (*[show(values[k]) if k in values else v for k, v in zip(PARAMETERS, keep, strict=True)], key,
                note, "")  # fmt: skip
    key = cache.put({"hand": hf.hand, "limits": None})
    return (*keep, key, f"general hand {hf.name}: geometry from the file (the geometry boxes are ignored; "
            "the manipulation boxes apply)", "")  # fmt: skip


def serve(host: str = "127.0.0.1", port: int = 8050, grid: str = "paper") -> None:
    """Start the explorer (blocks). Refuses a port in use with one line."""
    import socket

    if not 0 < port < 65536:
        raise ParameterError(f"--port = {port} is not a port number (1-65535)")
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((host, port))
        except OSError as exc:
            raise ParameterError(f"--host {host} --port {port}: cannot listen there ({exc.strerror})") from None
    app = make_app(grid)
    from ..engines.fast_engine import warm_up

    warm_up()
    print(f"handsynth explorer on http://{host}:{port}/  (Ctrl-C stops it)", flush=True)
    app.run(host=host, port=port, debug=False)
