"""The results browser: a sweep or optimization folder under the roots given on the command
line as a table paged, sorted and filtered on the server; a click on a row loads its design."""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

from ...design import ParameterError
from ...expr import parse_number
from ...grid import NAMED_GRIDS
from .common import PAGE_SIZE, PARAMETERS, TEXT_ONLY, Server, check_client, guarded, show


class ResultsRoots:
    """The folders the results browser may open: those under the roots given to
    ``handsynth explore --results DIR ...`` (symlinks resolved), and nothing else.

    A folder is typed as a path under a root, relative to one or absolute; ``..``, a path
    out of every root (through a symlink too), a missing folder and a folder without
    results all get the same one-line message, so a client learns nothing of the rest of
    the server's disk.
    """

    def __init__(self, roots: tuple[str | Path, ...] = ()):
        self.roots = tuple(Path(os.path.realpath(Path(r).expanduser())) for r in roots)

    def refuse(self, text: object) -> ParameterError:
        if not self.roots:
            return ParameterError("the results browser is off: start the explorer with --results DIR to browse DIR")
        return ParameterError(
            f"results folder = {str(text)[:200]!r} is not a sweep or optimize folder under the explorer's --results "
            "folders (a path relative to one of them, or absolute; no '..')"
        )

    def resolve(self, text: object) -> Path:
        """The real path of the folder ``text`` names, or :class:`ParameterError`."""
        if not isinstance(text, str) or not text.strip() or "\0" in text or len(text) > 4096:
            raise self.refuse(text)
        given = Path(text.strip())
        if ".." in given.parts or text.strip().startswith("~"):
            raise self.refuse(text)
        candidates = [given] if given.is_absolute() else [r / given for r in self.roots]
        for c in candidates:
            real = Path(os.path.realpath(c))
            if any(real == r or real.is_relative_to(r) for r in self.roots) and real.is_dir():
                return real
        raise self.refuse(text)


def _load_results(folder: str, roots: ResultsRoots) -> tuple[Any, dict[str, float]]:
    """A sweep's ``results.parquet`` or an optimization's ``history.parquet`` and its fixed
    values, from a folder under ``roots``."""
    import json

    import pandas as pd

    p = roots.resolve(folder)
    for name in ("results.parquet", "history.parquet"):
        f = p / name
        if f.is_file() and not f.is_symlink():
            df = pd.read_parquet(f)
            fixed: dict[str, float] = {}
            spec = p / "spec.json"
            if name == "history.parquet" and spec.is_file():
                stored = json.loads(spec.read_text())
                fixed = {**stored.get("fixed", {}), "grid": stored.get("grid")}
            return df, fixed
    raise roots.refuse(folder)


_FILTER_PART = re.compile(
    r"^\{(?P<col>[^{}]+)\}\s+(?P<op>[si]?(?:>=|<=|!=|>|<|=|eq|ne|lt|le|gt|ge|contains|datestartswith))\s+(?P<value>.+)$"
)
_COMPARE = {">=": "ge", "<=": "le", "!=": "ne", ">": "gt", "<": "lt", "=": "eq"}


def table_page(df: Any, page: Any, size: Any, sort_by: Any, filter_query: Any) -> tuple[list[dict], int]:
    """One page of the results table, filtered and sorted on the server: ``(rows, pages)``.

    ``filter_query`` is the DataTable's (``{pr} > 1.2 && {l} = 0.5``, ``{engine} contains
    fa``); ``sort_by`` its list of ``{"column_id", "direction"}``. Anything malformed is a
    :class:`ParameterError` naming it.
    """
    import pandas as pd

    if isinstance(filter_query, str) and filter_query.strip():
        for part in filter_query.split(" && "):
            m = _FILTER_PART.match(part.strip())
            if m is None or m["col"] not in df.columns:
                raise ParameterError(f"table filter {part.strip()[:80]!r} is not understood (e.g. > 1.2, = 0.5)")
            op = m["op"][1:] if m["op"][0] in "si" else m["op"]  # s> / i>: case-(in)sensitive forms
            op = _COMPARE.get(op, op)
            value = m["value"].strip()
            if len(value) > 1 and value[0] == value[-1] and value[0] in "'\"`":
                value = value[1:-1]
            col = df[m["col"]]
            if op in ("contains", "datestartswith"):
                df = df[col.astype(str).str.contains(value, regex=False)] if op == "contains" else df[
                    col.astype(str).str.startswith(value)]  # fmt: skip
                continue
            if col.dtype.kind in "biuf":
                try:
                    value = float(value)
                except ValueError:
                    raise ParameterError(
                        f"table filter {part.strip()[:80]!r}: {value[:40]!r} is not a number"
                    ) from None
            df = df[getattr(col, op)(value)]
    if sort_by:
        if not isinstance(sort_by, list) or not all(isinstance(s, dict) and s.get("column_id") in df.columns
                                                    for s in sort_by):  # fmt: skip
            raise ParameterError("table sort: not a list of the table's columns")
        columns = [s["column_id"] for s in sort_by]
        df = df.sort_values(columns, ascending=[s.get("direction") != "desc" for s in sort_by], kind="stable")
    size = size if isinstance(size, int) and 1 <= size <= 100 else PAGE_SIZE
    pages = max(1, -(-len(df) // size))
    page = page if isinstance(page, int) and 0 <= page < pages else 0
    part = df.iloc[page * size : (page + 1) * size]
    rows = part.astype(object).where(pd.notna(part), None).to_dict("records")
    return rows, pages


def register(app: Any, srv: Server) -> None:
    """The results browser's callbacks: open a folder, page the table, load a row."""
    import dash
    from dash import Input, Output, State

    tables, roots = srv.tables, srv.roots

    @app.callback(Output("table-key", "data"), Output("table", "columns"), Output("table-fixed", "data"),
                  Output("table", "page_current"), Output("folder-message", "children"), Input("open", "n_clicks"),
                  State("folder", "value"), State("client", "data"), prevent_initial_call=True)  # fmt: skip
    @guarded(5, 4, "opening results")
    def open_folder(_, folder, client):
        check_client(client)
        try:
            df, fixed = _load_results(folder, roots)
        except ParameterError:
            raise
        except Exception as exc:  # noqa: BLE001 - an unreadable file is a message
            raise ParameterError(f"cannot read the results in {str(folder)[:200]!r}: {type(exc).__name__}") from None
        keep = [c for c in df.columns if df[c].dtype.kind in "biufO" and c not in ("session", "key", "unit")]
        df = df[keep].reset_index(drop=True)
        cols = [{"name": c, "id": c, "type": "numeric" if df[c].dtype.kind in "biuf" else "text"} for c in keep]
        return tables.put(df, client), cols, fixed, 0, f"{len(df):,} rows"

    @app.callback(Output("table", "data"), Output("table", "page_count"),
                  Output("folder-message", "children", allow_duplicate=True), Input("table-key", "data"),
                  Input("table", "page_current"), Input("table", "page_size"), Input("table", "sort_by"),
                  Input("table", "filter_query"), State("client", "data"), prevent_initial_call=True)  # fmt: skip
    @guarded(3, 2, "the results table")
    def page(key, current, size, sort_by, filter_query, client):
        df = tables.get(key, client)
        if df is None:
            raise ParameterError("the results table is no longer held by the server: open the folder again")
        rows, pages = table_page(df, current, size, sort_by, filter_query)
        return rows, pages, dash.no_update

    @app.callback(*[Output(f"in-{k}", "value", allow_duplicate=True) for k in PARAMETERS],
                  Output("grid", "value"), Output("folder-message", "children", allow_duplicate=True),
                  Output("general-key", "data", allow_duplicate=True),
                  Output("hand-note", "children", allow_duplicate=True),
                  Input("table", "active_cell"), State("table", "derived_viewport_data"), State("table-fixed", "data"),
                  prevent_initial_call=True)  # fmt: skip
    @guarded(len(PARAMETERS) + 4, len(PARAMETERS) + 1, "loading a row")
    def load_row(cell, rows, fixed):
        keep = [dash.no_update] * len(PARAMETERS)
        unchanged = (dash.no_update, dash.no_update)  # the hand chosen before: kept where no row loads
        if not cell or not rows:
            return (*keep, dash.no_update, dash.no_update, *unchanged)
        k = cell.get("row") if isinstance(cell, dict) else None
        if not isinstance(rows, list) or isinstance(k, bool) or not isinstance(k, int) or not 0 <= k < len(rows):
            raise ParameterError(f"row {str(k)[:20]} is not a row of this page of the table")
        row = rows[k]
        if not isinstance(row, dict) or not isinstance(fixed or {}, dict):
            raise ParameterError(f"row {k + 1} of the table cannot be read")
        r = {**(fixed or {}), **row}
        if any(str(c).startswith("finger") for c in r):
            return (*keep, dash.no_update, "a general hand's design loads through its best.toml (upload it above)",
                    *unchanged)  # fmt: skip
        values = []
        for p in PARAMETERS:
            v = r.get(p)
            if v is None:
                values.append(dash.no_update)
                continue
            if p in TEXT_ONLY:  # the object's text (an optimize run's [fixed] object)
                values.append(str(v)[:400])
                continue
            try:
                values.append(show(parse_number(v)))
            except (ValueError, TypeError):
                raise ParameterError(f"row {k + 1}: {p} = {str(v)[:40]!r} is not a number") from None
        grid_value = r["grid"] if isinstance(r.get("grid"), str) and r["grid"] in NAMED_GRIDS else dash.no_update
        # The row is a shorthand design: the hand file chosen before (its general hand, limits,
        # actuation) no longer applies, and neither does its note.
        return (*values, grid_value, f"loaded row {k + 1} (on its grid, {r.get('grid') or 'unknown'})", None, "")
