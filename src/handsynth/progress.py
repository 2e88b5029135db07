"""A small progress bar for long work, written to standard error."""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["ProgressBar", "stage"]


class ProgressBar:
    """``label [#####.....]  45%  1.2M/s  ETA 3s`` on one line, redrawn at most 10 times a second.

    Parameters
    ----------
    label : str
    unit : str
        What is counted, e.g. ``poses``.
    enabled : bool or None
        Draw at all; ``None`` draws when the stream is a terminal.
    stream : text stream
        Default ``sys.stderr``.
    """

    def __init__(self, label: str, unit: str = "", *, enabled: bool | None = None, stream: TextIO | None = None):
        self.label = label
        self.unit = unit
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.t0 = time.perf_counter()
        self._last = 0.0
        self._drawn = False

    def __call__(self, done: int, total: int | None) -> None:
        """Report ``done`` of ``total``; ``total`` None (not known yet, e.g. a search's first level)
        draws the count and the rate and no ETA rather than a guess that recedes."""
        if not self.enabled:
            return
        now = time.perf_counter()
        if (total is None or done < total) and now - self._last < 0.1:
            return
        self._last = now
        elapsed = max(now - self.t0, 1e-9)
        if total is None:
            self.stream.write(f"\r{self.label}  {done:,} {self.unit} so far  {_human(done / elapsed)}/s  "
                              "(total not known yet)   ")  # fmt: skip
            self.stream.flush()
            self._drawn = True
            return
        frac = done / total if total else 1.0
        rate = done / elapsed
        eta = (total - done) / rate if rate > 0 else float("inf")
        width = 24
        bar = "#" * int(frac * width) + "." * (width - int(frac * width))
        self.stream.write(
            f"\r{self.label} [{bar}] {frac:4.0%}  {done:,}/{total:,} {self.unit}  "
            f"{_human(rate)}/s  ETA {_seconds(eta)}   "
        )
        self.stream.flush()
        self._drawn = True

    def stage(self, label: str, unit: str) -> None:
        """Start counting another stage of the same job: the line drawn so far ends, and the next
        is ``label`` in ``unit`` with its own rate and ETA (a lattice's rounds, then its check's
        cells: issue 39 item 16)."""
        self.close()
        self.label, self.unit = label, unit
        self.t0 = time.perf_counter()
        self._last = 0.0

    def close(self) -> None:
        """End the line, if anything was drawn."""
        if self._drawn:
            self.stream.write("\n")
            self.stream.flush()
            self._drawn = False


def _human(x: float) -> str:
    for unit, scale in (("G", 1e9), ("M", 1e6), ("k", 1e3)):
        if x >= scale:
            return f"{x / scale:.1f}{unit}"
    return f"{x:.0f}"


def _seconds(s: float) -> str:
    if s == float("inf"):
        return "?"
    if s < 60:
        return f"{s:.0f}s"
    return f"{int(s // 60)}m{int(s % 60):02d}s"


def stage(progress, label: str, unit: str) -> None:
    """Tell a progress callable that supports stages (:meth:`ProgressBar.stage`) what it counts
    next; a plain ``progress(done, total)`` callable just gets the counts."""
    if progress is not None and hasattr(progress, "stage"):
        progress.stage(label, unit)
