"""Where a first run's compile time goes (issue 13): each kernel's first call, uncached and cached.

Runs a fresh Python process with an empty ``NUMBA_CACHE_DIR``, wraps the fast engine's
kernel calls to time each one's first call (compile + a tiny-grid run), and evaluates one
design as ``handsynth workspace`` does; then the same with the cache it left.

Usage::

    python benchmarks/bench_compile.py
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import tempfile

_CHILD = r"""
import json, time
t0 = time.perf_counter()
from handsynth.engines import fast_engine
from handsynth.engines import _numba_cache as nc
t_import = time.perf_counter() - t0
first = {}
real = nc.call
def timed(kernel, *args, **kwargs):
    name = getattr(kernel, "__name__", repr(kernel))
    t = time.perf_counter()
    out = real(kernel, *args, **kwargs)
    first.setdefault(name, time.perf_counter() - t)
    return out
fast_engine.call = timed
t1 = time.perf_counter()
fast_engine.warm_up()
print(json.dumps({"import": t_import, "warm_up": time.perf_counter() - t1, "kernels": first}))
"""


def _run(cache: str) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    out = subprocess.run([sys.executable, "-c", _CHILD], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory() as cache:
        for label in ("uncached", "cached"):
            r = _run(cache)
            parts = ", ".join(f"{k} {v:.2f} s" for k, v in r["kernels"].items())
            print(f"{label}: import {r['import']:.2f} s, compile + first call {r['warm_up']:.2f} s ({parts})")


if __name__ == "__main__":
    main()
