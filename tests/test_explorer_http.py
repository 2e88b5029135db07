"""The explorer as a server, tested as an attacker would talk to it: crafted
``/_dash-update-component`` requests and foreign Host headers sent over HTTP to a real
``handsynth explore`` process (the ``explorer`` fixture, tests/conftest.py)."""

from __future__ import annotations

import base64
import json
import os
import re
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from .dask_processes import free_port

pytest.importorskip(
    "dash", reason="Dash (the viz extra) is not installed: pip install -e '.[viz]' (make test installs it)"
)

NOT_A_PRESET = "is not one of the menu's presets"
NOT_UNDER_ROOTS = "is not a sweep or optimize folder under the explorer's --results folders"


def _get(url: str, host: str | None = None) -> int:
    req = urllib.request.Request(url, headers={"Host": host} if host else {})
    try:
        with urllib.request.urlopen(req, timeout=10) as r:
            return r.status
    except urllib.error.HTTPError as exc:
        return exc.code


def _component(tree, ident: str) -> dict:
    """The component ``ident`` of a Dash layout (its JSON)."""
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, dict):
            if node.get("props", {}).get("id") == ident:
                return node
            stack.extend(node.values())
        elif isinstance(node, list):
            stack.extend(node)
    raise KeyError(ident)


class Dash:
    """Requests to the explorer's callbacks, built from its ``/_dash-dependencies``, as the
    page's JavaScript sends them (any value, including ones the page never would), with the
    client token of the page it loaded (``/_dash-layout``): one instance, one browser page."""

    def __init__(self, url: str):
        self.url = url
        with urllib.request.urlopen(url + "_dash-dependencies", timeout=10) as r:
            self.deps = json.load(r)
        with urllib.request.urlopen(url + "_dash-layout", timeout=10) as r:  # a page load, as a browser's
            self.client = _component(json.load(r), "client")["props"]["data"]

    @staticmethod
    def _outputs(spec: str):
        multi = spec.startswith("..")
        parts = spec[2:-2].split("...") if multi else [spec]
        outs = [{"id": p.rpartition(".")[0], "property": p.rpartition(".")[2]} for p in parts]
        return outs if multi else outs[0]

    def call(self, trigger: str, values: dict | None = None, output: str = "") -> tuple[int, dict, float]:
        """Fire the callback whose input ``trigger`` (``id.property``) changed (the first whose
        outputs name ``output``); every other input and state is ``values``' or None.
        Returns (status, the outputs it set, seconds)."""
        values = {"client.data": self.client, trigger: None, **(values or {})}
        cb = next(c for c in self.deps if output in c["output"] and
                  any(f"{i['id']}.{i['property']}" == trigger for i in c["inputs"]))  # fmt: skip

        def filled(items):
            return [{**i, "value": values.get(f"{i['id']}.{i['property']}")} for i in items]

        body = {"output": cb["output"], "outputs": self._outputs(cb["output"]), "inputs": filled(cb["inputs"]),
                "changedPropIds": [trigger], "state": filled(cb["state"])}  # fmt: skip
        req = urllib.request.Request(self.url + "_dash-update-component", data=json.dumps(body).encode(),
                                     headers={"Content-Type": "application/json"})  # fmt: skip
        t0 = time.perf_counter()
        try:
            with urllib.request.urlopen(req, timeout=30) as r:
                status, text = r.status, r.read().decode()
        except urllib.error.HTTPError as exc:
            status, text = exc.code, exc.read().decode(errors="replace")
        took = time.perf_counter() - t0
        out = json.loads(text).get("response", {}) if status == 200 and text else {}
        return status, {f"{k}.{p}": v for k, props in out.items() for p, v in props.items()}, took

    def message(self, trigger: str, values: dict | None = None, box: str = "message.children", output: str = "") -> str:
        status, out, took = self.call(trigger, values, output)
        assert status == 200, (status, out)
        assert took < 5, f"{trigger} took {took:.1f} s"
        return out.get(box, "")


@pytest.fixture(scope="module")
def dash_app(explorer):
    return Dash(explorer[0])


def _rss_kib(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


# -- the preset menu opens shipped hands only -------------------------------------------
def test_preset_box_never_opens_a_client_given_path(dash_app, explorer, tmp_path):
    _, proc = explorer
    private = tmp_path / "private.toml"
    private.write_text('secret_key_name = "x"\n[design]\npr = 1.5\n')
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    before = _rss_kib(proc.pid)
    for value in (f"file:{private}", f"file:{tmp_path / 'missing.toml'}", "file:/dev/zero", f"file:{fifo}",
                  "file:../../etc/passwd", "file:/etc/passwd", "paper nothing", 3, ["file:ihy"], {"a": 1}):  # fmt: skip
        msg = dash_app.message("preset.value", {"preset.value": value})
        assert NOT_A_PRESET in msg, (value, msg)
        assert "secret_key_name" not in msg and "exist" not in msg
    assert _rss_kib(proc.pid) - before < 100_000  # /dev/zero was never read
    # The menu's own entries still work.
    status, out, _ = dash_app.call("preset.value", {"preset.value": "file:ihy"})
    assert status == 200 and "hand file ihy" in out["hand-note.children"]
    status, out, _ = dash_app.call("preset.value", {"preset.value": "paper symmetric"})
    assert status == 200 and out["in-pr.value"] == "1.5"
    assert proc.poll() is None


# -- the results browser opens folders under --results only -------------------------------
def _results_folder(folder: Path, rows: int) -> Path:
    import pandas as pd

    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(0)
    pd.DataFrame({"pr": rng.choice([1.0, 1.25, 1.5], rows), "l": rng.choice([0.4, 0.5], rows),
                  "under_actuated": rng.integers(0, 50_000, rows), "engine": "fast"}).to_parquet(
        folder / "results.parquet")  # fmt: skip
    return folder


def test_results_folder_box_opens_folders_under_the_roots_only(dash_app, explorer_results, tmp_path):
    outside = _results_folder(tmp_path / "outside", 3)
    inside = _results_folder(explorer_results / "inside", 3)
    (explorer_results / "link-out").symlink_to(outside)
    (explorer_results / "empty").mkdir()
    for value in (str(outside), "../" + outside.name, str(explorer_results / ".." / outside.parent.name),
                  "link-out", str(explorer_results / "link-out"), "/dev/zero", "/etc", "empty", "missing", "",
                  "~", 7, ["inside"], None):  # fmt: skip
        msg = dash_app.message("open.n_clicks", {"open.n_clicks": 1, "folder.value": value},
                               box="folder-message.children")  # fmt: skip
        if value is None:
            assert NOT_UNDER_ROOTS in msg or msg == "", msg
        else:
            assert NOT_UNDER_ROOTS in msg, (value, msg)
    for value in ("inside", str(inside)):  # relative to the root, or absolute under it
        msg = dash_app.message("open.n_clicks", {"open.n_clicks": 1, "folder.value": value},
                               box="folder-message.children")  # fmt: skip
        assert msg == "3 rows", (value, msg)


def test_results_table_is_paged_sorted_and_filtered_on_the_server(dash_app, explorer_results):
    import pandas as pd

    folder = _results_folder(explorer_results / "big", 200_000)
    df = pd.read_parquet(folder / "results.parquet")
    status, out, _ = dash_app.call("open.n_clicks", {"open.n_clicks": 1, "folder.value": "big"})
    assert status == 200 and out["folder-message.children"] == "200,000 rows"
    assert "table.data" not in out  # the rows come a page at a time
    key = out["table-key.data"]
    page = {"table-key.data": key, "table.page_current": 3, "table.page_size": 12}
    status, out, _ = dash_app.call("table.page_current", page)
    text_size = len(json.dumps(out))
    assert status == 200 and text_size < 20_000
    assert out["table.page_count"] == 200_000 // 12 + 1
    assert [r["under_actuated"] for r in out["table.data"]] == list(df.under_actuated.iloc[36:48])
    # Sorted and filtered by the server: the expected rows from pandas, an independent route.
    query = {**page, "table.page_current": 0, "table.filter_query": "{pr} s> 1.1 && {l} = 0.5",
             "table.sort_by": [{"column_id": "under_actuated", "direction": "desc"}]}  # fmt: skip
    status, out, _ = dash_app.call("table.filter_query", query)
    want = df[(df.pr > 1.1) & (df.l == 0.5)].sort_values("under_actuated", ascending=False, kind="stable")
    assert [r["under_actuated"] for r in out["table.data"]] == list(want.under_actuated.iloc[:12])
    assert out["table.page_count"] == -(-len(want) // 12)
    # A malformed filter, sort or key is a message.
    for bad in ({"table.filter_query": "{nope} > 1"}, {"table.filter_query": "{pr} > abc"},
                {"table.sort_by": [{"column_id": "nope"}]}, {"table.sort_by": "pr"}, {"table-key.data": ["x"]},
                {"table.page_current": "x", "table.filter_query": "pr"}):  # fmt: skip
        msg = dash_app.message("table.filter_query", {**page, **bad}, box="folder-message.children")
        assert msg, bad


def test_callbacks_that_raise_answer_with_a_message(dash_app, explorer):
    _, proc = explorer
    row = {"pr": 1.4, "l": 0.45}
    cases = [
        ({"table.active_cell": {"row": 5, "column": 0}, "table.derived_viewport_data": [row]}, "is not a row"),
        ({"table.active_cell": {"row": 0}, "table.derived_viewport_data": [{"pr": "abc"}]}, "is not a number"),
        ({"table.active_cell": {"row": 0}, "table.derived_viewport_data": [["a list"]]}, "cannot be read"),
        ({"table.active_cell": [1, 2], "table.derived_viewport_data": [row]}, "is not a row"),
        ({"table.active_cell": {"row": True}, "table.derived_viewport_data": [row]}, "is not a row"),
    ]
    for values, needle in cases:
        msg = dash_app.message("table.active_cell", values, box="folder-message.children")
        assert needle in msg, (values, msg)
    texts = {f"in-{k}.value": v for k, v in dict(pr="1.5", l="0.5", alpha="pi/3", beta="pi/3", kr="7", tr="0.9",
                                                   k2="0.5", mu="0.7", kp="100").items()}  # fmt: skip
    texts["in-or.value"] = ["0.5"]  # a list where a number's text goes
    update = "views.figure...torque"
    assert "or = " in dash_app.message("in-pr.value", {**texts, "grid.value": "coarse"}, output=update)
    texts["in-or.value"] = "0.5"
    for values, needle in (({"grid.value": ["coarse"]}, "is not a named grid"),
                           ({"grid.value": "coarse", "in-kp.value": "-1"}, "kp = -1.0 is outside the allowed range"),
                           ({"grid.value": "coarse", "in-kp.value": ["1"]}, "kp = "),
                           ({"grid.value": "coarse", "general-key.data": ["v1"]}, "no longer held"),
                           ({"grid.value": "coarse", "general-key.data": "v999"}, "no longer held")):  # fmt: skip
        assert needle in dash_app.message("in-pr.value", {**texts, **values}, output=update)
    for value in ([1], {"x": 1}, "abc"):  # a slider's value that no slider sends
        status, _, _ = dash_app.call("sl-pr.value", {"sl-pr.value": value, "in-pr.value": "1.5"})
        assert status in (200, 204)
    status, _, _ = dash_app.call("views.clickData", {"views.clickData": {"points": [{"customdata": 1}]},
                                                     "views-key.data": ["v1"]})  # fmt: skip
    assert status in (200, 204)
    assert proc.poll() is None


def test_the_pad_box_evaluates_the_padded_hand_as_the_command_line_does(dash_app, capsys):
    """Issue 29 (item 1): the explorer's pad box gives every finger a pad of that radius; its
    counts are ``workspace --tip-radius``'s, and a pad too large is one message."""
    import json

    from .conftest import run_cli

    texts = {f"in-{k}.value": v for k, v in dict(pr="1.5", l="0.5", **{"or": "0.5"}, alpha="pi/3", beta="pi/3",
                                                   kr="7", tr="0.9", k2="0.5", mu="0.7", kp="").items()}  # fmt: skip
    update = "views.figure...torque"
    counts = {}
    for tip in ("0", "0.05"):
        status, out, _ = dash_app.call("in-tip.value", {**texts, "in-tip.value": tip, "grid.value": "coarse"},
                                       output=update)  # fmt: skip
        assert status == 200 and out["message.children"] == "", out.get("message.children")
        counts[tip] = json.dumps(out["counts.children"])
        code, cli, _ = run_cli(capsys, "workspace", "--grid", "coarse", "--tip-radius", tip, "--json")
        d = json.loads(cli)
        for n in (d["kinematic"], d["fully_actuated"], d["under_actuated"]):
            assert f"{n:,}" in counts[tip], (tip, n)
    assert counts["0"] != counts["0.05"]
    for tip, needle in (("0.3", "must be smaller than the object's radius"), ("-1", "tip = -1.0 is outside"),
                        ("abc", "tip = ")):  # fmt: skip
        msg = dash_app.message("in-tip.value", {**texts, "in-tip.value": tip, "grid.value": "coarse"}, output=update)
        assert needle in msg, (tip, msg)
    # The holding view with rolling pads (docs/model.md M9): the held count is the command line's.
    status, out, _ = dash_app.call("in-tip.value", {**texts, "in-tip.value": "0.05", "in-kp.value": "100",
                                                    "grid.value": "coarse"}, output=update)  # fmt: skip
    assert status == 200 and out["message.children"] == "", out.get("message.children")
    code, cli, _ = run_cli(capsys, "workspace", "--grid", "coarse", "--tip-radius", "0.05", "--stability", "--kp",
                           "100", "--json")  # fmt: skip
    held = json.loads(cli)["stability"]["held"]
    assert 0 < held < json.loads(cli)["under_actuated"] and f"{held:,}" in json.dumps(out["counts.children"])
    # The moving view rolls the pads (docs/model.md M7-M8): a grasp, its sliders' ranges, a move.
    status, out, took = dash_app.call("mv-start.n_clicks", {**texts, "in-tip.value": "0.05", "mv-start.n_clicks": 1,
                                                            "grid.value": "coarse"})  # fmt: skip
    assert status == 200 and "move a slider" in out["mv-status.children"] and took < 15, (took, out)
    moves = {f"mv-{j}.value": 0.0 for j in range(6)}
    status, out, _ = dash_app.call("mv-0.value", {**moves, "mv-0.value": 0.05, "mv-key.data": out["mv-key.data"]})
    assert status == 200 and "25 of 25 steps, end of path" in out["mv-status.children"], out["mv-status.children"]


# -- uploads ------------------------------------------------------------------------------
def _upload(text: bytes, name: str = "h.toml") -> dict:
    return {"upload.contents": "data:application/octet-stream;base64," + base64.b64encode(text).decode(),
            "upload.filename": name}  # fmt: skip


def test_uploads_are_capped_and_their_parsing_bounded(dash_app, explorer):
    _, proc = explorer
    t0 = time.perf_counter()
    msg = dash_app.message("upload.contents", _upload(b"a = 1\n" * (20_000_000 // 6)))  # 20 MB: 19 s of CPU before
    assert "over the explorer's upload cap of 262,144 bytes (256 KiB)" in msg
    assert time.perf_counter() - t0 < 3
    assert "nests arrays or tables too deeply" in dash_app.message(
        "upload.contents", _upload(b"a = " + b"[" * 5000 + b"]" * 5000)
    )
    assert "not base64" in dash_app.message("upload.contents", {"upload.contents": "data:x;base64,@@@@",
                                                                "upload.filename": "h.toml"})  # fmt: skip
    assert "not a file's contents" in dash_app.message("upload.contents", {"upload.contents": 5})
    # A body past the server's own cap is refused unread.
    status, _, _ = dash_app.call("upload.contents", _upload(b"x" * (25 * 1024 * 1024)))
    assert status == 413
    good = b"[design]\npr = 1.25\nl = 0.5\nor = 0.3\n"
    status, out, _ = dash_app.call("upload.contents", _upload(good, "mine.toml"))
    assert status == 200 and out["in-pr.value"] == "1.25" and out["message.children"] == ""
    assert proc.poll() is None


# -- whose is an entry --------------------------------------------------------------------
def test_a_pages_entries_are_its_own_and_their_keys_cannot_be_guessed(explorer):
    """Issue 28, item 1: the keys were v1, v2, ... and any page could use any: page B sending
    page A's key was drawn A's uploaded hand. Keys are random now, and an entry is the page's
    that made it (its client token, from its own page load)."""
    url, _ = explorer
    a, b = Dash(url), Dash(url)
    assert a.client != b.client and len(a.client) == 24
    mine = b"name = 'private'\n[[finger]]\ngamma = 3.14159\nradius = 0.4\nl = 0.55\nd = 0.45\n" \
           b"[[finger]]\ngamma = 1.0\nradius = 0.4\nl = 0.55\nd = 0.45\n" \
           b"[[finger]]\ngamma = -1.0\nradius = 0.4\nl = 0.55\nd = 0.45\n" \
           b"[object]\ncontacts = [[-0.15, 0, 0], [0.075, 0.13, 0], [0.075, -0.13, 0]]\n" \
           b"normals = [[-1, 0, 0], [0.5, 0.866, 0], [0.5, -0.866, 0]]\n"  # fmt: skip
    keys = []
    for _ in range(2):
        status, out, _ = a.call("upload.contents", _upload(mine, "private.toml"))
        assert status == 200 and "general hand private" in out["hand-note.children"], out
        keys.append(out["general-key.data"])
    # random, not v1, v2, ... (a random key may itself start with "v": 1 in 64 did, flakily)
    assert keys[0] != keys[1] and all(len(k) == 24 and not re.fullmatch(r"v\d+", k) for k in keys)
    grid = {"grid.value": "coarse", **{f"in-{k}.value": v for k, v in dict(
        pr="1.5", l="0.5", alpha="pi/3", beta="pi/3", kr="7", tr="0.9", k2="0.5", mu="0.7", kp="",
        **{"or": "0.5"}).items()}}  # fmt: skip
    update = "views.figure...torque"
    status, out, _ = a.call("grid.value", {**grid, "general-key.data": keys[0]}, output=update)
    assert status == 200 and out.get("message.children") == "", out.get("message.children")
    # page B, with A's key: nothing of A's
    status, out, _ = b.call("grid.value", {**grid, "general-key.data": keys[0]}, output=update)
    assert status == 200 and "no longer held" in out["message.children"] and "views.figure" not in out
    # a request with no client token, or a made-up one, gets nothing either
    for client in (None, "", "v1", "x" * 24 + "y", keys[0] + "!"):
        status, out, _ = a.call("grid.value", {**grid, "general-key.data": keys[0], "client.data": client},
                                output=update)  # fmt: skip
        assert status == 200 and "views.figure" not in out, client


def test_a_loaded_row_drops_the_hand_file_chosen_before_and_the_moving_view_says_what_to_do(explorer):
    """Issue 28, newcomer item 8: after a results row was loaded the hand-file note stayed, and
    with it the chosen file's hand, which the evaluation kept using; the moving view was an empty
    chart before the first grasp."""
    url, _ = explorer
    page = Dash(url)
    status, out, _ = page.call("preset.value", {"preset.value": "file:ihy-general"})
    assert status == 200 and out["general-key.data"] and "general hand ihy-general" in out["hand-note.children"]
    row = {"pr": 1.4, "l": 0.45, "or": 0.4, "alpha": 1.0, "beta": 1.0, "kr": 4, "tr": 0.8}
    status, out, _ = page.call("table.active_cell", {"table.active_cell": {"row": 0, "column": 0},
                                                     "table.derived_viewport_data": [row]})  # fmt: skip
    assert status == 200 and out["in-pr.value"] == "1.4" and "loaded row 1" in out["folder-message.children"]
    assert out["general-key.data"] is None and out["hand-note.children"] == ""
    with urllib.request.urlopen(url + "_dash-layout", timeout=10) as r:
        motion = _component(json.load(r), "motion")["props"]["figure"]
    assert "press grasp" in motion["layout"]["annotations"][0]["text"]


# -- the Host header ----------------------------------------------------------------------
def test_only_the_servers_own_host_names_are_answered(explorer):
    url, _ = explorer
    port = url.rstrip("/").rsplit(":", 1)[1]
    assert _get(url) == 200
    assert _get(url, f"localhost:{port}") == 200
    for host in ("evil.example", f"evil.example:{port}", "127.0.0.1.evil.example", "attacker.test:80"):
        assert _get(url, host) == 400, host
        assert _get(url + "_dash-layout", host) == 400, host


def test_a_host_other_than_loopback_is_warned_about(tmp_path, monkeypatch):
    from handsynth.viz import explore

    printed = []

    class StopError(Exception):
        pass

    def fake_run(self, **kw):
        raise StopError

    monkeypatch.setattr("dash.Dash.run", fake_run)
    import io

    for host, warned in (("127.0.0.1", False), ("0.0.0.0", True)):
        out = io.StringIO()
        with pytest.raises(StopError):
            explore.serve(host, free_port(), "coarse", results=(str(tmp_path),), out=out)
        printed.append(out.getvalue())
        assert ("warning: --host 0.0.0.0 is not loopback" in out.getvalue()) == warned
    assert str(tmp_path) in printed[1] and "no login" in printed[1]


def test_a_fifo_in_the_menu_cannot_hang_a_thread(dash_app, tmp_path):
    """What made one request block forever before: the same request now answers at once."""
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    done = threading.Event()
    threading.Thread(target=lambda: (dash_app.call("preset.value", {"preset.value": f"file:{fifo}"}), done.set()),
                     daemon=True).start()  # fmt: skip
    assert done.wait(10)


@pytest.mark.parametrize("verbose", [False, True])
def test_the_server_is_quiet_unless_verbose(verbose):
    """``handsynth explore`` prints its own line, not Flask's development-server warning nor a
    line a request; ``--verbose`` brings both back (issue 21)."""
    import subprocess
    import sys
    import urllib.request

    from tests.dask_processes import free_port

    port = free_port()
    argv = [sys.executable, "-m", "handsynth", "explore", "--port", str(port), "--grid", "tiny"]
    proc = subprocess.Popen(argv + (["--verbose"] if verbose else []), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        for _ in range(2):
            while True:
                try:
                    with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=2) as r:
                        assert r.status == 200
                        break
                except OSError:
                    assert proc.poll() is None and time.monotonic() < deadline
                    time.sleep(0.25)
    finally:
        proc.terminate()
        out = proc.communicate(timeout=30)[0]
    assert "handsynth explorer on http://127.0.0.1" in out
    noisy = ("development server" in out, '"GET / HTTP/1.1" 200' in out)
    assert noisy == ((True, True) if verbose else (False, False)), out[-2000:]


# -- the moving view (issue 22) ------------------------------------------------------------------------
def test_each_slider_reaches_the_stop_of_its_actuator(dash_app):
    """Issue 28 (newcomer 8): sliders of +-0.2 rad could not reach a stop at 0.3 rad. Each slider
    now runs to one step past the stop its actuator meets alone: at its end the path stops, a
    few steps short of it the path completes."""
    texts = {f"in-{k}.value": v for k, v in dict(pr="1.5", l="0.5", **{"or": "0.5"}, alpha="pi/3", beta="pi/3",
                                                   kr="7", tr="0.9", k2="0.5", mu="0.7", kp="").items()}  # fmt: skip
    status, out, _ = dash_app.call("mv-start.n_clicks", {**texts, "mv-start.n_clicks": 1, "grid.value": "coarse"})
    assert status == 200, out
    key = out["mv-key.data"]
    assert "each slider runs to one step past the stop" in out["mv-status.children"]
    lows, highs = [out[f"mv-{j}.min"] for j in range(6)], [out[f"mv-{j}.max"] for j in range(6)]
    assert max(highs) > 0.2 and min(lows) < -0.2  # past the old +-0.2
    moves = {f"mv-{j}.value": 0.0 for j in range(6)}
    for j, end in ((0, highs[0]), (3, highs[3]), (3, lows[3])):
        _, at_end, _ = dash_app.call(f"mv-{j}.value", {**moves, f"mv-{j}.value": end, "mv-key.data": key})
        assert "end of path" not in at_end["mv-status.children"], (j, end, at_end["mv-status.children"])
        short = end - 0.02 if end > 0 else end + 0.02
        _, before, _ = dash_app.call(f"mv-{j}.value", {**moves, f"mv-{j}.value": short, "mv-key.data": key})
        assert "end of path" in before["mv-status.children"], (j, short, before["mv-status.children"])
    msg = dash_app.message("mv-0.value", {**moves, "mv-0.value": highs[0] + 0.01, "mv-key.data": key},
                           box="mv-status.children")  # fmt: skip
    assert "outside the slider's range" in msg


def test_the_moving_view_follows_the_library_and_refuses_bad_sliders(dash_app):
    """The grasp button takes the central grasp; a slider's value follows the path there as
    :func:`handsynth.manipulate.follow` does (the object's last position on the figure is the
    library's); values the slider cannot send are a message."""
    from handsynth import SYMMETRIC_HAND, get_grid
    from handsynth import manipulate as mp

    texts = {f"in-{k}.value": v for k, v in dict(pr="1.5", l="0.5", **{"or": "0.5"}, alpha="pi/3", beta="pi/3",
                                                   kr="7", tr="0.9", k2="0.5", mu="0.7", kp="").items()}  # fmt: skip
    status, out, _ = dash_app.call("mv-start.n_clicks", {**texts, "mv-start.n_clicks": 1, "grid.value": "coarse"})
    assert status == 200, out
    assert [out[f"mv-label-{j}.children"] for j in range(6)] == ["t1", "t2", "t3", "m1", "m2", "m3"]
    key = out["mv-key.data"]
    assert "servos kp 100 k2" in out["mv-status.children"]
    moves = {f"mv-{j}.value": 0.0 for j in range(6)}
    status, out, took = dash_app.call("mv-0.value", {**moves, "mv-0.value": 0.05, "mv-3.value": -0.02,
                                                     "mv-key.data": key})  # fmt: skip
    assert status == 200 and took < 5, out
    g = mp.start_grasp(SYMMETRIC_HAND, grid=get_grid("coarse"))
    n = 25  # 0.05 rad in steps of 0.002
    U = g.u + np.outer(np.arange(1, n + 1) / n, [0.05, 0, 0, -0.02, 0, 0])
    tr = mp.follow(SYMMETRIC_HAND, g, "", commands=U)
    assert f"{tr.steps} of {n} steps, {tr.stop}" in out["mv-status.children"]
    centre = [t for t in out["motion.figure"]["data"] if t.get("name") == "object centre"][0]
    np.testing.assert_allclose([centre["x"][-1], centre["y"][-1], centre["z"][-1]], tr.p[-1], atol=1e-9)
    # "play the path": frames from the grasp to the last valid step, the hand drawn at each
    frames = out["motion.figure"]["frames"]
    assert 2 <= len(frames) <= 25 and frames[0]["name"] == "0" and frames[-1]["name"] == str(tr.steps)
    names = [t.get("name") for t in out["motion.figure"]["data"]]
    first = frames[0]["data"][names.index("object centre")]
    np.testing.assert_allclose([first["x"][-1], first["y"][-1], first["z"][-1]], tr.p[0], atol=1e-9)
    for bad, needle in ((0.5, "outside the slider's range"), ("abc", "outside the slider's range"),
                        (None, "outside the slider's range")):  # fmt: skip
        msg = dash_app.message("mv-0.value", {**moves, "mv-0.value": bad, "mv-key.data": key},
                               box="mv-status.children")  # fmt: skip
        assert needle in msg, (bad, msg)
    msg = dash_app.message("mv-0.value", {**moves, "mv-0.value": 0.01, "mv-key.data": "nope"}, box="mv-status.children")
    assert "press grasp first" in msg


def test_the_reach_view_is_the_librarys_lattice_reach_and_its_dexterous_workspace(dash_app):
    """The reach button (issue 30 item 2), as a client sends it: the status counts the cells of
    ``reachable(method="lattice")`` of the boxes' hand and the dexterous workspace of the box's
    orientation set, the figure holds a trace with those positions, and a bad set is a message."""
    from handsynth import SYMMETRIC_HAND, get_grid
    from handsynth import manipulate as mp

    boxes = dict(pr="1.5", l="0.5", **{"or": "0.5"}, alpha="pi/3", beta="pi/3", kr="7", tr="0.9", k2="0.5", mu="0.7",
                 kp="", tip="0")  # fmt: skip
    texts = {f"in-{k}.value": v for k, v in boxes.items()}
    values = {**texts, "rc-run.n_clicks": 1, "grid.value": "coarse", "rc-dexterous.value": "tilt=22.5,spin=0"}
    status, out, _ = dash_app.call("rc-run.n_clicks", values)
    assert status == 200, out
    r = mp.reachable(SYMMETRIC_HAND, grid=get_grid("coarse"), method="lattice", check=0)
    d = r.dexterous(22.5, 0)
    text = out["rc-status.children"]
    assert f"{r.n:,} lattice cells (without the grid's walls)" in text and f"{d['positions']:,} positions" in text
    traces = {t["name"].split(" (")[0]: t for t in out["reach.figure"]["data"] if t.get("name")}
    assert traces["dexterous"]["name"].endswith(f"({d['positions']:,})") and "start" in traces
    msg = dash_app.message("rc-run.n_clicks", {**values, "rc-dexterous.value": "tilt=500,spin=0"},
                           box="rc-status.children")  # fmt: skip
    assert "tilt = 500 is outside the allowed range [0, 180] (deg)" in msg


def _post(url: str, body: bytes) -> tuple[int, str]:
    req = urllib.request.Request(url, data=body, headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=10) as r:
            return r.status, r.read().decode()
    except urllib.error.HTTPError as exc:
        return exc.code, exc.read().decode(errors="replace")


def test_malformed_requests_are_refused_never_a_500(explorer, dash_app):
    """Issue 39 item 13: POST bodies ``{}``, ``[]``, ``null`` and a GET with ``..%2f`` in a
    component-suites path were HTTP 500 with a traceback. Now a 400 that says what is wrong,
    a 404, and the page's own requests still work."""
    url = explorer[0]
    for body in (b"{}", b"[]", b"null", b'"x"', b"3", b"{not json", b'{"output": "a"}', b'{"output": 3}',
                 b'{"output": "a", "outputs": {"id": "a", "property": "b"}, "inputs": {}}',
                 b'{"output": "a", "outputs": {"id": "a", "property": "b"}, "inputs": [3]}',
                 b'{"output": "nothing.children", "outputs": {"id": "nothing", "property": "children"}, '
                 b'"inputs": []}'):  # fmt: skip
        status, text = _post(url + "_dash-update-component", body)
        assert status == 400, (body, status, text[:300])
        assert "Traceback" not in text and len(text.splitlines()) == 1, text[:300]
    for path in ("_dash-component-suites/..%2f..%2fetc/passwd", "_dash-component-suites/dash/..%2f..%2f__init__.py",
                 "_dash-component-suites/dash/dcc/..%2fdash_core_components.js"):  # fmt: skip
        assert _get(url + path) == 404, path
    assert _get(url) == 200
    assert NOT_A_PRESET in dash_app.message("preset.value", {"preset.value": "file:nothing"})  # the page still works


def test_another_pages_uploads_do_not_push_this_pages_hand_file_out(explorer):
    """Issue 39 item 17: the caches were one LRU for all pages, so another page's 64 uploads
    evicted this page's hand file. Each page has its own share now: page B's 70 uploads push
    out only B's own oldest (a page keeps its 32 latest), and page A's hand still evaluates."""
    url, _ = explorer
    a, b = Dash(url), Dash(url)
    hand = (
        b"name = 'mine'\n"
        + b"".join(
            b"[[finger]]\ngamma = %s\nradius = 0.4\nl = 0.55\nd = 0.45\n" % g for g in (b"3.14159", b"1.0", b"-1.0")
        )
        + b"[object]\ncontacts = [[-0.15, 0, 0], [0.075, 0.13, 0], [0.075, -0.13, 0]]\n"
    )
    status, out, _ = a.call("upload.contents", _upload(hand, "mine.toml"))
    assert status == 200 and "general hand mine" in out["hand-note.children"], out
    key_a = out["general-key.data"]
    keys_b = []
    for _ in range(70):
        status, out, _ = b.call("upload.contents", _upload(hand, "theirs.toml"))
        assert status == 200
        keys_b.append(out["general-key.data"])
    grid = {"grid.value": "tiny", **{f"in-{k}.value": v for k, v in dict(
        pr="1.5", l="0.5", alpha="pi/3", beta="pi/3", kr="7", tr="0.9", k2="0.5", mu="0.7", kp="",
        **{"or": "0.5"}).items()}}  # fmt: skip
    update = "views.figure...torque"
    status, out, _ = a.call("grid.value", {**grid, "general-key.data": key_a}, output=update)
    assert status == 200 and out.get("message.children") == "" and "views.figure" in out, out.get("message.children")
    status, out, _ = b.call("grid.value", {**grid, "general-key.data": keys_b[0]}, output=update)
    assert "no longer held" in out["message.children"]  # B's own oldest: past its share of 32
    status, out, _ = b.call("grid.value", {**grid, "general-key.data": keys_b[-32]}, output=update)
    assert out.get("message.children") == "" and "views.figure" in out


def test_a_cache_gives_each_page_its_share_and_bounds_the_whole():
    """The rule behind the explorer's caches (issue 39 item 17), on the cache itself: past the
    total, the page holding the most loses its oldest; a page within its share loses nothing."""
    from handsynth.viz.explore.common import _Cache, new_client

    cache = _Cache(size=4, total=6)
    a, b, c = new_client(), new_client(), new_client()
    ka = [cache.put(("a", i), a) for i in range(2)]
    kb = [cache.put(("b", i), b) for i in range(10)]
    assert [cache.get(k, a) for k in ka] == [("a", 0), ("a", 1)]  # B's ten never touch A's two
    assert [cache.get(k, b) for k in kb] == [None] * 6 + [("b", i) for i in range(6, 10)]  # B's own 4
    kc = [cache.put(("c", i), c) for i in range(3)]  # past 6: the largest page gives up its oldest
    # c's first two push out B's oldest two (B held 4); its third its own (then C held the most)
    assert len(cache.items) == 6 and [cache.get(k, c) for k in kc] == [None, ("c", 1), ("c", 2)]
    assert [cache.get(k, b) for k in kb[6:]] == [None, None, ("b", 8), ("b", 9)]
    assert [cache.get(k, a) for k in ka] == [("a", 0), ("a", 1)]  # A, within its share of 2, keeps both
