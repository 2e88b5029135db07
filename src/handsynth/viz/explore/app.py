"""The explorer's app: the page and every view's callbacks on one Dash app, and the server."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ...design import ParameterError
from ...grid import NAMED_GRIDS
from . import design_view, motion_view, reach_view, results_view
from .common import LOOPBACK, MAX_REQUEST_BYTES, Server, new_client
from .layout import page_layout
from .results_view import ResultsRoots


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

    from ...hands.handfile import presets
    from ...report.paper import paper_cases

    if grid not in NAMED_GRIDS:
        raise ParameterError(f"--grid = {grid!r} is not a named grid; allowed: {', '.join(NAMED_GRIDS)}")
    roots = ResultsRoots(tuple(results))
    app = dash.Dash(__name__, title="handsynth explorer", update_title=None)
    app.server.config["TRUSTED_HOSTS"] = sorted({*LOOPBACK, *hosts})  # any other Host header: 400
    app.server.config["MAX_CONTENT_LENGTH"] = MAX_REQUEST_BYTES  # a larger body: 413, unread
    _guard_requests(app.server)
    cases = {f"paper {c.label}": c for c in paper_cases()}
    shipped = presets()  # name -> the package's own file: the only hand files the menu opens
    options = [{"label": "custom", "value": "custom"}] + [{"label": k, "value": k} for k in cases] + [
        {"label": f"hand file {k}", "value": f"file:{k}"} for k in sorted(shipped)]  # fmt: skip
    srv = Server(roots=roots, cases=cases, shipped=shipped)
    app.layout = lambda: page_layout(grid, options, new_client())  # a client token per page load
    design_view.register(app, srv)
    motion_view.register(app, srv)
    reach_view.register(app, srv)
    results_view.register(app, srv)
    return app


_LIST_KEYS = ("inputs", "state", "changedPropIds")
"""Keys of a callback request's body that Dash reads as lists (``state`` and ``changedPropIds``
may be absent)."""


def _bad_update(body: Any) -> str | None:
    """Why ``body`` is not a callback request as the page's JavaScript sends one, else None:
    Dash's own dispatch indexes it without a check (``{}``, ``[]`` or ``null`` were HTTP 500)."""
    if not isinstance(body, dict):
        return "the body is not a JSON object"
    if not isinstance(body.get("output"), str):
        return "'output' is not a string"
    if not isinstance(body.get("outputs"), dict | list):
        return "'outputs' is not an object or a list"
    if not isinstance(body.get("inputs"), list):
        return "'inputs' is not a list"
    for key in _LIST_KEYS:
        items = body.get(key, [])
        if not isinstance(items, list):
            return f"{key!r} is not a list"
        if key != "changedPropIds" and not all(isinstance(i, dict | list) for i in items):
            return f"an item of {key!r} is not an object"
    return None


def _guard_requests(server) -> None:
    """Never an HTTP 500 (issue 39 item 13): a callback request of the wrong shape is a 400
    with one line; a component-suites path Dash refuses (``..%2f``) a 404; anything else that
    escapes Dash's own handling a 400 and one log line, not a traceback in the log."""
    import flask
    from dash.exceptions import DependencyException
    from werkzeug.exceptions import HTTPException

    from .common import log

    @server.before_request
    def _check_update():
        if flask.request.method == "POST" and flask.request.path.endswith("/_dash-update-component"):
            why = _bad_update(flask.request.get_json(silent=True))
            if why is not None:
                return flask.Response(f"not a callback request: {why}\n", status=400, mimetype="text/plain")
        return None

    @server.errorhandler(DependencyException)
    def _not_a_file(_exc):
        return flask.Response("no such file\n", status=404, mimetype="text/plain")

    @server.errorhandler(Exception)
    def _refused(exc):
        if isinstance(exc, HTTPException):  # Flask's own answers (404, 405, 413, a bad Host's 400)
            return exc
        log.warning("refused %s %s: %s: %s", flask.request.method, flask.request.path[:200], type(exc).__name__,
                    str(exc)[:200])  # fmt: skip
        return flask.Response("the request could not be handled\n", status=400, mimetype="text/plain")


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
    from ...engines.fast_engine import warm_up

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
