"""The fast engine: compiled Numba kernels (``fast_kernels``), same inputs and results as
the NumPy reference engine.

Kinematics depend on the geometry only, so one call evaluates any list of manipulation
parameters: the 6x6 ``J_a`` is factored once per distinct ``Tr`` and every ``Kr`` costs a
multiply-add (``aτ = k2 (u + Kr v)``).
"""

from __future__ import annotations

import contextlib
import functools
import time
from collections.abc import Callable, Sequence

import numpy as np

from ..design import HandDesign, ManipulationParams, ModelOptions
from ..grid import PoseGrid
from ..hands.hand import Hand
from ..model.kinematics import as_hand, contact_normals, contact_points
from ._numba_cache import call, compile_notice, kernels
from .packing import _MODES, pack_geometry
from .result import Kinematics, WorkspaceResult, make_results

__all__ = ["evaluate", "warm_up", "ensure_warm", "pack_geometry"]

BLOCK = 64
"""Kinematic poses per parallel task of the second pass."""


PROGRESS_CHUNKS = 16
"""Pieces each pass is run in when a progress callback is given."""
PASS1_SHARE = 0.25
"""Share of the progress bar given to the first pass (about its share of the time)."""


def _slices(n: int, k: int) -> list[slice]:
    """``k`` contiguous slices covering ``range(n)`` (fewer if ``n < k``; one empty if ``n = 0``)."""
    edges = np.linspace(0, n, min(k, max(n, 1)) + 1).astype(int)
    return [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:], strict=True)]


@functools.lru_cache(maxsize=8)
def _position_order(n_pos: int) -> np.ndarray:
    """A fixed shuffle of the positions, so that the threads share the feasible ones (kept
    for the grids last used; not to be written: a read-only array would be another Numba
    type, compiled again)."""
    return np.random.default_rng(0).permutation(n_pos).astype(np.int64)


def evaluate(
    design: HandDesign | Hand,
    params_list: Sequence[ManipulationParams],
    grid: PoseGrid,
    options: ModelOptions,
    *,
    detail: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> list[WorkspaceResult]:
    """Evaluate one geometry for several sets of manipulation parameters (compiled).

    Parameters and returns as :func:`handsynth.engines.numpy_engine.evaluate`. ``kappa``
    (``detail=True`` only) is computed on the fully actuated poses by the reference
    functions when first read (``result.kinematics.kappa``), the rest in the kernels.
    """
    fk = kernels()
    t0 = time.perf_counter()
    hand = as_hand(design)
    geo = pack_geometry(hand, options)
    mode = _MODES[options.theta1_mode]
    positions = np.ascontiguousarray(grid.positions)
    # R c~_i and the outward unit normals for every orientation, as the reference forms them.
    offsets = np.ascontiguousarray(contact_points(hand, np.zeros((grid.n_orientations, 3)), grid.rotations))
    normals = np.ascontiguousarray(contact_normals(hand, grid.rotations, offsets))
    offsets_t = np.ascontiguousarray(offsets.reshape(-1, 9).T)
    mask = np.empty(grid.n_poses, dtype=np.uint8)
    counts = np.empty(len(positions), dtype=np.int64)
    order = _position_order(len(positions))
    # With a progress callback the two passes run in PROGRESS_CHUNKS pieces each (the first
    # pass maps to the first PASS1_SHARE of the bar: it costs about that share of the time).
    n_chunks = PROGRESS_CHUNKS if progress is not None else 1
    total = grid.n_poses
    for c, sl in enumerate(_slices(len(order), n_chunks)):
        call(fk.kinematic_mask, geo, mode, positions, offsets, offsets_t, normals, order[sl], mask, counts)
        if progress is not None:
            progress(int(total * PASS1_SHARE * (c + 1) / n_chunks), total)
    starts = np.zeros(len(positions), dtype=np.int64)
    np.cumsum(counts[:-1], out=starts[1:])
    pose_index = np.empty(int(counts.sum()), dtype=np.int64)
    call(fk.kinematic_index, mask, grid.n_orientations, starts, pose_index)
    del mask

    n_k, n_par = len(pose_index), len(params_list)
    tr_unique, par_tr = np.unique(np.array([p.Tr for p in params_list], dtype=np.float64), return_inverse=True)
    par_kr = np.array([p.Kr for p in params_list], dtype=np.float64)
    par_k2 = np.array([p.k2 for p in params_list], dtype=np.float64)
    par_mu = np.array([p.mu for p in params_list], dtype=np.float64)
    q = np.empty((n_k if detail else 0, 3, 3))
    fully = np.empty(n_k, dtype=np.bool_)
    under = np.empty((n_par, n_k), dtype=np.bool_)
    torque = np.empty((n_par, n_k))
    tau = np.empty((n_par, n_k if detail else 0, 6))
    det = np.empty((n_par, n_k if detail else 0))
    par_tr = par_tr.astype(np.int64)
    for c, sl in enumerate(_slices(n_k, n_chunks)):
        if n_chunks == 1:
            outs = (q, fully, under, torque, tau, det)
        else:  # contiguous pieces (a column slice of under would compile another specialization)
            m = sl.stop - sl.start
            outs = (
                np.empty((m if detail else 0, 3, 3)),
                np.empty(m, dtype=np.bool_),
                np.empty((n_par, m), np.bool_),
                np.empty((n_par, m)),
                np.empty((n_par, m if detail else 0, 6)),
                np.empty((n_par, m if detail else 0)),
            )
        call(
            fk.evaluate_kinematic,
            geo,
            mode,
            positions,
            offsets,
            normals,
            pose_index[sl],
            tr_unique,
            par_tr,
            par_kr,
            par_k2,
            par_mu,
            BLOCK,
            detail,
            *outs,
        )
        if n_chunks > 1:
            fully[sl], under[:, sl], torque[:, sl] = outs[1], outs[2], outs[3]
            if detail:
                q[sl], tau[:, sl], det[:, sl] = outs[0], outs[4], outs[5]
        if progress is not None:
            progress(int(total * (PASS1_SHARE + (1 - PASS1_SHARE) * (c + 1) / n_chunks)), total)
    # kappa in NumPy costs 20x the evaluation: computed when first asked for (Kinematics.kappa).
    kappa = functools.partial(_kappa, hand, options, grid, pose_index, fully) if detail else None
    seconds = time.perf_counter() - t0
    kinematics = Kinematics(pose_index=pose_index, fully=fully, q=q if detail else None, kappa_source=kappa)
    return make_results(
        "fast", design, list(params_list), grid, options, kinematics, list(under), list(torque),
        list(tau) if detail else None, list(det) if detail else None, seconds,
    )  # fmt: skip


def _kappa(hand: Hand, options: ModelOptions, grid: PoseGrid, pose_index: np.ndarray, fully: np.ndarray) -> np.ndarray:
    """``kappa(J^T)`` on the fully actuated poses (NaN elsewhere), in chunks."""
    from ..model import jacobian as jac
    from ..model.kinematics import solve_fingers

    kappa = np.full(len(pose_index), np.nan)
    fa = np.flatnonzero(fully)
    n_o = grid.n_orientations
    for s in range(0, len(fa), 1 << 15):
        sel = fa[s : s + (1 << 15)]
        idx = pose_index[sel]
        p, R = grid.positions[idx // n_o], grid.rotations[idx % n_o]
        sol = solve_fingers(hand, options, p, R)
        Jf = jac.finger_jacobians(hand, sol.q, sol.b, sol.c, sol.w)
        kappa[sel] = jac.condition_number(jac.system_jacobian_T(jac.finger_wrenches(Jf), sol.c))
    return kappa


COMPILE_SECONDS = 10
"""About how long a first compile takes: 9 s uncached on the 2-core development VM
(``benchmarks/bench_compile.py``); loading the compiled kernels from the cache, under 1 s."""


def warm_up(notice: bool = True) -> float:
    """Compile (or load from the cache) the kernels; returns the seconds it took.

    With ``notice``, a warm-up that really compiles says so on stderr, once, with how long
    it takes (:func:`handsynth.engines._numba_cache.compile_notice`).
    """
    from ..grid import get_grid

    t0 = time.perf_counter()
    with compile_notice("the fast engine's kernels", COMPILE_SECONDS) if notice else contextlib.nullcontext():
        evaluate(HandDesign(), [ManipulationParams()], get_grid("tiny"), ModelOptions(), detail=True)
    _WARM.append(True)
    return time.perf_counter() - t0


_WARM: list[bool] = []


def ensure_warm() -> None:
    """:func:`warm_up` once in this process."""
    if not _WARM:
        warm_up()
