"""The moving view: a grasp, a slider per actuator, the path from the grasp to the sliders'
commands drawn step by step (:func:`handsynth.manipulate.follow`)."""

from __future__ import annotations

import math
from typing import Any

from ...design import ParameterError
from ...grid import get_grid
from .common import (
    AXIS_REACH,
    AXIS_STEP,
    AXIS_STEP_PADS,
    MOVE_FRAMES,
    MOVE_INPUTS,
    MOVE_STEP,
    PARAMETERS,
    Server,
    guarded,
)


def register(app: Any, srv: Server) -> None:
    """The moving view's callbacks: the grasp button and the actuator sliders."""
    import dash
    from dash import Input, Output, State

    moves = srv.moves

    @app.callback(
        Output("motion", "figure"), Output("mv-status", "children"), Output("mv-key", "data"),
        *[Output(f"mv-label-{j}", "children") for j in range(MOVE_INPUTS)],
        *[Output(f"mv-row-{j}", "style") for j in range(MOVE_INPUTS)],
        *[Output(f"mv-{j}", "value") for j in range(MOVE_INPUTS)],
        *[Output(f"mv-{j}", "min") for j in range(MOVE_INPUTS)],
        *[Output(f"mv-{j}", "max") for j in range(MOVE_INPUTS)],
        Input("mv-start", "n_clicks"), *[State(f"in-{k}", "value") for k in PARAMETERS], State("grid", "value"),
        State("general-key", "data"), State("client", "data"), prevent_initial_call=True,
    )  # fmt: skip
    @guarded(3 + 5 * MOVE_INPUTS, 1, "the grasp")
    def grasp(_, *args):
        import numpy as np

        from ...manipulate import follow, start_grasp
        from ..motion import motion_figure

        *texts, grid_name, general, client = args
        hand, params, options, kp, act = srv.resolve_motion(texts, grid_name, general, client)
        g = start_grasp(hand, "auto", params=params, options=options, kp=kp, actuation=act, grid=get_grid(grid_name))
        traj = follow(hand, g, "", params=params, options=options, kp=kp, actuation=act,
                      commands=np.empty((0, act.n_inputs)))  # fmt: skip
        ranges = axis_ranges(hand, g, params, options, kp, act)
        key = moves.put({"hand": hand, "params": params, "options": options, "kp": kp, "act": act, "grasp": g,
                         "ranges": [(lo, hi) for lo, hi, _, _ in ranges]}, client)  # fmt: skip
        names = list(act.names)
        m = len(names)
        shown = [{"margin": "2px 0"} if j < m else {"display": "none"} for j in range(MOVE_INPUTS)]
        labels = [names[j] if j < m else "" for j in range(MOVE_INPUTS)]
        lows = [ranges[j][0] if j < m else -AXIS_REACH for j in range(MOVE_INPUTS)]
        highs = [ranges[j][1] if j < m else AXIS_REACH for j in range(MOVE_INPUTS)]
        p = g.p
        stops = "; ".join(f"{nm} {lo:+.3f} ({why_lo}) to {hi:+.3f} ({why_hi})"
                          for nm, (lo, hi, why_lo, why_hi) in zip(names, ranges, strict=True))  # fmt: skip
        status = (f"grasp at ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) finger lengths, servos kp {kp:g} k2 on "
                  f"{', '.join(names)} ({act.describe()}): move a slider\n"
                  f"each slider runs to one step past the stop its actuator meets alone (rad from the grasp): "
                  f"{stops}")  # fmt: skip
        return (motion_figure(hand, traj, title="the grasp"), status, key, *labels, *shown,
                *([0.0] * MOVE_INPUTS), *lows, *highs)  # fmt: skip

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
        for j, (name, (lo, hi)) in enumerate(zip(act.names, entry["ranges"], strict=True)):
            v = values[j]
            if isinstance(v, bool) or not isinstance(v, int | float) or not lo <= v <= hi:
                raise ParameterError(f"{name} = {str(v)[:20]} is outside the slider's range [{lo:g}, {hi:g}] "
                                     "(rad)")  # fmt: skip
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


def axis_ranges(hand, grasp, params, options, kp: float, act) -> list[tuple[float, float, str, str]]:
    """Each actuator's slider range: the path from ``grasp`` along that actuator alone, in each
    direction, in steps of ``AXIS_STEP`` (``AXIS_STEP_PADS`` with rolling pads) up to
    ``AXIS_REACH`` (:func:`handsynth.manipulate.follow`), and the range's end one step past the
    last step reached, where the stop lies (rounded out to the slider's 0.005 rad;
    ``AXIS_REACH`` where the run met no stop). Returns ``(low, high, stop below, stop above)``
    per actuator, in the order of ``act.names``."""
    import numpy as np

    from ...manipulate import follow
    from ...model.kinematics import as_hand

    step = AXIS_STEP_PADS if as_hand(hand).has_pads else AXIS_STEP
    n = int(round(AXIS_REACH / step))
    out = []
    for j in range(act.n_inputs):
        ends, whys = [], []
        for sign in (-1.0, 1.0):
            du = np.zeros(act.n_inputs)
            du[j] = sign
            U = grasp.u + np.outer(np.arange(1, n + 1) * step, du)
            traj = follow(hand, grasp, "", params=params, options=options, kp=kp, actuation=act, commands=U)
            if traj.completed:
                ends.append(AXIS_REACH)
                whys.append(f"no stop within {AXIS_REACH:g}")
            else:
                end = math.ceil(round((traj.steps + 1) * step / 0.005, 9)) * 0.005
                ends.append(round(min(AXIS_REACH, end), 6))
                whys.append(traj.stop)
        out.append((-ends[0], ends[1], whys[0], whys[1]))
    return out
