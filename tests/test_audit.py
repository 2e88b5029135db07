"""The defects of the audit of issue 28, one test each (each failed before its fix)."""

from __future__ import annotations

from pathlib import Path

import pytest

import handsynth as hs
from handsynth.expr import parse_number

from .conftest import run_cli

ACT = ["t1", "t2", "t3", "m1", "m2", "m3"]


# 8. Digit separators: float() reads "0_5" as 5 and int() "1_0" as 10.
@pytest.mark.parametrize("text", ["0_5", "1_0", "1_000.5", "pi_"])
def test_digit_separators_are_not_numbers(text):
    with pytest.raises(ValueError, match="not a number"):
        parse_number(text)


def test_digit_separators_are_refused_on_the_command_line_and_in_paths(capsys):
    from handsynth.manipulate import parse_path

    code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", "--kr", "0_5")
    assert code == 2 and "'0_5' is not a number" in err and err.count("\n") == 1
    for path in ("t1=1_0", "t1=0.1@1_0"):
        with pytest.raises(hs.ParameterError):
            parse_path(path, ACT)
    assert parse_path("t1=pi/100@10", ACT)[0][0]["t1"] == pytest.approx(0.0314159265)


# 2. The optimizer rebuilt a general hand's fingers without their DH offset.
def test_the_optimizer_keeps_a_fingers_offset():
    pytest.importorskip("cma", reason="the optimize extra is not installed (make test installs it)")
    from handsynth.hands.handfile import load_hand
    from handsynth.optimize import parse_spec

    base = load_hand("barrett")
    spec = parse_spec({"optimize": {"name": "b", "grid": "coarse", "hand": "barrett"},
                       "variables": {"finger2.gamma": [0.5, 1.5]}, "objective": {"maximize": "kinematic"}})  # fmt: skip
    hand, params = spec.build(spec.values({"finger2.gamma": base.hand.fingers[1].gamma}, spec.cases[0]))
    assert [f.offset for f in hand.fingers] == [f.offset for f in base.hand.fingers] != [0.0, 0.0, 0.0]
    grid = hs.get_grid("coarse")
    assert hs.workspace(hand, params, grid).kinematic == hs.workspace(base.hand, params, grid).kinematic > 0


# 3. best.toml gives back the optimum: every field of the base hand file survives it.
def test_best_toml_gives_back_every_field_of_the_hand_file(tmp_path, client, capsys):
    pytest.importorskip("cma", reason="the optimize extra is not installed (make test installs it)")
    import dataclasses
    import math

    from handsynth.hands.handfile import load_hand, presets
    from handsynth.optimize import parse_spec, run

    src = tmp_path / "mine.toml"  # the coupled Barrett with an unbounded theta2 on finger 1
    raw = presets()["barrett-coupled"].read_text()
    raw = raw.replace('theta2 = ["-pi/2", "2.44 - pi/2"]', 'theta2 = ["-inf", "inf"]', 1)
    raw = raw[: raw.index("\n[units]")]  # its own [units] (issue 39 item 32) replaced by this test's
    src.write_text(raw + "\n[units]\nfinger_length = 0.14\npulley_radius = [0.06, 0.07, 0.08]\n")
    base = load_hand(src)
    assert base.hand.fingers[0].limits.theta2 == (-math.inf, math.inf) and base.actuation.kp == 10000
    spec = parse_spec({"optimize": {"name": "b", "grid": "coarse", "hand": str(src), "budget": 4, "seed": 1},
                       "variables": {"finger2.gamma": [0.9, 1.2]}, "objective": {"maximize": "kinematic"}})  # fmt: skip
    result = run(spec, tmp_path / "out", client=client, plots=False)
    best = load_hand(tmp_path / "out" / "best.toml")
    want, _ = spec.build(spec.values({"finger2.gamma": result.best["finger2.gamma"]}, spec.cases[0]))

    def fields(f):  # the limits' names are the file's
        d = dataclasses.asdict(f)
        d["limits"] = {k: v for k, v in d["limits"].items() if k != "name"}
        return d

    assert [fields(f) for f in best.hand.fingers] == [fields(f) for f in want.fingers]
    assert best.actuation == base.actuation  # the spread motor and kp
    assert best.units == base.units == {"finger_length": 0.14, "pulley_radius": (0.06, 0.07, 0.08)}
    # The file's first line reproduces the optimizer's count, the finger's own limits applied.
    first = (tmp_path / "out" / "best.toml").read_text().splitlines()[0]
    argv = first.lstrip("# ").split()[1:]
    assert "--limits" not in argv
    argv[argv.index("best.toml")] = str(tmp_path / "out" / "best.toml")
    code, out, _ = run_cli(capsys, *argv, "--json")
    assert code == 0
    import json

    assert json.loads(out)["kinematic"] == result.best["kinematic"]


# 7. validate had a k2 default of its own, so a hand file's [manipulation] k2 never applied.
def test_validate_takes_the_hand_files_k2(tmp_path, capsys, monkeypatch):
    pytest.importorskip("mujoco", reason="the interop extra is not installed (make test installs it)")
    import handsynth.interop.mujoco_check as mc

    seen = []

    def fake(hand, params, *args, **kwargs):
        seen.append(params.k2)
        raise hs.ParameterError("stop here")  # the parameters are what this test is about

    monkeypatch.setattr(mc, "check_mujoco", fake)
    f = tmp_path / "h.toml"
    f.write_text('name = "h"\n[design]\npr = 1.5\n[manipulation]\nk2 = 0.25\n')
    assert run_cli(capsys, "validate", "--mujoco", "--grid", "coarse", "--hand", str(f))[0] == 2
    assert run_cli(capsys, "validate", "--mujoco", "--grid", "coarse")[0] == 2
    assert run_cli(capsys, "validate", "--mujoco", "--grid", "coarse", "--hand", str(f), "--k2", "0.5")[0] == 2
    assert seen == [0.25, 0.001, 0.5]


# 11. reach on a grid with no held pose ended in "argmin of an empty sequence".
def test_reach_with_no_held_grid_pose_says_so(capsys):
    code, out, err = run_cli(capsys, "reach", "--grid", "coarse", "--kp", "10", "--start", "0,0,0.85")
    assert code == 2 and "Traceback" not in err and err.count("\n") == 1
    assert "no pose of the grid 'coarse' is held at kp = 10" in err


# 14. compare took --kp without --stability silently; workspace refuses it.
def test_compare_refuses_kp_without_stability(capsys):
    code, _, err = run_cli(capsys, "compare", "paper-symmetric", "--grid", "coarse", "--kp", "50")
    assert code == 2 and "--kp needs --stability" in err


# 15. hands said "the options'" for presets whose fingers carry their own limits.
def test_hands_names_each_fingers_own_limits(capsys):
    code, out, _ = run_cli(capsys, "hands")
    assert code == 0
    rows = {line.split()[0]: line for line in out.splitlines()[1:] if line.strip()}
    for name in ("barrett", "barrett-coupled", "ihy-general", "ihy-general-coupled"):
        assert "each finger's own" in rows[name] and "the options'" not in rows[name]
    assert "the options'" in rows["paper-symmetric"]


# 16. fingers = [true] ran as finger 1 (a bool is an int to Python).
def test_a_motor_on_finger_true_is_refused():
    from handsynth.hands.handfile import HandFileError, parse_hand

    for fingers in ([True], [2, False]):
        data = {"design": {"pr": 1.5}, "actuation": {"motor": [{"name": "m", "fingers": fingers}]}}
        with pytest.raises(HandFileError, match=r"fingers = .* must be a list of fingers 1-3"):
            parse_hand(data)


# 9, 10, 12. A servo stiffness past any real servo: the margins came out 0 at 1e308, the solver
# ended in a LinAlgError traceback at 1e307, a sweep spec took "inf" and failed on the worker.
# Every route now refuses it at the documented bound (BOUNDS["kp"], a million k2).
@pytest.mark.parametrize("argv", [
    ("workspace", "--grid", "coarse", "--stability", "--kp", "1e308"),
    ("manipulate", "--grid", "coarse", "--path", "t1=0.01@2", "--kp", "1e307"),
    ("reach", "--grid", "coarse", "--kp", "1e307"),
    ("compare", "paper-symmetric", "--grid", "coarse", "--stability", "--kp", "1e307"),
])  # fmt: skip
def test_an_extreme_servo_stiffness_is_one_line(capsys, argv):
    code, _, err = run_cli(capsys, *argv)
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert "outside the allowed range (0, 1e+06]" in err


def test_an_extreme_servo_stiffness_is_refused_in_files_specs_and_the_explorer():
    from handsynth.design import BOUNDS
    from handsynth.hands.handfile import HandFileError, parse_hand
    from handsynth.sweep.spec import SpecError, parse_spec

    assert BOUNDS["kp"].hi == 1e6
    with pytest.raises(HandFileError, match=r"kp = 1e\+308 is outside the allowed range \(0, 1e\+06\]"):
        parse_hand({"design": {"pr": 1.5}, "actuation": {"kp": 1e308}})
    for bad in ("inf", "1e308*10", 2e6):
        spec = {"sweep": {"name": "s", "grid": "coarse", "outputs": ["counts", "stability"], "kp": bad},
                "axes": {"pr": [1.5]}}  # fmt: skip
        with pytest.raises(SpecError, match=r"^spec: sweep\.kp = .* is outside the allowed range \(0, 1e\+06\]"):
            parse_spec(spec)
    pytest.importorskip("dash", reason="the viz extra is not installed (make test installs it)")
    from handsynth.viz.explore import parse_servo

    with pytest.raises(hs.ParameterError, match="outside the allowed range"):
        parse_servo("1e307")
    assert parse_servo("1e6") == 1e6


# 13. A motor named finger1_tendon exported an MJCF with two actuators finger1_tendon_motor.
@pytest.mark.parametrize("name", ["finger1_tendon", "finger2_motor1", "finger3"])
def test_a_motor_named_as_the_exports_own_parts_is_refused(name):
    from handsynth.hands.handfile import HandFileError, parse_hand

    data = {"design": {"pr": 1.5}, "actuation": {"motor": [{"name": name, "fingers": [2, 3], "ratios": [1, -1]}]}}
    with pytest.raises(HandFileError, match="are the exports' own"):
        parse_hand(data)
    ok = {"design": {"pr": 1.5}, "actuation": {"motor": [{"name": "spread", "fingers": [2, 3], "ratios": [1, -1]}]}}
    assert "spread" in parse_hand(ok).actuation.names


# 17. NumPy's RuntimeWarnings reached stderr before the one-line error. Run as users run it (a
# process of its own: in this one pytest would catch the warnings before they reach stderr).
def test_overflowing_inputs_are_one_line_without_warnings(tmp_path):
    import subprocess
    import sys

    def cli(*argv):
        out = subprocess.run([sys.executable, "-m", "handsynth", *argv], capture_output=True, text=True)
        return out.returncode, out.stderr

    code, err = cli("manipulate", "--grid", "coarse", "--start=0,0,1e308", "--path", "t1=0.01@2")
    assert code == 2 and err.count("\n") == 1 and "Warning" not in err and "must lie in [-100, 100]" in err
    f = tmp_path / "g.toml"
    f.write_text('name = "g"\n[design]\npr = 1.5\n[[actuation.motor]]\nname = "spread"\nfingers = [2, 3]\n'
                 'ratios = ["1e308", "-1e308"]\n')  # fmt: skip
    code, err = cli("manipulate", "--grid", "coarse", "--hand", str(f), "--path", "spread=0.01@2")
    assert code == 2 and err.count("\n") == 1 and "Warning" not in err and "1e-6 <= |ratio| <= 1e6" in err


# 6. export --render drew a coupled hand without its couplings, at a free-joint-1 pose.
def test_a_coupled_hand_is_rendered_with_its_couplings_at_a_pose_that_meets_them(tmp_path):
    mujoco = pytest.importorskip("mujoco", reason="the interop extra is not installed (make test installs it)")
    import subprocess
    import sys

    from handsynth.hands.handfile import load_hand
    from handsynth.interop.export import to_mjcf
    from handsynth.interop.mujoco_check import _place
    from handsynth.interop.render import _coupled_grasp

    hf = load_hand("yale-model-o-coupled")  # the thumb's joint 1 fixed at 0, theta21 = -theta31
    h = hs.Hand.from_design(hf.hand)
    options = hs.ModelOptions(limits=hf.limits) if hf.limits is not None else hs.ModelOptions()
    sample = _coupled_grasp(h, hf.params(), options, "coarse", 0.1, hf.actuation)
    q = sample["q"]
    assert abs(q[0, 0]) < 1e-9 and abs(q[1, 0] + q[2, 0]) < 1e-9
    model = mujoco.MjModel.from_xml_string(to_mjcf(h, hf.params(), options, finger_length=0.1,
                                                   couplings=hf.actuation))  # fmt: skip
    assert model.neq == 2  # the fixed thumb and the spread gear
    data = mujoco.MjData(model)
    _place(model, data, sample)
    assert abs(data.qpos[model.joint("finger1_joint1").qposadr[0]]) < 1e-9
    # As a user runs it: export --render --hand yale-model-o-coupled, in a process of its own.
    frame = tmp_path / "frame.png"
    out = subprocess.run([sys.executable, "-m", "handsynth", "export", "--format", "mjcf", "--hand",
                          "yale-model-o-coupled", "--out", str(tmp_path / "h.xml"), "--grid", "coarse", "--render",
                          str(frame)], capture_output=True, text=True, timeout=300)  # fmt: skip
    if out.returncode == 2 and "cannot render here" in out.stderr:
        pytest.skip(f"no OpenGL context for MuJoCo on this machine: {out.stderr.strip()}")
    assert out.returncode == 0, out.stderr
    assert frame.read_bytes()[:4] == b"\x89PNG"


# 6. validate --mujoco drew a coupled hand's poses from the grid (free joints 1) and drove its
# MJCF without the couplings.
def test_validate_holds_a_coupled_hand_on_its_couplings():
    mujoco = pytest.importorskip("mujoco", reason="the interop extra is not installed (make test installs it)")
    import numpy as np

    from handsynth.hands.handfile import load_hand
    from handsynth.interop import mujoco_check as mc
    from handsynth.interop.export import to_mjcf
    from handsynth.interop.samples import workspace_samples

    hf = load_hand("yale-model-o-coupled")  # the thumb's joint 1 fixed at 0, theta21 = -theta31
    h, params = hs.Hand.from_design(hf.hand), hs.ManipulationParams(k2=0.001)
    pool = workspace_samples(h, 40, params, grid="coarse", kind="fully_actuated", seed=0)
    under, fail = mc._coupled_samples(h, params, hs.ModelOptions(), hf.actuation, pool, 0.1)
    assert len(under) >= 5 and len(fail) >= 5
    for s in under + fail:  # on the couplings, as the hand file states them
        q = np.asarray(s["q"]).reshape(3, 3)
        assert abs(q[0, 0]) < 1e-9 and abs(q[1, 0] + q[2, 0]) < 1e-9
    model = mujoco.MjModel.from_xml_string(to_mjcf(h, params, finger_length=0.1, couplings=hf.actuation))
    assert model.neq == 2 and model.actuator("spread_motor").id >= 0
    # The model's equilibria are MuJoCo's: 5 ms after the start the under-actuated poses have
    # hardly moved, where the poses without an equilibrium (a cone, a pushing tendon) already
    # move ten times as far (2026-12-20: 7e-5 L against 9e-4 L; with the spread motor's force
    # left out, 8e-4 L against 1e-3 L).
    check = mc.check_mujoco(h, params, grid="coarse", samples=10, settle=0.005, couplings=hf.actuation)
    ua, out = check.groups
    assert ua.n == out.n == 10
    assert ua.median_drift < 0.25 * out.median_drift, check.table()


# Newcomer 2: validate --mujoco ran force control only (without saying so), labelled a user's
# hand by its path, and let MuJoCo's warnings through to the terminal.
def test_validate_reports_both_controls_by_name_and_no_warnings(tmp_path):
    pytest.importorskip("mujoco", reason="the interop extra is not installed (make test installs it)")
    import subprocess
    import sys

    f = tmp_path / "mine.toml"
    f.write_text('name = "my hand"\n[design]\npr = 1.5\n')
    out = subprocess.run([sys.executable, "-m", "handsynth", "validate", "--mujoco", "--hand", str(f), "--grid",
                          "coarse", "--samples", "3", "--k2", "0.5"], capture_output=True, text=True,
                         timeout=300)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "MuJoCo check of my hand:" in out.stdout and "mine.toml" not in out.stdout
    assert "force control: under-actuated workspace" in out.stdout
    assert "servos kp = 100 k2: under-actuated" in out.stdout
    assert "WARNING" not in out.stderr + out.stdout and "blew up" in out.stdout  # k2 0.5: they do blow up


def test_mujocos_servo_holding_agrees_with_the_models_prediction():
    """The servo group of validate against the model's held test, on a coupled hand (2026-12-20: 8
    of 10 poses predicted held and held, 2 predicted gone and gone)."""
    pytest.importorskip("mujoco", reason="the interop extra is not installed (make test installs it)")
    import numpy as np

    from handsynth.hands.handfile import load_hand
    from handsynth.interop.mujoco_check import check_mujoco

    hf = load_hand("yale-model-o-coupled")
    check = check_mujoco(hf.hand, hs.ManipulationParams(k2=0.001), grid="coarse", samples=10, couplings=hf.actuation,
                         kp=100.0)  # fmt: skip
    servo = check.groups[2]
    assert servo.name == "servos kp = 100 k2: under-actuated" and servo.n == 10
    assert 0 < servo.predicted.sum() < servo.n  # both outcomes predicted: the test can tell them apart
    assert np.mean(servo.held == servo.predicted) >= 0.9, check.table()


# 4. manipulate named the wrong stop at coarse steps: "limit at finger 1" at 10 steps, where
# steps of 1e-4 rad stop on "tendon 1 slack" at +0.1646, inside the failed coarse step.
def test_the_stop_reason_does_not_depend_on_the_step_size():
    from handsynth import manipulate as mp

    g = mp.start_grasp(hs.SYMMETRIC_HAND, grid=hs.get_grid("coarse"))
    fine = mp.follow(hs.SYMMETRIC_HAND, g, "t1=0.2@2000")  # every step checked: no bisection decides
    assert fine.stop == "tendon 1 slack" and 0.164 < fine.u[-1, 0] - g.u[0] < 0.165
    for n in (10, 40):
        assert mp.follow(hs.SYMMETRIC_HAND, g, f"t1=0.2@{n}").stop == fine.stop, n


# 5. reach took a geared hand's held set from the paper hand's stability model: of 60 reached
# poses, start_grasp (the hand's own actuation) found 19 unstable.
def test_every_pose_reach_reports_is_held_under_the_hands_own_gears(tmp_path):
    import numpy as np

    from handsynth import manipulate as mp
    from handsynth.hands.handfile import load_hand
    from handsynth.manipulate.system import _log

    f = tmp_path / "geared.toml"
    f.write_text('name = "geared"\n[design]\npr = 1.5\n' + "".join(
        f'[[actuation.motor]]\nname = "g{i}"\nfingers = [{i}]\nratios = [2]\n' for i in (1, 2, 3)))  # fmt: skip
    hf = load_hand(f)
    grid = hs.get_grid("coarse")
    reach = mp.reachable(hf.hand, actuation=hf.actuation, kp=300.0, grid=grid)
    assert reach.method == "grid" and reach.n > 100
    pick = np.random.default_rng(0).choice(reach.n, size=30, replace=False)
    refused = []
    for k in pick:
        start = [*reach.p[k], *_log(reach.R[k])]
        try:
            mp.start_grasp(hf.hand, start, actuation=hf.actuation, kp=300.0)
        except hs.ParameterError as exc:
            refused.append(str(exc))
    assert refused == []


# Newcomer 9: wording. "half held above kp = 59.63" read backwards; --no-plots said "(default: True)".
def test_the_holding_line_says_what_the_quantiles_mean(capsys):
    code, out, _ = run_cli(capsys, "workspace", "--grid", "coarse", "--stability")
    assert code == 0 and "half held above" not in out
    assert "servos stiffer than kp = " in out and " hold half the poses, stiffer than " in out


def test_no_flag_says_default_true_or_false():
    from handsynth.cli.reference import reference_markdown  # every command's --help, as docs/cli.md

    text = reference_markdown()
    assert "--no-plots" in text and "(default: True)" not in text and "(default: False)" not in text


# Newcomer 4: the tendon's sign. A positive command takes the tendon in and flexes the finger: its
# excursion L = theta_2 + Tr theta_3 (the joint angles of the path, not the command) grows.
def test_a_positive_tendon_command_flexes_the_finger():
    from handsynth import manipulate as mp

    g = mp.start_grasp(hs.SYMMETRIC_HAND, grid=hs.get_grid("coarse"))
    tr = hs.SYMMETRIC_PARAMS.Tr
    for change, sign in ((0.05, 1.0), (-0.05, -1.0)):
        t = mp.follow(hs.SYMMETRIC_HAND, g, f"t1={change}@20")
        excursion = t.q[:, 0, 1] + tr * t.q[:, 0, 2]
        assert t.steps == 20 and sign * (excursion[-1] - excursion[0]) > 0.01
    text = (Path(__file__).resolve().parents[1] / "docs" / "manipulation.md").read_text()
    assert "`t1` is let out by 0.05" not in text and "`t1` is taken in by 0.05" in text


# Newcomer 7: a misread alpha was never shown. The base and contact angles in degrees.
def test_the_base_and_contact_angles_are_shown_in_degrees(capsys):
    code, out, _ = run_cli(capsys, "workspace", "--grid", "coarse", "--alpha", "2*pi/3")
    assert code == 0 and "bases at 180/120/-120 deg, contacts at 180/60/-60 deg" in out
    code, out, _ = run_cli(capsys, "hands")
    assert "bases (deg)" in out and "180/90/-90" in out.split("barrett ", 1)[1].splitlines()[0]
    code, out, _ = run_cli(capsys, "compare", "paper-symmetric", "barrett", "--grid", "coarse")
    rows = {line.split()[0]: line for line in out.splitlines()[1:3]}
    assert "180/60/-60" in rows["paper-symmetric"] and "180/90/-90" in rows["barrett"]


# Newcomer 6: manipulate's numbers had no units, and "limit at finger 1" named neither the joint,
# its angle nor the limit (nor did --json).
def test_manipulate_says_units_and_which_limit(capsys):
    import json
    import math

    code, out, _ = run_cli(capsys, "manipulate", "--grid", "coarse", "--hand", "schunk-sdh2", "--path", "t2=0.8@200")
    assert code == 0 and "finger lengths" in out and "commands (rad)" in out
    line = next(x for x in out.splitlines() if x.startswith("path"))
    assert "limit at finger 2 (joint 3 of finger 2 reached its upper limit 90.00 deg" in line
    code, out, _ = run_cli(capsys, "manipulate", "--grid", "coarse", "--hand", "schunk-sdh2", "--path", "t2=0.8@200",
                           "--json")  # fmt: skip
    doc = json.loads(out)
    assert doc["stop"] == "limit at finger 2" and doc["stop_detail"].startswith("joint 3 of finger 2 reached")
    # the joint angle of the path's last step is at that limit (the schunk-sdh2 preset's theta3 <= pi/2)
    from handsynth import manipulate as mp
    from handsynth.hands.handfile import load_hand

    hf = load_hand("schunk-sdh2")
    options = hs.ModelOptions(limits=hf.limits)
    g = mp.start_grasp(hf.hand, params=hf.params(), options=options, grid=hs.get_grid("coarse"))
    t = mp.follow(hf.hand, g, "t2=0.8@200", params=hf.params(), options=options)
    assert t.stop_detail == doc["stop_detail"] and abs(t.q[-1, 1, 2] - math.pi / 2) < 0.02


# Newcomer 8: finger 2 was blue in the workspace view and green in the motion view and the
# manipulate --html page. One colour a finger in every view.
def test_each_finger_has_one_colour_in_every_view(tmp_path, monkeypatch):
    pytest.importorskip("plotly", reason="the viz extra is not installed (make test installs it)")
    from handsynth import manipulate as mp
    from handsynth.viz.figures import result_figure
    from handsynth.viz.motion import motion_figure

    grid = hs.get_grid("coarse")
    ws = result_figure(hs.workspace(hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, grid=grid))
    t = mp.follow(hs.SYMMETRIC_HAND, mp.start_grasp(hs.SYMMETRIC_HAND, grid=grid), "t1=0.02@4")
    mv = motion_figure(hs.SYMMETRIC_HAND, t)

    def colours(fig):
        return [next(tr.line.color for tr in fig.data if tr.name == f"finger {i}") for i in (1, 2, 3)]

    assert colours(ws) == colours(mv) and len(set(colours(ws))) == 3
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.colors as mc
    import matplotlib.pyplot as plt

    from handsynth.viz.motion import plot_trajectory

    kept = []
    monkeypatch.setattr(plt, "close", kept.append)  # keep the figure plot_trajectory drew
    plot_trajectory(hs.SYMMETRIC_HAND, t, tmp_path / "path.png")
    (fig,) = kept
    lines = {ln.get_label(): mc.to_hex(ln.get_color()) for ln in fig.axes[0].lines}
    assert [lines[f"finger {i}"] for i in (1, 2, 3)] == colours(ws)


# Newcomer 10: compare --plot hid the small hands on a linear axis, had no value labels and
# labelled hands by file name; reach.png had no colour bar.
def test_the_compare_and_reach_figures_say_what_they_show(tmp_path, capsys, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kept = []
    monkeypatch.setattr(plt, "close", kept.append)
    f = tmp_path / "my-file.toml"
    f.write_text('name = "my hand"\n[design]\npr = 1.25\nl = 0.5\nor = 0.3\n')
    code, out, _ = run_cli(capsys, "compare", str(f), "barrett", "--grid", "coarse", "--plot", str(tmp_path / "c.png"))
    assert code == 0
    (ax,) = kept[-1].axes
    assert ax.get_yscale() == "log"
    assert [t.get_text() for t in ax.get_xticklabels()] == ["my hand", "barrett"]
    labels = {t.get_text() for t in ax.texts}
    assert {"127", "11"} <= labels  # the barrett's coarse-grid counts, written on their bars
    code, _, _ = run_cli(capsys, "reach", "--grid", "coarse", "--plot", str(tmp_path / "r.png"))
    assert code == 0
    assert [a.get_ylabel() for a in kept[-1].axes].count("tilt (deg)") >= 3  # two colour bars and the panel


# Newcomer 3: no physical units. kp was only "in units of k2"; nothing turned 110 k2 into a
# servo setting (the pulley radius was not in the model), forces and margins had no newtons.
def test_physical_scale_by_hand():
    """The conversions of docs/glossary.md "SI units", derived by hand: a tendon of tension T on a
    pulley of radius r puts T r on joint 2 (the model's tendon force, units of k2), and a servo
    of kp k2 per rad of the tendon coordinate L_i = x / r is kp k2 / r^2 per metre of tendon."""
    from handsynth.hands.units import PhysicalScale

    s = PhysicalScale(finger_length=0.11, k2=0.02, pulley_radius=(0.08, 0.08, 0.1))
    r1, r3 = 0.08 * 0.11, 0.1 * 0.11  # m
    assert s.mm(0.5) == pytest.approx(55.0)
    assert s.motor_stiffness(110) == pytest.approx(2.2)  # N m/rad
    assert s.tendon_stiffness(110, 0) == pytest.approx(110 * 0.02 / r1**2 / 1000)  # N/mm: 28.4
    assert s.tendon_stiffness(110, 2) == pytest.approx(110 * 0.02 / r3**2 / 1000)
    assert s.tension(3.0, 0) == pytest.approx(3.0 * 0.02 / r1)  # N: the joint-2 torque over r
    assert s.force(2.0) == pytest.approx(2.0 * 0.02 / 0.11)  # N: units of k2 / L
    assert s.torque(2.0) == pytest.approx(0.04)  # N m
    assert PhysicalScale(0.11, 0.02).tendon_stiffness(110, 0) is None  # no radius: no N/mm


def test_si_outputs_of_workspace_manipulate_and_reach(capsys, tmp_path):
    import json

    import numpy as np

    argv = ("--grid", "coarse", "--si", "--finger-length", "0.11", "--pulley-radius", "0.08", "--json")
    code, out, err = run_cli(capsys, "workspace", "--stability", "--kp", "110", *argv)
    assert code == 0, err
    d = json.loads(out)
    si, st = d["si"], d["stability"]
    assert si["kp"]["kp_motor_Nm_per_rad"] == pytest.approx(110 * 0.5)
    assert si["kp"]["kp_tendon_N_per_mm"] == pytest.approx([110 * 0.5 / (0.08 * 0.11) ** 2 / 1000] * 3)
    assert si["force_margin_median_N"] == pytest.approx(st["force_margin_median"] * 0.5 / 0.11)
    assert si["moment_margin_median_Nm"] == pytest.approx(st["moment_margin_median"] * 0.5)
    z = si["under_actuated_extent_mm"]["z"]
    grid = hs.get_grid("coarse")
    assert grid.positions[:, 2].min() * 110 - 1e-9 <= z[0] <= z[1] <= grid.positions[:, 2].max() * 110 + 1e-9
    code, out, err = run_cli(capsys, "manipulate", "--path", "t1=0.05@20", *argv)
    assert code == 0, err
    d = json.loads(out)
    np.testing.assert_allclose(d["si"]["end_mm"], np.array(d["end"]["p"]) * 110)
    assert d["si"]["travel_mm"] == pytest.approx(d["travel"] * 110)
    traj = hs.manipulate.follow(hs.SYMMETRIC_HAND, hs.manipulate.start_grasp(hs.SYMMETRIC_HAND, grid=grid),
                                "t1=0.05@20")  # fmt: skip
    assert d["si"]["end_forces"]["t1"] == pytest.approx(traj.servo[-1, 0] * 0.5 / (0.08 * 0.11), rel=1e-6)
    assert d["si"]["end_forces"]["m2"] == pytest.approx(traj.servo[-1, 4] * 0.5, rel=1e-6, abs=1e-12)
    code, out, err = run_cli(capsys, "reach", *argv)
    assert code == 0, err
    d = json.loads(out)
    np.testing.assert_allclose(d["si"]["ranges_mm"]["x"], np.array(d["ranges"]["x"]) * 110)
    # the text output says it, in one block
    code, out, _ = run_cli(capsys, "workspace", "--stability", "--kp", "110", *argv[:-1])
    assert "in SI (finger length 110 mm, k2 0.5 N m/rad (a placeholder, not this hand's spring" in out
    assert "pulley radius 8.8 mm)" in out
    assert "55 N m/rad on a joint-1 motor, 710.2 N/mm of tendon" in out
    # with rolling pads (M10) the margins in SI are the same conversion
    code, out, err = run_cli(capsys, "workspace", "--stability", "--kp", "110", "--tip-radius", "0.05", *argv)
    assert code == 0, err
    d = json.loads(out)
    assert d["si"]["force_margin_median_N"] == pytest.approx(d["stability"]["force_margin_median"] * 0.5 / 0.11)
    assert d["stability"]["force_margin_median"] > 0
    code, out, err = run_cli(capsys, "workspace", "--stability", "--kp", "110", "--tip-radius", "0.05", *argv[:-1])
    assert "median margins at kp      force" in out and "nan" not in out.lower()


def test_units_in_hand_files_and_their_errors(tmp_path, capsys):
    from handsynth.hands.handfile import dump_hand, load_hand

    f = tmp_path / "h.toml"
    f.write_text('name = "h"\n[design]\npr = 1.5\n[units]\nfinger_length = 0.11\npulley_radius = 0.08\n')
    hf = load_hand(f)
    assert hf.units == {"finger_length": 0.11, "pulley_radius": (0.08, 0.08, 0.08)}
    again = tmp_path / "again.toml"
    again.write_text(dump_hand(hf.hand, "h", units=hf.units))
    assert load_hand(again).units == hf.units
    code, out, err = run_cli(capsys, "workspace", "--grid", "coarse", "--hand", str(f), "--si")
    assert code == 0 and "finger length 110 mm" in out and "pulley radius 8.8 mm" in out, err
    for units, needle in (("pulley_radius = 0", "units.pulley_radius = 0.0 is outside the allowed range [0.001, 1]"),
                          ("pulley_radius = [0.1, 0.2]", "one radius, or three"),
                          ("pulley_radius = 2", "[0.001, 1] (finger lengths)"),
                          ('pulley_radius = "x"', "units.pulley_radius"),
                          ("finger_length = -1", "finger_length = -1.0 is outside the allowed range [0.0001, 100]"),
                          ("mass = 3", "[units] holds finger_length")):  # fmt: skip
        f.write_text(f'name = "h"\n[design]\npr = 1.5\n[units]\n{units}\n')
        code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", "--hand", str(f))
        assert code == 2 and needle in err and err.count("\n") == 1, (units, err)
    for argv, needle in ((("--pulley-radius", "0.08"), "--pulley-radius needs --si"),
                         (("--si", "--pulley-radius", "0.1,0.2"), "one radius, or three"),
                         (("--si", "--pulley-radius", "abc"), "--pulley-radius = 'abc'"),
                         (("--si", "--pulley-radius", "1.5"), "--pulley-radius = 1.5 is outside")):  # fmt: skip
        code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", *argv)
        assert code == 2 and needle in err and err.count("\n") == 1, (argv, err)
