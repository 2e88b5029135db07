"""Fingertip pads (issue 29, items 1-2): the description, the static model with pads in both
engines, the export, and the point contact as the r = 0 case."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import handsynth as hs
from handsynth.hands.hand import Finger, Hand
from handsynth.model import jacobian as jac
from handsynth.model.kinematics import as_hand, finger_axes, forward_kinematics, solve_fingers

from .conftest import run_cli

COARSE = hs.get_grid("coarse")


def _padded(r, **kw) -> Hand:
    return Hand.from_design(hs.SYMMETRIC_HAND).with_pads(r, **kw)


def _general() -> Hand:
    """A general hand: unequal fingers, a tilted axis, a DH offset, off-equator contacts."""
    fingers = (
        Finger(gamma=math.pi, radius=0.75, l=0.55, d=0.5, tip_radius=0.04),
        Finger(gamma=1.0, radius=0.7, l=0.5, d=0.5, psi=0.3, tip_radius=0.03),
        Finger(gamma=-1.0, radius=0.7, l=0.5, d=0.55, offset=0.05, tip_radius=0.05, tip_arc=1.3),
    )
    ct = [[-0.25, 0.0, 0.0], [0.125, 0.2165, 0.0], [0.1237, -0.2143, 0.05]]
    return Hand(fingers=fingers, contacts=ct, name="padded general")


def test_a_pad_of_radius_zero_is_the_point_contact_bit_for_bit():
    """P1 at r = 0 is the paper's contact: a finger without a pad is solved from the same
    numbers, whatever the other fingers carry (here finger 1 has a pad)."""
    point = Hand.from_design(hs.SYMMETRIC_HAND)
    assert point.with_pads(0.0) is point
    mixed = point.with_pads((0.05, 0.0, 0.0))
    p = COARSE.positions[::7]
    R = np.broadcast_to(COARSE.rotations[3], (len(p), 3, 3))
    a, b = solve_fingers(point, hs.ModelOptions(), p, R), solve_fingers(mixed, hs.ModelOptions(), p, R)
    for i in (1, 2):
        assert np.array_equal(a.q[:, i], b.q[:, i], equal_nan=True) and np.array_equal(a.ok[:, i], b.ok[:, i])
        assert np.array_equal(a.tip[:, i], a.c[:, i]) and np.array_equal(b.tip[:, i], b.c[:, i])
    assert not np.array_equal(a.q[:, 0], b.q[:, 0], equal_nan=True)
    # the engines' geometry packs a pad of 0 and the options' own contact bound
    from handsynth.engines import pose_kernel as pk
    from handsynth.engines.packing import pack_geometry

    geo = pack_geometry(point, hs.ModelOptions())
    for i in range(3):
        f = pk.NGLOBAL + pk.FSTRIDE * i
        assert geo[f + pk.F_TIP] == 0.0 and geo[f + pk.F_COSC] == geo[pk.G_COS_CONTACT]


@pytest.mark.parametrize("r", [0.02, 0.05])
def test_a_padded_hand_reaches_what_a_point_hand_on_the_larger_sphere_reaches(r):
    """The geometry of P1, by an independent route: on a sphere with radial normals the pad's
    centre ``c + r n`` lies on the sphere of radius ``rho + r``, along the same normal, so the
    kinematic workspace (reach, joint limits, contact angle) is that of the point-contact hand
    on an object ``2 r`` larger, pose by pose."""
    padded = _padded(r)
    bigger = Hand.from_design(dataclasses.replace(hs.SYMMETRIC_HAND, Or=hs.SYMMETRIC_HAND.Or + 2 * r))
    a = hs.workspace(padded, hs.SYMMETRIC_PARAMS, COARSE, detail=True)
    b = hs.workspace(bigger, hs.SYMMETRIC_PARAMS, COARSE, detail=True)
    assert a.kinematic < hs.workspace(hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, COARSE).kinematic
    assert np.array_equal(a.kinematics.pose_index, b.kinematics.pose_index)


@pytest.mark.parametrize("hand", ["symmetric", "general"])
def test_both_engines_agree_pose_by_pose_with_pads(hand):
    h = _padded(0.05) if hand == "symmetric" else _general()
    fast = hs.workspace(h, hs.SYMMETRIC_PARAMS, COARSE, engine="fast", detail=True)
    ref = hs.workspace(h, hs.SYMMETRIC_PARAMS, COARSE, engine="numpy", detail=True)
    assert fast.kinematic > 100 and fast.under_actuated > 20, (fast.kinematic, fast.under_actuated)
    assert np.array_equal(fast.kinematics.pose_index, ref.kinematics.pose_index)
    assert np.array_equal(fast.kinematics.fully, ref.kinematics.fully) and np.array_equal(fast.under, ref.under)
    ok = fast.kinematics.fully
    np.testing.assert_allclose(fast.kinematics.q, ref.kinematics.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.tau_a[ok], ref.tau_a[ok], rtol=1e-9, atol=1e-9)


def test_the_contact_jacobian_is_the_pads_material_point_by_finite_differences():
    """With a pad the force acts at the contact ``c = t - r n`` on the pad, a point of the distal
    link that is not its end: its Jacobian (the columns of :func:`finger_jacobians` at ``c``) is
    checked against the motion of that material point under joint steps, by forward kinematics."""
    h = _general()
    p = COARSE.positions
    R = np.broadcast_to(COARSE.rotations[0], (len(p), 3, 3))
    sol = solve_fingers(h, hs.ModelOptions(), p, R)
    n_checked = 0
    for k in np.flatnonzero(sol.kinematic)[:5]:
        Jf = jac.finger_jacobians(h, sol.q[k : k + 1], sol.b[k : k + 1], sol.c[k : k + 1], sol.w[k : k + 1])[0]
        for i in range(3):
            q = sol.q[k, i]
            b, t = forward_kinematics(h, i, q[None])
            np.testing.assert_allclose(t[0], sol.tip[k, i], atol=1e-12)  # the finger reaches the pad's centre
            frame = _distal_frame(h, i, q)
            local = frame.T @ (sol.c[k, i] - t[0])  # the contact in the distal link's frame
            assert np.linalg.norm(local) == pytest.approx(h.fingers[i].tip_radius, rel=1e-12)
            eps = 1e-6
            for j in range(3):
                dq = np.zeros(3)
                dq[j] = eps
                moved = [forward_kinematics(h, i, (q + s * dq)[None])[1][0] + _distal_frame(h, i, q + s * dq) @ local
                         for s in (1.0, -1.0)]  # fmt: skip
                np.testing.assert_allclose((moved[0] - moved[1]) / (2 * eps), Jf[i, :, j], atol=1e-8)
            n_checked += 1
    assert n_checked == 15


def _distal_frame(h: Hand, i: int, q: np.ndarray) -> np.ndarray:
    """The distal link's frame (columns: its direction, the flexion axis, their cross product)."""
    b, t = forward_kinematics(h, i, q[None])
    _, _, w = finger_axes(h, i, q[None, 0])
    e = (t[0] - b[0]) / np.linalg.norm(t[0] - b[0])
    return np.stack([e, w[0], np.cross(e, w[0])], axis=1)


def test_mujoco_pads_touch_the_object_and_balance_the_models_forces():
    """The exported MJCF of a padded hand: each tip sphere is its pad (radius ``r``, centred on the
    distal link's end) and touches the object's full sphere at the model's contact; MuJoCo's
    own Jacobian of that contact point maps the model's forces onto the model's joint torques
    (``J_c^T f = tau``), which a force at the pad's centre would not (the moment ``r n x f``)."""
    mujoco = pytest.importorskip("mujoco", reason="the interop extra is not installed (make test installs it)")
    from handsynth.interop import to_mjcf, workspace_samples
    from handsynth.interop.mujoco_check import _place

    h = _padded(0.05)
    params = hs.ManipulationParams(k2=0.01)
    m = mujoco.MjModel.from_xml_string(to_mjcf(h, params, finger_length=0.1))
    d = mujoco.MjData(m)
    assert m.geom("object").size[0] == pytest.approx(0.25 * 0.1)  # the object's own radius, not shrunk
    assert m.geom("finger1_tip").size[0] == pytest.approx(0.05 * 0.1)  # the pad
    worst_tangent = 0.0
    dofs = [m.joint(f"finger{i + 1}_joint{j + 1}").dofadr[0] for i in range(3) for j in range(3)]
    for s in workspace_samples(h, 10, params, grid="coarse", seed=3):
        _place(m, d, s)  # the sample's joint angles and object pose, then mj_forward
        for i in range(3):
            c = np.asarray(s["contacts"][i])
            fromto = np.zeros(6)
            dist = mujoco.mj_geomDistance(m, d, m.geom(f"finger{i + 1}_tip").id, m.geom("object").id, 0.01, fromto)
            assert abs(dist) < 1e-9  # touching, not apart or inside
            np.testing.assert_allclose(fromto[:3], c, atol=1e-9)  # at the model's contact
            jp = np.zeros((3, m.nv))
            mujoco.mj_jac(m, d, jp, None, c, m.body(f"finger{i + 1}_distal").id)
            Ji = jp[:, dofs[3 * i : 3 * i + 3]]
            f = np.asarray(s["forces"][i])
            np.testing.assert_allclose(Ji.T @ f, s["torques"][3 * i : 3 * i + 3], rtol=1e-9, atol=1e-12)
            n = (c - np.asarray(s["p"])) / np.linalg.norm(c - np.asarray(s["p"]))
            worst_tangent = max(worst_tangent, float(np.linalg.norm(f - (f @ n) * n) / np.linalg.norm(f)))
    assert worst_tangent > 0.05  # tangential forces: where a force at the pad's centre would differ


def test_pads_in_hand_files_and_their_errors(tmp_path, capsys):
    from handsynth.hands.handfile import dump_hand, load_hand

    h = _general()
    f = tmp_path / "padded.toml"
    f.write_text(dump_hand(h, "padded"))
    back = load_hand(f).hand
    assert [(x.tip_radius, x.tip_arc) for x in back.fingers] == [(0.04, None), (0.03, None), (0.05, 1.3)]
    code, out, err = run_cli(capsys, "workspace", "--grid", "coarse", "--hand", str(f), "--json")
    assert code == 0, err
    import json

    assert json.loads(out)["under_actuated"] == hs.workspace(h, hs.SYMMETRIC_PARAMS, COARSE).under_actuated
    bad = [
        (("--tip-radius", "0.3"), "tip_radius = 0.3 must be smaller than the object's radius at its contact (0.25"),
        (("--tip-radius", "-0.1"), "tip_radius = -0.1 is outside the allowed range [0, 1]"),
        (("--tip-radius", "0.05", "--tip-arc", "4"), "tip_arc = 4 is outside the allowed range (0, 3.14159]"),
        (("--tip-radius", "0.05", "--tip-arc", "0"), "tip_arc = 0 is outside the allowed range (0, 3.14159]"),
        (("--tip-arc", "1"), "--tip-arc needs --tip-radius"),
        (("--tip-radius", "0.1,0.2"), "one radius, or three"),
        (("--tip-radius", "abc"), "--tip-radius = 'abc'"),
    ]
    for argv, needle in bad:
        code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", *argv)
        assert code == 2 and needle in err and err.count("\n") == 1, (argv, err)
    text = f.read_text().replace("tip_radius = 0.05", "tip_radius = 0.5")
    f.write_text(text)
    code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", "--hand", str(f))
    assert code == 2 and "finger 3: tip_radius = 0.5 must be smaller" in err and err.count("\n") == 1, err
    # rolling needs the object's sphere: contacts rounded to 6 decimals (ihy-general's, as the preset
    # had them before issue 39 item 24: 5e-7 off it) are refused in one line that says how to write
    # them; the expressions' preset runs
    from importlib import resources

    rounded = tmp_path / "ihy-rounded.toml"
    text = resources.files("handsynth").joinpath("data/hands/ihy-general.toml").read_text()
    start = text.index("contacts = [")
    rounded.write_text(text[:start] + "contacts = [[-0.15, 0.0, 0.0], [0.116605, 0.094358, 0.0], "
                       "[0.116605, -0.094358, 0.0]]\n")  # fmt: skip
    code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", "--hand", str(rounded), "--tip-radius", "0.05",
                           "--stability")  # fmt: skip
    assert code == 2 and "0.1500005" in err and "write them as expressions" in err and err.count("\n") == 1, err
    code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", "--hand", "ihy-general-coupled", "--tip-radius",
                           "0.05", "--stability")  # fmt: skip
    assert code == 0, err


def test_an_mjcf_needs_a_pad_on_every_finger_or_none():
    from handsynth.interop import to_mjcf

    with pytest.raises(hs.ParameterError, match="either every finger has a pad or none"):
        to_mjcf(_padded((0.05, 0.0, 0.05)))
    assert as_hand(_padded(0.05)).has_pads


def test_the_optimizer_takes_pad_radii_as_variables(capsys):
    """Issue 29 item 7: ``tip_radius`` (every finger's) and ``fingerN.tip_radius`` (a general
    hand's) are optimizer parameters; a design with pads is the hand ``--tip-radius`` gives."""
    pytest.importorskip("cma", reason="the optimize extra is not installed (make test installs it)")
    import json

    from handsynth.optimize import OptimizeError, parse_spec

    spec = parse_spec({"optimize": {"name": "p", "grid": "coarse", "budget": 4},
                       "variables": {"tip_radius": [0.0, 0.1], "pr": [1.0, 2.0]},
                       "objective": {"maximize": "under_actuated"}})  # fmt: skip
    hand, params = spec.build(spec.values({"tip_radius": 0.05, "pr": 1.5}, spec.cases[0]))
    assert list(hand.tip_radii) == [0.05] * 3
    code, out, _ = run_cli(capsys, "workspace", "--grid", "coarse", "--tip-radius", "0.05", "--json")
    assert hs.workspace(hand, params, COARSE).under_actuated == json.loads(out)["under_actuated"] == 502
    point, _ = spec.build(spec.values({"tip_radius": 0.0, "pr": 1.5}, spec.cases[0]))
    assert isinstance(point, hs.HandDesign)  # no pad: the paper's shorthand, as before
    # the margins with the pads rolling (M10) are a metric like any other
    from handsynth.optimize.evaluate import evaluate_point

    margin = parse_spec({"optimize": {"name": "m", "grid": "coarse", "budget": 4, "kp": 100},
                         "variables": {"tip_radius": [0.0, 0.1]},
                         "objective": {"maximize": "force_margin_median"}})  # fmt: skip
    got = evaluate_point(margin, {"tip_radius": 0.05})["cases"][0]["force_margin_median"]
    code, out, _ = run_cli(capsys, "workspace", "--grid", "coarse", "--tip-radius", "0.05", "--stability", "--kp",
                           "100", "--json")  # fmt: skip
    assert code == 0 and got == pytest.approx(json.loads(out)["stability"]["force_margin_median"]) and got > 0
    general = parse_spec({"optimize": {"name": "g", "grid": "coarse", "budget": 4, "hand": "ihy-general"},
                          "variables": {"finger2.tip_radius": [0.0, 0.05]},
                          "objective": {"maximize": "kinematic"}})  # fmt: skip
    h2, _ = general.build(general.values({"finger2.tip_radius": 0.04}, general.cases[0]))
    assert list(h2.tip_radii) == [0.0, 0.04, 0.0]
    for data, needle in (
        ({"variables": {"tip_radius": [-0.1, 0.1]}, "objective": {"maximize": "kinematic"}}, "outside the allowed"),
    ):
        with pytest.raises(OptimizeError, match=needle):
            parse_spec({"optimize": {"name": "x", "grid": "coarse", "budget": 4, "kp": 100}, **data})
    with pytest.raises(OptimizeError, match="not both"):
        parse_spec({"optimize": {"name": "x", "grid": "coarse", "budget": 4, "hand": "ihy-general"},
                    "variables": {"tip_radius": [0.0, 0.05], "finger1.tip_radius": [0.0, 0.05]},
                    "objective": {"maximize": "kinematic"}})  # fmt: skip


def test_the_urdf_carries_the_pads_as_massless_collision_spheres(tmp_path):
    """Item 1: the URDF export's tip frames carry the pads (a sphere of ``r L``, for viewers and
    contact), massless, so that MuJoCo and Pinocchio find the point hand's documented masses."""
    mujoco = pytest.importorskip("mujoco", reason="the interop extra is not installed (make test installs it)")
    pin = pytest.importorskip("pinocchio", reason="the interop extra is not installed (make test installs it)")
    from handsynth.interop.export import to_urdf

    padded, point = tmp_path / "padded.urdf", tmp_path / "point.urdf"
    padded.write_text(to_urdf(_padded((0.05, 0.03, 0.04)), finger_length=0.1))
    point.write_text(to_urdf(Hand.from_design(hs.SYMMETRIC_HAND), finger_length=0.1))
    m = mujoco.MjModel.from_xml_path(str(padded))
    tips = sorted(m.geom_size[:, 0])
    np.testing.assert_allclose(tips, [0.003, 0.004, 0.005], rtol=1e-12)
    assert m.body_mass.sum() == pytest.approx(mujoco.MjModel.from_xml_path(str(point)).body_mass.sum(), rel=1e-12)
    model = pin.buildModelFromUrdf(str(padded))
    geoms = pin.buildGeomFromUrdf(model, str(padded), pin.GeometryType.COLLISION)
    assert sorted(g.geometry.radius for g in geoms.geometryObjects) == pytest.approx([0.003, 0.004, 0.005])
    assert model.nq == pin.buildModelFromUrdf(str(point)).nq  # the same chains


def test_the_urdf_import_reads_the_pads_back_from_the_tip_spheres(tmp_path, capsys):
    """Item 1: ``workspace --urdf`` of a padded hand's export has the same pads (the tip links'
    collision spheres, centred on the tip frames) and the same counts pose by pose; a tip sphere
    off the tip frame is refused in one line naming the link and the offset."""
    pytest.importorskip("yourdfpy", reason="the interop extra is not installed (make test installs it)")
    import json

    from handsynth.interop.export import to_urdf
    from handsynth.interop.urdf_import import UrdfError, load_urdf

    hand = _padded((0.05, 0.03, 0.04))
    f = tmp_path / "padded.urdf"
    f.write_text(to_urdf(hand, finger_length=0.1))
    back = load_urdf(f, finger_length=0.1)
    np.testing.assert_allclose(back.tip_radii, [0.05, 0.03, 0.04], rtol=1e-12)
    a = hs.workspace(hand, hs.SYMMETRIC_PARAMS, COARSE, detail=True)
    b = hs.workspace(back, hs.SYMMETRIC_PARAMS, COARSE, detail=True)
    assert np.array_equal(a.kinematics.pose_index, b.kinematics.pose_index) and a.under_actuated == b.under_actuated
    code, out, err = run_cli(capsys, "workspace", "--grid", "coarse", "--urdf", str(f), "--finger-length", "0.1",
                             "--json")  # fmt: skip
    assert code == 0 and json.loads(out)["under_actuated"] == a.under_actuated, err
    point = tmp_path / "point.urdf"
    point.write_text(to_urdf(Hand.from_design(hs.SYMMETRIC_HAND), finger_length=0.1))
    assert not load_urdf(point, finger_length=0.1).has_pads  # no tip sphere, no pad
    import re

    text = f.read_text()
    moved = re.sub(r'(<link name="finger2_tip">.*?<collision>)', r'\g<1><origin xyz="0.001 0 0" rpy="0 0 0"/>', text,
                   count=1, flags=re.S)  # fmt: skip
    assert moved != text
    f.write_text(moved)
    with pytest.raises(UrdfError, match="finger2_tip.*off the tip frame by 0.001 m"):
        load_urdf(f, finger_length=0.1)
