"""Explorer latency (issue 12): a changed input -> the new plot drawn, in a real browser.

Starts ``handsynth explore`` on the paper grid, opens it in headless Chromium (Selenium,
Debian's chromium and chromium-driver; software WebGL), and changes the transmission ratio
N times, as a released slider does (the same callback). For each change it times, in the
page, from the change to Plotly's ``plotly_afterplot`` of the 3-D figure with the new data
(``end to end``), and separately the server's part (the evaluation, views and figures,
timed in the same process by calling the update directly, ``server``). Prints p50 and p95.

Usage::

    python benchmarks/bench_explore.py [--n 30] [--grid paper]
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import socket
import subprocess
import sys
import time
import urllib.request

import numpy as np


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def server_side(n: int, grid: str, kp: float | None = None) -> np.ndarray:
    """The update's work without the browser: evaluation, views, figures, JSON; with ``kp``,
    the holding view too (the explorer's kp box filled)."""
    import plotly.io as pio

    from handsynth.design import HandDesign, ManipulationParams, ModelOptions
    from handsynth.viz.explore import evaluate_design

    design = HandDesign(Pr=1.5, l=0.5, Or=0.5)
    evaluate_design(design, ManipulationParams(), grid, ModelOptions(), kp)  # compile / warm
    out = []
    for tr in np.linspace(0.6, 1.2, n):
        t0 = time.perf_counter()
        res = evaluate_design(design, ManipulationParams(Kr=7, Tr=float(tr)), grid, ModelOptions(), kp)
        pio.to_json(res["figure"])
        pio.to_json(res["torque"])
        out.append(time.perf_counter() - t0)
    return np.array(out)


def end_to_end(n: int, grid: str) -> np.ndarray:
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.keys import Keys

    port = _free_port()
    proc = subprocess.Popen([sys.executable, "-m", "handsynth", "explore", "--port", str(port), "--grid", grid],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    url = f"http://127.0.0.1:{port}/"
    opts = Options()
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1500,1250",
                "--use-gl=swiftshader", "--enable-unsafe-swiftshader"):  # fmt: skip
        opts.add_argument(arg)
    opts.binary_location = shutil.which("chromium") or "chromium"
    driver = webdriver.Chrome(service=Service(shutil.which("chromedriver") or "chromedriver"), options=opts)
    try:
        for _ in range(240):
            try:
                with urllib.request.urlopen(url, timeout=2):
                    break
            except OSError:
                time.sleep(0.5)
        driver.get(url)

        def update_id():
            return driver.execute_script("var e = document.getElementById('update-id'); return e && e.textContent")

        for _ in range(240):
            if update_id():
                break
            time.sleep(0.25)
        driver.execute_script(
            "var gd = document.querySelector('#views .js-plotly-plot');"
            "gd.on('plotly_afterplot', function () { window.__t1 = performance.now(); });"
            "new MutationObserver(function () { window.__tid = performance.now(); })"
            ".observe(document.getElementById('update-id'), {childList: true, characterData: true, subtree: true});"
        )
        answered = []
        out = []
        box = driver.find_element("id", "in-tr")
        for k, tr in enumerate(np.linspace(0.6, 1.2, n)):
            before = update_id()
            box.send_keys(Keys.CONTROL, "a")
            box.send_keys(f"{tr:.4f}")
            driver.execute_script("window.__t1 = null; window.__t0 = performance.now();")
            box.send_keys(Keys.TAB)
            t_end = time.monotonic() + 30
            while time.monotonic() < t_end:
                done = driver.execute_script("return window.__t1 !== null && window.__t1 > window.__t0")
                if update_id() != before and done:
                    break
                time.sleep(0.01)
            else:
                raise RuntimeError(f"change {k} (Tr {tr:.4f}) did not redraw within 30 s")
            out.append(driver.execute_script("return (window.__t1 - window.__t0) / 1000"))
            answered.append(driver.execute_script("return (window.__tid - window.__t0) / 1000"))
        a = np.array(answered)
        print(f"  of which the answer in the page (request, server, response): p50 {np.percentile(a, 50):.3f} s, "
              f"p95 {np.percentile(a, 95):.3f} s; the rest is Plotly drawing the figures")  # fmt: skip
        return np.array(out)
    finally:
        driver.quit()
        proc.terminate()
        proc.wait(timeout=20)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=30)
    ap.add_argument("--grid", default="paper")
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; grid {args.grid}")
    s = server_side(args.n, args.grid)
    print(f"server (evaluate + views + figures + JSON), {args.n} changes: p50 {np.percentile(s, 50):.3f} s, "
          f"p95 {np.percentile(s, 95):.3f} s, max {s.max():.3f} s")  # fmt: skip
    h = server_side(args.n, args.grid, kp=100.0)
    print(f"  the same with the holding view (kp box 100): p50 {np.percentile(h, 50):.3f} s, "
          f"p95 {np.percentile(h, 95):.3f} s")  # fmt: skip
    e = end_to_end(args.n, args.grid)
    print(f"end to end in headless Chromium (change -> new 3-D plot drawn), {args.n} changes: "
          f"p50 {np.percentile(e, 50):.3f} s, p95 {np.percentile(e, 95):.3f} s, max {e.max():.3f} s")  # fmt: skip


if __name__ == "__main__":
    main()
