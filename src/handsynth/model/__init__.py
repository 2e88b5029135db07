"""The physics of a hand holding a round object, in NumPy: the reference of every engine.

The chain, each module on the ones before it:

- :mod:`~handsynth.model.kinematics`: the fingers' inverse kinematics at an object pose, the
  contact points and normals (§4, eqs. 1-2);
- :mod:`~handsynth.model.jacobian`: the finger Jacobians and the hand's ``J`` and ``J_a``
  (eqs. 3-5, 11);
- :mod:`~handsynth.model.statics`: the static equilibrium with springs and tendons, friction
  cones, tendon signs (eqs. 6-13);
- :mod:`~handsynth.model.stability`: holding the object: the reduced Hessian, servo stiffness
  ``kp*``, margins (docs/model.md S1-S12).

The compiled engines (:mod:`handsynth.engines`) do the same arithmetic pose by pose, and their
one pose routine (:mod:`handsynth.engines.pose_kernel`) is where the contact model lives there.
"""
