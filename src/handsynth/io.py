"""Files written so that a result is either all there or not there at all.

:func:`atomic_path` writes beside the target and renames, with the mode an ordinary
``open()`` would give (``0666`` less the umask, not the temporary file's ``0600``).
:func:`check_output_file` and :func:`check_output_dir` test a target before any work is
done, so that a computation never ends in a path it cannot write.
"""

from __future__ import annotations

import contextlib
import errno
import math
import os
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

from .design import ParameterError

__all__ = [
    "json_safe",
    "atomic_path",
    "write_text_atomic",
    "check_output_file",
    "check_output_dir",
    "default_mode",
    "read_toml",
    "parse_toml",
    "input_path",
    "MAX_TOML_BYTES",
]

_UMASK_LOCK = threading.Lock()


def default_mode() -> int:
    """The mode a new file gets from ``open()``: ``0o666`` less the process umask."""
    with _UMASK_LOCK:  # reading the umask means setting it: keep other threads out
        mask = os.umask(0o022)
        os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    The file gets :func:`default_mode`. On an exception (Ctrl-C and a full disk included)
    the temporary file is removed and ``path`` is left as it was.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=target.suffix, dir=target.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, default_mode())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def _probe_dir(folder: Path, what: str) -> None:
    """Create and remove a file in ``folder``; :class:`ParameterError` if it cannot be written."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=".handsynth-probe.", dir=folder)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise ParameterError(f"{what} = {str(folder)!r} cannot be written: {exc.strerror or exc}") from None


def check_output_file(path: str | os.PathLike[str], what: str, suffixes: tuple[str, ...] = ()) -> Path:
    """Check, before any work, that ``path`` can be written as a file.

    Parameters
    ----------
    path : the target file.
    what : the name of the option or parameter, for the message (``--plot``).
    suffixes : allowed endings, lower case with the dot (``(".png", ".pdf")``); empty: any.

    Raises
    ------
    ParameterError
        The path is empty, has another ending, is a directory, lies under a file, or its
        folder cannot be created or written.
    """
    text = os.fspath(path)
    if not text.strip():
        raise ParameterError(f"{what} = {text!r} is empty; give a file name")
    p = Path(text)
    if p.is_dir():
        raise ParameterError(f"{what} = {text!r} is a directory; give a file name")
    if suffixes and p.suffix.lower() not in suffixes:
        raise ParameterError(f"{what} = {text!r} must end in {' or '.join(suffixes)}")
    _make_folder(p.parent, text, what, f"cannot create {str(p.parent)!r}")
    return p


def check_output_dir(path: str | os.PathLike[str], what: str) -> Path:
    """Check, before any work, that ``path`` is (or can be created as) a writable folder.

    The folder is created. Raises :class:`ParameterError` when the path is empty, is a
    file, lies under a file, or cannot be created or written.
    """
    text = os.fspath(path)
    if not text.strip():
        raise ParameterError(f"{what} = {text!r} is empty; give a folder")
    p = Path(text)
    if p.exists() and not p.is_dir():
        raise ParameterError(f"{what} = {text!r} is a file, not a folder")
    _make_folder(p, text, what, "cannot be created")
    return p


def _make_folder(folder: Path, text: str, what: str, failure: str) -> None:
    """Create ``folder`` (for the target ``text`` of option ``what``) and probe it."""
    for up in (folder, *folder.parents):
        if up.exists():
            if not up.is_dir():
                raise ParameterError(f"{what} = {text!r} lies under {str(up)!r}, which is a file")
            break
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        sep = ": " if failure.startswith("cannot create") else " "
        raise ParameterError(f"{what} = {text!r}{sep}{failure}: {exc.strerror or exc}") from None
    _probe_dir(folder, what)


def describe_os_error(exc: OSError) -> str:
    """One line for an operating-system error while writing results."""
    where = f" {exc.filename!r}" if exc.filename else ""
    if exc.errno == errno.ENOSPC:
        return f"cannot write{where}: no space left on the device (nothing half-written was kept)"
    return f"cannot access{where}: {exc.strerror or exc}"


MAX_TOML_BYTES = 4 * 1024 * 1024
"""The largest hand file or spec read (4 MiB; the shipped ones are under 4 KiB)."""


def parse_toml(text: str, what: str, where: str, error: type[ParameterError] = ParameterError) -> dict:
    """A TOML text's table, or ``error`` in one line (``what: WHERE ...``) for bad TOML, arrays
    or tables nested too deeply for the parser, or a value Python cannot read (an integer
    literal past its 4,300-digit limit)."""
    import tomllib

    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{what}: {where} is not valid TOML: {exc}") from None
    except RecursionError:
        raise error(f"{what}: {where} nests arrays or tables too deeply to read") from None
    except ValueError as exc:
        raise error(f"{what}: {where}: a value cannot be read: {str(exc).splitlines()[0]}") from None


def input_path(name_or_path: str | Path, what: str, error: type[ParameterError] = ParameterError) -> Path:
    """``name_or_path`` as a path, or ``error`` in one line for an empty one (``Path("")`` is
    ``.``, the current folder, which would otherwise be reported as a directory)."""
    if isinstance(name_or_path, str) and not name_or_path.strip():
        raise error(f"{what}: the path is empty; give a TOML file")
    return Path(name_or_path)


def read_toml(path: Path, what: str, error: type[ParameterError] = ParameterError) -> dict:
    """A TOML file's table, or ``error`` in one line (``what: ...``) for a folder, anything
    but a regular file (a device such as ``/dev/zero``, a FIFO: never opened), a file over
    :data:`MAX_TOML_BYTES`, one that is not UTF-8 or not readable, and whatever
    :func:`parse_toml` refuses."""
    import stat

    text = str(path)
    try:
        st = path.stat()
        if stat.S_ISDIR(st.st_mode):
            raise error(f"{what}: {text!r} is a directory, not a TOML file")
        if not stat.S_ISREG(st.st_mode):
            raise error(f"{what}: {text!r} is not a regular file (a device, FIFO or socket); give a TOML file")
        if st.st_size > MAX_TOML_BYTES:
            raise error(f"{what}: {text!r} is {st.st_size:,} bytes; a TOML file here is at most {MAX_TOML_BYTES:,}")
        with path.open("rb") as f:
            data = f.read(MAX_TOML_BYTES + 1)
        if len(data) > MAX_TOML_BYTES:  # it grew since the stat
            raise error(f"{what}: {text!r} is over {MAX_TOML_BYTES:,} bytes, the most a TOML file here may be")
        body = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{what}: {text!r} is not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise error(f"{what}: {text!r} cannot be read: {exc.strerror or exc}") from None
    return parse_toml(body, what, text, error)


def _finite(x: object) -> float | None:
    """JSON has no NaN or inf: an undefined value (an empty workspace's centroid) or an
    unbounded joint limit is null."""
    v = float(x)  # type: ignore[arg-type]
    return v if math.isfinite(v) else None


def json_safe(obj: object) -> object:
    """``obj`` with numpy scalars made plain and non-finite floats made null."""
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_safe(v) for v in obj]
    if isinstance(obj, bool | int | str) or obj is None:
        return obj
    return _finite(obj)
