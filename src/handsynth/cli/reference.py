"""The command-line reference page (docs/cli.md), generated from the parsers themselves so
that it cannot drift from them: ``python -m handsynth.cli.reference > docs/cli.md``
(``make docs`` runs it; a test checks the page is what this prints)."""

from __future__ import annotations

import argparse
import os

__all__ = ["reference_markdown"]

WIDTH = 100
"""Columns the help text is wrapped at (fixed, so that the page does not depend on the terminal)."""


def reference_markdown() -> str:
    """Markdown: ``handsynth --help``, then each command's ``--help``, as argparse prints them."""
    from . import build_parser

    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(WIDTH)  # argparse reads it for the wrapping width
    try:
        parser = build_parser()
        parser.prog = "handsynth"
        parts = [
            "# Command-line reference",
            "",
            "Every command's `--help`, as the installed `handsynth` prints it (generated from the parsers by",
            "`python -m handsynth.cli.reference`; a test keeps this page equal to its output).",
            "",
            "```text",
            parser.format_help().rstrip(),
            "```",
        ]
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        for name, command in sub.choices.items():
            command.prog = f"handsynth {name}"
            parts += ["", f"## handsynth {name}", "", "```text", command.format_help().rstrip(), "```"]
        return "\n".join(parts) + "\n"
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old


if __name__ == "__main__":
    print(reference_markdown(), end="")
