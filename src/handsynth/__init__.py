"""handsynth: precision manipulation workspaces of three-fingered robot hands.

Implements Borràs & Dollar, "Dimensional synthesis of three-fingered robot hands for
maximal precision manipulation workspace" (IJRR). See ``docs/model.md``.
"""

from __future__ import annotations

from . import _presenters  # noqa: F401 - registers WorkspaceResult.plot() and .figure() (engines.result)
from ._version import __version__
from .design import (
    BOUNDS,
    DEFAULT_OPTIONS,
    JOINT_LIMIT_PRESETS,
    SYMMETRIC_HAND,
    SYMMETRIC_PARAMS,
    HandDesign,
    JointLimits,
    ManipulationParams,
    ModelOptions,
    ParameterError,
)
from .engines import evaluate, workspace
from .grid import NAMED_GRIDS, PAPER_GRID, PoseGrid, get_grid
from .hands.hand import AXIS_TYPES, Finger, Hand

__all__ = [
    "HandDesign",
    "ManipulationParams",
    "JointLimits",
    "ModelOptions",
    "ParameterError",
    "JOINT_LIMIT_PRESETS",
    "BOUNDS",
    "DEFAULT_OPTIONS",
    "SYMMETRIC_HAND",
    "SYMMETRIC_PARAMS",
    "PoseGrid",
    "PAPER_GRID",
    "NAMED_GRIDS",
    "get_grid",
    "workspace",
    "evaluate",
    "Hand",
    "Finger",
    "AXIS_TYPES",
    "__version__",
]
