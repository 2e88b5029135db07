"""Workspace engines: the same inputs and the same results, computed two ways.

``numpy`` is the reference engine (plain vectorized NumPy, chunked); ``fast`` is the
compiled Numba engine. :func:`evaluate` and :func:`workspace` dispatch by name.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from ..design import SYMMETRIC_HAND, SYMMETRIC_PARAMS, HandDesign, ManipulationParams, ModelOptions, ParameterError
from ..grid import PAPER_GRID, PoseGrid
from ..hands.hand import Hand
from .result import Kinematics, WorkspaceResult

__all__ = ["ENGINES", "evaluate", "evaluate_population", "workspace", "Kinematics", "WorkspaceResult"]

ENGINES = ("fast", "numpy")
"""Engine names, the default first."""


def evaluate(
    design: HandDesign | Hand,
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
    design: HandDesign | Hand = SYMMETRIC_HAND,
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
        Default the symmetric hand of §5.4, or any general :class:`~handsynth.hands.hand.Hand`.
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


def evaluate_population(
    designs: Sequence[HandDesign | Hand],
    params_lists: Sequence[Sequence[ManipulationParams]],
    grid: PoseGrid = PAPER_GRID,
    options: ModelOptions | None = None,
    *,
    threads: int | None = None,
    detail: bool = False,
) -> list[list[WorkspaceResult]]:
    """Evaluate many geometries in one call, each with its own manipulation parameter sets.

    One design alone is parallel inside its kernels; a population is parallel across
    designs instead: ``threads`` Python threads (default one a core) each evaluate whole
    designs on one kernel thread, so that the serial parts of one design (the preparation,
    the index between the two passes, the results) overlap the kernels of another. The
    kernels release the GIL. With Numba's ``workqueue`` threading layer, which cannot be
    entered from two threads at once, or with one thread, the designs run one after another.

    Parameters
    ----------
    designs : sequence of HandDesign or Hand, length n
    params_lists : sequence of n sequences of ManipulationParams
    grid, options, detail
        As :func:`evaluate` (fast engine).

    Returns
    -------
    list of n lists of WorkspaceResult
        ``out[i][j]``: design ``i`` with ``params_lists[i][j]``; the same results as
        ``evaluate(designs[i], params_lists[i], ...)``.
    """
    import os
    from concurrent.futures import ThreadPoolExecutor

    designs, params_lists = list(designs), list(params_lists)
    if len(designs) != len(params_lists):
        raise ParameterError(
            f"designs ({len(designs)}) and params_lists ({len(params_lists)}) must have the same length"
        )
    if not designs:
        return []
    checked = [
        _check_inputs(d, p, grid, options, ENGINES[0], detail) for d, p in zip(designs, params_lists, strict=True)
    ]
    options = options if options is not None else ModelOptions()
    n = threads if threads is not None else (os.cpu_count() or 1)
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ParameterError(f"threads = {threads!r} must be a whole number >= 1")
    import numba

    from .fast_engine import ensure_warm
    from .fast_engine import evaluate as run

    ensure_warm()  # compiled, and Numba's threading layer chosen, before any thread starts
    if n == 1 or len(designs) == 1 or numba.threading_layer() == "workqueue":
        return [run(d, p, grid, options, detail=detail) for d, p in zip(designs, checked, strict=True)]

    def one(k: int) -> list[WorkspaceResult]:
        numba.set_num_threads(1)  # per thread: this design's kernels on this thread only
        return run(designs[k], checked[k], grid, options, detail=detail)

    with ThreadPoolExecutor(max_workers=min(n, len(designs)), thread_name_prefix="handsynth-pop") as pool:
        return list(pool.map(one, range(len(designs))))
