"""Design sweeps: TOML specs, a Dask runner, a resumable Parquet results store.

``run(spec, out, client=None)`` runs or resumes a sweep and returns its table;
``load(out)`` reads it back.
"""

from .runner import evaluate_unit, load, run
from .spec import SpecError, SweepSpec, Unit, find_spec, load_spec, parse_spec, shipped_specs
from .store import StoreError

__all__ = [
    "run",
    "load",
    "evaluate_unit",
    "SpecError",
    "StoreError",
    "SweepSpec",
    "Unit",
    "load_spec",
    "parse_spec",
    "find_spec",
    "shipped_specs",
]
