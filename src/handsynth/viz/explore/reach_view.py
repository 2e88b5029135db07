"""The reach view: what the hand reaches from its central grasp (:func:`handsynth.manipulate.reachable`),
without the grid's walls, with Merlet's dexterous workspace for an orientation set given in a box."""

from __future__ import annotations

from typing import Any

from ...grid import get_grid
from .common import PARAMETERS, Server, guarded

REACH_COVER = (0.4, 2)
"""The explorer's command cover of a coupled hand: first spacing (rad) and levels (the fast, coarse
one; ``handsynth reach`` refines to convergence)."""
REACH_RAYS = (16, 1)
"""... and the continuation samples of a hand whose pads roll: runs and rounds (a request's worth;
``handsynth reach`` takes 64 in 3)."""


def register(app: Any, srv: Server) -> None:
    """The reach view's callback: the reach button."""
    from dash import Input, Output, State

    @app.callback(
        Output("reach", "figure"), Output("rc-status", "children"), Input("rc-run", "n_clicks"),
        *[State(f"in-{k}", "value") for k in PARAMETERS], State("grid", "value"), State("general-key", "data"),
        State("client", "data"), State("rc-dexterous", "value"), prevent_initial_call=True,
    )  # fmt: skip
    @guarded(2, 1, "the reach")
    def reach(_, *args):
        from ...manipulate import reachable
        from ...manipulate.lattice import parse_orientation_set, workspace_label
        from ...model.kinematics import as_hand
        from ..motion import reach_figure

        *texts, grid_name, general, client, dex_text = args
        hand, params, options, kp, act = srv.resolve_motion(texts, grid_name, general, client)
        dex = parse_orientation_set(dex_text) if isinstance(dex_text, str) and dex_text.strip() else None
        pads = as_hand(hand).has_pads
        six = act.is_independent and not pads
        r = reachable(hand, params=params, options=options, kp=kp, actuation=act, grid=get_grid(grid_name),
                      method="lattice" if six else "auto", check=0, spacing=REACH_COVER[0],
                      levels=REACH_COVER[1], rays=REACH_RAYS[0] if pads else None,
                      generations=REACH_RAYS[1] if pads else None)  # fmt: skip
        marked, extra = {}, ""
        if dex is not None:
            d = r.dexterous(dex["tilt"], dex["spin"])  # the grid's and the lattice's cells only: else refused
            marked[workspace_label("dexterous", d)] = d["p"]
            extra = (
                f"; dexterous (tilt <= {dex['tilt']:g}, |spin| <= {dex['spin']:g} deg): {d['positions']:,} positions"
            )
        rng = r.ranges()
        what = {"lattice": "lattice cells (without the grid's walls)", "cover": "cells of the command cover",
                "continuation": "continuation samples"}[r.method]  # fmt: skip
        status = (f"{r.n:,} {what} from the central grasp, kp {kp:g} k2: x {rng['x'][0]:+.3f} .. {rng['x'][1]:+.3f}, "
                  f"z {rng['z'][0]:+.3f} .. {rng['z'][1]:+.3f} finger lengths, tilt to {rng['tilt'][1]:.1f} deg, spin "
                  f"{rng['spin'][0]:+.1f} .. {rng['spin'][1]:+.1f} deg{extra}")  # fmt: skip
        return reach_figure(r, title="what the hand reaches", marked=marked), status
