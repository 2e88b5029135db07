"""Bounded work and fast failure: every user mistake is one line, exit 2, nothing written."""

from __future__ import annotations

import errno
import http.server
import math
import threading
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import handsynth as hs
from handsynth.expr import parse_number

from .conftest import run_cli
from .dask_processes import free_port

_run = run_cli


def _one_line(err: str) -> None:
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err


# -- the scheduler --------------------------------------------------------------------
@pytest.fixture
def http_server():
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"tcp://127.0.0.1:{server.server_address[1]}"
    server.shutdown()


@pytest.mark.parametrize(
    "address",
    ["nothing-listening", "http-server", "not an address", "tcp://127.0.0.1:99999", "tcp://:8786", ""],
)
def test_scheduler_failures_are_one_line_within_the_timeout(capsys, tmp_path, address, http_server):
    if address == "nothing-listening":
        address = f"tcp://127.0.0.1:{free_port()}"
    elif address == "http-server":
        address = http_server
    out = tmp_path / "o"
    t0 = time.perf_counter()
    code, _, err = _run(capsys, "sweep", "paper-stiffness", "--out", str(out), "--scheduler", address)
    took = time.perf_counter() - t0
    assert code == 2
    _one_line(err)
    assert "--scheduler" in err
    assert took < 30  # the connect timeout is 10 s
    assert not out.exists()


def test_a_running_scheduler_is_used(capsys, tmp_path, client):
    spec = tmp_path / "s.toml"
    spec.write_text('[sweep]\nname = "remote"\ngrid = "tiny"\n[axes]\npr = [1.25, 1.5]\nkr = [4]\n')
    code, out, err = _run(capsys, "sweep", str(spec), "--out", str(tmp_path / "o"), "--scheduler",
                          client.scheduler.address, "--top", "0")  # fmt: skip
    assert code == 0, err
    assert "sweep remote: 2 rows, 2 units" in out


# -- grids and products --------------------------------------------------------------
def test_a_grid_too_large_is_refused_before_any_array():
    t0 = time.perf_counter()
    with pytest.raises(
        hs.ParameterError, match=r"grid step = 0.001 gives 162,385,624,620 poses .* at most 250,000,000"
    ):
        hs.PoseGrid(step=1e-3)
    with pytest.raises(hs.ParameterError, match=r"grid step = 1e-06 is outside the allowed range \[0.0001, 1\]"):
        hs.PoseGrid(step=1e-6)
    assert time.perf_counter() - t0 < 1.0


def test_grid_counts_in_closed_form_equal_the_arrays():
    for g in hs.NAMED_GRIDS.values():
        assert g.n_positions == len(g.positions) and g.n_orientations == len(g.rotations)


# -- the command line ------------------------------------------------------------------
@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["workspace", "--plot", "DIR"], "--plot = '{tmp}' is a directory"),
        (["workspace", "--plot", "FILE/x.png"], "lies under '{tmp}/f.txt', which is a file"),
        (["workspace", "--plot", "/proc/handsynth/x.png"], "--plot = '/proc/handsynth/x.png': cannot create"),
        (["workspace", "--out", "DIR/x.csv"], "--out = '{tmp}/x.csv' must end in .parquet"),
        (["workspace", "--out", ""], "--out = '' is empty"),
        (["sweep", "paper-stiffness", "--out", "FILE"], "--out = '{tmp}/f.txt' is a file, not a folder"),
        (["sweep", "paper-stiffness", "--out", "FILE/sub"], "which is a file"),
        (["sweep", "paper-stiffness", "--out", ""], "--out = '' is empty"),
        (["sweep", "paper-stiffness", "--out", "/proc/handsynth-out"], "cannot be created"),
        (["sweep", "DIR", "--out", "DIR/o"], "is a directory, not a TOML file"),
        (["plot", "DIR", "--x", "pr", "--y", "pr", "--out", "DIR/p.png"], "--x and --y are both 'pr'"),
        (["plot", "DIR", "--out", "DIR"], "is a directory"),
        (["plot", "DIR", "--out", "p.gif"], "must end in .png or .pdf"),
        (["plot", "FILE", "--out", "DIR/p.png"], "holds no sweep"),
        (["reproduce", "--out", "DIR", "--quick"], "is not empty and is not an earlier reproduce output"),
        (["reproduce", "--out", ""], "is empty"),
        (["workspace", "--pr", "1" * 500], "is not a number"),
        (["workspace", "--theta2", "-0.3,1.2,4"], "is not a range LO,HI"),
        (["workspace", "--kr", "1e400"], "Kr = inf is outside"),
    ],
)
def test_bad_paths_and_values_are_one_line_before_any_work(capsys, tmp_path, argv, needle):
    (tmp_path / "f.txt").write_text("x")
    subst = {"DIR": str(tmp_path), "FILE": str(tmp_path / "f.txt")}
    argv = [subst.get(a, a) for a in argv]
    argv = [a.replace("FILE/", f"{tmp_path}/f.txt/").replace("DIR/", f"{tmp_path}/") for a in argv]
    before = sorted(p.name for p in tmp_path.iterdir())
    code, out, err = _run(capsys, *argv, *(["--grid", "tiny"] if argv[0] == "workspace" else []))
    assert code == 2
    _one_line(err)
    assert needle.format(tmp=tmp_path) in err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


def test_negative_values_without_equals(capsys):
    code, out, err = _run(capsys, "workspace", "--grid", "tiny", "--json", "--theta2", "-0.3,1.2", "--alpha", "-pi/6")
    assert code == 2 and "alpha = -0.523599 is outside the allowed range (0, 3.14159)" in err  # read as a value
    import json

    code, out, err = _run(capsys, "workspace", "--grid", "tiny", "--json", "--theta2", "-0.3,1.2", "--theta1", "-1,1")
    assert code == 0, err
    data = json.loads(out)
    assert data["options"]["theta2_limits"] == [-0.3, 1.2] and data["options"]["theta1_limits"] == [-1.0, 1.0]


def test_full_disk_is_one_line_and_leaves_nothing(capsys, tmp_path, monkeypatch):
    import pandas as pd

    def no_space(self, path, *a, **k):
        with open(path, "wb") as f:
            f.write(b"PAR1 half")
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(pd.DataFrame, "to_parquet", no_space)
    target = tmp_path / "poses.parquet"
    code, _, err = _run(capsys, "workspace", "--grid", "tiny", "--out", str(target))
    assert code == 2
    _one_line(err)
    assert "no space left on the device" in err
    assert list(tmp_path.iterdir()) == []  # neither the target nor a temporary file


def test_reproduce_force_and_marker(tmp_path):
    from handsynth.report.reproduce import MARKER, reproduce

    (tmp_path / "data.csv").write_text("mine")
    with pytest.raises(hs.ParameterError, match="--force"):
        reproduce(tmp_path, quick=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data.csv"]
    (tmp_path / MARKER).write_text("")  # an earlier reproduce output is fine: checked up to the marker
    with pytest.raises(hs.ParameterError, match="is empty"):
        reproduce("", quick=True)


# -- the property test -------------------------------------------------------------------
NUMERIC = ["--pr", "--l", "--or", "--alpha", "--beta", "--kr", "--tr", "--k2", "--mu", "--contact-angle"]
BAD_NUMBERS = st.one_of(
    st.sampled_from(["nan", "inf", "-inf", "1e999", "abc", "pi/0", "1/0", "()", "pi**2", "__import__('os')", "", " ",
                     "1,2", "0x10", "--", "-", "1" * 400]),
    st.floats(allow_nan=False, allow_infinity=False).filter(lambda x: abs(x) > 1e7).map(repr),
    st.floats(min_value=-1e6, max_value=-1e-3).map(repr),
    st.text(alphabet=st.characters(blacklist_categories=("Cs",)), min_size=1, max_size=30).filter(
        lambda s: not _is_number(s)
    ),
)  # fmt: skip


def _is_number(s: str) -> bool:
    try:
        parse_number(s)
    except ValueError:
        return False
    return True


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(option=st.sampled_from(NUMERIC + ["--theta1", "--theta2", "--theta3", "--grid", "--limits", "--engine",
                                         "--hand"]),
       value=BAD_NUMBERS)  # fmt: skip
def test_generated_bad_inputs_exit_2_without_traceback(capsys, option, value):
    if option.startswith("--theta"):
        if _is_number(value) and abs(parse_number(value)) <= 2 * math.pi:
            value = "nan"  # a small negative angle is a fine limit
        value = f"{value},{value}"
    code, out, err = _run(capsys, "workspace", "--grid", "tiny", option, value)
    assert code == 2, (option, value, out)
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err
