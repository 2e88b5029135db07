"""Robotics interop: a hand out as URDF or MJCF, a URDF hand in, workspace samples with their
statics, and a MuJoCo check of the model's equilibria (issue 10; frames in ``docs/interop.md``).

Export (:func:`to_urdf`, :func:`to_mjcf`) and the samples (:func:`workspace_samples`) need only
the core package. :func:`load_urdf` needs ``yourdfpy`` and :mod:`handsynth.interop.mujoco_check`
needs ``mujoco`` (both in the ``interop`` extra: ``pip install 'handsynth[interop]'``).
"""

from __future__ import annotations

from .export import DEFAULT_FINGER_LENGTH, UNBOUNDED, finger_frame, to_mjcf, to_urdf
from .samples import workspace_samples
from .urdf_import import UrdfError, UrdfImport, check_kinematics, import_urdf, load_urdf

__all__ = [
    "DEFAULT_FINGER_LENGTH",
    "UNBOUNDED",
    "UrdfError",
    "UrdfImport",
    "check_kinematics",
    "finger_frame",
    "import_urdf",
    "load_urdf",
    "to_mjcf",
    "to_urdf",
    "workspace_samples",
]
