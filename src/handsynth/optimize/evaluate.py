"""One design of an optimization: every case evaluated, its metrics returned (runs on a Dask worker)."""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ..design import ParameterError
from .model import REACH_METRICS
from .spec import OptimizeSpec

__all__ = ["evaluate_point", "evaluate_points", "case_metrics", "reach_metrics"]


def case_metrics(res: Any, stability: bool = False, kp: float | None = None, margins: bool = True) -> dict[str, float]:
    """The :data:`~handsynth.optimize.spec.METRICS` of one workspace result.

    Torques are over the under-actuated workspace (``WorkspaceResult.motor_torque``, the
    largest of the six motors at each pose, N m at the case's ``k2``); NaN when it is empty
    (such a design fails every torque constraint and torque objective). ``stable``,
    ``held`` (at ``kp``) and the median margins (servos at ``kp``,
    force control without; NaN on an empty workspace) only with ``stability``, else NaN;
    the margins only with ``margins`` too (the servo margins cost 2.7 evaluations more).
    """
    mt = res.motor_torque()
    has = len(mt) > 0
    stable = held = force = moment = math.nan
    if stability:
        s = res.stability(kp if margins else None)
        stable = float(s.stable.sum())
        if kp is not None:
            held = float(s.held(kp).sum())
        fm, mm = (s.force_margin, s.moment_margin) if kp is None else \
            (s.force_margin_servo, s.moment_margin_servo)  # fmt: skip
        if margins and len(fm):
            force, moment = float(np.median(fm)), float(np.median(mm))
    return {
        "stable": stable,
        "held": held,
        "force_margin_median": force,
        "moment_margin_median": moment,
        "kinematic": float(res.kinematic),
        "fully_actuated": float(res.fully_actuated),
        "under_actuated": float(res.under_actuated),
        "under_share": float(res.under_share),
        "torque_max": float(mt.max()) if has else math.nan,
        "torque_p95": float(np.percentile(mt, 95)) if has else math.nan,
        "torque_median": float(np.median(mt)) if has else math.nan,
        **dict.fromkeys(REACH_METRICS, math.nan),
    }


def reach_metrics(hand: Any, params: Any, grid: Any, options: Any, kp: float, dexterous: tuple[float, float] | None,
                  engine: str = "fast") -> dict[str, float]:  # fmt: skip
    """The :data:`~handsynth.optimize.model.REACH_METRICS` of one design and case: the lattice
    reach from the central grasp (:func:`handsynth.manipulate.reachable`, ``method="lattice"``,
    docs/model.md M11) at servo stiffness ``kp``, its cells counted without the continuation check
    (``check=0``, as the report's common-transmission columns: the held set's connectivity).

    A design that holds no upright pose has nowhere to start: it reaches nothing (every metric 0).
    ``dexterous``: ``(tilt, spin)`` in degrees of the dexterous workspace's orientation set (its
    positions), NaN without.
    """
    from ..manipulate import NoHeldStartError, reachable

    try:
        r = reachable(hand, params=params, options=options, kp=kp, grid=grid, method="lattice", check=0,
                      engine=engine)  # fmt: skip
    except NoHeldStartError:
        return {"reached": 0.0, "dexterous": 0.0 if dexterous else math.nan, "tilt_max": 0.0, "spin_range": 0.0}
    rng = r.ranges()
    return {
        "reached": float(r.n),
        "dexterous": float(r.dexterous(*dexterous)["positions"]) if dexterous else math.nan,
        "tilt_max": rng["tilt"][1],
        "spin_range": rng["spin"][1] - rng["spin"][0],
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
    return evaluate_points(spec, [point], threads)[0]


def evaluate_points(
    spec: OptimizeSpec, points: list[dict[str, float]], threads: int | None = None
) -> list[dict[str, Any]]:
    """Evaluate a batch of designs, each over all the spec's cases (as :func:`evaluate_point`).

    With the fast engine every geometry of the batch goes into one population
    (:func:`handsynth.engines.evaluate_population`), one thread a geometry (with one thread
    or one geometry, one after another on ``threads`` engine threads); the reference engine
    runs them one after another. A design
    that cannot be built, or that the engine refuses, gets its own ``error``; the others
    are not affected.
    """
    from ..engines import evaluate, evaluate_population
    from ..grid import get_grid

    if threads is not None and spec.engine == "fast":
        import numba

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    grid, options = get_grid(spec.grid), spec.model_options()
    t0 = time.perf_counter()
    errors = [""] * len(points)
    jobs: list[tuple[int, list[int], Any, list[Any]]] = []  # (point, its cases, hand, params)
    for n, point in enumerate(points):
        groups: dict[tuple[Any, ...], list[tuple[int, dict[str, float]]]] = {}
        for k, case in enumerate(spec.cases):
            values = spec.values(point, case)
            groups.setdefault(spec.geometry_key(values), []).append((k, values))
        try:
            for members in groups.values():
                hand, _ = spec.build(members[0][1])
                jobs.append((n, [k for k, _ in members], hand, [spec.build(v)[1] for _, v in members]))
        except ParameterError as exc:
            errors[n] = str(exc)
    jobs = [j for j in jobs if not errors[j[0]]]
    per_point: list[list[dict[str, float] | None]] = [[None] * len(spec.cases) for _ in points]
    results: list[list[Any] | None] = [None] * len(jobs)
    if spec.engine == "fast":  # one after another itself for one geometry or one thread
        try:
            results = list(
                evaluate_population([j[2] for j in jobs], [j[3] for j in jobs], grid, options, threads=threads)
            )
        except ParameterError:
            pass  # one of them is refused: one by one below, so that the error lands on its design
    for m, (n, _, hand, params) in enumerate(jobs):
        if results[m] is None and not errors[n]:
            try:
                results[m] = evaluate(hand, params, grid, options, engine=spec.engine, detail=False)
            except ParameterError as exc:
                errors[n] = str(exc)
    for m, (n, cases, hand, params) in enumerate(jobs):
        if results[m] is not None and not errors[n]:
            for k, res, p in zip(cases, results[m], params, strict=True):
                per_point[n][k] = case_metrics(res, spec.needs_stability, spec.kp, spec.needs_margins)
                if spec.needs_reach:
                    per_point[n][k].update(reach_metrics(hand, p, grid, options, spec.kp, spec.dexterous,
                                                         spec.engine))  # fmt: skip
    seconds = (time.perf_counter() - t0) / max(1, len(points))  # wall time a design, as the batch ran
    return [
        {"cases": None, "seconds": seconds, "error": errors[n]}
        if errors[n]
        else {"cases": per_point[n], "seconds": seconds, "error": ""}
        for n in range(len(points))
    ]
