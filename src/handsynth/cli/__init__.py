"""Command line: ``handsynth COMMAND ...``. Thin: parses, calls the library, prints.

One module per command (``workspace``, ``hands``, ``compare``, ``sweep``, ``reproduce``, ``plot``, ``export``,
``validate``; ``manipulate`` holds ``manipulate`` and ``reach``), each with an
``add(subparsers)`` that declares its options and a ``run(args)`` that calls one library
function. Every failure the user can cause ends in one line on stderr and exit code 2:
argparse errors, :class:`~handsynth.design.ParameterError` from the library, and
operating-system errors while reading or writing (a full disk, a read-only folder).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from .._version import __version__
from ..design import ParameterError
from ..io import describe_os_error
from . import compare, explore, export, hands, manipulate, optimize, plot, reproduce, sweep, validate, workspace
from ._common import EXIT_INTERRUPTED, EXIT_USAGE, Interrupted, Parser

__all__ = ["main", "build_parser"]


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="handsynth",
        description="Dimensional synthesis of three-fingered robot hands for maximal precision "
        "manipulation workspace (Borràs & Dollar). Angles are in radians.",
    )
    parser.add_argument("--version", action="version", version=f"handsynth {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=Parser)
    for command in (workspace, hands, compare, manipulate, sweep, optimize, reproduce, plot, export, validate, explore):
        command.add(sub)
    return parser


def _value_options(parser: argparse.ArgumentParser) -> tuple[set[str], set[str]]:
    """(options that take one value, every option string) over the parser and its commands."""
    takes, known = set(), set()
    parsers = [parser]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            parsers += list(action.choices.values())
    for p in parsers:
        for action in p._actions:
            known.update(action.option_strings)
            if action.option_strings and isinstance(action, argparse._StoreAction) and action.nargs is None:
                takes.update(action.option_strings)
    return takes, known


def join_negative_values(parser: argparse.ArgumentParser, argv: Sequence[str]) -> list[str]:
    """Let a value start with ``-``: ``--theta2 -0.3,1.2`` and ``--alpha -pi/6`` become
    ``--theta2=-0.3,1.2`` and ``--alpha=-pi/6``.

    argparse reads such a token as an option unless it looks like a plain negative number;
    here a token after an option that takes a value is that option's value, unless it is
    itself an option this parser knows.
    """
    takes, known = _value_options(parser)
    out: list[str] = []
    args = list(argv)
    k = 0
    while k < len(args):
        tok = args[k]
        if tok == "--":
            out += args[k:]
            break
        nxt = args[k + 1] if k + 1 < len(args) else None
        if tok in takes and nxt is not None and nxt.startswith("-") and nxt != "--" and nxt.split("=")[0] not in known:
            out.append(f"{tok}={nxt}")
            k += 2
            continue
        out.append(tok)
        k += 1
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(join_negative_values(parser, argv))
    try:
        return args.run(args)
    except ParameterError as exc:
        print(f"{parser.prog} {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt as exc:
        if not isinstance(exc, Interrupted):  # a resumable job has said what it kept
            print(f"\n{parser.prog} {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # output piped into head & co.
        sys.stderr.close()
        return 0
    except OSError as exc:  # a full disk, a folder made read-only mid-run, ...
        print(f"{parser.prog} {args.command}: error: {describe_os_error(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except MemoryError:
        print(
            f"{parser.prog} {args.command}: error: out of memory; use a coarser grid or fewer values", file=sys.stderr
        )
        return EXIT_USAGE
