import math

import numpy as np
import pytest

from handsynth import HandDesign, JointLimits, ModelOptions, get_grid
from handsynth.model.kinematics import contact_points, forward_kinematics, solve_fingers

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


def test_ik_flexes_inward_checked_by_forward_kinematics(symmetric):
    """The branch theta3 >= 0: the distal joint lies on the outer side of the line from the
    base to the contact (the elbow bends away from the palm centre), checked on the
    positions forward kinematics give back, not on the angles themselves."""
    p, R = kinematic_poses(symmetric, n=500)
    sol = solve_fingers(symmetric, ModelOptions(), p, R)
    from handsynth.model.kinematics import finger_bases

    a = finger_bases(symmetric)
    for i in range(3):
        b, c = forward_kinematics(symmetric, i, sol.q[:, i])
        assert np.allclose(c, sol.c[:, i], atol=1e-12)
        # the elbow sits on the side of the base-contact line away from the palm centre
        e = np.concatenate([c[:, :2] - a[i, :2], np.zeros((len(c), 1))], axis=1)
        e /= np.linalg.norm(e, axis=1, keepdims=True)
        s_b = np.einsum("ni,ni->n", np.cross(c - a[i], b - a[i]), np.cross(e, [0.0, 0.0, 1.0]))
        assert (s_b >= -1e-12).all()


def test_central_pose_by_hand(symmetric):
    """Hand-made cases of the symmetric hand (rp - ro = 0.5, l = d = 0.5), level object on
    the axis: each contact lies 0.5 straight in from its base.

    - at z = 0.5 the proximal link stands vertical and the distal one points straight in:
      theta = (0, 0, 90 deg);
    - at z = sqrt(1 - 0.25) the finger is straight and leans 30 deg in: (0, 30 deg, 0).
    """
    R = np.eye(3)[None]
    sol = solve_fingers(symmetric, ModelOptions(), np.array([[0.0, 0.0, 0.5]]), R)
    assert sol.ok.all()
    assert np.allclose(sol.q[0], [[0.0, 0.0, math.pi / 2]] * 3, atol=1e-12)
    sol = solve_fingers(symmetric, ModelOptions(), np.array([[0.0, 0.0, math.sqrt(0.75)]]), R)
    assert np.allclose(sol.q[0], [[0.0, math.radians(30), 0.0]] * 3, atol=1e-7)


def test_unreachable_pose_fails_reach(symmetric):
    sol = solve_fingers(symmetric, ModelOptions(), np.array([[0.0, 0.0, 3.0]]), np.eye(3)[None])
    assert not sol.ok.any()
    assert np.isnan(sol.q).all() or np.isnan(sol.q[:, :, 1:]).all()


@pytest.mark.parametrize(
    ("z", "limit_deg", "passes"),
    [
        (0.5, 180.0, True),  # distal link horizontal, inward: exactly anti-parallel to the outward normal
        (0.5, 179.0, True),
        (math.sqrt(0.75), 120.0, True),  # straight finger leaning 30 deg: exactly 120 deg, on the limit
        (math.sqrt(0.75), 121.0, False),
        (math.sqrt(0.75), 119.0, True),
    ],
)
def test_contact_angle_on_central_pose(symmetric, z, limit_deg, passes):
    """The angle between the distal link and the outward normal is 90 deg + (theta2 + theta3)
    on these hand-made poses (see test_central_pose_by_hand): 180 deg at z = 0.5 and 120 deg
    for the straight finger. A pose exactly on the limit passes (the boundary rule)."""
    p = np.array([[0.0, 0.0, z]])
    sol = solve_fingers(symmetric, ModelOptions(contact_angle=math.radians(limit_deg)), p, np.eye(3)[None])
    assert sol.ok[0].tolist() == [passes] * 3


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
