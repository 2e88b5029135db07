"""Design sweeps: TOML specs, a Dask runner, a resumable Parquet results store.

``run(spec, out, client=None)`` runs or resumes a sweep and returns its table;
``load(out)`` reads it back.
"""

from .runner import evaluate_unit, load, run
from .spec import SpecError, SweepSpec, Unit, load_spec, parse_spec

__all__ = ["run", "load", "evaluate_unit", "SpecError", "SweepSpec", "Unit", "load_spec", "parse_spec"]
