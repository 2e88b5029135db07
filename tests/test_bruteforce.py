"""Counts pinned against an independent per-pose brute force written here, not in the engines.

The loop below restates the model from the paper and ``docs/model.md`` in plain Python,
one pose and one finger at a time, by other routes than the engines take:

- the planar inverse kinematics by the law of cosines for both angles (the engines use
  ``atan2`` of the link triangle), checked by forward kinematics on every finger;
- the statics as one 15 x 15 linear system per pose: the fingertip forces ``f_i`` and the
  six actuation torques ``aτ`` from ``J_fi^T f_i = tau_i(aτ)`` (eq. 8) and the object's
  equilibrium ``sum f_i = 0``, ``sum (c_i - p) x f_i = 0`` (no external wrench), instead of
  the reciprocal screws, ``J_a`` and eq. (12);
- the friction cone and the tendon signs on that solution (eq. 7, §3.2).

A changed constant, a dropped test or a flipped sign in either engine changes a count here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pytest

from handsynth import HandDesign, JointLimits, ManipulationParams, ModelOptions, evaluate, get_grid


def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


@dataclass(frozen=True)
class Reading:
    """The conventions, written out here from the paper and docs/model.md (not taken from
    ModelOptions' defaults, so that a changed default is caught by behaviour)."""

    theta1_mode: str = "toward"
    theta1: tuple[float, float] = (-math.inf, math.inf)
    theta2: tuple[float, float] = (-math.pi / 2, math.pi / 2)  # proximal link above the palm
    theta3: tuple[float, float] = (0.0, math.pi)  # distal link flexes inward only
    contact_angle: float = math.radians(120)  # §3.2 condition 3
    spring_rest: tuple[float, float] = (0.0, 0.0)  # straight finger
    finger_tol: float = 1e-6
    limit_tol: float = 1e-9
    contact_tol: float = 1e-12

    def options(self) -> ModelOptions:
        """The same conventions as ModelOptions, for the engines."""
        return ModelOptions(
            theta1_mode=self.theta1_mode,
            limits=JointLimits(theta1=self.theta1, theta2=self.theta2, theta3=self.theta3),
            contact_angle=self.contact_angle,
            spring_rest=self.spring_rest,
        )


PAPER = Reading()
STATED = Reading(theta2=(0.0, math.pi / 2), theta3=(0.0, math.pi / 2))  # the text of §3.2


def _solve_finger(design, opts, i, p, c, sign_rule):
    """One finger by the law of cosines; returns (q, a, b, e) or None if it fails."""
    gam = (math.pi, design.alpha, -design.alpha)[i]
    a = np.array([design.rp * math.cos(gam), design.rp * math.sin(gam), 0.0])
    u = np.array([-math.cos(gam), -math.sin(gam), 0.0])
    l, d = design.l, 1.0 - design.l
    hx, hy, dz = c[0] - a[0], c[1] - a[1], c[2] - a[2]
    rho = math.hypot(hx, hy)
    D2 = hx * hx + hy * hy + dz * dz
    if not ((l - d) ** 2 <= D2 <= (l + d) ** 2):
        return None
    sign = sign_rule(hx * u[0] + hy * u[1])
    e = np.array([sign * hx / rho, sign * hy / rho, 0.0]) if rho > 0 else u.copy()
    r = sign * rho
    D = math.sqrt(D2)
    # law of cosines: the elbow angle and the base angle of the link triangle
    theta3 = math.acos(max(-1.0, min(1.0, (D2 - l * l - d * d) / (2 * l * d))))
    base = math.acos(max(-1.0, min(1.0, (l * l + D2 - d * d) / (2 * l * D))))
    theta2 = math.atan2(r, dz) - base
    theta1 = math.atan2(u[0] * e[1] - u[1] * e[0], u[0] * e[0] + u[1] * e[1])
    z = np.array([0.0, 0.0, 1.0])
    b = a + l * (math.sin(theta2) * e + math.cos(theta2) * z)
    tip = b + d * (math.sin(theta2 + theta3) * e + math.cos(theta2 + theta3) * z)
    assert np.allclose(tip, c, atol=1e-9), "forward kinematics do not reach the contact"
    tol = opts.limit_tol
    for th, (lo, hi) in zip((theta1, theta2, theta3), (opts.theta1, opts.theta2, opts.theta3), strict=True):
        if not (lo - tol <= th <= hi + tol):
            return None
    # contact angle between the distal link and the outward normal, by its cosine
    cos_angle = float(np.dot(c - b, c - p)) / (np.linalg.norm(c - b) * np.linalg.norm(c - p))
    if cos_angle > math.cos(opts.contact_angle) + opts.contact_tol:
        return None
    return np.array([theta1, theta2, theta3]), a, b, e


SIGN_RULES = {
    "toward": [lambda ahead: 1.0],
    "front": [lambda ahead: 1.0 if ahead >= 0 else -1.0],
    "any": [lambda ahead: 1.0, lambda ahead: -1.0],
}


def brute_force(design: HandDesign, params: ManipulationParams, grid, opts: Reading) -> dict[str, np.ndarray]:
    """Masks of the three workspaces over the grid, pose by pose."""
    ct = [design.ro * np.array([math.cos(h), math.sin(h), 0.0]) for h in (math.pi, design.beta, -design.beta)]
    n = grid.n_poses
    kin, fa, ua = (np.zeros(n, dtype=bool) for _ in range(3))
    z = np.array([0.0, 0.0, 1.0])
    k2, Kr, Tr, mu = params.k2, params.Kr, params.Tr, params.mu
    d2, d3 = opts.spring_rest
    for k in range(n):
        p = grid.positions[k // grid.n_orientations]
        R = grid.rotations[k % grid.n_orientations]
        cs = [p + R @ ct[i] for i in range(3)]
        fingers = []
        for i in range(3):
            sol = None
            for rule in SIGN_RULES[opts.theta1_mode]:
                sol = _solve_finger(design, opts, i, p, cs[i], rule)
                if sol is not None:
                    break
            if sol is None:
                break
            fingers.append(sol)
        if len(fingers) < 3:
            continue
        kin[k] = True
        # Finger Jacobians: each joint's axis times the lever to the fingertip.
        Js = []
        for (_, a, b, e), c in zip(fingers, cs, strict=True):
            w = _cross(z, e)
            Js.append(np.column_stack([_cross(z, c - a), _cross(w, c - a), _cross(w, c - b)]))
        if any(abs(np.linalg.det(J)) < opts.finger_tol for J in Js):
            continue
        fa[k] = True
        # Unknowns: f_1, f_2, f_3 (9), then aτ_11, aτ_12, aτ_21, ... (6).
        A = np.zeros((15, 15))
        rhs = np.zeros(15)
        for i, ((q, _, _, _), J) in enumerate(zip(fingers, Js, strict=True)):
            rows = slice(3 * i, 3 * i + 3)
            A[rows, 3 * i : 3 * i + 3] = J.T  # J_fi^T f_i - tau_i(aτ) = 0
            A[3 * i + 0, 9 + 2 * i] = -1.0  # tau_i1 = aτ_i1
            A[3 * i + 1, 10 + 2 * i] = -1.0  # tau_i2 = aτ_i2 - k2 (th2 - d2)
            rhs[3 * i + 1] = -k2 * (q[1] - d2)
            A[3 * i + 2, 10 + 2 * i] = -Tr  # tau_i3 = Tr aτ_i2 - k2 Kr (th3 - d3)
            rhs[3 * i + 2] = -k2 * Kr * (q[2] - d3)
            A[9:12, 3 * i : 3 * i + 3] = np.eye(3)  # sum f_i = 0
            lever = cs[i] - p
            A[12:15, 3 * i : 3 * i + 3] = [[0, -lever[2], lever[1]], [lever[2], 0, -lever[0]],
                                           [-lever[1], lever[0], 0]]  # fmt: skip
        try:
            x = np.linalg.solve(A, rhs)
        except np.linalg.LinAlgError:
            continue
        if not np.allclose(A @ x, rhs, atol=1e-9 * max(1.0, np.abs(rhs).max())):
            continue
        f, tau_a = x[:9].reshape(3, 3), x[9:]
        if not all(tau_a[2 * i + 1] > 0 for i in range(3)):  # every tendon pulls
            continue
        ok = True
        for i in range(3):
            nrm = (p - cs[i]) / np.linalg.norm(p - cs[i])
            fn = float(f[i] @ nrm)
            if not (fn > 0 and np.linalg.norm(f[i] - fn * nrm) <= mu * fn):
                ok = False
                break
        ua[k] = ok
    return {"kinematic": kin, "fully_actuated": fa, "under_actuated": ua}


# name: (design, params, the brute force's reading, the engines' options)
CASES = {
    "symmetric": (HandDesign(Pr=1.5, l=0.5, Or=0.5), ManipulationParams(Kr=7, Tr=0.9), PAPER, ModelOptions()),
    "table3-best": (HandDesign(Pr=1.25, l=0.5, Or=0.3), ManipulationParams(Kr=4, Tr=0.8, k2=3.0), PAPER, None),
    "skewed-front-stated": (
        HandDesign(Pr=1.5, l=0.5, Or=0.5, alpha=1.2, beta=0.9),
        ManipulationParams(Kr=20, Tr=1.1, mu=0.5),
        replace(STATED, theta1_mode="front"),
        ModelOptions(theta1_mode="front", limits=JointLimits.preset("stated")),
    ),
    "custom-any": (
        HandDesign(Pr=1.0, l=0.6, Or=0.45, alpha=1.0, beta=1.3),
        ManipulationParams(Kr=2, Tr=0.7),
        Reading(
            theta1_mode="any",
            theta1=(-0.6, 0.6),
            theta3=(0.1, 2.8),
            contact_angle=math.radians(105),
            spring_rest=(-0.4, 0.2),
        ),
        "reading",
    ),  # fmt: skip
}


@pytest.fixture(scope="module")
def brute():
    grid = get_grid("coarse")
    return {name: brute_force(d, m, grid, r) for name, (d, m, r, _) in CASES.items()}


@pytest.mark.parametrize("engine", ["fast", "numpy"])
@pytest.mark.parametrize("name", list(CASES))
def test_engines_match_the_brute_force_pose_by_pose(brute, name, engine):
    design, params, reading, opts = CASES[name]
    opts = reading.options() if opts == "reading" else opts  # None: the engines' defaults
    res = evaluate(design, [params], get_grid("coarse"), opts, engine=engine, detail=False)[0]
    want = brute[name]
    for kind in ("kinematic", "fully_actuated", "under_actuated"):
        assert np.array_equal(res.mask(kind), want[kind]), (kind, res.mask(kind).sum(), want[kind].sum())


def test_brute_force_cases_are_not_trivial(brute):
    """Each case has a kinematic workspace, and the under-actuated tests remove poses."""
    for name, masks in brute.items():
        assert masks["kinematic"].sum() > 20, name
        assert masks["under_actuated"].sum() < masks["fully_actuated"].sum(), name
