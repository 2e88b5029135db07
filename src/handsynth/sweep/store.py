"""The results store of a sweep: one folder, one Parquet table.

Layout of ``DIR``::

    spec.json            the resolved spec the results belong to
    parts/KEY.parquet    the rows of one unit of work, written atomically when it finishes
    results.parquet      every finished unit's rows in one table (rewritten at the end)

A unit's part appears whole or not at all (written to a temporary name, then renamed), so
an interrupted sweep loses at most the units in flight, and running it again skips every
unit whose part exists. Parts are named by a hash of everything that determines their
rows, so a changed spec can reuse the units it shares with the old one.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd

from ..io import atomic_path, write_text_atomic
from .spec import SpecError, SweepSpec

__all__ = ["Store"]


class Store:
    """The result folder of one sweep."""

    def __init__(self, out: str | Path):
        self.root = Path(out)
        self.parts = self.root / "parts"
        self.spec_path = self.root / "spec.json"
        self.table_path = self.root / "results.parquet"

    # -- the spec ----------------------------------------------------------------------
    def stored_spec(self) -> dict[str, Any] | None:
        if not self.spec_path.exists():
            return None
        return json.loads(self.spec_path.read_text())

    def claim(self, spec: SweepSpec, *, force: bool = False) -> None:
        """Make ``spec`` the folder's spec; refuse a different one unless ``force``."""
        new = spec.to_dict()
        old = self.stored_spec()
        if old is not None and old != new and not force:
            key = _first_difference(old, new)
            raise SpecError(
                f"{self.root} holds results of a different spec (first difference: {key}); "
                "use another --out, or --force to adopt the new spec (finished units it shares are kept)"
            )
        self.parts.mkdir(parents=True, exist_ok=True)
        if old != new:
            write_text_atomic(self.spec_path, json.dumps(new, indent=2, sort_keys=True) + "\n")

    # -- parts -------------------------------------------------------------------------
    def done(self) -> set[str]:
        """Keys of the units whose part is written."""
        if not self.parts.exists():
            return set()
        return {p.stem for p in self.parts.glob("*.parquet") if not p.name.startswith(".")}

    def write_part(self, key: str, rows: list[dict[str, Any]]) -> None:
        """Write one unit's rows atomically."""
        with atomic_path(self.parts / f"{key}.parquet") as tmp:
            pd.DataFrame(rows).to_parquet(tmp, index=False)

    def table(self, keys: list[str]) -> pd.DataFrame:
        """The rows of the given units that are finished, in the order of ``keys``."""
        done = self.done()
        frames = [pd.read_parquet(self.parts / f"{k}.parquet") for k in keys if k in done]
        if not frames:
            return pd.DataFrame()
        return pd.concat(frames, ignore_index=True)

    def consolidate(self, keys: list[str]) -> pd.DataFrame:
        """Write ``results.parquet`` (atomically) from the finished parts; return it."""
        df = self.table(keys)
        with atomic_path(self.table_path) as tmp:
            df.to_parquet(tmp, index=False)
        return df


def _first_difference(old: Any, new: Any, where: str = "") -> str:
    if isinstance(old, dict) and isinstance(new, dict):
        for k in sorted(set(old) | set(new)):
            if old.get(k) != new.get(k):
                return _first_difference(old.get(k), new.get(k), f"{where}.{k}" if where else k)
    return f"{where}: {old!r} -> {new!r}"
