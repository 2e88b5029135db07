"""One design of an optimization: every case evaluated, its metrics returned (runs on a Dask worker)."""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ..design import ParameterError
from .spec import OptimizeSpec

__all__ = ["evaluate_point", "case_metrics"]


def case_metrics(res: Any) -> dict[str, float]:
    """The :data:`~handsynth.optimize.spec.METRICS` of one workspace result.

    Torques are over the under-actuated workspace (``WorkspaceResult.motor_torque``, the
    largest of the six motors at each pose, N m at the case's ``k2``); NaN when it is empty
    (such a design fails every torque constraint and torque objective).
    """
    mt = res.motor_torque()
    has = len(mt) > 0
    return {
        "kinematic": float(res.kinematic),
        "fully_actuated": float(res.fully_actuated),
        "under_actuated": float(res.under_actuated),
        "under_share": float(res.under_share),
        "torque_max": float(mt.max()) if has else math.nan,
        "torque_p95": float(np.percentile(mt, 95)) if has else math.nan,
        "torque_median": float(np.median(mt)) if has else math.nan,
    }


def evaluate_point(spec: OptimizeSpec, point: dict[str, float], threads: int | None = None) -> dict[str, Any]:
    """Evaluate one design over all the spec's cases.

    Cases that share a geometry are evaluated in one call (the kinematics once). Runs on a
    Dask worker; ``threads`` caps the fast engine's threads in this process.

    Returns
    -------
    dict
        ``cases``: one metrics dict per case (None when the design is impossible),
        ``seconds``: wall time, ``error``: why the design is impossible ("" if it is not).
    """
    from ..engines import evaluate
    from ..grid import get_grid

    if threads is not None and spec.engine == "fast":
        import numba

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    t0 = time.perf_counter()
    groups: dict[tuple[Any, ...], list[tuple[int, dict[str, float]]]] = {}
    for k, case in enumerate(spec.cases):
        values = spec.values(point, case)
        groups.setdefault(spec.geometry_key(values), []).append((k, values))
    per_case: list[dict[str, float] | None] = [None] * len(spec.cases)
    grid, options = get_grid(spec.grid), spec.model_options()
    try:
        for members in groups.values():
            hand, _ = spec.build(members[0][1])
            params = [spec.build(values)[1] for _, values in members]
            results = evaluate(hand, params, grid, options, engine=spec.engine, detail=False)
            for (k, _), res in zip(members, results, strict=True):
                per_case[k] = case_metrics(res)
    except ParameterError as exc:
        return {"cases": None, "seconds": time.perf_counter() - t0, "error": str(exc)}
    return {"cases": per_case, "seconds": time.perf_counter() - t0, "error": ""}
