"""The optional extras (``pip install 'handsynth[viz]'`` & co.): what is missing, and the one message."""

from __future__ import annotations

import importlib.util

from .design import ParameterError

__all__ = ["missing", "require"]


def missing(*modules: str) -> list[str]:
    """The modules of ``modules`` that are not installed (none imported)."""
    return [m for m in modules if importlib.util.find_spec(m) is None]


def require(purpose: str, extra: str, *modules: str) -> None:
    """Raise :class:`ParameterError` in one line when ``purpose`` lacks a module of its extra."""
    gone = missing(*modules)
    if gone:
        raise ParameterError(f"{purpose} needs {', '.join(gone)}: pip install 'handsynth[{extra}]' "
                             "(make test installs it)")  # fmt: skip
