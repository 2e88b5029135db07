"""Browser views (issue 12) in a real browser: headless Chromium from Debian, driven by Selenium.

Skipped, with the reason, where Chromium, chromedriver, Selenium or the viz extra are
missing (``.ci/run`` installs the browser when it runs as root). Screenshots go to
``build/screenshots/`` (or ``$HANDSYNTH_SCREENSHOTS``): look at them.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip(
    "plotly", reason="Plotly (the viz extra) is not installed: pip install -e '.[viz]' (make test installs it)"
)
pytest.importorskip(
    "dash", reason="Dash (the viz extra) is not installed: pip install -e '.[viz]' (make test installs it)"
)
webdriver = pytest.importorskip(
    "selenium.webdriver",
    reason="Selenium (the browser-test extra) is not installed: pip install -e '.[browser-test]' "
    "(make test installs it)",
)

from tests.conftest import run_cli  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SHOTS = Path(os.environ.get("HANDSYNTH_SCREENSHOTS", ROOT / "build" / "screenshots"))
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None or DRIVER is None,
    reason="the browser tests need Chromium and its driver: apt-get install chromium chromium-driver "
    "(.ci/run installs them when run as root)",
)


@pytest.fixture(scope="module")
def browser():
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    opts = Options()
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1500,1250",
                "--use-gl=swiftshader", "--enable-unsafe-swiftshader", "--disable-dev-shm-usage"):  # fmt: skip
        opts.add_argument(arg)
    opts.binary_location = CHROMIUM
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(DRIVER), options=opts)
    driver.set_page_load_timeout(60)
    SHOTS.mkdir(parents=True, exist_ok=True)
    yield driver
    driver.quit()


def _errors(driver) -> list[str]:
    """Console messages of level SEVERE (errors), the WebGL driver's performance notes aside."""
    return [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]


def _wait(predicate, timeout=60.0, what="condition"):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        try:
            value = predicate()
        except Exception:  # noqa: BLE001 - the page is still building
            value = None
        if value:
            return value
        time.sleep(0.25)
    raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")


def _json(capsys, *args) -> dict:
    code, out, err = run_cli(capsys, "workspace", "--grid", "coarse", *args, "--json")
    assert code == 0, err
    return json.loads(out)


# -- the standalone page -------------------------------------------------------------------
def test_exported_html_loads_offline_with_the_right_counts_and_moves_the_hand(browser, tmp_path, capsys):
    page = tmp_path / "ws.html"
    code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", "--tr", "0.8", "--html", str(page))
    assert code == 0, err
    expected = _json(capsys, "--tr", "0.8")
    text = page.read_text()
    # Self-contained: no script or stylesheet is fetched from anywhere (plotly.js is inlined).
    assert re.findall(r"<script[^>]*\bsrc=|<link[^>]*\bhref=", text) == []
    assert "Plotly.newPlot" in text and len(text) > 1_000_000
    browser.get(page.as_uri())
    _wait(lambda: browser.execute_script("return document.querySelector('.gtitle') !== null"), what="the plot")
    table = browser.find_element("id", "handsynth-counts").text
    for key in ("kinematic", "fully_actuated", "under_actuated"):
        assert f"{key} {expected[key]:,}" in table.replace("\t", " ")
    title = browser.execute_script("return document.querySelector('.gtitle').textContent")
    assert f"under-actuated {expected['under_actuated']:,}" in title
    embedded = browser.execute_script("return window.HANDSYNTH.summary")
    assert {k: embedded[k] for k in ("kinematic", "fully_actuated", "under_actuated")} == {
        k: expected[k] for k in ("kinematic", "fully_actuated", "under_actuated")
    }
    browser.save_screenshot(str(SHOTS / "html-page.png"))
    # A click on a point moves the hand there: the finger traces take that position's pose.
    k = 5
    browser.execute_script(
        "document.getElementById('handsynth-plot').emit('plotly_click', {points: [{customdata: arguments[0]}]})", k
    )
    picked = _wait(lambda: browser.find_element("id", "handsynth-picked").text.startswith("picked"), what="a pick")
    assert picked
    tip = browser.execute_script(
        "var d = document.getElementById('handsynth-plot').data[6]; return [d.x[2], d.y[2], d.z[2]]"
    )
    tips = browser.execute_script("return window.HANDSYNTH.tips[arguments[0]][0]", k)
    assert np.allclose(tip, tips)
    # The tip touches the object: it lies on the sphere about the picked position.
    centre = np.array(browser.execute_script("return window.HANDSYNTH.positions[arguments[0]]", k))
    radius = browser.execute_script("return window.HANDSYNTH.radius")
    assert abs(np.linalg.norm(np.array(tip) - centre) - radius) < 1e-4
    browser.save_screenshot(str(SHOTS / "html-page-picked.png"))
    assert _errors(browser) == []


def test_exported_html_draws_the_shape_and_turns_it_with_the_picked_pose(browser, tmp_path, capsys):
    """Issue 40: the standalone page of a hand holding a box draws the box's surface (not the
    contacts' triangle), and a click moves it to the picked pose, turned: each vertex at
    ``p + R v`` of that position's representative orientation, the tips on its surface."""
    from handsynth.hands.objects import Box

    page = tmp_path / "box.html"
    code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", "--object", "box:sides=0.5/0.5/0.5,rounding=0.05",
                           "--html", str(page))  # fmt: skip
    assert code == 0, err
    browser.get(page.as_uri())
    _wait(lambda: browser.execute_script("return document.querySelector('.gtitle') !== null"), what="the plot")
    k = 7
    browser.execute_script(
        "document.getElementById('handsynth-plot').emit('plotly_click', {points: [{customdata: arguments[0]}]})", k
    )
    _wait(lambda: browser.find_element("id", "handsynth-picked").text.startswith("picked"), what="a pick")
    trace = browser.execute_script(
        "var g = document.getElementById('handsynth-plot'); var t = g.data.find(d => d.name === 'object');"
        "return {type: t.type, x: t.x, y: t.y, z: t.z}")  # fmt: skip
    assert trace["type"] == "mesh3d" and len(trace["x"]) > 300
    H = browser.execute_script("return {p: window.HANDSYNTH.positions[arguments[0]], "
                               "R: window.HANDSYNTH.rotations[arguments[0]], v: window.HANDSYNTH.surface, "
                               "t: window.HANDSYNTH.tips[arguments[0]]}", k)  # fmt: skip
    drawn = np.stack([trace["x"], trace["y"], trace["z"]], axis=1)
    assert np.allclose(drawn, np.asarray(H["v"]) @ np.asarray(H["R"]).T + H["p"], atol=1e-9)
    box = Box((0.5, 0.5, 0.5), 0.05)
    for tip in H["t"]:  # the tips touch the box at the picked pose
        local = np.asarray(H["R"]).T @ (np.asarray(tip) - H["p"])
        assert abs(box.signed_distance(local)) < 1e-4
    browser.save_screenshot(str(SHOTS / "html-page-box.png"))
    assert _errors(browser) == []


def test_reach_html_shows_the_lattice_and_merlets_workspaces(browser, tmp_path, capsys):
    """``reach --method lattice --dexterous ... --orientation ... --html`` (issue 30 item 2): the page
    loads offline, its traces hold the reached positions and the two workspaces' positions with
    the counts of ``--json``, and the title names the cells reached."""
    page = tmp_path / "reach.html"
    args = ["reach", "--grid", "coarse", "--method", "lattice", "--check", "0", "--dexterous", "tilt=22.5,spin=0",
            "--orientation", "tilt=0,spin=0"]  # fmt: skip
    code, _, err = run_cli(capsys, *args, "--html", str(page))
    assert code == 0, err
    code, text, _ = run_cli(capsys, *args, "--json")
    expected = json.loads(text)
    html = page.read_text()
    assert re.findall(r"<script[^>]*\bsrc=|<link[^>]*\bhref=", html) == []
    browser.get(page.as_uri())
    _wait(lambda: browser.execute_script("return document.querySelector('.gtitle') !== null"), what="the plot")
    traces = browser.execute_script(
        "var d = document.querySelector('.js-plotly-plot')._fullData; return d.map(t => [t.name, t._length])"
    )
    names = {name.split(" (")[0]: n for name, n in traces}
    assert names["dexterous"] == expected["dexterous"]["positions"]
    assert names["constant orientation"] == expected["constant_orientation"]["positions"]
    title = browser.execute_script("return document.querySelector('.gtitle').textContent")
    assert f"{expected['reached']:,} lattice cells reached" in title
    browser.save_screenshot(str(SHOTS / "reach-html.png"))
    assert _errors(browser) == []


def test_a_hand_path_with_markup_is_text_in_the_page(browser, tmp_path, capsys):
    """``--hand '<img src=x onerror=alert(1)>.toml'`` under a folder named ``</script>...``:
    the page shows the path as text, runs none of it, and its JSON holds it unchanged."""
    from selenium.common.exceptions import NoAlertPresentException

    folder = tmp_path / "a</script><script>alert(2)</script>b"
    folder.mkdir(parents=True)
    hand = folder / "<img src=x onerror=alert(1)>.toml"
    hand.write_text("[design]\npr = 1.5\nl = 0.5\nor = 0.5\n")
    page = tmp_path / "ws.html"
    code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", "--hand", str(hand), "--html", str(page))
    assert code == 0, err
    browser.get(page.as_uri())
    _wait(lambda: browser.execute_script("return document.querySelector('.gtitle') !== null"), what="the plot")
    time.sleep(1.0)  # an onerror handler would have fired by now
    with pytest.raises(NoAlertPresentException):
        browser.switch_to.alert.text  # noqa: B018 - raises when no script ran
    assert browser.execute_script("return document.querySelectorAll('img').length") == 0
    assert str(hand) in browser.title
    assert browser.execute_script("return window.HANDSYNTH.summary.hand") == str(hand)
    assert str(hand) in browser.execute_script("return document.querySelector('.gtitle').textContent")
    summary = browser.execute_script("return document.getElementById('handsynth-summary').textContent")
    assert json.loads(summary)["hand"] == str(hand)
    browser.save_screenshot(str(SHOTS / "html-page-markup-path.png"))


def test_html_output_is_checked_before_the_work(tmp_path, capsys):
    code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", "--html", str(tmp_path / "x.png"))
    assert code == 2 and "--html" in err and ".html" in err and err.count("\n") == 1


# -- the explorer (the `explorer` fixture: tests/conftest.py) ------------------------------
def _count(browser, key="under_actuated") -> int:
    return int(browser.find_element("id", f"count-{key}").text.replace(",", ""))


def _set(browser, key: str, text: str) -> None:
    from selenium.webdriver.common.keys import Keys

    box = browser.find_element("id", f"in-{key}")
    box.send_keys(Keys.CONTROL, "a")
    box.send_keys(text, Keys.TAB)


def test_explorer_slider_updates_the_counts_to_the_command_line_ones(browser, explorer, capsys):
    from selenium.webdriver.common.action_chains import ActionChains

    url, _ = explorer
    browser.get(url)
    first = _wait(lambda: _count(browser), what="the first evaluation")
    assert first == _json(capsys)["under_actuated"]
    # The holding view is off until the kp box has a stiffness; then what servos of that stiffness
    # hold is the command line's count (docs/model.md "Stability").
    assert browser.find_element("id", "in-kp").get_attribute("value") == ""
    assert not browser.find_elements("id", "count-held")
    _set(browser, "kp", "100")
    held = _json(capsys, "--stability", "--kp", "100")["stability"]["held"]
    _wait(lambda: _count(browser, "held") == held, what="the held count")
    from selenium.webdriver.common.keys import Keys

    box = browser.find_element("id", "in-kp")
    box.send_keys(Keys.CONTROL, "a")
    box.send_keys(Keys.DELETE, Keys.TAB)  # an emptied box: the view off again
    _wait(lambda: not browser.find_elements("id", "count-held"), what="the holding view off")
    browser.save_screenshot(str(SHOTS / "explorer.png"))
    # Release the Tr slider a third of the way along its rail.
    rail = browser.find_element("css selector", "#sl-tr .rc-slider-rail, #sl-tr .dash-slider-track, #sl-tr")
    width = rail.size["width"]
    ActionChains(browser).move_to_element_with_offset(rail, -width // 2 + width // 3, 0).click().perform()
    tr = _wait(lambda: (v := browser.find_element("id", "in-tr").get_attribute("value")) != "0.9" and v,
               what="the slider to set Tr")  # fmt: skip
    expected = _json(capsys, "--tr", tr)
    _wait(lambda: _count(browser) == expected["under_actuated"], what=f"the counts for Tr = {tr}")
    assert _count(browser, "fully_actuated") == expected["fully_actuated"]
    assert _count(browser, "kinematic") == expected["kinematic"]
    browser.save_screenshot(str(SHOTS / "explorer-slider.png"))


def test_explorer_shows_bad_input_and_stays_up(browser, explorer, capsys):
    url, proc = explorer
    browser.get(url)
    _wait(lambda: _count(browser), what="the first evaluation")
    _set(browser, "pr", "abc")
    msg = _wait(lambda: browser.find_element("id", "message").text, what="the message")
    assert msg == "pr = 'abc' is not a number"
    browser.save_screenshot(str(SHOTS / "explorer-bad-input.png"))
    _set(browser, "pr", "1.5")
    _set(browser, "l", "1.2")  # out of range: the model's own message, as on the command line
    code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", "--l", "1.2")
    assert code == 2
    _wait(lambda: browser.find_element("id", "message").text in err, what="the range message")
    assert proc.poll() is None  # the server is up
    _set(browser, "l", "0.45")
    expected = _json(capsys, "--l", "0.45")
    _wait(lambda: _count(browser) == expected["under_actuated"], what="the counts after a good value")
    assert browser.find_element("id", "message").text == ""
    # The paper's counts belong to its grid: on the coarse one there is nothing to set beside ours.
    _set(browser, "l", "0.5")
    _wait(lambda: "no published counts" in browser.find_element("id", "counts-note").text, what="the note")
    assert "83,566" not in browser.find_element("id", "counts").text


def test_explorer_holds_the_object_of_its_box(browser, explorer, capsys):
    """Issue 40 item 5: the object box takes ``--object``'s text; the counts are the command line's
    for that object, the 3-D view draws the shape (its mesh, not the ball), a bad text is one line
    under the inputs, and emptying the box gives the ball back."""
    url, _ = explorer
    browser.get(url)
    ball = _wait(lambda: _count(browser), what="the first evaluation")
    spec = "box:sides=0.5/0.5/0.5,rounding=0.05"
    _set(browser, "object", spec)
    expected = _json(capsys, "--object", spec)
    assert expected["under_actuated"] != ball
    _wait(lambda: _count(browser) == expected["under_actuated"], what="the counts on the box")
    assert _count(browser, "kinematic") == expected["kinematic"]
    n = _wait(lambda: browser.execute_script(
        "const g = document.getElementById('views').querySelector('.js-plotly-plot');"
        "const t = g.data.find(d => d.name === 'object'); return t && t.type === 'mesh3d' ? t.x.length : 0;"),
        what="the object's mesh in the 3-D view")  # fmt: skip
    assert n > 300  # the box's surface mesh (a ball's unit sphere has far fewer vertices)
    browser.save_screenshot(str(SHOTS / "explorer-object.png"))
    _set(browser, "object", "box:sides=0.5/0.5/0.5,rounding=0.3")
    msg = _wait(lambda: browser.find_element("id", "message").text, what="the message")
    assert "rounding = 0.3 is outside the allowed range [0, 0.25]" in msg and "\n" not in msg
    from selenium.webdriver.common.keys import Keys

    box = browser.find_element("id", "in-object")
    box.send_keys(Keys.CONTROL, "a")
    box.send_keys(Keys.DELETE, Keys.TAB)  # an emptied box: the ball again
    _wait(lambda: _count(browser) == ball, what="the ball's counts again")


def test_published_designs_are_matched_exactly():
    import math

    from handsynth import HandDesign, ManipulationParams
    from handsynth.viz.explore import parse_inputs, published, show

    sym = HandDesign(Pr=1.5, l=0.5, Or=0.5, alpha=math.pi / 3, beta=math.pi / 3)
    case, same = published(sym, ManipulationParams(Kr=7, Tr=0.9))
    assert case.label == "symmetric" and same and (case.fa, case.ua) == (83566, 38749)
    assert published(sym, ManipulationParams(Kr=7, Tr=0.8)) == (case, False)
    # A rounded angle is another design: the boxes show pi/3, not 1.0472.
    near = HandDesign(Pr=1.5, l=0.5, Or=0.5, alpha=1.0472, beta=math.pi / 3)
    assert published(near, ManipulationParams(Kr=7, Tr=0.9)) == (None, False)
    assert show(math.pi / 3) == "pi/3" and show(0.1 + 0.2) == "0.3" and show(1.0472) == "1.0472"
    design, params = parse_inputs({"pr": "1.5", "l": "0.5", "or": "0.5", "alpha": "pi/3", "beta": show(math.pi / 3),
                                   "kr": "7", "tr": "0.9", "k2": "0.5", "mu": "0.7"})  # fmt: skip
    assert design == sym and params == ManipulationParams(Kr=7, Tr=0.9)


def test_results_browser_opens_a_sweep_and_loads_a_row(browser, explorer, explorer_results, client, capsys):
    from selenium.webdriver.common.keys import Keys

    from handsynth.sweep import run as sweep

    spec = {"sweep": {"name": "browse", "grid": "tiny", "outputs": ["counts"]},
            "fixed": {"alpha": "pi/3", "beta": "pi/3", "or": 0.5, "kr": 4},
            "axes": {"pr": [1.25, 1.4], "l": [0.45], "tr": [0.8]}}  # fmt: skip
    df = sweep(spec, explorer_results / "sw", client=client)
    url, proc = explorer
    browser.get(url)
    _wait(lambda: _count(browser), what="the first evaluation")
    box = browser.find_element("id", "folder")
    box.send_keys(str(explorer_results / "nothing-here"))
    browser.find_element("id", "open").click()
    _wait(lambda: "is not a sweep or optimize folder under the explorer's --results" in
          browser.find_element("id", "folder-message").text, what="the folder message")  # fmt: skip
    box.send_keys(Keys.CONTROL, "a")
    box.send_keys("sw")  # relative to the --results folder
    browser.find_element("id", "open").click()
    _wait(lambda: browser.find_element("id", "folder-message").text == f"{len(df)} rows", what="the table")
    cells = _wait(lambda: browser.find_elements("css selector", "#table td.dash-cell"), what="the cells")
    cells[len(df.columns) + 1].click()  # a cell of the second row
    _wait(lambda: browser.find_element("id", "in-pr").get_attribute("value") == "1.4", what="the row's Pr")
    assert browser.find_element("id", "in-kr").get_attribute("value") == "4"
    # The row is loaded with its grid (the sweep's tiny one, not the explorer's coarse one).
    code, out, err = run_cli(capsys, "workspace", "--grid", "tiny", "--pr", "1.4", "--l", "0.45", "--or", "0.5",
                             "--kr", "4", "--tr", "0.8", "--json")  # fmt: skip
    expected = json.loads(out)
    assert int(df[df.pr == 1.4].under_actuated.iloc[0]) == expected["under_actuated"]
    _wait(lambda: _count(browser) == expected["under_actuated"], what="the counts of the loaded row")
    browser.save_screenshot(str(SHOTS / "explorer-results.png"))
    assert proc.poll() is None


def test_uploaded_general_hand_file_is_evaluated(browser, explorer, capsys, tmp_path):
    from handsynth.hands.handfile import presets

    url, proc = explorer
    browser.get(url)
    first = _wait(lambda: _count(browser), what="the first evaluation")
    upload = _wait(lambda: browser.find_elements("css selector", "#upload input[type=file]"),
                   what="the upload's file input")[0]  # fmt: skip
    # Not a hand file: a message, the server up.
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"\xff\xfe not text")
    upload.send_keys(str(bad))
    _wait(lambda: "not a text (UTF-8) file" in browser.find_element("id", "message").text, what="the message")
    bad2 = tmp_path / "bad2.toml"  # another name: choosing the same file again fires no change
    bad2.write_text("[[finger]]\ngamma = 1\n")
    upload.send_keys(str(bad2))
    _wait(lambda: "hand:" in browser.find_element("id", "message").text, what="the hand-file message")
    assert proc.poll() is None
    upload.send_keys(str(presets()["ihy-general"]))
    _wait(lambda: "general hand ihy-general" in browser.find_element("id", "hand-note").text, what="the hand note")
    code, out, err = run_cli(capsys, "workspace", "--grid", "coarse", "--hand", "ihy-general", "--json")
    expected = json.loads(out)
    assert expected["under_actuated"] != first  # the upload changes what is evaluated
    _wait(lambda: _count(browser) == expected["under_actuated"], what="the counts of the uploaded hand")
    assert _count(browser, "kinematic") == expected["kinematic"]
    browser.save_screenshot(str(SHOTS / "explorer-upload.png"))
    # A shorthand file with its own joint limits: they apply, as on the command line.
    upload.send_keys(str(presets()["schunk-sdh2"]))
    _wait(lambda: "its joint limits apply" in browser.find_element("id", "hand-note").text, what="the limits note")
    code, out, err = run_cli(capsys, "workspace", "--grid", "coarse", "--hand", "schunk-sdh2", "--json")
    expected = json.loads(out)
    _wait(lambda: _count(browser, "kinematic") == expected["kinematic"], what="the counts with the file's limits")
    assert _count(browser) == expected["under_actuated"]
    assert proc.poll() is None


def test_html_page_colours_what_the_hand_holds(browser, tmp_path, capsys):
    """``--html --stability``: the holding button shows every under-actuated position in its
    class (stable / held by the servos / not held), the classes' orientation counts add up
    to the command line's stable and held counts, and the hover carries the margin."""
    page = tmp_path / "held.html"
    args = ("--stability", "--kp", "60")
    code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", *args, "--html", str(page))
    assert code == 0, err
    st = _json(capsys, *args)["stability"]
    browser.get(page.as_uri())
    _wait(lambda: browser.execute_script("return document.querySelector('.gtitle') !== null"), what="the plot")
    data = browser.execute_script(
        "return document.getElementById('handsynth-plot').data.map(function (d) {"
        "return {name: d.name, n: (d.customdata || []).length, visible: d.visible, custom: d.customdata,"
        " hover: d.hovertemplate || ''}; })"
    )
    hold = [d for d in data[13:16]]
    assert [d["name"].split(" (")[0] for d in hold] == ["stable under force control", "held by the servos",
                                                       "not held at this stiffness"]  # fmt: skip
    assert all(d["visible"] is False for d in hold)
    # Per position [k, stable, held, under, margin]: the orientation counts add up.
    rows = [r for d in hold for r in d["custom"]]
    assert sum(r[3] for r in rows) == st["equilibria"]
    assert sum(r[1] for r in rows) == st["stable"] and sum(r[2] for r in rows) == st["held"]
    assert all(r[2] == 0 for r in hold[2]["custom"]) and all(r[2] > 0 for r in hold[1]["custom"])
    assert "median force margin" in hold[1]["hover"]
    # The button shows them.
    browser.execute_script(
        "var b = Array.from(document.querySelectorAll('.updatemenu-button')).find("
        "function (e) { return e.textContent.indexOf('held (kp 60)') >= 0; });"
        "b.dispatchEvent(new MouseEvent('click', {bubbles: true}));"
    )
    _wait(lambda: browser.execute_script("return document.getElementById('handsynth-plot').data[14].visible === true"),
          what="the holding traces")  # fmt: skip
    assert browser.execute_script("return document.getElementById('handsynth-plot').data[2].visible") is False
    time.sleep(1.0)
    browser.save_screenshot(str(SHOTS / "html-page-held.png"))
    assert _errors(browser) == []
    # The title's three lines (the counts, the holding counts and how a position is classified)
    # clear the panels' titles (issue 28: the holding line was overprinted by the 3-D panel's).
    boxes = browser.execute_script(
        "function box(el) { var r = el.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; }"
        "var p = document.getElementById('handsynth-plot');"
        "return {title: box(p.querySelector('.gtitle')),"
        " subs: Array.from(p.querySelectorAll('.annotation-text')).map(box)};"
    )
    assert boxes["subs"] and not any(_overlap(boxes["title"], sub) for sub in boxes["subs"]), boxes
    text = browser.execute_script("return document.querySelector('#handsynth-plot .gtitle').textContent")
    assert "colours a position by its best orientation" in text


_BOXES = """
function box(el) { if (!el) return null; var r = el.getBoundingClientRect();
  return (r.width > 0 && r.height > 0) ? [r.left, r.top, r.right, r.bottom] : null; }
var q = function (s) { return document.querySelector(s); };
var subtitles = Array.from(document.querySelectorAll('#views .annotation-text')).map(box);
return {controls: box(q('#controls')), views: box(q('#views')), torque: box(q('#torque')),
        counts: box(q('#counts')), title: box(q('#views .gtitle')), buttons: box(q('#views .updatemenu-container')),
        legend: box(q('#views .legend')), x2title: box(q('#views .g-x2title')), sub1: subtitles[0], sub2: subtitles[1]};
"""


def _overlap(a, b) -> bool:
    """Two boxes ``[left, top, right, bottom]`` share more than a pixel's edge."""
    if a is None or b is None:
        return False
    return a[0] < b[2] - 1 and b[0] < a[2] - 1 and a[1] < b[3] - 1 and b[1] < a[3] - 1


@pytest.mark.parametrize("size", [(1280, 800), (1920, 1080)])
def test_explorer_panels_do_not_overlap(browser, explorer, size):
    """At 1,280 x 800 and 1,920 x 1,080 no two of the explorer's panels overlap: the inputs,
    the 3-D views, the torque plot, the counts; inside the figure the title and the view
    buttons, the two subplot titles, the legend and the section's x-axis title (issue 21)."""
    url, _ = explorer
    browser.set_window_size(*size)
    try:
        browser.get(url)
        _wait(lambda: _count(browser), what="the first evaluation")
        time.sleep(1.0)
        b = browser.execute_script(_BOXES)
        browser.save_screenshot(str(SHOTS / f"explorer-{size[0]}x{size[1]}.png"))
    finally:
        browser.set_window_size(1500, 1250)
    assert all(b[k] is not None for k in ("controls", "views", "title", "buttons", "legend", "sub1", "sub2")), b
    pairs = [("controls", "views"), ("controls", "torque"), ("counts", "views"), ("views", "torque"),
             ("title", "buttons"), ("sub1", "sub2"), ("legend", "x2title"), ("legend", "buttons"),
             ("buttons", "sub2"), ("title", "sub1")]  # fmt: skip
    bad = [(p, q) for p, q in pairs if _overlap(b[p], b[q])]
    assert not bad, (bad, b)


def test_explorer_moves_the_object_by_a_slider(browser, explorer):
    """In the page: grasp, then the t1 slider released right of its middle moves the object; the
    status names the steps and the stop, as the library does (issue 22)."""
    from selenium.webdriver.common.action_chains import ActionChains

    url, _ = explorer
    browser.get(url)
    _wait(lambda: _count(browser), what="the first evaluation")
    button = browser.find_element("id", "mv-start")
    browser.execute_script("arguments[0].scrollIntoView({block: 'center'});", button)
    button.click()
    _wait(lambda: "move a slider" in browser.find_element("id", "mv-status").text, what="the grasp")
    assert browser.find_element("id", "mv-label-0").text == "t1"
    assert browser.find_element("id", "mv-row-5").is_displayed()  # six inputs: every slider shown
    rail = browser.find_element("css selector", "#mv-0 .rc-slider-rail, #mv-0 .dash-slider-track, #mv-0")
    width = rail.size["width"]
    ActionChains(browser).move_to_element_with_offset(rail, width // 4, 0).click().perform()

    def moved() -> str:
        text = browser.find_element("id", "mv-status").text
        return text if "steps" in text else ""

    text = _wait(moved, what="the move")
    assert text.startswith("t1 +") and "the object moved" in text
    motion = browser.find_element("id", "motion")
    browser.execute_script("arguments[0].scrollIntoView({block: 'center'});", motion)
    # the path's figure drawn (its title is the stop), before the screenshot
    _wait(lambda: "stopped:" in motion.text or "the path's end" in motion.text, what="the moved hand drawn")
    browser.save_screenshot(str(SHOTS / "explorer-move.png"))


def test_explorer_shows_what_the_hand_reaches(browser, explorer):
    """In the page (issue 30 item 2): the reach button with an orientation set in the dexterous box
    draws the reached centres and the dexterous workspace, and the status counts them as
    ``handsynth reach --method lattice --dexterous`` does."""
    from handsynth import get_grid
    from handsynth import manipulate as mp
    from handsynth.design import SYMMETRIC_HAND

    url, _ = explorer  # on the coarse grid
    browser.get(url)
    _wait(lambda: _count(browser), what="the first evaluation")
    box = browser.find_element("id", "rc-dexterous")
    browser.execute_script("arguments[0].scrollIntoView({block: 'center'});", box)
    box.send_keys("tilt=22.5,spin=0\n")
    browser.find_element("id", "rc-run").click()
    status = _wait(lambda: browser.find_element("id", "rc-status").text if "positions" in
                   browser.find_element("id", "rc-status").text else "", what="the reach")  # fmt: skip
    r = mp.reachable(SYMMETRIC_HAND, grid=get_grid("coarse"), method="lattice", check=0)
    assert f"{r.n:,} lattice cells" in status and f"{r.dexterous(22.5, 0)['positions']:,} positions" in status
    names = browser.execute_script("return document.getElementById('reach').querySelector('.js-plotly-plot')"
                                   "._fullData.map(t => t.name)")  # fmt: skip
    assert any(n.startswith("dexterous") for n in names) and "start" in names
    browser.execute_script("document.getElementById('reach').scrollIntoView({block: 'center'});")
    time.sleep(0.5)
    browser.save_screenshot(str(SHOTS / "explorer-reach.png"))
    assert _errors(browser) == []
