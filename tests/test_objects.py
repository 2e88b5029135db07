"""Objects as shapes (issue 40, items 1-2): the shapes' geometry against finite differences and
closed forms, the sphere as today's numbers to the bit, the static model's normals from the
shape on both engines, and the one-line errors."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

import handsynth as hs
from handsynth.design import ParameterError
from handsynth.engines import workspace
from handsynth.grid import get_grid
from handsynth.hands.handfile import load_hand
from handsynth.hands.objects import Box, Capsule, ConvexMesh, Cylinder, Ellipsoid, Sphere, shape_from_spec
from handsynth.model.kinematics import as_hand
from tests.conftest import run_cli

SHAPES = [
    Sphere(0.25),
    Ellipsoid((0.3, 0.2, 0.15)),
    Cylinder(0.25, 0.5, 0.05),
    Cylinder(0.25, 0.5, 0.0),
    Capsule(0.2, 0.8),
    Box((0.4, 0.3, 0.5), 0.05),
    Box((0.4, 0.3, 0.5), 0.0),
]


def _fd_normal(shape, p, h=1e-6):
    g = np.array([(shape.signed_distance(p + h * e) - shape.signed_distance(p - h * e)) / (2 * h) for e in np.eye(3)])
    return g / np.linalg.norm(g)


def _fd_shape_operator(shape, p, h=1e-5):
    return np.stack([(shape.normal(p + h * e) - shape.normal(p - h * e)) / (2 * h) for e in np.eye(3)], axis=1)


@pytest.mark.parametrize("shape", SHAPES, ids=lambda s: s.describe())
def test_normals_and_curvature_tensors_are_the_signed_distances_derivatives(shape):
    """(O1-O3) At 40 surface points found by rays (O2), the normal is the signed distance's
    gradient and the shape operator the normal's derivative, both by central differences: a
    sign flipped or a curvature term dropped in any shape shows here."""
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(40):
        p = shape.ray(rng.normal(size=3))
        assert abs(shape.signed_distance(p)) < 1e-12
        if shape.sharp(p):
            continue
        checked += 1
        np.testing.assert_allclose(shape.normal(p), _fd_normal(shape, p), atol=1e-8)
        np.testing.assert_allclose(shape.shape_operator(p), _fd_shape_operator(shape, p), atol=2e-5)
    assert checked >= 30


def test_curvatures_in_closed_form():
    """Principal curvatures against the textbook: an ellipsoid's pole (c/b^2, c/a^2), a sphere
    1/R both ways, a cylinder's side 1/R and 0, its rounded rim 1/e across and n_r/rho around, a
    box's rounded edge 1/e and 0, a capsule's cap 1/R both ways, a face 0."""
    e = Ellipsoid((0.3, 0.2, 0.15))
    assert e.curvatures([0, 0, 0.15]) == pytest.approx((0.15 / 0.2**2, 0.15 / 0.3**2))
    assert e.curvatures([0.3, 0, 0]) == pytest.approx((0.3 / 0.15**2, 0.3 / 0.2**2))
    assert Sphere(0.25).curvatures([0, 0.25, 0]) == pytest.approx((4.0, 4.0))
    c = Cylinder(0.25, 0.5, 0.05)
    assert c.curvatures([0.25, 0, 0.1]) == pytest.approx((4.0, 0.0), abs=1e-12)
    assert c.curvatures([0.1, 0, 0.25]) == pytest.approx((0.0, 0.0), abs=1e-12)
    # the rim, where the normal leans 45 deg: n_r = cos 45, rho = 0.2 + 0.05 cos 45
    rim = np.array([0.2 + 0.05 * math.sqrt(0.5), 0.0, 0.2 + 0.05 * math.sqrt(0.5)])
    assert c.curvatures(rim) == pytest.approx((20.0, math.sqrt(0.5) / rim[0]))
    b = Box((0.4, 0.3, 0.5), 0.05)
    edge = np.array([0.15 + 0.05 * math.sqrt(0.5), 0.1 + 0.05 * math.sqrt(0.5), 0.0])
    assert b.curvatures(edge) == pytest.approx((20.0, 0.0), abs=1e-9)
    assert b.curvatures([0.2, 0.0, 0.0]) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert Capsule(0.2, 0.8).curvatures([0, 0, 0.4]) == pytest.approx((5.0, 5.0))


def test_a_box_mesh_is_the_box(tmp_path):
    """A mesh read with trimesh (a box's STL) is, as a convex hull rounded by e, the box of the
    same sides rounded by e: the same surface points, normals and curvature tensors."""
    trimesh = pytest.importorskip("trimesh")
    path = tmp_path / "box.stl"
    trimesh.creation.box(extents=(0.4, 0.3, 0.5)).export(path)
    rng = np.random.default_rng(4)
    for e in (0.0, 0.05):
        mesh, note = ConvexMesh.from_file(str(path), rounding=e)
        box = Box((0.4, 0.3, 0.5), e)
        assert note == ""
        for _ in range(25):
            d = rng.normal(size=3)
            p = mesh.ray(d)
            np.testing.assert_allclose(p, box.ray(d), atol=1e-7)
            if box.sharp(p) is None:
                np.testing.assert_allclose(mesh.normal(p), box.normal(p), atol=1e-6)
                np.testing.assert_allclose(mesh.shape_operator(p), box.shape_operator(p), atol=1e-4)


def test_a_mesh_that_is_not_convex_says_its_hull_is_used(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    cross = trimesh.util.concatenate([trimesh.creation.box(extents=(0.4, 0.1, 0.1)),
                                      trimesh.creation.box(extents=(0.1, 0.4, 0.1))])  # fmt: skip
    path = tmp_path / "cross.stl"
    cross.export(path)
    _, note = ConvexMesh.from_file(str(path))
    assert "is not convex: its convex hull is used" in note


def _arrays(result):
    return [np.asarray(getattr(result, k)) for k in ("kinematic_mask", "fully_mask", "under_mask")]


def test_the_sphere_as_a_shape_gives_todays_numbers_to_the_bit(capsys):
    """Item 2's bar: with ``shape = "sphere"`` every count, pose by pose, is today's. The symmetric
    hand and a general preset, as a Hand with a Sphere object, against the same hand without."""
    grid = get_grid("coarse")
    for name in ("paper-symmetric", "yale-model-o-paper-ranges", "schunk-sdh2"):
        hf = load_hand(name)
        h = as_hand(hf.hand)
        radius = float(np.linalg.norm(h.contact_array[0]))
        if np.ptp(np.linalg.norm(h.contact_array, axis=1)) > 1e-12:
            continue
        shaped = replace(h, object=Sphere(radius))
        assert shaped.contacts == h.contacts and shaped.normals == h.normals
        options = hs.ModelOptions(limits=hf.limits) if hf.limits is not None else hs.ModelOptions()
        for engine in ("fast", "numpy"):
            a = workspace(h, hf.params(), grid, options, engine=engine, detail=False)
            b = workspace(shaped, hf.params(), grid, options, engine=engine, detail=False)
            assert (a.kinematic, a.fully_actuated, a.under_actuated) == (b.kinematic, b.fully_actuated,
                                                                         b.under_actuated)  # fmt: skip
            np.testing.assert_array_equal(a.pose_indices("under_actuated"), b.pose_indices("under_actuated"))
    # the command line's sphere is the default object
    code, out, _ = run_cli(capsys, "workspace", "--grid", "coarse", "--object", "sphere:diameter=0.5", "--json")
    code0, out0, _ = run_cli(capsys, "workspace", "--grid", "coarse", "--json")
    got, ref = json.loads(out), json.loads(out0)
    assert code == code0 == 0 and [got[k] for k in ("kinematic", "fully_actuated", "under_actuated")] == [
        ref[k] for k in ("kinematic", "fully_actuated", "under_actuated")]  # fmt: skip


EQUATORIAL = ["cylinder:radius=0.25,length=0.5", "capsule:radius=0.25,length=1", "ellipsoid:semi_axes=0.25/0.25/0.4",
              "cylinder:radius=0.25,length=0.6,rounding=0.1"]  # fmt: skip


@pytest.mark.parametrize("spec", EQUATORIAL)
def test_shapes_with_the_spheres_normals_at_the_contacts_hold_as_the_sphere(spec):
    """An independent route to the static model's use of the shape: a vertical cylinder, a
    capsule or a tall ellipsoid of the ball's radius, touched on its equator, has the ball's
    contacts and normals there (by its own geometry, not the sphere's formula), so every pose
    counts as the ball's; a shape whose normals differ there counts differently (next test)."""
    h = as_hand(hs.SYMMETRIC_HAND)
    shape, _ = shape_from_spec(spec)
    shaped = replace(h, contacts=tuple(tuple(shape.ray(c)) for c in h.contact_array), normals=None, object=shape)
    np.testing.assert_allclose(shaped.normal_array, h.normal_array, atol=1e-15)
    grid = get_grid("coarse")
    a = workspace(h, hs.SYMMETRIC_PARAMS, grid, detail=False)
    b = workspace(shaped, hs.SYMMETRIC_PARAMS, grid, detail=False)
    assert (a.kinematic, a.fully_actuated, a.under_actuated) == (b.kinematic, b.fully_actuated, b.under_actuated)


@pytest.mark.parametrize("spec", ["box:sides=0.5/0.5/0.5,rounding=0.05", "ellipsoid:semi_axes=0.3/0.2/0.25"])
def test_a_shapes_own_normals_enter_both_engines_pose_by_pose(spec):
    """Item 2: the friction cones are about the shape's normals (a box's faces, an ellipsoid's
    gradient), on both engines, pose by pose; and the count differs from the ball's, since the
    normals do (a model that kept the radial normals would give the ball's)."""
    h = as_hand(hs.SYMMETRIC_HAND)
    shape, _ = shape_from_spec(spec)
    contacts = []
    for c in h.contact_array:
        a = math.atan2(c[1], c[0])
        contacts.append(tuple(shape.ray((math.cos(a), math.sin(a), 0.0))))
    shaped = replace(h, contacts=tuple(contacts), normals=None, object=shape)
    radial = np.asarray(contacts) / np.linalg.norm(contacts, axis=1)[:, None]
    assert np.abs(shaped.normal_array - radial).max() > 0.05  # the shape's normals are not the radial ones
    grid = get_grid("coarse")
    fast = workspace(shaped, hs.SYMMETRIC_PARAMS, grid, engine="fast", detail=False)
    ref = workspace(shaped, hs.SYMMETRIC_PARAMS, grid, engine="numpy", detail=False)
    for kind in ("kinematic", "fully_actuated", "under_actuated"):
        np.testing.assert_array_equal(fast.pose_indices(kind), ref.pose_indices(kind))
    radial_hand = replace(h, contacts=tuple(contacts), normals=tuple(map(tuple, radial)))
    other = workspace(radial_hand, hs.SYMMETRIC_PARAMS, grid, detail=False)
    assert other.under_actuated != fast.under_actuated


def test_a_pad_reaches_c_plus_r_n_on_a_box():
    """Item 2: a finger with a pad reaches ``c + r n`` with ``n`` the shape's: on a box's face the
    pad's centre is ``r`` off the face along its normal, whatever the radial direction."""
    from handsynth.model.kinematics import solve_fingers

    h = as_hand(hs.SYMMETRIC_HAND)
    shape = Box((0.5, 0.5, 0.5), 0.05)
    contacts = [tuple(shape.ray((math.cos(a), math.sin(a), 0.0))) for a in (math.pi, math.pi / 3, -math.pi / 3)]
    padded = replace(h, contacts=tuple(contacts), normals=None, object=shape).with_pads(0.03)
    p, R = np.array([[0.0, 0.0, 0.6]]), np.eye(3)[None]
    sol = solve_fingers(padded, hs.ModelOptions(), p, R)
    faces = np.array([shape.normal(c) for c in contacts])  # the box's own: -x, then the +y face twice
    np.testing.assert_allclose(faces, [[-1, 0, 0], [0, 1, 0], [0, -1, 0]], atol=1e-12)
    expected = p[0] + np.asarray(contacts) + 0.03 * faces
    np.testing.assert_allclose(sol.tip[0], expected, atol=1e-12)


@pytest.mark.parametrize(("build", "says"), [
    (lambda h: replace(h, contacts=((-0.3, 0, 0), *h.contacts[1:]), object=Box((0.5, 0.5, 0.5), 0.05)),
     "off the surface of a box"),
    (lambda h: replace(h, contacts=((-0.25, 0.25, 0), *h.contacts[1:]), object=Box((0.5, 0.5, 0.5), 0.0)),
     "unrounded edge of the box"),
    (lambda h: replace(h, object=Sphere(0.25), normals=((0, 0, 1), *h.normals[1:])), "normals[0] disagrees"),
    (lambda h: replace(h, object=Cylinder(0.25, 0.5, 0.05)).with_pads(0.3), "smallest radius of curvature"),
    (lambda h: Box((0.5, 0.4, 0.3), 0.2), "rounding = 0.2 is outside the allowed range [0, 0.15]"),
    (lambda h: Cylinder(0.25, 0.5, 0.3), "rounding = 0.3 is outside the allowed range [0, 0.25]"),
    (lambda h: ConvexMesh(vertices=((0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0))), "degenerate"),
    (lambda h: ConvexMesh(vertices=((0, 0, 0), (1, 0, 0))), "at least 4"),
])  # fmt: skip
def test_bad_objects_are_one_line_errors(build, says):
    """Item 1's errors: a contact off the surface, on a sharp edge, a normal that disagrees, a
    pad larger than the surface's radius of curvature (a cylinder's rim of 0.05), a rounding larger
    than half a side, a degenerate mesh."""
    with pytest.raises(ParameterError) as exc:
        build(as_hand(hs.SYMMETRIC_HAND))
    assert says in str(exc.value) and "\n" not in str(exc.value)


def test_an_unreadable_mesh_and_an_unknown_shape_are_refused(tmp_path, capsys):
    bad = tmp_path / "bad.stl"
    bad.write_text("solid nothing\nendsolid\n")
    code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", "--object", f"mesh:file={bad}")
    assert code == 2 and "mesh" in err and len(err.strip().splitlines()) == 1, err
    code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", "--object", "torus:radius=1")
    assert code == 2 and "is not one of: sphere, ellipsoid, cylinder, capsule, box, mesh" in err
    code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", "--object", "can-66x101mm")
    assert code == 2 and "needs the hand's finger length" in err
    code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", "--object", "can-66x101mm", "--or", "0.5")
    assert code == 2 and "--object gives the object" in err


def test_hand_file_objects_by_contacts_points_and_angles(tmp_path, capsys):
    """A hand file's ``[object]`` gives a shape (sizes in mm through ``[units]``) and its contacts
    on it by points (projected, and the note says where they land), by angles and heights, or
    on the surface; the three ways to the same contacts give the same hand, and its dump reads
    back as the same hand."""
    from handsynth.hands.handfile import dump_hand, load_hand

    fingers = "".join(f'[[finger]]\ngamma = "{g}"\nradius = 0.75\nl = 0.5\nd = 0.5\n' for g in ("pi", "pi/3", "-pi/3"))
    head = 'name = "can"\n[units]\nfinger_length = 0.1\n' + fingers
    shape = '[object]\nshape = "cylinder"\nradius = "25mm"\nlength = "60mm"\nrounding = "2mm"\n'
    by_angles = tmp_path / "angles.toml"
    by_angles.write_text(head + shape + 'angles = ["pi", "pi/3", "-pi/3"]\nheights = [0.1, 0, 0]\n')
    a = load_hand(str(by_angles)).hand
    assert isinstance(a.object, Cylinder) and a.object.radius == pytest.approx(0.25)
    np.testing.assert_allclose(a.contacts[0], (-0.25, 0.0, 0.1), atol=1e-15)
    by_points = tmp_path / "points.toml"
    far = [[-0.4, 0.0, 0.1], [0.5 * math.cos(math.pi / 3), 0.5 * math.sin(math.pi / 3), 0.0],
           [0.3 * math.cos(math.pi / 3), -0.3 * math.sin(math.pi / 3), 0.0]]  # fmt: skip
    by_points.write_text(head + shape + f"points = {far}\n")
    hf = load_hand(str(by_points))
    np.testing.assert_allclose(hf.hand.contact_array, a.contact_array, atol=1e-12)
    assert "land at (-0.25, 0, 0.1)" in hf.notes[0]
    dumped = tmp_path / "dumped.toml"
    dumped.write_text(dump_hand(hf.hand, name="can"))
    back = load_hand(str(dumped)).hand
    assert back.object == a.object
    np.testing.assert_allclose(back.contact_array, a.contact_array, atol=1e-15)
    code, out, err = run_cli(capsys, "workspace", "--hand", str(by_angles), "--grid", "coarse", "--json")
    assert code == 0, err


def test_pads_on_a_shape_roll_on_the_command_line(capsys):
    """Pads on a non-spherical object: the static workspace takes them (c + r n), and ``manipulate``
    rolls them over the shape (issue 40 item 3; refused in one line before): the contacts move
    over the box's face, the path ends where it was asked to."""
    argv = ("--grid", "coarse", "--object", "box:sides=0.5/0.5/0.5,rounding=0.05", "--tip-radius", "0.03")
    code, out, err = run_cli(capsys, "workspace", *argv, "--json")
    assert code == 0, err
    code, out, err = run_cli(capsys, "manipulate", *argv, "--path", "t1=0.05,t2=-0.03@50", "--json")
    assert code == 0, err
    got = json.loads(out)
    assert got["steps"] == 50 and got["stop"] == "end of path"
    assert min(got["contacts_rolled_deg"]) > 0.01  # every contact moved over the object


def test_object_presets_in_physical_sizes(capsys):
    """The presets are sized in mm: the can on a 100 mm finger is a cylinder of radius 0.33 and
    length 1.01 finger lengths, rounded by 0.02; the mesh is the shipped hexagonal prism."""
    conv = lambda v, name: float(v.removesuffix("mm")) / 100 if isinstance(v, str) and v.endswith("mm") else (  # noqa: E731
        float(v.removesuffix("m")) * 10 if isinstance(v, str) and v.endswith("m") else float(v))  # fmt: skip
    can, _ = shape_from_spec("can-66x101mm", conv)
    assert (can.radius, can.length, can.rounding) == pytest.approx((0.33, 1.01, 0.02))
    pytest.importorskip("trimesh")
    prism, note = shape_from_spec("hex-prism-40x60mm", conv)
    assert note == "" and len(prism.vertices) == 12
    assert max(np.linalg.norm(np.asarray(prism.vertices)[:, :2], axis=1)) == pytest.approx(0.2)
    code, out, err = run_cli(capsys, "workspace", "--grid", "coarse", "--hand", "yale-model-o-paper-ranges",
                             "--object", "can-66x101mm", "--json")  # fmt: skip
    assert code == 0, err


def _shaped_hand(spec):
    h = as_hand(hs.SYMMETRIC_HAND)
    shape, _ = shape_from_spec(spec)
    contacts = [tuple(shape.ray((math.cos(a), math.sin(a), 0.0))) for a in (math.pi, math.pi / 3, -math.pi / 3)]
    return replace(h, contacts=tuple(contacts), normals=None, object=shape)


MUJOCO_SHAPES = ["box:sides=0.5/0.5/0.5,rounding=0.05", "ellipsoid:semi_axes=0.3/0.2/0.25",
                 "cylinder:radius=0.25,length=0.5", "mesh:file={data}/hex-prism-40x60mm.stl,scale=12.5"]  # fmt: skip


def _spec(spec):
    from importlib import resources

    return spec.replace("{data}", str(resources.files("handsynth").joinpath("data/objects")))


@pytest.mark.parametrize("spec", MUJOCO_SHAPES)
def test_mujocos_contact_normals_on_the_exported_shape_are_the_models(spec):
    """Checked by something that is not us (item 6): the MJCF export writes the object's own geom
    (MuJoCo's box, ellipsoid, cylinder, a mesh of the hull), and at 21 kinematic poses MuJoCo's
    collision finds all 63 contacts with normals within 0.05 deg of the shape's (measured: the box,
    cylinder and mesh 0.0000 deg; the ellipsoid 0.0065 deg, its geom the semi-axes less the tips'
    radius, which is not exactly the inner offset surface; 0.023 deg at MuJoCo's default convex
    tolerance). With radial normals (the sphere's
    formula) the box's side contacts would be 30 deg off."""
    pytest.importorskip("mujoco", reason="MuJoCo (the interop extra): make test installs it")
    pytest.importorskip("trimesh")
    from handsynth.interop.mujoco_check import contact_normal_error

    worst, found, placed = contact_normal_error(_shaped_hand(_spec(spec)), grid="coarse", poses=20)
    assert found == 3 * placed and placed >= 15
    assert worst < 0.05, worst


SLOW = pytest.mark.slow
"""The ellipsoid's (22 s; its holding is also in the next test) and the cylinder's run in make test-all."""


@pytest.mark.parametrize("spec", [MUJOCO_SHAPES[0], pytest.param(MUJOCO_SHAPES[1], marks=SLOW),
                                  pytest.param(MUJOCO_SHAPES[2], marks=SLOW)])  # fmt: skip
def test_mujoco_holds_grasps_of_shapes_above_kp_star_and_loses_them_below(spec):
    """Item 6's holding check on the point contact, per shape: 12 under-actuated poses of the
    symmetric hand holding a box, an ellipsoid or a cylinder, held 0.3 s in MuJoCo on the
    exported geom with rigid contacts and tips of 0.001 L: at least 11 lost at 0.8 kp* and 11
    held at 1.25 kp* (measured 12/12 and 12/12 on the box and the cylinder, 11/12 and 11/12 on
    the ellipsoid)."""
    pytest.importorskip("mujoco", reason="MuJoCo (the interop extra): make test installs it")
    from handsynth.interop.mujoco_check import check_holding

    check = check_holding(_shaped_hand(spec), hs.SYMMETRIC_PARAMS, grid="coarse", samples=12, seed=1, settle=0.3,
                          tip_radius=0.001, factors=(0.8, 1.25), contacts="rigid")  # fmt: skip
    groups = {g.name: g for g in check.groups}
    below, above = groups["servo 0.8 x kp*"], groups["servo 1.25 x kp*"]
    assert below.n == above.n == 12
    assert (~below.held).sum() >= 11 and above.held.sum() >= 11


def test_the_export_collides_an_ellipsoid_precisely_enough_to_check_holding():
    """Found by item 6's holding check: MuJoCo's general convex collider (an ellipsoid's, a mesh's)
    at its default tolerance (1e-6 m, 35 iterations) held 10 of 50 of Table 3's best's ellipsoid
    grasps at 0.8 kp*, with MuJoCo's kp* there 0.43-0.79 of the model's; at 1e-12 and 500, which
    the export now writes for those shapes, they are lost as predicted. 8 of those poses (paper
    grid, seed 1) must all be lost at 0.8 kp*, and 7 held at 1.25 kp* (this fails at the default
    tolerance)."""
    pytest.importorskip("mujoco", reason="MuJoCo (the interop extra): make test installs it")
    from handsynth.interop.mujoco_check import check_holding

    t3 = load_hand("paper-table3-best")
    h = as_hand(t3.hand)
    r = float(np.linalg.norm(h.contact_array[0]))
    shape = Ellipsoid((1.2 * r, 0.8 * r, r))
    contacts = [tuple(shape.ray((math.cos(a), math.sin(a), 0.0))) for a in (math.pi, t3.hand.beta, -t3.hand.beta)]
    shaped = replace(h, contacts=tuple(contacts), normals=None, object=shape)
    check = check_holding(shaped, t3.params(), grid="paper", samples=8, seed=1, settle=0.3, tip_radius=0.001,
                          factors=(0.8, 1.25), contacts="rigid")  # fmt: skip
    groups = {g.name: g for g in check.groups}
    below, above = groups["servo 0.8 x kp*"], groups["servo 1.25 x kp*"]
    assert below.n == 8 and below.held.sum() == 0 and above.held.sum() >= 7


def test_compare_holds_one_object_in_every_hand(capsys):
    """``compare --object`` puts one shape in every hand at its own contact angles (a preset in
    mm sized by each hand's finger length, here --finger-length for all): each row counts as
    ``workspace --object`` counts that hand, and the note names the shape."""
    argv = ("--grid", "coarse", "--object", "cube-50mm", "--finger-length", "0.1")
    code, out, err = run_cli(capsys, "compare", "paper-symmetric", "yale-model-o-paper-ranges", *argv, "--json")
    assert code == 0, err
    rows = {r["hand"]: r for r in json.loads(out)}
    for name in rows:
        code, text, err = run_cli(capsys, "workspace", "--hand", name, *argv, "--json")
        assert code == 0, err
        one = json.loads(text)
        assert (rows[name]["kinematic"], rows[name]["under_actuated"]) == (one["kinematic"], one["under_actuated"])
        assert "a box of sides 0.5" in rows[name]["note"]


@pytest.mark.parametrize("engine", ["fast", "numpy"])
def test_a_ball_of_another_size_is_the_papers_hand_with_that_object_size(capsys, engine):
    """``--object ball-65mm`` on the paper's hand is ``--or 0.65`` on 100 mm fingers, on both
    engines. (Before, the hand kept its shorthand of Or 0.5 with the contacts moved to the new
    ball: the engines counted the shorthand's hand, 1,340 / 605 poses instead of 667 / 352.)"""
    argv = ("workspace", "--grid", "coarse", "--pr", "1.479", "--l", "0.5099", "--tr", "0.8108", "--kr", "4",
            "--engine", engine, "--json")  # fmt: skip
    got = {}
    for extra in (("--or", "0.65"), ("--object", "ball-65mm", "--finger-length", "0.1")):
        code, out, err = run_cli(capsys, *argv, *extra)
        assert code == 0, err
        d = json.loads(out)
        got[extra[0]] = (d["kinematic"], d["fully_actuated"], d["under_actuated"])
    assert got["--or"] == got["--object"]
    base = hs.Hand.from_design(hs.SYMMETRIC_HAND)
    assert base.with_object(Sphere(0.325)).to_design().Or == 0.65
    assert replace(base, contacts=tuple(map(tuple, 1.3 * base.contact_array))).design is None


URDF_SPECS = [
    "box:sides=0.5/0.5/0.5,rounding=0.05",
    "cylinder:radius=0.25,length=0.6,rounding=0.02",
    "ellipsoid:semi_axes=0.3/0.25/0.2",
    "capsule:radius=0.2,length=0.8",
    "hex-prism-40x60mm",
]


@pytest.mark.parametrize("spec", URDF_SPECS)
def test_the_urdf_export_carries_the_object_and_its_import_reads_it_back(tmp_path, capsys, spec):
    """Issue 40 item 5: ``export --format urdf --object`` writes the object link as URDF's nearest
    geometry (a box, a cylinder, or a mesh file it writes beside: URDF has no ellipsoid or
    capsule) and the exact shape in ``<handsynth_object>``; ``workspace --urdf`` of that file
    counts as ``workspace --object`` does."""
    out = tmp_path / "hand.urdf"
    opts = ("--object", spec, "--finger-length", "0.08")
    code, _, err = run_cli(capsys, "export", "--format", "urdf", *opts, "--out", str(out))
    assert code == 0, err
    text = out.read_text()
    assert "<handsynth_object shape=" in text
    kind = spec.split(":")[0] if ":" in spec else "mesh"
    if kind in ("ellipsoid", "capsule", "mesh"):
        assert 'filename="hand.urdf.object.stl"' in text and (tmp_path / "hand.urdf.object.stl").stat().st_size > 0
    counts = []
    for argv in (("--grid", "coarse", *opts), ("--grid", "coarse", "--urdf", str(out))):
        code, got, err = run_cli(capsys, "workspace", *argv, "--json")
        assert code == 0, err
        d = json.loads(got)
        counts.append((d["kinematic"], d["under_actuated"]))
    assert counts[0] == counts[1]


def _exported_without_the_element(tmp_path, capsys, spec: str):
    """``export --format urdf --object SPEC`` (80 mm fingers), then the file without its
    ``<handsynth_object>``: what a URDF of another tool, with only the object link's geometry, is."""
    out = tmp_path / "hand.urdf"
    code, _, err = run_cli(capsys, "export", "--format", "urdf", "--object", spec, "--finger-length", "0.08", "--out",
                           str(out))  # fmt: skip
    assert code == 0, err
    plain = tmp_path / "plain.urdf"
    plain.write_text("\n".join(x for x in out.read_text().splitlines() if "handsynth_object" not in x))
    return plain


def test_a_urdf_object_link_without_the_element_is_read_from_its_geometry(tmp_path, capsys):
    """A URDF whose object link has a box but no ``<handsynth_object>``: the box is the object (a
    sharp one, as URDF's box is); a geometry moved off the link's frame is refused in one line."""
    plain = _exported_without_the_element(tmp_path, capsys, "box:sides=0.5/0.5/0.5,rounding=0.05")
    got = []
    for argv in (("--urdf", str(plain)), ("--object", "box:sides=0.5/0.5/0.5")):
        code, text, err = run_cli(capsys, "workspace", "--grid", "coarse", *argv, "--json")
        assert code == 0, err
        got.append(json.loads(text)["under_actuated"])
    assert got[0] == got[1]
    moved = tmp_path / "moved.urdf"
    t = plain.read_text()
    i = t.index('<link name="object">')
    j = t.index("<geometry>", t.index("<collision>", i))
    moved.write_text(t[:j] + '<origin xyz="0.01 0 0" rpy="0 0 0" />' + t[j:])
    code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", "--urdf", str(moved))
    assert code == 2 and "moved or turned from the link's frame" in err and len(err.strip().splitlines()) == 1


def test_a_urdf_object_mesh_without_the_element_is_its_hull(tmp_path, capsys):
    """The exported ellipsoid's mesh file read without ``<handsynth_object>``: its hull (an
    icosphere scaled to the semi-axes), whose vertices the contacts sit on, so it is refused in one
    line naming the vertex (the element, which the export writes, gives the exact ellipsoid)."""
    plain = _exported_without_the_element(tmp_path, capsys, "ellipsoid:semi_axes=0.3/0.25/0.2")
    code, _, err = run_cli(capsys, "workspace", "--grid", "coarse", "--urdf", str(plain))
    assert code == 2 and "unrounded vertex of the mesh's hull" in err and len(err.strip().splitlines()) == 1
