"""Where the fast engine's compiled kernels are cached, and what happens when that fails.

Numba caches compiled kernels beside the module (``engines/__pycache__``). That folder is
read-only in many installs (a Docker image run as a normal user, conda environments, HPC
modules), and a cache file can be truncated by a full disk or a killed process. Here:

- ``NUMBA_CACHE_DIR``, when set, is honoured as Numba honours it;
- else, when the package folder cannot be written, the kernels are cached in a per-user
  folder, ``$XDG_CACHE_HOME/handsynth/numba`` (``~/.cache/handsynth/numba``), or, when the
  home folder cannot be written either, in ``$TMPDIR/handsynth-numba-UID``; one line on
  stderr says which;
- a cache entry that cannot be read is removed and the kernel compiled again, with one
  line on stderr, instead of failing on every call.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

__all__ = [
    "kernels",
    "stability_kernels",
    "manipulation_kernels",
    "rolling_kernels",
    "object_kernels",
    "call",
    "cache_dir",
    "compile_notice",
]

_STATE: dict[str, Any] = {}


def _say(message: str) -> None:
    print(f"handsynth: {message}", file=sys.stderr, flush=True)


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
    except OSError:
        return False
    return True


def _user_cache() -> list[Path]:
    xdg = os.environ.get("XDG_CACHE_HOME")
    out = []
    if xdg:
        out.append(Path(xdg) / "handsynth" / "numba")
    home = Path(os.path.expanduser("~"))
    if str(home) not in ("~", "", "/"):
        out.append(home / ".cache" / "handsynth" / "numba")
    uid = os.getuid() if hasattr(os, "getuid") else "user"
    out.append(Path(tempfile.gettempdir()) / f"handsynth-numba-{uid}")
    return out


def _configure() -> None:
    """Choose the cache folder before the kernels module is imported (Numba picks it then)."""
    import numba

    if os.environ.get("NUMBA_CACHE_DIR"):
        _STATE["dir"] = os.environ["NUMBA_CACHE_DIR"]
        return
    in_tree = Path(__file__).resolve().parent / "__pycache__"
    if _writable(in_tree):
        _STATE["dir"] = str(in_tree)
        return
    for folder in _user_cache():
        new = not folder.exists()
        if _writable(folder):
            numba.config.CACHE_DIR = str(folder)
            _STATE["dir"] = str(folder)
            if new:  # said once, when the folder is made
                _say(f"the package folder is read-only; caching the compiled kernels in {folder}")
            return
    # Nothing writable at all: compile in memory every time rather than fail.
    _STATE["dir"] = None
    _say("no writable folder for the kernel cache; the kernels will be compiled at every start")


def kernels():
    """The ``fast_kernels`` module, its cache folder chosen first."""
    if "module" not in _STATE:
        _configure()
        if _STATE["dir"] is None:
            import numba

            numba.config.DISABLE_CACHING = True  # pragma: no cover - exotic read-only systems
        if _STATE["dir"] is not None:
            _drop_stale(Path(_STATE["dir"]), "fast_kernels", *_dependencies("fast_kernels"))
        from . import fast_kernels

        _STATE["module"] = fast_kernels
    return _STATE["module"]


def stability_kernels():
    """The ``stability_kernels`` module (the fast engine's stability), its cache folder chosen first."""
    return _submodule("stability_kernels")


def manipulation_kernels():
    """The ``manipulation_kernels`` module (the manipulation solver's), its cache folder chosen first."""
    return _submodule("manipulation_kernels")


def rolling_kernels():
    """The ``rolling_kernels`` module (the fast engine's holding with rolling pads), its cache folder chosen first."""
    return _submodule("rolling_kernels")


def object_kernels():
    """The ``object_kernels`` module (the object shapes' compiled twin), its cache folder chosen first."""
    return _submodule("object_kernels")


def _submodule(name: str):
    if name not in _STATE:
        kernels()
        import importlib

        if _STATE["dir"] is not None:
            _drop_stale(Path(_STATE["dir"]), name, *_dependencies(name))

        _STATE[name] = importlib.import_module(f"{__package__}.{name}")
    return _STATE[name]


_COMPILED_WITH = {
    "fast_kernels": ("pose_kernel",),
    "stability_kernels": ("pose_kernel", "fast_kernels"),
    "manipulation_kernels": ("pose_kernel",),
    "rolling_kernels": ("pose_kernel", "fast_kernels", "stability_kernels"),
    "object_kernels": ("object_kernels",),
}
"""The kernel modules whose helpers each kernel module compiles into its own code."""


def _dependencies(name: str) -> list[Path]:
    return [Path(__file__).with_name(f"{dep}.py") for dep in _COMPILED_WITH[name]]


def _drop_stale(folder: Path, name: str, *dependencies: Path) -> list[str]:
    """Remove ``name``'s cache files older than any of ``dependencies``; returns the names removed.

    Numba keys a cached kernel to its own module's source file only: the kernels inline the
    pose routine (``pose_kernel``) and the stability kernel ``fast_kernels``' helpers, and a
    cache written before those changed would still load, with the old contact model or the old
    layout of ``geo``. Where a dependency is newer than a kernel module's cache files, they are
    dropped and the kernels compiled again."""
    try:
        stamp = max(dep.stat().st_mtime for dep in dependencies)
        stale = [f for f in folder.glob(f"{name}.*") if f.suffix in (".nbi", ".nbc") and f.stat().st_mtime < stamp]
    except OSError:
        return []
    return _unlink(stale)


def _unlink(files) -> list[str]:
    """Remove each of ``files`` that can be removed; returns the names removed."""
    removed = []
    for f in files:
        try:
            f.unlink()
            removed.append(f.name)
        except OSError:
            pass
    return removed


def cache_dir() -> str | None:
    """The folder the kernels are cached in (None: not cached)."""
    kernels()
    return _STATE["dir"]


def _from_cache(exc: BaseException) -> bool:
    """Whether ``exc`` was raised while Numba read its cache."""
    tb = exc.__traceback__
    while tb is not None:
        if tb.tb_frame.f_code.co_filename.endswith(os.path.join("numba", "core", "caching.py")):
            return True
        tb = tb.tb_next
    return False


def _purge(dispatcher) -> list[str]:
    """Remove the cache files of ``dispatcher``'s module; returns the names removed."""
    cache = getattr(dispatcher, "_cache", None)
    folder = getattr(cache, "_cache_path", None)
    if folder is None:
        return []
    stem = Path(dispatcher.py_func.__code__.co_filename).stem
    return _unlink(f for f in Path(folder).glob(f"{stem}.{dispatcher.py_func.__qualname__}-*")
                   if f.suffix in (".nbi", ".nbc"))  # fmt: skip


def call(dispatcher, *args):
    """Call a kernel; if its cache entry cannot be read, remove it and compile again."""
    try:
        return dispatcher(*args)
    except Exception as exc:
        if not _from_cache(exc):
            raise
        removed = _purge(dispatcher)
        _say(
            f"the compiled-kernel cache of {dispatcher.py_func.__name__} could not be read "
            f"({type(exc).__name__}); removed {len(removed)} cache file(s) and compiling again"
        )
        return dispatcher(*args)


@contextlib.contextmanager
def compile_notice(what: str, seconds: float):
    """Within: a kernel that really compiles says so on stderr, once (``handsynth: compiling
    WHAT (first run only, about SECONDS s) ...``). The notice is sent by the first pass of
    Numba's compiler (its ``numba:run_pass`` event), which a load from the cache never runs,
    however slow."""
    from numba.core import event

    class Notice(event.Listener):
        said = False

        def on_start(self, ev: event.Event) -> None:
            if not self.said:
                self.said = True
                _say(f"compiling {what} (first run only, about {seconds:g} s) ...")

        def on_end(self, ev: event.Event) -> None:
            pass

    with event.install_listener("numba:run_pass", Notice()):
        yield
