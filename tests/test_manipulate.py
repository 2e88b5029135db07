"""Quasi-static manipulation (issue 22): the energy minimum against the static model and the
stability model, continuation, couplings, the reachable workspace."""

from __future__ import annotations

import numpy as np
import pytest

from handsynth import manipulate as mp
from handsynth.design import DEFAULT_OPTIONS, SYMMETRIC_HAND, SYMMETRIC_PARAMS, ModelOptions, ParameterError
from handsynth.grid import get_grid
from handsynth.hands.actuation import INDEPENDENT, Actuation, Motor
from handsynth.hands.handfile import dump_hand, load_hand, parse_hand
from handsynth.model.kinematics import as_hand
from handsynth.model.stability import grasp_stability, reduced_hessian
from handsynth.model.statics import pose_statics

KP = 100.0
PATH = "t1=0.06,t2=-0.03@60;m1=0.05@40;t3=0.04,m2=-0.04@50"
COUPLED = ("schunk-sdh2-coupled", "ihy-general-coupled", "yale-model-o-coupled")


def _preset(name):
    hf = load_hand(name)
    options = ModelOptions(limits=hf.limits) if hf.limits is not None else DEFAULT_OPTIONS
    return hf, hf.hand, hf.params(), options


@pytest.fixture(scope="module")
def symmetric_path():
    g = mp.start_grasp(SYMMETRIC_HAND, kp=KP)
    return g, mp.follow(SYMMETRIC_HAND, g, PATH, kp=KP)


def test_every_step_is_a_static_equilibrium_with_the_servo_forces(symmetric_path):
    """Eq. 10 at every step: the static model's actuation at the step's pose (its own solve of
    J_a^T a = k2 J^T K (q - delta)) is the servos' kp (u - B q)."""
    _, tr = symmetric_path
    assert tr.completed and tr.steps == 150
    st = pose_statics(SYMMETRIC_HAND, SYMMETRIC_PARAMS, DEFAULT_OPTIONS, tr.p, tr.R)
    k2 = SYMMETRIC_PARAMS.k2
    tau = st["tau_a"] / k2
    scale = np.abs(tr.servo).max()
    np.testing.assert_allclose(tau[:, 1::2], tr.servo[:, :3], atol=1e-10 * scale)  # tendon tensions
    np.testing.assert_allclose(tau[:, 0::2], tr.servo[:, 3:], atol=1e-10 * scale)  # joint-1 motors
    np.testing.assert_allclose(st["q"], tr.q, atol=1e-12)


def test_every_step_passes_the_static_workspace_and_is_held(symmetric_path):
    """The static workspace's own tests (friction, tendons, limits, J_a) and the stability
    model's held(kp), at every step."""
    _, tr = symmetric_path
    st = pose_statics(SYMMETRIC_HAND, SYMMETRIC_PARAMS, DEFAULT_OPTIONS, tr.p, tr.R)
    assert st["under"].all()
    s = grasp_stability(SYMMETRIC_HAND, SYMMETRIC_PARAMS, DEFAULT_OPTIONS, tr.p, tr.R)
    assert s.held(KP).all()
    assert (tr.margin > 0).all() and (tr.min_eigenvalue > 0).all()


def test_a_path_and_its_reverse_return_to_the_start(symmetric_path):
    g, tr = symmetric_path
    back = mp.follow(SYMMETRIC_HAND, mp.Grasp(tr.p[-1], tr.R[-1], tr.u[-1], np.zeros(0)),
                    mp.reverse_path(mp.parse_path(PATH, tr.names)), kp=KP)  # fmt: skip
    assert back.completed
    np.testing.assert_allclose(back.p[-1], g.p, atol=1e-9)
    np.testing.assert_allclose(back.R[-1], g.R, atol=1e-9)
    np.testing.assert_allclose(back.u[-1], g.u, atol=1e-12)
    # the same poses backwards, step by step
    np.testing.assert_allclose(back.p[::-1], tr.p, atol=1e-9)


def test_the_newton_hessian_is_the_stability_models_servo_hessian(symmetric_path):
    """At an equilibrium the central-difference Hessian of the energy (M1) along the twist is
    H_r + kp P of the stability model (S7, S9), computed analytically there."""
    _, tr = symmetric_path
    sys = mp.system._System(SYMMETRIC_HAND, SYMMETRIC_PARAMS, DEFAULT_OPTIONS, KP, INDEPENDENT, "numpy")
    unit = SYMMETRIC_PARAMS.__class__(Kr=SYMMETRIC_PARAMS.Kr, Tr=SYMMETRIC_PARAMS.Tr, k2=1.0, mu=SYMMETRIC_PARAMS.mu)
    for k in (0, 75, 150):
        lin = sys._linearize(tr.u[k], tr.p[k], tr.R[k], np.zeros(0))
        st = pose_statics(SYMMETRIC_HAND, unit, DEFAULT_OPTIONS, tr.p[k : k + 1], tr.R[k : k + 1])
        terms = reduced_hessian(SYMMETRIC_HAND, unit, DEFAULT_OPTIONS, st, tr.p[k : k + 1])
        S = terms["H_r"][0] + KP * terms["P"][0]
        np.testing.assert_allclose(lin["K"], S, atol=1e-5 * np.abs(S).max())


def test_the_fast_kernel_follows_the_same_path_as_the_reference():
    g = mp.start_grasp(SYMMETRIC_HAND, kp=KP, engine="numpy")
    a = mp.follow(SYMMETRIC_HAND, g, PATH, kp=KP, engine="numpy")
    b = mp.follow(SYMMETRIC_HAND, g, PATH, kp=KP, engine="fast")
    assert a.steps == b.steps and a.stop == b.stop
    np.testing.assert_allclose(b.p, a.p, atol=1e-10)
    np.testing.assert_allclose(b.R, a.R, atol=1e-10)
    hf, hand, params, options = _preset("yale-model-o-coupled")
    g = mp.start_grasp(hand, params=params, options=options, actuation=hf.actuation, engine="numpy")
    a = mp.follow(hand, g, "spread=0.1,t1=0.05@50", params=params, options=options, actuation=hf.actuation,
                 engine="numpy")  # fmt: skip
    b = mp.follow(hand, g, "spread=0.1,t1=0.05@50", params=params, options=options, actuation=hf.actuation)
    assert a.steps == b.steps == 50
    np.testing.assert_allclose(b.p, a.p, atol=1e-10)


@pytest.mark.parametrize("name", COUPLED)
def test_coupled_hands_keep_their_gears_and_balance_at_every_step(name):
    """The thumb's joint 1 stays at 0, the spread gear keeps theta_21 = -theta_31, the tendons'
    tensions and the spread motor's torque theta_21 - theta_31 ... are the static model's."""
    hf, hand, params, options = _preset(name)
    assert hf.coupled and hf.actuation.n_inputs == 4 and hf.actuation.n_constraints == 2
    g = mp.start_grasp(hand, params=params, options=options, actuation=hf.actuation, kp=KP)
    tr = mp.follow(hand, g, "spread=0.1@40;t1=0.05,t2=0.02@40", params=params, options=options,
                  actuation=hf.actuation, kp=KP)  # fmt: skip
    assert tr.steps >= 20, tr.stop
    np.testing.assert_allclose(tr.q[:, 0, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(tr.q[:, 1, 0], -tr.q[:, 2, 0], atol=1e-12)
    # the motor coordinate follows its command through the servo: m = (th21 - th31) / 2
    st = pose_statics(hand, params, options, tr.p, tr.R)
    tau = st["tau_a"] / params.k2
    scale = np.abs(tr.servo).max()
    np.testing.assert_allclose(tau[:, 1::2], tr.servo[:, :3], atol=1e-10 * scale)
    np.testing.assert_allclose(tau[:, 2] - tau[:, 4], tr.servo[:, 3], atol=1e-10 * scale)
    assert st["under"].all()
    # the holding test on the gears' tangent space (the stability model's H_r + kp P restricted,
    # M3) is the central-difference Hessian of the energy restricted there
    sys = mp.system._System(hand, params, options, KP, hf.actuation, "numpy")
    for k in (0, tr.steps // 2, tr.steps):
        lin = sys._linearize(tr.u[k], tr.p[k], tr.R[k], tr.reaction[k])
        A = lin["K"][6:, :6]
        Z = np.linalg.svd(A)[2][2:].T
        fd = np.linalg.eigvalsh(Z.T @ lin["K"][:6, :6] @ Z)[0]
        assert abs(fd - tr.min_eigenvalue[k]) < 1e-4 * abs(tr.min_eigenvalue[k]) + 1e-6, (k, fd, tr.min_eigenvalue[k])


def test_a_coupled_hand_with_its_couplings_removed_is_todays_hand():
    """The coupled preset's geometry is the free preset's; with the paper's actuation its held
    poses are the stability model's held(kp), pose by pose."""
    coupled, hand, params, options = _preset("yale-model-o-coupled-paper-ranges")  # > 100 held poses on coarse
    free = load_hand("yale-model-o-paper-ranges")
    assert free.actuation is None and as_hand(free.hand).close_to(as_hand(hand))
    grid = get_grid("coarse")
    p, R = grid.poses(0, grid.n_poses)
    sys = mp.system._System(hand, params, options, KP, INDEPENDENT)
    st = pose_statics(hand, params, options, p, R)
    k = np.flatnonzero(st["kinematic"])
    v = mp.checks._validate(sys, p[k], R[k], np.zeros(6))
    s = grasp_stability(hand, params, options, p[k], R[k])
    assert s.held(KP).sum() > 100
    np.testing.assert_array_equal(v["reason"] == "", s.held(KP))
    # and the coupled validity is stricter only through the gears' tangent space
    sys_c = mp.system._System(hand, params, options, KP, coupled.actuation)
    vc = mp.checks._validate(sys_c, p[k], R[k], np.zeros(4))
    assert not ((vc["reason"] == "") & ~st["under"][k]).any()


def test_stop_reasons_name_what_failed():
    """The step after a path's last is the one that fails, for the reason named: a tendon whose
    tension runs down to zero, a finger at its limit, a minimum that ends."""
    g = mp.start_grasp(SYMMETRIC_HAND, kp=KP)
    slack = mp.follow(SYMMETRIC_HAND, g, "t1=1@500", kp=KP)  # more excursion on the thumb: its pretension goes
    assert slack.stop == "tendon 1 slack"
    assert 0 < slack.servo[-1, 0] < 0.02 * slack.servo[0, 0]  # the tension ran down to zero
    for path in ("t1=1@500", "t1=-1@500", "m1=1@500"):
        tr = mp.follow(SYMMETRIC_HAND, g, path, kp=KP)
        assert not tr.completed and tr.steps < 500
        nxt = tr.u[-1] + (tr.u[-1] - tr.u[-2])
        again = mp.follow(SYMMETRIC_HAND, mp.Grasp(tr.p[-1], tr.R[-1], tr.u[-1], np.zeros(0)), "", kp=KP,
                         commands=nxt[None])  # fmt: skip
        assert again.stop == tr.stop and again.steps == 0
        if tr.stop.startswith("limit"):  # the last pose is still inside the kinematic workspace
            st = pose_statics(SYMMETRIC_HAND, SYMMETRIC_PARAMS, DEFAULT_OPTIONS, tr.p[-1:], tr.R[-1:])
            assert st["kinematic"].all()


def test_reachable_on_the_grid_is_connected_valid_and_checked_by_continuation():
    grid = get_grid("coarse")
    r = mp.reachable(SYMMETRIC_HAND, grid=grid, kp=KP)
    assert r.method == "grid" and r.n > 100
    assert r.n <= r.valid <= r.under_actuated
    # every reached cell is held there (the stability model, pose by pose)
    s = grasp_stability(SYMMETRIC_HAND, SYMMETRIC_PARAMS, DEFAULT_OPTIONS, r.p, r.R)
    assert s.held(KP).all()
    # connected: a breadth-first search from the start over the graph reaches them all
    valid = np.zeros(grid.n_poses, bool)
    valid[r.grid_cells] = True
    A = mp.neighbour_graph(grid, valid)
    seen = {int(r.grid_cells[0])}
    todo = [int(r.grid_cells[0])]
    while todo:
        nxt = []
        for c in todo:
            for d in np.concatenate([A.indices[A.indptr[c] : A.indptr[c + 1]], A.T.tocsr()[c].indices]):
                if int(d) not in seen:
                    seen.add(int(d))
                    nxt.append(int(d))
        todo = nxt
    assert seen == set(r.grid_cells.tolist())
    # what the continuation runs reach, the graph reaches (where their nearest grid pose is valid)
    assert r.agreement is not None and r.agreement > 0.99
    assert r.off_grid < 0.5


def test_reachable_of_a_coupled_hand_is_sampled_and_keeps_its_gears():
    hf, hand, params, options = _preset("yale-model-o-coupled")
    r = mp.reachable(hand, params=params, options=options, actuation=hf.actuation, kp=KP, grid=get_grid("coarse"),
                    rays=12, ray_length=0.3, ray_step=0.01, method="continuation")  # fmt: skip
    assert r.method == "continuation" and r.n > 12
    rng = r.ranges()
    assert rng["x"][1] > rng["x"][0]
    # the mirror gear keeps the object on the plane y = 0 for this mirror-symmetric hand
    assert abs(rng["y"][0]) < 0.05 and abs(rng["y"][1]) < 0.05
    st = pose_statics(hand, params, options, r.p, r.R)
    assert st["under"].all()


def test_actuation_files_and_errors(tmp_path):
    hf = load_hand("schunk-sdh2-coupled")
    text = dump_hand(hf.hand, "x", actuation=hf.actuation)
    import tomllib

    back = parse_hand(tomllib.loads(text))
    assert back.actuation == hf.actuation
    assert load_hand("schunk-sdh2").actuation is None
    base = {"design": {"pr": 1.5, "l": 0.5, "or": 0.5, "alpha": 2.0, "beta": 2.0}}
    with pytest.raises(ParameterError, match="actuation.fixed.4"):
        parse_hand({**base, "actuation": {"fixed": {"4": 0.0}}})
    with pytest.raises(ParameterError, match="exactly one motor or fixed"):
        parse_hand({**base, "actuation": {"fixed": {"1": 0.0}, "motor": [{"fingers": [1, 2]}]}})
    with pytest.raises(ParameterError, match="ratio"):
        Motor("spread", (1, 2), (1.0, 0.0))
    with pytest.raises(ParameterError, match="t1"):
        Motor("t1", (0,), (1.0,))
    a = Actuation((Motor("spread", (1, 2), (1.0, -1.0)), Motor("m1", (0,), (1.0,))))
    B, C, c0 = a.matrices(SYMMETRIC_PARAMS, np.ones(3))
    np.testing.assert_allclose(B[3, [3, 6]], [0.5, -0.5])  # spread: m = (theta_21 - theta_31) / 2
    assert C.shape == (1, 9) and abs(C[0, 3] - C[0, 6]) < 1e-15  # the gear: theta_21 + theta_31 = 0


def test_path_errors_name_the_part():
    names = INDEPENDENT.names
    with pytest.raises(ParameterError, match="NAME=CHANGE with NAME one of: t1, t2, t3, m1, m2, m3"):
        mp.parse_path("x1=0.1", names)
    with pytest.raises(ParameterError, match="'abc' is not a number"):
        mp.parse_path("t1=abc", names)
    with pytest.raises(ParameterError, match="step count"):
        mp.parse_path("t1=0.1@x", names)
    with pytest.raises(ParameterError, match="kp"):
        mp.follow(SYMMETRIC_HAND, "auto", "t1=0.1", kp=-1)
    with pytest.raises(ParameterError, match="start"):
        mp.start_grasp(SYMMETRIC_HAND, (0.0, 0.0))
    with pytest.raises(ParameterError, match="start = 3 must be 'auto' or 3 or 6 numbers"):
        mp.start_grasp(SYMMETRIC_HAND, 3)
    with pytest.raises(ParameterError, match="path = 7 must be a string"):
        mp.follow(SYMMETRIC_HAND, "auto", 7)
    with pytest.raises(ParameterError, match=r"commands: shape \(2, 3\) must be \(steps, 6\)"):
        mp.follow(SYMMETRIC_HAND, "auto", "", commands=np.zeros((2, 3)))
    with pytest.raises(ParameterError, match="no held equilibrium"):
        mp.start_grasp(SYMMETRIC_HAND, (0.0, 0.0, 3.0))


# -- MuJoCo: the same commands on the exported MJCF --------------------------------------------------
def test_mujoco_follows_the_predicted_path_of_a_plain_and_a_coupled_hand():
    """The object's trajectory in MuJoCo (position servos, the couplings as equality constraints and
    a coupling tendon) stays within 2 % L and 2 deg of the prediction; where the model's path ends
    for a slack tendon, MuJoCo's object departs from the path within a few steps."""
    pytest.importorskip(
        "mujoco",
        reason="MuJoCo (the interop extra) is not installed: pip install -e '.[interop]' (make test installs it)",
    )
    import math

    from handsynth.interop.mujoco_replay import replay_path

    cases = [("paper-symmetric", "m1=0.1@100"), ("paper-symmetric", "t1=1@500"),
             ("yale-model-o-coupled", "spread=0.2@100")]  # fmt: skip
    for name, path in cases:
        hf, hand, params, options = _preset(name)
        act = hf.actuation or INDEPENDENT
        g = mp.start_grasp(hand, params=params, options=options, actuation=act, kp=KP)
        tr = mp.follow(hand, g, path, params=params, options=options, actuation=act, kp=KP)
        r = replay_path(hand, tr, params, options, KP, act, path=path, name=name)
        assert r.max_pos_error < 0.02 and r.max_angle_error < math.radians(2.0), (
            name,
            path,
            r.max_pos_error,
            math.degrees(r.max_angle_error),
        )
        if tr.stop == "tendon 1 slack":
            assert r.extra > 0 and r.depart_after is not None and r.depart_after <= 10
        else:
            assert tr.completed and r.extra == 0


def test_mjcf_couplings_are_equalities_and_a_coupling_tendon():
    mujoco = pytest.importorskip(
        "mujoco",
        reason="MuJoCo (the interop extra) is not installed: pip install -e '.[interop]' (make test installs it)",
    )
    from handsynth.interop.export import to_mjcf

    hf, hand, params, options = _preset("schunk-sdh2-coupled")
    m = mujoco.MjModel.from_xml_string(to_mjcf(hand, params, options, couplings=hf.actuation))
    names = [m.actuator(a).name for a in range(m.nu)]
    assert names == ["finger1_tendon_motor", "finger2_tendon_motor", "finger3_tendon_motor", "spread_motor"]
    assert m.neq == 2
    d = mujoco.MjData(m)
    # hold the spread motor's servo at 0.3 rad: both fingers turn, in opposite senses, finger 1 stays
    m.actuator_biastype[3] = mujoco.mjtBias.mjBIAS_AFFINE
    m.actuator_gainprm[3, 0], m.actuator_biasprm[3, :3] = 5.0, (0.0, -5.0, 0.0)
    d.ctrl[3] = 0.3
    # a torque on finger 3's joint 1 (the gear must pass it to finger 2) and on finger 1's (fixed)
    d.qfrc_applied[m.joint("finger3_joint1").dofadr[0]] = 0.5
    d.qfrc_applied[m.joint("finger1_joint1").dofadr[0]] = 0.5
    for _ in range(20000):
        mujoco.mj_step(m, d)
    q = [d.qpos[m.joint(f"finger{i}_joint1").qposadr[0]] for i in (1, 2, 3)]
    # the servo on m = (th21 - th31) / 2 gives way by the torque over its stiffness, shared by the gear
    assert abs(q[0]) < 1e-3 and abs(q[1] + q[2]) < 1e-3
    assert abs(q[1] - (0.3 - 0.5 / 5.0)) < 0.01, q


# -- the command line ---------------------------------------------------------------------------------
def test_cli_manipulate_prints_writes_and_refuses(capsys, tmp_path):
    import json

    from tests.conftest import run_cli

    out_pq, png = tmp_path / "path.parquet", tmp_path / "path.png"
    code, out, err = run_cli(capsys, "manipulate", "--path", "t1=0.05,t2=-0.03@40;m1=0.05@20", "--json",
                             "--out", str(out_pq), "--plot", str(png))  # fmt: skip
    assert code == 0, err
    data = json.loads(out)
    assert data["steps"] == 60 and data["stop"] == "end of path" and data["actuators"][:3] == ["t1", "t2", "t3"]
    import pandas as pd

    df = pd.read_parquet(out_pq)
    assert len(df) == 61 and {"u_t1", "x", "rz", "force_m1", "margin"} <= set(df.columns)
    # the file's rows are the library's path
    tr = mp.follow(SYMMETRIC_HAND, "auto", "t1=0.05,t2=-0.03@40;m1=0.05@20")
    np.testing.assert_allclose(df[["x", "y", "z"]].to_numpy(), tr.p, atol=1e-12)
    assert png.read_bytes()[:4] == b"\x89PNG"
    code, out, err = run_cli(capsys, "manipulate", "--hand", "yale-model-o-coupled", "--path", "spread=0.1@20")
    assert code == 0 and "spread (+1 f2, -1 f3), f1 fixed at 0" in out and "20 of 20 steps, end of path" in out
    for argv, needle in ((["--path", "m9=1"], "NAME=CHANGE with NAME one of: t1, t2, t3, m1, m2, m3"),
                         (["--path", "t1=1", "--kp", "0"], "--kp = 0.0 is outside the allowed range (0, 1e+06]"),
                         (["--path", "t1=1", "--start", "0,0"], "--start = '0,0' must be auto or 3 or 6 numbers"),
                         (["--hand", "yale-model-o-coupled", "--path", "m2=0.1"], "one of: t1, t2, t3, spread"),
                         (["--path", "t1=1", "--plot", "x.gif"], "must end in .png or .pdf")):  # fmt: skip
        code, out, err = run_cli(capsys, "manipulate", *argv)
        assert code == 2 and needle in err and len(err.strip().splitlines()) == 1, (argv, err)
    # --uncoupled gives the paper's actuation on the coupled preset
    code, out, err = run_cli(capsys, "manipulate", "--hand", "yale-model-o-coupled", "--uncoupled", "--path",
                             "m2=0.05@10", "--json")  # fmt: skip
    assert code == 0 and json.loads(out)["actuators"] == ["t1", "t2", "t3", "m1", "m2", "m3"]


def test_cli_reach_reports_the_library_numbers(capsys, tmp_path):
    import json

    from tests.conftest import run_cli

    code, out, err = run_cli(capsys, "reach", "--grid", "coarse", "--json", "--plot", str(tmp_path / "r.png"))
    assert code == 0, err
    data = json.loads(out)
    r = mp.reachable(SYMMETRIC_HAND, grid=get_grid("coarse"))
    assert data["reached"] == r.n and data["valid"] == r.valid and data["method"] == "grid"
    assert (tmp_path / "r.png").read_bytes()[:4] == b"\x89PNG"
    code, out, err = run_cli(capsys, "reach", "--grid", "coarse", "--hand", "schunk-sdh2-coupled", "--method",
                             "continuation", "--rays", "4", "--ray-length", "0.2")  # fmt: skip
    assert code == 0 and "continuation samples, a lower bound (a coupled hand" in out and "tilt" in out
    code, out, err = run_cli(capsys, "reach", "--grid", "coarse", "--hand", "schunk-sdh2-coupled", "--spacing", "0.4",
                             "--levels", "1")  # fmt: skip
    assert code == 0 and "cells of the command cover (a coupled hand" in out and "cover      level 1" in out


def test_workspace_of_a_coupled_preset_says_what_it_counts(capsys):
    from tests.conftest import run_cli

    code, out, err = run_cli(capsys, "workspace", "--grid", "coarse", "--hand", "yale-model-o-coupled")
    assert code == 0, err
    assert "couples joint 1 (joint 1: spread (+1 f2, -1 f3), f1 fixed at 0)" in out and "handsynth reach" in out
    code, out, _ = run_cli(capsys, "workspace", "--grid", "coarse", "--hand", "yale-model-o")
    assert code == 0 and "couples joint 1" not in out


def test_export_writes_a_coupled_hand_files_gears_into_the_mjcf(capsys, tmp_path):
    mujoco = pytest.importorskip(
        "mujoco",
        reason="MuJoCo (the interop extra) is not installed: pip install -e '.[interop]' (make test installs it)",
    )
    from tests.conftest import run_cli

    out = tmp_path / "hand.xml"
    code, _, err = run_cli(capsys, "export", "--format", "mjcf", "--hand", "yale-model-o-coupled", "--out", str(out))
    assert code == 0, err
    m = mujoco.MjModel.from_xml_path(str(out))
    assert m.neq == 2 and m.actuator("spread_motor").id >= 0 and m.nu == 4
    code, _, err = run_cli(capsys, "export", "--format", "mjcf", "--hand", "yale-model-o", "--out", str(out))
    assert code == 0 and mujoco.MjModel.from_xml_path(str(out)).neq == 0
