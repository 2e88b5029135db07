"""Issue 31: hands as their makers ship them. URDF and xacro fixtures written here in makers'
conventions (not handsynth's): the palm normal along the root's x and the palm off its origin,
fingers along their links' y, non-zero zero poses, reversed axes, a two-joint thumb, mimic
joints, tip points given as a link and an offset, a sphere pad, a xacro with arguments and a
``$(find PKG)`` include. Each fixture is written from a hand built by hand as a ``Hand`` (the
writer below: the model's joint frames at the file's zero pose, carried into the file's frames
with SciPy's Euler angles, not the package's export), and the import must give that hand back,
the same counts pose by pose, and Pinocchio's forward kinematics of the file to 1e-9 m."""

from __future__ import annotations

import math
import re
from dataclasses import replace

import numpy as np
import pytest

import handsynth as hs
from handsynth.design import JointLimits
from handsynth.hands.hand import Finger, Hand

pytest.importorskip("yourdfpy", reason="yourdfpy (the interop extra): make test installs it")
from handsynth.interop import UrdfError, check_kinematics, import_urdf  # noqa: E402
from handsynth.model.kinematics import finger_axes, joint2_origin  # noqa: E402

L = 0.09  # metres per finger length in the fixtures
PALM_R = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # palm x, y, z = root y, z, x
PALM_O = np.array([0.031, -0.012, 0.047])  # the palm centre in the root frame (m)


def _lim(lo, hi):
    return (lo, hi)


def true_hand(pad: float = 0.0) -> Hand:
    """The hand the fixtures describe: finger 1 on -x (a thumb, joint 1 fixed in some fixtures),
    fingers 2 and 3 at +-55 deg with their own lengths, finger 3's joint 1 tilted, finger 2's
    knuckle offset; all bases on one circle (the fitted palm's centre)."""
    lim = JointLimits(_lim(-1.2, 1.1), _lim(-1.0, 1.4), _lim(0.05, 2.2), name="maker")
    f1 = Finger(gamma=math.pi, radius=0.62, l=0.55, d=0.45, limits=lim)
    f2 = Finger(gamma=math.radians(55), radius=0.62, l=0.6, d=0.42, limits=lim, offset=-0.08)
    f3 = Finger(gamma=math.radians(-55), radius=0.62, l=0.5, d=0.5, limits=lim, psi=0.3, tip_radius=pad)
    ct = 0.2 * np.array([[math.cos(g), math.sin(g), 0.0] for g in (math.pi, math.radians(55), math.radians(-55))])
    return Hand(fingers=(f1, f2, f3), contacts=tuple(map(tuple, ct)), name="maker")


ZERO = np.array([[0.0, -0.4, 0.3], [0.5, -0.9, 0.6], [-0.35, 0.2, 1.1]])
"""The model's angles at each fixture's zero pose (finger, joint)."""
SIGNS = np.array([[1, -1, 1], [-1, 1, -1], [1, -1, -1]], dtype=float)
"""The file's axis senses against the model's (finger, joint)."""


def _rpy(R: np.ndarray) -> str:
    """URDF's roll, pitch, yaw (``R = Rz Ry Rx``: SciPy's extrinsic ``xyz``); at pitch +-90 deg
    SciPy sets the yaw to 0 and warns, the rotation still exact."""
    import warnings

    from scipy.spatial.transform import Rotation

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return " ".join(f"{x:.17g}" for x in Rotation.from_matrix(R).as_euler("xyz"))


def _xyz(v) -> str:
    return " ".join(f"{x:.17g}" for x in v)


def maker_urdf(hand: Hand, *, thumb: bool = False, mimic: bool = False, offset_tip: bool = False,
               pad: float = 0.0, name: str = "maker_hand", lengths: dict | None = None) -> str:  # fmt: skip
    """A URDF of ``hand`` in a maker's conventions. ``thumb``: finger 1 without joint 1 (fixed at
    ``ZERO[0, 0]``); ``mimic``: finger 3's joint 1 mimics finger 2's (the model's gear
    ``theta_31 = -theta_21``, so its zero is ``-ZERO[1, 0]``); ``offset_tip``: finger 2 has no tip
    link (its tip is ``f2_distal`` and an offset); ``pad``: finger 3's tip link carries a collision
    sphere of that radius (finger lengths); ``lengths``: per finger ``(l_text, d_text)`` written in
    place of the numbers (a xacro's expressions)."""
    zero = ZERO.copy()
    if mimic:
        zero[2, 0] = -zero[1, 0]

    def X(p):  # model point -> root frame (m)
        return PALM_R @ (L * np.asarray(p)) + PALM_O

    def V(v):
        return PALM_R @ np.asarray(v)

    links = ['<link name="base_link"/>']
    joints = []

    def joint(nm, kind, parent, child, W_parent, W_child, axis=None, limit=None, extra="", xyz_text=None):
        rel = np.linalg.inv(W_parent) @ W_child
        xyz = xyz_text if xyz_text is not None else _xyz(rel[:3, 3])
        s = f'<joint name="{nm}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        s += f'<origin xyz="{xyz}" rpy="{_rpy(rel[:3, :3])}"/>'
        if axis is not None:
            s += f'<axis xyz="{_xyz(axis)}"/>'
        if limit is not None:
            s += f'<limit lower="{limit[0]:.17g}" upper="{limit[1]:.17g}" effort="5" velocity="2"/>'
        joints.append(s + extra + "</joint>")

    def frame(origin, cols):
        W = np.eye(4)
        W[:3, :3], W[:3, 3] = np.column_stack(cols), origin
        return W

    W_root = np.eye(4)
    for i, f in enumerate(hand.fingers):
        n = i + 1
        t1, t2, t3 = zero[i]
        s1, s2, s3 = SIGNS[i]
        e_u, e_z, w = (v[0] for v in finger_axes(hand, i, np.array([t1])))
        o2 = np.asarray(joint2_origin(hand, i, e_u[None], e_z[None])).reshape(-1, 3)[0]
        pd = math.sin(t2) * e_u + math.cos(t2) * e_z
        dd = math.sin(t2 + t3) * e_u + math.cos(t2 + t3) * e_z
        b = o2 + f.l * pd
        c = b + f.d * dd
        lims = [f.limits.theta1, f.limits.theta2, f.limits.theta3]

        def flim(j, i=i, lims=lims):
            lo, hi = (SIGNS[i, j] * (x - zero[i, j]) for x in lims[j])
            return (min(lo, hi), max(lo, hi))

        k = f.k
        W_k = frame(X(hand.bases[i]), [V(w), V(np.cross(k, w)), V(k)])
        W_p = frame(X(o2), [V(w), V(pd), V(np.cross(w, pd))])
        W_d = frame(X(b), [V(w), V(dd), V(np.cross(w, dd))])
        if thumb and i == 0:
            parent, W_parent = "base_link", W_root
        else:
            links.append(f'<link name="f{n}_knuckle"/>')
            mim = ""
            if mimic and i == 2:  # theta_31 = -theta_21 in the model: q3 = m q2 + o in the file
                m_file = -SIGNS[1, 0] / s1
                o_file = s1 * (-zero[1, 0] - zero[2, 0])
                mim = f'<mimic joint="f2_spread" multiplier="{m_file:.17g}" offset="{o_file:.17g}"/>'
            joint(f"f{n}_spread", "revolute", "base_link", f"f{n}_knuckle", W_root, W_k, axis=(0, 0, s1),
                  limit=flim(0), extra=mim)  # fmt: skip
            parent, W_parent = f"f{n}_knuckle", W_k
        links.append(f'<link name="f{n}_proximal"/>')
        joint(f"f{n}_flex", "revolute", parent, f"f{n}_proximal", W_parent, W_p, axis=(s2, 0, 0), limit=flim(1))
        links.append(f'<link name="f{n}_distal"/>')
        l_text = None if lengths is None else f"0 {lengths[n][0]} 0"
        joint(f"f{n}_dip", "revolute", f"f{n}_proximal", f"f{n}_distal", W_p, W_d, axis=(s3, 0, 0), limit=flim(2),
              xyz_text=l_text)  # fmt: skip
        if not (offset_tip and i == 1):
            coll = ""
            if pad and i == 2:
                coll = f'<collision><geometry><sphere radius="{pad * L:.17g}"/></geometry></collision>'
            links.append(f'<link name="f{n}_tip">{coll}</link>')
            d_text = None if lengths is None else f"0 {lengths[n][1]} 0"
            joint(f"f{n}_tip_joint", "fixed", f"f{n}_distal", f"f{n}_tip", W_d, frame(X(c), [V(w), V(dd),
                  V(np.cross(w, dd))]), xyz_text=d_text)  # fmt: skip
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n' + "\n".join(links + joints) + "\n</robot>\n"


TIPS = "f1_tip,f2_tip,f3_tip"


def _import(path, tips=TIPS, **kw):
    return import_urdf(path, tips, finger_length=L, contacts=true_hand().contact_array, **kw)


def _same_fingers(a: Hand, b: Hand) -> None:
    for fa, fb in zip(a.fingers, b.fingers, strict=True):
        np.testing.assert_allclose([fb.gamma, fb.radius, fb.l, fb.d, fb.psi, fb.offset, fb.tip_radius],
                                   [fa.gamma, fa.radius, fa.l, fa.d, fa.psi, fa.offset, fa.tip_radius],
                                   atol=1e-9)  # fmt: skip
        for j in ("theta2", "theta3"):
            np.testing.assert_allclose(getattr(fb.limits, j), getattr(fa.limits, j), atol=1e-9)


def _same_counts(a: Hand, b: Hand) -> None:
    from handsynth.engines import workspace

    g = hs.get_grid("coarse")
    r0 = workspace(a, grid=g, engine="numpy", detail=False)
    r1 = workspace(b, grid=g, engine="numpy", detail=False)
    assert r0.kinematic > 50
    for kind in ("kinematic", "fully_actuated", "under_actuated"):
        assert np.array_equal(r0.mask(kind), r1.mask(kind)), kind


def test_a_makers_hand_imports_as_the_hand_it_describes(tmp_path):
    """Fingers along y, the palm normal along the root's x and off its origin, non-zero zero
    poses and reversed axes on every finger: the import finds the palm frame, each joint's sign
    and zero, and gives back the hand (lengths, bases, axes, offset, ranges), the same workspace
    pose by pose, and Pinocchio's forward kinematics of the file on 200 joint vectors."""
    hand = true_hand()
    path = tmp_path / "maker.urdf"
    path.write_text(maker_urdf(hand))
    imp = _import(path)
    assert imp.palm.source == "fitted to the finger bases" and not imp.is_convention
    np.testing.assert_allclose(imp.palm.origin, PALM_O, atol=1e-12)
    np.testing.assert_allclose(imp.palm.rotation, PALM_R, atol=1e-12)
    _same_fingers(hand, imp.hand)
    for i in range(3):
        np.testing.assert_allclose(imp.hand.fingers[i].limits.theta1, hand.fingers[i].limits.theta1, atol=1e-9)
        for j, m in enumerate(imp.maps[i]):
            assert m.sign == SIGNS[i, j] and m.zero == pytest.approx(ZERO[i, j], abs=1e-12), (i, j)
    assert imp.actuation.is_independent
    _same_counts(hand, imp.hand)
    pytest.importorskip("pinocchio", reason="pin (the interop extra): make test installs it")
    assert check_kinematics(imp, n=200)["max_error"] < 1e-9


def test_the_pinocchio_check_fails_where_a_joint_map_is_wrong(tmp_path):
    """The check is no formality: one joint's sign flipped in the map moves the tips by
    millimetres."""
    from handsynth.interop.urdf_fit import JointMap

    pytest.importorskip("pinocchio", reason="pin (the interop extra): make test installs it")
    path = tmp_path / "maker.urdf"
    path.write_text(maker_urdf(true_hand()))
    imp = _import(path)
    m = imp.maps[1][1]
    maps = list(imp.maps)
    maps[1] = (maps[1][0], JointMap(m.joint, -m.sign, m.zero), maps[1][2])
    assert check_kinematics(replace(imp, maps=tuple(maps)), n=20)["max_error"] > 1e-3


def test_a_two_joint_thumb_mimic_joints_a_tip_offset_and_a_pad(tmp_path):
    """A thumb with no joint 1 imports as fixed at its angle, a mimic joint as the model's gear
    (its ratio in the model's angles: -1), a tip given as the distal link and an offset as that
    point, and a collision sphere on a tip link as the finger's pad; the couplings drive
    ``manipulate`` (the gear holds along a path)."""
    hand = true_hand(pad=0.04)
    path = tmp_path / "coupled.urdf"
    path.write_text(maker_urdf(hand, thumb=True, mimic=True, offset_tip=True, pad=0.04))
    d2 = hand.fingers[1].d * L
    imp = _import(path, tips=f"f1_tip,f2_distal:0,{d2!r},0,f3_tip")
    _same_fingers(hand, imp.hand)
    assert imp.maps[0][0].joint is None and imp.maps[0][0].zero == pytest.approx(ZERO[0, 0], abs=1e-12)
    (motor,) = [m for m in imp.actuation.motors if len(m.fingers) == 2]
    assert motor.fingers == (1, 2) and motor.ratios == pytest.approx((1.0, -1.0), abs=1e-12)
    assert dict(imp.actuation.fixed) == {0: pytest.approx(ZERO[0, 0], abs=1e-12)}
    assert imp.hand.fingers[2].tip_radius == pytest.approx(0.04, abs=1e-12)
    _same_counts(hand, imp.hand)
    pytest.importorskip("pinocchio", reason="pin (the interop extra): make test installs it")
    assert check_kinematics(imp, n=200)["max_error"] < 1e-9


def test_the_command_line_reads_a_makers_file_and_shows_what_it_found(tmp_path, capsys):
    """``hands --urdf`` prints the palm frame, the joint maps and the couplings and writes the
    figure and a hand file; ``workspace --urdf`` counts as the hand built by hand (and as the
    dumped hand file); ``export`` writes a handsynth URDF with the joint maps that reads back
    as the same hand; ``manipulate`` and ``reach`` run on it."""
    from handsynth.cli import main
    from handsynth.hands.handfile import load_hand

    hand = true_hand()
    path = tmp_path / "coupled.urdf"
    path.write_text(maker_urdf(hand, thumb=True, mimic=True))
    base = ["--urdf", str(path), "--tips", TIPS, "--finger-length", str(L)]
    png, toml = tmp_path / "imp.png", tmp_path / "imp.toml"
    assert main(["hands", *base, "--plot", str(png), "--dump", str(toml)]) == 0
    out = capsys.readouterr().out
    assert "fitted to the finger bases" in out and "theta1   fixed at" in out
    assert re.search(r"theta2   = \+1 f2_flex -51\.566 deg", out), out
    assert "f2_spread (+1 f2, -1 f3)" in out and "f1 fixed at" in out
    assert png.stat().st_size > 10_000
    hf = load_hand(str(toml))
    assert hf.actuation is not None and hf.units["finger_length"] == pytest.approx(L)
    from handsynth.engines import workspace

    g = hs.get_grid("coarse")
    ct = {"contacts": tuple(map(tuple, hand.contact_array))}
    r0 = workspace(hand, grid=g, engine="numpy", detail=False)
    r1 = workspace(replace(hf.hand, **ct), grid=g, engine="numpy", detail=False)
    assert np.array_equal(r0.mask("under_actuated"), r1.mask("under_actuated"))
    out_urdf = tmp_path / "back.urdf"
    assert main(["export", *base, "--format", "urdf", "--out", str(out_urdf)]) == 0
    text = out_urdf.read_text()
    assert text.count("<handsynth_joint_map ") == 9 and 'file_joint="f2_flex"' in text
    back = import_urdf(out_urdf, finger_length=None)
    assert back.is_convention and back.finger_length == pytest.approx(L)
    capsys.readouterr()
    assert main(["manipulate", *base, "--grid", "coarse", "--path", "t2=0.05@10"]) == 0
    out = capsys.readouterr().out
    assert "f2_spread" in out and "fixed" in out
    assert main(["reach", *base, "--grid", "coarse", "--method", "cover", "--spacing", "0.2", "--levels", "1"]) == 0
    assert "command cover" in capsys.readouterr().out


XACRO = """<?xml version="1.0"?>
<robot name="xacro_hand" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="l2" default="0.054"/>
  <xacro:include filename="$(find maker_pkg)/urdf/parts.xacro"/>
  <xacro:property name="d2" value="${0.042 * 0.9}"/>
BODY
</robot>
"""


def test_a_xacro_with_arguments_and_a_package_include(tmp_path, capsys):
    """A xacro hand: a ``$(arg ...)`` given on the command line sets a link length, an
    expression another, and a ``$(find PKG)`` include resolves against the folder given; without
    the folder, or with an argument the file does not declare, one line says so."""
    hand = true_hand()
    pkg = tmp_path / "pkgs" / "maker_pkg"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "package.xml").write_text("<package><name>maker_pkg</name><version>0.0.1</version></package>")
    (pkg / "urdf" / "parts.xacro").write_text(
        '<?xml version="1.0"?><robot xmlns:xacro="http://www.ros.org/wiki/xacro">'
        '<xacro:property name="unused" value="1"/></robot>'
    )
    f2 = hand.fingers[1]
    lengths = {1: (f"{hand.fingers[0].l * L!r}", f"{hand.fingers[0].d * L!r}"), 2: ("$(arg l2)", "${d2}"),
               3: (f"{hand.fingers[2].l * L!r}", f"{hand.fingers[2].d * L!r}")}  # fmt: skip
    body = maker_urdf(hand, lengths=lengths).split("\n", 2)[2].rsplit("</robot>", 1)[0]
    path = tmp_path / "hand.urdf.xacro"
    path.write_text(XACRO.replace("BODY", body))
    dirs = [tmp_path / "pkgs"]
    imp = _import(path, xacro_args={"l2": "0.05"}, package_dirs=dirs)
    assert imp.hand.fingers[1].l == pytest.approx(0.05 / L, abs=1e-12)
    assert imp.hand.fingers[1].d == pytest.approx(0.042 * 0.9 / L, abs=1e-12)
    assert f2.l * L != 0.05  # the argument, not the hand's own length, made it
    default = _import(path, package_dirs=dirs)
    assert default.hand.fingers[1].l == pytest.approx(0.054 / L, abs=1e-12)
    with pytest.raises(UrdfError, match="maker_pkg.*--package-dir") as err:
        _import(path)
    assert "\n" not in str(err.value)
    with pytest.raises(UrdfError, match="cannot be compiled") as err:
        _import(path, xacro_args={"l2": "${nope}"}, package_dirs=dirs)
    assert "\n" not in str(err.value)
    from handsynth.cli import main

    base = ["workspace", "--urdf", str(path), "--tips", TIPS, "--grid", "coarse", "--json"]
    for extra, words in (([], "--package-dir DIR"), (["--package-dir", str(dirs[0]), "--xacro-arg", "l2"],
                                                     "--xacro-arg 'l2' must be NAME:=VALUE")):  # fmt: skip
        capsys.readouterr()
        assert main([*base, *extra]) == 2
        err = capsys.readouterr().err
        assert words in err and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert main([*base, "--package-dir", str(dirs[0]), "--xacro-arg", "l2:=0.05", "--finger-length", str(L)]) == 0


def _bend(text: str, joint: str, axis: str) -> str:
    """``text`` with ``joint``'s axis replaced."""
    k = text.index(f'name="{joint}"')
    a = text.index("<axis xyz=", k)
    b = text.index("/>", a)
    return text[:a] + f'<axis xyz="{axis}"' + text[b:]


REFUSALS = {
    # name: (edit of the maker's URDF, words of the one line)
    "flexion axes not parallel": (lambda t: _bend(t, "f2_dip", "0.99 0.141 0"), r"joint 'f2_dip'.s axis is not "
                                  r"parallel to joint 'f2_flex'.s \(8\.1\d* deg off, tolerance 5\.7e-05 deg\)"),
    "joint 2 not normal to joint 1": (lambda t: _bend(t, "f2_spread", "0.1 0 1"), r"'f2_spread'"),
    "four joints": (lambda t: t.replace('type="fixed"><parent link="f1_distal"', 'type="revolute"><parent '
                                        'link="f1_distal"', 1).replace('<child link="f1_tip"/>', '<child link='
                                        '"f1_tip"/><axis xyz="1 0 0"/><limit lower="0" upper="1" effort="1" '
                                        'velocity="1"/>', 1), r"'f1_tip' has 4 revolute joints"),
    "mimic on a flexion joint": (lambda t: t.replace('name="f2_dip" type="revolute">', 'name="f2_dip" '
                                                     'type="revolute"><mimic joint="f2_flex"/>', 1),
                                 r"joint 'f2_dip' on the chain of finger 2 mimics 'f2_flex': the model's flexion "
                                 r"joints are driven by the tendon"),
    "mimic of a flexion joint": (lambda t: t.replace('name="f3_spread" type="revolute">', 'name="f3_spread" '
                                                     'type="revolute"><mimic joint="f2_flex"/>', 1),
                                 r"mimics 'f2_flex', which is not a finger's joint 1"),
    "mimic with an offset": (lambda t: t.replace('name="f3_spread" type="revolute">', 'name="f3_spread" '
                                                 'type="revolute"><mimic joint="f2_spread" multiplier="1" '
                                                 'offset="0.3"/>', 1),
                             r"joint 'f3_spread' mimics 'f2_spread' with an offset of -?\d+\.?\d* deg in the model's "
                             r"angles"),
    "tip off the finger's plane": (lambda t: t, r"tip 'f3_tip' sits 2 mm off the plane .*\(tolerance 0\.001 mm\)"),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(REFUSALS))
def test_a_file_outside_the_class_is_refused_in_one_line(case, tmp_path):
    edit, words = REFUSALS[case]
    text = edit(maker_urdf(true_hand()))
    tips = TIPS
    if case == "tip off the finger's plane":  # the tip 2 mm across the flexion plane: a point off it
        tips = "f1_tip,f2_tip,f3_tip:0.002,0,0"
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(UrdfError) as err:
        _import(path, tips=tips)
    msg = str(err.value)
    assert re.search(words, msg) and "\n" not in msg, msg


def test_the_palm_frame_given_and_other_one_line_refusals(tmp_path):
    """``palm_frame``: the link's frame, its origin moved onto the bases' plane; a link off the
    tips' chains, bases on one line, a malformed tip offset and a xacro argument for a URDF are
    each refused in one line."""
    hand = true_hand()
    text = maker_urdf(hand)
    # a palm link whose frame is the palm's, 5 mm below the bases' plane
    W = np.eye(4)
    W[:3, :3], W[:3, 3] = PALM_R, PALM_O - 0.005 * PALM_R[:, 2]
    palm = (f'<link name="palm"/><joint name="palm_joint" type="fixed"><parent link="base_link"/><child '
            f'link="palm"/><origin xyz="{_xyz(W[:3, 3])}" rpy="{_rpy(W[:3, :3])}"/></joint>')  # fmt: skip
    path = tmp_path / "palm.urdf"
    path.write_text(text.replace("</robot>", palm + "</robot>"))
    with pytest.raises(UrdfError, match="does not hang off the palm frame 'palm'"):
        _import(path, palm_frame="palm")
    with pytest.raises(UrdfError, match="palm frame 'nope' is not a link"):
        _import(path, palm_frame="nope")
    with pytest.raises(UrdfError, match=r"tip 'f2_tip:1,2': the offset after ':' must be three numbers"):
        _import(path, tips=["f1_tip", "f2_tip:1,2", "f3_tip"])
    with pytest.raises(UrdfError, match=r"is read as plain URDF \(not a \.xacro name\)"):
        _import(path, xacro_args={"x": "1"})
    # re-hang the fingers off the palm link: the given frame, moved up onto the bases
    moved = text.replace('<parent link="base_link"/>', '<parent link="palm"/>')
    moved = moved.replace('<link name="base_link"/>', '<link name="base_link"/>' + palm.replace(
        '<parent link="palm"/>', '<parent link="base_link"/>'))  # fmt: skip
    # the fingers' joint origins were relative to base_link: re-express them relative to the palm
    path.write_text(_reparent(moved, W))
    imp = _import(path, palm_frame="palm")
    assert imp.palm.source == "link 'palm'"
    np.testing.assert_allclose(imp.palm.origin, PALM_O, atol=1e-12)
    _same_fingers(hand, imp.hand)


def _reparent(text: str, W: np.ndarray) -> str:
    """Joints whose parent is now ``palm`` (placed at ``W`` in the root): their origins
    re-expressed in the palm's frame."""
    from scipy.spatial.transform import Rotation

    out = []
    for part in re.split(r"(<joint [^>]*>.*?</joint>)", text):
        if part.startswith("<joint") and '<parent link="palm"/>' in part and "palm_joint" not in part:
            m = re.search(r'<origin xyz="([^"]*)" rpy="([^"]*)"/>', part)
            T = np.eye(4)
            T[:3, 3] = [float(x) for x in m.group(1).split()]
            T[:3, :3] = Rotation.from_euler("xyz", [float(x) for x in m.group(2).split()]).as_matrix()
            rel = np.linalg.inv(W) @ T
            part = part.replace(m.group(0), f'<origin xyz="{_xyz(rel[:3, 3])}" rpy="{_rpy(rel[:3, :3])}"/>')
        out.append(part)
    return "".join(out)
