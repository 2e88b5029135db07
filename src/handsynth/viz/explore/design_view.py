"""The design view: a design's workspace evaluated and drawn, its counts beside the paper's, a
click that draws the hand holding the object there, and the inputs that choose the hand."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ...design import HandDesign, ManipulationParams, ModelOptions, ParameterError, renamed_keywords
from ...expr import parse_number
from ...grid import get_grid
from ...hands.hand import Hand
from .common import PARAMETERS, TEXT_ONLY, Server, _hand_choice, _uploaded_toml, guarded, published, show


@renamed_keywords
def evaluate_design(
    hand: HandDesign | Hand,
    params: ManipulationParams,
    grid: str,
    options: ModelOptions,
    kp: float | None = None,
):
    """The whole update of one design: evaluation, views (with what servos of stiffness
    ``kp`` hold, when given), figures. Returns a dict."""
    from ...engines import workspace
    from ..figures import torque_figure, workspace_figure
    from ..views import workspace_views

    res = workspace(hand, params, get_grid(grid), options, engine="fast", detail=False)
    # The counts of what is held, not the margins (2.7 evaluations more a change: --html has them).
    views = workspace_views(res, hand, params, options, kp=kp, margins=False)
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
        kp = hold["kp"]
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


def register(app: Any, srv: Server) -> None:
    """The design view's callbacks: slider and box kept together, a hand chosen (preset or
    upload), the evaluation, the click."""
    import dash
    from dash import Input, Output, State, ctx

    from ...hands.handfile import load_hand, parse_hand
    from ..figures import hand_data

    cache, hands, cases, shipped, resolve = srv.cache, srv.hands, srv.cases, srv.shipped, srv.resolve

    # Slider <-> box, one circular callback a parameter (the box may hold pi/3).
    for key in (k for k in PARAMETERS if k not in TEXT_ONLY):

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
        Input("preset", "value"), Input("upload", "contents"), State("upload", "filename"), State("client", "data"),
        prevent_initial_call=True,
    )  # fmt: skip
    @guarded(len(PARAMETERS) + 3, len(PARAMETERS) + 2, "choosing a hand")
    def choose(preset, contents, filename, client):
        keep = [dash.no_update] * len(PARAMETERS)
        name = filename if isinstance(filename, str) else "uploaded"
        if ctx.triggered_id == "upload" and contents:
            hf = parse_hand(_uploaded_toml(contents, name), default_name=Path(name).stem[:100] or "uploaded")
            return _hand_choice(hf, keep, hands, client)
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
            return _hand_choice(load_hand(shipped[preset[5:]]), keep, hands, client)
        raise ParameterError(f"preset = {str(preset)[:80]!r} is not one of the menu's presets")

    @app.callback(
        Output("views", "figure"), Output("torque", "figure"), Output("counts", "children"),
        Output("message", "children"), Output("views-key", "data"), Output("update-id", "children"),
        *inputs, Input("grid", "value"), Input("general-key", "data"), State("client", "data"),
    )  # fmt: skip
    @guarded(6, 3, "the evaluation")
    def update(*args):
        *texts, grid_name, general, client = args
        hand, design, params, limits, kp, _ = resolve(texts, grid_name, general, client)
        out = evaluate_design(hand, params, grid_name, ModelOptions(limits=limits) if limits else ModelOptions(), kp)
        key = cache.put(out["views"], client)
        # The paper's counts are for its grid only: elsewhere there is nothing to compare.
        case, same = published(design, params) if isinstance(hand, HandDesign) and grid_name == "paper" and (
            limits is None) else (
            None, False)  # fmt: skip
        return out["figure"], out["torque"], _counts_table(out["result"], case, same, out["views"]), "", key, key

    @app.callback(Output("views", "figure", allow_duplicate=True), Input("views", "clickData"),
                  State("views-key", "data"), State("client", "data"), prevent_initial_call=True)  # fmt: skip
    @guarded(1, None, "the click")
    def click(data, key, client):
        from ..figures import TRACES, section_marker

        views = cache.get(key, client)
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
