"""One name per quantity (issue 27, docs/glossary.md): the servo stiffness is ``kp`` on the
command line, in Python keywords, hand files, sweep and optimization specs, JSON and the
explorer; its old spelling is refused everywhere with one line that names the new one."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import handsynth as hs
from handsynth.design import RENAMED
from handsynth.hands.handfile import HandFileError, parse_hand

from .conftest import run_cli

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("argv", [
    ("workspace", "--grid", "coarse", "--stability", "--servo-stiffness", "80"),
    ("compare", "paper-symmetric", "--stability", "--servo-stiffness", "80"),
    ("manipulate", "--path", "t1=0.01@2", "--servo-stiffness", "80"),
    ("reach", "--servo-stiffness=80"),
])  # fmt: skip
def test_the_old_option_is_refused_naming_the_new_one(capsys, argv):
    code, out, err = run_cli(capsys, *argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "--servo-stiffness is now --kp" in err


def test_the_old_keyword_is_refused_naming_the_new_one():
    res = hs.workspace(hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, grid=hs.get_grid("coarse"))
    for call in (lambda: res.stability(servo_stiffness=80.0), lambda: res.to_dataframe(True, servo_stiffness=80.0)):
        with pytest.raises(hs.ParameterError, match=r"\(servo_stiffness=\.\.\.\) is now kp=\.\.\."):
            call()
    assert res.stability(kp=80.0).kp == 80.0


def test_the_old_spec_and_hand_file_keys_are_refused_naming_the_new_one():
    from handsynth.optimize.spec import parse_spec as parse_optimize
    from handsynth.sweep.spec import SpecError
    from handsynth.sweep.spec import parse_spec as parse_sweep

    sweep = {"sweep": {"name": "s", "grid": "coarse", "outputs": ["counts", "stability"], "servo_stiffness": 80},
             "axes": {"pr": [1.5]}}  # fmt: skip
    with pytest.raises(SpecError, match=r"^spec: sweep\.servo_stiffness is now sweep\.kp "):
        parse_sweep(sweep)
    opt = {"optimize": {"name": "o", "servo_stiffness": 80}, "variables": {"pr": [1.0, 2.0]},
           "objective": {"maximize": "held"}}  # fmt: skip
    with pytest.raises(hs.ParameterError, match=r"^spec: optimize\.servo_stiffness is now optimize\.kp "):
        parse_optimize(opt)
    hand = {"design": {"pr": 1.5}, "actuation": {"servo_stiffness": 80}}
    with pytest.raises(HandFileError, match=r"^hand: actuation\.servo_stiffness is now actuation\.kp "):
        parse_hand(hand)


def test_json_says_kp():
    out = subprocess.run([sys.executable, "-m", "handsynth", "workspace", "--grid", "coarse", "--stability",
                          "--kp", "80", "--json"], capture_output=True, text=True, check=True)  # fmt: skip
    doc = json.loads(out.stdout)
    assert doc["stability"]["kp"] == 80.0
    assert "servo_stiffness" not in out.stdout


def test_no_old_spelling_is_left_in_the_code_or_the_docs():
    """The old names appear only where they are refused (``design.RENAMED``, the CLI's refusals)
    and in the glossary that lists them (and the changelog, which is history)."""
    old = [rf"\b{re.escape(k)}\b" for k in RENAMED] + [re.escape("--" + k.replace("_", "-")) for k in RENAMED]
    pattern = re.compile("|".join(old))
    allowed = {"src/handsynth/design.py", "docs/glossary.md", "CHANGELOG.md", "tests/test_names.py"}
    hits = []
    for f in [*ROOT.glob("src/**/*.py"), *ROOT.glob("src/**/*.toml"), *ROOT.glob("docs/**/*.md"),
              *ROOT.glob("docs/**/*.py"), ROOT / "README.md", *ROOT.glob("tests/**/*.py"),
              *ROOT.glob("benchmarks/*.py")]:  # fmt: skip
        rel = f.relative_to(ROOT).as_posix()
        if rel in allowed:
            continue
        for n, line in enumerate(f.read_text().splitlines(), 1):
            if pattern.search(line) and "add_renamed(" not in line:
                hits.append(f"{rel}:{n}: {line.strip()}")
    assert hits == []
