"""``handsynth hands``: the hand presets that ship, one line each."""

from __future__ import annotations

import argparse

__all__ = ["add", "run"]


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "hands",
        help="list the hand presets (handsynth workspace --hand NAME)",
        description="List the hand presets that ship with handsynth, one line each: name and what it is. "
        "Use one with handsynth workspace --hand NAME; write your own as a TOML hand file (docs/model.md).",
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..handfile import load_hand, presets

    for name in sorted(presets()):
        hf = load_hand(name)
        kind = "shorthand" if hf.hand.__class__.__name__ == "HandDesign" else "general"
        print(f"{name:<20} {kind:<9} {hf.description}")
    return 0
