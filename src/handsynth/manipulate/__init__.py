"""Moving the object: quasi-static manipulation by the actuators and the reachable workspace
(issue 22; docs/model.md "Manipulation", eqs. M1-M6).

The paper's equilibria say where the object *can* be held. Here the hand's actuators are
position servos of stiffness ``kp k2`` (the stability model's S9) on the coordinates
``y = B q`` of :mod:`handsynth.hands.actuation` (tendon excursions, motor angles), commanded to
``u``; gears and fixed joints are the constraints ``C q = c0``. For given commands the
configuration is the minimum of (Odhner & Dollar's energy minimization)

    (M1) ``E(x; u) = sum_i 1/2 k2 s_i (theta_i2 - delta2)^2 + 1/2 k2 Kr s_i s'_i (theta_i3 - delta3)^2
                     + 1/2 kp k2 |B q - u|^2``

on the sticking contacts (S1) and ``C q = c0``. The contacts make ``q`` a function of the object
pose (the inverse kinematics), so the unknowns are the six pose coordinates: the object twist
``y = (dp, domega)`` with ``dq = J_p y`` (S3). The minimum solves

    (M2) ``J_p^T (grad_q E + C^T nu) = 0``, ``C q = c0``,

which is the paper's eq. 10 with the actuator forces ``a = kp k2 (u - B q)`` (tendon
tensions and motor torques) and the gears' reactions ``nu``. Newton's method solves it, with the
Hessian of the Lagrangian by central differences of the gradient along the six twists (one
batch of 13 poses). It is a minimum, and the hand holds it, when the stability model's
reduced Hessian with the servos (S9), restricted to the gears' tangent space ``null(C J_p)``, is
positive definite (M3).

A **path** of commands is followed by continuation (M4): the predictor is the tangent
``[H A^T; A 0] (dy, dnu) = (kp J_p^T B^T du, 0)`` (``A = C J_p``), the corrector Newton's
method. Each step is then checked as the static workspace checks a pose (the reference
statics of :func:`handsynth.model.statics.pose_statics`): within reach, limits and the contact
angle; nonsingular; every force in its friction cone; every tendon pulling; held (M3). The
path stops at the first step that fails, with that reason.

The **reachable workspace** (M5-M6): from a start grasp, the poses the hand reaches along
valid paths. With six independent inputs and no gear the map from commands to poses is
locally invertible (``B J_p`` nonsingular wherever ``J_a`` is), so every valid pose near a
reached one is reached: the reachable set is the connected part of the valid set (the
under-actuated workspace held at ``kp``) that holds the start, computed on the pose grid's
neighbour graph. A hand with gears or fixed joints has ``6 - n_c`` dimensions of poses and as
many inputs: its reachable set has no volume on the six-dimensional grid and is sampled by
continuation along rays in command space.

Everything is in units of ``k2`` (``k2 = 1``) and of the reference finger length; commands
are angles (rad of tendon excursion or of motor).

The package's modules: :mod:`~handsynth.manipulate.system` (the solver: M1-M3),
:mod:`~handsynth.manipulate.checks` (the checks of every step), :mod:`~handsynth.manipulate.paths`
(grasps and paths: M4), :mod:`~handsynth.manipulate.reach` (the reachable workspace: M5-M6).
"""

from __future__ import annotations

from .paths import Grasp, NoHeldStartError, Trajectory, follow, parse_path, reverse_path, start_grasp
from .reach import Reach, left_out, neighbour_graph, path_to, reachable, spin_angle
from .system import DEFAULT_KP, STEP_TOL

__all__ = ["Grasp", "NoHeldStartError", "Trajectory", "Reach", "start_grasp", "follow", "reachable", "parse_path",
           "reverse_path", "neighbour_graph", "path_to", "left_out", "spin_angle", "DEFAULT_KP",
           "STEP_TOL"]  # fmt: skip
