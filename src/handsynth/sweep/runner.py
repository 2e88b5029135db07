"""Running a sweep on Dask: a local cluster by default, any Dask cluster by address.

The unit of work is one geometry with all its manipulation parameters
(:class:`~handsynth.sweep.spec.Unit`); a task is one unit, or, when each task has several
engine threads (``--workers 1`` on a multi-core machine), a batch of units evaluated as one
population (:func:`batches`). Workers compute and return rows; the client alone writes
them, one part per unit, as each task finishes. A worker that dies loses only its tasks in
flight, which the scheduler runs again elsewhere; each finished unit is written once,
whichever worker finished it.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import pandas as pd

from .._version import __version__
from ..design import ParameterError
from .cluster import SCHEDULER_TIMEOUT, cluster, connect, n_workers
from .spec import SweepSpec, Unit, load_spec, parse_spec
from .store import Store

__all__ = ["run", "load", "evaluate_unit", "evaluate_units", "batches", "n_workers", "cluster", "connect"]


T = TypeVar("T")


def evaluate_unit(unit: Unit, spec: dict[str, Any], threads: int | None = None) -> list[dict[str, Any]]:
    """Evaluate one unit of work; returns one row per manipulation parameter set.

    Runs on a Dask worker. ``threads`` caps the fast engine's threads in this process
    (``None`` leaves Numba's default).
    """
    return evaluate_units([unit], spec, threads)[0]


def evaluate_units(units: list[Unit], spec: dict[str, Any], threads: int | None = None) -> list[list[dict[str, Any]]]:
    """Evaluate a batch of units; returns, for each unit, one row per manipulation parameter set.

    Runs on a Dask worker. With the fast engine the batch is one population
    (:func:`handsynth.engines.evaluate_population`, ``threads`` threads, default one a core):
    the units run side by side, one thread each, so that one unit's serial parts overlap
    another's kernels; with one thread or one unit, one after another on ``threads`` engine
    threads (``None``: Numba's default). The reference engine runs them one after another.
    """
    from ..design import HandDesign, ManipulationParams
    from ..engines import evaluate, evaluate_population
    from ..grid import get_grid

    fast = spec["engine"] == "fast"
    if threads is not None and fast:
        import numba

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    resolved = SweepSpec.from_dict(spec)
    options = resolved.model_options()
    designs, params = [], []
    for unit in units:
        g = unit.geometry
        design = HandDesign(Pr=g["pr"], l=g["l"], Or=g["or"], alpha=g["alpha"], beta=g["beta"])
        if unit.object:  # the design's fingers holding the unit's object (issue 40)
            from ..hands.hand import Hand

            design = Hand.from_design(design).with_object(resolved.shape(unit.object))
        designs.append(design)
        params.append([ManipulationParams(Kr=m["kr"], Tr=m["tr"], k2=m["k2"], mu=m["mu"]) for m in unit.manipulation])
    results: list[list[Any]] = [[] for _ in units]
    by_grid: dict[str, list[int]] = {}
    for k, unit in enumerate(units):
        by_grid.setdefault(unit.grid, []).append(k)
    for name, members in by_grid.items():
        grid = get_grid(name)
        if fast:  # one after another itself for one unit or one thread
            outs = evaluate_population(
                [designs[k] for k in members], [params[k] for k in members], grid, options, threads=threads
            )
        else:
            outs = [evaluate(designs[k], params[k], grid, options, engine="numpy", detail=False) for k in members]
        for k, out in zip(members, outs, strict=True):
            results[k] = out
    objects = resolved.has_objects  # the rows' object column
    return [_rows(unit, spec, res, objects) for unit, res in zip(units, results, strict=True)]


def _rows(unit: Unit, spec: dict[str, Any], results: list[Any], objects: bool = False) -> list[dict[str, Any]]:
    """The store's rows of one unit, from its ``WorkspaceResult`` per set (``seconds``: the
    unit's evaluation time shared by its sets); ``objects``: the spec names objects, and each row
    its unit's."""
    g, opt, outputs = unit.geometry, spec["options"], spec["outputs"]
    rows = []
    for m, res in zip(unit.manipulation, results, strict=True):
        seconds = res.seconds / len(results)
        row: dict[str, Any] = {**g, **m, "grid": unit.grid, **opt}
        if objects:
            row["object"] = unit.object
        row.update(res.counts())
        row["under_share"] = res.under_share
        if "centroid" in outputs:
            fa, ua = res.centroid("fully_actuated"), res.centroid("under_actuated")
            row.update(fa_centroid_x=fa[0], fa_centroid_z=fa[2], ua_centroid_x=ua[0], ua_centroid_z=ua[2])
        if "torque" in outputs:
            s = res.summary()
            row.update(torque_median=s["torque_median"], torque_max=s["torque_max"])
        if "stability" in outputs:
            row.update(_holding(res, spec.get("kp")))
        row.update(seconds=seconds, engine=res.engine, version=__version__, unit=unit.key)
        rows.append(row)
    return rows


def _holding(res: Any, kp: float | None) -> dict[str, Any]:
    """The ``stability`` output's columns of one workspace (docs/model.md "Stability";
    :func:`handsynth.model.stability.summarize`): NaN medians on an empty workspace."""
    from ..model.stability import summarize

    s = summarize(res.stability(kp), kps=())
    out = {k: s[k] for k in ("stable", "kp_star_median", "kp_for_50", "kp_for_90")}
    if kp is not None:
        out.update(held=s["held"], force_margin_median=s["force_margin_median"],
                   moment_margin_median=s["moment_margin_median"])  # fmt: skip
    return out


def run(
    spec: SweepSpec | str | Path,
    out: str | Path,
    client: Any = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    force: bool = False,
    progress: Callable[[int, int], None] | None = None,
    scheduler_timeout: float = SCHEDULER_TIMEOUT,
) -> pd.DataFrame:
    """Run (or resume) a sweep; returns its results table.

    Parameters
    ----------
    spec : SweepSpec or dict or str or Path
        The spec, a parsed TOML table, a TOML spec file, or the name of a shipped spec
        (``paper-stiffness``).
    out : str or Path
        Folder of the results store (created). Held by a lock for the run: a second run
        on the same folder is refused.
    client : dask.distributed.Client, optional
        Use this cluster.
    workers : int, optional
        Worker processes of the local cluster (default: one a core).
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); connected before
        anything is written, within ``scheduler_timeout`` seconds.
    force : bool
        Adopt ``spec`` even if ``out`` holds another spec's results.
    progress : callable(done, total), optional
        Units done (skipped ones included).

    Returns
    -------
    pandas.DataFrame
        One row per evaluated parameter combination (columns: :func:`~handsynth.sweep.store.result_schema`).
    """
    if isinstance(spec, dict):
        spec = parse_spec(spec)
    elif isinstance(spec, str | os.PathLike):
        spec = load_spec(spec)
    elif not isinstance(spec, SweepSpec):
        raise ParameterError(
            f"spec = {spec!r:.60} is not a SweepSpec, a parsed TOML table or a spec file (got {type(spec).__name__})"
        )
    owned: list[Any] = []
    if client is None and scheduler is not None:
        client = connect(scheduler, scheduler_timeout)  # before anything is written
        owned.append(client)
    try:
        store = Store(out)
        with store.lock():
            store.claim(spec, force=force)
            units = spec.units()
            keys = [u.key for u in units]
            store.verify(spec, units)
            done = store.done()
            todo = [u for u in units if u.key not in done]
            if progress is not None:
                progress(len(units) - len(todo), len(units))
            if todo:
                _compute(spec, store, todo, len(units), client, workers, progress)
            return store.consolidate(spec, keys)
    finally:
        for thing in owned:
            thing.close()


def _compute(
    spec: SweepSpec,
    store: Store,
    todo: list[Unit],
    total: int,
    client: Any,
    workers: int | None,
    progress: Callable[[int, int], None] | None,
) -> None:
    from dask.distributed import as_completed

    with cluster(client, workers, spec.engine) as (client, threads):
        spec_dict = spec.to_dict()
        # Task keys are new each run: a resumed run must not meet the cancelled tasks of the last.
        token = uuid.uuid4().hex[:8]
        futures = [
            client.submit(evaluate_units, b, spec_dict, threads, key=f"handsynth-units-{b[0].key}-{token}", pure=False)
            for b in batches(todo, n_workers(client), threads)
        ]
        n_done = total - len(todo)
        try:
            for fut in as_completed(futures, loop=client.loop):  # this client's, not a default one
                for rows in fut.result():
                    store.write_part(spec, rows[0]["unit"], rows)
                    n_done += 1
                    if progress is not None:
                        progress(n_done, total)
        finally:
            for f in futures:
                f.cancel()


BATCHES_PER_WORKER = 4
"""Batches a worker gets, at least, when units are batched (the last ones balance the load)."""
MAX_BATCH = 8
"""Units a batch holds at most, per engine thread."""


def batches(units: list[T], workers: int, threads: int | None) -> list[list[T]]:
    """The tasks of a sweep (units) or of an optimizer's generation (designs): lists of
    consecutive items.

    One item a task when each task has one engine thread (``threads`` None or 1: the
    parallelism is across worker processes); else populations of ``threads`` to
    ``MAX_BATCH * threads`` items, so that every worker still gets ``BATCHES_PER_WORKER``
    of them. Fewer items a task means less lost to a dead worker and a finer progress bar.
    """
    if threads is None or threads <= 1:
        size = 1
    else:
        size = -(-len(units) // (BATCHES_PER_WORKER * max(1, workers)))
        size = max(threads, min(size, MAX_BATCH * threads))
    return [units[i : i + size] for i in range(0, len(units), size)]


def load(out: str | Path) -> pd.DataFrame:
    """The results of the sweep in ``out`` (finished units only).

    A part that does not read back is reported and moved aside (the next run of the
    sweep recomputes it); its rows are missing from the table.
    """
    store = Store(out)
    stored = store.stored_spec()
    if stored is None:
        raise FileNotFoundError(f"{out} holds no sweep (no spec.json)")
    spec = SweepSpec.from_dict(stored)
    units = spec.units()
    store.verify(spec, units)
    return store.table(spec, [u.key for u in units])
