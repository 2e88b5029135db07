"""Probe (issue 20): variations of the growth-rate check (``check_growth``, which
``bench_holding.py --growth`` runs) on eight predicted-unstable poses of the symmetric hand
(coarse grid, finger length 0.1 m): the fingertip radius, MuJoCo's contact model, and the
model's own point constraint.

Usage: ``python benchmarks/probe_efolding.py [--tip R] [--condim6 F] [--connect T]``:
``--tip`` the fingertip sphere's radius (finger lengths), ``--condim6`` contacts with
torsional and rolling friction ``F``, ``--connect`` the fingertips joined to the object's
contact points by MuJoCo ``connect`` equalities of time constant ``T`` (contacts off, no
pinned start). Prints per pose: the smallest eigenvalue of ``H_r``; the predicted growth
rate ``sigma`` from ``H_r`` in MuJoCo's coordinates with MuJoCo's own mass matrix
(``mj_fullM``) on the contact null space, undamped and with the joints' damping (a quadratic
eigenproblem); the measured rate ``ln(d2 / d1) / (t2 - t1)`` between the drift crossing
1e-4 and 1e-2 (and 1e-3 and 1e-2) finger lengths. Results in docs/interop.md.
"""

from __future__ import annotations

import argparse
import math

import mujoco
import numpy as np

import handsynth as hs
from handsynth.interop import mujoco_check as mc
from handsynth.interop.export import TIP_RADIUS, to_mjcf
from handsynth.model.stability import grasp_stability, reduced_hessian
from handsynth.model.statics import pose_statics


def _crossing(ts: np.ndarray, ds: np.ndarray, level: float) -> float:
    above = np.flatnonzero(ds > level)
    return float(ts[above[0]]) if len(above) else math.nan


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tip", type=float, default=TIP_RADIUS)
    ap.add_argument("--condim6", type=float, default=None)
    ap.add_argument("--connect", type=float, default=None)
    ap.add_argument("--dt", type=float, default=None, help="MuJoCo's time step (default the export's)")
    args = ap.parse_args()
    hand, params, options = hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, hs.ModelOptions()
    h, L, _, _, ua = mc._prepare(hand, params, options, "coarse", 8, 0, 0.1)
    p, R = mc._model_poses(ua, L)
    st = grasp_stability(h, params, options, p, R)
    terms = reduced_hessian(h, params, options, pose_statics(h, params, options, p, R), p)
    xml = to_mjcf(h, params, options, finger_length=L, tip_radius=args.tip)
    if args.connect is not None:
        eq = "".join(f'<connect site1="finger{i}_tip" site2="object_contact{i}" solref="{args.connect} 1"/>'
                     for i in (1, 2, 3))  # fmt: skip
        xml = xml.replace("</mujoco>", f"<equality>{eq}</equality></mujoco>")
    model = mujoco.MjModel.from_xml_string(xml)
    model.opt.noslip_iterations = mc.NOSLIP_ITERATIONS
    if args.dt is not None:
        model.opt.timestep = args.dt
    if args.connect is not None:
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    if args.condim6 is not None:
        model.geom_condim[:] = 6
        model.geom_friction[:, 1:3] = args.condim6
    data = mujoco.MjData(model)
    print(f"tip {args.tip:g} L, condim6 {args.condim6}, connect {args.connect}; dt {model.opt.timestep:g} s")
    for k in range(len(ua)):
        pin = None if args.connect is not None else (mc.PIN_SERVO * st.kp_star[k] * params.k2, mc.PIN_SECONDS)
        adr = mc._start(model, data, ua[k], None, pin)
        p0, q0 = data.qpos[adr : adr + 3].copy(), data.qpos[adr + 3 : adr + 7].copy()
        damped = mc.predicted_growth(model, data, terms["Jp"][k], terms["H_r"][k], R[k], L, params.k2)
        saved = model.dof_damping.copy()
        model.dof_damping[:] = 0.0
        undamped = mc.predicted_growth(model, data, terms["Jp"][k], terms["H_r"][k], R[k], L, params.k2)
        model.dof_damping[:] = saved
        ds, ts = [], []
        for n in range(int(round(min(1.0, 2e4 * model.opt.timestep) / model.opt.timestep))):
            mujoco.mj_step(model, data)
            dp = np.linalg.norm(data.qpos[adr : adr + 3] - p0) / L
            angle = mc._turn(q0, data.qpos[adr + 3 : adr + 7])
            ds.append(math.hypot(dp, angle))
            ts.append((n + 1) * model.opt.timestep)
            if ds[-1] > 0.05:
                break
        t_ds = (np.array(ts), np.array(ds))
        t1, t2, t3 = (_crossing(*t_ds, x) for x in (1e-4, 1e-2, 1e-3))
        wide, narrow = math.log(100) / (t2 - t1), math.log(10) / (t2 - t3)
        print(f"pose {k}: lambda_min {st.min_eigenvalue[k]:.3g} k2; sigma predicted {undamped:.3g} /s "
              f"({damped:.3g} damped); measured {wide:.3g} /s (1e-4 to 1e-2 L), {narrow:.3g} (1e-3 to 1e-2); "
              f"first-step drift {ds[0]:.2e} L")  # fmt: skip
    mc._release(model)


if __name__ == "__main__":
    main()
