"""Stability of the equilibria (issue 20; docs/model.md "Stability"), checked by routes that
are not the module's: central differences of the potential along the constraint manifold
(the manifold found by Newton's method on the forward kinematics), brute-force load
directions for the margins, and the k2 scaling."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.linalg import expm

import handsynth as hs
from handsynth import ManipulationParams, ModelOptions, get_grid
from handsynth.hands.handfile import load_hand
from handsynth.model.kinematics import as_hand, forward_kinematics
from handsynth.model.stability import critical_stiffness, grasp_stability, held_curve, reduced_hessian
from handsynth.model.statics import pose_statics

COARSE = get_grid("coarse")


def _abduction_hand() -> hs.Hand:
    h = hs.Hand.from_design(hs.SYMMETRIC_HAND)
    return dataclasses.replace(h, fingers=(dataclasses.replace(h.fingers[0], psi=math.pi / 2), *h.fingers[1:]),
                               name="abduction-thumb")  # fmt: skip


def _scaled_hand() -> hs.Hand:
    h = hs.Hand.from_design(hs.HandDesign(Pr=1.25, l=0.5, Or=0.3))
    f1, f2, f3 = h.fingers
    return dataclasses.replace(h, fingers=(dataclasses.replace(f1, k2_scale=1.7, kr_scale=0.6, tr_scale=1.2), f2,
                                           dataclasses.replace(f3, tr_scale=0.8)), name="scaled")  # fmt: skip


def _offset_hand():
    """The symmetric hand with DH offsets on fingers 2 and 3 (one of them on a tilted axis): their
    knuckles where the paper's bases are (issue 22)."""
    from dataclasses import replace

    from handsynth.hands.hand import Hand

    base = Hand.from_design(hs.SYMMETRIC_HAND)
    f = list(base.fingers)
    f[1] = replace(f[1], radius=f[1].radius - 0.15, offset=-0.15)
    f[2] = replace(f[2], radius=f[2].radius - 0.15, offset=-0.15, psi=0.3)
    return Hand(fingers=tuple(f), contacts=base.contacts, normals=base.normals, name="offset")


HANDS = {
    "symmetric": (hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS),
    "table3-best": (hs.HandDesign(Pr=1.25, l=0.5, Or=0.3), ManipulationParams(Kr=4, Tr=0.8)),
    "ihy-general": (load_hand("ihy-general").hand, ManipulationParams(Kr=4, Tr=0.8)),
    "abduction-thumb": (_abduction_hand(), ManipulationParams(Kr=7, Tr=0.9)),
    "scaled": (_scaled_hand(), ManipulationParams(Kr=4, Tr=0.9)),
    "offset": (_offset_hand(), ManipulationParams(Kr=7, Tr=0.9)),
}


def _ua_poses(hand, params, options=None, n=6, seed=0):
    res = hs.workspace(hand, params, grid=COARSE, options=options or ModelOptions(), engine="numpy")
    idx = res.kinematics.pose_index[res.under]
    assert len(idx) >= n, "the test needs under-actuated poses"
    pick = np.random.default_rng(seed).choice(idx, size=n, replace=False)
    p, R = COARSE.poses(0, COARSE.n_poses)
    return p[pick], R[pick]


# -- the independent route: the potential along the constraint manifold ----------------------
def _ik(hand, finger: int, target: np.ndarray, q0: np.ndarray) -> np.ndarray:
    """Joint angles of one finger whose tip is at ``target``: Newton's method from ``q0`` on
    the forward kinematics, with a central-difference Jacobian."""
    q = q0.copy()
    for _ in range(40):
        c = forward_kinematics(hand, finger, q[None])[1][0]
        err = target - c
        if np.linalg.norm(err) < 1e-15:
            break
        J = np.empty((3, 3))
        for j in range(3):
            e = np.zeros(3)
            e[j] = 1e-7
            J[:, j] = (forward_kinematics(hand, finger, (q + e)[None])[1][0]
                       - forward_kinematics(hand, finger, (q - e)[None])[1][0]) / 2e-7  # fmt: skip
        q = q + np.linalg.solve(J, err)
    return q


def _potential_along(hand, params, options, p0, R0, q0, tau_a, y, t):
    """``V / k2`` (S4, actuators held at ``tau_a / k2``) at the configuration on the contact
    manifold whose object pose is ``(p0 + t dp, exp(t [domega]x) R0)``."""
    h = as_hand(hand)
    ks, krs, trs = h.spring_scales
    d2, d3 = options.spring_rest
    dp, dw = y[:3], y[3:]
    W = np.array([[0, -dw[2], dw[1]], [dw[2], 0, -dw[0]], [-dw[1], dw[0], 0]])
    p, R = p0 + t * dp, expm(t * W) @ R0
    V = 0.0
    for i in range(3):
        target = p + R @ h.contact_array[i]  # eq. 1
        q = _ik(h, i, target, q0[i])
        V += 0.5 * ks[i] * (q[1] - d2) ** 2 + 0.5 * params.Kr * ks[i] * krs[i] * (q[2] - d3) ** 2
        V -= tau_a[2 * i] * q[0] + tau_a[2 * i + 1] * (q[1] + params.Tr * trs[i] * q[2])
    return V


@pytest.mark.parametrize("name", sorted(HANDS))
def test_reduced_hessian_is_the_second_difference_of_the_potential_on_the_manifold(name):
    hand, params = HANDS[name]
    options = ModelOptions()
    p, R = _ua_poses(hand, params, options, n=3, seed=1)
    st = pose_statics(hand, params, options, p, R)
    assert st["under"].all()
    terms = reduced_hessian(hand, params, options, st, p)
    rng = np.random.default_rng(7)
    h = 1e-3
    for n in range(len(p)):
        tau = st["tau_a"][n] / params.k2
        scale = np.abs(np.linalg.eigvalsh(terms["H_r"][n])).max()
        for _ in range(4):
            y = rng.normal(size=6)
            y /= np.linalg.norm(y)
            V = {t: _potential_along(hand, params, options, p[n], R[n], st["q"][n], tau, y, t * h)
                 for t in (-2, -1, 0, 1, 2)}  # fmt: skip
            first = (8 * (V[1] - V[-1]) - (V[2] - V[-2])) / (12 * h)  # error O(h^4)
            # Central second differences at h and 2h, Richardson-extrapolated: error O(h^4).
            d1 = (V[1] - 2 * V[0] + V[-1]) / h**2
            d2 = (V[2] - 2 * V[0] + V[-2]) / (2 * h) ** 2
            second = (4 * d1 - d2) / 3
            assert abs(first) < 1e-6 * scale  # an equilibrium: the potential is stationary on the manifold
            model = y @ terms["H_r"][n] @ y
            assert abs(second - model) < 1e-6 * scale, (name, n, second, model)


def _servo_coordinates(hand, params, p0, R0, q0, y, t):
    """Joint 1 and the tendon length ``theta_i2 + Tr t_i theta_i3`` of each finger (the tendon's
    virtual work with eq. 8's torques ``tau_i2 = F``, ``tau_i3 = Tr t_i F``) on the manifold."""
    h = as_hand(hand)
    trs = h.spring_scales[2]
    dp, dw = y[:3], y[3:]
    W = np.array([[0, -dw[2], dw[1]], [dw[2], 0, -dw[0]], [-dw[1], dw[0], 0]])
    p, R = p0 + t * dp, expm(t * W) @ R0
    out = []
    for i in range(3):
        q = _ik(h, i, p + R @ h.contact_array[i], q0[i])
        out += [q[0], q[1] + params.Tr * trs[i] * q[2]]
    return np.array(out)


@pytest.mark.parametrize("name", ["scaled", "ihy-general"])
def test_servo_term_is_the_second_difference_of_the_servo_energy(name):
    hand, params = HANDS[name]
    options = ModelOptions()
    p, R = _ua_poses(hand, params, options, n=2, seed=2)
    st = pose_statics(hand, params, options, p, R)
    terms = reduced_hessian(hand, params, options, st, p)
    rng = np.random.default_rng(11)
    h = 1e-3
    for n in range(len(p)):
        for _ in range(3):
            y = rng.normal(size=6)
            y /= np.linalg.norm(y)
            s = {t: _servo_coordinates(hand, params, p[n], R[n], st["q"][n], y, t * h) for t in (-2, -1, 0, 1, 2)}
            E = {t: 0.5 * np.sum((s[t] - s[0]) ** 2) for t in s}  # servos of unit stiffness, set at the pose
            second = (4 * (E[1] + E[-1]) / h**2 - (E[2] + E[-2]) / (2 * h) ** 2) / 3
            model = y @ terms["P"][n] @ y
            assert abs(second - model) < 1e-6 * np.abs(np.linalg.eigvalsh(terms["P"][n])).max(), (second, model)


def test_the_object_block_is_symmetric_at_equilibrium_by_moment_balance():
    hand, params = HANDS["table3-best"]
    p, R = _ua_poses(hand, params, n=8)
    st = pose_statics(hand, params, ModelOptions(), p, R)
    lam = st["f"] / params.k2
    r = st["c"] - p[:, None, :]
    raw = np.einsum("nix,niy->nxy", lam, r)  # sum_i lambda_i r_i^T: its antisymmetric part is [sum r x lambda]
    anti = 0.5 * (raw - np.swapaxes(raw, 1, 2))
    assert np.abs(anti).max() < 1e-9 * np.abs(raw).max()
    assert np.abs(lam.sum(axis=1)).max() < 1e-9 * np.abs(lam).max()  # force balance


def test_stability_and_kp_star_do_not_depend_on_k2():
    hand, params = HANDS["symmetric"]
    p, R = _ua_poses(hand, params, n=20)
    a = grasp_stability(hand, params, ModelOptions(), p, R, kp=80.0)
    b = grasp_stability(hand, dataclasses.replace(params, k2=5.0), ModelOptions(), p, R, kp=80.0)
    assert (a.stable == b.stable).all()
    assert np.allclose(a.kp_star, b.kp_star, rtol=1e-9)
    assert np.allclose(a.min_eigenvalue, b.min_eigenvalue, rtol=1e-9)
    # Margins are in units of k2 / L: the same numbers.
    assert np.allclose(a.force_margin_servo, b.force_margin_servo, rtol=1e-9)


def test_kp_star_is_where_the_servoed_hessian_turns_positive_definite():
    hand, params = HANDS["table3-best"]
    p, R = _ua_poses(hand, params, n=12)
    s = grasp_stability(hand, params, ModelOptions(), p, R)
    st = pose_statics(hand, params, ModelOptions(), p, R)
    terms = reduced_hessian(hand, params, ModelOptions(), st, p)
    for n in range(len(p)):
        k = s.kp_star[n]
        assert np.isfinite(k)
        lo = np.linalg.eigvalsh(terms["H_r"][n] + 0.999 * k * terms["P"][n])[0]
        hi = np.linalg.eigvalsh(terms["H_r"][n] + 1.001 * k * terms["P"][n])[0]
        assert lo <= 1e-9 < hi or (k == 0 and s.stable[n])
    assert critical_stiffness(np.eye(6)[None], np.eye(6)[None], 1e-9)[0] == 0.0  # stable already
    assert critical_stiffness(-np.eye(6)[None], np.zeros((1, 6, 6)), 1e-9)[0] == np.inf  # no servo locks it
    assert held_curve(np.array([0.0, 2.0, 5.0, np.inf]), np.array([0.0, 1.0, 3.0, 10.0])).tolist() == [1, 1, 2, 3]


def test_force_margin_is_the_smallest_load_that_breaks_a_cone_or_a_tendon():
    """Brute force: for many load directions, the largest load the linear response keeps
    inside every cone with every tendon pulling, found by bisection; the module's margin
    is their minimum (within the sampling of the directions)."""
    hand, params = HANDS["symmetric"]
    p, R = _ua_poses(hand, params, n=3, seed=4)
    options = ModelOptions()
    kp = 400.0
    s = grasp_stability(hand, params, options, p, R, kp=kp)
    st = pose_statics(hand, params, options, p, R)
    terms = reduced_hessian(hand, params, options, st, p)
    mu = params.mu
    rng = np.random.default_rng(3)
    dirs = rng.normal(size=(1500, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    for n in range(len(p)):
        assert s.kp_star[n] < kp
        S = terms["H_r"][n] + kp * terms["P"][n]
        Jp, Hqq, Bt, lam = terms["Jp"][n], terms["Hqq"][n], terms["Bt"][n], terms["lam"][n]
        G, n_in, tau = st["G"][n], st["n_in"][n], st["tau_a"][n] / params.k2

        def ok(load3, lam=lam, n_in=n_in, tau=tau, S=S, Jp=Jp, Hqq=Hqq, Bt=Bt, G=G):
            y = np.linalg.solve(S, np.concatenate([load3, np.zeros(3)]))
            dq = Jp @ y
            gen = (Hqq + kp * Bt.T @ Bt) @ dq
            f = lam + np.stack([-G[i] @ gen[3 * i : 3 * i + 3] for i in range(3)])
            fn = np.einsum("ix,ix->i", f, n_in)
            ft = np.linalg.norm(f - fn[:, None] * n_in, axis=1)
            tendon = tau[1::2] - kp * (Bt @ dq)[1::2]
            return bool((ft <= mu * fn).all() and (tendon > 0).all())

        limits = []
        for u in dirs:
            lo, hi = 0.0, 1.0
            while ok(hi * u):
                hi *= 2
            for _ in range(30):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if ok(mid * u) else (lo, mid)
            limits.append(lo)
        brute = min(limits)
        margin = s.force_margin_servo[n]
        assert margin > 0
        assert margin <= brute * (1 + 1e-6)  # no direction breaks below the margin
        assert brute <= margin * 1.05  # and the sampled directions come within 5 % of it
        u = s.weakest_force_servo[n]  # the weakest direction: the margin is exactly where it breaks
        assert ok(0.999 * margin * u) and not ok(1.001 * margin * u)


def test_bad_servo_stiffness_is_one_line():
    from handsynth.design import ParameterError

    hand, params = HANDS["symmetric"]
    p, R = _ua_poses(hand, params, n=1)
    for bad in (-1.0, float("nan"), float("inf"), "x", 0.0):
        with pytest.raises(ParameterError, match=r"--kp = .* (is outside the allowed|is not a number)"):
            grasp_stability(hand, params, ModelOptions(), p, R, kp=bad)


# -- MuJoCo, a simulator we did not write ----------------------------------------------------------
def test_mujoco_holds_exactly_the_poses_the_servo_stiffness_predicts():
    """A few poses of the symmetric hand, 1 s each in MuJoCo: under force control and with
    servos at 0.8 times the predicted kp* the object leaves, at 1.25 times kp* it stays
    (benchmarks/bench_holding.py runs 50 poses of four hands)."""
    pytest.importorskip(
        "mujoco",
        reason="MuJoCo (the interop extra) is not installed: pip install -e '.[interop]' (make test installs it)",
    )
    from handsynth.interop.mujoco_check import check_holding

    check = check_holding(hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, grid="coarse", samples=6, seed=2,
                          factors=(0.8, 1.25))  # fmt: skip
    groups = {g.name: g for g in check.groups}
    print(check.table())
    unstable = groups["force control, predicted unstable"]
    assert unstable.n + groups["force control, predicted stable"].n == 6
    assert unstable.held_share == 0.0 or unstable.n == 0
    assert groups["servo 0.8 x kp*"].n == 6 and groups["servo 0.8 x kp*"].held_share <= 1 / 6
    assert groups["servo 1.25 x kp*"].n == 6 and groups["servo 1.25 x kp*"].held_share >= 5 / 6


# -- the command line -------------------------------------------------------------------------------
def test_cli_reports_holding_as_the_module_computes_it(capsys):
    import json

    from tests.conftest import run_cli

    code, out, err = run_cli(capsys, "workspace", "--grid", "coarse", "--stability", "--kp", "100",
                             "--json")  # fmt: skip
    assert code == 0, err
    st = json.loads(out)["stability"]
    hand, params = HANDS["symmetric"]
    res = hs.workspace(hand, params, grid=COARSE, engine="numpy")  # the reference engine's poses
    idx = res.kinematics.pose_index[res.under]
    n_o = COARSE.n_orientations
    s = grasp_stability(hand, params, ModelOptions(), COARSE.positions[idx // n_o], COARSE.rotations[idx % n_o],
                        kp=100.0)  # fmt: skip
    assert st["equilibria"] == res.under_actuated == s.equilibrium.sum()
    assert st["stable"] == int(s.stable.sum())
    assert st["held"] == int((s.kp_star < 100).sum())
    curve = dict(zip(st["held_curve"]["kp"], st["held_curve"]["held"], strict=True))
    assert curve[100.0] == st["held"] and curve[0.0] == st["stable"]
    assert list(curve.values()) == sorted(curve.values())  # more stiffness holds more
    assert st["kp_for_50"] == pytest.approx(np.quantile(s.kp_star, 0.5, method="higher"))
    assert (s.kp_star <= st["kp_for_90"]).mean() >= 0.9
    from handsynth.model.stability import fully_actuated_stiffness

    fidx = res.pose_indices("fully_actuated")
    fa = fully_actuated_stiffness(hand, params, ModelOptions(), COARSE.positions[fidx // n_o],
                                  COARSE.rotations[fidx % n_o])  # fmt: skip
    assert st["fully_actuated"]["poses"] == res.fully_actuated
    assert st["fully_actuated"]["grasped"] == fa["grasped"].sum()
    assert st["fully_actuated"]["kp_for_50"] == pytest.approx(np.quantile(fa["kp_star"][fa["grasped"]], 0.5,
                                                                          method="higher"))  # fmt: skip
    code, out, err = run_cli(capsys, "workspace", "--grid", "coarse", "--stability")
    assert code == 0 and "stable under force control" in out and "held(kp)" in out


@pytest.mark.parametrize(("argv", "needle"), [
    (["--kp", "5"], "--kp needs --stability"),
    (["--stability", "--kp", "-1"], "--kp = -1.0 is outside the allowed range (0, 1e+06]"),
    (["--stability", "--kp", "inf"], "--kp = inf is outside the allowed range"),
    (["--stability", "--kp", "x"], "'x' is not a number"),
])  # fmt: skip
def test_cli_bad_servo_stiffness_is_one_line(capsys, argv, needle):
    from tests.conftest import run_cli

    code, out, err = run_cli(capsys, "workspace", "--grid", "coarse", *argv)
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1, err


def test_mujoco_push_breaks_the_grasp_above_the_predicted_margin_only():
    """Six servoed poses of the symmetric hand pushed in MuJoCo at the object's centre, in
    the predicted weakest direction: at 0.8 times the predicted force margin the contacts
    stay inside their cones and the tendons pull; at 1.2 times the grasp fails (each in at
    least 5 of 6; benchmarks/bench_holding.py pushes 20 poses of four hands)."""
    pytest.importorskip(
        "mujoco",
        reason="MuJoCo (the interop extra) is not installed: pip install -e '.[interop]' (make test installs it)",
    )
    from handsynth.interop.mujoco_check import check_push

    out = check_push(hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, grid="coarse", samples=6, seed=0)
    assert len(out[0.8]) == 6 and not out[0.0].any()  # the unpushed control holds
    assert out[0.8].sum() <= 1
    assert out[1.2].sum() >= 5


def test_to_dataframe_carries_each_poses_holding():
    hand, params = HANDS["table3-best"]
    res = hs.workspace(hand, params, grid=COARSE)  # detail=True
    df = res.to_dataframe(stability=True, kp=150.0)
    ua = df[df.under_actuated]
    assert len(ua) == res.under_actuated and df.loc[~df.under_actuated, "kp_star"].isna().all()
    # Row by row, the module's numbers for that pose (recomputed from its position and orientation).
    pick = ua.sample(5, random_state=0)
    p = pick[["x", "y", "z"]].to_numpy()
    R = COARSE.rotations[pick["orientation"].to_numpy()]
    s = grasp_stability(hand, params, ModelOptions(), p, R, kp=150.0)
    assert np.allclose(pick["kp_star"], s.kp_star, rtol=1e-9)
    assert (pick["held"].to_numpy() == (s.kp_star < 150.0)).all()
    assert np.allclose(pick["force_margin_servo"], s.force_margin_servo, rtol=1e-9)
    assert "kp_star" not in res.to_dataframe().columns


def test_mujoco_unstable_poses_leave_at_the_predicted_rate():
    """Under force control the predicted-unstable poses of the symmetric hand leave MuJoCo at
    the growth rate of their negative eigenvalue with MuJoCo's own mass matrix: the median of
    measured / predicted within 30 % (the issue's target), each pose within a factor 2.5
    (benchmarks/bench_holding.py --growth runs 20 poses of four hands)."""
    pytest.importorskip(
        "mujoco",
        reason="MuJoCo (the interop extra) is not installed: pip install -e '.[interop]' (make test installs it)",
    )
    from handsynth.interop.mujoco_check import check_growth

    out = check_growth(hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, grid="coarse", samples=6, seed=0)
    ratio = out["ratio"]
    assert len(ratio) == 6 and np.isfinite(ratio).all(), out
    assert 0.7 <= np.median(ratio) <= 1.3, out
    assert ((ratio > 1 / 2.5) & (ratio < 2.5)).all(), out


def _fa_potential(hand, p0, R0, q0, tau, y, t, kp):
    """A fully actuated hand's potential along the manifold: joint torques ``tau`` held,
    servos of stiffness ``kp`` set at ``q0`` on every joint, no springs."""
    dp, dw = y[:3], y[3:]
    W = np.array([[0, -dw[2], dw[1]], [dw[2], 0, -dw[0]], [-dw[1], dw[0], 0]])
    p, R = p0 + t * dp, expm(t * W) @ R0
    V = 0.0
    for i in range(3):
        q = _ik(hand, i, p + R @ hand.contact_array[i], q0[i])
        V += -tau[i] @ q + 0.5 * kp * np.sum((q - q0[i]) ** 2)
    return V


@pytest.mark.parametrize("name", ["symmetric", "abduction-thumb"])
def test_fully_actuated_kp_star_from_the_potential_of_the_squeeze(name):
    """Fully actuated poses (a servo on every joint, no springs): the squeeze is an internal
    force (no net force or moment on the object) that pushes at every contact; the servoed
    potential ``-tau . q + kp/2 |q - q0|^2`` along the manifold (central differences, written
    here) turns convex exactly at the module's kp*; kp* scales with the squeeze."""
    from handsynth.model.stability import fully_actuated_stiffness

    hand, params = HANDS[name]
    options = ModelOptions()
    res = hs.workspace(hand, params, grid=COARSE, engine="numpy")
    pick = np.random.default_rng(3).choice(res.pose_indices("fully_actuated"), size=3, replace=False)
    p, R = COARSE.positions[pick // COARSE.n_orientations], COARSE.rotations[pick % COARSE.n_orientations]
    out = fully_actuated_stiffness(hand, params, options, p, R)
    assert out["fully"].all() and out["grasped"].all()
    st = pose_statics(hand, params, options, p, R)
    h_ = as_hand(hand)
    h = 1e-3
    for n in range(len(p)):
        lam, r = out["lam"][n], st["c"][n] - p[n]
        assert np.abs(lam.sum(axis=0)).max() < 1e-9 and np.abs(np.cross(r, lam).sum(axis=0)).max() < 1e-9
        assert (np.einsum("ix,ix->i", lam, st["n_in"][n]) >= 1 - 1e-9).all()
        # Joint torques holding the squeeze: tau_i = J_fi^T lambda_i (eq. 6), by central differences.
        tau = []
        for i in range(3):
            J = np.empty((3, 3))
            for j in range(3):
                e = np.zeros(3)
                e[j] = 1e-7
                J[:, j] = (forward_kinematics(h_, i, (st["q"][n, i] + e)[None])[1][0]
                           - forward_kinematics(h_, i, (st["q"][n, i] - e)[None])[1][0]) / 2e-7  # fmt: skip
            tau.append(J.T @ lam[i])
        tau = np.array(tau)

        def hessian(kp, n=n, tau=tau):
            ys = np.eye(6)
            H = np.empty((6, 6))
            for a in range(6):
                for b in range(a, 6):
                    y = ys[a] + ys[b] if b != a else ys[a]
                    v = {t: _fa_potential(h_, p[n], R[n], st["q"][n], tau, y, t * h, kp) for t in (-1, 0, 1)}
                    H[a, b] = (v[1] - 2 * v[0] + v[-1]) / h**2
            diag = np.diag(H).copy()
            for a in range(6):
                for b in range(a + 1, 6):
                    H[a, b] = H[b, a] = 0.5 * (H[a, b] - diag[a] - diag[b])
            return H

        k = out["kp_star"][n]
        assert np.isfinite(k) and k > 0
        below, above = np.linalg.eigvalsh(hessian(0.97 * k))[0], np.linalg.eigvalsh(hessian(1.03 * k))[0]
        assert below < 0 < above, (name, n, k, below, above)
    # Twice the squeeze needs twice the stiffness: H_r is linear in lambda, the servo term is not.
    twice = fully_actuated_stiffness(hand, params, options, p, R, squeeze=2.0)
    assert np.allclose(twice["kp_star"], 2 * out["kp_star"], rtol=1e-9)


def test_fully_actuated_stiffness_in_chunks_is_the_same(monkeypatch):
    import handsynth.model.stability as stab

    hand, params = HANDS["table3-best"]
    res = hs.workspace(hand, params, grid=COARSE)
    idx = res.pose_indices("fully_actuated")[:700]
    p, R = COARSE.positions[idx // COARSE.n_orientations], COARSE.rotations[idx % COARSE.n_orientations]
    whole = stab.fully_actuated_stiffness(hand, params, ModelOptions(), p, R)
    monkeypatch.setattr(stab, "FA_CHUNK", 64)
    parts = stab.fully_actuated_stiffness(hand, params, ModelOptions(), p, R)
    assert whole["grasped"].sum() > 100
    assert all(np.array_equal(whole[k], parts[k], equal_nan=True) for k in whole)
