"""A cover of the reachable set in command space (docs/model.md M12; issue 30 item 3): for hands
whose poses do not fix their state, or whose reachable poses have no volume on the pose grid.

A hand with couplings has ``k < 6`` inputs, and its reachable poses are a ``k``-dimensional set
(M5-M6); a hand whose pads roll reaches a pose in many states (M8). Neither is a set of pose-grid
cells, so the cover is built where the hand's own coordinates are: its commands ``u``. The
lattice ``u = u0 + h z`` (``z`` integer, ``u0`` the grasp's commands) is explored outward from the
grasp by breadth-first search; a neighbour ``z +- e_j`` is reached where the continuation path
(M4) from the cell's equilibrium along the straight command segment to it goes through
:data:`SEGMENT_STEPS` valid steps, and the equilibrium it ends in is the neighbour's (the first
one found: quasi-static paths can end in different states at the same commands, and the cover
keeps the one its search reached first).

Each cell stands for the cube of side ``h`` about its commands; a level's **command region** is
the union of its cubes, of volume ``n h^k``. The spacing is halved, and the search run again from
the grasp, until the finer level's region differs from the coarser one's by less than
:data:`CONVERGED` of itself: the region the finer level adds (where the coarser had no cell) and
the region it loses (where the coarser had a cell and the finer has none), summed, over the finer
region's volume (:func:`region_change`; issue 39 item 31: the former measure counted coarse
lattice points only and said "adds 0.0 %" where the volume fell 60 %). Or :data:`MAX_LEVELS`
levels. Each level's count, its volume and the change are printed as the convergence.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..progress import stage

__all__ = ["CommandCover", "CoverLevel", "command_cover", "region_change", "point_change", "SEGMENT_STEPS",
           "ROLL_STEP", "CONVERGED", "MAX_LEVELS", "MAX_COVER_CELLS", "MIN_SPACING", "SPACING", "LEVELS"]  # fmt: skip

SEGMENT_STEPS = 4
"""Continuation steps of one lattice edge (a command segment of the spacing's length), point contacts."""
ROLL_STEP = 0.01
"""With rolling pads, the largest command step of an edge (rad; the rays' step): an edge takes
``max(SEGMENT_STEPS, ceil(h / ROLL_STEP))`` steps. The rolling step's fixed point (M8) does not
settle at 0.05 rad a step: from 0.2 rad at 4 steps an edge, 105 of 114 failed edges of the padded
Model O were "no convergence", and the cover seemed converged at 22 cells."""
CONVERGED = 0.1
"""The cover has converged when a refinement changes its command region by less than this share
of the finer region (added + lost, :func:`region_change`). A cover's boundary is resolved to a
cell, so the change between levels falls like ``h`` times the region's surface over its volume:
0.1 asks for the boundary's layer of cells to hold a tenth of the region. The Model O's thin
four-dimensional region (0.31 rad^4 in a 12 rad^4 box) changes by 88 % from 0.2 to 0.1 rad and
47 % from 0.1 to 0.05 rad, while its searches agree at the coarser points (adds 1.9 %, loses 0):
it is not converged at any spacing a laptop reaches, and the cover says so."""
MAX_LEVELS = 4
"""Most levels (spacings) a cover is refined through."""
SPACING = 0.2
"""A cover's first spacing (rad; ``reachable``'s and ``reach --spacing``'s default) ..."""
LEVELS = 2
"""... and the levels it is refined through by default (0.2 and 0.1 rad: the Model O in about 17 s;
a third level, 0.05 rad, is 49,065 cells and 230 s)."""
MIN_SPACING = 0.05
"""The finest first spacing a cover takes (rad). The Model O's command region (0.31 rad^4) holds
about 2,000 cells at 0.1 rad and 2 million at 0.02, past :data:`MAX_COVER_CELLS`; at 0.05 its first
level is about 50,000 cells (minutes), and the levels refine from there (issue 39 item 18: a
1 mrad spacing was allowed and took 45 minutes a level)."""
MAX_COVER_CELLS = 200_000
"""The most cells one level's search reaches; past it the level is capped (and said)."""


@dataclass(frozen=True)
class CoverLevel:
    """One level of a cover's refinement.

    Attributes
    ----------
    spacing : float
        Its command spacing ``h`` (rad).
    cells : int
        Cells reached.
    volume : float
        ``cells h^k`` (rad^k): the command region's measure at this spacing.
    added : float or None
        The command region this level adds to the coarser level's, over this level's region
        (None for the first level; :func:`region_change`).
    lost : float or None
        The coarser level's region this level does not cover, over this level's region.
    points : tuple of float or None
        ``(added, lost)`` at the coarser level's points (:func:`point_change`).
    seconds : float
    capped : bool
        The search stopped at :data:`MAX_COVER_CELLS`.
    """

    spacing: float
    cells: int
    volume: float
    added: float | None
    seconds: float
    capped: bool = False
    lost: float | None = None
    points: tuple[float, float] | None = None

    @property
    def change(self) -> float | None:
        """``added + lost``: the measure the cover converges on (None for the first level)."""
        return None if self.added is None else self.added + (self.lost or 0.0)


@dataclass(frozen=True, eq=False)
class CommandCover:
    """The cover of :func:`command_cover` at its finest level.

    Attributes
    ----------
    names : tuple of str
        The inputs (``Actuation.names``).
    u0 : (k,) array
        The grasp's commands (the lattice's origin).
    spacing : float
        The finest level's spacing (rad).
    z : (n, k) int array
        The reached cells' lattice coordinates (the grasp's ``0`` first), in the search's order.
    p, R : (n, 3) array, (n, 3, 3) array
        The object's pose at each cell's equilibrium.
    levels : list of CoverLevel
    converged : bool
        The last refinement changed the command region by less than :data:`CONVERGED` of it.
    stops : dict
        How the edges that were not reached ended (the path checks' stops, counted).
    """

    names: tuple[str, ...]
    u0: np.ndarray
    spacing: float
    z: np.ndarray
    p: np.ndarray
    R: np.ndarray
    levels: list = field(default_factory=list)
    converged: bool = False
    stops: dict = field(default_factory=dict)

    @property
    def u(self) -> np.ndarray:
        """The cells' commands ``u0 + h z``, ``(n, k)``."""
        return self.u0 + self.spacing * self.z

    def command_ranges(self) -> dict[str, tuple[float, float]]:
        """Each input's range over the cover (rad)."""
        u = self.u
        return {nm: (float(u[:, j].min()), float(u[:, j].max())) for j, nm in enumerate(self.names)}

    def command_volume(self) -> float:
        """The command region's measure at the finest spacing (rad^k)."""
        return float(len(self.z) * self.spacing ** len(self.names))

    def summary(self) -> dict[str, object]:
        return {
            "inputs": list(self.names), "spacing": self.spacing, "cells": int(len(self.z)),
            "command_volume": self.command_volume(), "command_ranges": self.command_ranges(),
            "converged": self.converged, "stops": self.stops,
            "levels": [{"spacing": lv.spacing, "cells": lv.cells, "volume": lv.volume, "added": lv.added,
                        "lost": lv.lost, "change": lv.change,
                        "points": None if lv.points is None else {"added": lv.points[0], "lost": lv.points[1]},
                        "seconds": lv.seconds, "capped": lv.capped} for lv in self.levels],
        }  # fmt: skip


def _subcells(z: np.ndarray, scale: int, offsets: tuple[int, ...]) -> np.ndarray:
    """The cubes of side ``h / 4`` (``h`` the coarser spacing) that make up cells ``z`` (``(n, k)``)
    of a level at ``h`` (``scale`` 4) or ``h / 2`` (``scale`` 2): a cube ``m`` spans
    ``[m h/4, (m + 1) h/4]`` per input, so that the coarse cell about ``z h`` is
    ``m = 4 z + {-2, -1, 0, 1}`` and the fine cell about ``w h/2`` is ``m = 2 w + {-1, 0}``.
    Returns the distinct ``m``, ``(N, k)``."""
    k = z.shape[1]
    grid = np.stack(np.meshgrid(*([np.array(offsets)] * k), indexing="ij"), axis=-1).reshape(-1, k)
    m = (scale * z)[:, None, :] + grid[None, :, :]
    return np.unique(m.reshape(-1, k), axis=0)


def region_change(coarse: np.ndarray, fine: np.ndarray) -> tuple[float, float]:
    """How a level's command region differs from the coarser level's (module docstring).

    Parameters
    ----------
    coarse : (n, k) int array
        The coarser level's cells (spacing ``h``).
    fine : (m, k) int array
        The finer level's cells (spacing ``h / 2``), from the same origin.

    Returns
    -------
    added, lost : float
        The volume of ``fine``'s cubes outside ``coarse``'s, and of ``coarse``'s outside ``fine``'s,
        each over the volume of ``fine``'s (their union of cubes, counted exactly on the common
        lattice of side ``h / 4``).
    """
    a = _subcells(np.asarray(coarse, np.int64), 4, (-2, -1, 0, 1))
    b = _subcells(np.asarray(fine, np.int64), 2, (-1, 0))
    both = np.unique(np.concatenate([a, b]), axis=0)
    common = len(a) + len(b) - len(both)
    return (len(b) - common) / len(b), (len(a) - common) / len(b)


def point_change(coarse: np.ndarray, fine: np.ndarray) -> tuple[float, float]:
    """How the two levels' searches differ at the coarser lattice's points (the finer one's even
    points): the points only the finer search reaches, and those only the coarser one reaches,
    each over the coarser level's cells. Unlike :func:`region_change` this has no boundary layer:
    it is 0 where both searches reach the same points, and tells a search that the finer edges
    complete (or that coarse edges stepped over a gap) from a boundary resolved to a cell.

    Parameters
    ----------
    coarse, fine : (n, k), (m, k) int arrays
        As :func:`region_change`.

    Returns
    -------
    added, lost : float
    """
    fine = np.asarray(fine, np.int64)
    even = {tuple(r) for r in (fine[(fine % 2 == 0).all(axis=1)] // 2).tolist()}
    have = {tuple(r) for r in np.asarray(coarse, np.int64).tolist()}
    return len(even - have) / max(len(have), 1), len(have - even) / max(len(have), 1)


def _edges_point(sys, jobs):
    """Continuation along each edge of ``jobs`` (``(state, U)``: a cell's equilibrium
    ``(p, R, nu, lin)`` and the edge's ``(SEGMENT_STEPS + 1, k)`` commands), point contacts: the
    predictor-corrector steps of M4 (as ``paths._continue``) for every edge, then every step of
    every edge checked in one batch (``checks._validate``). Returns per edge the end state or
    None, and the stop."""
    from .checks import _validate
    from .system import _expm

    out, rows = [], []
    for (p, R, nu, lin), U in jobs:
        steps, err = [], None
        for k in range(1, len(U)):
            d = sys.predictor(lin, U[k] - U[k - 1])
            p2, R2, nu2, lin2, _, err = sys.newton(U[k], p + d[:3], _expm(d[None, 3:6])[0] @ R, nu + d[6:])
            if err is not None:
                break
            p, R, nu, lin = p2, R2, nu2, lin2
            steps.append((p, R, U[k]))
        out.append([(p, R, nu, lin) if err is None else None, err or ""])
        rows.append(steps)
    flat = [st for steps in rows for st in steps]
    if flat:
        v = _validate(sys, np.array([a for a, _, _ in flat]), np.array([b for _, b, _ in flat]),
                      np.array([c for _, _, c in flat]))  # fmt: skip
        at = 0
        for e, steps in enumerate(rows):
            bad = np.flatnonzero(v["reason"][at : at + len(steps)] != "")
            if len(bad):
                out[e] = [None, str(v["reason"][at + bad[0]])]
            at += len(steps)
    return out


def _edges_rolling(sys, jobs):
    """:func:`_edges_point` for rolling pads: each edge by ``paths._continue`` (the contacts roll
    along it, M8)."""
    from .paths import Grasp, _continue

    out = []
    for (*_, g), U in jobs:
        traj = _continue(sys, g, U)
        if traj.steps < len(U) - 1:
            out.append([None, traj.stop])
            continue
        at = None if traj.contacts is None else traj.contacts[-1]
        end = Grasp(p=traj.p[-1], R=traj.R[-1], u=traj.u[-1], nu=traj.reaction[-1], contacts=at)
        out.append([(end.p, end.R, end.nu, end), ""])
    return out


def _search(sys, grasp, h: float, max_cells: int, progress=None, expect: int | None = None):
    """One level: breadth-first over the command lattice of spacing ``h`` from the grasp, a
    frontier at a time. Returns the cells' coordinates ``(n, k)``, their poses and the failed
    edges' stops. ``progress(done, total)``: the cells reached, of ``expect`` (the coarser
    level's cells times ``2^k``, never below the cells reached and on the frontier) or, without
    it, of None (not known: the first level); issue 39 item 18: reached + frontier alone made the
    ETA recede."""
    from ..design import ParameterError

    k = sys.actuation.n_inputs
    u0 = np.asarray(grasp.u, float)
    origin = (0,) * k
    if sys.rolling:
        first = (grasp.p, grasp.R, grasp.nu, grasp)
        edges = _edges_rolling
    else:
        p, R, nu, lin, _, err = sys.newton(u0, grasp.p.copy(), grasp.R.copy(), grasp.nu.copy())
        if err is not None:
            raise ParameterError(f"the start is not an equilibrium of its commands ({err})")
        first = (p, R, nu, lin)
        edges = _edges_point
    states = {origin: first}
    order = [origin]
    frontier = [origin]
    n_steps = max(SEGMENT_STEPS, math.ceil(round(h / ROLL_STEP, 9))) if sys.rolling else SEGMENT_STEPS
    frac = np.linspace(0.0, 1.0, n_steps + 1)[:, None]
    stops: dict[str, int] = {}
    capped = False
    while frontier and not capped:
        jobs, targets = [], []
        for z in frontier:
            uz = u0 + h * np.array(z, float)
            for j in range(k):
                for s in (1, -1):
                    nz = z[:j] + (z[j] + s,) + z[j + 1 :]
                    if nz in states:
                        continue
                    jobs.append((states[z], uz + frac * (h * s * np.eye(k)[j])))
                    targets.append(nz)
        nxt = []
        for nz, (end, stop) in zip(targets, edges(sys, jobs), strict=True):
            if end is None:
                key = stop.split(" at ")[0].split(" (")[0].split(" finger")[0] or "no convergence"
                stops[key] = stops.get(key, 0) + 1
            elif nz not in states:  # the first path to reach it gives its state
                states[nz] = end
                order.append(nz)
                nxt.append(nz)
                if len(states) >= max_cells:
                    capped = True
                    break
        frontier = nxt
        if progress is not None:
            known = len(order) + len(frontier)
            total = known if not frontier else None if expect is None else max(expect, known)
            progress(len(order), total)
    return np.array(order, dtype=np.int64).reshape(-1, k), [states[z] for z in order], stops, capped


def command_cover(sys, grasp, spacing: float = SPACING, levels: int = LEVELS, max_cells: int = MAX_COVER_CELLS,
                  progress=None, log=None) -> CommandCover:  # fmt: skip
    """Cover the reachable set in command space (module docstring), refining from ``spacing``
    (rad) until converged or ``levels`` levels. ``log``: called with one line a level (the
    convergence)."""
    t_all: list[CoverLevel] = []
    prev: np.ndarray | None = None
    h = spacing
    best = None
    k = sys.actuation.n_inputs
    for n in range(levels):
        t0 = time.perf_counter()
        expect = None if prev is None else min(len(prev) * 2**k, max_cells)  # halving h: 2^k cells a cell
        stage(progress, f"reach cover level {n + 1}", "cells")
        z, states, stops, capped = _search(sys, grasp, h, max_cells, progress, expect)
        added = lost = points = None
        if prev is not None:
            added, lost = region_change(prev, z)
            points = point_change(prev, z)
        lv = CoverLevel(spacing=h, cells=len(z), volume=float(len(z) * h**k), added=added,
                        seconds=time.perf_counter() - t0, capped=capped, lost=lost, points=points)  # fmt: skip
        t_all.append(lv)
        if log is not None:
            change = "" if added is None else (
                f", region changed {100 * lv.change:.1f} % (adds {100 * added:.1f} %, loses {100 * lost:.1f} %; "
                f"at level {n}'s points adds {100 * points[0]:.1f} %, loses {100 * points[1]:.1f} %)")  # fmt: skip
            log(f"cover      level {n + 1}: spacing {h:g} rad, {len(z):,} cells, command volume {lv.volume:.4g} "
                f"rad^{k}{change}" + (" (capped)" if capped else "") + f", {lv.seconds:.1f} s")  # fmt: skip
        best = (z, states, stops, h)
        if capped or (lv.change is not None and lv.change < CONVERGED):
            break
        prev = z
        h /= 2.0
    z, states, stops, h = best
    last = t_all[-1]
    return CommandCover(
        names=tuple(sys.actuation.names), u0=np.asarray(grasp.u, float), spacing=h, z=z,
        p=np.array([s[0] for s in states]), R=np.array([s[1] for s in states]), levels=t_all,
        converged=bool(last.change is not None and last.change < CONVERGED),
        stops=dict(sorted(stops.items(), key=lambda kv: -kv[1])),
    )  # fmt: skip
