"""Design optimization: the best hand for a question, without a grid (issue 11).

CMA-ES (pycma) for one objective, NSGA-II (pymoo) for a Pareto front of two, each
generation evaluated in parallel on Dask like a sweep. See :mod:`handsynth.optimize.spec`
for the spec format and ``docs/optimization.md`` for the studies that ship.
"""

from .runner import HISTORY, OptimizeResult, load_history, run
from .spec import METRICS, OptimizeError, OptimizeSpec, find_spec, load_spec, parse_spec, shipped_specs

__all__ = [
    "run",
    "load_history",
    "OptimizeResult",
    "OptimizeSpec",
    "OptimizeError",
    "load_spec",
    "parse_spec",
    "find_spec",
    "shipped_specs",
    "METRICS",
    "HISTORY",
]
