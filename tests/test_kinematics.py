import math

import numpy as np
import pytest

from handsynth import HandDesign, JointLimits, ModelOptions, get_grid
from handsynth.kinematics import contact_points, forward_kinematics, solve_fingers

from .conftest import kinematic_poses


@pytest.mark.parametrize("mode", ["toward", "front", "any"])
def test_ik_reaches_every_contact(skewed, mode):
    grid = get_grid("coarse")
    p, R = grid.poses(0, grid.n_poses)
    sol = solve_fingers(skewed, ModelOptions(theta1_mode=mode), p, R)
    assert sol.ok.any()
    for i in range(3):
        ok = sol.ok[:, i]
        b, c = forward_kinematics(skewed, i, sol.q[ok, i])
        assert np.allclose(c, sol.c[ok, i], atol=1e-12)
        assert np.allclose(b, sol.b[ok, i], atol=1e-12)


def test_ik_branch_theta3_nonnegative_and_limits(symmetric):
    p, R = kinematic_poses(symmetric, n=500)
    sol = solve_fingers(symmetric, ModelOptions(), p, R)
    q = sol.q
    assert (q[:, :, 2] >= 0).all()
    assert (np.abs(q[:, :, 1]) <= math.pi / 2).all()


def test_central_pose_by_hand(symmetric):
    # Object centred at height z, level: each contact lies straight in from its base at
    # horizontal reach rp - ro = 0.5, so theta1 = 0 and the 2R triangle is known.
    z = 0.6
    p = np.array([[0.0, 0.0, z]])
    R = np.eye(3)[None]
    sol = solve_fingers(symmetric, ModelOptions(), p, R)
    assert sol.ok.all()
    r, l, d = 0.5, symmetric.l, symmetric.d
    t3 = math.acos((r * r + z * z - l * l - d * d) / (2 * l * d))
    t2 = math.atan2(r, z) - math.atan2(d * math.sin(t3), l + d * math.cos(t3))
    assert np.allclose(sol.q[0, :, 0], 0.0, atol=1e-12)
    assert np.allclose(sol.q[0, :, 1], t2)
    assert np.allclose(sol.q[0, :, 2], t3)


def test_unreachable_pose_fails_reach(symmetric):
    sol = solve_fingers(symmetric, ModelOptions(), np.array([[0.0, 0.0, 3.0]]), np.eye(3)[None])
    assert not sol.ok.any()
    assert np.isnan(sol.q).all() or np.isnan(sol.q[:, :, 1:]).all()


@pytest.mark.parametrize("z", [0.3, 0.45, 0.6, 0.7, 0.8, 0.85])
@pytest.mark.parametrize("limit_deg", [120.0, 100.0])
def test_contact_angle_on_central_pose(symmetric, z, limit_deg):
    # Level object on the axis: the outward normal is -e and the distal link is
    # d (sin th23 e + cos th23 z), so the angle between them is 90 deg + th23 and the
    # test passes exactly when th2 + th3 >= limit - 90 deg.
    p = np.array([[0.0, 0.0, z]])
    sol = solve_fingers(symmetric, ModelOptions(contact_angle=math.radians(limit_deg)), p, np.eye(3)[None])
    r, l, d = symmetric.rp - symmetric.ro, symmetric.l, symmetric.d
    t3 = math.acos((r * r + z * z - l * l - d * d) / (2 * l * d))
    t2 = math.atan2(r, z) - math.atan2(d * math.sin(t3), l + d * math.cos(t3))
    expect = math.degrees(t2 + t3) >= limit_deg - 90.0
    assert sol.ok[0].tolist() == [expect] * 3


def test_stated_limits_subset_of_paper(skewed):
    grid = get_grid("coarse")
    p, R = grid.poses(0, grid.n_poses)
    paper = solve_fingers(skewed, ModelOptions(), p, R).kinematic
    stated = solve_fingers(skewed, ModelOptions(limits=JointLimits.preset("stated")), p, R).kinematic
    assert stated.sum() < paper.sum()
    assert not (stated & ~paper).any()


def test_any_mode_is_union_of_branches(skewed):
    grid = get_grid("coarse")
    p, R = grid.poses(0, grid.n_poses)
    k = {m: solve_fingers(skewed, ModelOptions(theta1_mode=m), p, R).ok for m in ("toward", "front", "any")}
    assert not (k["toward"] & ~k["any"]).any()
    assert not (k["front"] & ~k["any"]).any()


def test_contacts_eq1(symmetric):
    p = np.array([[0.1, -0.2, 0.5]])
    R = get_grid("tiny").rotations[5:6]
    c = contact_points(symmetric, p, R)
    beta = symmetric.beta
    ct = symmetric.ro * np.array(
        [[-1, 0, 0], [math.cos(beta), math.sin(beta), 0], [math.cos(beta), -math.sin(beta), 0]]
    )
    assert np.allclose(c[0], p[0] + ct @ R[0].T)


def test_object_wider_than_palm():
    # Contacts outside the bases: a finger facing the palm centre reaches them by leaning
    # out (theta2 < 0, "front"); a finger plane turned to face the contact ("toward")
    # cannot push inward within the contact-angle limit.
    d = HandDesign(Pr=0.8, l=0.5, Or=1.2)
    p, R = np.array([[0.0, 0.0, 0.5]]), np.eye(3)[None]
    toward = solve_fingers(d, ModelOptions(), p, R)
    front = solve_fingers(d, ModelOptions(theta1_mode="front"), p, R)
    assert np.allclose(np.abs(toward.q[0, :, 0]), math.pi) and not toward.ok.any()
    assert np.allclose(front.q[0, :, 0], 0.0) and (front.q[0, :, 1] < 0).all() and front.ok.all()
