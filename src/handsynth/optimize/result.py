"""What an optimization run returns (its own module: the runner writes it, the report reads it)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from .spec import OptimizeSpec

__all__ = ["OptimizeResult"]


@dataclass
class OptimizeResult:
    """What a run found.

    Attributes
    ----------
    spec : OptimizeSpec
    history : pandas.DataFrame
        One row per evaluation asked for, in order (columns: see ``docs/optimization.md``).
    best : dict
        The best feasible row (for a front: the member best in the first objective); the
        least-violating row when no design is feasible.
    feasible : bool
        Whether any evaluated design satisfied every constraint.
    front : pandas.DataFrame or None
        The non-dominated feasible rows (two objectives only).
    baselines : list of dict
        Each ``[[baseline]]``: label, values, objectives, counts.
    evaluated : int
        Designs evaluated by the engine in this session (the rest were replayed or repeated).
    seconds : float
    message : str
        One-line summary of the outcome.
    """

    spec: OptimizeSpec
    history: pd.DataFrame
    best: dict[str, Any]
    feasible: bool
    front: pd.DataFrame | None
    baselines: list[dict[str, Any]]
    evaluated: int
    seconds: float
    message: str
    out: Path = field(default_factory=Path)
