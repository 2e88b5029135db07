"""``handsynth explore``: the design explorer in the browser (a local Dash app)."""

from __future__ import annotations

import argparse

from ..grid import NAMED_GRIDS
from ._common import HelpFormatter

__all__ = ["add", "run"]


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "explore",
        help="interactive design explorer in the browser (sliders, 3-D views, results browser)",
        description=(
            "Serve the design explorer on http://HOST:PORT/: a text box and a slider for every design "
            "and manipulation parameter, the paper's published designs and the shipped hand files as "
            "presets, a hand-file upload; each change is evaluated on the fast engine and redrawn (the "
            "3-D position workspace, its x-z section, the hand at any pose you click, the counts beside "
            "the paper's, the torque distribution). The results browser opens a sweep or optimize "
            "folder under the folders given to --results (and nothing else) as a table paged on the "
            "server; a click on a row loads its design. Binds to loopback and answers only requests "
            "addressed to loopback or --host; a --host other than loopback is warned about, since "
            "there is no login. Uploads are capped at 256 KiB."
        ),
        formatter_class=HelpFormatter,
    )
    p.add_argument("--host", default="127.0.0.1", help="address to listen on")
    p.add_argument("--port", type=int, default=8050, help="port to listen on")
    p.add_argument("--grid", choices=list(NAMED_GRIDS), default="paper", help="grid selected at start")
    p.add_argument(
        "--results",
        nargs="+",
        default=[],
        metavar="DIR",
        help="folders whose sweep and optimize outputs (at any depth) the results browser may open "
        "(default: none, the results browser is off)",
    )
    p.add_argument("--verbose", action="store_true",
                   help="also the web server's own lines: its development-server warning, one line a "
                        "request")  # fmt: skip
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from .._extras import require

    require("explore", "viz", "plotly", "dash")
    from ..viz.explore import serve

    serve(args.host, args.port, args.grid, results=tuple(args.results), verbose=args.verbose)
    return 0
