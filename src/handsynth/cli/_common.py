"""What the commands share: the one-line parser, number and range types, progress option."""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Iterator
from typing import Any

from ..design import RENAMED
from ..expr import parse_number

__all__ = ["Parser", "HelpFormatter", "EXIT_USAGE", "EXIT_INTERRUPTED", "number", "number_range", "count", "quantity",
           "KP_UNITS_HELP",
           "add_progress", "add_renamed",
           "Interrupted", "resumable"]  # fmt: skip

EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Help that shows each option's default once: not where the text already says it, and
    not for options whose default is None (the text says what then happens)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if "(default" in text or action.default is None or action.default is argparse.SUPPRESS:
            return text
        if isinstance(action, argparse._StoreTrueAction | argparse._StoreFalseAction):
            return text  # a flag's "default: True" reads as if the flag were on (--no-plots)
        return super()._get_help_string(action)


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see --help)\n")


class _Renamed(argparse.Action):
    """An option that was renamed: using it is a one-line error naming the new one."""

    def __init__(self, option_strings, dest, new: str, **kwargs):
        super().__init__(option_strings, dest, nargs="?", help=argparse.SUPPRESS, **kwargs)
        self.new = new

    def __call__(self, parser, namespace, values, option_string=None):
        parser.error(f"{option_string} is now {self.new} (docs/glossary.md: one name per quantity)")


def add_renamed(group: Any, option: str) -> None:
    """Refuse every old spelling of ``option`` (``--kp``) that :data:`handsynth.design.RENAMED`
    lists (the dashed form of each old key) with one line that names ``option``."""
    for old, new in RENAMED.items():
        if "--" + new.replace("_", "-") == option:
            flag = "--" + old.replace("_", "-")
            group.add_argument(flag, action=_Renamed, new=option, dest=f"_renamed_{old}")


def number(text: str) -> float:
    """An argparse type: a number or a ``pi`` expression (``pi/3``, ``-pi/6``)."""
    try:
        return parse_number(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


KP_UNITS_HELP = (
    "Or in SI: N/mm (or N/m) of tendon through the pulley radius, or N m/rad of a joint-1 motor "
    "through k2 (220N/mm, 50Nm/rad; issue 39 item 32)"
)
"""What a servo stiffness option's help says about its units."""


def quantity(units: Any):
    """An argparse type: a number (the model's units: a float back), or a number with one of
    ``units``' units (``6mm``, ``220N/mm``: the text back, for the command to convert once it
    knows the hand's finger length, k2 and pulley radius; :mod:`handsynth.hands.units`)."""
    from ..design import ParameterError
    from ..hands.units import split_unit

    def parse(text: str) -> float | str:
        try:
            body, unit = split_unit(text, units)
        except ParameterError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        value = number(body)
        return value if unit is None else text

    return parse


def number_range(text: str) -> tuple[float, float]:
    """An argparse type: ``LO,HI``."""
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"{text[:60]!r} is not a range LO,HI")
    lo, hi = (number(p) for p in parts)
    return lo, hi


def count(lowest: int):
    """An argparse type: a whole number >= ``lowest``."""

    def parse(text: str) -> int:
        try:
            if len(text) > 18:
                raise ValueError
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text[:60]!r} is not a whole number") from None
        if value < lowest:
            raise argparse.ArgumentTypeError(f"{value} is outside the allowed range [{lowest}, inf)")
        return value

    return parse


def add_workers(parser) -> None:
    """``--workers``: local Dask worker processes (sweep, optimize)."""
    parser.add_argument(
        "--workers",
        type=count(1),
        default=None,
        help="local worker processes (default: one a core); with fewer, each task shares the cores as a "
        "population of designs (handsynth.engines.evaluate_population)",
    )


def add_progress(parser) -> None:
    parser.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bar on stderr (default: when stderr is a terminal)",
    )


class Interrupted(KeyboardInterrupt):
    """Ctrl-C in a resumable job; the message says what was kept and how to resume."""


@contextlib.contextmanager
def resumable(command: str, hint: str, bar: Any, client: Any = None) -> Iterator[None]:
    """Run a resumable job (``sweep``, ``optimize``): on Ctrl-C print ``hint`` and raise
    :class:`Interrupted` (exit code 130); always close the progress bar and the client."""
    try:
        yield
    except KeyboardInterrupt:
        bar.close()
        print(f"handsynth {command}: interrupted; {hint}", file=sys.stderr)
        raise Interrupted from None
    finally:
        bar.close()
        if client is not None:
            client.close()
