"""The explorer's page: inputs, views, the moving view and the results browser, laid out in a
row that wraps (side by side from about 1,140 px, stacked below)."""

from __future__ import annotations

from typing import Any

from ...grid import NAMED_GRIDS
from .common import AXIS_REACH, MOVE_INPUTS, PAGE_SIZE, PARAMETERS, show


def page_layout(grid: str, options: list[dict], client: str) -> Any:
    """The page's component tree: ``grid`` the grid selected at start, ``options`` the preset menu,
    ``client`` this page load's client token (:func:`~handsynth.viz.explore.common.new_client`)."""
    from dash import dash_table, dcc, html

    def row(key: str):
        label, lo, hi, step, default = PARAMETERS[key]
        if lo is None:  # a text box only (the object)
            return html.Div([
                html.Label(label, htmlFor=f"in-{key}", style={"width": "170px", "display": "inline-block"}),
                dcc.Input(id=f"in-{key}", type="text", value=default, debounce=True, size="26",
                          placeholder="box:sides=0.5/0.5/0.5,rounding=0.05"),
            ], style={"margin": "2px 0"})  # fmt: skip
        return html.Div([
            html.Label(label, htmlFor=f"in-{key}", style={"width": "170px", "display": "inline-block"}),
            dcc.Input(id=f"in-{key}", type="text", value="" if key == "kp" else show(default), debounce=True,
                      size="8"),  # fmt: skip
            html.Div(dcc.Slider(lo, hi, step, value=default, id=f"sl-{key}", marks=None, updatemode="mouseup",
                                tooltip={"placement": "bottom"}), style={"width": "180px", "display": "inline-block",
                                                                         "verticalAlign": "middle"}),
        ], style={"margin": "2px 0"})  # fmt: skip

    return html.Div([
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
                            html.Div(dcc.Slider(-AXIS_REACH, AXIS_REACH, 0.005, value=0.0, id=f"mv-{j}", marks=None,
                                                updatemode="mouseup", tooltip={"placement": "bottom"}),
                                     style={"width": "360px", "display": "inline-block", "verticalAlign": "middle"})],
                           id=f"mv-row-{j}", style={"display": "none"}) for j in range(MOVE_INPUTS)],
                dcc.Graph(id="motion", style={"height": "520px"}, figure=_waiting()),
                html.H4("what the hand reaches from its grasp (docs/manipulation.md)", style={"margin": "4px 0"}),
                html.Div([html.Button("reach", id="rc-run"),
                          html.Label(" dexterous workspace for ", htmlFor="rc-dexterous"),
                          dcc.Input(id="rc-dexterous", type="text", value="", placeholder="tilt=20,spin=15",
                                    debounce=True, size="16", style={"width": "160px"}),
                          html.Span(id="rc-status", style={"marginLeft": "8px", "whiteSpace": "pre-wrap"})]),
                dcc.Graph(id="reach", style={"height": "560px"}, figure=_waiting(
                    "press reach: the poses the hand moves the object to from its central grasp")),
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
        dcc.Store(id="client", data=client),  # sent back with the requests: the server's entries are this page's
        dcc.Store(id="views-key"),
        dcc.Store(id="mv-key"),
        html.Div(id="update-id", style={"display": "none"}),  # changes with every evaluation (tests, benchmark)
        dcc.Store(id="general-key"),
        dcc.Store(id="table-fixed"),
        dcc.Store(id="table-key"),
    ], style={"fontFamily": "sans-serif", "margin": "8px"})  # fmt: skip


def _waiting(text: str = "press grasp: the hand takes the object at its central grasp, then a slider per actuator "
             "moves it") -> dict:  # fmt: skip
    """A view before its button: a note where it will be drawn, not an empty chart."""
    return {"data": [], "layout": {
        "xaxis": {"visible": False}, "yaxis": {"visible": False}, "height": 520,
        "annotations": [{"text": text, "showarrow": False, "x": 0.5, "y": 0.5, "xref": "paper",
                         "yref": "paper", "font": {"size": 14, "color": "#555"}}]}}  # fmt: skip
