"""The compiled-kernel cache: a read-only install falls back to a per-user folder, and a
corrupt cache entry is compiled again, each with one line instead of a traceback."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import handsynth

PACKAGE = Path(handsynth.__file__).resolve().parent


def _can_bind_read_only() -> bool:
    if shutil.which("unshare") is None or os.geteuid() != 0:
        return False
    probe = subprocess.run(["unshare", "-m", "sh", "-c", f"mount --bind {PACKAGE} {PACKAGE} && "
                            f"mount -o remount,bind,ro {PACKAGE}"], capture_output=True)  # fmt: skip
    return probe.returncode == 0


needs_ro = pytest.mark.skipif(not _can_bind_read_only(), reason="needs root and mount namespaces (unshare -m)")


def _workspace_read_only(tmp: Path) -> subprocess.CompletedProcess:
    """``handsynth workspace`` with the package folder mounted read-only and no writable
    home, as in a Docker image run as a normal user."""
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME")}
    env.update(HOME=str(PACKAGE / "data"), TMPDIR=str(tmp))
    cmd = (
        f"mount --bind {PACKAGE} {PACKAGE} && mount -o remount,bind,ro {PACKAGE} && "
        f"exec {sys.executable} -m handsynth workspace --grid tiny --json"
    )
    return subprocess.run(["unshare", "-m", "sh", "-c", cmd], capture_output=True, text=True, env=env, cwd=tmp,
                          timeout=600)  # fmt: skip


@needs_ro
def test_read_only_install_then_corrupt_cache(tmp_path):
    first = _workspace_read_only(tmp_path)
    assert first.returncode == 0, first.stderr
    assert "Traceback" not in first.stderr
    folder = tmp_path / f"handsynth-numba-{os.getuid()}"
    assert f"the package folder is read-only; caching the compiled kernels in {folder}" in first.stderr
    assert first.stderr.count("compiling the fast engine's kernels") == 1  # a fresh cache: compiled
    counts = json.loads(first.stdout)
    index = list(folder.rglob("fast_kernels.kinematic_index-*.nbi"))
    assert len(index) == 1
    # A truncated index (a full disk, a killed process): the kernel is compiled again.
    index[0].write_bytes(index[0].read_bytes()[:20])
    second = _workspace_read_only(tmp_path)
    assert second.returncode == 0, second.stderr
    assert "the compiled-kernel cache of kinematic_index could not be read (UnpicklingError)" in second.stderr
    assert "the package folder is read-only" not in second.stderr  # said once, when the folder was made
    assert json.loads(second.stdout)["under_actuated"] == counts["under_actuated"]
    for line in second.stderr.strip().splitlines():
        assert line.startswith("handsynth: ")
    third = _workspace_read_only(tmp_path)  # every kernel in the cache: loaded, and silent about it
    assert third.returncode == 0 and "compiling" not in third.stderr, third.stderr


def test_numba_cache_dir_is_honoured(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    code = "from handsynth.engines._numba_cache import cache_dir; print(cache_dir())"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert out.stdout.strip() == str(tmp_path)


def test_the_compile_notice_comes_with_a_compile_only(monkeypatch, capsys):
    import time

    import numba

    from handsynth.engines import fast_engine as fe

    fe.warm_up()  # compiled (on a fresh machine, with the notice) or loaded
    capsys.readouterr()
    fe.warm_up()
    assert capsys.readouterr().err == ""  # loaded: silent
    real = fe.evaluate

    def slow(*args, **kwargs):  # a slow load from the cache (a busy disk): still no compile
        time.sleep(2.5)
        return real(*args, **kwargs)

    monkeypatch.setattr(fe, "evaluate", slow)
    fe.warm_up()
    assert capsys.readouterr().err == ""

    def compiles(*args, **kwargs):  # a real compile, however short: Numba's compiler runs
        numba.njit(lambda x: x * 3 + 1)(2)
        return real(*args, **kwargs)

    monkeypatch.setattr(fe, "evaluate", compiles)
    fe.warm_up()
    err = capsys.readouterr().err
    assert err.count("compiling the fast engine's kernels") == 1 and f"about {fe.COMPILE_SECONDS} s" in err
    fe.warm_up(notice=False)
    assert capsys.readouterr().err == ""


def test_a_dependent_kernels_cache_older_than_fast_kernels_is_dropped(tmp_path):
    """The stability and manipulation kernels inline fast_kernels' helpers; Numba would load their
    cache after fast_kernels.py changed (it keys a cache to its own file only), with the old layout
    of the packed geometry. Their cache files older than fast_kernels.py are removed first."""
    import os

    from handsynth.engines._numba_cache import _drop_stale

    dep = tmp_path / "fast_kernels.py"
    dep.write_text("# helpers\n")
    old = [
        tmp_path / "manipulation_kernels.linearize-22.py311.nbi",
        tmp_path / "manipulation_kernels.linearize-22.py311.1.nbc",
    ]
    for f in old:
        f.write_bytes(b"x")
        os.utime(f, (1.0, 1.0))  # written long before the helpers changed
    fresh = tmp_path / "stability_kernels.stability-358.py311.nbi"
    fresh.write_bytes(b"x")
    other = tmp_path / "manipulation_kernels.linearize-22.py311.nbi.txt"
    other.write_bytes(b"x")
    os.utime(other, (1.0, 1.0))
    removed = _drop_stale(tmp_path, "manipulation_kernels", dep)
    assert sorted(removed) == sorted(f.name for f in old)
    assert not any(f.exists() for f in old) and other.exists()
    assert _drop_stale(tmp_path, "stability_kernels", dep) == [] and fresh.exists()  # newer than the helpers
