"""Issue 19's edges (items 3-5): no silent wrong answer, one line instead of a traceback,
the default path as fast as the lean one. Expected values come from an independent route:
the Python API with the limits or scales applied by hand, the reference engine, pandas."""

from __future__ import annotations

import dataclasses
import json
import math
import re
import xml.etree.ElementTree as ET

import pytest

import handsynth as hs
from handsynth import JointLimits, ModelOptions, get_grid, workspace
from handsynth.hands import handfile
from handsynth.hands.handfile import load_hand

from .conftest import run_cli

COARSE = get_grid("coarse")


def _one_line_exit_2(capsys, *argv: str) -> str:
    code, out, err = run_cli(capsys, *argv)
    assert code == 2, (argv, out, err)
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    return err


def _json(capsys, *argv: str) -> dict:
    code, out, err = run_cli(capsys, "workspace", "--grid", "coarse", "--json", *argv)
    assert code == 0, err
    return json.loads(out)


# -- 3. limits on general hands ---------------------------------------------------------------
def _with_limits(hand: hs.Hand, per_finger) -> hs.Hand:
    fingers = tuple(dataclasses.replace(f, limits=lim) for f, lim in zip(hand.fingers, per_finger, strict=True))
    return dataclasses.replace(hand, fingers=fingers)


def test_limit_options_apply_to_a_general_hand_and_are_reported(capsys):
    hand = load_hand("ihy-general").hand
    own = hand.fingers[0].limits
    assert own is not None  # the file's per-finger ranges: what --limits must replace
    stated = JointLimits.preset("stated")
    # --limits replaces the file's limits on every finger: the API with the fingers' limits dropped.
    expected = workspace(_with_limits(hand, [None] * 3), options=ModelOptions(limits=stated), grid=COARSE)
    got = _json(capsys, "--hand", "ihy-general", "--limits", "paper")
    paper = workspace(_with_limits(hand, [None] * 3), options=ModelOptions(limits=JointLimits.preset("paper")),
                      grid=COARSE)  # fmt: skip
    assert (got["kinematic"], got["under_actuated"]) == (paper.kinematic, paper.under_actuated)
    assert got["options"]["limits"] == "paper"
    got = _json(capsys, "--hand", "ihy-general", "--limits", "stated")
    assert (got["kinematic"], got["under_actuated"]) == (expected.kinematic, expected.under_actuated)
    assert got["options"]["limits"] == "stated" and got["options"]["theta2_limits"] == [0.0, math.pi / 2]
    # --theta3 replaces that joint's range on every finger, the file's other ranges kept.
    narrowed = JointLimits(theta1=own.theta1, theta2=own.theta2, theta3=(0.0, 1.4))
    expected = workspace(_with_limits(hand, [narrowed] * 3), grid=COARSE)
    default = workspace(hand, grid=COARSE)
    assert expected.kinematic != default.kinematic  # the option changes the answer
    got = _json(capsys, "--hand", "ihy-general", "--theta3", "0,1.4")
    assert (got["kinematic"], got["under_actuated"]) == (expected.kinematic, expected.under_actuated)
    assert got["options"]["theta3_limits"] == [0.0, 1.4] and got["options"]["limits"].endswith("+custom")
    assert got["options"]["theta2_limits"] == list(own.theta2)
    # Without options: the file's own limits, reported as such (not the options' default).
    got = _json(capsys, "--hand", "ihy-general")
    assert (got["kinematic"], got["under_actuated"]) == (default.kinematic, default.under_actuated)
    assert got["options"]["theta2_limits"] == list(own.theta2) and got["options"]["limits"] != "paper"


def test_limits_that_differ_by_finger_are_reported_per_finger(tmp_path, capsys):
    text = load_hand("ihy-general")
    src = (handfile.presets()["ihy-general"]).read_text()
    src = src.replace("theta2 = [-1.5708, 1.1775]", "theta2 = [-1.0, 1.0]", 1)  # finger 1 only
    f = tmp_path / "mixed.toml"
    f.write_text(src)
    got = _json(capsys, "--hand", str(f))
    per = got["options"]["limits"]
    assert set(per) == {"finger1", "finger2", "finger3"} and got["options"]["theta2_limits"] is None
    assert per["finger1"]["theta2"] == [-1.0, 1.0] and per["finger2"]["theta2"] == [-1.5708, 1.1775]
    assert text.hand.fingers[1].limits.theta2 == (-1.5708, 1.1775)


# -- 3. URDF --------------------------------------------------------------------------------------
yourdfpy = pytest.importorskip(
    "yourdfpy",
    reason="yourdfpy (the interop extra) is not installed: pip install -e '.[interop]' (make test installs it)",
)

from handsynth.interop import load_urdf, to_mjcf, to_urdf  # noqa: E402
from handsynth.interop.urdf_import import UrdfError  # noqa: E402


def _scaled_hand() -> hs.Hand:
    hand = hs.Hand.from_design(hs.SYMMETRIC_HAND)
    f1, f2, f3 = hand.fingers
    return dataclasses.replace(hand, fingers=(dataclasses.replace(f1, k2_scale=2.0, kr_scale=0.5, tr_scale=1.2), f2,
                                              dataclasses.replace(f3, tr_scale=0.8)))  # fmt: skip


def test_urdf_round_trip_keeps_the_spring_and_pulley_scales(tmp_path):
    hand = _scaled_hand()
    path = tmp_path / "scaled.urdf"
    path.write_text(to_urdf(hand))
    back = load_urdf(path)
    for a, b in zip(hand.fingers, back.fingers, strict=True):
        assert (a.k2_scale, a.kr_scale, a.tr_scale) == (b.k2_scale, b.kr_scale, b.tr_scale)
    params = hs.ManipulationParams(Kr=4, Tr=0.8)
    ref = workspace(hand, params, grid=COARSE, engine="numpy")
    got = workspace(back, params, grid=COARSE, engine="numpy")
    assert abs(got.under_actuated - ref.under_actuated) <= 1  # an ulp in a base may flip one boundary pose
    flat = workspace(hs.Hand.from_design(hs.SYMMETRIC_HAND), params, grid=COARSE, engine="numpy")
    assert abs(flat.under_actuated - ref.under_actuated) > 1  # the scales matter: dropping them shows
    # Other parsers ignore the extension element.
    robot = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
    assert len(robot.robot.joints) > 9


def test_pinocchio_reads_a_urdf_with_the_extension_element(tmp_path):
    pin = pytest.importorskip(
        "pinocchio",
        reason="Pinocchio (the interop extra) is not installed: pip install -e '.[interop]' (make test installs it)",
    )
    path = tmp_path / "scaled.urdf"
    path.write_text(to_urdf(_scaled_hand()))
    assert "handsynth_actuation" in path.read_text()
    model = pin.buildModelFromUrdf(str(path))
    assert model.nq == 9 + 7  # nine finger joints and the object's free flyer


def _urdf_text(hand=None) -> str:
    return to_urdf(hand or hs.Hand.from_design(hs.SYMMETRIC_HAND))


def _edit(text: str, old: str, new: str, nth: int = 1) -> str:
    k = -1
    for _ in range(nth):
        k = text.index(old, k + 1)
    return text[:k] + new + text[k + len(old) :]


@pytest.mark.parametrize(
    ("case", "needle"),
    [
        ("mimic", "mimics 'finger1_joint2': the model's flexion joints are driven by the tendon and springs"),
        ("cycle", "the joints form a cycle"),
        ("two parents", "is the child of two joints"),
        ("doctype", "has a DOCTYPE"),
        ("axis of two numbers", "<axis xyz> must be three finite numbers"),
    ],
)
def test_urdf_outside_the_model_or_malformed_is_refused(tmp_path, case, needle):
    text = _urdf_text()
    if case == "mimic":
        k = text.index("</joint>", text.index('name="finger1_joint3"'))
        text = text[:k] + '<mimic joint="finger1_joint2" multiplier="1" offset="0" />' + text[k:]
    elif case == "cycle":  # palm hangs off the distal link of finger 1: no root, a loop
        text = text.replace("</robot>", '<joint name="loop" type="fixed"><parent link="finger1_distal" />'
                                        '<child link="palm" /></joint></robot>')  # fmt: skip
    elif case == "two parents":
        text = text.replace("</robot>", '<joint name="again" type="fixed"><parent link="palm" />'
                                        '<child link="finger1_tip" /></joint></robot>')  # fmt: skip
    elif case == "doctype":  # an internal entity that a lenient reader expands: lower="-0.&u;5" -> -0.5
        lower = re.search(r'lower="([-0-9.e]+)"', text).group(0)
        text = '<!DOCTYPE robot [<!ENTITY u "">]>\n' + text.replace(lower, 'lower="-0.&u;5"', 1)
    else:
        text = _edit(text, '<axis xyz="0.0 1.0 0.0" />', '<axis xyz="0 1" />')
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(UrdfError) as err:
        load_urdf(path)
    assert needle in str(err.value) and "\n" not in str(err.value), str(err.value)


def test_a_tip_named_twice_is_refused(tmp_path, capsys):
    path = tmp_path / "h.urdf"
    path.write_text(_urdf_text())
    with pytest.raises(UrdfError, match="'finger1_tip' is named twice"):
        load_urdf(path, tips=("finger1_tip", "finger1_tip", "finger3_tip"))
    err = _one_line_exit_2(capsys, "workspace", "--urdf", str(path), "--tips", "finger2_tip,finger3_tip,finger2_tip")
    assert "named twice" in err


def test_names_with_control_characters_export_well_formed_files(tmp_path):
    hand = dataclasses.replace(hs.Hand.from_design(hs.SYMMETRIC_HAND), name="bad\x01name\x1b[31m\x7f")
    for text in (to_urdf(hand), to_mjcf(hand)):
        root = ET.fromstring(text)  # raises on a character XML cannot hold
        assert (root.get("name") or root.get("model")) == "handsynth_bad_name_[31m_"
    path = tmp_path / "h.urdf"
    path.write_text(to_urdf(hand))
    assert load_urdf(path).name == "handsynth_bad_name_[31m_"


# -- 4. one line, never a traceback --------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("finger = 3\n", "finger = 3 must be three [[finger]] tables, not a int"),
        ("finger = [1, 2, 3]\n", "must be three [[finger]] tables, not a list of values"),
        ('finger = "abc"\n', "must be three [[finger]] tables, not a str"),
        ("a = " + "[" * 5000 + "]" * 5000 + "\n", "nests arrays or tables too deeply to read"),
    ],
)
def test_malformed_hand_files_are_one_line(tmp_path, capsys, text, needle):
    f = tmp_path / "h.toml"
    f.write_text(text)
    assert needle in _one_line_exit_2(capsys, "workspace", "--hand", str(f))


def test_deep_nesting_in_any_toml_is_one_line(tmp_path, capsys):
    f = tmp_path / "deep.toml"
    f.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    for argv in (["sweep", str(f), "--out", str(tmp_path / "o")], ["optimize", str(f), "--out", str(tmp_path / "p")]):
        assert "nests arrays or tables too deeply" in _one_line_exit_2(capsys, *argv)
    assert not (tmp_path / "o").exists() and not (tmp_path / "p").exists()


def test_paths_that_are_no_hand_file_say_what_they_are(tmp_path, capsys):
    assert "the path is empty" in _one_line_exit_2(capsys, "workspace", "--hand", "")
    assert "the path is empty" in _one_line_exit_2(capsys, "sweep", " ", "--out", str(tmp_path / "o"))
    assert "'.' is a directory" in _one_line_exit_2(capsys, "workspace", "--hand", ".")  # not "empty"
    assert "not a regular file (a device, FIFO or socket)" in _one_line_exit_2(capsys, "workspace", "--hand",
                                                                                "/dev/zero")  # fmt: skip
    import os

    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    assert "not a regular file" in _one_line_exit_2(capsys, "workspace", "--hand", str(fifo))  # never opened


def test_a_list_as_an_objective_or_a_method_is_one_line(tmp_path, capsys):
    base = ('[optimize]\nname = "x"\ngrid = "coarse"\nbudget = 4\n[variables]\npr = [1.0, 2.0]\nl = [0.3, 0.6]\n'
            '[fixed]\nor = 0.3\n')  # fmt: skip
    for extra, needle in (('[objective]\nmaximize = ["under_actuated"]\n', "objective.maximize = ['under_actuated']"),
                          ('[objective]\nmaximize = "under_actuated"\naggregate = ["mean"]\n', "aggregate"),
                          ):  # fmt: skip
        f = tmp_path / "s.toml"
        f.write_text(base + extra)
        assert needle in _one_line_exit_2(capsys, "optimize", str(f), "--out", str(tmp_path / "o"))
    f.write_text(base.replace('grid = "coarse"', 'grid = ["coarse"]') + '[objective]\nmaximize = "kinematic"\n')
    assert "grid" in _one_line_exit_2(capsys, "optimize", str(f), "--out", str(tmp_path / "o"))
    f.write_text('[sweep]\nname = "x"\ngrid = ["tiny"]\n[axes]\npr = [1.5]\n')
    assert "grid" in _one_line_exit_2(capsys, "sweep", str(f), "--out", str(tmp_path / "o"))


def test_one_variable_problems_run(tmp_path):
    from handsynth.optimize import parse_spec, run

    spec = {"optimize": {"name": "one", "grid": "coarse", "budget": 24, "seed": 3},
            "variables": {"kr": [1, 10]}, "fixed": {"pr": 1.5, "l": 0.5, "or": 0.5, "tr": 0.9},
            "objective": {"maximize": "under_actuated"}}  # fmt: skip
    result = run(parse_spec(spec), tmp_path / "one", workers=1, plots=False)
    df = result.history
    assert 5 <= len(df) <= 24 and df["key"].is_unique
    best = result.best
    # The stored count is the engine's for that design (an independent evaluation).
    d = hs.HandDesign(Pr=1.5, l=0.5, Or=0.5)
    assert best["under_actuated"] == workspace(d, hs.ManipulationParams(Kr=best["kr"], Tr=0.9), grid=COARSE,
                                               engine="numpy").under_actuated  # fmt: skip
    # At least as good as a plain scan of five designs.
    scan = [workspace(d, hs.ManipulationParams(Kr=k, Tr=0.9), grid=COARSE).under_actuated
            for k in (1, 3.25, 5.5, 7.75, 10)]  # fmt: skip
    assert best["obj_under_actuated"] >= max(scan)


def test_plot_on_an_optimize_folder_says_what_it_is(tmp_path, capsys):
    from handsynth.optimize import parse_spec, run

    spec = {"optimize": {"name": "p", "grid": "tiny", "budget": 4, "seed": 1},
            "variables": {"pr": [1.0, 2.0], "l": [0.4, 0.6]}, "fixed": {"or": 0.5},
            "objective": {"maximize": "under_actuated"}}  # fmt: skip
    out = tmp_path / "opt"
    run(parse_spec(spec), out, workers=1, plots=False)
    before = sorted(p.name for p in out.iterdir())
    err = _one_line_exit_2(capsys, "plot", str(out), "--out", str(tmp_path / "p.png"))
    assert "holds an optimization (history.parquet), not a sweep" in err and "--force" not in err
    err = _one_line_exit_2(capsys, "sweep", "paper-stiffness", "--out", str(out), "--force")
    assert "holds an optimization" in err
    assert sorted(p.name for p in out.iterdir()) == before  # its spec.json, its guard, untouched


@pytest.mark.parametrize("command", ["workspace", "sweep", "optimize", "export", "validate", "explore", "plot"])
def test_help_says_each_default_once(capsys, command):
    code, out, _ = run_cli(capsys, command, "--help")
    assert code == 0
    assert "(default: None)" not in out
    assert not re.search(r"\(default: [^)]*\)\s*\(default:", out.replace("\n", " ")), out


# -- 5. the default path -----------------------------------------------------------------------------
def test_kappa_is_computed_on_first_access_and_is_the_reference_engines(monkeypatch):
    from handsynth.engines import fast_engine

    calls = []
    real = fast_engine._kappa

    def counted(*args):
        calls.append(1)
        return real(*args)

    monkeypatch.setattr(fast_engine, "_kappa", counted)
    res = workspace(hs.SYMMETRIC_HAND, grid=COARSE, engine="fast")  # detail=True, the default
    assert calls == []
    k = res.kinematics.kappa
    assert calls == [1]
    assert res.kinematics.kappa is k and calls == [1]  # kept
    assert not k.flags.writeable
    ref = workspace(hs.SYMMETRIC_HAND, grid=COARSE, engine="numpy").kinematics.kappa
    import numpy as np

    assert np.allclose(k, ref, equal_nan=True, rtol=1e-9)


def test_a_short_optimize_run_closes_its_cluster_quietly(tmp_path):
    """The local cluster is closed so that no worker logs a lost heartbeat (it did, sometimes,
    on short runs): a few runs, each with nothing at all on stderr."""
    import subprocess
    import sys

    spec = tmp_path / "short.toml"
    spec.write_text('[optimize]\nname = "short"\ngrid = "tiny"\nbudget = 8\nseed = 1\n[variables]\npr = [1.0, 2.0]\n'
                    'l = [0.3, 0.6]\n[fixed]\nor = 0.5\n[objective]\nmaximize = "under_actuated"\n')  # fmt: skip
    for k in range(3):
        argv = ["optimize", str(spec), "--out", str(tmp_path / f"o{k}"), "--no-plots", "--no-progress"]
        out = subprocess.run([sys.executable, "-m", "handsynth", *argv], capture_output=True, text=True, timeout=300)
        assert out.returncode == 0 and out.stderr == "", out.stderr[-2000:]
