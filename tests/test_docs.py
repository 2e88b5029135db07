"""The documentation runs: the tutorial's code blocks execute, the API site builds."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_tutorial_runs(tmp_path, monkeypatch):
    text = (ROOT / "docs" / "tutorial.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) >= 8
    monkeypatch.chdir(tmp_path)
    scope: dict[str, object] = {"__name__": "tutorial"}
    for k, block in enumerate(blocks):
        exec(compile(block, f"tutorial.md block {k}", "exec"), scope)  # noqa: S102 - our own docs
    assert (tmp_path / "out" / "tutorial.png").read_bytes()[:4] == b"\x89PNG"
    assert len(scope["df"]) == 18


@pytest.mark.skipif(shutil.which("mkdocs") is None and not (Path(sys.executable).parent / "mkdocs").exists(),
                    reason="the docs extra is not installed")  # fmt: skip
def test_api_site_builds_strictly(tmp_path):
    mkdocs = shutil.which("mkdocs") or str(Path(sys.executable).parent / "mkdocs")
    out = subprocess.run([mkdocs, "build", "--strict", "--site-dir", str(tmp_path / "site")], cwd=ROOT,
                         capture_output=True, text=True)  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    api = (tmp_path / "site" / "api" / "index.html").read_text()
    # numpydoc sections rendered as tables, not as one-liners
    assert "HandDesign" in api and "Parameters:" in api
    assert "pose_index" in api and "Grid index of every kinematic pose" in api
