"""Running a sweep on Dask: a local cluster by default, any Dask cluster by address.

The unit of work is one geometry with all its manipulation parameters
(:class:`~handsynth.sweep.spec.Unit`). Workers compute and return rows; the client alone
writes them, one part per unit, as each unit finishes. A worker that dies loses only its
units in flight, which the scheduler runs again elsewhere; each finished unit is written
once, whichever worker finished it.
"""

from __future__ import annotations

import os
import time
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

from .. import __version__
from .spec import SweepSpec, Unit, load_spec
from .store import Store

__all__ = ["run", "load", "evaluate_unit"]


def evaluate_unit(unit: Unit, spec: dict[str, Any], threads: int | None = None) -> list[dict[str, Any]]:
    """Evaluate one unit of work; returns one row per manipulation parameter set.

    Runs on a Dask worker. ``threads`` caps the fast engine's threads in this process
    (``None`` leaves Numba's default).
    """
    from ..design import HandDesign, JointLimits, ManipulationParams, ModelOptions
    from ..engines import evaluate
    from ..grid import get_grid

    if threads is not None and spec["engine"] == "fast":
        import numba

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    g = unit.geometry
    design = HandDesign(Pr=g["pr"], l=g["l"], Or=g["or"], alpha=g["alpha"], beta=g["beta"])
    params = [ManipulationParams(Kr=m["kr"], Tr=m["tr"], k2=m["k2"], mu=m["mu"]) for m in unit.manipulation]
    opt = spec["options"]
    options = ModelOptions(
        limits=JointLimits.preset(opt["limits"]), theta1_mode=opt["theta1_mode"], contact_angle=opt["contact_angle"]
    )
    t0 = time.perf_counter()
    results = evaluate(design, params, get_grid(unit.grid), options, engine=spec["engine"], detail=False)
    seconds = (time.perf_counter() - t0) / len(results)
    outputs = spec["outputs"]
    rows = []
    for m, res in zip(unit.manipulation, results, strict=True):
        row: dict[str, Any] = {**g, **m, "grid": unit.grid, **opt}
        row.update(res.counts())
        row["under_share"] = res.under_share
        if "centroid" in outputs:
            fa, ua = res.centroid("fully_actuated"), res.centroid("under_actuated")
            row.update(fa_centroid_x=fa[0], fa_centroid_z=fa[2], ua_centroid_x=ua[0], ua_centroid_z=ua[2])
        if "torque" in outputs:
            s = res.summary()
            row.update(torque_median=s["torque_median"], torque_max=s["torque_max"])
        row.update(seconds=seconds, engine=res.engine, version=__version__, unit=unit.key)
        rows.append(row)
    return rows


def run(
    spec: SweepSpec | str | Path,
    out: str | Path,
    client: Any = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    force: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> pd.DataFrame:
    """Run (or resume) a sweep; returns its results table.

    Parameters
    ----------
    spec : SweepSpec or path of a TOML spec.
    out : folder of the results store (created).
    client : dask.distributed.Client, optional — use this cluster.
    workers : int, optional — worker processes of the local cluster (default: one a core).
    scheduler : str, optional — address of a running Dask scheduler (``tcp://host:8786``).
    force : bool — adopt ``spec`` even if ``out`` holds another spec's results.
    progress : callable(done, total), optional — units done (skipped ones included).

    Returns
    -------
    pandas.DataFrame — one row per evaluated parameter combination.
    """
    if not isinstance(spec, SweepSpec):
        spec = load_spec(spec)
    store = Store(out)
    store.claim(spec, force=force)
    units = spec.units()
    keys = [u.key for u in units]
    done = store.done()
    todo = [u for u in units if u.key not in done]
    if progress is not None:
        progress(len(units) - len(todo), len(units))
    if todo:
        _compute(spec, store, todo, len(units), client, workers, scheduler, progress)
    return store.consolidate(keys)


def _compute(
    spec: SweepSpec,
    store: Store,
    todo: list[Unit],
    total: int,
    client: Any,
    workers: int | None,
    scheduler: str | None,
    progress: Callable[[int, int], None] | None,
) -> None:
    from dask.distributed import Client, LocalCluster, as_completed

    if spec.engine == "fast":
        # Compile (or load) the kernels once here, so that workers find them in the cache
        # instead of compiling them side by side.
        from ..engines.fast_engine import warm_up

        warm_up()
    cores = os.cpu_count() or 1
    owned: list[Any] = []
    threads: int | None = None
    if client is None:
        if scheduler is not None:
            client = Client(scheduler)
        else:
            n = workers or cores
            cluster = LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address="127.0.0.1:0"
            )
            owned.append(cluster)
            client = Client(cluster)
            threads = max(1, cores // n)
        owned.insert(0, client)
    spec_dict = spec.to_dict()
    # Task keys are new each run: a resumed run must not meet the cancelled tasks of the last.
    token = uuid.uuid4().hex[:8]
    futures = [
        client.submit(evaluate_unit, u, spec_dict, threads, key=f"handsynth-unit-{u.key}-{token}", pure=False)
        for u in todo
    ]
    n_done = total - len(todo)
    try:
        for fut in as_completed(futures):
            rows = fut.result()
            store.write_part(rows[0]["unit"], rows)
            n_done += 1
            if progress is not None:
                progress(n_done, total)
    finally:
        for f in futures:
            f.cancel()
        for thing in owned:
            thing.close()


def load(out: str | Path) -> pd.DataFrame:
    """The results of the sweep in ``out`` (finished units only)."""
    store = Store(out)
    stored = store.stored_spec()
    if stored is None:
        raise FileNotFoundError(f"{out} holds no sweep (no spec.json)")
    return store.table([u.key for u in SweepSpec.from_dict(stored).units()])
