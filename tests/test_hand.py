"""General hands (issue 9, first part): the description, the paper's hand as a special case,
inverse kinematics for any joint-1 axis, Jacobians, mirror symmetry, statics on tilted normals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from handsynth import (
    HandDesign,
    ManipulationParams,
    ModelOptions,
    ParameterError,
    evaluate,
    get_grid,
    workspace,
)
from handsynth.hands.hand import AXIS_TYPES, Finger, Hand
from handsynth.model import jacobian as jac
from handsynth.model import statics
from handsynth.model.kinematics import contact_offsets, finger_bases, forward_kinematics, solve_fingers
from handsynth.report.paper import paper_cases


def _general(psi=(0.0, 0.0, 0.0), tilt=0.0, offset=(0.0, 0.0, 0.0)) -> Hand:
    """A hand unlike the paper's: a longer thumb, a non-circular palm, off-equator contacts,
    normals tilted by ``tilt`` from the radial direction, DH offsets ``offset``."""
    fingers = (
        Finger(gamma=math.pi, radius=0.7, l=0.55, d=0.6, psi=psi[0], offset=offset[0]),  # thumb: longer
        Finger(gamma=1.1, radius=0.6, l=0.5, d=0.5, psi=psi[1], offset=offset[1]),
        Finger(gamma=-1.0, radius=0.65, l=0.45, d=0.5, psi=psi[2], offset=offset[2]),
    )
    ro = 0.22
    eta = (math.pi, 1.0, -1.1)
    elev = (0.15, -0.1, 0.05)  # off the equator
    contacts = [ro * np.array([math.cos(e) * math.cos(z), math.sin(e) * math.cos(z), math.sin(z)])
                for e, z in zip(eta, elev, strict=True)]  # fmt: skip
    normals = []
    for c in contacts:
        n = c / np.linalg.norm(c)
        side = np.cross(n, [0.0, 0.0, 1.0])
        normals.append(math.cos(tilt) * n + math.sin(tilt) * side / np.linalg.norm(side))
    return Hand(fingers=fingers, contacts=contacts, normals=normals, name="general")


GENERAL = {
    "vertical": _general(),
    "abduction-thumb": _general(psi=("abduction", 0.0, 0.0)),
    "abduction-all": _general(psi=("abduction", "abduction", "abduction")),
    "psi-0.6": _general(psi=(0.6, 0.3, 1.2)),
    "tilted-normals": _general(psi=(0.0, 0.4, 0.0), tilt=0.25),
    "offsets": _general(psi=(0.0, 0.4, "abduction"), offset=(0.12, -0.2, 0.15)),  # the Barrett's knuckle (issue 22)
}


@pytest.mark.parametrize("case", paper_cases(), ids=lambda c: c.label)
def test_the_paper_hand_converts_without_loss(case):
    d = case.design
    h = Hand.from_design(d)
    assert h.to_design() == d
    assert np.array_equal(h.bases, finger_bases(d))  # to the last bit
    assert np.array_equal(h.contact_array, contact_offsets(d))
    assert all(f.psi == 0.0 and f.l + f.d == 1.0 for f in h.fingers)
    # rebuilt without the record of its shorthand, it is still recognized (to 1e-12)
    bare = Hand(fingers=h.fingers, contacts=h.contacts, normals=h.normals)
    again = bare.to_design()
    assert np.allclose([again.Pr, again.l, again.Or, again.alpha, again.beta], [d.Pr, d.l, d.Or, d.alpha, d.beta])


def test_a_general_hand_is_not_the_paper_family():
    with pytest.raises(ParameterError, match="not of the paper's family"):
        GENERAL["vertical"].to_design()


@pytest.mark.parametrize("name", list(GENERAL))
@pytest.mark.parametrize("mode", ["toward", "front", "any"])
def test_fast_equals_reference_on_general_hands(name, mode):
    """Both engines, pose by pose, with detail, on every general hand and branch rule."""
    from .test_fast_engine import PRODUCT_PARAMS, _assert_same

    grid = get_grid("coarse")
    opts = ModelOptions(theta1_mode=mode)
    fast = evaluate(GENERAL[name], PRODUCT_PARAMS, grid, opts, engine="fast", detail=True)
    ref = evaluate(GENERAL[name], PRODUCT_PARAMS, grid, opts, engine="numpy", detail=True)
    assert ref[0].kinematic > 0
    _assert_same(fast, ref)


@pytest.mark.parametrize(
    ("make", "needle"),
    [
        (lambda: Finger(gamma=0.0, radius=-0.1, l=0.5, d=0.5), "radius = -0.1 is outside"),
        (lambda: Finger(gamma=0.0, radius=0.5, l=0.0, d=0.5), "l = 0 is outside the allowed range [0.01, 10]"),
        (lambda: Finger(gamma=0.0, radius=0.5, l=0.5, d=0.5, psi=2.0), "psi = 2 is outside the allowed range"),
        (lambda: Finger(gamma=0.0, radius=0.5, l=0.5, d=0.5, psi="sideways"), "one of: vertical, abduction"),
        (lambda: Finger(gamma=0.0, radius=0.5, l=0.5, d=0.5, limits=(0, 1)), "is not a JointLimits"),
        (lambda: Hand(fingers=GENERAL["vertical"].fingers[:2], contacts=[[0, 0, 1]] * 3), "must be three Finger"),
        (lambda: Hand(fingers=GENERAL["vertical"].fingers, contacts=[[0.1, 0, 0]] * 3, normals=[[0, 0, 0]] * 3),
         "normals[0] = (0.0, 0.0, 0.0) has zero length"),
        (lambda: Hand(fingers=GENERAL["vertical"].fingers, contacts=[[0.1, 0]] * 3), "must be three numbers"),
        (lambda: Hand(fingers=GENERAL["vertical"].fingers, contacts=[[0.1, 0, float("nan")]] * 3), "must be finite"),
    ],
)  # fmt: skip
def test_bad_hands_name_the_field(make, needle):
    with pytest.raises(ParameterError) as err:
        make()
    assert needle in str(err.value)


def test_axis_frames_by_hand():
    """The frames of the module docstring, for the two named axes, built by hand."""
    f = Finger(gamma=math.pi, radius=0.75, l=0.5, d=0.5)  # base at -x, facing +x
    assert np.allclose(f.u, [1, 0, 0]) and np.allclose(f.k, [0, 0, 1]) and np.allclose(f.w0, [0, 1, 0])
    g = Finger(gamma=math.pi, radius=0.75, l=0.5, d=0.5, psi="abduction")
    assert g.psi == AXIS_TYPES["abduction"] and np.allclose(g.k, [1, 0, 0]) and np.allclose(g.v0, [0, 0, 1])
    # the abduction axis sways the finger sideways: theta1 = 90 deg lays the upright finger
    # along -y (R_x(90 deg) z = -y)
    b, c = forward_kinematics(Hand(fingers=(g, g, g), contacts=[[0.1, 0, 0]] * 3), 0, np.array([[math.pi / 2, 0, 0]]))
    assert np.allclose(c[0], [-0.75, -1.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("name", list(GENERAL))
@pytest.mark.parametrize("mode", ["toward", "front", "any"])
def test_ik_round_trip_every_axis(name, mode):
    """Forward kinematics of the solved angles hits the contact to 1e-12 on every finger
    that reaches, and the flexion axis is perpendicular to the joint-1 axis and to c - a."""
    hand = GENERAL[name]
    grid = get_grid("coarse")
    p, R = grid.poses(0, grid.n_poses)
    opts = ModelOptions(theta1_mode=mode, limits=hs_free())
    sol = solve_fingers(hand, opts, p, R)
    reached = 0
    for i in range(3):
        q = sol.q[:, i]
        ok = np.isfinite(q).all(axis=1)
        reached += ok.sum()
        b, c = forward_kinematics(hand, i, q[ok])
        assert np.allclose(c, sol.c[ok, i], atol=1e-12)
        assert np.allclose(b, sol.b[ok, i], atol=1e-12)
        w = sol.w[ok, i]
        assert np.allclose(w @ hand.fingers[i].k, 0.0, atol=1e-12)
        assert np.allclose(np.einsum("nk,nk->n", w, sol.c[ok, i] - hand.bases[i]), 0.0, atol=1e-12)
        assert (q[ok, 2] >= 0).all()
    assert reached > 1000


def hs_free():
    from handsynth import JointLimits

    return JointLimits(theta2=(-math.pi, math.pi), theta3=(0.0, math.pi))


@pytest.mark.parametrize("name", ["abduction-thumb", "psi-0.6", "offsets"])
def test_general_jacobians_against_finite_differences(name):
    hand = GENERAL[name]
    grid = get_grid("coarse")
    p, R = grid.poses(0, grid.n_poses)
    sol = solve_fingers(hand, ModelOptions(), p, R)
    kin = np.flatnonzero(sol.kinematic)[:80]
    assert len(kin) > 20
    q, b, c = sol.q[kin], sol.b[kin], sol.c[kin]
    Jf = jac.finger_jacobians(hand, q, b, c, sol.w[kin])
    assert np.allclose(Jf, jac.finger_jacobians(hand, q, b, c))  # w from theta1 alike
    H = 1e-6
    for i in range(3):
        for j in range(3):
            dq = np.zeros(3)
            dq[j] = H
            _, cp = forward_kinematics(hand, i, q[:, i] + dq)
            _, cm = forward_kinematics(hand, i, q[:, i] - dq)
            assert np.allclose((cp - cm) / (2 * H), Jf[:, i, :, j], atol=1e-7)


def test_abduction_front_keeps_the_finger_upright():
    hand = GENERAL["abduction-all"]
    grid = get_grid("coarse")
    p, R = grid.poses(0, grid.n_poses)
    sol = solve_fingers(hand, ModelOptions(theta1_mode="front"), p, R)
    q1 = sol.q[sol.kinematic][:, :, 0]
    assert len(q1) > 50 and (np.abs(q1) <= math.pi / 2 + 1e-12).all()


def _mirror(hand: Hand) -> Hand:
    """The hand mirrored in y -> -y, fingers 2 and 3 swapped."""
    M = np.array([1.0, -1.0, 1.0])
    f = hand.fingers
    fingers = tuple(Finger(gamma=-g.gamma, radius=g.radius, l=g.l, d=g.d, psi=g.psi) for g in (f[0], f[2], f[1]))
    order = (0, 2, 1)
    return Hand(fingers=fingers, contacts=[hand.contact_array[i] * M for i in order],
                normals=[hand.normal_array[i] * M for i in order])  # fmt: skip


def _mirror_map(grid):
    M = np.diag([1.0, -1.0, 1.0])
    key = {tuple(np.round(x, 9)): k for k, x in enumerate(grid.positions)}
    pos_m = np.array([key[tuple(np.round(M @ x, 9))] for x in grid.positions])
    keyR = {tuple(np.round(r, 9).ravel()): k for k, r in enumerate(grid.rotations)}
    rot_m = np.array([keyR[tuple(np.round(M @ r @ M, 9).ravel())] for r in grid.rotations])
    n_o = grid.n_orientations
    k = np.arange(grid.n_poses)
    return pos_m[k // n_o] * n_o + rot_m[k % n_o]


@pytest.mark.parametrize("name", ["vertical", "abduction-thumb", "tilted-normals"])
def test_mirrored_general_hand_gives_mirrored_workspaces(name):
    grid = get_grid("coarse")
    hand = GENERAL[name]
    a = workspace(hand, ManipulationParams(Kr=7, Tr=0.9), grid, engine="numpy", detail=False)
    b = workspace(_mirror(hand), ManipulationParams(Kr=7, Tr=0.9), grid, engine="numpy", detail=False)
    mirror = _mirror_map(grid)
    for kind in ("kinematic", "fully_actuated", "under_actuated"):
        m = a.mask(kind)
        assert np.array_equal(b.mask(kind)[mirror], m), kind
    assert a.under_actuated > 0


def test_the_paper_hand_built_by_hand_gives_the_shorthand_masks():
    """A Hand with the paper's geometry but no record of its shorthand takes the general
    normals R n~ instead of (c - p) / ro: the same poses, on the reference engine and
    against the fast engine."""
    grid = get_grid("coarse")
    for d in (HandDesign(Pr=1.5, l=0.5, Or=0.5), HandDesign(Pr=1.25, l=0.45, Or=0.4, alpha=1.2, beta=0.9)):
        h = Hand.from_design(d)
        bare = Hand(fingers=h.fingers, contacts=h.contacts, normals=h.normals)
        for opts in (ModelOptions(), ModelOptions(theta1_mode="any")):
            ref = evaluate(bare, [ManipulationParams()], grid, opts, engine="numpy", detail=False)[0]
            fast = evaluate(d, [ManipulationParams()], grid, opts, engine="fast", detail=False)[0]
            for kind in ("kinematic", "fully_actuated", "under_actuated"):
                assert np.array_equal(ref.mask(kind), fast.mask(kind)), kind


def _accepted(hand: Hand, params: ManipulationParams):
    """The under-actuated poses of ``hand`` on the coarse grid, solved again: (tau_a, sol, G, R)."""
    grid = get_grid("coarse")
    res = workspace(hand, params, grid, engine="numpy")
    assert res.under_actuated > 10
    idx = res.pose_indices("under_actuated")
    p, R = grid.positions[idx // grid.n_orientations], grid.rotations[idx % grid.n_orientations]
    sol = solve_fingers(hand, ModelOptions(), p, R)
    G = jac.finger_wrenches(jac.finger_jacobians(hand, sol.q, sol.b, sol.c, sol.w))
    return res.tau_a[res.under], sol, G, R


def _assert_balanced_in_cones(hand: Hand, f: np.ndarray, c: np.ndarray, R: np.ndarray, mu: float) -> None:
    """The object in equilibrium (no net force, no net moment about the palm origin) and each
    force inside its cone about the hand's own inward normal."""
    assert np.allclose(f.sum(axis=1), 0.0, atol=1e-9)
    assert np.allclose(np.cross(c, f).sum(axis=1), 0.0, atol=1e-9)
    n_in = -np.einsum("nxy,iy->nix", R, hand.normal_array)
    fn = np.einsum("nik,nik->ni", f, n_in)
    ft = np.linalg.norm(f - fn[..., None] * n_in, axis=-1)
    assert (fn > 0).all() and (ft <= mu * fn + 1e-12).all()


@pytest.mark.parametrize("name", ["tilted-normals", "abduction-all"])
def test_equilibrium_and_cones_on_every_accepted_pose_of_a_general_hand(name):
    hand = GENERAL[name]
    params = ManipulationParams(Kr=7.0, Tr=0.9)
    tau_a, sol, G, R = _accepted(hand, params)
    tau = statics.joint_torques(tau_a, sol.q, params, ModelOptions())
    _assert_balanced_in_cones(hand, statics.fingertip_forces(G, tau), sol.c, R, params.mu)


def test_joint_axes_figure_draws_both_axes():
    from handsynth.report.figures import joint_axes_figure

    fig = joint_axes_figure()
    axes = fig.get_axes()
    assert [a.get_title().split(" axis")[0] for a in axes] == ["vertical", "abduction"]
    for a in axes:
        assert len(a.collections) >= 5  # the five arrows
        assert len(a.lines) == 2  # the finger at zero and at theta


def test_contacts_no_pose_can_touch_are_refused():
    f = GENERAL["vertical"].fingers
    # fingers 2 and 3: bases 1.085 apart (by hand: radii 0.6 and 0.65 at 1.1 and -1.0 rad),
    # lengths 1.0 and 0.95: their tips are at most 3.035 apart
    with pytest.raises(ParameterError, match=r"contacts\[1\] and contacts\[2\] are 4 apart, but fingers 2 and 3 "
                       r"can bring their tips at most 3.035 apart"):  # fmt: skip
        Hand(fingers=f, contacts=[[-0.1, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, -2.0, 0.0]])
    Hand(fingers=f, contacts=[[-0.1, 0.0, 0.0], [0.0, 1.5, 0.0], [0.0, -1.5, 0.0]])  # 3.0 apart: allowed


def _scaled(hand: Hand) -> Hand:
    """The hand with its own springs and pulleys per finger."""
    scales = ((2.0, 0.5, 1.2), (1.0, 1.0, 1.0), (0.7, 1.5, 0.8))
    pairs = zip(hand.fingers, scales, strict=True)
    fingers = tuple(replace_finger(f, k2_scale=a, kr_scale=b, tr_scale=c) for f, (a, b, c) in pairs)
    return Hand(fingers=fingers, contacts=hand.contacts, normals=hand.normals, name="scaled")


def replace_finger(f: Finger, **kw) -> Finger:
    from dataclasses import replace

    return replace(f, **kw)


def test_per_finger_springs_and_pulleys_change_the_workspace_alike_in_both_engines():
    from .test_fast_engine import PRODUCT_PARAMS, _assert_same

    grid = get_grid("coarse")
    base, scaled = GENERAL["abduction-thumb"], _scaled(GENERAL["abduction-thumb"])
    a = evaluate(base, PRODUCT_PARAMS, grid, engine="numpy", detail=False)
    b = evaluate(scaled, PRODUCT_PARAMS, grid, engine="numpy", detail=False)
    assert any(x.under_actuated != y.under_actuated for x, y in zip(a, b, strict=True))  # they matter
    assert all(x.kinematic == y.kinematic for x, y in zip(a, b, strict=True))  # kinematics untouched
    fast = evaluate(scaled, PRODUCT_PARAMS, grid, engine="fast", detail=True)
    ref = evaluate(scaled, PRODUCT_PARAMS, grid, engine="numpy", detail=True)
    _assert_same(fast, ref)


def test_equilibrium_with_per_finger_springs_and_pulleys_by_hand():
    """eq. (8) per finger, written out here: tau_i2 = aτ_i2 - k2 s_i th2, tau_i3 = Tr t_i aτ_i2
    - k2 Kr s_i r_i th3; the object in equilibrium and every force in its cone."""
    hand = _scaled(GENERAL["tilted-normals"])
    params = ManipulationParams(Kr=7.0, Tr=0.9, k2=0.8)
    tau_a, sol, G, R = _accepted(hand, params)
    ta = tau_a.reshape(-1, 3, 2)
    tau = np.empty_like(sol.q)
    for i, f in enumerate(hand.fingers):
        tau[:, i, 0] = ta[:, i, 0]
        tau[:, i, 1] = ta[:, i, 1] - params.k2 * f.k2_scale * sol.q[:, i, 1]
        tau[:, i, 2] = params.Tr * f.tr_scale * ta[:, i, 1] - params.k2 * params.Kr * f.k2_scale * f.kr_scale * sol.q[
            :, i, 2]  # fmt: skip
    _assert_balanced_in_cones(hand, np.einsum("nikj,nij->nik", G, tau), sol.c, R, params.mu)
    assert (ta[:, :, 1] > 0).all()


def _sixfold_grid():
    """A grid closed under a turn of 60 deg about the palm normal: rings of six positions,
    the tilt directions of PoseGrid (6 r azimuths a ring), and six spins round the circle."""
    from functools import cached_property

    from handsynth.grid import PoseGrid

    class Sixfold(PoseGrid):
        @cached_property
        def positions(self) -> np.ndarray:
            pts = [[0.0, 0.0]]
            for k in range(1, 4):
                ang = 2 * math.pi * np.arange(6) / 6
                pts += list(0.15 * k * np.stack([np.cos(ang), np.sin(ang)], axis=-1))
            layer = np.array(pts)
            zs = np.arange(0.2, 0.81, 0.1)
            out = np.empty((len(zs) * len(layer), 3))
            out[:, :2] = np.tile(layer, (len(zs), 1))
            out[:, 2] = np.repeat(zs, len(layer))
            return out

        @cached_property
        def spins(self) -> np.ndarray:
            return 2 * math.pi * np.arange(6) / 6

        @property
        def n_positions(self) -> int:
            return len(self.positions)

        @property
        def n_orientations(self) -> int:
            return len(self.directions[0]) * 6

    return Sixfold("sixfold", step=0.1, n_tilt=2, n_spin=1)


@pytest.mark.parametrize("name", ["abduction-thumb", "psi-0.6", "tilted-normals"])
def test_a_hand_turned_about_the_palm_normal_keeps_its_counts(name):
    """Turning the hand by 60 deg about z maps pose (p, R) to (Rz p, Rz R): on a grid closed
    under that turn the counts are the same, for any axes and normals."""
    grid = _sixfold_grid()
    assert len(grid.rotations) == grid.n_orientations
    hand = GENERAL[name]
    turn = math.pi / 3
    turned = Hand(
        fingers=tuple(replace_finger(f, gamma=f.gamma + turn) for f in hand.fingers),
        contacts=hand.contacts,
        normals=hand.normals,
    )
    a = workspace(hand, ManipulationParams(Kr=7, Tr=0.9), grid, engine="numpy", detail=False)
    b = workspace(turned, ManipulationParams(Kr=7, Tr=0.9), grid, engine="numpy", detail=False)
    assert a.under_actuated > 0
    assert a.counts() == b.counts()
    fast = workspace(turned, ManipulationParams(Kr=7, Tr=0.9), grid, engine="fast", detail=False)
    assert fast.counts() == b.counts()


def test_a_dh_offset_moves_joint_2_along_the_common_normal():
    """By hand: a vertical finger at gamma = 0 (base (0.5, 0, 0), u = -x) with offset 0.2 has joint 2
    at (0.3, 0, 0) at theta1 = 0 (toward the palm centre) and at (0.5, 0.2, 0) at theta1 = pi/2
    (v turns with the finger); upright, the tip is 1 above joint 2."""
    from handsynth.model.kinematics import finger_axes, joint2_origin

    f = Finger(gamma=0.0, radius=0.5, l=0.5, d=0.5, offset=0.2)
    h = Hand(fingers=(f, Finger(gamma=2.0, radius=0.5, l=0.5, d=0.5), Finger(gamma=-2.0, radius=0.5, l=0.5, d=0.5)),
             contacts=[[0.1, 0, 0], [-0.05, 0.08, 0], [-0.05, -0.08, 0]])  # fmt: skip
    for th1, o2 in ((0.0, [0.3, 0.0, 0.0]), (math.pi / 2, [0.5, -0.2, 0.0])):
        e_u, e_z, _ = finger_axes(h, 0, np.array([th1]))
        np.testing.assert_allclose(joint2_origin(h, 0, e_u, e_z)[0], o2, atol=1e-15)
        b, c = forward_kinematics(h, 0, np.array([[th1, 0.0, 0.0]]))
        np.testing.assert_allclose(c[0], np.array(o2) + [0, 0, 1.0], atol=1e-15)
    # and the inverse kinematics sees the target from joint 2: the contact at (0.3, 0, 0.9),
    # straight above it at 0.9, takes theta1 = 0, theta3 = acos((0.81 - 0.5) / 0.5), theta2 = -theta3 / 2
    sol = solve_fingers(h, ModelOptions(limits=hs_free()), np.array([[0.2, 0.0, 0.9]]), np.eye(3)[None])
    t3 = math.acos(0.62)
    np.testing.assert_allclose(sol.q[0, 0], [0.0, -t3 / 2, t3], atol=1e-12)
    with pytest.raises(ParameterError, match="offset = 3 is outside the allowed range"):
        Finger(gamma=0.0, radius=0.5, l=0.5, d=0.5, offset=3.0)
