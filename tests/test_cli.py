import json
import subprocess
import sys

import pytest

from .conftest import run_cli

_run = run_cli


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


def test_out_parquet_one_row_per_kinematic_pose(capsys, tmp_path):
    import math

    import numpy as np
    import pandas as pd

    from handsynth import SYMMETRIC_HAND
    from handsynth.grid import rotation_tilt, rotation_z
    from handsynth.model.kinematics import contact_offsets, forward_kinematics

    target = tmp_path / "poses.parquet"
    code, out, _ = _run(capsys, "workspace", "--grid", "coarse", "--json", "--out", str(target))
    assert code == 0
    counts = json.loads(out)
    df = pd.read_parquet(target)
    assert len(df) == counts["kinematic"] and df.kinematic.all()
    assert df.fully_actuated.sum() == counts["fully_actuated"] and df.under_actuated.sum() == counts["under_actuated"]
    # Each row is a pose of its own: the joint angles put the fingertips on the contacts of
    # the object placed at (x, y, z) with R = T(theta, phi) Rz(psi).
    rows = df.sample(50, random_state=0)
    R = rotation_tilt(rows.theta.to_numpy(), rows.phi.to_numpy()) @ rotation_z(rows.psi.to_numpy())
    p = rows[["x", "y", "z"]].to_numpy()
    ct = contact_offsets(SYMMETRIC_HAND)
    for i in range(3):
        q = rows[[f"q{i + 1}{j}" for j in (1, 2, 3)]].to_numpy()
        _, tip = forward_kinematics(SYMMETRIC_HAND, i, q)
        assert np.allclose(tip, p + R @ ct[i], atol=1e-9)
    ua = df[df.under_actuated]
    assert (ua[["tau_a12", "tau_a22", "tau_a32"]] > 0).all().all()  # tendons pull
    assert df[~df.fully_actuated].tau_a11.isna().all()
    assert not math.isnan(ua.tau_a11.iloc[0])


def test_result_repr_and_identity():
    import handsynth as hs

    res = hs.workspace(grid=hs.get_grid("tiny"))
    text = repr(res)
    assert text.startswith("WorkspaceResult(Pr=1.5") and "under_actuated=" in text and len(text) < 300
    assert res == res and res != hs.workspace(grid=hs.get_grid("tiny"))  # identity: arrays are not compared
    with pytest.raises(hs.ParameterError, match="detail=True"):
        hs.workspace(grid=hs.get_grid("tiny"), detail=False).to_dataframe()


@pytest.mark.parametrize(
    ("call", "needle"),
    [
        (lambda hs: hs.workspace(None), "design = None is not a HandDesign"),
        (lambda hs: hs.workspace(grid="paper"), "grid = 'paper' is not a PoseGrid (got str); use handsynth.get_grid"),
        (lambda hs: hs.workspace(options="paper"), "options = 'paper' is not a ModelOptions"),
        (lambda hs: hs.workspace(options={}), "options = {} is not a ModelOptions"),
        (lambda hs: hs.workspace(params=[hs.ManipulationParams()]), "params = [ManipulationParams"),
        (lambda hs: hs.evaluate(hs.HandDesign(), hs.ManipulationParams()), "params_list is one ManipulationParams"),
        (lambda hs: hs.evaluate(hs.HandDesign(), [None]), "params_list[0] = None is not a ManipulationParams"),
        (lambda hs: hs.evaluate(hs.HandDesign(), "abc"), "params_list = 'abc' is not a list"),
        (lambda hs: hs.workspace(detail="yes"), "detail = 'yes' is not True or False"),
        (lambda hs: hs.workspace(engine=None), "engine = None"),
        (lambda hs: hs.HandDesign(Pr=True), "Pr = True is not a number"),
        (lambda hs: hs.ModelOptions(limits=None), "limits = None is not a JointLimits"),
        (lambda hs: hs.PoseGrid(step="0.1"), "grid step = '0.1' is not a number"),
        (lambda hs: hs.sweep.run(42, "x"), "spec = 42 is not a SweepSpec"),
    ],
)
def test_api_wrong_types_name_the_parameter(call, needle):
    import handsynth as hs
    import handsynth.sweep  # noqa: F401

    with pytest.raises(hs.ParameterError) as err:
        call(hs)
    assert needle in str(err.value)


def test_published_design_on_the_paper_grid_shows_the_papers_counts(capsys):
    """``handsynth workspace`` for the symmetric hand on the paper grid prints the published
    counts beside ours (from the paper's own table, read here) and the difference; the UA
    count only at the published Kr, Tr; nothing on another grid."""
    import tomllib
    from importlib import resources

    sym = tomllib.loads(resources.files("handsynth").joinpath("data/paper-numbers.toml").read_text())["symmetric"]
    code, out, _ = run_cli(capsys, "workspace", "--json")
    got = json.loads(out)
    paper = got["paper"]
    assert code == 0 and paper["case"] == "symmetric"
    assert (paper["fully_actuated"], paper["under_actuated"]) == (sym["fa"], sym["ua"])
    code, out, _ = run_cli(capsys, "workspace")
    line = next(x for x in out.splitlines() if x.startswith("fully actuated"))
    diff = (got["fully_actuated"] - paper["fully_actuated"]) / paper["fully_actuated"]
    assert f"{paper['fully_actuated']:,}" in line and f"{diff:+.1%}" in line
    assert f"{paper['under_actuated']:,}" in next(x for x in out.splitlines() if x.startswith("under-actuated"))
    code, out, _ = run_cli(capsys, "workspace", "--kr", "4", "--json")
    assert json.loads(out)["paper"]["under_actuated"] is None and "not these" in json.loads(out)["paper"]["note"]
    code, out, _ = run_cli(capsys, "workspace", "--grid", "coarse", "--json")
    assert json.loads(out)["paper"] is None


def test_compare_puts_hands_side_by_side(capsys, tmp_path):
    """``handsynth compare``: each row the engine's counts for that hand at its own file's
    Kr, Tr and limits; ``--or`` sets the object of the shorthand hands; the paper's counts
    where published; a plot; bad input in one line (issue 21)."""
    import handsynth as hs
    from handsynth.hands.handfile import load_hand

    png = tmp_path / "cmp.png"
    code, out, err = run_cli(capsys, "compare", "paper-table3-best", "ihy", "--grid", "coarse", "--or", "0.4",
                             "--stability", "--json", "--plot", str(png))  # fmt: skip
    assert code == 0, err
    rows = {r["hand"]: r for r in json.loads(out)}
    for name in ("paper-table3-best", "ihy"):
        hf = load_hand(name)
        opts = hs.ModelOptions(limits=hf.limits) if hf.limits is not None else hs.ModelOptions()
        res = hs.workspace(hs.HandDesign(**{**hf.hand.__dict__, "Or": 0.4}), hf.params(), hs.get_grid("coarse"), opts)
        r = rows[name]
        assert (r["fully_actuated"], r["under_actuated"], r["or"]) == (res.fully_actuated, res.under_actuated, 0.4)
        assert r["held"] == int((res.stability().kp_star < 100).sum()) and r["stable"] == 0
    assert rows["paper-table3-best"]["kr"] == 4 and rows["ihy"]["kr"] == 7
    assert rows["paper-table3-best"]["paper"] is None  # coarse grid: nothing to compare
    assert png.read_bytes()[:4] == b"\x89PNG"
    code, out, _ = run_cli(capsys, "compare", "paper-symmetric", "paper-table3-best")  # the paper grid
    assert code == 0 and "83,566 / 38,749" in out and "117,999 / 52,441" in out
    code, _, err = run_cli(capsys, "compare", "no-such-hand")
    assert code == 2 and "'no-such-hand' is neither a file nor a preset" in err and len(err.strip().splitlines()) == 1
