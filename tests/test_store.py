"""The result store: one run at a time, keys that change with the rows, parts that must
read back, file modes, an explicit schema with metadata, specs found by name."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from handsynth import __version__
from handsynth.cli import main
from handsynth.sweep import SpecError, load, load_spec, parse_spec, run
from handsynth.sweep.store import METADATA_KEY, Store, StoreError, result_schema

TINY = {
    "sweep": {"name": "tiny", "grid": "tiny"},
    "axes": {"pr": [1.25, 1.5], "l": [0.4, 0.5], "kr": [4], "tr": [0.8, 0.9]},
}


def _spec(**sweep):
    return parse_spec({**TINY, "sweep": {**TINY["sweep"], **sweep}})


def test_a_held_folder_is_refused_and_left_untouched(client, tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    with Store(out).lock():
        with pytest.raises(StoreError, match=f"is in use by process {os.getpid()}"):
            run(_spec(), out, client=client)
    assert sorted(p.name for p in out.iterdir()) == []  # no spec.json, no parts, lock released
    run(_spec(), out, client=client)  # free again


def test_a_stale_lock_is_taken_over(client, tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)
    import socket

    (out / ".handsynth.lock").write_text(json.dumps({"pid": pid, "host": socket.gethostname()}))
    df = run(_spec(), out, client=client)
    assert len(df) == 8
    assert f"left by process {pid}, which no longer runs" in capsys.readouterr().err
    assert not (out / ".handsynth.lock").exists()


def test_two_sweeps_started_together_one_runs_the_other_is_refused(tmp_path):
    """Two different specs on one --out at the same moment: exactly one runs, the other is
    refused with one line, and spec.json matches the results' own metadata."""
    out = tmp_path / "shared"
    specs = []
    for k, trs in enumerate(([0.8, 0.9], [1.0, 1.1])):
        f = tmp_path / f"s{k}.toml"
        f.write_text(f'[sweep]\nname = "s{k}"\ngrid = "tiny"\n[axes]\npr = [1.25, 1.5]\nkr = [4]\ntr = {trs}\n')
        specs.append(f)
    cmd = [sys.executable, "-m", "handsynth", "sweep", "--out", str(out), "--workers", "1", "--top", "0"]
    procs = [subprocess.Popen([*cmd, str(s)], stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True) for s in specs]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    codes = sorted(c for c, _ in results)
    assert codes == [0, 2], results
    refused = next(err for c, err in results if c == 2)
    assert "Traceback" not in refused and len(refused.strip().splitlines()) == 1
    assert ("is in use by process" in refused) or ("holds results of a different spec" in refused)
    meta = json.loads(pq.read_schema(out / "results.parquet").metadata[METADATA_KEY])
    assert meta["spec"] == json.loads((out / "spec.json").read_text())
    assert set(load(out).tr) == set(load_spec(specs[codes.index(0) if results[0][0] == 0 else 1]).axes["tr"])


def test_unit_keys_change_with_outputs_and_version(monkeypatch):
    base = {u.key for u in _spec().units()}
    assert base.isdisjoint(u.key for u in _spec(outputs=["counts"]).units())
    import handsynth.sweep.spec as spec_module

    monkeypatch.setattr(spec_module, "__version__", "0.0.0-other")
    assert base.isdisjoint(u.key for u in _spec().units())


def test_force_after_adding_outputs_recomputes_with_the_new_columns(client, tmp_path):
    out = tmp_path / "run"
    narrow = run(_spec(outputs=["counts"]), out, client=client)
    assert "torque_max" not in narrow
    seen = []
    wide = run(_spec(outputs=["counts", "torque"]), out, client=client, force=True,
               progress=lambda d, t: seen.append(d))  # fmt: skip
    assert seen[0] == 0  # nothing reused: the old parts lack the column
    assert wide.torque_max.notna().all()
    assert list(wide.under_actuated) == list(narrow.under_actuated)


@pytest.mark.parametrize("damage", ["truncate", "empty", "garbage", "other-schema"])
def test_an_unreadable_part_is_reported_moved_aside_and_recomputed(client, tmp_path, capsys, damage):
    out = tmp_path / "run"
    spec = _spec()
    first = run(spec, out, client=client)
    part = sorted((out / "parts").glob("*.parquet"))[1]
    if damage == "truncate":
        part.write_bytes(part.read_bytes()[:100])
    elif damage == "empty":
        part.write_bytes(b"")
    elif damage == "garbage":
        part.write_bytes(os.urandom(3000))
    else:
        import pandas as pd

        pd.DataFrame({"x": [1, 2]}).to_parquet(part)
    capsys.readouterr()
    partial = load(out)
    err = capsys.readouterr().err
    assert f"part {part.name} is unreadable" in err and "it will be recomputed" in err
    assert len(partial) == len(first) - 2  # that unit's two rows are missing, nothing else
    assert len(list((out / "parts" / "unreadable").iterdir())) == 1
    seen = []
    again = run(spec, out, client=client, progress=lambda d, t: seen.append((d, t)))
    assert seen[0] == (3, 4)  # exactly the damaged unit is computed again
    assert again.drop(columns="seconds").equals(first.drop(columns="seconds"))


@pytest.mark.parametrize("umask", [0o022, 0o027])
def test_files_get_the_umask_mode(client, tmp_path, umask):
    old = os.umask(umask)
    try:
        out = tmp_path / "run"
        run(_spec(), out, client=client)
    finally:
        os.umask(old)
    want = 0o666 & ~umask
    files = [out / "results.parquet", out / "spec.json", *(out / "parts").glob("*.parquet")]
    for f in files:
        assert stat.S_IMODE(f.stat().st_mode) == want, f


def test_explicit_schema_and_metadata(client, tmp_path):
    spec = _spec(outputs=["torque", "counts", "centroid"])
    out = tmp_path / "run"
    run(spec, out, client=client)
    for f in [out / "results.parquet", *(out / "parts").glob("*.parquet")]:
        schema = pq.read_schema(f)
        names = schema.names
        assert names[:9] == ["pr", "l", "or", "alpha", "beta", "kr", "tr", "k2", "mu"]
        # outputs in the order the spec lists them: torque before centroid
        assert names.index("torque_median") < names.index("fa_centroid_x")
        assert str(schema.field("under_actuated").type) == "int64"
        assert str(schema.field("pr").type) == "double" and str(schema.field("grid").type) == "string"
        meta = json.loads(schema.metadata[METADATA_KEY])
        assert meta["spec"] == spec.to_dict() and meta["version"] == __version__
        assert meta["grids"]["tiny"]["poses"] == 1995  # 5 layers of 1 + 3 + 6 + 9 points x 7 directions x 3 spins
        assert meta["units"]["pr"] == "finger lengths" and meta["units"]["alpha"] == "rad"
    assert result_schema(spec).names == names


def test_or_column_in_query_needs_backticks(client, tmp_path):
    df = run(_spec(), tmp_path / "run", client=client)
    assert len(df.query("`or` == 0.5")) == len(df[df["or"] == 0.5]) == len(df)


def test_corrupt_spec_json_is_one_line(client, tmp_path, capsys):
    out = tmp_path / "run"
    run(_spec(), out, client=client)
    (out / "spec.json").write_text("{not json")
    assert main(["plot", str(out), "--out", str(tmp_path / "p.png")]) == 2
    err = capsys.readouterr().err
    assert "spec.json is not a readable sweep spec" in err and len(err.strip().splitlines()) == 1
    with pytest.raises(StoreError):
        run(_spec(), out, client=client)
    assert len(run(_spec(), out, client=client, force=True)) == 8


def test_shipped_spec_found_by_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no sweeps/ folder here
    spec = load_spec("paper-stiffness")
    assert spec.name == "paper-stiffness" and load_spec("paper-stiffness.toml") == spec
    assert load_spec("sweeps/paper-stiffness.toml") == spec
    with pytest.raises(SpecError, match="neither a file nor a shipped spec; shipped: paper-discretization"):
        load_spec("paper-stifness")


@pytest.mark.parametrize(
    ("make", "needle"),
    [
        (lambda p: p.mkdir(), "is a directory, not a TOML file"),
        (lambda p: p.write_bytes(b"[sweep]\nname = '\xff\xfe'\n"), "is not UTF-8 text"),
        (lambda p: p.write_text("[fixed]\nmu = " + "1" * 5000 + "\n"), "a value cannot be read"),
        (lambda p: p.write_text("[fixed\n"), "is not valid TOML"),
    ],
)
def test_unreadable_spec_files_are_one_line(tmp_path, capsys, make, needle):
    spec = tmp_path / "s.toml"
    make(spec)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_parts_in_progress_are_not_done(tmp_path):
    store = Store(tmp_path)
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / ".abc.parquet.tmp").write_bytes(b"x")
    assert store.done() == set()
    assert isinstance(Path(store.lock_path), Path)


def test_a_part_whose_body_is_damaged_is_set_aside_when_read(client, tmp_path, capsys):
    """The footer reads (so the check before a run passes), a data page does not."""
    out = tmp_path / "run"
    spec = _spec()
    first = run(spec, out, client=client)
    part = sorted((out / "parts").glob("*.parquet"))[0]
    data = bytearray(part.read_bytes())
    data[4:400] = os.urandom(396)  # the first column chunk, after the magic bytes
    part.write_bytes(bytes(data))
    capsys.readouterr()
    partial = load(out)
    assert "is unreadable" in capsys.readouterr().err
    assert len(partial) == len(first) - 2
    assert len(run(spec, out, client=client)) == len(first)
