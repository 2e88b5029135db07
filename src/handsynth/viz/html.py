"""``handsynth workspace --html``: one self-contained page (Plotly inlined, works offline).

The page holds the figure of :func:`~handsynth.viz.figures.workspace_figure`, the summary
that ``--json`` prints (``window.HANDSYNTH.summary``, and as a table under the plot), and
per position the hand at its representative pose, so that a click on any point of the
cloud or the section moves the hand there without a server.
"""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import Any

import numpy as np

from ..io import atomic_path
from .figures import HAND_TRACES, TRACES, force_scale, workspace_figure
from .views import KINDS, WorkspaceViews

__all__ = ["write_html"]

# Moves the hand traces to the clicked position, as hand_data() computes them in Python.
_SCRIPT = """
(function () {
  var gd = document.getElementById('{plot_id}');
  var H = window.HANDSYNTH;
  function r(a) { return a === null ? null : a; }
  function move(k) {
    var xs = [], ys = [], zs = [], idx = [];
    for (var i = 0; i < 3; i++) {
      var pts = [H.bases[i], H.joints[k][i], H.tips[k][i]];
      xs.push(pts.map(function (p) { return p[0]; }));
      ys.push(pts.map(function (p) { return p[1]; }));
      zs.push(pts.map(function (p) { return p[2]; }));
      idx.push(H.traces['finger' + (i + 1)]);
    }
    var p = H.positions[k];
    if (H.surface !== null) {  // a shape (issue 40): its surface turned with the object, p + R v
      var R = H.rotations[k];
      [0, 1, 2].forEach(function (a) {
        var out = H.surface.map(function (v) { return p[a] + R[a][0] * v[0] + R[a][1] * v[1] + R[a][2] * v[2]; });
        [xs, ys, zs][a].push(out);
      });
    } else if (H.radius !== null) {
      xs.push(H.sphere[0].map(function (v) { return p[0] + H.radius * v; }));
      ys.push(H.sphere[1].map(function (v) { return p[1] + H.radius * v; }));
      zs.push(H.sphere[2].map(function (v) { return p[2] + H.radius * v; }));
    } else {
      var t = H.tips[k].concat([H.tips[k][0]]);
      xs.push(t.map(function (q) { return q[0]; }));
      ys.push(t.map(function (q) { return q[1]; }));
      zs.push(t.map(function (q) { return q[2]; }));
    }
    idx.push(H.traces.object);
    var fx = [], fy = [], fz = [], f = H.forces[k];
    if (f !== null) {
      for (var j = 0; j < 3; j++) {
        var a = H.tips[k][j];
        fx.push(a[0], a[0] + H.scale * f[j][0], null);
        fy.push(a[1], a[1] + H.scale * f[j][1], null);
        fz.push(a[2], a[2] + H.scale * f[j][2], null);
      }
    }
    xs.push(fx); ys.push(fy); zs.push(fz); idx.push(H.traces.forces);
    Plotly.restyle(gd, {x: xs, y: ys, z: zs}, idx);
    var onSection = Math.abs(p[1]) < H.step / 2;  // the section shows y = 0 only
    Plotly.restyle(gd, {x: [onSection ? [p[0]] : []], y: [onSection ? [p[2]] : []]}, [H.traces.picked]);
    var info = document.getElementById('handsynth-picked');
    if (info) {
      info.textContent = 'picked position x ' + p[0].toFixed(2) + ', y ' + p[1].toFixed(2) + ', z ' +
        p[2].toFixed(2) + ': ' + H.counts.under_actuated[k] + ' under-actuated, ' +
        H.counts.fully_actuated[k] + ' fully actuated, ' + H.counts.kinematic[k] +
        ' kinematic orientations; drawn: ' + ['a kinematic', 'a fully actuated', 'an under-actuated'][H.kind[k]] +
        ' pose (grid pose ' + H.pose[k] + ')';
    }
  }
  gd.on('plotly_click', function (ev) {
    var pt = ev.points[0];
    if (pt && pt.customdata !== undefined && pt.customdata !== null) {
      move(Array.isArray(pt.customdata) ? pt.customdata[0] : pt.customdata);  // holding traces: [k, counts...]
    }
  });
  window.handsynthMove = move;
})();
"""


def _rounded(a: np.ndarray) -> Any:
    """Nested lists rounded to 5 decimals, NaN as null (JSON)."""
    out = np.round(np.asarray(a, dtype=float), 5).tolist()

    def clean(x):
        if isinstance(x, list):
            return [clean(v) for v in x]
        return None if x != x else x

    return clean(out)


def script_json(value: Any) -> str:
    """``value`` as JSON to write inside a ``<script>`` element: ``<``, ``>`` and ``&`` as
    ``\\u`` escapes (the same string to JavaScript), so that no text in it (a hand's path with
    ``</script>``, an HTML comment) can end the element or start markup."""
    text = json.dumps(value, allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def write_html(views: WorkspaceViews, path: str | Path, summary: dict[str, Any], title: str = "") -> Path:
    """Write the standalone page to ``path`` (atomically); returns the path.

    Parameters
    ----------
    views : WorkspaceViews
    path : str or Path
    summary : dict
        What ``handsynth workspace --json`` prints for the same evaluation.
    title : str
    """
    from .figures import unit_sphere

    fig = workspace_figure(views, title=title)
    plot_id = "handsynth-plot"
    sx, sy, sz, *_ = unit_sphere()
    forces = [None if not np.isfinite(f).all() else _rounded(f) for f in views.forces]
    payload = {
        "summary": summary,
        "positions": _rounded(views.positions),
        "counts": {k: views.counts[k].tolist() for k in KINDS},
        "pose": views.pose.tolist(),
        "kind": views.pose_kind.tolist(),
        "bases": _rounded(views.bases[0]) if views.n else [],
        "joints": _rounded(views.joints),
        "tips": _rounded(views.tips),
        "forces": forces,
        "radius": views.object_radius,
        "surface": None if views.object_surface is None else _rounded(views.object_surface[0]),
        "rotations": None if views.rotations is None else _rounded(views.rotations),
        "sphere": [_rounded(sx), _rounded(sy), _rounded(sz)],
        "scale": force_scale(views),
        "step": views.step,
        "traces": {k: v for k, v in TRACES.items() if k in (*HAND_TRACES, "picked")},
    }
    body = fig.to_html(full_html=False, include_plotlyjs=True, div_id=plot_id,
                       post_script=_SCRIPT.replace("{plot_id}", plot_id), config={"displaylogo": False})  # fmt: skip
    rows = "".join(
        f"<tr><td>{k}</td><td>{summary[k]:,}</td></tr>" for k in ("kinematic", "fully_actuated", "under_actuated")
    )
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title or "handsynth workspace")}</title>
<style>body{{font-family:sans-serif;margin:12px}} table{{border-collapse:collapse}}
td{{border:1px solid #ccc;padding:2px 8px}} #handsynth-picked{{margin:6px 0;color:#333}}</style>
<script>window.HANDSYNTH = {script_json(payload)};</script>
</head><body>
{body}
<p id="handsynth-picked">the hand holds the object at the position with the most under-actuated
orientations; click a point to move it there</p>
<table id="handsynth-counts"><tr><th>workspace</th><th>poses</th></tr>{rows}</table>
<details><summary>the evaluation (same as <code>--json</code>)</summary>
<pre id="handsynth-summary">{html.escape(json.dumps(summary, indent=1, allow_nan=False))}</pre></details>
</body></html>
"""
    with atomic_path(path) as tmp:
        Path(tmp).write_text(page, encoding="utf-8")
    return Path(path)
