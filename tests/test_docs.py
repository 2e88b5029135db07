"""The documentation runs: the tutorial's code blocks execute, the API site builds."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _python_blocks(page: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", (ROOT / page).read_text(), flags=re.S)


def _run_script(tmp_path: Path, name: str, code: str, timeout: float = 600) -> str:
    """``code`` saved as ``name`` and run as users run a script: ``python name`` in a
    subprocess, in ``tmp_path``, no ``if __name__ == "__main__":`` guard. Returns stdout."""
    script = tmp_path / name
    script.write_text(code)
    out = subprocess.run([sys.executable, script.name], cwd=tmp_path, capture_output=True, text=True,
                         timeout=timeout, stdin=subprocess.DEVNULL)  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    for needle in ("Traceback", "ERROR", "Error:"):  # nothing alarming on stderr either
        assert needle not in out.stderr, out.stderr[-3000:]
    return out.stdout


def test_tutorial_runs_as_a_script(tmp_path):
    blocks = _python_blocks("docs/tutorial.md")
    assert len(blocks) >= 8
    stdout = _run_script(tmp_path, "tutorial.py", "\n".join(blocks) + '\nprint("rows:", len(df))\n')
    assert (tmp_path / "out" / "tutorial.png").read_bytes()[:4] == b"\x89PNG"
    assert stdout.splitlines()[-1] == "rows: 18"


@pytest.mark.slow
def test_readme_python_runs_as_a_script(tmp_path):
    """The README's snippet as it stands: the full Table 1 under-actuated sweep on the paper
    grid (``make test-all``; ``make test`` runs it on the coarse grid below)."""
    cluster, api = _python_blocks("README.md")
    assert "SLURMCluster" in cluster  # needs a SLURM site: not runnable here
    stdout = _run_script(tmp_path, "readme.py", api + '\nprint("rows:", len(df), len(poses))\n')
    rows, n_poses = (int(v) for v in stdout.split()[-2:])
    assert rows == 6125  # the shipped Table 1 under-actuated sweep: 35 geometries x 175 sets
    assert n_poses > 0


def test_readme_python_runs_as_a_script_on_the_coarse_grid(tmp_path):
    """The README's snippet with the shipped sweep given as the dict it allows ("a shipped spec,
    a TOML file or a dict"): the same spec on the coarse grid, every one of its 6,125 rows."""
    _, api = _python_blocks("README.md")
    call = 'sweep.run("paper-table1-ua", "out/table1-ua")'
    assert api.count(call) == 1
    spec = ("import tomllib\nfrom importlib import resources\n"
            "coarse = tomllib.loads(resources.files('handsynth').joinpath('data/sweeps/paper-table1-ua.toml')"
            ".read_text())\ncoarse['sweep']['grid'] = 'coarse'\n")  # fmt: skip
    short = api.replace(call, 'sweep.run(coarse, "out/table1-ua")')
    stdout = _run_script(tmp_path, "readme.py", spec + short + '\nprint("rows:", len(df), len(poses))\n')
    rows, n_poses = (int(v) for v in stdout.split()[-2:])
    assert rows == 6125
    assert n_poses > 0


@pytest.mark.slow
def test_optimization_snippet_runs_as_a_script(tmp_path):
    """The page's snippet as it stands: the spec's whole budget of 600 evaluations (about a
    minute on two cores; ``make test-all``). ``make test`` runs it with a smaller budget below."""
    (block,) = _python_blocks("docs/optimization.md")
    stdout = _run_script(tmp_path, "optimize.py", block + '\nprint("evaluations:", len(result.history))\n')
    assert stdout.splitlines()[-1] == "evaluations: 600"
    assert (tmp_path / "out" / "t1" / "best.toml").exists()


def test_optimization_snippet_runs_as_a_script_on_a_small_budget(tmp_path):
    """The page's snippet with one change, ``budget=40`` passed to ``run`` (the same spec, the
    same cluster of two workers, the same outputs), so that ``make test`` runs it in seconds."""
    (block,) = _python_blocks("docs/optimization.md")
    assert block.count("workers=2)") == 1
    short = block.replace("workers=2)", "workers=2, budget=40)")
    stdout = _run_script(tmp_path, "optimize.py", short + '\nprint("evaluations:", len(result.history))\n')
    assert stdout.splitlines()[-1] == "evaluations: 40"
    assert (tmp_path / "out" / "t1" / "best.toml").exists()


def test_interop_snippet_runs_as_a_script(tmp_path):
    pytest.importorskip(
        "pinocchio",
        reason="Pinocchio (the interop extra) is not installed: pip install -e '.[interop]' (make test installs it)",
    )
    (block,) = _python_blocks("docs/interop.md")
    from handsynth.cli import main

    assert main(["export", "--format", "urdf", "--out", str(tmp_path / "hand.urdf")]) == 0  # as the page says
    stdout = _run_script(tmp_path, "pin.py", block)
    assert len(stdout.split("[")[-1].split()) == 3  # a 3-vector: the fingertip's position


@pytest.mark.skipif(shutil.which("mkdocs") is None and not (Path(sys.executable).parent / "mkdocs").exists(),
                    reason="MkDocs (the docs extra) is not installed: pip install -e '.[docs]' "
                    "(make test installs it)")  # fmt: skip
def test_api_site_builds_strictly(tmp_path):
    mkdocs = shutil.which("mkdocs") or str(Path(sys.executable).parent / "mkdocs")
    out = subprocess.run([mkdocs, "build", "--strict", "--site-dir", str(tmp_path / "site")], cwd=ROOT,
                         capture_output=True, text=True)  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    site = tmp_path / "site"
    design = (site / "api" / "handsynth.design" / "index.html").read_text()
    result = (site / "api" / "handsynth.engines.result" / "index.html").read_text()
    # numpydoc sections rendered as tables, not as one-liners
    assert "HandDesign" in design and "Parameters:" in design
    assert "pose_index" in result and "Grid index of every kinematic pose" in result
    # One page per module; no Sphinx role left raw (the roles hook turned them into links or
    # code); every such link lands on an anchor that exists (issue 21).
    pages = sorted((site / "api").glob("*/index.html"))
    assert len(pages) >= 30
    raw = re.compile(r":(?:class|func|meth|attr|data|mod|obj|exc):(?:<code>|`)")
    links = 0
    for page in pages:
        html = page.read_text()
        assert not raw.search(html), (page, raw.search(html).group(0))
        for href, anchor in re.findall(r'<a href="([^"#]+)#(handsynth[\w.]*)"><code>', html):
            target = (page.parent / href).resolve()
            assert f'id="{anchor}"' in target.read_text(), (page, href, anchor)
            links += 1
    assert links > 50
    # The gallery's notebooks ran in the build: their outputs are on the pages (issue 21).
    first = (site / "gallery" / "design-to-mujoco" / "index.html").read_text()
    assert "held at kp = 100 k2:" in first and "No design better than the baseline" in first and "actuators" in first
    second = (site / "gallery" / "your-hand-vs-presets" / "index.html").read_text()
    assert "my-hand.toml" in second and "schunk-sdh2" in second and "data:image/png;base64" in second
    # Every figure is an image on the page, not its repr (issue 28: "<Figure size 960x780 with 2
    # Axes>" stood where three plots belong): two plots and the MuJoCo frame, and the hand's plot.
    for page, images in ((first, 3), (second, 2)):
        assert "Figure size" not in page and page.count("data:image/png;base64") >= images


def _bash_blocks(page: str) -> list[str]:
    """A page's ``bash`` blocks, in order."""
    return re.findall(r"```bash\n(.*?)```", (ROOT / page).read_text(), flags=re.S)


def _run_bash(blocks: list[str], folder: Path) -> subprocess.CompletedProcess:
    """The blocks one after another in ``bash -e``, in ``folder``, as a newcomer runs them: the
    environment's ``handsynth`` on the PATH (after ``source .venv/bin/activate``)."""
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}:{os.environ['PATH']}"}
    return subprocess.run(["bash", "-e", "-c", "\n".join(blocks)], cwd=folder, capture_output=True, text=True,
                          timeout=600, env=env, stdin=subprocess.DEVNULL)  # fmt: skip


def test_getting_started_runs_in_a_shell(tmp_path):
    """docs/getting-started.md's ``bash`` blocks run as a newcomer runs them: in a shell whose
    PATH holds the environment's ``handsynth`` (after ``source .venv/bin/activate``), in an
    empty folder, one after another (its ``sh`` blocks are the install, not run here)."""
    blocks = _bash_blocks("docs/getting-started.md")
    assert len(blocks) >= 4 and "my-hand.toml" in blocks[2]
    out = _run_bash(blocks, tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    assert "Traceback" not in out.stderr
    # The page's claims: the paper's counts beside ours, the hand file's Kr and Tr used, the files written.
    assert "ours vs paper" in out.stdout and "under  Kr 4  Tr 0.8" in out.stdout
    assert (tmp_path / "my-hand.png").read_bytes()[:4] == b"\x89PNG" and (tmp_path / "best.html").stat().st_size > 1e6
    assert (tmp_path / "compare.png").read_bytes()[:4] == b"\x89PNG" and "my-hand.toml" in out.stdout


def test_hand_file_guide_runs_and_its_mm_hand_is_the_preset(tmp_path):
    """docs/hand-files.md's ``bash`` blocks run in a shell; the i-HY written from its
    millimetres there counts what the shipped ``ihy-general`` counts (its numbers were
    derived apart, in that file's comments)."""
    blocks = _bash_blocks("docs/hand-files.md")
    assert len(blocks) == 3
    out = _run_bash(blocks, tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    rows = {line.split()[0]: line.split()[1:7] for line in out.stdout.splitlines()
            if line.startswith(("my-ihy.toml", "ihy-general"))}  # fmt: skip
    assert rows["my-ihy.toml"] == rows["ihy-general"] and int(rows["ihy-general"][-1].replace(",", "")) > 0
    assert "abduction-thumb (general: l 0.5 d 0.5 psi 1.57" in out.stdout


def test_manipulation_guide_runs_in_a_shell_and_its_python_as_a_script(tmp_path):
    """docs/manipulation.md's ``bash`` blocks run in a shell as a user runs them, and its Python
    block as a script; the numbers they print are the library's (issue 22; reach without walls,
    issue 30)."""
    blocks = _bash_blocks("docs/manipulation.md")
    assert len(blocks) == 8
    out = _run_bash(blocks, tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    assert "Traceback" not in out.stderr
    assert "200 of 200 steps, end of path" in out.stdout  # the first block's path, whole
    assert "100 of 100 steps, end of path" in out.stdout and "the contacts rolled" in out.stdout  # the pads
    assert "82 tendon 1 slack" in out.stdout  # the page's slack example
    assert "reached" in out.stdout and "yale-model-o-coupled" in out.stdout
    assert "without the grid's walls" in out.stdout and "50 reached (100.0 %)" in out.stdout  # the lattice
    assert "dexterous (tilt <= 22.5, |spin| <= 0 deg, 7 orientations) 24 positions" in out.stdout
    assert "held %" in out.stdout and "reach: the same continuation samples for every hand" in out.stdout  # compare
    assert (tmp_path / "path.png").read_bytes()[:4] == b"\x89PNG" and (tmp_path / "reach.png").exists()
    boundary, block = _python_blocks("docs/manipulation.md")
    stdout = _run_script(tmp_path, "manipulate.py", block)
    lines = stdout.splitlines()
    assert lines[0].startswith("100 end of path")
    assert float(lines[1].split()[-1]) < 1e-9  # back at the start
    assert "'tilt'" in lines[2]
    # the path to the set's most tilted cell arrives, 4 steps a lattice edge; one held cell is left out
    # (the coarse lattice's island at x 0.4, tilt 45 deg: tests/test_lattice.py)
    words = _run_script(tmp_path, "boundary.py", boundary).split()
    assert words[:3] == ["end", "of", "path"] and int(words[3]) % 4 == 0 and words[-1] == "1"


def test_cli_reference_page_is_what_the_parsers_print():
    """docs/cli.md is generated from the argparse parsers (``python -m handsynth.cli.reference``,
    which ``make docs`` runs): an option added, removed or reworded without regenerating it
    fails here (issue 21)."""
    from handsynth.cli.reference import reference_markdown

    page = (ROOT / "docs" / "cli.md").read_text()
    assert page == reference_markdown(), "docs/cli.md is stale: run python -m handsynth.cli.reference > docs/cli.md"
    assert page.count("\n## handsynth ") == 12 and "--kp KP" in page and "--path PATH" in page


def test_citation_page_names_the_papers_doi_and_this_version():
    import handsynth

    page = (ROOT / "docs" / "citation.md").read_text()
    cff = (ROOT / "CITATION.cff").read_text()
    doi = re.search(r'doi: "([^"]+)"', cff).group(1)
    assert f"doi     = {{{doi}}}" in page and f"version = {{{handsynth.__version__}}}" in page


def test_every_code_block_names_its_language():
    """Every fenced block of the guides and the README says what it holds (python, bash, toml,
    text, ...), so the site highlights it (issue 21)."""
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    bare = []
    for page in pages:
        inside = False
        for n, line in enumerate(page.read_text().splitlines(), 1):
            if line.startswith("```"):
                if not inside and line.strip() == "```":
                    bare.append(f"{page.name}:{n}")
                inside = not inside
    assert not bare, bare


def test_the_home_page_links_every_guide():
    home = (ROOT / "docs" / "index.md").read_text()
    guides = [p.name for p in (ROOT / "docs").glob("*.md") if p.name != "index.md"]
    assert [g for g in guides if f"]({g})" not in home] == []


def test_the_pad_turns_quoted_in_the_manipulation_guide(capsys):
    """Issue 39 item 28: docs/manipulation.md's 13.3° needs ``--or 0.4`` (it said "an object
    0.05 L smaller"). Each turn the guide quotes is what ``manipulate`` prints for the flags it
    names, to the guide's one decimal."""
    from tests.conftest import run_cli

    text = (ROOT / "docs" / "manipulation.md").read_text()
    quoted = re.search(r"turns\n  (\S+)° with point contacts \((\S+)° with pads of 0\.05 L on the same object\)"
                       r".*?`--tip-radius 0\.05 --or 0\.4`.*?it turns (\S+)°", text, flags=re.S)  # fmt: skip
    assert quoted, "the guide's pad example moved: update this test"
    path = ["--grid", "coarse", "--path", "t1=0.05,t2=-0.03@100"]
    for flags, want in (([], quoted[1]), (["--tip-radius", "0.05"], quoted[2]),
                        (["--tip-radius", "0.05", "--or", "0.4"], quoted[3])):  # fmt: skip
        code, out, err = run_cli(capsys, "manipulate", *path, *flags)
        assert code == 0, err
        turned = float(re.search(r"turned (\S+) deg", out)[1])
        assert f"{turned:.1f}" == want, (flags, turned, want)


def test_the_grasp_ranges_quoted_in_the_explorer_guide(explorer):
    """Issue 39 item 28: docs/explorer.md's grasp status, each range with its two stops, is
    what the explorer's grasp answers over HTTP on the symmetric hand."""
    from tests.test_explorer_http import Dash

    text = " ".join((ROOT / "docs" / "explorer.md").read_text().split())
    quoted = re.search(r"at 0\.5 k2: `t1` (\S+) to (\S+), `m1` ±(\S+)\)", text)
    assert quoted, "the guide's grasp ranges moved: update this test"
    texts = {f"in-{k}.value": v for k, v in dict(pr="1.5", l="0.5", **{"or": "0.5"}, alpha="pi/3", beta="pi/3",
                                                   kr="7", tr="0.9", k2="0.5", mu="0.7", kp="").items()}  # fmt: skip
    start = {**texts, "mv-start.n_clicks": 1, "grid.value": "coarse"}
    status, out, _ = Dash(explorer[0]).call("mv-start.n_clicks", start)
    assert status == 200, out
    got = out["mv-status.children"]
    lo, hi, m = (q.replace("−", "-") for q in quoted.groups())
    ranges = {nm: (float(a), float(b)) for nm, a, b in re.findall(r"(\w+) ([-+]\S+) \([^)]*\) to ([-+]\S+)", got)}
    assert ranges["t1"] == pytest.approx((float(lo), float(hi)), abs=5e-3), ranges
    assert ranges["m1"] == pytest.approx((-float(m), float(m)), abs=5e-3), ranges
