"""Rolling pads in motion (issue 29, item 3; docs/model.md M7-M8): the contacts roll without
slipping, a closed command loop turns the object, both engines agree, and MuJoCo's pads do what
the model says where the point contact misses."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import handsynth as hs
from handsynth import manipulate as mp
from handsynth.hands.hand import Hand
from handsynth.manipulate.system import _log
from handsynth.model import jacobian as jac
from handsynth.model.kinematics import solve_fingers

from .conftest import run_cli

COARSE = hs.get_grid("coarse")
PATH = "t1=0.05,t2=-0.03@100"


def _padded_as_replayed(r: float) -> Hand:
    """The symmetric hand with pads ``r`` on an object ``r`` smaller: the geometry of MuJoCo's
    replay of the point-contact hand with tip spheres of radius ``r`` (same joint angles)."""
    h = Hand.from_design(dataclasses.replace(hs.SYMMETRIC_HAND, Or=0.5 - 2 * r)).with_pads(r)
    if r >= 1e-3:  # the library's own construction of it (interop.mujoco_replay.padded_like) agrees
        from handsynth.interop.mujoco_replay import padded_like

        assert padded_like(Hand.from_design(hs.SYMMETRIC_HAND), r).close_to(h, 1e-12)
    return h


@pytest.fixture(scope="module")
def point_path():
    point = Hand.from_design(hs.SYMMETRIC_HAND)
    grasp = mp.start_grasp(point, grid=COARSE)
    return point, grasp, mp.follow(point, grasp, PATH)


def _rolling(r: float, grasp, path: str = PATH, engine: str = "fast"):
    h = _padded_as_replayed(r)
    start = mp.start_grasp(h, list(grasp.p) + list(_log(grasp.R)), grid=COARSE, engine=engine)
    return h, mp.follow(h, start, path, engine=engine)


def test_tiny_pads_follow_the_point_contacts_path(point_path):
    """r -> 0: the rolling path tends to the point contact's (and r = 0 is the point contact's
    own loop: the hand has no pads, its contacts do not move)."""
    _, grasp, ref = point_path
    assert ref.contacts is None
    _, tr = _rolling(1e-6, grasp)
    assert tr.completed and tr.steps == ref.steps
    assert np.abs(tr.p - ref.p).max() < 1e-7
    assert np.abs(tr.contacts - tr.contacts[0]).max() < 1e-5  # they hardly roll


def test_the_pads_roll_without_slipping(point_path):
    """Along the path the pad's material point at the contact moves with the object's material
    point there (M7): over each step the two displacements agree to second order in the step,
    while the contact itself moves on the object (it rolls)."""
    _, grasp, _ = point_path
    h, tr = _rolling(0.05, grasp)
    assert tr.completed
    moved = np.linalg.norm(tr.contacts[-1] - tr.contacts[0], axis=1)
    assert (moved > 1e-3).all()  # every contact rolled along the object
    worst = slip(tr, lambda k: dataclasses.replace(h, contacts=tuple(map(tuple, 0.2 * tr.contacts[k])),
                                                   normals=tuple(map(tuple, tr.contacts[k]))))  # fmt: skip
    assert worst < 0.02, worst  # first-order displacements agree; the rest is the step's square


def slip(tr, hand_at, every: int = 10) -> float:
    """The largest mismatch, over every ``every``-th step of the rolling path ``tr``, between the
    object's and the pad's material points at each contact over the step, relative to the
    object's (``hand_at(k)``: the hand with step ``k``'s contacts): 0 for rolling without
    slipping, to first order in the step."""
    worst = 0.0
    for k in range(0, tr.steps, every):
        hk = hand_at(k)
        sol = solve_fingers(hk, hs.ModelOptions(), tr.p[k : k + 1], tr.R[k : k + 1])
        Jf = jac.finger_jacobians(hk, sol.q, sol.b, sol.c, sol.w)[0]
        dq = tr.q[k + 1] - tr.q[k]
        w = _log(tr.R[k + 1] @ tr.R[k].T)
        for i in range(3):
            c = sol.c[0, i]
            obj = (tr.p[k + 1] - tr.p[k]) + np.cross(w, c - tr.p[k])  # the object's point at c
            pad = Jf[i] @ dq[i]  # the pad's point at c
            worst = max(worst, float(np.linalg.norm(obj - pad) / np.linalg.norm(obj)))
    return worst


@pytest.mark.parametrize("side", [0.04])
def test_a_closed_command_loop_turns_the_object_as_the_theory_says(side):
    """Rolling is non-holonomic: a closed loop of commands (t1 up, t2 up, t1 down, t2 down) need
    not bring the object back. The point contact's loop closes (its poses are a function of the
    commands). With pads the net turn is second order in the loop (a Lie bracket of the two
    command directions): halving the loop's side quarters it, and a finer step does not change
    it."""
    point = Hand.from_design(hs.SYMMETRIC_HAND)
    turns = {}
    for r in (0.0, 0.05):
        h = point.with_pads(r)
        grasp = mp.start_grasp(h, grid=COARSE)
        for a, per in ((side, 0.001), (side / 2, 0.001), (side, 0.0005)):
            n = int(round(a / per))
            tr = mp.follow(h, grasp, f"t1=+{a}@{n};t2=+{a}@{n};t1=-{a}@{n};t2=-{a}@{n}")
            assert tr.completed, tr.stop
            turns[r, a, per] = float(np.linalg.norm(_log(tr.R[-1] @ tr.R[0].T)))
            if r == 0.0:
                assert np.linalg.norm(tr.p[-1] - tr.p[0]) < 1e-12
    assert turns[0.0, side, 0.001] < 1e-12
    big, small, fine = turns[0.05, side, 0.001], turns[0.05, side / 2, 0.001], turns[0.05, side, 0.0005]
    assert big > math.radians(0.05)  # 0.116 deg on 2026-12-20
    assert big / small == pytest.approx(4.0, rel=0.02)
    assert fine == pytest.approx(big, rel=0.01)


def test_both_engines_follow_the_same_rolling_path(point_path):
    """The same steps, and the same held test at each: the fast engine's M9a in closed form, the
    NumPy engine's M9 by differences (their smallest eigenvalues to 1e-6 relative)."""
    _, grasp, _ = point_path
    _, fast = _rolling(0.05, grasp, engine="fast")
    _, ref = _rolling(0.05, grasp, engine="numpy")
    assert fast.steps == ref.steps == 100
    assert np.abs(fast.p - ref.p).max() < 1e-9 and np.abs(fast.contacts - ref.contacts).max() < 1e-8
    np.testing.assert_allclose(fast.min_eigenvalue, ref.min_eigenvalue, rtol=1e-6)


@pytest.mark.parametrize("r", [0.02, 0.05, 0.08])
def test_mujocos_pads_turn_the_object_as_the_rolling_model_says(point_path, r):
    """MuJoCo replays the same commands (position servos, quasi-static: 4 ms a step; 12 ms changes
    the errors by under 0.03 deg). Its object follows the rolling path within max(1 deg, 10 % of
    the turn) and 0.5 % L, where the point contact's path misses its rotation by more
    (2026-12-20: 0.04 deg against 1.27 / 3.66 / 6.90 deg at r = 0.02 / 0.05 / 0.08)."""
    pytest.importorskip("mujoco", reason="the interop extra is not installed (make test installs it)")
    from handsynth.hands.actuation import INDEPENDENT
    from handsynth.interop.mujoco_replay import replay_path

    point, grasp, ref = point_path
    h, tr = _rolling(r, grasp)
    rolling = replay_path(h, tr, hs.SYMMETRIC_PARAMS, hs.ModelOptions(), 100.0, INDEPENDENT, path=PATH)
    fixed = replay_path(point, ref, hs.SYMMETRIC_PARAMS, hs.ModelOptions(), 100.0, INDEPENDENT, path=PATH,
                        tip_radius=r)  # fmt: skip
    turn = float(np.linalg.norm(_log(tr.R[-1] @ tr.R[0].T)))
    assert rolling.max_angle_error <= max(math.radians(1.0), 0.1 * turn), math.degrees(rolling.max_angle_error)
    assert rolling.max_pos_error <= 0.005
    assert fixed.max_angle_error > 5 * rolling.max_angle_error  # the point contact misses


def test_manipulate_rolls_pads_on_the_command_line(capsys):
    import json

    code, out, err = run_cli(capsys, "manipulate", "--grid", "coarse", "--tip-radius", "0.05", "--path", "t1=0.02@20",
                             "--json")  # fmt: skip
    assert code == 0, err
    d = json.loads(out)
    assert d["steps"] == 20 and d["stop"] == "end of path"
    code, out, err = run_cli(capsys, "reach", "--grid", "coarse", "--tip-radius", "0.05", "--rays", "6",
                             "--generations", "1", "--json")  # fmt: skip
    assert code == 0, err
    d = json.loads(out)
    assert d["method"] == "continuation" and d["rays"] == 6 and d["reached"] > 6
    code, _, err = run_cli(capsys, "reach", "--grid", "coarse", "--tip-radius", "0.05", "--method", "grid")
    assert code == 2 and "method = 'grid' needs six independent inputs and point contacts" in err
    assert err.count("\n") == 1


def test_reach_with_rolling_pads_samples_rolling_paths_from_their_own_contacts():
    """``reachable`` with pads (the continuation method): every run is ``follow``'s rolling path from
    its start, the first round's from the grasp with the hand's own contacts (each run, not where
    the last one left them), a later round's from a step of an earlier run with the contacts where
    they had rolled (which differs from starting there at the hand's own); the held count is M9's."""
    from handsynth.manipulate.paths import Grasp

    h = Hand.from_design(hs.SYMMETRIC_HAND).with_pads(0.05)
    for engine in ("fast", "numpy"):
        r = mp.reachable(h, grid=COARSE, rays=4, generations=2, ray_length=0.1, ray_step=0.01, engine=engine)
        assert r.method == "continuation" and len(r.rays) == 8
        assert r.valid == int(hs.workspace(h, hs.SYMMETRIC_PARAMS, COARSE).stability().held(100.0).sum())
        g = r.start
        for k, t in enumerate(r.rays[:4]):  # the first round: the axes, from the grasp
            d = np.zeros(6)
            d[k // 2] = 1.0 if k % 2 == 0 else -1.0
            U = g.u + np.outer(np.arange(11) * 0.01, d)
            ref = mp.follow(h, g, "", commands=U[1:], engine=engine)
            np.testing.assert_allclose(t.p, ref.p, atol=1e-12)
            np.testing.assert_allclose(t.contacts, ref.contacts, atol=1e-12)
        later = r.rays[4]
        start = Grasp(p=later.p[0], R=later.R[0], u=later.u[0], nu=later.reaction[0], contacts=later.contacts[0])
        ref = mp.follow(h, start, "", commands=later.u[1:], engine=engine)
        np.testing.assert_allclose(later.p, ref.p, atol=1e-12)
        assert np.abs(later.contacts[0] - h.normal_array).max() > 1e-4  # it starts where the contacts had rolled


# -- holding with rolling (M9, issue 29 item 4) -----------------------------------------------------
def _equilibrium(h, k):
    """The ``k``-th under-actuated pose of the coarse grid, and its static actuation (k2 = 1)."""
    from handsynth.model.statics import pose_statics

    res = hs.workspace(h, hs.SYMMETRIC_PARAMS, COARSE)
    idx = res.kinematics.pose_index[res.under][k]
    p, R = COARSE.positions[idx // COARSE.n_orientations], COARSE.rotations[idx % COARSE.n_orientations]
    unit = hs.ManipulationParams(Kr=7.0, Tr=0.9, k2=1.0)
    return p, R, unit, pose_statics(h, unit, hs.ModelOptions(), p[None], R[None])


def test_the_rolling_hessian_of_point_contacts_is_the_reduced_hessian():
    """M9 at r = 0: nothing rolls, and the central differences along the motion give S7's
    analytic ``H_r`` and ``kp*``."""
    from handsynth.model.rolling import rolling_hessian, rolling_holding
    from handsynth.model.stability import grasp_stability, reduced_hessian

    h = Hand.from_design(hs.SYMMETRIC_HAND)
    for k in (0, 40, 200):
        p, R, unit, st = _equilibrium(h, k)
        H_r = reduced_hessian(h, unit, hs.ModelOptions(), st, p[None])["H_r"][0]
        t = rolling_hessian(h, unit, hs.ModelOptions(), p, R, st["tau_a"][0])
        assert np.abs(t["rate"]).max() == 0.0
        np.testing.assert_allclose(t["H"], H_r, atol=1e-6 * np.abs(H_r).max())
        ref = grasp_stability(h, hs.SYMMETRIC_PARAMS, hs.ModelOptions(), p[None], R[None]).kp_star[0]
        assert rolling_holding(h, hs.SYMMETRIC_PARAMS, hs.ModelOptions(), p, R).kp_star == pytest.approx(ref, rel=1e-8)


def test_the_rolling_hessian_is_the_energys_curvature_along_rolling_paths():
    """M9 by a second route: the energy under force control (springs, constant actuator forces)
    along a path that rolls (M7 integrated in 40 substeps from the equilibrium, both ways), its
    second difference against ``v^T K v``, for random twists ``v``. Without the rolling terms the
    curvature is another."""
    from scipy.spatial.transform import Rotation

    from handsynth.hands.actuation import INDEPENDENT
    from handsynth.hands.objects import BallContacts
    from handsynth.model.rolling import contact_kinematics, rolling_hessian, rolling_rate

    h = _padded_as_replayed(0.05)
    p0, R0, unit, st = _equilibrium(h, 30)
    t = rolling_hessian(h, unit, hs.ModelOptions(), p0, R0, st["tau_a"][0])
    B, _, _ = INDEPENDENT.matrices(unit, np.ones(3))
    load = B.T @ INDEPENDENT.forces(st["tau_a"][0])
    kdiag = np.tile([0.0, 1.0, 7.0], 3)
    rho = BallContacts(np.full(3, 0.2))

    def kinematics(p, R, nu):  # one pose: q, J_pc
        q, Jp, _ = contact_kinematics(h, hs.ModelOptions(), p[None], R[None], nu[None], rho)
        return q[0], Jp[0]

    def energy(v: np.ndarray, s: float, sub: int = 40) -> float:
        p, R, nu = p0.copy(), R0.copy(), h.normal_array.copy()
        ds = s / sub
        for _ in range(sub):  # midpoint steps of the rolling motion
            q, Jp = kinematics(p, R, nu)
            rate = np.einsum("j,jik->ik", v, rolling_rate(h, q, Jp, R, nu, rho))
            pm, Rm = p + 0.5 * ds * v[:3], Rotation.from_rotvec(0.5 * ds * v[3:]).as_matrix() @ R
            num = nu + 0.5 * ds * rate
            num /= np.linalg.norm(num, axis=1)[:, None]
            qm, Jpm = kinematics(pm, Rm, num)
            rate = np.einsum("j,jik->ik", v, rolling_rate(h, qm, Jpm, Rm, num, rho))
            p, R = p + ds * v[:3], Rotation.from_rotvec(ds * v[3:]).as_matrix() @ R
            nu = nu + ds * rate
            nu /= np.linalg.norm(nu, axis=1)[:, None]
        q, _ = kinematics(p, R, nu)
        return 0.5 * float(kdiag @ q**2) - float(load @ q)

    rng = np.random.default_rng(1)
    s = 2e-3
    for _ in range(3):
        v = rng.normal(size=6)
        v /= np.linalg.norm(v)
        curvature = (energy(v, s) - 2 * energy(v, 0.0, 1) + energy(v, -s)) / s**2
        assert curvature == pytest.approx(v @ t["K"] @ v, rel=2e-3, abs=1e-3), (curvature, v @ t["K"] @ v)
        assert abs(curvature - v @ _no_rolling_hessian(h, unit, p0, R0, st) @ v) > 0.05 * abs(curvature)


def _no_rolling_hessian(h, unit, p, R, st):
    """``K`` with the contacts held still on the object (no rolling terms): what M9 would be
    without the rolling kinematics."""
    import handsynth.model.rolling as rolling

    keep = rolling.rolling_rate
    rolling.rolling_rate = lambda h, q, Jp, *rest: np.zeros(np.shape(Jp)[:-2] + (6, 3, 3))
    try:
        return rolling.rolling_hessian(h, unit, hs.ModelOptions(), p, R, st["tau_a"][0])["K"]
    finally:
        rolling.rolling_rate = keep


def test_mujoco_holds_padded_grasps_above_the_rolling_kp_star_only():
    """Servos of 1.25 kp* hold, 0.8 kp* do not, with kp* from M9 (pads of 0.05 L, 6 poses, 1 s
    each in MuJoCo's no-slip model, as the point contact's check). Without the rolling terms
    kp* comes out 28-33 % higher (2026-12-20), and MuJoCo holds at 0.8 of that."""
    pytest.importorskip("mujoco", reason="the interop extra is not installed (make test installs it)")
    from handsynth.interop import mujoco_check as mc
    from handsynth.interop.samples import workspace_samples
    from handsynth.model.rolling import rolling_holding

    h = Hand.from_design(hs.SYMMETRIC_HAND).with_pads(0.05)
    params, L = hs.ManipulationParams(k2=0.5), 0.1
    samples = workspace_samples(h, 6, params, grid="coarse", seed=0, finger_length=L)
    kp = [rolling_holding(h, params, hs.ModelOptions(), np.asarray(s["p"]) / L, np.asarray(s["R"])).kp_star
          for s in samples]  # fmt: skip
    model, data = mc._sticking_model(h, params, hs.ModelOptions(), L, 0.02)
    try:
        held = {f: [mc.simulate_pose(model, data, s, 1.0, L, servo=f * k * params.k2, pin=(10 * k * params.k2, 0.1))
                    for s, k in zip(samples, kp, strict=True)] for f in (0.8, 1.25)}  # fmt: skip
    finally:
        mc._release(model)
    ok = {f: [d < mc.HOLD_DRIFT and a < mc.HOLD_ANGLE for d, a in v] for f, v in held.items()}
    assert sum(ok[1.25]) >= 5 and sum(ok[0.8]) <= 1, (kp, ok)


def test_the_workspace_wide_stability_with_pads_is_m9_pose_by_pose(capsys):
    """``WorkspaceResult.stability`` of a padded hand gives each pose :func:`rolling_holding`'s kp*,
    by the NumPy reference (M9's terms by central differences) and by the fast engine's kernel
    (M9a, closed form): the same decisions, the numbers to the differences' error (measured
    2026-12-20: kp* 2.4e-9, the smallest eigenvalue 8.6e-8, the servo margins 6.4e-8 relative at
    most); ``workspace --stability`` counts the held ones."""
    import json

    from handsynth.model.rolling import rolling_holding

    h = Hand.from_design(hs.SYMMETRIC_HAND).with_pads(0.05)
    fast = hs.workspace(h, hs.SYMMETRIC_PARAMS, COARSE, engine="fast")
    ref = hs.workspace(h, hs.SYMMETRIC_PARAMS, COARSE, engine="numpy")
    sf, sr = fast.stability(100.0, detail=True), ref.stability(100.0)
    np.testing.assert_array_equal(sf.held(100.0), sr.held(100.0))
    np.testing.assert_array_equal(sf.stable, sr.stable)
    np.testing.assert_allclose(sf.kp_star, sr.kp_star, rtol=1e-8)
    np.testing.assert_allclose(sf.min_eigenvalue, sr.min_eigenvalue, rtol=1e-6, atol=1e-12)
    for key in ("force_margin_servo", "moment_margin_servo"):
        np.testing.assert_allclose(getattr(sf, key), getattr(sr, key), rtol=1e-6, atol=1e-12)
    plain = hs.workspace(h, hs.SYMMETRIC_PARAMS, COARSE, engine="fast").stability(100.0)
    assert np.isnan(plain.min_eigenvalue).all()  # as the point kernel's: only with detail
    np.testing.assert_array_equal(plain.kp_star, sf.kp_star)
    other = Hand.from_design(hs.HandDesign(Pr=1.25, l=0.5, Or=0.3, alpha=1.0, beta=0.9)).with_pads(0.03)
    of = hs.workspace(other, hs.SYMMETRIC_PARAMS, COARSE, engine="fast").stability(100.0, detail=True)
    orf = hs.workspace(other, hs.SYMMETRIC_PARAMS, COARSE, engine="numpy").stability(100.0)
    np.testing.assert_allclose(of.mode, orf.mode, atol=1e-6)
    np.testing.assert_allclose(of.kp_star, orf.kp_star, rtol=1e-8)
    np.testing.assert_array_equal(of.stable, orf.stable)
    assert (sf.force_margin_servo[sf.kp_star < 100] > 0).all() and (sf.force_margin_servo[sf.kp_star >= 100] == 0).all()
    idx = fast.kinematics.pose_index[fast.under]
    for j in (0, 100, 300):
        k = idx[j]
        p, R = COARSE.positions[k // COARSE.n_orientations], COARSE.rotations[k % COARSE.n_orientations]
        assert sf.kp_star[j] == pytest.approx(rolling_holding(h, hs.SYMMETRIC_PARAMS, hs.ModelOptions(), p, R).kp_star,
                                              rel=1e-9)  # fmt: skip
    code, out, err = run_cli(capsys, "workspace", "--grid", "coarse", "--tip-radius", "0.05", "--stability", "--kp",
                             "100", "--json")  # fmt: skip
    assert code == 0, err
    assert json.loads(out)["stability"]["held"] == int((sf.kp_star < 100).sum())


def test_the_rolling_kernel_at_r0_gives_the_point_contacts_s7_to_s12():
    """M9a at r = 0 (nothing rolls) against S7-S12's kernel, an independent closed form (the
    Lagrangian's Hessian ``Jp^T Hqq Jp + H_ww``, S6-S7): the same decisions, and kp*, the
    smallest eigenvalue and the servo margins to 1e-11 relative on every under-actuated pose of
    the coarse grid, for two hands (measured 2026-12-20: 2e-15, 1.4e-14 and 1.5e-13)."""
    from handsynth.engines.fast_stability import grasp_stability_fast

    for design in (hs.SYMMETRIC_HAND, hs.HandDesign(Pr=1.25, l=0.5, Or=0.3, alpha=1.0, beta=0.9)):
        h = Hand.from_design(design)
        res = hs.workspace(h, hs.SYMMETRIC_PARAMS, COARSE)
        idx = res.kinematics.pose_index[res.under]
        a, b = (grasp_stability_fast(h, hs.SYMMETRIC_PARAMS, hs.ModelOptions(), COARSE, idx, 100.0, detail=True,
                                     rolling=r) for r in (False, True))  # fmt: skip
        assert len(idx) > 500
        np.testing.assert_array_equal(a.stable, b.stable)
        np.testing.assert_array_equal(a.held(100.0), b.held(100.0))
        for key in ("kp_star", "min_eigenvalue", "force_margin_servo", "moment_margin_servo"):
            np.testing.assert_allclose(getattr(b, key), getattr(a, key), rtol=1e-11, atol=1e-13, err_msg=key)


def test_the_closed_form_rolling_terms_are_the_differences_limit():
    """M9a against the NumPy reference's central differences along the rolling motion, on a hand
    with pads, a tilted joint-1 axis and a DH offset (every term of M9a): the differences' error
    falls as h^2 (by 100 for a tenth of the step, within 10 %; measured 95-101), so M9a is their limit, not an
    approximation of them. The kernel's forces and actuation are the static model's."""
    from handsynth.engines.fast_stability import rolling_terms_fast
    from handsynth.model.rolling import SLACK, rolling_hessian
    from handsynth.model.statics import pose_statics

    base = Hand.from_design(hs.SYMMETRIC_HAND)
    h = dataclasses.replace(base, fingers=tuple(dataclasses.replace(f, psi=0.5, offset=-0.1)
                                                 for f in base.fingers)).with_pads(0.05)  # fmt: skip
    res = hs.workspace(h, hs.SYMMETRIC_PARAMS, COARSE)
    idx = res.kinematics.pose_index[res.under][::4]
    p, R = COARSE.positions[idx // COARSE.n_orientations], COARSE.rotations[idx % COARSE.n_orientations]
    unit, opts = hs.ManipulationParams(Kr=7.0, Tr=0.9, k2=1.0), hs.ModelOptions().widened(SLACK)
    st = pose_statics(h, unit, opts, p, R)
    fast = rolling_terms_fast(h, unit, opts, p, R)
    assert fast["ok"].all() and len(p) >= 40
    np.testing.assert_allclose(fast["tau_a"], st["tau_a"], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(fast["lam"], st["f"], rtol=1e-10, atol=1e-12)
    err = {}
    for step in (1e-4, 1e-5):
        fd = rolling_hessian(h, unit, opts, p, R, st["tau_a"], h=step, forces=True)
        for key in ("K", "dlam"):
            err[key, step] = np.abs(fd[key] - fast[key]).max(axis=(1, 2) if key == "K" else (1, 2, 3))
    for key in ("K", "dlam"):
        ratio = err[key, 1e-4] / err[key, 1e-5]
        big = err[key, 1e-4] > 1e-7  # where the differences' error is above their rounding
        assert big.sum() >= 10 and np.all(np.abs(ratio[big] / 100 - 1) < 0.1), (key, ratio[big])


def test_mujocos_padded_grasps_leave_at_the_rolling_growth_rate():
    """Under force control the padded grasps are unstable (M9), and MuJoCo's object leaves at
    the rate M9's Hessian and MuJoCo's own mass matrix predict: issue 29 item 5's median within
    30 % (2026-12-20: 0.96 on these 10 poses, 0.92 on 20). The growth rate goes as the square
    root of the eigenvalue, so this check does not tell the rolling terms apart (without them
    the median is 0.83); the holding test above does."""
    pytest.importorskip("mujoco", reason="the interop extra is not installed (make test installs it)")
    from handsynth.interop.mujoco_check import check_growth

    h = Hand.from_design(hs.SYMMETRIC_HAND).with_pads(0.05)
    g = check_growth(h, hs.SYMMETRIC_PARAMS, hs.ModelOptions(), "paper", samples=10)
    ratio = g["ratio"][np.isfinite(g["ratio"])]
    assert len(ratio) >= 8
    assert 0.7 <= float(np.median(ratio)) <= 1.3, ratio


# -- the disturbance margins with rolling (M10) ------------------------------------------------------
def test_rolling_margins_of_point_contacts_are_s12s():
    """M10 at r = 0: the contact forces' change taken by differences along the (still) rolling
    motion, and the load response through ``K``, give S11-S12's analytic margins (the point
    contact's, checked by a brute-force search over load directions in test_stability), on every
    under-actuated pose of the coarse grid, a symmetric and a general hand, under force control
    and servos."""
    from handsynth.model.rolling import rolling_stability
    from handsynth.model.stability import grasp_stability

    other = Hand.from_design(hs.HandDesign(Pr=1.25, l=0.5, Or=0.3, alpha=1.0, beta=0.9))
    for h, kp in ((Hand.from_design(hs.SYMMETRIC_HAND), 100.0), (other, 200.0)):
        res = hs.workspace(h, hs.SYMMETRIC_PARAMS, COARSE)
        idx = res.kinematics.pose_index[res.under]
        p, R = COARSE.positions[idx // COARSE.n_orientations], COARSE.rotations[idx % COARSE.n_orientations]
        a = grasp_stability(h, hs.SYMMETRIC_PARAMS, hs.ModelOptions(), p, R, kp=kp)
        b = rolling_stability(h, hs.SYMMETRIC_PARAMS, hs.ModelOptions(), p, R, kp=kp)
        for key in ("force_margin", "moment_margin", "force_margin_servo", "moment_margin_servo"):
            x, y = getattr(a, key), getattr(b, key)
            np.testing.assert_array_equal(x > 0, y > 0)
            np.testing.assert_allclose(y, x, rtol=1e-4, atol=0)
        assert (a.force_margin_servo > 0).sum() > 100


def test_rolling_contact_forces_follow_the_integrated_rolling_motion():
    """M10's contact-force change along a twist by a second route: the forces ``G_i tau_i`` at the
    end of a rolling path (M7 integrated in 40 midpoint substeps, both ways, under force control),
    their difference quotient against ``dlam v``, the equilibrium's residual's against ``K v`` (the
    load response takes ``K`` whole, not its symmetric part), and the servos' part against the
    servo torques of the joints' displacement along the same path. With the contacts held still
    the change is another."""
    from scipy.spatial.transform import Rotation

    from handsynth.hands.actuation import INDEPENDENT
    from handsynth.hands.objects import BallContacts
    from handsynth.model.rolling import SERVO_ORDER, contact_kinematics, rolling_hessian, rolling_rate

    h = _padded_as_replayed(0.05)
    p0, R0, unit, st = _equilibrium(h, 30)
    t = rolling_hessian(h, unit, hs.ModelOptions(), p0, R0, st["tau_a"][0], forces=True)
    B, _, _ = INDEPENDENT.matrices(unit, np.ones(3))
    load = B.T @ INDEPENDENT.forces(st["tau_a"][0])
    kdiag = np.tile([0.0, 1.0, 7.0], 3)
    rho = BallContacts(np.full(3, 0.2))
    np.testing.assert_allclose(t["lam"], st["f"][0], atol=1e-9)  # the static model's forces (eq. 6)

    def state(v: np.ndarray, s: float, sub: int = 40):  # q and G at the end of the rolling path
        p, R, nu = p0.copy(), R0.copy(), h.normal_array.copy()
        ds = s / sub
        for _ in range(sub):
            q, Jp, _ = contact_kinematics(h, hs.ModelOptions(), p[None], R[None], nu[None], rho)
            pm, Rm = p + 0.5 * ds * v[:3], Rotation.from_rotvec(0.5 * ds * v[3:]).as_matrix() @ R
            num = nu + 0.5 * ds * np.einsum("j,jik->ik", v, rolling_rate(h, q[0], Jp[0], R, nu, rho))
            num /= np.linalg.norm(num, axis=1)[:, None]
            qm, Jpm, _ = contact_kinematics(h, hs.ModelOptions(), pm[None], Rm[None], num[None], rho)
            p, R = p + ds * v[:3], Rotation.from_rotvec(ds * v[3:]).as_matrix() @ R
            nu = nu + ds * np.einsum("j,jik->ik", v, rolling_rate(h, qm[0], Jpm[0], Rm, num, rho))
            nu /= np.linalg.norm(nu, axis=1)[:, None]
        q, Jp, _, G = contact_kinematics(h, hs.ModelOptions(), p[None], R[None], nu[None], rho, wrenches=True)
        return q[0], G[0], Jp[0]

    q0, G0, _ = state(np.zeros(6), 0.0, 1)
    Bt = B[SERVO_ORDER]
    rng = np.random.default_rng(2)
    s = 1e-3
    for _ in range(3):
        v = rng.normal(size=6)
        v /= np.linalg.norm(v)
        (qa, Ga, Ja), (qb, Gb, Jb) = state(v, s), state(v, -s)
        # The load response takes K whole (M10): its action on v, not only v^T K v (M9's test).
        residual = (Ja.T @ (kdiag * qa - load) - Jb.T @ (kdiag * qb - load)) / (2 * s)
        np.testing.assert_allclose(t["K"] @ v, residual, atol=2e-3 * np.abs(residual).max())
        lam = [np.einsum("ixy,iy->ix", G, (load - kdiag * q).reshape(3, 3)) for q, G in ((qa, Ga), (qb, Gb))]
        want = (lam[0] - lam[1]) / (2 * s)
        got = t["dlam"] @ v
        np.testing.assert_allclose(got, want, atol=2e-3 * np.abs(want).max())
        servo = -(Bt.T @ Bt @ (qa - qb) / (2 * s)).reshape(3, 3)  # per unit kp
        np.testing.assert_allclose(
            t["dlam_servo"] @ v, np.einsum("ixy,iy->ix", G0, servo), atol=1e-3 * np.abs(servo).max()
        )
    held_still = _no_rolling_forces(h, unit, p0, R0, st)
    assert np.abs(held_still @ v - got).max() > 0.02 * np.abs(got).max()


def _no_rolling_forces(h, unit, p, R, st):
    """``dlam`` with the contacts held still on the object (no rolling terms)."""
    import handsynth.model.rolling as rolling

    keep = rolling.rolling_rate
    rolling.rolling_rate = lambda h, q, Jp, *rest: np.zeros(np.shape(Jp)[:-2] + (6, 3, 3))
    try:
        return rolling.rolling_hessian(h, unit, hs.ModelOptions(), p, R, st["tau_a"][0], forces=True)["dlam"]
    finally:
        rolling.rolling_rate = keep


def test_mujoco_push_breaks_a_padded_grasp_above_the_rolling_margin_only():
    """M10 against MuJoCo: six poses of the symmetric hand with pads of 0.05 L, servoed at 400 k2
    and pushed at the object's centre in the predicted weakest direction (``check_push`` on the
    exported model, the pads as its tip spheres): at 0.8 times the rolling force margin the
    contacts stay inside their cones and the tendons pull, at 1.2 times the grasp fails (each in
    at least 5 of 6; benchmarks/bench_holding.py --pads 0.05 pushes 20 poses of four hands)."""
    pytest.importorskip("mujoco", reason="the interop extra is not installed (make test installs it)")
    from handsynth.interop.mujoco_check import check_push

    h = Hand.from_design(hs.SYMMETRIC_HAND).with_pads(0.05)
    out = check_push(h, hs.SYMMETRIC_PARAMS, grid="paper", samples=6, seed=0)
    assert len(out[0.8]) == 6 and not out[0.0].any()  # the unpushed control holds
    assert out[0.8].sum() <= 1
    assert out[1.2].sum() >= 5


def test_the_squeeze_with_rolling_pads_is_s14_at_r0_and_differs_with_pads(capsys):
    """S13-S14 with the pads rolling (``rolling_squeeze_stiffness``): at r = 0 it is S14's kp*
    (whose own check is the servoed potential by central differences, test_stability), on every
    fully actuated pose of the coarse grid of two hands; with pads of 0.05 L it scales with the
    squeeze, and the rolling terms move it; ``workspace --stability`` gives it."""
    import json

    from handsynth.model.rolling import rolling_squeeze_stiffness
    from handsynth.model.stability import fully_actuated_stiffness

    other = Hand.from_design(hs.HandDesign(Pr=1.25, l=0.5, Or=0.3, alpha=1.0, beta=0.9))
    for h in (Hand.from_design(hs.SYMMETRIC_HAND), other):
        res = hs.workspace(h, hs.SYMMETRIC_PARAMS, COARSE)
        idx = res.pose_indices("fully_actuated")
        p, R = COARSE.positions[idx // COARSE.n_orientations], COARSE.rotations[idx % COARSE.n_orientations]
        a = fully_actuated_stiffness(h, hs.SYMMETRIC_PARAMS, hs.ModelOptions(), p, R)
        b = rolling_squeeze_stiffness(h, hs.SYMMETRIC_PARAMS, hs.ModelOptions(), p, R)
        np.testing.assert_array_equal(a["grasped"], b["grasped"])
        assert a["grasped"].sum() > 500
        np.testing.assert_allclose(b["kp_star"], a["kp_star"], rtol=1e-4)
    h = Hand.from_design(hs.SYMMETRIC_HAND).with_pads(0.05)
    res = hs.workspace(h, hs.SYMMETRIC_PARAMS, COARSE)
    idx = res.pose_indices("fully_actuated")[::10]
    p, R = COARSE.positions[idx // COARSE.n_orientations], COARSE.rotations[idx % COARSE.n_orientations]
    one = rolling_squeeze_stiffness(h, hs.SYMMETRIC_PARAMS, hs.ModelOptions(), p, R)
    two = rolling_squeeze_stiffness(h, hs.SYMMETRIC_PARAMS, hs.ModelOptions(), p, R, squeeze=2.0)
    assert one["grasped"].sum() > 50
    np.testing.assert_allclose(two["kp_star"], 2 * one["kp_star"], rtol=1e-6)
    import handsynth.model.rolling as rolling

    keep = rolling.rolling_rate
    rolling.rolling_rate = lambda h, q, Jp, *rest: np.zeros(np.shape(Jp)[:-2] + (6, 3, 3))  # contacts held still
    try:
        still = rolling_squeeze_stiffness(h, hs.SYMMETRIC_PARAMS, hs.ModelOptions(), p, R)
    finally:
        rolling.rolling_rate = keep
    g = one["grasped"]
    assert np.median(np.abs(still["kp_star"][g] / one["kp_star"][g] - 1)) > 0.05
    code, out, err = run_cli(capsys, "workspace", "--grid", "coarse", "--tip-radius", "0.05", "--stability", "--json")
    assert code == 0, err
    fa = json.loads(out)["stability"]["fully_actuated"]
    full = rolling_squeeze_stiffness(h, hs.SYMMETRIC_PARAMS, hs.ModelOptions(), *_fa_poses(res))
    assert fa["grasped"] == int(full["grasped"].sum()) and fa["kp_star_median"] == pytest.approx(
        float(np.median(full["kp_star"][full["grasped"]]))
    )


def _fa_poses(res):
    idx = res.pose_indices("fully_actuated")
    return COARSE.positions[idx // COARSE.n_orientations], COARSE.rotations[idx % COARSE.n_orientations]


def test_the_model_os_miss_near_its_fold_is_mujocos_soft_contacts():
    """Item 5's two misses (the Model O's ``t1=0.05@100``, benchmarks/README.md): near the fold
    where the rolling grasp's servo Hessian loses its last positive eigenvalue, MuJoCo's soft
    contacts move its equilibrium off the rigid model's. With stiffer MuJoCo contacts
    (``stiff_contacts``) the same replay follows the rolling path (0.08° against 1.89°, r = 0.02,
    2026-12-20), while the point contact still misses."""
    pytest.importorskip("mujoco", reason="the interop extra is not installed (make test installs it)")
    from handsynth.hands.handfile import load_hand
    from handsynth.interop.mujoco_replay import padded_like, replay_path

    hf = load_hand("yale-model-o-coupled-paper-ranges")
    params, opt, act = hs.SYMMETRIC_PARAMS, hs.ModelOptions(), hf.actuation
    point = Hand.from_design(hf.hand)
    g = mp.start_grasp(point, params=params, actuation=act)
    padded = padded_like(point, 0.02)
    gr = mp.start_grasp(padded, list(g.p) + list(_log(g.R)), params=params, actuation=act)
    tr = mp.follow(padded, gr, "t1=0.05@100", params=params, actuation=act)
    assert tr.stop == "unstable" and tr.min_eigenvalue[-1] < 0.01 * tr.min_eigenvalue[0]  # at the fold
    soft = replay_path(padded, tr, params, opt, 100.0, act, seconds_per_step=0.03)
    stiff = replay_path(padded, tr, params, opt, 100.0, act, seconds_per_step=0.03, stiff_contacts=True)
    tr0 = mp.follow(point, g, "t1=0.05@100", params=params, actuation=act)
    point_stiff = replay_path(point, tr0, params, opt, 100.0, act, tip_radius=0.02, seconds_per_step=0.03,
                              stiff_contacts=True)  # fmt: skip
    assert math.degrees(soft.max_angle_error) > 1.0
    assert math.degrees(stiff.max_angle_error) < 0.5 and stiff.max_pos_error < 0.005
    assert math.degrees(point_stiff.max_angle_error) > 1.0  # the point contact's miss is its own


@pytest.mark.parametrize("engine", ["fast", "numpy"])
def test_a_coupled_hand_with_pads_moves_along_each_tendon_and_newton_converges_quadratically(engine):
    """Pads and gears (the Model O with its real couplings, pads of 0.05 L): the KKT matrix's gear
    rows are the derivative of the gears' residual ``C q(y) - c0`` along the six twists, checked
    against central differences of the inverse kinematics' joint angles (another route: the
    solver's own IK at the displaced poses). With the contact points' map there instead, Newton
    converged at 0.74 an iteration (12 iterations left a step of 3e-8) and a path along t2 made 0
    of 200 steps; now at about 0.08 (linear still: the Hessian block is the symmetric part of a
    map that, with pads, is no energy's gradient)."""
    from handsynth.hands.handfile import load_hand
    from handsynth.manipulate.paths import _continue, _grasp
    from handsynth.manipulate.system import _expm, _System
    from handsynth.model.kinematics import as_hand

    hf = load_hand("yale-model-o-coupled-paper-ranges")
    options = hs.ModelOptions(limits=hf.limits) if hf.limits is not None else hs.ModelOptions()
    sys = _System(as_hand(hf.hand).with_pads(0.05), hf.params(), options, 100.0, hf.actuation, engine, rolling=True)
    g = _grasp(sys, "auto", hs.get_grid("coarse"))
    sys.reset_contacts()
    lin = sys._linearize(g.u, g.p, g.R, g.nu)
    h = 1e-6
    rows = []
    for j in range(6):
        tw = np.zeros(6)
        tw[j] = h
        qp = solve_fingers(sys.h, sys.solver_options, g.p[None] + tw[:3], _expm(tw[None, 3:]) @ g.R[None]).q
        qm = solve_fingers(sys.h, sys.solver_options, g.p[None] - tw[:3], _expm(-tw[None, 3:]) @ g.R[None]).q
        rows.append(sys.C @ ((qp - qm).reshape(9) / (2 * h)))
    np.testing.assert_allclose(lin["K"][6:, :6], np.array(rows).T, atol=1e-6)
    # Newton from the next command converges within MAX_NEWTON (it did not)
    u = g.u + np.array([0.0, 0.001, 0.0, 0.0])
    *_, it, err = sys.newton(u, g.p.copy(), g.R.copy(), g.nu.copy())
    assert err is None and it <= 8
    traj = _continue(sys, g, g.u + np.linspace(0.0, 1.0, 21)[:, None] * np.array([0.0, 0.2, 0.0, 0.0]))
    assert traj.steps == 20 and traj.stop == "end of path"
