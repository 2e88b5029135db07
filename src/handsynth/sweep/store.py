"""The results store of a sweep: one folder, one Parquet table.

Layout of ``DIR``::

    .handsynth.lock      held while a run writes here (PID and host; stale ones are taken over)
    spec.json            the resolved spec the results belong to
    parts/KEY.parquet    the rows of one unit of work, written atomically when it finishes
    parts/unreadable/    parts that could not be read, moved aside (they are recomputed)
    results.parquet      every finished unit's rows in one table (rewritten at the end)

A unit's part appears whole or not at all (written to a temporary name, then renamed), so
an interrupted sweep loses at most the units in flight, and running it again skips every
unit whose part exists and reads back. Parts are named by a hash of everything that
determines their rows (:meth:`~handsynth.sweep.spec.SweepSpec.units`), so a changed spec
reuses only the units whose rows would be the same.

Every Parquet file has an explicit schema (:func:`result_schema`) and carries, under the
metadata key ``handsynth``, the resolved spec, the grids' descriptions, the units of every
column and the package version.

The column ``or`` (object diameter) is a Python keyword, so :meth:`pandas.DataFrame.query`
needs it in backticks: ``df.query("`or` == 0.3")``; ``df[df["or"] == 0.3]`` works as well.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pandas as pd

from .._version import __version__
from ..design import ParameterError
from ..io import atomic_path, check_output_dir
from .spec import GEOMETRY_KEYS, MANIPULATION_KEYS, SpecError, SweepSpec, Unit

__all__ = ["Store", "StoreError", "result_schema", "COLUMN_UNITS", "METADATA_KEY"]

METADATA_KEY = b"handsynth"
LOCK_NAME = ".handsynth.lock"

COLUMN_UNITS: dict[str, str] = {
    **{k: "finger lengths" for k in ("pr", "l", "or")},
    "alpha": "rad",
    "beta": "rad",
    "kr": "1 (k3/k2)",
    "tr": "1 (r3/r2)",
    "k2": "torque per rad",
    "mu": "1",
    "contact_angle": "rad",
    **{k: "poses" for k in ("kinematic", "fully_actuated", "under_actuated")},
    "under_share": "1 (under_actuated / fully_actuated)",
    **{f"{w}_centroid_{x}": "finger lengths" for w in ("fa", "ua") for x in ("x", "z")},
    "torque_median": "torque (k2 x rad)",
    "torque_max": "torque (k2 x rad)",
    "stable": "poses",
    "held": "poses",
    **{k: "k2" for k in ("kp_star_median", "kp_for_50", "kp_for_90", "moment_margin_median")},
    "force_margin_median": "k2 / finger length",
    "seconds": "s (per parameter set)",
}
"""The unit of every numeric column."""


class StoreError(ParameterError):
    """The result folder cannot be used as asked: the message says why, in one line."""


def _say(message: str) -> None:
    print(f"handsynth: {message}", file=sys.stderr, flush=True)


def result_schema(spec: SweepSpec):
    """The Arrow schema of a sweep's rows: parameters, grid and conventions, counts, then the
    outputs in the order the spec lists them, then bookkeeping.

    Returns
    -------
    pyarrow.Schema
        With the ``handsynth`` metadata (spec, grids, units, version).
    """
    import pyarrow as pa

    from ..grid import get_grid

    fields = [pa.field(k, pa.float64()) for k in (*GEOMETRY_KEYS, *MANIPULATION_KEYS)]
    fields += [pa.field("grid", pa.string()), pa.field("limits", pa.string()), pa.field("theta1_mode", pa.string())]
    if spec.has_objects:  # the object each row's design holds (issue 40)
        fields += [pa.field("object", pa.string())]
    fields += [pa.field("contact_angle", pa.float64())]
    fields += [pa.field(k, pa.int64()) for k in ("kinematic", "fully_actuated", "under_actuated")]
    fields += [pa.field("under_share", pa.float64())]
    for out in spec.outputs:
        if out == "centroid":
            fields += [pa.field(f"{w}_centroid_{x}", pa.float64()) for w in ("fa", "ua") for x in ("x", "z")]
        elif out == "torque":
            fields += [pa.field("torque_median", pa.float64()), pa.field("torque_max", pa.float64())]
        elif out == "stability":
            fields += [pa.field("stable", pa.int64())]
            fields += [pa.field(k, pa.float64()) for k in ("kp_star_median", "kp_for_50", "kp_for_90")]
            if spec.kp is not None:
                fields += [pa.field("held", pa.int64()), pa.field("force_margin_median", pa.float64()),
                           pa.field("moment_margin_median", pa.float64())]  # fmt: skip
    fields += [pa.field("seconds", pa.float64())]
    fields += [pa.field(k, pa.string()) for k in ("engine", "version", "unit")]
    meta = {
        "spec": spec.to_dict(),
        "grids": {g: get_grid(g).describe() for g in spec.grids()},
        "units": {f.name: COLUMN_UNITS[f.name] for f in fields if f.name in COLUMN_UNITS},
        "version": __version__,
    }
    return pa.schema(fields, metadata={METADATA_KEY: json.dumps(meta, sort_keys=True).encode()})


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # somebody else's live process
        return True
    return True


class Store:
    """The result folder of one sweep."""

    def __init__(self, out: str | Path):
        if not isinstance(out, str | os.PathLike) or not str(out).strip():
            raise StoreError(f"--out = {out!r} is empty or not a path; give a folder")
        self.root = Path(out)
        self.parts = self.root / "parts"
        self.spec_path = self.root / "spec.json"
        self.table_path = self.root / "results.parquet"
        self.lock_path = self.root / LOCK_NAME

    # -- exclusive use -----------------------------------------------------------------
    @contextlib.contextmanager
    def lock(self) -> Iterator[None]:
        """Hold the folder for one run: a second run on it is refused with one line.

        The lock file is created exclusively (``link`` of a complete temporary file, so it
        is never seen half-written) and removed on exit; a lock left by a process that no
        longer runs on this host is stale and taken over.
        """
        check_output_dir(self.root, "--out")
        info = {"pid": os.getpid(), "host": socket.gethostname(), "started": time.time()}
        for _attempt in range(2):
            fd, tmp = tempfile.mkstemp(prefix=".handsynth.lock.", dir=self.root)
            try:
                with os.fdopen(fd, "w") as f:
                    f.write(json.dumps(info))
                os.link(tmp, self.lock_path)  # exclusive: fails if the lock exists
                taken = True
            except FileExistsError:
                taken = False
            finally:
                os.unlink(tmp)
            if taken:
                break
            holder = self._lock_holder()
            if holder is not None and holder.get("host") == info["host"] and not _pid_alive(int(holder["pid"])):
                _say(f"{self.lock_path} was left by process {holder['pid']}, which no longer runs: taking it over")
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(self.lock_path)
                continue
            who = f"process {holder['pid']} on {holder['host']}" if holder else "another run"
            raise StoreError(
                f"{self.root} is in use by {who} (lock {self.lock_path}); wait for it to finish or use another --out"
            )
        else:  # pragma: no cover - a third run took it between our two attempts
            raise StoreError(f"{self.root} is in use by another run (lock {self.lock_path})")
        try:
            yield
        finally:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.lock_path)

    def _lock_holder(self) -> dict[str, Any] | None:
        try:
            data = json.loads(self.lock_path.read_text())
            return {"pid": int(data["pid"]), "host": str(data["host"])}
        except (OSError, ValueError, KeyError, TypeError):
            return None

    # -- the spec ----------------------------------------------------------------------
    def stored_spec(self) -> dict[str, Any] | None:
        """The spec the folder's results belong to, or None; :class:`StoreError` if unreadable."""
        if not self.spec_path.exists():
            return None
        if (self.root / "history.parquet").exists():
            raise StoreError(f"{self.root} holds an optimization (history.parquet), not a sweep; its plots are "
                             "in that folder, and handsynth explore --results opens its table")  # fmt: skip
        try:
            data = json.loads(self.spec_path.read_text(encoding="utf-8"))
            SweepSpec.from_dict(data)
        except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError, AttributeError) as exc:
            raise StoreError(f"{self.spec_path} is not a readable sweep spec ({type(exc).__name__})") from None
        return data

    def claim(self, spec: SweepSpec, *, force: bool = False) -> None:
        """Make ``spec`` the folder's spec; refuse a different one unless ``force``."""
        new = spec.to_dict()
        if (self.root / "history.parquet").exists():  # never adopted, --force or not: its spec.json guards it
            raise StoreError(f"{self.root} holds an optimization (history.parquet); give the sweep another --out")
        try:
            old = self.stored_spec()
        except StoreError as exc:
            if not force:
                raise StoreError(f"{exc}; use another --out, or --force to rewrite its spec.json") from None
            old = None
        if old is not None and old != new and not force:
            key = _first_difference(old, new)
            raise SpecError(
                f"{self.root} holds results of a different spec (first difference: {key}); "
                "use another --out, or --force to adopt the new spec (finished units it shares are kept)"
            )
        self.parts.mkdir(parents=True, exist_ok=True)
        if old != new:
            with atomic_path(self.spec_path) as tmp:
                tmp.write_text(json.dumps(new, indent=2, sort_keys=True) + "\n", encoding="utf-8")

    # -- parts -------------------------------------------------------------------------
    def _part(self, key: str) -> Path:
        return self.parts / f"{key}.parquet"

    def done(self) -> set[str]:
        """Keys of the units whose part is written (not checked: see :meth:`verify`)."""
        if not self.parts.exists():
            return set()
        return {p.stem for p in self.parts.glob("*.parquet") if not p.name.startswith(".")}

    def verify(self, spec: SweepSpec, units: list[Unit], report: Callable[[str], None] = _say) -> list[str]:
        """Check every written part of ``units`` reads back with the expected schema and rows.

        A part that does not (truncated, empty, garbage, another schema) is reported and
        moved to ``parts/unreadable/``, so that the unit counts as not done and is
        recomputed. Returns the keys moved aside.
        """
        import pyarrow.parquet as pq

        names = result_schema(spec).names
        done = self.done()
        bad = []
        for u in units:
            if u.key not in done:
                continue
            path = self._part(u.key)
            try:
                meta = pq.read_metadata(path)
                ok = meta.schema.to_arrow_schema().names == names and meta.num_rows == len(u.manipulation)
                why = "" if ok else "it does not hold this unit's rows and columns"
            except Exception as exc:  # noqa: BLE001 - whatever pyarrow raises, the part is unusable
                ok, why = False, f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}".rstrip(": ")
            if not ok:
                self._set_aside(u.key, why, report)
                bad.append(u.key)
        return bad

    def _set_aside(self, key: str, why: str, report: Callable[[str], None]) -> None:
        path = self._part(key)
        aside = self.parts / "unreadable" / f"{key}.{int(time.time() * 1e3)}.parquet"
        aside.parent.mkdir(exist_ok=True)
        os.replace(path, aside)
        report(f"part {path.name} is unreadable ({why}); moved to {aside} and it will be recomputed")

    def write_part(self, spec: SweepSpec, key: str, rows: list[dict[str, Any]]) -> None:
        """Write one unit's rows atomically, with the spec's schema."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        schema = result_schema(spec)
        table = pa.Table.from_pylist(rows, schema=schema)
        with atomic_path(self._part(key)) as tmp:
            pq.write_table(table, tmp)

    def table(self, spec: SweepSpec, keys: list[str]) -> pd.DataFrame:
        """The rows of the given units that are finished, in the order of ``keys``."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        schema = result_schema(spec)
        done = self.done()
        tables = []
        for k in keys:
            if k not in done:
                continue
            try:
                tables.append(pq.read_table(self._part(k), schema=schema))
            except Exception as exc:  # noqa: BLE001 - a footer that reads but a body that does not
                self._set_aside(k, f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}", _say)
        table = pa.concat_tables(tables) if tables else schema.empty_table()
        return table.to_pandas()

    def consolidate(self, spec: SweepSpec, keys: list[str]) -> pd.DataFrame:
        """Write ``results.parquet`` (atomically) from the finished parts; return it."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        df = self.table(spec, keys)
        table = pa.Table.from_pandas(df, schema=result_schema(spec), preserve_index=False)
        with atomic_path(self.table_path) as tmp:
            pq.write_table(table, tmp)
        return df


def _first_difference(old: Any, new: Any, where: str = "") -> str:
    if isinstance(old, dict) and isinstance(new, dict):
        for k in sorted(set(old) | set(new)):
            if old.get(k) != new.get(k):
                return _first_difference(old.get(k), new.get(k), f"{where}.{k}" if where else k)
    return f"{where}: {old!r} -> {new!r}"
