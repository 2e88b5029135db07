"""Workspace engines: the same inputs and the same results, computed two ways.

``numpy`` is the reference engine (plain vectorized NumPy, chunked); ``fast`` is the
compiled Numba engine. :func:`evaluate` and :func:`workspace` dispatch by name.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from ..design import SYMMETRIC_HAND, SYMMETRIC_PARAMS, HandDesign, ManipulationParams, ModelOptions, ParameterError
from ..grid import PAPER_GRID, PoseGrid
from ..hand import Hand
from .result import Kinematics, WorkspaceResult

__all__ = ["ENGINES", "evaluate", "workspace", "Kinematics", "WorkspaceResult"]

ENGINES = ("fast", "numpy")
"""Engine names, the default first."""


def evaluate(
    design: HandDesign,
    params_list: Sequence[ManipulationParams],
    grid: PoseGrid = PAPER_GRID,
    options: ModelOptions | None = None,
    *,
    engine: str = ENGINES[0],
    detail: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> list[WorkspaceResult]:
    """Evaluate one geometry for several sets of manipulation parameters.

    The kinematics (which depend on the geometry only) are computed once. With
    ``detail=False`` only the masks, indices and torque magnitudes are kept (no joint
    angles, actuation torques, ``det J_a`` or ``kappa``): what sweeps need, in less memory.

    Returns
    -------
    list of WorkspaceResult, in the order of ``params_list``.
    """
    params_list = _check_inputs(design, params_list, grid, options, engine, detail)
    options = options if options is not None else ModelOptions()
    if engine == "numpy":
        from .numpy_engine import evaluate as run
    elif engine == "fast":
        from .fast_engine import evaluate as run
    else:
        raise ParameterError(f"engine = {engine!r} is not one of: {', '.join(ENGINES)}")
    return run(design, params_list, grid, options, detail=detail, progress=progress)


def _check_inputs(design, params_list, grid, options, engine, detail) -> list[ManipulationParams]:
    """Type checks of the public entry points: a wrong type is named here, not deep inside."""

    def wrong(name: str, value: object, want: str) -> ParameterError:
        return ParameterError(f"{name} = {value!r:.80} is not {want} (got {type(value).__name__})")

    if not isinstance(design, HandDesign | Hand):
        raise wrong("design", design, "a HandDesign or a Hand")
    if isinstance(params_list, ManipulationParams):
        raise ParameterError("params_list is one ManipulationParams: give a list, [params], or call workspace()")
    if isinstance(params_list, str | bytes | dict) or not isinstance(params_list, Sequence | tuple | list):
        raise wrong("params_list", params_list, "a list of ManipulationParams")
    params = list(params_list)
    if not params:
        raise ParameterError("params_list is empty: give at least one ManipulationParams")
    for k, prm in enumerate(params):
        if not isinstance(prm, ManipulationParams):
            raise wrong(f"params_list[{k}]", prm, "a ManipulationParams")
    if not isinstance(grid, PoseGrid):
        hint = f"; use handsynth.get_grid({grid!r})" if isinstance(grid, str) else ""
        raise ParameterError(f"grid = {grid!r:.80} is not a PoseGrid (got {type(grid).__name__}){hint}")
    if options is not None and not isinstance(options, ModelOptions):
        raise wrong("options", options, "a ModelOptions")
    if not isinstance(engine, str):
        raise wrong("engine", engine, f"one of: {', '.join(ENGINES)}")
    if not isinstance(detail, bool):
        raise wrong("detail", detail, "True or False")
    return params


def workspace(
    design: HandDesign = SYMMETRIC_HAND,
    params: ManipulationParams = SYMMETRIC_PARAMS,
    grid: PoseGrid = PAPER_GRID,
    options: ModelOptions | None = None,
    *,
    engine: str = ENGINES[0],
    detail: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> WorkspaceResult:
    """Kinematic, fully actuated and under-actuated workspaces of one design (§3-§4).

    Parameters
    ----------
    design : HandDesign or Hand
        Default the symmetric hand of §5.4, or any general :class:`~handsynth.hand.Hand`.
    params : ManipulationParams
        Default ``Kr = 7, Tr = 0.9``.
    grid : PoseGrid
        Default the paper's 1,488,095 poses.
    options : ModelOptions
        Conventions; default the ``paper`` reading.
    engine : str
        ``fast`` (compiled, default) or ``numpy`` (reference).
    detail : bool
        Keep per-pose joint angles, torques and indices (see :func:`evaluate`).

    Returns
    -------
    WorkspaceResult
    """
    if not isinstance(params, ManipulationParams):
        raise ParameterError(
            f"params = {params!r:.80} is not a ManipulationParams (got {type(params).__name__})"
            + ("; for several, use evaluate()" if isinstance(params, list | tuple) else "")
        )
    return evaluate(design, [params], grid, options, engine=engine, detail=detail, progress=progress)[0]
