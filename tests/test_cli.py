import json
import subprocess
import sys

import pytest

from handsynth.cli import main


def _run(capsys, *argv):
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--l", "-0.3"], "l = -0.3 is outside the allowed range [0.01, 0.99]"),
        (["--l", "1.2"], "l = 1.2 is outside the allowed range [0.01, 0.99]"),
        (["--alpha", "abc"], "argument --alpha: 'abc' is not a number"),
        (["--pr", "nan"], "Pr = nan is outside the allowed range [0.01, 100]"),
        (["--kr", "-1"], "Kr = -1 is outside"),
        (["--grid", "huge"], "argument --grid: invalid choice"),
        (["--theta2", "1"], "is not a range LO,HI"),
        (["--plot", "out.gif"], "must end in .png or .pdf"),
    ],
)
def test_bad_input_one_line_exit_2(capsys, argv, needle):
    code, out, err = _run(capsys, "workspace", "--grid", "tiny", *argv)
    assert code == 2
    assert needle in err
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err and out == ""


def test_json_output(capsys):
    code, out, _ = _run(capsys, "workspace", "--grid", "coarse", "--json", "--alpha", "pi/3", "--kr", "4")
    assert code == 0
    data = json.loads(out)
    for key in ("poses", "kinematic", "fully_actuated", "under_actuated", "seconds", "parameters"):
        assert key in data
    assert data["poses"] == data["grid"]["poses"]
    assert data["kinematic"] >= data["fully_actuated"] >= data["under_actuated"] > 0
    assert data["parameters"]["kr"] == 4.0
    assert data["parameters"]["alpha"] == pytest.approx(1.0471975511965976)


def test_table_output_and_plot(capsys, tmp_path):
    png = tmp_path / "ws.png"
    code, out, _ = _run(capsys, "workspace", "--grid", "coarse", "--plot", str(png))
    assert code == 0
    assert "fully actuated" in out and "under-actuated" in out and "of fully actuated" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".ws*"))  # no temporary left behind


def test_explicit_joint_ranges(capsys):
    code, out, _ = _run(capsys, "workspace", "--grid", "coarse", "--json", "--theta2", "0,pi/2")
    paper = json.loads(_run(capsys, "workspace", "--grid", "coarse", "--json")[1])
    data = json.loads(out)
    assert data["options"]["theta2_limits"] == [0.0, pytest.approx(1.5707963267948966)]
    assert data["kinematic"] < paper["kinematic"]


def test_console_entry_point_no_traceback():
    proc = subprocess.run(
        [sys.executable, "-m", "handsynth", "workspace", "--or", "abc"], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().startswith("handsynth workspace: error: argument --or: 'abc' is not a number")


def test_help_mentions_radians(capsys):
    code, out, _ = _run(capsys, "workspace", "--help")
    assert code == 0
    assert "radians" in out
