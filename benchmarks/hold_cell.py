"""One lattice boundary cell held in MuJoCo after its path (issue 39 item 36).

Usage: ``MUJOCO_GL=egl python benchmarks/hold_cell.py [--cells 16946 31512 15294] [--hold 0.3]``.

The symmetric hand (§5.4, kp 100 k2) on the paper grid's lattice (``reachable(method="lattice")``
with every cell checked by continuation, about 3 minutes). For each cell, with MuJoCo's nearly
rigid contacts (``contacts="rigid"``) and tips of 0.001 L:

1. the cell's model path (:func:`handsynth.manipulate.path_to`, 10 steps a lattice edge) is
   replayed as ``benchmarks/replay_lattice.py`` replays it (0.03 s a step) and its last commands
   held ``--hold`` seconds: the end's and the hold's errors;
2. the cell's pose placed fresh at the model's equilibrium (pinned 0.1 s, as ``check_holding``
   does) and held at kp 100; MuJoCo's own kp* there, by bisection, under three contact settings;
3. the basin: from MuJoCo's rest at the fresh placement, the state moved ``s`` times toward the
   replay's end state (all of it, its finger joints only, its object only), velocities zero,
   and held at the path's last commands.

Measured 2026-12-25 (x86-64, 2 cores, the three +y cells; the full figures are in
benchmarks/README.md "After the path"):

- replay, held 0.3 s: 16946 lost (1,046 % L, 81 deg; also at 0.0075 and 0.12 s a step, so not
  the pace), 31512 and 15294 held;
- placed fresh at kp 100, all three are held; MuJoCo's own kp* with rigid contacts is 4-7 %
  below the model's (an earlier run: 2-3 %); the export's and the stiff contacts move it by up
  to +16 %;
- 16946's path end is 0.18 deg from MuJoCo's rest: half that step is held, three quarters is
  lost; the kept cells' ends lie 0.5-0.6 deg from theirs and are held from 1.5 times as far.
  With velocities zeroed at the path end 16946 is still lost, its contacts inside their cones
  all the way (|f_t|/f_n 0.45 at mu 0.7 until the object goes);
- what it is not: the cone (elliptic; friction doubled still loses it), the servo model (the
  path's commands equal the placement's feed-forward to 1e-5), the contacts' creep (1e-3 L on
  the object, which moves the model's kp* by at most 0.6), the pose (the model's kp* at MuJoCo's
  end pose is 94.8).

So the model's linear answer is right (the equilibrium exists and is stable, with kp* a few per cent
above MuJoCo's rigid limit), and the hold is lost because the equilibrium's basin of attraction is
smaller than the replay's tracking error in the fingers' directions, which kp* and the first-order
margins (S10-S12) do not measure.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import handsynth as hs
from handsynth import manipulate as mp
from handsynth.hands.actuation import INDEPENDENT
from handsynth.interop import mujoco_check as mc
from handsynth.interop.mujoco_replay import _actuator_ids, replay_path
from handsynth.model.kinematics import as_hand
from handsynth.model.stability import grasp_stability
from handsynth.model.statics import pose_statics

KP = 100.0
L = 0.1
TIP = 0.001


def _held(model, data, adr, R, seconds: float) -> float:
    """Run ``seconds`` and return the object's turn from ``R`` (deg)."""
    import mujoco

    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(R).reshape(9))
    for _ in range(int(round(seconds / model.opt.timestep))):
        mujoco.mj_step(model, data)
    return math.degrees(mc._turn(quat, data.qpos[adr + 3 : adr + 7]))


def _mujoco_kp_star(hand, params, options, sample, kind: str, kp_star: float, hold: float) -> str:
    """MuJoCo's threshold servo stiffness at ``sample`` by bisection in [0.9, 1.3] kp*."""
    h = as_hand(hand)
    model, data = mc._sticking_model(h, params, options, L, TIP)
    mc.set_contacts(model, kind)

    def held(kp: float) -> bool:
        drift, angle = mc.simulate_pose(model, data, sample, hold, L, servo=kp * params.k2,
                                        pin=(kp * params.k2, mc.PIN_SECONDS))  # fmt: skip
        return drift < mc.HOLD_DRIFT and angle < mc.HOLD_ANGLE

    lo, hi = 0.9 * kp_star, 1.3 * kp_star
    if held(lo):
        return "held at 0.9 kp*"
    if not held(hi):
        return "lost at 1.3 kp*"
    for _ in range(5):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if held(mid) else (mid, hi)
    return f"[{lo:.1f}, {hi:.1f}] ({100 * (0.5 * (lo + hi) / kp_star - 1):+.1f} %)"


def main() -> None:
    import mujoco

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, nargs="+", default=[16946, 31512, 15294])
    ap.add_argument("--hold", type=float, default=0.3)
    args = ap.parse_args()
    hand, params, options = hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, hs.ModelOptions()
    h = as_hand(hand)
    t0 = time.perf_counter()
    r = mp.reachable(hand, params=params, kp=KP, grid=hs.get_grid("paper"), method="lattice", check=10**9)
    print(f"lattice: {r.n:,} cells, the check reached {r.lattice.confirmed:,}, {time.perf_counter() - t0:.0f} s")
    for k in args.cells:
        traj = mp.path_to(hand, r, k, params=params, steps=10)
        p, R = traj.p[-1], traj.R[-1]
        st = pose_statics(hand, params, options, p[None], R[None])
        kp_star = float(grasp_stability(hand, params, options, p[None], R[None]).kp_star[0])
        print(f"cell {k}: p {np.round(p, 4).tolist()}, kp* {kp_star:.2f}, path {traj.steps} steps ({traj.stop}), "
              f"friction margin {traj.margin[-1]:.3f}, smallest eigenvalue {traj.min_eigenvalue[-1]:.3f} "
              "k2")  # fmt: skip
        res = replay_path(hand, traj, params, options, KP, INDEPENDENT, seconds_per_step=0.03, contacts="rigid",
                          tip_radius=TIP, hold=args.hold)  # fmt: skip
        print(f"  1. replay: end {100 * res.pos_error[-1]:.3f} % L {math.degrees(res.angle_error[-1]):.2f} deg; "
              f"held {args.hold:g} s: {100 * res.hold_pos_error:.3f} % L "
              f"{math.degrees(res.hold_angle_error):.2f} deg")  # fmt: skip
        sample = dict(q=st["q"][0].ravel(), p=p * L, R=R, actuation=st["tau_a"][0].ravel())
        kinds = {kind: _mujoco_kp_star(hand, params, options, sample, kind, kp_star, args.hold)
                 for kind in ("rigid", "export", "stiff")}  # fmt: skip
        print("  2. MuJoCo's kp* placed fresh: " + "; ".join(f"{kind} {v}" for kind, v in kinds.items()))
        # 3. the basin, toward the replay's end state
        model, data = mc._sticking_model(h, params, options, L, TIP)
        mc.set_contacts(model, "rigid")
        ids = _actuator_ids(model, INDEPENDENT)
        adr = mc._place(model, data, {"q": traj.q[0], "p": traj.p[0] * L, "R": traj.R[0]})
        mc._servo(model, KP * params.k2)
        data.ctrl[ids] = traj.u[0]
        mc._pinned(model, data, adr, mc.PIN_SECONDS)
        n_sub = int(round(0.03 / model.opt.timestep))
        for s in range(1, len(traj.u)):
            for j in range(1, n_sub + 1):
                data.ctrl[ids] = traj.u[s - 1] + (traj.u[s] - traj.u[s - 1]) * j / n_sub
                mujoco.mj_step(model, data)
        end = data.qpos.copy()
        mc._start(model, data, sample, KP * params.k2, (KP * params.k2, mc.PIN_SECONDS))
        _held(model, data, adr, R, 0.2)
        rest = data.qpos.copy()
        fingers = [model.joint(f"finger{i}_joint{j}").qposadr[0] for i in (1, 2, 3) for j in (1, 2, 3)]
        masks = {"all": np.ones(len(end), bool), "joints": np.zeros(len(end), bool),
                 "object": np.zeros(len(end), bool)}  # fmt: skip
        masks["joints"][fingers] = True
        masks["object"][adr : adr + 7] = True
        gap = math.degrees(mc._turn(rest[adr + 3 : adr + 7], end[adr + 3 : adr + 7]))
        line = f"  3. basin (end - rest: {gap:.2f} deg)"
        for name, mask in masks.items():
            turns = []
            for scale in (0.25, 0.5, 0.75, 1.0, 1.5):
                q = rest.copy()
                q[mask] += scale * (end[mask] - rest[mask])
                q[adr + 3 : adr + 7] /= np.linalg.norm(q[adr + 3 : adr + 7])
                data.qpos[:], data.qvel[:] = q, 0.0
                data.ctrl[ids] = traj.u[-1]
                mujoco.mj_forward(model, data)
                turns.append(f"{scale:g}x {_held(model, data, adr, R, args.hold):.1f}")
            line += f"; {name}: " + ", ".join(turns) + " deg"
        print(line, flush=True)
        mc._release(model)


if __name__ == "__main__":
    main()
