"""Pads rolling on any convex object (issue 40 items 3-4; docs/model.md R1-R4): the contacts roll
without slipping over an ellipsoid, a box and a cylinder; the shape route is second order and
its limit on a ball is the sphere's; the closed-form holding terms are the limit of the
differences along the rolling motion; a sharp edge stops a path by name; both engines agree;
and MuJoCo's object follows the shape's rolling path where the sphere's misses."""

from __future__ import annotations

import math

import numpy as np
import pytest

import handsynth as hs
from handsynth import manipulate as mp
from handsynth.hands.hand import Hand
from handsynth.hands.objects import Box, Cylinder, Ellipsoid
from handsynth.manipulate.system import _log
from handsynth.model.rolling import rolling_surface

from .conftest import run_cli
from .test_rolling import slip

COARSE = hs.get_grid("coarse")
PARAMS = hs.ManipulationParams(Kr=7.0, Tr=0.9)
PATH = "t1=0.05,t2=-0.03@100"
BASE = Hand.from_design(hs.SYMMETRIC_HAND)  # its contacts on the equator of a ball of radius 0.25
SHAPES = {
    "flat ellipsoid": Ellipsoid((0.25, 0.25, 0.15)),
    "rounded box": Box((0.5, 0.5, 0.5), 0.03),
    "cylinder": Cylinder(0.25, 0.5, 0.0),
}


@pytest.fixture(scope="module")
def start():
    """The padded ball's central grasp: on the equator the shapes have the ball's contacts and
    normals, so it is an equilibrium of each of them too (the issue's MuJoCo table's start)."""
    return mp.start_grasp(BASE.with_pads(0.05), params=PARAMS, grid=COARSE)


def _on(shape, r: float = 0.05) -> Hand:
    return BASE.with_object(shape).with_pads(r)


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_pads_roll_without_slipping_on_a_shape(start, name):
    """Along the path the pad's material point at the contact moves with the object's material
    point there: over each step the two displacements agree to first order (the test of M7 on the
    ball, here with the shape's contacts, R1-R2), while the contacts move over the object. The
    ball's rate ``rho r / (rho + r)`` on these shapes slips (checked: the ratio is then 0.1-0.3)."""
    h = _on(SHAPES[name])
    tr = mp.follow(h, start, PATH, params=PARAMS)
    assert tr.completed, (tr.stop, tr.stop_detail)
    assert (np.linalg.norm(tr.contacts[-1] - tr.contacts[0], axis=1) > 5e-4).all()  # they rolled
    surface = rolling_surface(h)

    def hand_at(k: int) -> Hand:
        ct, nt = surface.surface(tr.contacts[k])
        assert np.abs(np.einsum("ij,ij->i", ct - surface.project(ct), nt)).max() < 1e-12  # on the surface
        return h.__class__(fingers=h.fingers, contacts=tuple(map(tuple, ct)), object=h.object, name=h.name)

    worst = slip(tr, hand_at)
    assert worst < 0.02, worst


def test_the_shape_route_is_second_order_and_on_a_ball_its_limit_is_the_spheres(start):
    """An ellipsoid of three equal semi-axes is the ball, taken through the shape's route
    (closest point, curvature tensor, the midpoint rule of R2) instead of the sphere's closed form:
    its path does not move with the step (20 against 160 steps: 2e-8 L, second order), and it is
    the limit of the sphere's, whose closed form takes the contact's normal at the step's start
    (first order: its end moves 3.1e-6 L at 20 steps, 1.9e-7 at 320, halving with the step)."""
    ball = Ellipsoid((0.25, 0.25, 0.25))
    shape = {n: mp.follow(_on(ball), start, f"t1=0.05,t2=-0.03@{n}", params=PARAMS).p[-1] for n in (20, 160)}
    sphere = {n: mp.follow(BASE.with_pads(0.05), start, f"t1=0.05,t2=-0.03@{n}", params=PARAMS).p[-1]
              for n in (20, 320)}  # fmt: skip
    assert np.abs(shape[20] - shape[160]).max() < 1e-7
    assert np.abs(sphere[320] - shape[160]).max() < 4e-7
    assert np.abs(sphere[20] - shape[160]).max() > 1e-6  # the closed form's first-order error


def test_both_engines_follow_the_same_rolling_path_on_a_box(start):
    """The fast engine's held test (M9a in closed form with the shape's term, R4) and the NumPy
    engine's (M9 by differences along the rolling motion) on a rounded box: the same steps and
    contacts, their smallest eigenvalues to 1e-6 relative."""
    h = _on(SHAPES["rounded box"])
    fast = mp.follow(h, start, PATH, params=PARAMS, engine="fast")
    ref = mp.follow(h, start, PATH, params=PARAMS, engine="numpy")
    assert fast.steps == ref.steps == 100
    assert np.abs(fast.p - ref.p).max() < 1e-9 and np.abs(fast.contacts - ref.contacts).max() < 1e-8
    np.testing.assert_allclose(fast.min_eigenvalue, ref.min_eigenvalue, rtol=1e-6)


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_the_closed_form_holding_terms_on_a_shape_are_the_differences_limit(name):
    """R4 (the kernel's ``w_o x r + T ((w_f - w_o) x n)`` with ``T = R (S + I/r)^-1 R^T``) against
    the NumPy reference's central differences along the rolling motion (each neighbour's contacts
    moved by R1's rate and put back on the surface): the differences' error falls as h^2 (by 100
    for a tenth of the step, within 10 %), so the closed form is their limit. With the ball's
    ``rho`` and ``coef`` in place of the shape's term the kernel misses by far more than that."""
    from handsynth.engines.fast_stability import rolling_terms_fast
    from handsynth.model.rolling import SLACK, rolling_hessian
    from handsynth.model.statics import pose_statics

    h = _on(SHAPES[name])
    res = hs.workspace(h, hs.SYMMETRIC_PARAMS, COARSE)
    idx = res.kinematics.pose_index[res.under][::6][:30]
    p, R = COARSE.positions[idx // COARSE.n_orientations], COARSE.rotations[idx % COARSE.n_orientations]
    unit, opts = hs.ManipulationParams(Kr=7.0, Tr=0.9, k2=1.0), hs.ModelOptions().widened(SLACK)
    st = pose_statics(h, unit, opts, p, R)
    fast = rolling_terms_fast(h, unit, opts, p, R)
    assert fast["ok"].all() and len(p) >= 20
    err = {}
    for step in (1e-4, 1e-5):
        fd = rolling_hessian(h, unit, opts, p, R, st["tau_a"], h=step, forces=True)
        for key in ("K", "dlam"):
            err[key, step] = np.abs(fd[key] - fast[key]).max(axis=(1, 2) if key == "K" else (1, 2, 3))
    for key in ("K", "dlam"):
        ratio = err[key, 1e-4] / err[key, 1e-5]
        big = err[key, 1e-4] > 1e-7  # where the differences' error is above their rounding
        assert big.sum() >= 10 and np.all(np.abs(ratio[big] / 100 - 1) < 0.1), (key, ratio[big])


@pytest.mark.parametrize("engine", ["fast", "numpy"])
def test_a_sharp_edge_stops_the_path_by_name(engine):
    """R3: a pad rolling over a sharp box's face reaches its edge, where the surface has no normal
    to roll over: the path stops there ("edge", naming it) on both engines (the reference's hand,
    rebuilt at each guess, refused the edge with a traceback before). The plate's side faces are
    0.1 L tall, the pads' contacts start at their middle."""
    base = BASE.with_object(Box((0.5, 0.5, 0.1), 0.0)).with_pads(0.1)
    g = mp.start_grasp(base, params=PARAMS, grid=COARSE)
    tr = mp.follow(base, g, "t1=0.3,t2=-0.3@200", params=PARAMS, engine=engine)
    assert tr.stop == "edge" and "unrounded edge of the box" in tr.stop_detail, (tr.stop, tr.stop_detail)
    assert 0 < tr.steps < 200
    heights = np.abs(tr.contacts[-1, :, 2])
    assert heights.max() > 0.049  # the last contact held is at the edge (z = 0.05), within a step


def test_workspace_stability_with_pads_on_a_shape_runs_on_both_engines(capsys):
    """``--stability`` with pads on a box (refused before issue 40 item 4): both engines give the
    same counts held at each servo stiffness and the same median ``kp*``."""
    argv = ("workspace", "--grid", "coarse", "--object", "box:sides=0.5/0.5/0.5,rounding=0.05", "--tip-radius",
            "0.03", "--stability", "--json")  # fmt: skip
    import json

    got = {}
    for engine in ("fast", "numpy"):
        code, out, err = run_cli(capsys, *argv, "--engine", engine)
        assert code == 0, err
        got[engine] = json.loads(out)["stability"]
    for key in ("equilibria", "stable", "held_curve"):
        assert got["fast"][key] == got["numpy"][key], key
    assert got["fast"]["held_curve"]["held"][4] > 0  # held at kp 100
    assert got["fast"]["kp_star_median"] == pytest.approx(got["numpy"]["kp_star_median"], rel=1e-6)


@pytest.mark.parametrize("name", ["flat ellipsoid", "cylinder"])
def test_mujocos_object_follows_the_shapes_rolling_path_where_the_spheres_misses(start, name):
    """MuJoCo replays the shape's rolling path on the exported MJCF (the object's own geom, the same
    pads; 0.12 s a step, the issue's slow replay): within max(1 deg, 10 % of the turn) and 0.5 % L,
    where the sphere model's path, replayed on the same shape, misses by 10 times more
    (2026-12-25: 0.014 / 0.001 deg against 0.54 / 0.40 deg)."""
    pytest.importorskip("mujoco", reason="the interop extra is not installed (make test installs it)")
    from handsynth.hands.actuation import INDEPENDENT
    from handsynth.interop.mujoco_replay import replay_path

    h = _on(SHAPES[name])
    tr = mp.follow(h, start, PATH, params=PARAMS)
    ball = mp.follow(BASE.with_pads(0.05), start, PATH, params=PARAMS)
    args = (PARAMS, hs.ModelOptions(), 100.0, INDEPENDENT)
    got = replay_path(h, tr, *args, path=PATH, seconds_per_step=0.12)
    miss = replay_path(h, ball, *args, path=PATH, seconds_per_step=0.12)
    turn = float(np.linalg.norm(_log(tr.R[-1] @ tr.R[0].T)))
    assert got.max_angle_error <= max(math.radians(1.0), 0.1 * turn), math.degrees(got.max_angle_error)
    assert got.max_pos_error <= 0.005
    assert miss.max_angle_error > 10 * got.max_angle_error, (math.degrees(miss.max_angle_error),
                                                             math.degrees(got.max_angle_error))  # fmt: skip


def test_the_manipulation_guides_turns_on_shapes_are_the_command_lines(capsys):
    """docs/manipulation.md's table of turns with pads on each shape, against ``manipulate``."""
    import json
    import pathlib
    import re

    text = (pathlib.Path(__file__).parents[1] / "docs" / "manipulation.md").read_text()
    rows = re.findall(r"^\| `([a-z]+:[^`]+)` \| ([0-9.]+)°", text, flags=re.M)
    assert len(rows) == 4
    for spec, turn in rows:
        code, out, err = run_cli(capsys, "manipulate", "--grid", "coarse", "--tip-radius", "0.05", "--object", spec,
                                 "--path", "t1=0.05,t2=-0.03@100", "--json")  # fmt: skip
        assert code == 0, err
        got = json.loads(out)
        assert got["steps"] == 100 and f"{got['turn_deg']:.2f}" == turn, (spec, got["turn_deg"], turn)


def test_mujoco_holds_padded_grasps_of_a_shape_above_its_rolling_kp_star_only():
    """Item 6's holding check with pads on an ellipsoid (0.3 x 0.2 x 0.25, pads of 0.05 L): servos
    of 1.25 kp* (kp* of the rolling model on the shape, R4) hold in MuJoCo, 0.8 kp* do not, on 8
    poses of the paper grid (benchmarks/README.md: 92-100 % of 50 poses a shape and hand). With
    the contacts held still on the shape (no rolling rate) the test fails; the ball's curvature in
    place of the ellipsoid's moves kp* less than this band resolves (checked: it passes), which
    the closed-form and no-slip tests above do catch."""
    pytest.importorskip("mujoco", reason="the interop extra is not installed (make test installs it)")
    from handsynth.interop.mujoco_check import check_holding

    h = BASE.with_object(Ellipsoid((0.3, 0.2, 0.25))).with_pads(0.05)
    check = check_holding(h, hs.SYMMETRIC_PARAMS, grid="paper", samples=8, seed=1, factors=(0.8, 1.25))
    g = {x.name: x for x in check.groups}
    assert (~g["servo 0.8 x kp*"].held).sum() >= 7 and g["servo 1.25 x kp*"].held.sum() >= 7


def _hex_prism(rounding: float):
    from importlib import resources

    from handsynth.hands.objects import shape_from_spec

    data = resources.files("handsynth").joinpath("data/objects")
    return shape_from_spec(f"mesh:file={data}/hex-prism-40x60mm.stl,scale=12.5,rounding={rounding}")[0]


@pytest.mark.parametrize("shape", [Ellipsoid((0.3, 0.2, 0.25)), Box((0.5, 0.4, 0.3), 0.05), Cylinder(0.25, 0.6, 0.05),
                                   Cylinder(0.2, 0.8, 0.2), _hex_prism(0.02)], ids=lambda s: s.kind)  # fmt: skip
def test_the_compiled_twin_of_a_shape_is_its_reference(shape):
    """engines.object_kernels against hands.objects (the Python reference, no ``kernels``) at
    40 random points: surface points and normals (O1), R1's moves and rates, and R2's roll, to
    1e-13. The twin is what the fast engine's rolling paths and holding terms use; the NumPy
    engine asks the reference (their paths agree: the engines' test above)."""
    from handsynth.engines._numba_cache import object_kernels
    from handsynth.hands.objects import ShapeContacts

    rng = np.random.default_rng(3)
    twin, ref = ShapeContacts(shape, object_kernels()), ShapeContacts(shape)
    assert twin._twin is not None and ref._twin is None
    X = 0.3 * rng.normal(size=(40, 3, 3))
    pa, na = twin.surface(X)
    pb, nb = ref.surface(X)
    np.testing.assert_allclose(pa, pb, atol=1e-15)
    np.testing.assert_allclose(na, nb, atol=1e-14)
    radii = np.array([0.05, 0.0, 0.03])
    np.testing.assert_allclose(twin.moves(pb, radii), ref.moves(pb, radii), atol=1e-13)
    W = rng.normal(size=(40, 6, 3, 3))
    W -= np.einsum("kjix,kix->kji", W, nb)[..., None] * nb[:, None]  # tangent, as R1's are
    np.testing.assert_allclose(twin.rates(pb, W, radii), ref.rates(pb, W, radii), atol=1e-13)
    for k in range(40):
        turns = [tuple(1e-2 * rng.normal(size=3)), None, tuple(1e-2 * rng.normal(size=3))]
        R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        np.testing.assert_allclose(twin.roll(pb[k], turns, R, [0.05, 0.0, 0.03]),
                                   ref.roll(pb[k], turns, R, [0.05, 0.0, 0.03]), atol=1e-13)  # fmt: skip
