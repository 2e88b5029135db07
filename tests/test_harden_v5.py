"""Issue 39 (harden v5): a maker's file cannot run code, its names cannot write TOML, what it
says is never sorted or guessed into another hand, and an export keeps every field of a hand.
Each test reproduces a defect found on 78d8150 and fails there."""

from __future__ import annotations

import json
import math
import tomllib
import warnings
from dataclasses import replace

import numpy as np
import pytest

import handsynth as hs
from handsynth.engines import workspace
from handsynth.grid import get_grid
from handsynth.hands.handfile import load_hand
from tests.conftest import run_cli

pytest.importorskip("yourdfpy", reason="yourdfpy (the interop extra): make test installs it")
from handsynth.interop import UrdfError, import_urdf, to_urdf  # noqa: E402
from handsynth.interop.xacro_safe import UnsafeExpressionError, clean_message, evaluate  # noqa: E402

COARSE = get_grid("coarse")

# The escape of xacro's sandbox the audit used: no "__" name, yet os.system is reached.
ESCAPE = ("[c for c in python.vars(python.type)['__subclasses__'](python.type.mro(python.type)[1]) "
          "if 'catch_warnings' in python.str(c)][0]()._module.sys.modules['os'].system('touch {mark}')")  # fmt: skip


def _escape_file(path, mark) -> None:
    path.write_text('<?xml version="1.0"?>\n<robot name="evil" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
                    f'  <link name="${{{ESCAPE.format(mark=mark)}}}"/>\n</robot>\n')  # fmt: skip


@pytest.mark.parametrize("name, flag", [("evil.urdf", []), ("evil.urdf", ["--xacro"]), ("evil.urdf.xacro", [])])
def test_a_makers_file_cannot_run_code(tmp_path, capsys, name, flag):
    """Item 1: the audit's escape, in a .urdf (read as XML only: refused, it uses xacro), the
    same asked for with --xacro, and in a .xacro: no shell command runs, one line says why."""
    mark = tmp_path / "MARK"
    path = tmp_path / name
    _escape_file(path, mark)
    code, out, err = run_cli(capsys, "hands", "--urdf", str(path), *flag)
    assert not mark.exists(), "the file ran a shell command"
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    if name.endswith(".urdf") and not flag:
        assert "read as plain XML: give --xacro" in err
    else:
        assert "is not allowed (handsynth evaluates arithmetic" in err


def test_the_expression_evaluator_takes_arithmetic_and_properties_only():
    """Item 1's evaluator: the arithmetic xacro files use, and a refusal for everything else."""
    props = {"l1": 0.05, "prefix": "left", "n": 3}
    look = props.__getitem__
    assert evaluate("l1 * 2 + 0.01", look) == pytest.approx(0.11)
    assert evaluate("radians(90) - pi / 2", lambda k: {"pi": math.pi}.get(k) or look(k)) == pytest.approx(0.0)
    assert evaluate("math.sin(math.pi / 6)", look) == pytest.approx(0.5)
    assert evaluate("-1 if prefix == 'left' else 1", look) == -1
    assert evaluate("prefix + '_link'", look) == "left_link"
    assert evaluate("2 ** n", look) == 8
    for bad in ("python.vars(l1)", "'a' * (2 ** 31)", "[x for x in (1, 2)]", "open('x')", "l1.real",
                "(1).__class__", "xacro.load_yaml('f')", "lambda: 1", "l1[0]", "undefined_name"):  # fmt: skip
        with pytest.raises(UnsafeExpressionError):
            evaluate(bad, look)
    with pytest.raises(UnsafeExpressionError, match="integer over"):
        evaluate("10 ** 40", look)
    with pytest.raises(UnsafeExpressionError):
        evaluate("10.0 ** 400", look)  # float overflow, one line


def test_xacro_output_and_memory_are_capped(tmp_path):
    """Item 15: the 16 MiB cap is on xacro's output, not only the file: a small xacro whose
    macros expand past it is refused, and so is the 90-byte string bomb."""
    from handsynth.interop import urdf_import

    macros = [f'<xacro:macro name="m0"><link name="{"a" * 4000}"/></xacro:macro>']
    for k in range(1, 14):  # 2**13 links of 4 kB: 33 MB from 5 kB
        macros.append(f'<xacro:macro name="m{k}"><xacro:m{k - 1}/><xacro:m{k - 1}/></xacro:macro>')
    path = tmp_path / "bomb.xacro"
    path.write_text('<?xml version="1.0"?><robot name="b" xmlns:xacro="http://www.ros.org/wiki/xacro">'
                    + "".join(macros) + "<xacro:m13/></robot>")  # fmt: skip
    assert path.stat().st_size < 8192
    with pytest.raises(UrdfError, match=f"over {urdf_import.MAX_URDF_BYTES:,}|more than|nest"):
        import_urdf(path)
    small = tmp_path / "string.xacro"
    small.write_text('<robot name="s" xmlns:xacro="http://www.ros.org/wiki/xacro"><link name="${\'a\'*(2**31)}"/>'
                     "</robot>")  # fmt: skip
    with pytest.raises(UrdfError, match="not allowed"):
        import_urdf(small)


def test_xacro_errors_read_as_one_plain_line(tmp_path):
    """Item 22: no Python class names, no message said twice."""
    text = "<class 'xacrodoc.packages.PackageNotFoundError'>: Package not found: X Package not found: X"
    assert clean_message(text) == "Package not found: X"
    path = tmp_path / "pkg.xacro"
    path.write_text('<robot name="p" xmlns:xacro="http://www.ros.org/wiki/xacro">'
                    '<xacro:include filename="$(find no_such_pkg)/x.xacro"/></robot>')  # fmt: skip
    with pytest.raises(UrdfError) as err:
        import_urdf(path)
    msg = str(err.value)
    assert "<class" not in msg and msg.count("no_such_pkg") == 1 and "--package-dir DIR" in msg


def _hand_urdf(hand=None, **kw) -> str:
    return to_urdf(hand or hs.Hand.from_design(hs.SYMMETRIC_HAND), **kw)


def test_dumped_joint_names_cannot_write_toml(tmp_path, capsys):
    """Item 2: a joint name holding a line break (``&#10;``) is escaped in the dump's comments,
    and the dump reads back as the hand the file describes (its [manipulation] untouched)."""
    text = _hand_urdf().replace('"finger1_joint2"', '"f1j2&#10;[manipulation]&#10;kr = 0&#10;mu = 0&#10;#"')
    path = tmp_path / "names.urdf"
    path.write_text(text)
    dump = tmp_path / "names.toml"
    code, out, err = run_cli(capsys, "hands", "--urdf", str(path), "--dump", str(dump))
    assert code == 0, err
    doc = tomllib.loads(dump.read_text())
    assert "manipulation" not in doc and "kr" not in doc
    assert "f1j2\\n[manipulation]" in dump.read_text()  # the name, escaped, in its comment
    back = load_hand(str(dump))
    ref = workspace(hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, grid=COARSE, detail=False)
    got = workspace(back.hand, back.params(), grid=COARSE, detail=False)
    assert got.under_actuated == ref.under_actuated > 0


def _with_element(text: str, joint: str, start: str, replacement: str) -> str:
    """``text`` with the first element beginning ``start`` inside joint ``joint`` replaced, up to
    its ``/>``, by ``replacement``."""
    k = text.index(start, text.index(f'<joint name="{joint}"'))
    return text[:k] + replacement + text[text.index("/>", k) :]


def test_a_reversed_joint_range_is_refused(tmp_path):
    """Item 3: ``lower > upper`` is not sorted into a range the file does not give."""
    path = tmp_path / "reversed.urdf"
    path.write_text(_with_element(_hand_urdf(), "finger2_joint2", "<limit lower=",
                                  '<limit lower="1.2" upper="-0.3" effort="1" velocity="1" '))  # fmt: skip
    with pytest.raises(UrdfError, match=r"finger2_joint2.*lower=1.2 upper=-0.3.*not a range"):
        import_urdf(path)


def _geared_urdf(offset: str) -> str:
    """The symmetric hand with finger 3's joint 1 mimicking finger 2's (multiplier -1)."""
    text = _hand_urdf()
    k = text.index('<joint name="finger3_joint1"')
    end = text.index("</joint>", k)
    return text[:end] + f'<mimic joint="finger2_joint1" multiplier="-1" offset="{offset}"/>' + text[end:]


@pytest.mark.parametrize("offset", ["nan", "inf", "0.001"])
def test_a_mimic_offset_that_is_not_zero_is_refused(tmp_path, offset):
    """Item 4: ``offset="nan"`` is not a perfect gear (``abs(nan) > tol`` is False)."""
    path = tmp_path / "gear.urdf"
    path.write_text(_geared_urdf(offset))
    with pytest.raises(UrdfError, match="must be finite|with an offset of"):
        import_urdf(path)
    path.write_text(_geared_urdf("0"))
    assert not import_urdf(path).actuation.is_independent


def test_an_upside_down_root_frame_takes_the_side_test(tmp_path):
    """Item 5: the hand hung upside down (a root whose z = 0 holds the bases, the fingers on its
    -z) is read through the fitted frame, with the same counts as the hand itself."""
    text = _hand_urdf()
    head, body = text.split("\n", 1) if text.startswith("<?xml") else ("", text)
    k = body.index(">", body.index("<robot")) + 1
    flip = ('<link name="world"/><joint name="hang" type="fixed"><parent link="world"/><child link="palm"/>'
            '<origin xyz="0 0 0" rpy="3.141592653589793 0 0"/></joint>')  # fmt: skip
    path = tmp_path / "hung.urdf"
    path.write_text(head + "\n" + body[:k] + flip + body[k:])
    imp = import_urdf(path, default_contacts="bases")
    assert "fitted" in imp.palm.source
    ref = workspace(hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, grid=COARSE, detail=False)
    got = workspace(imp.hand, hs.SYMMETRIC_PARAMS, grid=COARSE, detail=False)
    assert (got.fully_actuated, got.under_actuated) == (ref.fully_actuated, ref.under_actuated)
    assert ref.under_actuated > 0


def test_two_tips_on_one_chain_are_refused(tmp_path):
    """Item 6: ``finger2_tip`` and a point of ``finger2_distal`` are one finger, not two."""
    path = tmp_path / "hand.urdf"
    path.write_text(_hand_urdf())
    with pytest.raises(UrdfError, match="hang off the same joint 'finger2_joint1'"):
        import_urdf(path, ("finger1_tip", "finger2_tip", "finger2_distal:0,0,0.04"), default_contacts="bases")


def _fields(hand: hs.Hand) -> list:
    out = []
    for f in hand.fingers:
        out += [f.gamma, f.radius, f.l, f.d, f.psi, f.offset, f.tip_radius, f.tip_arc, f.k2_scale, f.kr_scale,
                f.tr_scale, *f.limits.theta1, *f.limits.theta2, *f.limits.theta3]  # fmt: skip
    return out + list(np.ravel(hand.contact_array)) + list(np.ravel(hand.normal_array))


def test_every_field_survives_export_import_export(tmp_path, capsys):
    """Items 7-8: a coupled preset with pads and a pad arc through ``export --format urdf`` and
    back, twice: the fixed joint 1, the gear (and its motor's name), the pads' arc and every
    number of the hand come back, and so do the counts (the arc matters: without it they
    change)."""
    first, second = tmp_path / "a.urdf", tmp_path / "b.urdf"
    pads = ("--tip-radius", "0.05", "--tip-arc", "0.5")
    assert run_cli(capsys, "export", "--format", "urdf", "--hand", "schunk-sdh2-coupled", *pads, "--out",
                   str(first))[0] == 0  # fmt: skip
    assert run_cli(capsys, "export", "--format", "urdf", "--urdf", str(first), "--out", str(second))[0] == 0
    hf = load_hand("schunk-sdh2-coupled")
    a, b = import_urdf(first), import_urdf(second)
    for imp in (a, b):
        assert imp.actuation.fixed == hf.actuation.fixed
        assert [(m.name, m.fingers, m.ratios) for m in imp.actuation.motors] == \
            [(m.name, m.fingers, m.ratios) for m in hf.actuation.motors]  # fmt: skip
        assert all(f.tip_arc == 0.5 and abs(f.tip_radius - 0.05) < 1e-12 for f in imp.hand.fingers)
    np.testing.assert_allclose(_fields(b.hand), _fields(a.hand), atol=1e-12)
    # the symmetric hand's counts with the arc (38 on the coarse grid) survive the trip; without it 975
    sym = tmp_path / "sym.urdf"
    assert run_cli(capsys, "export", "--format", "urdf", *pads, "--out", str(sym))[0] == 0
    pad = replace(hs.Hand.from_design(hs.SYMMETRIC_HAND), name="p")
    pad = replace(pad, fingers=tuple(replace(f, tip_radius=0.05, tip_arc=0.5) for f in pad.fingers))
    ref = workspace(pad, hs.SYMMETRIC_PARAMS, grid=COARSE, detail=False)
    got = workspace(import_urdf(sym).hand, hs.SYMMETRIC_PARAMS, grid=COARSE, detail=False)
    no_arc = workspace(replace(pad, fingers=tuple(replace(f, tip_arc=None) for f in pad.fingers)),
                       hs.SYMMETRIC_PARAMS, grid=COARSE, detail=False)  # fmt: skip
    assert (got.kinematic, got.under_actuated) == (ref.kinematic, ref.under_actuated)
    assert no_arc.kinematic != ref.kinematic


def test_the_coupled_note_says_what_is_counted(capsys):
    """Item 9: the note names each finger's counted joint-1 range, and a fixed joint 1 as
    fixed in manipulate and reach; item 27: the reach hint keeps --or, --kr and --tr."""
    code, out, err = run_cli(capsys, "workspace", "--hand", "schunk-sdh2-coupled", "--grid", "coarse", "--or", "0.3",
                             "--kr", "5", "--tr", "0.8")  # fmt: skip
    assert code == 0, err
    assert "free joint 1 on every finger" not in out
    assert "finger 1 unbounded (fixed at 0.0 deg in manipulate and reach)" in out
    assert "handsynth reach --hand schunk-sdh2-coupled --or 0.3 --kr 5 --tr 0.8" in out


def test_tiny_finger_lengths_are_refused_not_divided_by(capsys):
    """Item 12: ``--finger-length 1e-170`` (in the old range) was a ZeroDivisionError traceback."""
    code, out, err = run_cli(capsys, "manipulate", "--si", "--finger-length", "1e-170", "--pulley-radius", "1",
                             "--path", "t1=0.01@2")  # fmt: skip
    assert code == 2 and "--finger-length = 1e-170 is outside the allowed range [0.0001, 100]" in err
    assert "Traceback" not in err


def test_hands_urdf_json_is_json_and_names_its_unit(tmp_path, capsys):
    """Items 19 and 25: no bare Infinity; the unit's source is the file's <handsynth_units>."""
    path = tmp_path / "hand.urdf"
    path.write_text(_hand_urdf())
    code, out, err = run_cli(capsys, "hands", "--urdf", str(path), "--json")
    assert code == 0, err
    doc = json.loads(out, parse_constant=lambda c: pytest.fail(f"not JSON: {c}"))
    assert doc["finger_length_source"] == "the file's <handsynth_units>"
    code, out, err = run_cli(capsys, "hands", "--urdf", str(path))
    assert "(the file's <handsynth_units>)" in out and "finger 1's l + d" not in out


def test_an_infinite_origin_and_a_huge_axis_are_named(tmp_path):
    """Item 20: an infinite <origin> is refused by name (not as theta2 limits (nan, nan)); an
    axis of 1e308s is a direction, not 'parallel'."""
    text = _hand_urdf()
    path = tmp_path / "inf.urdf"
    path.write_text(_with_element(text, "finger2_joint3", "<origin xyz=", '<origin xyz="0 0 inf" rpy="0 0 0" '))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning on the way
        with pytest.raises(UrdfError, match="finger2_joint3' has an <origin> that is not finite"):
            import_urdf(path, default_contacts="bases")
    big = text.replace('<axis xyz="0.0 1.0 0.0" />', '<axis xyz="0 1e308 0" />')
    assert big != text
    path.write_text(big)
    assert import_urdf(path, default_contacts="bases").hand.fingers[0].l == pytest.approx(0.5)


def test_a_missing_tip_reports_the_structure_first(tmp_path):
    """Item 23: a file with four revolute joints a finger hears that, before any tip name; a
    missing tip lists whole link names."""
    text = _hand_urdf()
    k = text.index('<joint name="finger1_tip_joint"')
    four = text[:k] + ('<link name="extra"/><joint name="extra_joint" type="revolute"><parent link="finger1_tip"/>'
                       '<child link="extra"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" '
                       'velocity="1"/></joint>') + text[k:]  # fmt: skip
    path = tmp_path / "hand.urdf"
    path.write_text(_hand_urdf())
    with pytest.raises(UrdfError, match=r"links at the end of a chain .*: finger1_tip, finger2_tip, finger3_tip"):
        import_urdf(path, ("a", "b", "c"))
    for j in (2, 3):  # every finger with four revolute joints
        k = four.index(f'<joint name="finger{j}_tip_joint"')
        four = four[:k] + (f'<link name="extra{j}"/><joint name="extra{j}_joint" type="revolute"><parent '
                           f'link="finger{j}_tip"/><child link="extra{j}"/><axis xyz="0 1 0"/><limit lower="-1" '
                           'upper="1" effort="1" velocity="1"/></joint>') + four[k:]  # fmt: skip
    path.write_text(four)
    with pytest.raises(UrdfError, match="no chain of two or three revolute joints"):
        import_urdf(path, ("a", "b", "c"))


def _alive(pid: int) -> bool:
    import os

    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie (dead, not yet reaped by its parent, init) counts as gone
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(") ", 1)[1][0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not __import__("sys").platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_the_tests_dask_processes_die_with_their_parent(tmp_path):
    """Item 37: a test run killed by SIGTERM leaves no ``dask scheduler`` or ``dask worker``
    behind (they were found retrying a gone scheduler for 54 minutes)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    pytest.importorskip("distributed")
    script = tmp_path / "parent.py"
    script.write_text(
        "import sys, time\n"
        f"sys.path.insert(0, {str(__import__('pathlib').Path(__file__).resolve().parents[1])!r})\n"
        "from tests.dask_processes import DaskProcesses\n"
        f"c = DaskProcesses({str(tmp_path / 'logs')!r}, n_workers=2)\n"
        "print(c.scheduler.pid, *[w.pid for w in c.workers], flush=True)\n"
        "time.sleep(600)\n"
    )
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        pids = [int(x) for x in parent.stdout.readline().split()]
        assert len(pids) == 3 and all(_alive(p) for p in pids)
        parent.send_signal(signal.SIGTERM)
        parent.wait(30)
        deadline = time.monotonic() + 30
        while any(_alive(p) for p in pids) and time.monotonic() < deadline:
            time.sleep(0.2)
        left = [p for p in pids if _alive(p)]
    finally:
        parent.kill()
        for p in pids if "pids" in locals() else []:
            if _alive(p):
                os.kill(p, signal.SIGKILL)
    assert not left, f"processes outlived their parent: {left}"


@pytest.mark.parametrize("engine", ["fast", "numpy"])
def test_ordinary_pads_hold_with_a_boundary_pose_reported(capsys, engine):
    """Item 10: 0.1 L pads on the coarse grid: one fully actuated pose lies within the rolling
    difference step of a finger's reach. It is reported as such and the rest of the answer
    stands (it failed the whole run, exit 2)."""
    code, out, err = run_cli(capsys, "workspace", "--tip-radius", "0.1", "--stability", "--grid", "coarse",
                             "--engine", engine)  # fmt: skip
    assert code == 0, err
    assert "1 pose lies within the rolling difference step" in out
    assert "(608 of 609 poses squeezed inside the cones)" in out
    assert f"(the {engine} (rolling pads, docs/model.md M9) engine)" in out  # item 26: the engine that ran
    assert "stability" in out.splitlines()[-1] and "workspace" in out.splitlines()[-1]  # one timing line, labelled


def test_the_undifferentiated_pose_is_the_one_at_the_reach(capsys):
    """Item 10, by an independent route: the pose left out is one whose neighbour at the
    difference step leaves a finger's reach, and the others' kp* are those of the strict
    computation on them alone."""
    from handsynth.design import DEFAULT_OPTIONS, ParameterError
    from handsynth.model.rolling import FD_STEP, SLACK, rolling_squeeze_stiffness

    pad = hs.Hand.from_design(hs.SYMMETRIC_HAND)
    pad = replace(pad, fingers=tuple(replace(f, tip_radius=0.1) for f in pad.fingers))
    res = workspace(pad, hs.SYMMETRIC_PARAMS, grid=COARSE, engine="numpy")
    idx = res.pose_indices("fully_actuated")
    p, R = COARSE.positions[idx // COARSE.n_orientations], COARSE.rotations[idx % COARSE.n_orientations]
    fa = rolling_squeeze_stiffness(pad, hs.SYMMETRIC_PARAMS, DEFAULT_OPTIONS, p, R)
    bad = np.flatnonzero(fa["undifferentiable"])
    assert len(bad) == 1
    from handsynth.model.rolling import contact_kinematics, rolling_surface

    k = bad[0]
    steps = FD_STEP * np.vstack([np.eye(3), -np.eye(3)])
    nu = np.broadcast_to(pad.normal_array, (6, 3, 3))
    _, _, ok = contact_kinematics(pad, DEFAULT_OPTIONS.widened(SLACK), p[k] + steps, np.broadcast_to(R[k], (6, 3, 3)),
                                  nu, rolling_surface(pad))[:3]  # fmt: skip
    assert not ok.all()  # a translation by the step leaves the reach
    good = np.flatnonzero(fa["grasped"])[:20]
    strict = rolling_squeeze_stiffness(pad, hs.SYMMETRIC_PARAMS, DEFAULT_OPTIONS, p[good], R[good])
    np.testing.assert_array_equal(strict["kp_star"], fa["kp_star"][good])
    with pytest.raises(ParameterError):  # the strict terms still refuse it
        from handsynth.model.rolling import rolling_hessian

        rolling_hessian(pad, hs.SYMMETRIC_PARAMS, DEFAULT_OPTIONS.widened(SLACK), p[k], R[k], np.zeros(6),
                        torques=np.zeros(9))  # fmt: skip


def test_dexterous_is_refused_before_the_cover_runs(capsys, monkeypatch):
    """Item 14: ``reach --dexterous`` on a hand whose reach is a cover is refused before any
    work (it ran the whole cover first: 20 minutes on the six-input hand)."""
    import handsynth.manipulate as mp

    monkeypatch.setattr(mp, "reachable", lambda *a, **k: pytest.fail("the reach ran before the refusal"))
    code, out, err = run_cli(capsys, "reach", "--hand", "schunk-sdh2-coupled", "--dexterous", "tilt=30,spin=10")
    assert code == 2 and "this reach runs the cover method" in err


@pytest.mark.parametrize("command", [["workspace"], ["manipulate", "--path", "t1=0.01@2"], ["reach"],
                                     ["export", "--format", "urdf", "--out", "x.urdf"]])  # fmt: skip
@pytest.mark.parametrize("option", [["--tips", "a,b,c"], ["--palm-frame", "palm"], ["--xacro-arg", "a:=1"],
                                    ["--package-dir", "."], ["--xacro"]])  # fmt: skip
def test_urdf_options_without_a_urdf_are_refused(capsys, command, option, tmp_path, monkeypatch):
    """Item 21: they were silently ignored."""
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli(capsys, *command, *option)
    assert code == 2 and f"{option[0]} applies to --urdf FILE" in err
    assert not (tmp_path / "x.urdf").exists()


def test_every_shipped_preset_takes_pads(capsys):
    """Item 24: ``ihy-general`` refused every pad (its own contacts were rounded to 6 decimals,
    5e-7 off its sphere). Every shipped preset's contacts lie on one sphere within the rolling
    test's 1e-9, checked here from the contacts themselves, and the preset's pads hold."""
    from handsynth.hands.handfile import presets

    for name in presets():
        hand = load_hand(name).hand
        hand = hand if isinstance(hand, hs.Hand) else hs.Hand.from_design(hand)
        rho = np.linalg.norm(hand.contact_array, axis=1)
        assert np.ptp(rho) <= 1e-9 * rho.max(), (name, rho)
    code, out, err = run_cli(capsys, "workspace", "--hand", "ihy-general", "--tip-radius", "0.05", "--grid", "coarse",
                             "--stability")  # fmt: skip
    assert code == 0, err
    assert "poses squeezed inside the cones" in out


def _model_o_padded():
    from handsynth.cli import build_parser
    from handsynth.cli.manipulate import _setup

    args = build_parser().parse_args("manipulate --hand yale-model-o-coupled-paper-ranges --kr 7 --tr 0.9 --or 0.2 "
                                     "--tip-radius 0.05 --path x".split())  # fmt: skip
    return _setup(args)


def test_a_padded_path_ends_in_the_same_place_at_any_step_size():
    """Item 11: the padded Model O's spread=0.2 stopped "no convergence" after 67 of 100 steps
    and 362 of 400: Newton took the symmetric part of a residual that with pads is not a
    gradient, converged linearly (12 iterations a step, the most) and stopped where that ran out.
    With the difference quotients as they are, Newton converges in a few iterations and both step
    sizes reach the path's end at the same turn; every step is held (the reference checks)."""
    from handsynth import manipulate as mp
    from handsynth.manipulate.paths import _log

    hand, options, params, kp, act, grid, start = _model_o_padded()
    g = mp.start_grasp(hand, start, params=params, options=options, kp=kp, actuation=act, grid=grid)
    turns = []
    for n in (100, 400):
        tr = mp.follow(hand, g, f"spread=0.2@{n}", params=params, options=options, kp=kp, actuation=act)
        assert tr.stop == "end of path" and len(tr.p) == n + 1, (n, len(tr.p), tr.stop)
        assert np.median(tr.iterations[1:]) <= 8  # a step's Newton iterations, all its fixed-point rounds
        assert (tr.min_eigenvalue > 0.5).all()  # far from a fold all the way: the stop was the solver
        turns.append(math.degrees(float(np.linalg.norm(_log(tr.R[-1] @ tr.R[0].T)))))
    assert abs(turns[0] - turns[1]) < 0.1 and turns[0] > 39.0, turns


def test_a_padded_barrett_reaches_past_its_start_and_says_so_when_nothing_is_reached(capsys):
    """Item 11: ``reach --hand barrett --tip-radius 0.05`` gave 64 samples, every range 0..0 and
    every run "no convergence" (the same Newton, and a fixed point given 30 rounds where its
    error turns in a 2-cycle): that read like a result. Now the runs move, and their stops are
    the model's (slip, a slack tendon, a limit); where no run gets past its first step, the
    output says plainly that nothing was reached."""
    code, text, _ = run_cli(capsys, "reach", "--hand", "barrett", "--tip-radius", "0.05", "--rays", "8", "--json")
    got = json.loads(text)
    assert code == 0 and got["rays_moved"] > 0 and "no convergence" not in got["ray_stops"], got["ray_stops"]
    assert got["ranges"]["tilt"][1] > 1.0 and got["ranges"]["x"][1] - got["ranges"]["x"][0] > 0.01
    code, out, _ = run_cli(capsys, "reach", "--hand", "barrett", "--tip-radius", "0.05", "--rays", "8",
                           "--ray-step", "0.5")  # fmt: skip
    assert code == 0 and "reached    nothing beyond the start: every one of the 8 continuation runs" in out, out
    code, out, _ = run_cli(capsys, "reach", "--hand", "barrett", "--tip-radius", "0.05", "--rays", "8")
    assert code == 0 and "nothing beyond the start" not in out and "continuation samples" in out


def test_the_grid_and_lattice_ranges_say_their_resolution_and_which_ends_are_the_grids(capsys):
    """Item 30: "tilt +0.00 .. +45.00" was the last ring, the grid's own bound, and nothing said
    so; ``--dexterous tilt=30`` was echoed as "tilt <= 30" and used 22.5. The ranges now carry
    the cells' steps, a grid method's end at the grid's bound is starred (the coarse grid's
    z_lo 0.2, its 45 deg of tilt and +-30 deg of spin, from its definition), and the dexterous
    line names the rings it used."""
    g = COARSE
    code, text, _ = run_cli(capsys, "reach", "--grid", "coarse", "--json")
    got = json.loads(text)
    res = got["resolution"]
    assert code == 0 and res["step"]["x"] == g.step
    assert res["step"]["tilt"] == pytest.approx(math.degrees(g.max_tilt) / g.n_tilt)
    assert res["step"]["spin"] == pytest.approx(2 * math.degrees(g.max_spin) / (g.n_spin - 1))
    rng = got["ranges"]
    for k, (lo, hi) in res["grid_bound"].items():  # starred exactly where the range meets the grid's definition
        want = {"z": (g.z_lo, g.z_hi), "tilt": (None, math.degrees(g.max_tilt)),
                "spin": (-math.degrees(g.max_spin), math.degrees(g.max_spin))}.get(k)  # fmt: skip
        if want is not None:
            assert lo == (want[0] is not None and abs(rng[k][0] - want[0]) < 1e-6), k
            assert hi == (abs(rng[k][1] - want[1]) < 1e-6), k
    assert res["grid_bound"]["z"][0] and res["grid_bound"]["tilt"][1] and res["grid_bound"]["spin"] == [True, True]
    code, out, _ = run_cli(capsys, "reach", "--grid", "coarse")
    assert "+0.2000* .." in out and ".. +45.00* deg" in out and "the coarse grid's own bound, not the hand's" in out
    code, out, _ = run_cli(capsys, "reach", "--grid", "coarse", "--method", "lattice", "--check", "0",
                           "--dexterous", "tilt=30,spin=10")  # fmt: skip
    assert code == 0 and "dexterous (tilt <= 30 (the grid's to 22.5), |spin| <= 10 (the grid's to 0) deg" in out
    assert "*" not in out.split("resolved to")[0].split("reached")[1]  # the lattice has no walls to star


def test_compare_takes_pads_and_reach_from_one_start_whatever_the_grid(capsys):
    """Item 29: "which preset reaches the largest rotation with 0.05 L pads?" took a loop of
    ``reach`` by hand. ``compare`` takes the pads, the held share and the reach; each hand's
    reach starts from its point contacts' central grasp on the paper grid, so the padded and the
    bare hand, and the coarse and the paper grid, start from one pose (they started at z 0.40
    against 0.45 before). Checked against the workspace and ``reach --start`` as a user runs them."""
    argv = ["compare", "paper-symmetric", "yale-model-o", "--tip-radius", "0.05", "--stability", "--reach",
            "--rays", "6", "--json"]  # fmt: skip
    code, text, err = run_cli(capsys, *argv, "--grid", "coarse")
    assert code == 0, err
    rows = {r["hand"]: r for r in json.loads(text)}
    code, text, _ = run_cli(capsys, *argv, "--grid", "paper")
    paper = {r["hand"]: r for r in json.loads(text)}
    code, text, _ = run_cli(capsys, *[a for a in argv if a not in ("--tip-radius", "0.05")], "--grid", "coarse")
    bare = {r["hand"]: r for r in json.loads(text)}
    for name, r in rows.items():
        code, text, _ = run_cli(capsys, "workspace", "--hand", name, "--grid", "coarse", "--tip-radius", "0.05",
                                "--stability", "--kp", "100", "--json")  # fmt: skip
        ws = json.loads(text)
        assert (r["under_actuated"], r["held"]) == (ws["under_actuated"], ws["stability"]["held"]), name
        assert r["held_share"] == pytest.approx(r["held"] / r["under_actuated"]) and r["pads"] == [0.05] * 3
        assert r["paper"] is None  # the paper's counts are its point contacts'
        start = r["reach"]["start"]
        assert start == pytest.approx(paper[name]["reach"]["start"], abs=1e-9)  # the grid does not move it
        assert start == pytest.approx(bare[name]["reach"]["start"], abs=1e-6)  # nor do the pads
        assert r["reach"]["ranges"] == paper[name]["reach"]["ranges"]
        # the same reach as a user asks for it from that start (its rotation vector from the grasp: upright)
        code, text, _ = run_cli(capsys, "reach", "--hand", name, "--grid", "coarse", "--tip-radius", "0.05",
                                "--method", "continuation", "--rays", "6", "--start",
                                ",".join(repr(x) for x in start), "--json")  # fmt: skip
        got = json.loads(text)
        assert code == 0 and got["reached"] == r["reach"]["reached"]
        assert got["ranges"]["tilt"][1] == pytest.approx(r["reach"]["tilt_max"], abs=1e-9)
    for bad, needle in ((["--rays", "4"], "--rays needs --reach"), (["--tip-arc", "1"], "--tip-arc needs --tip-radius"),
                        (["--reach", "--finger-length", "1e3"], "--finger-length = 1000.0 is outside")):  # fmt: skip
        code, _, err = run_cli(capsys, "compare", "paper-symmetric", "--grid", "coarse", *bad)
        assert code == 2 and needle in err and len(err.strip().splitlines()) == 1, err


def test_a_padded_hand_is_labelled_with_its_pads_not_as_the_paper(capsys):
    """Item 34 (its first part): with ``--tip-radius`` the hand was labelled "paper", as the
    point contact's. The label names the pads and the object (its diameter: the contacts' sphere,
    0.5 L for the symmetric hand's Or)."""
    code, out, _ = run_cli(capsys, "workspace", "--grid", "coarse", "--tip-radius", "0.05")
    assert code == 0 and "hand   paper (" not in out
    assert "hand   the paper's hand with pads of 0.05 L on an object of diameter 0.5 L (general:" in out
    code, out, _ = run_cli(capsys, "manipulate", "--grid", "coarse", "--tip-radius", "0.02,0.03,0.05", "--path",
                           "t1=0.01@5")  # fmt: skip
    assert (
        code == 0 and "hand     the symmetric hand with pads of 0.02/0.03/0.05 L on an object of diameter 0.5 L" in out
    )
    code, out, _ = run_cli(capsys, "manipulate", "--grid", "coarse", "--path", "t1=0.01@5")
    assert code == 0 and "hand     the symmetric hand  (" in out  # the point contact's, as before


@pytest.mark.parametrize("name", ["yale-model-o", "yale-model-o-coupled"])
def test_the_model_os_presets_take_the_real_hands_ranges_and_a_variant_keeps_the_papers(capsys, name):
    """Item 33: the Model O's presets took the paper's 0..180 deg distal range, where the GRAB lab's
    own file turns it 0..1.24 rad (71 deg): 50 times the under-actuated poses. The presets take
    the file's ranges now, as the import reads them onto the model: spans of the file's 3.0 rad
    (proximal) and 1.24 rad (distal), each shifted by the fitted frame's offset; ``-paper-ranges``
    is the same hand with the paper's ranges, exactly what ``--limits paper`` makes of the preset."""
    hf = load_hand(name)
    lo2, hi2 = hf.limits.theta2
    lo3, hi3 = hf.limits.theta3
    assert hi2 - lo2 == pytest.approx(3.0, abs=1e-12) and hi3 - lo3 == pytest.approx(1.24, abs=1e-12)
    assert math.degrees(hi3) == pytest.approx(71.79, abs=0.01) and "openhand_simulation" in hf.source
    variant = load_hand(f"{name}-paper-ranges")
    assert variant.limits is None and variant.hand == hf.hand and variant.params() == hf.params()
    counts = {}
    for argv in (["--hand", name], ["--hand", f"{name}-paper-ranges"], ["--hand", name, "--limits", "paper"]):
        code, text, _ = run_cli(capsys, "workspace", "--grid", "coarse", *argv, "--json")
        got = json.loads(text)
        counts[" ".join(argv)] = (got["kinematic"], got["fully_actuated"], got["under_actuated"])
    real, paper, forced = counts.values()
    assert paper == forced and real[2] * 20 < paper[2], counts  # 10 against 262 on the coarse grid


def test_the_pads_and_the_object_are_drawn_to_scale_in_the_moving_view():
    """Item 34: with pads the object was drawn as the contacts' triangle (a padded hand has no
    shorthand design) and no figure drew a pad. The moving view draws the object as its sphere
    (radius Or / 2 = 0.25 for the symmetric hand) and each pad as a sphere of its radius about
    the distal link's end, at every frame; the workspace views take the same sphere."""
    pytest.importorskip("plotly")
    from handsynth import manipulate as mp
    from handsynth.viz.motion import hand_points, motion_figure
    from handsynth.viz.views import workspace_views

    hand = hs.Hand.from_design(hs.SYMMETRIC_HAND).with_pads((0.02, 0.03, 0.05))
    g = mp.start_grasp(hand, grid=COARSE)
    tr = mp.follow(hand, g, "t1=0.02@10")
    fig = motion_figure(hand, tr, frames=4)
    by_name = {t.name: t for t in fig.data}
    obj = by_name["object"]
    v = np.stack([obj.x, obj.y, obj.z], axis=1)
    assert obj.type == "mesh3d" and np.allclose(np.linalg.norm(v - tr.p[-1], axis=1), 0.25)
    tips = hand_points(hand, tr.q)[-1, :, 2]  # the distal links' ends: the pads' centres
    for i, r in enumerate((0.02, 0.03, 0.05)):
        pad = by_name[f"pad {i + 1} (r {r:g})"]
        v = np.stack([pad.x, pad.y, pad.z], axis=1)
        assert pad.type == "mesh3d" and np.allclose(np.linalg.norm(v - tips[i], axis=1), r)
    assert all(len(f.data) == len(fig.data) for f in fig.frames)  # every frame moves the pads too
    views = workspace_views(workspace(hand, hs.SYMMETRIC_PARAMS, COARSE), hand, hs.SYMMETRIC_PARAMS, hs.ModelOptions())
    assert views.object_radius == pytest.approx(0.25)


@pytest.mark.parametrize(
    ("names", "table", "keys"),
    [
        (("yale-model-o", "yale-model-o-coupled"), "yale_openhand_model_o",
         ("pinpin_proximal_pivot_to_pivot", "pinpin_distal_pivot_to_tip_max")),
        (("ihy", "ihy-general", "ihy-general-coupled"), "ihy_hand", ("proximal_pivot_to_tip_straight",)),
        (("schunk-sdh2", "schunk-sdh2-coupled"), "schunk_sdh2", ("proximal_pivot_to_pivot", "distal_pivot_to_tip")),
        (("barrett", "barrett-coupled"), "barrett_bh8_280_282",
         ("A2_proximal_pivot_to_pivot", "A3_distal_pivot_to_tip_along_link")),
    ],
)  # fmt: skip
def test_the_real_hands_presets_carry_their_sourced_sizes(capsys, names, table, keys):
    """Item 32: ``reach --hand yale-model-o-coupled --si`` printed a 100 mm finger where the preset's
    own comment says 110.5 mm: no preset carried ``[units]``. Each real hand's preset carries its
    finger length, the sum of the links' lengths in the shipped reference (commercial-hands.toml,
    read here independently), and the Model O its tendon's 8 mm moment arm; ``--si`` prints them."""
    from importlib import resources

    ref = tomllib.loads(resources.files("handsynth").joinpath("data/commercial-hands.toml").read_text())[table]
    length_mm = sum(ref["raw_mm"][k] for k in keys)
    for name in names:
        hf = load_hand(name)
        assert hf.units["finger_length"] == pytest.approx(length_mm / 1000, abs=1e-12), name
    if table == "yale_openhand_model_o":
        assert load_hand(names[0]).units["pulley_radius"] == pytest.approx((8.0 / length_mm,) * 3)
        code, out, _ = run_cli(capsys, "manipulate", "--hand", "yale-model-o-coupled-paper-ranges", "--si", "--path",
                               "t1=0.01@5")  # fmt: skip
        assert code == 0 and "finger length 110.5 mm" in out and "pulley radius 8 mm" in out, out


def test_a_pad_radius_in_millimetres_is_the_hands_own_finger_length_s_share(capsys):
    """Item 32 (units on the command line, for the pads): ``--tip-radius 6mm`` is 6 mm over the
    finger length the command knows (the Model O's sourced 110.5 mm, or ``--finger-length``), and
    is refused in one line where it knows none (the 0.1 m default is a placeholder)."""

    def counts(*argv):
        code, text, err = run_cli(capsys, "workspace", "--grid", "coarse", *argv, "--json")
        assert code == 0, err
        got = json.loads(text)
        return got["kinematic"], got["fully_actuated"], got["under_actuated"]

    mo = "yale-model-o-paper-ranges"
    assert counts("--hand", mo, "--tip-radius", "6mm") == counts("--hand", mo, "--tip-radius", repr(6 / 110.5))
    assert counts("--tip-radius", "6mm", "--finger-length", "0.12") == counts("--tip-radius", "0.05")
    assert counts("--tip-radius", "0.006m", "--finger-length", "0.12") == counts("--tip-radius", "0.05")
    code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", "--tip-radius", "6mm")
    assert code == 2 and "needs the hand's finger length" in err and len(err.strip().splitlines()) == 1


def test_servo_stiffness_and_object_size_in_si_are_the_hands_own_units(capsys):
    """Item 32 (units on the command line): ``--kp 220N/mm`` is a tendon servo of 220 N/mm on
    the Model O's sourced 8 mm pulley, ``kp = K (r L)^2 / k2`` by hand (the units module's
    table: a tendon servo of ``kp k2 / (r L)^2`` N/m) = 220e3 x 0.008^2 / 0.5 = 28.16 k2;
    ``--kp 5Nm/rad`` with k2 0.05 is 100 k2; ``--or 66mm`` is 66 / 110.5 of the finger. Each
    gives what the plain number gives, on the same hand."""

    def run(*argv):
        code, text, err = run_cli(capsys, "workspace", "--grid", "coarse", *argv, "--json")
        assert code == 0, err
        return json.loads(text)

    mo = "yale-model-o-coupled-paper-ranges"
    si = run("--hand", mo, "--stability", "--kp", "220N/mm")
    plain = run("--hand", mo, "--stability", "--kp", repr(220e3 * 0.008**2 / 0.5))
    assert si["stability"]["kp"] == pytest.approx(28.16, rel=1e-12)
    assert si["stability"]["held"] == plain["stability"]["held"] > 0
    # the same in N/m, and a motor's N m/rad through k2
    assert run("--hand", mo, "--stability", "--kp", "220000 N/m")["stability"]["kp"] == pytest.approx(28.16)
    motor = run("--stability", "--kp", "5Nm/rad", "--k2", "0.05", "--finger-length", "0.1")
    assert motor["stability"]["kp"] == pytest.approx(100.0) and motor["stability"]["held"] == run(
        "--stability", "--kp", "100", "--k2", "0.05")["stability"]["held"]  # fmt: skip
    # a pulley given in mm is the same pulley
    assert run("--hand", mo, "--stability", "--kp", "220N/mm", "--pulley-radius", "8mm")["stability"]["kp"] == (
        pytest.approx(28.16))  # fmt: skip
    assert run("--hand", mo, "--stability", "--kp", "220N/mm", "--pulley-radius", "4mm")["stability"]["kp"] == (
        pytest.approx(28.16 / 4))  # fmt: skip
    # the object's diameter in mm is the file's finger lengths
    a, b = run("--hand", mo, "--or", "66mm"), run("--hand", mo, "--or", repr(66 / 110.5))
    assert a["parameters"]["or"] == pytest.approx(66 / 110.5, rel=1e-12)
    assert (a["kinematic"], a["under_actuated"]) == (b["kinematic"], b["under_actuated"])
    assert run("--or", "6.6cm", "--finger-length", "0.1105")["parameters"]["or"] == pytest.approx(66 / 110.5)


def test_an_object_in_mm_on_a_urdf_hand_takes_the_files_finger_length(tmp_path, capsys):
    """Item 32 on --urdf: the file's own finger length (100 mm: finger 1's l + d) divides
    ``--or 66mm`` where no --finger-length is given, so it counts as ``--or 0.66``, and as
    ``--or 0.6`` with ``--finger-length 0.11``."""
    import re

    text = _hand_urdf()
    text = re.sub(r'<link name="object_contact\d"[^>]*/>', "", text)
    text = re.sub(r'<link name="object_contact\d"[^>]*>.*?</link>', "", text, flags=re.S)
    text = re.sub(r'<joint name="[^"]*object_contact\d[^"]*".*?</joint>', "", text, flags=re.S)
    path = tmp_path / "bare.urdf"
    path.write_text(text)

    def counts(*argv):
        code, out, err = run_cli(capsys, "workspace", "--urdf", str(path), "--grid", "coarse", *argv, "--json")
        assert code == 0, err
        got = json.loads(out)
        return got["kinematic"], got["under_actuated"]

    assert counts("--or", "66mm") == counts("--or", "0.66") != counts("--or", "0.5")
    assert counts("--or", "66mm", "--finger-length", "0.11") == counts("--or", "0.6", "--finger-length", "0.11")


@pytest.mark.parametrize(("argv", "says"), [
    (("--or", "66mm"), "--or = '66mm' is a length in SI; it needs the hand's finger length"),
    (("--or", "66furlongs"), "'66furlongs' ends in a unit that is not one of: mm, cm, m"),
    (("--stability", "--kp", "220N/mm", "--finger-length", "0.1"), "needs the tendons' pulley radius"),
    (("--stability", "--kp", "220N/mm"), "--kp = '220N/mm' is a stiffness in SI; it needs the hand's k2"),
    (("--stability", "--kp", "220 N/mm/s"), "not one of: n/mm, n/m, nm/rad, nmm/rad"),
    (("--stability", "--kp", "-5Nm/rad", "--finger-length", "0.1"), "--kp"),
])  # fmt: skip
def test_a_value_in_si_that_cannot_be_converted_is_one_line(capsys, argv, says):
    """Item 32: a unit the option does not take, or one the command cannot convert (no finger
    length, no pulley radius), is a one-line error that names the option and what it needs."""
    code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", *argv)
    assert code == 2 and says in err and len(err.strip().splitlines()) == 1, err


def test_one_tendon_stiffness_needs_one_pulley_radius():
    """Item 32: the model's one kp holds every tendon, so a tendon stiffness on pulleys of
    different radii would be three servo settings: refused, where N m/rad (a motor) converts."""
    from handsynth.design import ParameterError
    from handsynth.hands.units import PhysicalScale, servo_to_k2

    scale = PhysicalScale(0.1, 0.5, (0.08, 0.08, 0.1))
    with pytest.raises(ParameterError, match="pulley radii differ"):
        servo_to_k2("100N/mm", scale, "--kp")
    assert servo_to_k2("50 N*m/rad", scale, "--kp") == pytest.approx(100.0)
    assert servo_to_k2("50000Nmm/rad", scale, "--kp") == pytest.approx(100.0)
    assert servo_to_k2(7.0, None, "--kp") == 7.0


def test_compare_converts_si_for_each_hand_with_its_own_units(capsys):
    """Item 32 with item 29: ``compare --or 66mm --tip-radius 6mm`` sizes the object and the pads
    on each hand by its own finger length (the Model O 110.5 mm, the SDH-2 155 mm), as a
    designer holding one object in two hands means."""
    code, out, err = run_cli(capsys, "compare", "yale-model-o-paper-ranges", "schunk-sdh2", "--grid", "coarse",
                             "--or", "66mm", "--tip-radius", "6mm", "--json")  # fmt: skip
    assert code == 0, err
    rows = {r["hand"]: r for r in json.loads(out)}
    assert rows["yale-model-o-paper-ranges"]["pads"] == pytest.approx([6 / 110.5] * 3)
    assert rows["schunk-sdh2"]["pads"] == pytest.approx([6 / 155] * 3)
    assert rows["yale-model-o-paper-ranges"]["or"] == pytest.approx(66 / 110.5)
    assert rows["schunk-sdh2"]["or"] == pytest.approx(66 / 155)


def test_si_says_when_k2_is_a_placeholder(capsys):
    """Item 32: no source gives any real hand's proximal spring, so ``--si`` with the default k2
    says it is a placeholder (its tensions of 1-1.4 kN on a 110 mm finger read as the hand's);
    with ``--k2`` it is the user's and the line is plain."""
    argv = ("workspace", "--hand", "yale-model-o-coupled", "--grid", "coarse", "--si")
    code, out, _ = run_cli(capsys, *argv)
    assert code == 0 and "k2 0.5 N m/rad (a placeholder, not this hand's spring" in out
    code, out, _ = run_cli(capsys, *argv, "--k2", "0.05")
    assert code == 0 and "k2 0.05 N m/rad, pulley radius 8 mm" in out


def test_tip_radius_0_gives_a_padded_hand_files_point_contacts(tmp_path, capsys):
    """Found while building item 34: ``--tip-radius 0`` on a hand file with pads kept the file's
    pads (``with_pads(0)`` gave the hand back as it was), where its help promises the point
    contact. It now gives the counts of the same file with its pads removed."""
    body = "".join(f"[[finger]]\ngamma = {g!r}\nradius = 0.75\nl = 0.5\nd = 0.5\n{{pad}}"
                   for g in (math.pi, math.pi / 3, -math.pi / 3))  # fmt: skip
    obj = ('[object]\ncontacts = [["-0.25", 0, 0], ["0.25*cos(pi/3)", "0.25*sin(pi/3)", 0], '
           '["0.25*cos(pi/3)", "-0.25*sin(pi/3)", 0]]\n')  # fmt: skip
    padded, bare = tmp_path / "padded.toml", tmp_path / "bare.toml"
    padded.write_text('name = "padded"\n' + body.replace("{pad}", "tip_radius = 0.05\n") + obj)
    bare.write_text('name = "bare"\n' + body.replace("{pad}", "") + obj)

    def counts(*argv):
        code, text, err = run_cli(capsys, "workspace", "--grid", "coarse", *argv, "--json")
        assert code == 0, err
        got = json.loads(text)
        return got["kinematic"], got["fully_actuated"], got["under_actuated"]

    assert counts("--hand", str(padded), "--tip-radius", "0") == counts("--hand", str(bare))
    assert counts("--hand", str(padded)) != counts("--hand", str(bare))  # the file's own pads, without the option


def test_with_rigid_contacts_mujoco_holds_at_1_1_kp_star_and_loses_at_0_9():
    """Item 36 (a pose the model holds, lost in MuJoCo): the model's kp* is MuJoCo's to 10 % once
    MuJoCo's contacts are nearly rigid. On 12 coarse-grid poses of the symmetric hand (seed 1),
    each pose started as :func:`check_holding` starts it and held 0.3 s by servos at 0.9 and 1.1
    kp*, with tips of 0.001 L: with ``contacts="rigid"`` every one is lost at 0.9 and held at 1.1.
    (With the export's soft contacts this procedure gives 1 of 12 held at 0.9 kp*; placed with
    the servos at f kp* from the start, as benchmarks/hold_cell.py does, 6 of 12 are held at 0.9
    and 2 lost at 1.1.) Fails if kp* (S10) is off by more than a tenth, or if the rigid setting
    does not reach the check's model."""
    pytest.importorskip("mujoco", reason="MuJoCo (the interop extra): make test installs it")
    from handsynth.interop.mujoco_check import check_holding

    check = check_holding(hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, grid="coarse", samples=12, seed=1, settle=0.3,
                          tip_radius=0.001, factors=(0.9, 1.1), contacts="rigid")  # fmt: skip
    groups = {g.name: g for g in check.groups}
    below, above = groups["servo 0.9 x kp*"], groups["servo 1.1 x kp*"]
    assert below.n == above.n == 12
    assert below.held.sum() == 0 and above.held.sum() == 12
