"""Running an optimization: CMA-ES (pycma) or NSGA-II (pymoo), each generation on Dask.

Every design the optimizer asks for is one row of ``DIR/history.parquet``, written
atomically as the run goes (at most a second behind). The optimizers are seeded, so a run
is a deterministic sequence of requests: a resumed run replays the stored rows instead of
evaluating them again and goes on from where the last one stopped (the budget may grow).
"""

from __future__ import annotations

import json
import math
import os
import time
import uuid
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .._extras import require
from .._version import __version__
from ..design import ParameterError
from ..io import atomic_path, write_text_atomic
from .evaluate import evaluate_points
from .report import convergence_plot, pareto_plot, summary_line
from .result import OptimizeResult
from .spec import METRICS, TORQUE_METRICS, OptimizeError, OptimizeSpec, load_spec, parse_spec

__all__ = ["run", "load_history", "OptimizeResult", "HISTORY"]

HISTORY = "history.parquet"
SPEC_FILE = "spec.json"
INFEASIBLE = 1e15
"""What CMA-ES sees for a design that breaks a constraint: worse than any feasible value
(plus the violation, so that the least-violating design still ranks first)."""
_UNITS = {**dict.fromkeys(TORQUE_METRICS, "N m"), "under_share": "1", "force_margin_median": "k2 / finger length",
          "moment_margin_median": "k2"}  # fmt: skip
"""Units of the metrics other than pose counts."""
_FLUSH_SECONDS = 1.0


class _BudgetSpentError(Exception):
    """Raised inside the optimizer's objective when the budget is spent: ends the run."""


# -- rows ----------------------------------------------------------------------------------
def _case_columns(spec: OptimizeSpec) -> list[tuple[str, int, str]]:
    """``(column, case, metric)`` of the per-case metrics."""
    one = len(spec.cases) == 1
    return [(m if one else f"{m}_case{k + 1}", k, m) for k in range(len(spec.cases)) for m in METRICS]


def _columns(spec: OptimizeSpec) -> list[str]:
    return ["eval", "generation", "key", *spec.names, *(f"obj_{o.name}" for o in spec.objectives), "feasible",
            "violation", *(f"con_{m}" for m in (*spec.torque_bounds, *spec.margin_bounds)),
            *(c for c, _, _ in _case_columns(spec)),
            "seconds", "cached", "evaluated", "error", "session"]  # fmt: skip


def _make_row(spec: OptimizeSpec, point: dict[str, float], key: str, outcome: dict[str, Any] | None) -> dict[str, Any]:
    """A history row without its place (``eval``, ``generation``, ``cached``, ``session``)."""
    row: dict[str, Any] = {"key": key, **point}
    gaps = spec.linear_violation(point)
    violation = sum(gaps.values())
    cases = outcome["cases"] if outcome else None
    why = [] if outcome is None else [outcome["error"]] if outcome["error"] else []
    if outcome is None:
        why.append("outside the linear constraints: " + ", ".join(k for k, v in gaps.items() if v > 0))
    for o in spec.objectives:
        row[f"obj_{o.name}"] = o.value(cases) if cases else math.nan
    for m, bound in spec.torque_bounds.items():
        v = _worst(c[m] for c in cases) if cases else math.nan
        row[f"con_{m}"] = v
        if cases:
            violation += max(0.0, (v - bound) / bound) if math.isfinite(v) else 1.0
    for m, bound in spec.margin_bounds.items():
        v = _weakest(c[m] for c in cases) if cases else math.nan
        row[f"con_{m}"] = v
        if cases:
            violation += max(0.0, (bound - v) / bound) if math.isfinite(v) else 1.0
    if cases and any(not math.isfinite(row[f"obj_{o.name}"]) for o in spec.objectives):
        violation += 1.0
        why.append("an objective is undefined (an empty under-actuated workspace has no torques)")
    elif cases and any(not math.isfinite(row[f"con_{m}"]) for m in spec.torque_bounds):
        why.append("an empty under-actuated workspace has no torques to bound")
    for col, k, m in _case_columns(spec):
        row[col] = cases[k][m] if cases else math.nan
    if outcome is not None and outcome["error"]:
        violation += 1.0
    row.update(feasible=bool(cases is not None and violation == 0.0), violation=float(violation),
               seconds=float(outcome["seconds"]) if outcome else 0.0, evaluated=outcome is not None,
               error="; ".join(why))  # fmt: skip
    return row


def _worst(values) -> float:
    """The largest finite value (NaN when there is none)."""
    finite = [v for v in values if math.isfinite(v)]
    return max(finite) if finite else math.nan


def _weakest(values) -> float:
    """The smallest value, NaN when any is (an empty workspace has no margin)."""
    values = list(values)
    return math.nan if any(not math.isfinite(v) for v in values) else min(values)


def _frame(spec: OptimizeSpec, rows: list[dict[str, Any]]) -> pd.DataFrame:
    df = pd.DataFrame(rows, columns=_columns(spec))
    for col, _, m in _case_columns(spec):
        if m in ("kinematic", "fully_actuated", "under_actuated"):
            df[col] = df[col].astype("Int64")
    for col in ("eval", "generation"):
        df[col] = df[col].astype("int64")
    for col in ("feasible", "cached", "evaluated"):
        df[col] = df[col].astype(bool)
    for col in ("key", "error", "session"):
        df[col] = df[col].astype(str)
    return df


def _write_history(spec: OptimizeSpec, path: Path, rows: list[dict[str, Any]]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(_frame(spec, rows), preserve_index=False)
    meta = {
        "identity": spec.identity,
        "name": spec.name,
        "seed": spec.seed,
        "variables": {k: list(v) for k, v in spec.variables.items()},
        "objectives": [
            {
                "name": o.name,
                "metric": o.metric,
                "sense": o.sense,
                "aggregate": o.aggregate,
                "cases": [spec.cases[k] for k in o.cases],
            }
            for o in spec.objectives
        ],  # fmt: skip
        "cases": list(spec.cases),
        "units": {m: _UNITS.get(m, "poses") for m in METRICS},
        "version": __version__,
    }
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), b"handsynth": json.dumps(meta).encode()})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def load_history(out: str | Path) -> pd.DataFrame:
    """The history of the optimization in ``out``."""
    path = Path(out) / HISTORY
    if not path.exists():
        raise FileNotFoundError(f"{out} holds no optimization history ({HISTORY})")
    return pd.read_parquet(path)


# -- the evaluator the optimizers call -----------------------------------------------------
class _Evaluator:
    """Batches of scaled points -> rows; replays stored rows, evaluates the rest on Dask."""

    def __init__(self, spec, client, threads, stored, path, progress):
        self.spec, self.client, self.threads, self.path, self.progress = spec, client, threads, path, progress
        self.stored = stored
        self.rows: list[dict[str, Any]] = []
        self.memo: dict[str, dict[str, Any]] = {r["key"]: r for r in stored if not r["cached"]}
        self.session = uuid.uuid4().hex[:12]
        self.generation = 0
        self.evaluated = 0
        self.diverged = False
        self._flushed = time.monotonic()
        self._token = uuid.uuid4().hex[:8]
        self._batch = 0

    def flush(self, force: bool = False) -> None:
        """Write the history (at most once a second unless ``force``).

        Stored rows beyond this run's requests (an earlier run had a larger budget) are
        kept while the replay agrees with them: nothing evaluated is ever dropped.
        """
        if self.rows and (force or time.monotonic() - self._flushed > _FLUSH_SECONDS):
            tail = [] if self.diverged else self.stored[len(self.rows) :]
            _write_history(self.spec, self.path, self.rows + tail)
            self._flushed = time.monotonic()

    def outcomes(self, points: list[dict[str, float]]) -> list[dict[str, Any]]:
        """Evaluate designs on the cluster, in order (no history)."""
        from ..sweep.cluster import n_workers
        from ..sweep.runner import batches

        self._batch += 1  # task keys unique per batch: a cancelled batch never meets the next
        futures = [
            self.client.submit(
                evaluate_points,
                self.spec,
                b,
                self.threads,
                pure=False,
                key=f"handsynth-opt-{self._token}-{self._batch}-{i}",
            )  # fmt: skip
            for i, b in enumerate(batches(points, n_workers(self.client), self.threads))
        ]
        try:
            return [outcome for part in self.client.gather(futures) for outcome in part]
        finally:
            for f in futures:
                f.cancel()

    def __call__(self, xs: list[np.ndarray]) -> list[dict[str, Any]]:
        spec = self.spec
        room = spec.budget - len(self.rows)
        if room <= 0:
            raise _BudgetSpentError
        spent = len(xs) > room
        xs = list(xs)[:room]
        batch: list[dict[str, Any] | None] = []
        todo: list[tuple[int, dict[str, float], str]] = []
        repeats: list[tuple[int, str]] = []  # asked for twice in this batch: evaluated once
        pending: set[str] = set()
        for j, x in enumerate(xs):
            point = spec.point(x)
            key = spec.design_key(point)
            i = len(self.rows) + j
            if i < len(self.stored) and not self.diverged:
                old = self.stored[i]
                if old["key"] == key:
                    batch.append(dict(old))
                    continue
                self.diverged = True
                warnings.warn(
                    f"the optimizer asked for another design than the stored history at evaluation {i} "
                    "(another library version?); stored designs are still reused where they match",
                    stacklevel=2,
                )
            if key in self.memo:
                batch.append({**self.memo[key], "cached": True, "seconds": 0.0, "session": self.session})
                continue
            if any(v > 0 for v in spec.linear_violation(point).values()):
                row = _make_row(spec, point, key, None)
                batch.append({**row, "cached": False, "session": self.session})
                self.memo[key] = batch[-1]
                continue
            batch.append(None)
            if key in pending:
                repeats.append((j, key))
                continue
            pending.add(key)
            todo.append((j, point, key))
        if todo:
            for (j, point, key), outcome in zip(todo, self.outcomes([p for _, p, _ in todo]), strict=True):
                row = _make_row(spec, point, key, outcome)
                batch[j] = {**row, "cached": False, "session": self.session}
                self.memo[key] = batch[j]
            self.evaluated += len(todo)
        for j, key in repeats:
            batch[j] = {**self.memo[key], "cached": True, "seconds": 0.0, "session": self.session}
        out = []
        for j, row in enumerate(batch):
            assert row is not None
            row.update(eval=len(self.rows) + j, generation=self.generation)
            out.append(row)
        self.rows.extend(out)
        self.generation += 1
        self.flush()
        if self.progress is not None:
            self.progress(len(self.rows), spec.budget)
        if spent:
            raise _BudgetSpentError
        return out


# -- optimizers ----------------------------------------------------------------------------
def _cma_value(spec: OptimizeSpec, row: dict[str, Any]) -> float:
    if not row["feasible"]:
        return INFEASIBLE + row["violation"]
    o = spec.objectives[0]
    v = row[f"obj_{o.name}"]
    return -v if o.sense == "max" else v


def _run_cma(spec: OptimizeSpec, evaluator: _Evaluator) -> None:
    """CMA-ES from pycma: IPOP restarts (population doubled each), bounds by the library."""
    import cma

    n = len(spec.names)
    rng = np.random.default_rng(spec.seed)
    starts = iter([spec.scaled(spec.start)] if spec.start is not None else [])

    def x0() -> np.ndarray:  # called at each restart: the start first, then uniform draws
        given = next(starts, None)
        return given if given is not None else rng.uniform(0.0, 1.0, n)

    # tolx: a design resolved to xtol of each variable's range is done (the counts change by
    # single poses below that), and CMA-ES restarts with twice the population elsewhere.
    options: dict[str, Any] = {"bounds": [[0.0] * n, [1.0] * n], "seed": spec.seed + 1, "verbose": -9,
                               "verb_log": 0, "verb_disp": 0, "maxfevals": spec.budget,
                               "tolx": spec.xtol}  # fmt: skip
    if spec.popsize is not None:
        options["popsize"] = spec.popsize

    def objective(xs: list[np.ndarray]) -> list[float]:
        return [_cma_value(spec, row) for row in evaluator(xs)]

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", module="cma")  # its notes on flat fitness and restarts
        try:
            cma.fmin2(None, x0, spec.sigma0, options, parallel_objective=objective, restarts=spec.restarts,
                      incpopsize=2)  # fmt: skip
        except _BudgetSpentError:
            pass


SCAN_POINTS = 64
"""Points of the first, uniform scan of a one-variable problem (at most half the budget)."""


def _run_scalar(spec: OptimizeSpec, evaluator: _Evaluator) -> None:
    """One variable (pycma needs two or more): a uniform scan of the range in one generation
    (``[start]`` among it), then SciPy's bounded Brent method (``minimize_scalar``) within
    the scan cells beside the best point, to ``xtol``, with the rest of the budget. The
    counts are step functions of a design variable, so the scan, not Brent, finds the basin."""
    from scipy.optimize import minimize_scalar

    n = max(2, min(SCAN_POINTS, spec.budget // 2))
    xs = [np.array([x]) for x in np.linspace(0.0, 1.0, n)]
    if spec.start is not None:
        xs.insert(0, np.asarray(spec.scaled(spec.start), dtype=float).reshape(1))
    try:
        values = [_cma_value(spec, row) for row in evaluator(xs)]
        best = int(np.argmin(values))
        x_best = float(xs[best][0])
        cell = 1.0 / (n - 1)
        lo, hi = max(0.0, x_best - cell), min(1.0, x_best + cell)
        minimize_scalar(lambda x: _cma_value(spec, evaluator([np.array([x])])[0]), bounds=(lo, hi), method="bounded",
                        options={"xatol": spec.xtol, "maxiter": max(1, spec.budget - len(xs))})  # fmt: skip
    except _BudgetSpentError:
        pass


def _nsga_arrays(spec: OptimizeSpec, rows: list[dict[str, Any]]) -> tuple[np.ndarray, np.ndarray]:
    """Objectives (minimized) and constraints (``<= 0`` feasible) for pymoo."""
    labels = list(dict.fromkeys(name for name, _, _ in spec.linear))
    F, G = [], []
    for row in rows:
        f = []
        for o in spec.objectives:
            v = row[f"obj_{o.name}"]
            f.append(v if not np.isfinite(v) else (-v if o.sense == "max" else v))
        valid = np.all(np.isfinite(f))
        F.append([x if np.isfinite(x) else INFEASIBLE for x in f])
        gaps = spec.linear_violation({k: row[k] for k in spec.names})
        g = [gaps.get(name, 0.0) for name in labels]
        for m, bound in spec.torque_bounds.items():
            v = row[f"con_{m}"]
            g.append((v - bound) / bound if np.isfinite(v) else (1.0 if row["evaluated"] else 0.0))
        for m, bound in spec.margin_bounds.items():
            v = row[f"con_{m}"]
            g.append((bound - v) / bound if np.isfinite(v) else (1.0 if row["evaluated"] else 0.0))
        # An impossible design, or an undefined objective (no torques in an empty workspace).
        g.append(-1.0 if valid or not row["evaluated"] else 1.0)
        G.append(g)
    return np.array(F, dtype=float), np.array(G, dtype=float)


def _run_nsga2(spec: OptimizeSpec, evaluator: _Evaluator) -> None:
    """NSGA-II from pymoo on the scaled box, constraints by pymoo's constraint domination."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    n_con = len(dict.fromkeys(name for name, _, _ in spec.linear)) + len(spec.torque_bounds) + \
        len(spec.margin_bounds) + 1  # fmt: skip

    class _Problem(Problem):
        def __init__(self) -> None:
            super().__init__(n_var=len(spec.names), n_obj=2, n_ieq_constr=n_con, xl=0.0, xu=1.0)

        def _evaluate(self, X, out, *args, **kwargs):  # noqa: N803 - pymoo's names
            out["F"], out["G"] = _nsga_arrays(spec, evaluator(list(X)))

    try:
        minimize(_Problem(), NSGA2(pop_size=spec.popsize or 40), termination=("n_eval", spec.budget),
                 seed=spec.seed, verbose=False)  # fmt: skip
    except _BudgetSpentError:
        pass


# -- the run -------------------------------------------------------------------------------
def _claim(spec: OptimizeSpec, root: Path, force: bool) -> list[dict[str, Any]]:
    """Check ``root`` holds this spec's run (or nothing); the stored rows to replay."""
    spec_path, hist = root / SPEC_FILE, root / HISTORY
    # What the folder holds; grid, fixed values and bounds also let the explorer load a row.
    mine = {
        "identity": spec.identity, "name": spec.name, "seed": spec.seed, "version": __version__, "grid": spec.grid,
        "fixed": spec.fixed, "variables": {k: list(v) for k, v in spec.variables.items()},
    }  # fmt: skip
    if spec_path.exists() and not force:
        try:
            old = json.loads(spec_path.read_text())
        except (OSError, ValueError):
            old = None
        if not isinstance(old, dict) or (old.get("identity"), old.get("seed")) != (spec.identity, spec.seed):
            what = "another spec" if not isinstance(old, dict) or old.get("identity") != spec.identity else (
                f"seed {old.get('seed')}")  # fmt: skip
            raise OptimizeError(
                f"--out = {str(root)!r} holds a run of {what}; use another --out, the same spec and seed to "
                "resume, or --force to start over"
            )
    if force and hist.exists():
        hist.unlink()
    write_text_atomic(spec_path, json.dumps(mine, indent=1) + "\n")
    if not hist.exists():
        return []
    try:
        df = pd.read_parquet(hist)
    except Exception as exc:  # noqa: BLE001 - any unreadable file: start over, say so
        aside = hist.with_name(f"{HISTORY}.unreadable-{int(time.time())}")
        os.replace(hist, aside)
        warnings.warn(f"{hist} does not read back ({type(exc).__name__}); moved to {aside.name}, starting over",
                      stacklevel=3)  # fmt: skip
        return []
    rows = df.astype(object).where(df.notna(), float("nan")).to_dict("records")
    return [{k: (bool(v) if k in ("feasible", "cached", "evaluated") else v) for k, v in r.items()} for r in rows]


def run(
    spec: OptimizeSpec | dict | str | Path,
    out: str | Path,
    client: Any = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    seed: int | None = None,
    budget: int | None = None,
    force: bool = False,
    plots: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> OptimizeResult:
    """Run (or resume) an optimization; writes ``out/history.parquet``, ``best.toml``, plots.

    Parameters
    ----------
    spec : OptimizeSpec or dict or str or Path
        The spec, a parsed TOML table, a spec file or a shipped spec's name.
    out : str or Path
        Results folder (created). A folder holding another spec's run is refused unless
        ``force``; the same spec and seed resume.
    client : dask.distributed.Client, optional
    workers : int, optional
        Local worker processes (default one a core).
    scheduler : str, optional
        Address of a running Dask scheduler.
    seed, budget : int, optional
        Override the spec's.
    plots : bool
        Write ``convergence.png`` (one objective) or ``pareto.png`` (a front).
    progress : callable(done, total), optional
        Evaluations done of the budget.
    """
    from ..sweep.cluster import cluster, connect
    from ..sweep.store import Store

    t0 = time.perf_counter()
    require("optimization", "optimize", "cma", "pymoo", "scipy")
    if isinstance(spec, dict):
        spec = parse_spec(spec)
    elif isinstance(spec, str | os.PathLike):
        spec = load_spec(spec)
    elif not isinstance(spec, OptimizeSpec):
        raise ParameterError(f"spec = {spec!r:.60} is not an OptimizeSpec, a TOML table or a spec file")
    spec = _override(spec, seed, budget)
    owned = []
    if client is None and scheduler is not None:
        client = connect(scheduler)
        owned.append(client)
    root = Path(out)
    try:
        with Store(root).lock():
            stored = _claim(spec, root, force)
            with cluster(client, workers, spec.engine) as (dask_client, threads):
                evaluator = _Evaluator(spec, dask_client, threads, stored, root / HISTORY, progress)
                baselines = _baselines(spec, evaluator)
                try:
                    if spec.method != "cma":
                        _run_nsga2(spec, evaluator)
                    elif len(spec.names) == 1:
                        _run_scalar(spec, evaluator)
                    else:
                        _run_cma(spec, evaluator)
                finally:
                    evaluator.flush(force=True)
            result = _finish(spec, root, evaluator, baselines, time.perf_counter() - t0, plots)
    finally:
        for c in owned:
            c.close()
    return result


def _override(spec: OptimizeSpec, seed: int | None, budget: int | None) -> OptimizeSpec:
    import dataclasses

    from .spec import MAX_BUDGET

    changes: dict[str, Any] = {}
    if seed is not None:
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= 2**31 - 2:
            raise OptimizeError(f"--seed = {seed!r} must be a whole number in [0, {2**31 - 2:,}]")
        changes["seed"] = seed
    if budget is not None:
        if isinstance(budget, bool) or not isinstance(budget, int) or not 1 <= budget <= MAX_BUDGET:
            raise OptimizeError(f"--budget = {budget!r} must be a whole number in [1, {MAX_BUDGET:,}]")
        changes["budget"] = budget
    if not changes:
        return spec
    new = dataclasses.replace(spec, **changes)
    object.__setattr__(new, "identity", spec.identity)
    return new


def _baselines(spec: OptimizeSpec, evaluator: _Evaluator) -> list[dict[str, Any]]:
    if not spec.baselines:
        return []
    outcomes = evaluator.outcomes([v for _, v in spec.baselines])
    out = []
    for (label, values), outcome in zip(spec.baselines, outcomes, strict=True):
        row = _make_row(spec, values, spec.design_key(values), outcome)
        out.append({"label": label, **row})
    return out


def _front(spec: OptimizeSpec, df: pd.DataFrame) -> pd.DataFrame:
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

    ok = df[df["feasible"] & ~df["cached"]]
    if ok.empty:
        return ok
    F = np.column_stack([(-1 if o.sense == "max" else 1) * ok[f"obj_{o.name}"].to_numpy(float)
                         for o in spec.objectives])  # fmt: skip
    idx = NonDominatedSorting().do(F, only_non_dominated_front=True)
    front = ok.iloc[np.sort(idx)]
    first = spec.objectives[0]
    return front.sort_values(f"obj_{first.name}", ascending=first.sense == "min", kind="stable")


def _best(spec: OptimizeSpec, df: pd.DataFrame, front: pd.DataFrame | None) -> tuple[dict[str, Any], bool]:
    ok = df[df["feasible"]]
    if ok.empty:
        return df.sort_values(["violation", "eval"], kind="stable").iloc[0].to_dict(), False
    if front is not None and not front.empty:
        return front.iloc[0].to_dict(), True
    o = spec.objectives[0]
    col = f"obj_{o.name}"
    order = ok.sort_values([col, "eval"], ascending=[o.sense == "min", True], kind="stable")
    return order.iloc[0].to_dict(), True


def _finish(spec, root, evaluator, baselines, seconds, plots) -> OptimizeResult:
    from ..hands.hand import Hand
    from ..hands.handfile import dump_hand

    df = _frame(spec, evaluator.rows)
    if df.empty:
        raise OptimizeError("the optimizer asked for no design (budget 0?)")
    front = _front(spec, df) if len(spec.objectives) == 2 else None
    best, feasible = _best(spec, df, front)
    point = {k: float(best[k]) for k in spec.names}
    values = spec.values(point, spec.cases[0])
    hand, params = spec.build(values)
    conv = spec.options
    # Kr, Tr, k2, mu are the file's [manipulation]: the conventions remain to be given, but not
    # --limits where every finger carries its own (the option would replace them).
    own_limits = isinstance(hand, Hand) and all(f.limits is not None for f in hand.fingers)
    manip = ("" if own_limits else f"--limits {conv['limits']} ") + (
        f"--theta1-mode {conv['theta1_mode']} --contact-angle {conv['contact_angle']!r}"
    )
    if spec.kp is not None:  # a held optimization: its count is --stability's at this kp
        manip += f" --stability --kp {spec.kp:g}"
    text = dump_hand(
        hand,
        name=f"{spec.name}-best",
        description=f"best design of optimization {spec.name} (seed {spec.seed}, {len(df):,} evaluations)",
        source=f"handsynth {__version__} optimize",
        comments=(
            f"handsynth workspace --hand best.toml --grid {spec.grid} {manip}",
            *(
                (
                    f"handsynth reach --hand best.toml --grid {spec.grid} --method lattice --check 0 --kp {spec.kp:g}"
                    + (
                        ""
                        if spec.dexterous is None
                        else f" --dexterous tilt={spec.dexterous[0]:g},spin={spec.dexterous[1]:g}"
                    ),
                )
                if spec.needs_reach
                else ()
            ),
            "variables: " + ", ".join(f"{k} = {point[k]:.6g}" for k in spec.names),
        ),  # fmt: skip
        params=params,
        actuation=spec.hand_actuation,
        units=spec.hand_units,
    )
    write_text_atomic(root / "best.toml", text)
    if front is not None:
        with atomic_path(root / "front.parquet") as tmp:
            front.to_parquet(tmp, index=False)
    result = OptimizeResult(spec=spec, history=df, best=best, feasible=feasible, front=front, baselines=baselines,
                            evaluated=evaluator.evaluated, seconds=seconds, message="", out=root)  # fmt: skip
    result.message = summary_line(result)
    if plots:
        (pareto_plot if front is not None else convergence_plot)(result, root)
    summary = {
        "name": spec.name, "seed": spec.seed, "method": spec.method, "budget": spec.budget,
        "evaluations": len(df), "engine_evaluations": int((df["evaluated"] & ~df["cached"]).sum()),
        "evaluated_this_session": evaluator.evaluated, "seconds": seconds, "feasible": feasible,
        "best": _plain(best), "baselines": [_plain(b) for b in baselines], "message": result.message,
        "front_size": None if front is None else len(front), "version": __version__,
    }  # fmt: skip
    write_text_atomic(root / "summary.json", json.dumps(summary, indent=1) + "\n")
    return result


def _plain(row: dict[str, Any]) -> dict[str, Any]:
    out = {}
    for k, v in row.items():
        if isinstance(v, np.generic):
            v = v.item()
        if isinstance(v, float) and not np.isfinite(v):
            v = None
        if v is pd.NA:
            v = None
        out[k] = v
    return out
