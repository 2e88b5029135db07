"""Robotics interop (issue 10): URDF/MJCF export, URDF import and its round trip, the model's
kinematics and statics checked by Pinocchio, and a small MuJoCo check.

Pinocchio and MuJoCo are engines we did not write: Pinocchio's forward kinematics and frame
Jacobians of the exported URDF are an independent route to the model's contacts, finger
Jacobians and joint torques.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from handsynth import (
    SYMMETRIC_HAND,
    SYMMETRIC_PARAMS,
    Finger,
    Hand,
    ManipulationParams,
    ModelOptions,
    ParameterError,
    get_grid,
    workspace,
)
from handsynth.cli import main
from handsynth.hands.handfile import load_hand, presets
from handsynth.interop import UrdfError, load_urdf, to_mjcf, to_urdf, workspace_samples
from handsynth.interop.samples import pose_statics
from handsynth.model import jacobian as jac
from handsynth.model.kinematics import as_hand

yourdfpy = pytest.importorskip(
    "yourdfpy",
    reason="yourdfpy (the interop extra) is not installed: pip install -e '.[interop]' (make test installs it)",
)

L = 0.1  # finger length, m


def _preset(name: str) -> tuple[Hand, ModelOptions]:
    hf = load_hand(name)
    opts = ModelOptions(limits=hf.limits) if hf.limits is not None else ModelOptions()
    return as_hand(hf.hand), opts


def _abduction_hand() -> Hand:
    """Longer thumb, non-circular palm, abduction axes on two fingers, a tilted one, off-equator contacts."""
    fingers = (
        Finger(gamma=math.pi, radius=0.7, l=0.55, d=0.6, psi="abduction"),
        Finger(gamma=1.1, radius=0.6, l=0.5, d=0.5, psi="abduction"),
        Finger(gamma=-1.0, radius=0.65, l=0.45, d=0.5, psi=0.4),
    )
    ro, eta, elev = 0.22, (math.pi, 1.0, -1.1), (0.15, -0.1, 0.05)
    ct = [ro * np.array([math.cos(e) * math.cos(z), math.sin(e) * math.cos(z), math.sin(z)])
          for e, z in zip(eta, elev, strict=True)]  # fmt: skip
    return Hand(fingers=fingers, contacts=ct, name="abduction")


# -- export and the round trip ---------------------------------------------------------------------
@pytest.mark.parametrize("name", [*sorted(presets()), "abduction"])
def test_urdf_round_trip_gives_the_same_hand(name, tmp_path):
    hand, opts = (_abduction_hand(), ModelOptions()) if name == "abduction" else _preset(name)
    path = tmp_path / "hand.urdf"
    path.write_text(to_urdf(hand, opts, finger_length=0.07))
    back = load_urdf(path, finger_length=0.07)
    for a, b in zip(hand.fingers, back.fingers, strict=True):
        np.testing.assert_allclose([b.gamma, b.radius, b.l, b.d, b.psi, b.offset],
                                   [a.gamma, a.radius, a.l, a.d, a.psi, a.offset], atol=1e-12)  # fmt: skip
        lim = a.limits or opts.limits
        for j in ("theta1", "theta2", "theta3"):
            assert getattr(b.limits, j) == pytest.approx(getattr(lim, j), abs=1e-12), (name, j)
    np.testing.assert_allclose(back.contact_array, hand.contact_array, atol=1e-12)
    np.testing.assert_allclose(back.normal_array, hand.normal_array, atol=1e-12)
    # The same workspace. Not always to the pose: the base angle comes back through atan2, so
    # the bases can move by an ulp and flip a grid pose that sits exactly on a boundary (the
    # paper hand has such poses: 1 of 34,371 flips on the coarse grid). At most two may.
    r0 = workspace(hand, options=opts, grid=get_grid("coarse"), engine="numpy", detail=False)
    r1 = workspace(back, options=opts, grid=get_grid("coarse"), engine="numpy", detail=False)
    assert r0.kinematic > 0
    for kind in ("kinematic", "fully_actuated", "under_actuated"):
        assert int(np.sum(r0.mask(kind) != r1.mask(kind))) <= 2, (name, kind)


def test_urdf_joint_axes_and_names_follow_the_model():
    """Names, axes in the finger's zero frame, tip frames: what docs/interop.md promises."""
    import xml.etree.ElementTree as ET

    hand = _abduction_hand()
    root = ET.fromstring(to_urdf(hand))
    joints = {j.get("name"): j for j in root.iter("joint")}
    for i in (1, 2, 3):
        for j in (1, 2, 3):
            assert joints[f"finger{i}_joint{j}"].get("type") == "revolute"
        assert joints[f"finger{i}_tip_joint"].get("type") == "fixed"
        axis1 = [float(x) for x in joints[f"finger{i}_joint1"].find("axis").get("xyz").split()]
        psi = hand.fingers[i - 1].psi
        np.testing.assert_allclose(axis1, [math.sin(psi), 0, math.cos(psi)], atol=1e-15)
        assert joints[f"finger{i}_joint2"].find("axis").get("xyz") == "0.0 1.0 0.0"


BAD_URDF = {
    "prismatic": ('type="revolute"', 'type="prismatic"', 1, "prismatic"),
    "flexion axes not parallel": ('<axis xyz="0.0 1.0 0.0" />', '<axis xyz="1.0 0.0 0.0" />', 2,
                                  "not parallel"),
    "axis neither vertical nor toward the centre": ('<axis xyz="0.0 0.0 1.0" />', '<axis xyz="0.0 0.6 0.8" />', 1,
                                                    "is not cos(psi) z"),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(BAD_URDF))
def test_urdf_outside_the_model_is_refused_naming_the_joint(case, tmp_path):
    old, new, nth, words = BAD_URDF[case]
    text = to_urdf(SYMMETRIC_HAND)
    if case == "flexion axes not parallel":  # joint 3 of finger 1: the second y axis in the file
        k = text.index(old, text.index('name="finger1_joint3"'))
        text = text[:k] + new + text[k + len(old) :]
    else:
        k = -1
        for _ in range(nth):
            k = text.index(old, k + 1)
        text = text[:k] + new + text[k + len(old) :]
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(UrdfError, match=re.escape(words)) as err:
        load_urdf(path)
    assert "finger1_joint" in str(err.value) and "\n" not in str(err.value)


def test_urdf_bad_files_and_missing_tips(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text("<robot name='x'><link name='palm'>")
    with pytest.raises(UrdfError, match="cannot be read"):
        load_urdf(path)
    with pytest.raises(UrdfError, match="not a readable file"):
        load_urdf(tmp_path / "none.urdf")
    good = tmp_path / "good.urdf"
    good.write_text(to_urdf(SYMMETRIC_HAND))
    with pytest.raises(UrdfError, match="tip frame 'thumb_tip' is missing"):
        load_urdf(good, tips=("thumb_tip", "finger2_tip", "finger3_tip"))
    with pytest.raises(ParameterError, match=re.escape("finger_length = 0.0 is outside the allowed range [0.0001,")):
        load_urdf(good, finger_length=0.0)


def test_cli_export_import_and_bad_input(tmp_path, capsys):
    urdf, mjcf, samples = tmp_path / "h.urdf", tmp_path / "h.xml", tmp_path / "s.json"
    assert main(["export", "--format", "urdf", "--out", str(urdf), "--hand", "schunk-sdh2", "--grid", "coarse"]) == 0
    assert main(["workspace", "--urdf", str(urdf), "--grid", "coarse", "--json", "--engine", "numpy"]) == 0
    out = json.loads(capsys.readouterr().out.split("\n", 1)[1])
    sdh, sdh_opts = _preset("schunk-sdh2")
    ref = workspace(sdh, options=sdh_opts, grid=get_grid("coarse"), engine="numpy")
    assert (out["kinematic"], out["under_actuated"]) == (ref.kinematic, ref.under_actuated)
    assert main(["export", "--format", "mjcf", "--out", str(mjcf), "--samples", "5", "--samples-out", str(samples),
                 "--grid", "coarse"]) == 0  # fmt: skip
    doc = json.loads(samples.read_text())
    assert len(doc["samples"]) == 5 and all(s["under_actuated"] for s in doc["samples"])
    assert set(doc["keys"]) <= set(doc["samples"][0])
    capsys.readouterr()
    # bad input: one line, exit 2, nothing written
    bad = [
        ["export", "--format", "urdf", "--out", str(tmp_path / "x.urdf"), "--finger-length", "0"],
        ["export", "--format", "urdf", "--out", str(tmp_path / "x.urdf"), "--finger-length", "-0.1"],
        ["export", "--format", "urdf", "--out", str(tmp_path / "x.mjcf")],
        # an empty under-actuated workspace: no friction
        ["export", "--format", "urdf", "--out", str(tmp_path / "x.urdf"), "--samples", "3", "--samples-out",
         str(tmp_path / "x.json"), "--grid", "coarse", "--mu", "0"],
        ["workspace", "--urdf", str(tmp_path / "missing.urdf")],
        ["workspace", "--urdf", str(urdf), "--tips", "a,b,c"],
        ["workspace", "--urdf", str(urdf), "--or", "0.4"],  # the URDF has its own contact frames
    ]  # fmt: skip
    for argv in bad:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and "error" in err, (argv, err)
    assert not (tmp_path / "x.urdf").exists() and not (tmp_path / "x.json").exists()


# -- Pinocchio -----------------------------------------------------------------------------------
PIN_HANDS = ["paper-symmetric", "schunk-sdh2", "ihy-general", "yale-model-o-paper-ranges", "barrett", "abduction"]


@pytest.fixture(scope="module")
def pin():
    return pytest.importorskip(
        "pinocchio",
        reason="Pinocchio (the interop extra) is not installed: pip install -e '.[interop]' (make test installs it)",
    )


@pytest.mark.parametrize("name", PIN_HANDS)
def test_pinocchio_agrees_with_the_model(name, pin):
    """On 250 under-actuated poses per hand (the SDH-2's whole 82, the Barrett's 72; 1,154 in all):
    Pinocchio's tip placements, frame
    Jacobians and J^T f of the exported URDF against the model's contacts, finger Jacobians and
    joint torques; the forces balance the object and lie in cones about Pinocchio's normals."""
    hand, opts = (_abduction_hand(), ModelOptions()) if name == "abduction" else _preset(name)
    params = ManipulationParams(Kr=7.0, Tr=0.9, k2=0.5, mu=0.7)
    n = {"schunk-sdh2": 82, "barrett": 72}.get(name, 250)  # their under-actuated workspaces hold 82 and 72 poses
    samples = workspace_samples(hand, n, params, opts, "paper", seed=3, finger_length=L)
    assert len(samples) == n
    model = pin.buildModelFromXML(to_urdf(hand, opts, finger_length=L))
    data = model.createData()
    jid = {f"{i}{j}": model.getJointId(f"finger{i}_joint{j}") for i in (1, 2, 3) for j in (1, 2, 3)}
    tips = [model.getFrameId(f"finger{i}_tip") for i in (1, 2, 3)]
    cframes = [model.getFrameId(f"object_contact{i}") for i in (1, 2, 3)]
    obj = model.joints[model.getJointId("object_joint")]
    # the model's own finger Jacobians at the same poses (model units)
    no = 305  # the paper grid's orientations

    g = get_grid("paper")
    idx = np.array([s["pose_index"] for s in samples])
    st = pose_statics(hand, params, opts, g.positions[idx // no], g.rotations[idx % no])
    Jf = jac.finger_jacobians(as_hand(hand), st["q"], st["b"], st["c"], None)
    worst = {"fk": 0.0, "jac": 0.0, "tau": 0.0, "force": 0.0, "moment": 0.0}
    for m, s in enumerate(samples):
        q = pin.neutral(model)
        qq = np.array(s["q"]).reshape(3, 3)
        for i in (1, 2, 3):
            for j in (1, 2, 3):
                q[model.joints[jid[f"{i}{j}"]].idx_q] = qq[i - 1, j - 1]
        quat = pin.Quaternion(np.array(s["R"]))
        q[obj.idx_q : obj.idx_q + 7] = np.r_[s["p"], quat.coeffs()]  # x y z, qx qy qz qw
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        c, f, tau = np.array(s["contacts"]), np.array(s["forces"]), np.array(s["torques"]).reshape(3, 3)
        for i in range(3):
            x = data.oMf[tips[i]].translation
            worst["fk"] = max(worst["fk"], float(np.abs(x - c[i]).max()) / L)
            J = pin.getFrameJacobian(model, data, tips[i], pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
            cols = [model.joints[jid[f"{i + 1}{j}"]].idx_v for j in (1, 2, 3)]
            Ji = J[:, cols]
            worst["jac"] = max(worst["jac"], float(np.abs(Ji / L - Jf[m, i]).max()))
            worst["tau"] = max(worst["tau"], float(np.abs(Ji.T @ f[i] - tau[i]).max()) / max(1.0, np.abs(tau).max()))
            # the cone about Pinocchio's own contact frame (z = outward normal)
            n_in = -data.oMf[cframes[i]].rotation[:, 2]
            np.testing.assert_allclose(data.oMf[cframes[i]].translation, c[i], atol=1e-9 * L)
            fn = f[i] @ n_in
            assert fn > 0 and np.linalg.norm(f[i] - fn * n_in) <= params.mu * fn * (1 + 1e-9), (name, m, i)
        scale = max(1.0, float(np.abs(f).max()))
        worst["force"] = max(worst["force"], float(np.abs(f.sum(axis=0)).max()) / scale)
        p = np.array(s["p"])
        worst["moment"] = max(worst["moment"], float(np.abs(np.cross(c - p, f).sum(axis=0)).max()) / (scale * L))
    print(name, {k: f"{v:.2e}" for k, v in worst.items()})
    assert worst["fk"] <= 1e-9 and worst["jac"] <= 1e-9 and worst["tau"] <= 1e-9, worst
    assert worst["force"] <= 1e-9 and worst["moment"] <= 1e-9, worst


# -- MuJoCo ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["symmetric", "barrett"])
def test_mjcf_loads_with_the_model_statics(name):
    """At a workspace pose, MuJoCo's actuator + spring joint torques equal the model's joint
    torques, and MuJoCo's tip Jacobians map the model's forces onto them (J^T f = tau); the
    Barrett's tips sit where the model's knuckle offset puts them."""
    mujoco = pytest.importorskip(
        "mujoco",
        reason="MuJoCo (the interop extra) is not installed: pip install -e '.[interop]' (make test installs it)",
    )
    hand, opts = (as_hand(SYMMETRIC_HAND), ModelOptions()) if name == "symmetric" else _preset(name)
    params = ManipulationParams(Kr=7.0, Tr=0.9, k2=0.01, mu=0.7)
    m = mujoco.MjModel.from_xml_string(to_mjcf(hand, params, opts))
    d = mujoco.MjData(m)
    assert (m.nu, m.ntendon, m.nq) == (6, 3, 16)
    for s in workspace_samples(hand, 10, params, opts, grid="coarse" if name == "symmetric" else "paper", seed=2):
        q = np.array(s["q"]).reshape(3, 3)
        dofs = []
        for i in range(3):
            for j in range(3):
                jn = m.joint(f"finger{i + 1}_joint{j + 1}")
                d.qpos[jn.qposadr[0]] = q[i, j]
                dofs.append(jn.dofadr[0])
        for i in range(3):
            d.ctrl[m.actuator(f"finger{i + 1}_motor1").id] = s["actuation"][2 * i]
            d.ctrl[m.actuator(f"finger{i + 1}_tendon_motor").id] = s["actuation"][2 * i + 1]
        mujoco.mj_forward(m, d)
        tau = (d.qfrc_actuator + d.qfrc_passive)[dofs]
        np.testing.assert_allclose(tau, s["torques"], rtol=1e-9, atol=1e-12)
        for i in range(3):
            jp = np.zeros((3, m.nv))
            mujoco.mj_jacSite(m, d, jp, None, m.site(f"finger{i + 1}_tip").id)
            np.testing.assert_allclose(d.site(f"finger{i + 1}_tip").xpos, s["contacts"][i], atol=1e-12)
            Ji = jp[:, dofs[3 * i : 3 * i + 3]]
            np.testing.assert_allclose(Ji.T @ s["forces"][i], s["torques"][3 * i : 3 * i + 3], rtol=1e-9, atol=1e-12)


def test_mujoco_holds_under_actuated_poses_more_often():
    pytest.importorskip(
        "mujoco",
        reason="MuJoCo (the interop extra) is not installed: pip install -e '.[interop]' (make test installs it)",
    )
    from handsynth.interop.mujoco_check import check_mujoco

    check = check_mujoco(SYMMETRIC_HAND, ManipulationParams(k2=0.001), samples=8, seed=1)
    ua, fail = check.groups
    assert ua.n == 8 and fail.n == 8
    print(check.table())
    assert ua.held_share > fail.held_share
    assert ua.median_drift < fail.median_drift


def test_samples_statics_match_the_engine_flags():
    """The samples' own flags (recomputed pose by pose) agree with the engine's masks."""
    s_ua = workspace_samples(SYMMETRIC_HAND, 30, SYMMETRIC_PARAMS, grid="coarse", seed=0)
    assert all(s["under_actuated"] and s["fully_actuated"] and s["kinematic"] for s in s_ua)
    s_f = workspace_samples(SYMMETRIC_HAND, 30, SYMMETRIC_PARAMS, grid="coarse", kind="fully_not_under", seed=0)
    assert all(s["fully_actuated"] and not s["under_actuated"] for s in s_f)


def test_exported_urdf_loads_in_mujoco_and_pinocchio_with_the_documented_masses(tmp_path):
    """The URDF carries inertials (issue 21): MuJoCo's URDF import accepts it (it refuses
    massless moving bodies) and both it and Pinocchio find the documented masses: per finger a
    base of BASE_MASS and two links of LINK_MASS per 0.1 m, and a sphere of OBJECT_DENSITY.
    Masses and inertias are written as people read them (6 digits); the geometry exactly."""
    mujoco = pytest.importorskip("mujoco", reason="MuJoCo (the interop extra) is not installed")
    pin = pytest.importorskip("pinocchio", reason="Pinocchio (the interop extra) is not installed")
    import re

    import handsynth as hs
    from handsynth.interop.export import to_urdf

    L = 0.12
    hand = hs.HandDesign(Pr=1.25, l=0.45, Or=0.3)
    path = tmp_path / "hand.urdf"
    path.write_text(to_urdf(hand, finger_length=L))
    r = 0.3 / 2 * L
    expected = 3 * (0.002 * L / 0.1 + 0.02 * (0.45 * L) / 0.1 + 0.02 * (0.55 * L) / 0.1) + 500 * 4 / 3 * math.pi * r**3
    m = mujoco.MjModel.from_xml_path(str(path))
    assert m.body_mass.sum() == pytest.approx(expected, rel=1e-6)  # masses are written to 6 digits
    model = pin.buildModelFromUrdf(str(path))
    assert sum(i.mass for i in model.inertias) == pytest.approx(expected, rel=1e-6)
    text = path.read_text()
    masses = re.findall(r'<mass value="([^"]+)"', text) + re.findall(r'ixx="([^"]+)"', text)
    assert masses and all(f"{float(v):.6g}" == v for v in masses), masses


def test_drift_plot_keeps_far_outliers_at_its_left_edge():
    """Poses far outside a cone (margin -30) are drawn at the floor, not stretching the axis
    to -30 (issue 21)."""
    import matplotlib.pyplot as plt

    from handsynth.interop.mujoco_check import DRIFT_PLOT_FLOOR, GroupResult, MujocoCheck, drift_figure

    g = GroupResult("g", np.array([0.001, 0.2, 0.5]), np.zeros(3), np.array([0.3, -30.0, -0.2]),
                    np.array([True, False, False]))  # fmt: skip
    fig = drift_figure(MujocoCheck(hand_name="h", groups=[g]))
    lo, hi = fig.axes[0].get_xlim()
    assert DRIFT_PLOT_FLOOR - 0.2 < lo < DRIFT_PLOT_FLOOR and hi < 1
    assert any("margin below" in t.get_text() for t in fig.axes[0].get_legend().get_texts())
    plt.close(fig)


def test_mjcf_has_visible_geometry_a_floor_and_a_light_and_renders(tmp_path):
    """The MJCF is fit to look at (issue 21): links drawn as capsules of VISUAL_LINK_RADIUS,
    a floor, a light, a camera, none of it in the dynamics (each link body keeps the mass of
    its thin geom); ``export --render`` writes a frame that is not the old dark stick hand."""
    mujoco = pytest.importorskip("mujoco", reason="MuJoCo (the interop extra) is not installed")
    import handsynth as hs
    from handsynth.interop.export import LINK_MASS, VISUAL_LINK_RADIUS, to_mjcf

    m = mujoco.MjModel.from_xml_string(to_mjcf(hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, hs.ModelOptions(),
                                               finger_length=0.1))  # fmt: skip
    assert m.nlight >= 1 and m.ncam >= 1 and m.geom("floor").contype == 0 and m.geom("floor").conaffinity == 0
    radii = [m.geom_size[g][0] for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE]
    assert max(radii) == pytest.approx(VISUAL_LINK_RADIUS * 0.1)
    assert m.body("finger1_proximal").mass == pytest.approx(LINK_MASS * 0.5 * 0.1 / 0.1)
    # As a user runs it: a fresh process, which picks MuJoCo's GL back end when it imports it.
    import subprocess
    import sys

    frame = tmp_path / "frame.png"
    out = subprocess.run([sys.executable, "-m", "handsynth", "export", "--format", "mjcf", "--out",
                          str(tmp_path / "h.xml"), "--grid", "coarse", "--render", str(frame)],
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    if out.returncode == 2 and "cannot render here" in out.stderr:
        pytest.skip(f"no OpenGL context for MuJoCo on this machine: {out.stderr.strip()}")
    assert out.returncode == 0, out.stderr
    import matplotlib.image

    image = matplotlib.image.imread(frame)
    assert image.shape[:2] == (480, 640) and image[..., :3].mean() > 0.4  # a lit scene, not a dark one
