"""Hand files and presets: ``handsynth workspace --hand``, ``handsynth hands``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import handsynth as hs
from handsynth.design import ParameterError
from handsynth.hands.handfile import HandFileError, load_hand, parse_hand, presets

from .conftest import run_cli

GENERAL_FILE = """
name = "two-axes"
description = "a thumb on the abduction axis"
[[finger]]
gamma = "pi"
radius = 0.7
l = 0.55
d = 0.6
axis = "abduction"
[[finger]]
gamma = 1.1
radius = 0.6
l = 0.5
d = 0.5
theta1 = [-1.0, 1.0]
k2_scale = 2.0
tr_scale = 1.2
[[finger]]
gamma = -1.0
radius = 0.65
l = 0.45
d = 0.5
axis = 0.3
[object]
contacts = [[-0.22, 0, 0.03], [0.1, 0.19, -0.02], [0.1, -0.19, 0.01]]
"""


def test_every_preset_loads_and_runs(capsys):
    names = sorted(presets())
    assert {"paper-symmetric", "paper-table3-best", "schunk-sdh2", "ihy", "yale-model-o"} <= set(names)
    code, out, err = run_cli(capsys, "hands")
    assert code == 0 and sorted(x.split()[0] for x in out.splitlines()[1:] if x and x.split()[0] in names) == names
    for name in names:
        code, out, err = run_cli(capsys, "workspace", "--hand", name, "--grid", "tiny", "--json")
        assert code == 0, err
        assert json.loads(out)["hand"] == name


def test_the_symmetric_preset_is_the_default_hand(capsys):
    a = json.loads(run_cli(capsys, "workspace", "--grid", "coarse", "--json")[1])
    b = json.loads(run_cli(capsys, "workspace", "--hand", "paper-symmetric", "--grid", "coarse", "--json")[1])
    assert (a["kinematic"], a["fully_actuated"], a["under_actuated"]) == (
        b["kinematic"], b["fully_actuated"], b["under_actuated"])  # fmt: skip


def test_options_override_a_shorthand_file(capsys):
    over = json.loads(run_cli(capsys, "workspace", "--hand", "paper-table3-best", "--or", "0.5", "--grid", "coarse",
                              "--json")[1])  # fmt: skip
    # The file's [manipulation] (the published Kr 4, Tr 0.8) applies; --or overrides its design.
    direct = hs.workspace(hs.HandDesign(Pr=1.25, l=0.5, Or=0.5), hs.ManipulationParams(Kr=4, Tr=0.8),
                          grid=hs.get_grid("coarse"), detail=False)  # fmt: skip
    assert over["parameters"]["or"] == 0.5 and over["parameters"]["pr"] == 1.25
    assert (over["parameters"]["kr"], over["parameters"]["tr"]) == (4.0, 0.8)
    assert over["under_actuated"] == direct.under_actuated


def test_a_file_s_limits_apply_unless_limits_is_given(capsys):
    sdh = load_hand("schunk-sdh2")
    assert sdh.limits.theta2 == (-1.5708, 1.5708) and sdh.limits.theta3 == (-1.5708, 1.5708)
    out = json.loads(run_cli(capsys, "workspace", "--hand", "schunk-sdh2", "--grid", "tiny", "--json")[1])
    assert out["options"]["theta3_limits"] == [-1.5708, 1.5708]
    out = json.loads(run_cli(capsys, "workspace", "--hand", "schunk-sdh2", "--limits", "stated", "--grid", "tiny",
                             "--json")[1])  # fmt: skip
    assert out["options"]["theta3_limits"] == [0.0, pytest.approx(math.pi / 2)]


def test_a_general_hand_file(tmp_path, capsys):
    f = tmp_path / "h.toml"
    f.write_text(GENERAL_FILE)
    hf = load_hand(f)
    h = hf.hand
    assert isinstance(h, hs.Hand) and h.fingers[0].psi == math.pi / 2 and h.fingers[2].psi == 0.3
    assert h.fingers[1].limits.theta1 == (-1.0, 1.0) and h.fingers[0].limits is None
    assert (h.fingers[1].k2_scale, h.fingers[1].kr_scale, h.fingers[1].tr_scale) == (2.0, 1.0, 1.2)
    assert np.allclose(np.linalg.norm(h.normal_array, axis=1), 1.0)  # through the centre by default
    code, out, err = run_cli(capsys, "workspace", "--hand", str(f), "--grid", "coarse", "--json")
    assert code == 0, err
    data = json.loads(out)
    res = hs.workspace(h, grid=hs.get_grid("coarse"), detail=False)
    assert data["under_actuated"] == res.under_actuated and "pr" not in data["parameters"]
    png, table = tmp_path / "w.png", tmp_path / "poses.parquet"
    code, out, err = run_cli(capsys, "workspace", "--hand", str(f), "--grid", "coarse", "--plot", str(png), "--out",
                             str(table))  # fmt: skip
    assert code == 0, err
    assert png.read_bytes()[:4] == b"\x89PNG"
    import pandas as pd

    rows = pd.read_parquet(table)
    assert len(rows) == res.kinematic and rows.under_actuated.sum() == res.under_actuated
    code, _, err = run_cli(capsys, "workspace", "--hand", str(f), "--pr", "1.2", "--grid", "tiny")
    assert code == 2 and "--pr does not apply to the general hand 'two-axes'" in err


@pytest.mark.parametrize(
    ("edit", "needle"),
    [
        (lambda s: s.replace('name = "two-axes"', 'name = "x"\ncolour = "red"'), "unknown key 'colour'"),
        (lambda s: s.replace("radius = 0.6\n", ""), "finger[1].radius is missing"),
        (lambda s: s.replace("l = 0.5\n", "l = 0\n", 1), "finger[1]: l = 0 is outside the allowed range [0.01, 10]"),
        (lambda s: s.replace("d = 0.5\ntheta1", "d = -0.5\ntheta1"), "finger[1]: d = -0.5 is outside"),
        (lambda s: s.replace("theta1 = [-1.0, 1.0]", "theta1 = [1.0, -1.0]"), "lo <= hi"),
        (lambda s: s.replace('axis = "abduction"', 'axis = "sideways"'), "one of: vertical, abduction"),
        (lambda s: s.replace("axis = 0.3", "axis = 2.0"), "psi = 2 is outside"),
        (lambda s: s + "normals = [[0, 0, 0], [1, 0, 0], [1, 0, 0]]\n", "normals[0] = (0.0, 0.0, 0.0) has zero length"),
        (lambda s: s.replace("[0.1, -0.19, 0.01]", "[0.1, -0.19]"), "object.contacts"),
        (lambda s: s.split("[[finger]]", 3)[0] + "[[finger]]" + s.split("[[finger]]", 3)[1] + s[s.index("[object]"):],
         "exactly three times"),
        (lambda s: s + "[design]\npr = 1.0\n", "either [design]"),
        (lambda s: s.replace("gamma = 1.1", "gamma = [1.1]"), "finger[1].gamma = [1.1] is not a number"),
        (lambda s: s.replace("[0.1, 0.19, -0.02]", "[0.1, 3.5, -0.02]"), "no pose touches both"),
        (lambda s: s.replace("k2_scale = 2.0", "k2_scale = 0"), "k2_scale = 0 is outside the allowed range (0, 1000]"),
    ],
)  # fmt: skip
def test_malformed_hand_files_name_the_key(tmp_path, capsys, edit, needle):
    f = tmp_path / "h.toml"
    f.write_text(edit(GENERAL_FILE))
    code, out, err = run_cli(capsys, "workspace", "--hand", str(f), "--grid", "tiny")
    assert code == 2 and out == ""
    assert needle in err and len(err.strip().splitlines()) == 1, err


def test_unknown_preset_lists_the_presets():
    listed = "presets: barrett, barrett-coupled, ihy, ihy-general, ihy-general-coupled"
    with pytest.raises(HandFileError, match=f"neither a file nor a preset; {listed}"):
        load_hand("shadow-hand")


def test_shorthand_file_bad_value():
    with pytest.raises(HandFileError, match=r"design: l = 1.5 is outside the allowed range \[0.01, 0.99\]"):
        parse_hand({"design": {"pr": 1.0, "l": 1.5}})


COMMERCIAL_SHA256 = "4ae01f9020632c956cb799d0ca2378715d57b0b0988522351352c550a86d24ab"
"""Of shared/reference/commercial-hands.toml when it was copied into the package (2026-12)."""


def _commercial_hands() -> dict:
    """The commercial hands' published dimensions, as the package ships them
    (``handsynth/data/commercial-hands.toml``, copied from the project's reference; its
    ``[meta]`` says where each number came from)."""
    import tomllib
    from importlib import resources

    return tomllib.loads(resources.files("handsynth").joinpath("data/commercial-hands.toml").read_text())


def test_shipped_commercial_hands_are_the_shared_reference():
    """Byte for byte where ../shared is beside the checkout, by the recorded digest where it
    is not (a user's clone, CI): the presets' checks below read the shipped copy (issue 39
    item 35: they skipped on a clone)."""
    import hashlib
    from importlib import resources

    shipped = resources.files("handsynth").joinpath("data/commercial-hands.toml").read_bytes()
    shared = __import__("pathlib").Path(__file__).resolve().parents[2] / "shared/reference/commercial-hands.toml"
    if shared.exists():
        assert shipped == shared.read_bytes()
    assert hashlib.sha256(shipped).hexdigest() == COMMERCIAL_SHA256


@pytest.mark.parametrize(
    ("preset", "key", "pr_key", "alpha_key"),
    [
        ("schunk-sdh2", "schunk_sdh2", "Pr", "alpha_rad"),
        ("ihy", "ihy_hand", "Pr", "alpha_rad"),
        ("yale-model-o", "yale_openhand_model_o", "Pr_tentative", "alpha_rad_tentative"),
    ],
)
def test_commercial_presets_carry_the_reference_numbers(preset, key, pr_key, alpha_key):
    ref = _commercial_hands()[key]["normalized"]
    d = load_hand(preset).hand
    assert (d.Pr, d.l, d.alpha, d.beta) == (ref[pr_key], ref["l"], ref[alpha_key], ref[alpha_key])


def test_the_general_ihy_preset_has_the_reference_base_layout():
    """Bases from the raw millimetres of the shared reference, turned so that the thumb is
    the model's finger 1 (on -x), over the finger length."""
    ref = _commercial_hands()["ihy_hand"]
    raw, L = ref["raw_mm"], ref["normalized"]["L_mm"]
    turn = np.array([[0.0, 1.0], [-1.0, 0.0]])  # -90 deg: the thumb (0, -38) goes to (-38, 0)
    want = np.array([turn @ raw["base_xy_thumb"], turn @ raw["base_xy_finger1"], turn @ raw["base_xy_finger0"]]) / L
    hand = load_hand("ihy-general").hand
    assert np.allclose(hand.bases[:, :2], want, atol=1e-12)
    assert all(f.l == ref["normalized"]["l"] and f.d == ref["normalized"]["d"] for f in hand.fingers)


def test_contacts_take_expressions_and_validate_says_the_radii_and_tolerance(tmp_path, capsys):
    """Contacts written with ``cos``/``sin`` lie exactly on the sphere and pass the MuJoCo
    check's sphere test; the same contacts rounded to 4 decimals are refused with the radii
    found, the tolerance, and the way out (issue 21)."""
    import math

    from handsynth.hands.handfile import load_hand
    from handsynth.interop.mujoco_check import SPHERE_TOL, _check_sphere

    fingers = "".join(f'[[finger]]\ngamma = "{g}"\nradius = 0.7\nl = 0.5\nd = 0.5\n' for g in ("pi", "pi/3", "-pi/3"))
    exact = fingers + ('[object]\ncontacts = [[-0.15, 0, 0], ["0.15*cos(pi/3)", "0.15*sin(pi/3)", 0], '
                       '["0.15*cos(pi/3)", "-0.15*sin(pi/3)", 0]]\n')  # fmt: skip
    (tmp_path / "exact.toml").write_text(exact)
    hand = load_hand(tmp_path / "exact.toml").hand
    assert hand.contact_array[1] == pytest.approx([0.15 * math.cos(math.pi / 3), 0.15 * math.sin(math.pi / 3), 0])
    _check_sphere(hand)  # passes
    rounded = fingers + "[object]\ncontacts = [[-0.15, 0, 0], [0.075, 0.1299, 0], [0.075, -0.1299, 0]]\n"
    (tmp_path / "rounded.toml").write_text(rounded)
    with pytest.raises(ParameterError) as err:
        _check_sphere(load_hand(tmp_path / "rounded.toml").hand)
    msg = str(err.value)
    r = math.hypot(0.075, 0.1299)
    assert f"{r:.10g}" in msg and "0.15" in msg and f"{SPHERE_TOL:g}" in msg and "cos(pi/3)" in msg


def test_manipulation_table_sets_the_defaults_and_options_win(tmp_path, capsys):
    """``[manipulation]`` in a hand file: its Kr, Tr are what ``workspace --hand`` uses unless
    ``--kr`` / ``--tr`` are given; mistakes name the key; dump_hand writes it back (issue 21)."""
    f = tmp_path / "mine.toml"
    f.write_text('[design]\npr = 1.25\nl = 0.5\nor = 0.3\n[manipulation]\nkr = 4\ntr = "0.8"\n')
    code, out, err = run_cli(capsys, "workspace", "--hand", str(f), "--grid", "coarse", "--json")
    assert code == 0, err
    par = json.loads(out)["parameters"]
    assert (par["kr"], par["tr"], par["k2"], par["mu"]) == (4.0, 0.8, 0.5, 0.7)
    direct = hs.workspace(hs.HandDesign(Pr=1.25, l=0.5, Or=0.3), hs.ManipulationParams(Kr=4, Tr=0.8),
                          grid=hs.get_grid("coarse"))  # fmt: skip
    assert json.loads(out)["under_actuated"] == direct.under_actuated
    code, out, _ = run_cli(capsys, "workspace", "--hand", str(f), "--grid", "coarse", "--kr", "7", "--json")
    assert json.loads(out)["parameters"]["kr"] == 7.0 and json.loads(out)["parameters"]["tr"] == 0.8
    code, out, _ = run_cli(capsys, "workspace", "--grid", "coarse", "--json")  # no file: the symmetric hand's
    assert json.loads(out)["parameters"]["kr"] == 7.0 and json.loads(out)["parameters"]["tr"] == 0.9
    for bad, needle in (('krr = 4', "unknown key manipulation.krr; allowed: kr, tr, k2, mu"),
                        ("kr = -1", "manipulation: Kr = -1 is outside the allowed range"),
                        ('tr = "x"', "manipulation.tr = 'x' is not a number")):  # fmt: skip
        f.write_text(f"[design]\npr = 1.25\nl = 0.5\nor = 0.3\n[manipulation]\n{bad}\n")
        code, _, err = run_cli(capsys, "workspace", "--hand", str(f), "--grid", "coarse")
        assert code == 2 and needle in err and len(err.strip().splitlines()) == 1, err
    from handsynth.hands.handfile import dump_hand

    g = tmp_path / "dumped.toml"
    g.write_text(dump_hand(hs.HandDesign(Pr=1.25), "d", params=hs.ManipulationParams(Kr=3.5, Tr=1.1)))
    assert load_hand(g).manipulation == {"Kr": 3.5, "Tr": 1.1, "k2": 0.5, "mu": 0.7}


def test_hands_lists_each_presets_key_numbers(capsys):
    """``handsynth hands``: the published design's row carries its paper numbers (Table 3,
    eq. 15: Pr 1.25, l 0.5, d 0.5, Or 0.3 at Kr 4, Tr 0.8); ``--counts coarse`` the engine's
    counts of each preset at its own parameters and limits (issue 21)."""
    code, out, _ = run_cli(capsys, "hands", "--counts", "coarse")
    assert code == 0
    row = next(x for x in out.splitlines() if x.startswith("paper-table3-best"))
    assert row.split()[1:10] == ["shorthand", "1.25", "0.5", "0.5", "0.3", "180/60/-60", "4", "0.8", "the"]
    direct = hs.workspace(hs.HandDesign(Pr=1.25, l=0.5, Or=0.3), hs.ManipulationParams(Kr=4, Tr=0.8),
                          grid=hs.get_grid("coarse"), detail=False)  # fmt: skip
    assert f"{direct.fully_actuated:,} {direct.under_actuated:>8,}" in row
    sdh = next(x for x in out.splitlines() if x.startswith("schunk-sdh2"))
    assert "7* 0.9*" in sdh and "schunk-sdh2-limits" in sdh
