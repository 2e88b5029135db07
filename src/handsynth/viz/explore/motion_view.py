"""The moving view: a grasp, a slider per actuator, the path from the grasp to the sliders'
commands drawn step by step (:func:`handsynth.manipulate.follow`)."""

from __future__ import annotations

import math
from typing import Any

from ...design import ModelOptions, ParameterError
from ...grid import get_grid
from .common import MOVE_FRAMES, MOVE_INPUTS, MOVE_RANGE, MOVE_STEP, PARAMETERS, Server, guarded


def register(app: Any, srv: Server) -> None:
    """The moving view's callbacks: the grasp button and the actuator sliders."""
    import dash
    from dash import Input, Output, State

    moves, resolve = srv.moves, srv.resolve

    @app.callback(
        Output("motion", "figure"), Output("mv-status", "children"), Output("mv-key", "data"),
        *[Output(f"mv-label-{j}", "children") for j in range(MOVE_INPUTS)],
        *[Output(f"mv-row-{j}", "style") for j in range(MOVE_INPUTS)],
        *[Output(f"mv-{j}", "value") for j in range(MOVE_INPUTS)],
        Input("mv-start", "n_clicks"), *[State(f"in-{k}", "value") for k in PARAMETERS], State("grid", "value"),
        State("general-key", "data"), State("client", "data"), prevent_initial_call=True,
    )  # fmt: skip
    @guarded(3 + 3 * MOVE_INPUTS, 1, "the grasp")
    def grasp(_, *args):
        import numpy as np

        from ...hands.actuation import INDEPENDENT
        from ...manipulate import DEFAULT_KP, follow, start_grasp
        from ..motion import motion_figure

        *texts, grid_name, general, client = args
        hand, _, params, limits, kp, actuation = resolve(texts, grid_name, general, client)
        act = actuation or INDEPENDENT
        kp = kp if kp is not None else (act.kp if act.kp is not None else DEFAULT_KP)
        options = ModelOptions(limits=limits) if limits else ModelOptions()
        g = start_grasp(hand, "auto", params=params, options=options, kp=kp, actuation=act, grid=get_grid(grid_name))
        traj = follow(hand, g, "", params=params, options=options, kp=kp, actuation=act,
                      commands=np.empty((0, act.n_inputs)))  # fmt: skip
        key = moves.put({"hand": hand, "params": params, "options": options, "kp": kp, "act": act, "grasp": g}, client)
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
        *[Input(f"mv-{j}", "value") for j in range(MOVE_INPUTS)], State("mv-key", "data"), State("client", "data"),
        prevent_initial_call=True,
    )  # fmt: skip
    @guarded(2, 1, "the move")
    def move(*args):
        import numpy as np

        from ...manipulate import follow
        from ..motion import motion_figure

        *values, key, client = args
        entry = moves.get(key, client)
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
