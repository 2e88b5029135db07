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

from .app import make_app, serve
from .common import MAX_UPLOAD_BYTES, PARAMETERS, parse_inputs, parse_servo, published, show
from .design_view import evaluate_design
from .results_view import ResultsRoots, table_page

__all__ = ["make_app", "evaluate_design", "PARAMETERS", "serve", "ResultsRoots", "MAX_UPLOAD_BYTES", "parse_inputs",
           "parse_servo", "published", "show", "table_page"]  # fmt: skip
