"""The reachable workspace from a grasp (M5-M6): the grid's neighbour graph for six-input hands
with point contacts, continuation samples for coupled hands and rolling pads."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..design import DEFAULT_OPTIONS, SYMMETRIC_PARAMS, HandDesign, ManipulationParams, ModelOptions, ParameterError
from ..hands.actuation import INDEPENDENT, Actuation
from ..hands.hand import Hand
from ..model.kinematics import as_hand
from ..model.stability import check_servo_stiffness
from .checks import _holding_commands, _validate
from .cover import LEVELS as COVER_LEVELS
from .cover import MIN_SPACING
from .cover import SPACING as COVER_SPACING
from .paths import Grasp, NoHeldStartError, Trajectory, _continue, _grasp
from .system import DEFAULT_KP, _check_actuation, _System


@dataclass(frozen=True, eq=False)
class Reach:
    """The reachable workspace from a grasp (M5-M6).

    Attributes
    ----------
    method : {"grid", "lattice", "cover", "continuation"}
        ``grid``: the connected part of the grid's valid poses that holds the start (six
        independent inputs, point contacts); ``lattice``: the same on a lattice of the grid's
        spacing that extends past the grid's bounds while the set touches them (M11: reach
        without walls); ``cover``: the equilibria of a command-space lattice joined by continuation
        (M12: gears, whose reachable poses are a lower-dimensional set; rolling pads, whose state a
        pose does not fix); ``continuation``: samples of continuation runs.
    start : Grasp
    p, R : (n, 3) array, (n, 3, 3) array
        The reached poses (grid poses, or the continuation's samples).
    grid_cells : (k,) int array
        Grid poses reached (``grid``), or the nearest grid pose of each sample (``continuation``).
    valid : int
        Grid poses the hand holds at ``kp`` (``grid``; the static under-actuated workspace held).
    under_actuated, stable : int
        The static under-actuated workspace and its poses stable under force control, on the grid.
    rays : list of Trajectory
        The continuation runs (for ``grid``: the check; for ``continuation``: the samples).
    agreement : float or None
        ``grid``: of the rays' steps whose nearest grid pose is valid, the share whose nearest
        grid pose is in the reached set (the check of M5: 1 where the graph connects what the
        continuation connects).
    off_grid : float or None
        ``grid``: the share of the rays' steps whose nearest grid pose is not valid (they run
        along the valid set's boundary, between grid poses).
    """

    method: str
    start: Grasp
    p: np.ndarray
    R: np.ndarray
    grid_cells: np.ndarray
    valid: int
    under_actuated: int
    stable: int
    rays: list = field(default_factory=list)
    agreement: float | None = None
    off_grid: float | None = None
    lattice: object | None = None
    """``lattice``: the :class:`~handsynth.manipulate.lattice.LatticeReach` (the lattice, the
    cells, what ended the set, the continuation check)."""
    cover: object | None = None
    """``cover``: the :class:`~handsynth.manipulate.cover.CommandCover` (the command lattice's
    cells, its refinement and convergence, how its edges ended)."""
    grid: object | None = None
    """The grid (``grid``) or the lattice (``lattice``) the cells index."""
    kp: float = DEFAULT_KP
    """The servo stiffness (units of ``k2``) the set is reached with."""

    @property
    def n(self) -> int:
        return len(self.p)

    def ranges(self) -> dict[str, tuple[float, float]]:
        """Ranges of ``x, y, z`` (finger lengths), ``tilt`` (deg, of the object's ``z`` axis from
        the palm normal) and ``spin`` (deg, about its ``z`` axis; :func:`spin_angle`)."""
        if self.n == 0:
            return {}
        tilt = np.degrees(np.arccos(np.clip(self.R[:, 2, 2], -1, 1)))
        spin = np.degrees(spin_angle(self.R))
        out = {nm: (float(self.p[:, k].min()), float(self.p[:, k].max())) for k, nm in enumerate("xyz")}
        out["tilt"] = (float(tilt.min()), float(tilt.max()))
        out["spin"] = (float(spin.min()), float(spin.max()))
        return out

    def resolution(self) -> dict[str, object] | None:
        """How finely the grid and lattice methods' ranges are resolved (issue 39 item 30), None
        for the sampled methods. Each range's ends are the last cells reached; the set's own bound
        lies within one ``step`` past each (finger lengths for x, y, z; degrees for tilt and
        spin). ``grid_bound``: the grid method's ends that are the grid's own bounds (``[lo,
        hi]`` each), where the set may go on (the lattice method goes past them)."""
        if self.method not in ("grid", "lattice") or self.grid is None or self.n == 0:
            return None
        from .lattice import orientation_angles

        g = self.grid
        base = getattr(g, "base", None) or g
        t, _, sp = orientation_angles(g)
        step = {"x": base.step, "y": base.step, "z": base.step, "tilt": math.degrees(base.tilt_step),
                "spin": math.degrees(base.spin_step)}  # fmt: skip
        out: dict[str, object] = {"step": step, "grid_bound": None}
        if self.method == "grid":
            pos = g.positions
            ext = {nm: (float(pos[:, k].min()), float(pos[:, k].max())) for k, nm in enumerate("xyz")}
            ext["tilt"] = (None, math.degrees(float(t.max())))  # tilt >= 0 is no wall
            ext["spin"] = (math.degrees(float(sp.min())), math.degrees(float(sp.max())))
            rng = self.ranges()
            out["grid_bound"] = {k: [lo is not None and abs(rng[k][0] - lo) < 1e-6, abs(rng[k][1] - hi) < 1e-6]
                                 for k, (lo, hi) in ext.items()}  # fmt: skip
        return out

    def dexterous(self, tilt: float, spin: float) -> dict[str, object]:
        """The dexterous workspace (Merlet): the positions where every orientation with tilt <=
        ``tilt`` and ``|spin| <= spin`` (degrees) is reached
        (:func:`handsynth.manipulate.lattice.dexterous`; the grid and lattice methods)."""
        from .lattice import dexterous

        self._cells_method("the dexterous workspace")
        return dexterous(self.grid, self.grid_cells, tilt, spin, complete=self.method == "lattice")

    def constant_orientation(self, tilt: float = 0.0, spin: float = 0.0, azimuth: float = 0.0) -> dict[str, object]:
        """The constant-orientation workspace (Merlet): the positions reached at the grid's
        orientation nearest ``(tilt, azimuth, spin)`` (degrees)
        (:func:`handsynth.manipulate.lattice.constant_orientation`)."""
        from .lattice import constant_orientation

        self._cells_method("the constant-orientation workspace")
        return constant_orientation(self.grid, self.grid_cells, tilt, spin, azimuth)

    def _cells_method(self, what: str) -> None:
        if self.method not in ("grid", "lattice") or self.grid is None:
            raise ParameterError(f"{what} needs the grid or lattice method's cells, not {self.method!r} samples "
                                 "(a coupled hand's or a rolling hand's reach is sampled)")  # fmt: skip

    def summary(self) -> dict[str, object]:
        out = {
            "method": self.method, "reached": self.n, "grid_cells": int(len(np.unique(self.grid_cells))),
            "valid": self.valid, "under_actuated": self.under_actuated, "stable": self.stable,
            "ranges": self.ranges(), "agreement": self.agreement, "off_grid": self.off_grid, "rays": len(self.rays),
            "ray_stops": _count([t.stop for t in self.rays]), "start": self.start.p.tolist(),
            "rays_moved": sum(len(t.p) > 1 for t in self.rays), "resolution": self.resolution(),
        }  # fmt: skip
        if self.lattice is not None:
            out["lattice"] = self.lattice.summary()
        if self.cover is not None:
            out["cover"] = self.cover.summary()
        return out


def _count(items) -> dict[str, int]:
    out: dict[str, int] = {}
    for x in items:
        out[x] = out.get(x, 0) + 1
    return dict(sorted(out.items(), key=lambda kv: -kv[1]))


def spin_angle(R: np.ndarray) -> np.ndarray:
    """The spin ``psi`` of ``R = T(theta, phi) Rz(psi)`` (the grid's parametrization, grid.py):
    ``T`` takes ``z`` to ``R z`` about a horizontal axis, so ``Rz(psi) = T^T R``. ``(n,)`` rad."""
    k = R[:, :, 2]
    theta = np.arccos(np.clip(k[:, 2], -1, 1))
    phi = np.arctan2(k[:, 1], k[:, 0])
    from ..grid import rotation_tilt

    T = rotation_tilt(theta, phi)
    Rz = np.swapaxes(T, 1, 2) @ R
    return np.arctan2(Rz[:, 1, 0], Rz[:, 0, 0])


def neighbour_graph(grid, valid: np.ndarray):
    """The grid's neighbour graph on its ``valid`` poses (M5), as a scipy sparse matrix.

    Two poses are neighbours when they share the orientation and their positions lie within
    ``2.1 step`` (the ring points of a layer are about ``2 step`` apart along the ring, ``step``
    across rings and layers), or share the position and their orientations differ by at most
    1.1 times the grid's largest orientation spacing (tilt rings, azimuths, spins).
    """
    from scipy.sparse import coo_matrix
    from scipy.spatial import cKDTree

    pos, rot = grid.positions, grid.rotations
    n_o = grid.n_orientations
    V = valid.reshape(len(pos), n_o)
    pairs = cKDTree(pos).query_pairs(2.1 * grid.step, output_type="ndarray")
    cos = (np.einsum("aij,bij->ab", rot, rot) - 1) / 2
    ang = np.arccos(np.clip(cos, -1, 1))
    spacing = max(grid.max_tilt / max(grid.n_tilt, 1), 2 * grid.max_spin / max(grid.n_spin - 1, 1))
    oa, ob = np.nonzero(np.triu(ang <= 1.1 * spacing + 1e-9, k=1))
    rows, cols = [], []
    if len(pairs):
        both = V[pairs[:, 0]] & V[pairs[:, 1]]  # (pairs, n_o)
        e, o = np.nonzero(both)
        rows.append(pairs[e, 0] * n_o + o)
        cols.append(pairs[e, 1] * n_o + o)
    if len(oa):
        both = V[:, oa] & V[:, ob]
        a, e = np.nonzero(both)
        rows.append(a * n_o + oa[e])
        cols.append(a * n_o + ob[e])
    r = np.concatenate(rows) if rows else np.empty(0, int)
    c = np.concatenate(cols) if cols else np.empty(0, int)
    n = grid.n_poses
    return coo_matrix((np.ones(len(r), bool), (r, c)), shape=(n, n)).tocsr()


def _nearest_cells(grid, p: np.ndarray, R: np.ndarray) -> np.ndarray:
    """The grid pose nearest each pose: the nearest position and the nearest orientation."""
    from scipy.spatial import cKDTree

    _, a = cKDTree(grid.positions).query(p)
    rot = grid.rotations
    cos = (np.einsum("nij,bij->nb", R, rot) - 1) / 2
    b = np.argmax(cos, axis=1)
    return a * grid.n_orientations + b


def _start_cell(g, valid: np.ndarray, grasp: Grasp, kp: float) -> int:
    """The grid pose the search starts from: the grasp's nearest, or where that is not held the
    held pose nearest its position."""
    start_cell = _nearest_cells(g, grasp.p[None], grasp.R[None])[0]
    if valid[start_cell]:
        return int(start_cell)
    near = np.flatnonzero(valid)
    if len(near) == 0:
        raise NoHeldStartError(f"no pose of the grid {g.name!r} is held at kp = {kp:g} (the start is held, "
                             "between grid poses): a stiffer --kp or a finer --grid")  # fmt: skip
    pos = g.positions[near // g.n_orientations]
    return int(near[np.argmin(np.linalg.norm(pos - grasp.p, axis=1))])


def _lattice(sys: _System, grasp: Grasp, g, params, options, engine, progress, check, traj, common,
             valid: np.ndarray) -> Reach:  # fmt: skip
    """``reachable(method="lattice")``: M11 (:mod:`handsynth.manipulate.lattice`). ``valid``: the
    base grid's held poses, which ``reachable`` has: the lattice's first round (no extension, the
    grid's own poses, array for array) takes them instead of evaluating the grid again."""
    from .lattice import lattice_reach

    def held_of(lat):
        if (lat.rings, lat.below, lat.above, lat.tilt_rings, lat.spins) == (0, 0, 0, 0, 0):
            return valid
        return _held_mask(sys, lat, params, options, engine)

    lat = lattice_reach(sys, grasp, g, held_of, lambda lat, valid: _start_cell(lat, valid, grasp, sys.kp),
                        progress=progress, check=check)  # fmt: skip
    L = lat.lattice
    P, RR = L.positions[lat.cells // L.n_orientations], L.rotations[lat.cells % L.n_orientations]
    return Reach(method="lattice", p=P, R=RR, grid_cells=lat.cells, rays=traj, lattice=lat, grid=L, **common)


def _held_mask(sys: _System, g, params, options, engine: str) -> np.ndarray:
    """The poses of grid ``g`` the hand holds at its ``kp``, ``(n_poses,)`` bool."""
    from ..engines import workspace

    r = workspace(sys.h, params, g, options, engine=engine, detail=False)
    idx = r.kinematics.pose_index[r.under]
    valid = np.zeros(g.n_poses, bool)
    valid[idx[_held(sys, g, idx, r.stability())]] = True
    return valid


def left_out(
    hand: Hand | HandDesign,
    reach: Reach,
    n: int = 20,
    *,
    params: ManipulationParams = SYMMETRIC_PARAMS,
    options: ModelOptions = DEFAULT_OPTIONS,
    engine: str = "fast",
) -> list[dict[str, object]]:
    """Held cells of a lattice reach's lattice that the set leaves out, and why no path reaches
    them (:func:`handsynth.manipulate.lattice.islands`: each one's island of held cells, the
    failing poses that wall it off, a direct continuation attempt from the nearest reached cell).
    ``hand``, ``params`` and ``options`` must be the reach's own."""
    from .lattice import islands

    if reach.method != "lattice" or reach.lattice is None:
        raise ParameterError(f"left_out needs a lattice reach (method 'lattice'), not {reach.method!r}")
    if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= 10_000:
        raise ParameterError(f"n = {n!r} is outside the allowed range [0, 10000]")
    sys = _System(hand, params, options, reach.kp, INDEPENDENT, engine, rolling=False)
    valid = _held_mask(sys, reach.lattice.lattice, params, options, engine)
    return islands(sys, reach.start, reach.lattice, valid, n)


def path_to(
    hand: Hand | HandDesign,
    reach: Reach,
    k: int,
    *,
    params: ManipulationParams = SYMMETRIC_PARAMS,
    options: ModelOptions = DEFAULT_OPTIONS,
    engine: str = "fast",
    steps: int | None = None,
) -> Trajectory:
    """The continuation path (M4) from a lattice reach's start grasp to its ``k``-th cell
    (``reach.grid_cells[k]``): one straight command segment of ``steps`` steps (default the check's,
    :data:`~handsynth.manipulate.lattice.CHECK_STEPS`) from each cell's commands
    (``u = B q + a / kp``, eq. 12) to the next's, followed as one path, through the cells the
    continuation check reached it by where it checked the cell (the path it confirmed), else
    along the search tree (:func:`~handsynth.manipulate.lattice.chain`; a tree edge's straight
    segment can leave the held set where the check's path goes round). Its last pose is the
    cell's where the path reaches it (``stop == "end of path"``); what a user replays
    (:func:`handsynth.interop.mujoco_replay.replay_path`) to check the cell by another simulator.

    ``hand``, ``params`` and ``options`` must be the reach's own (its servos: ``reach.kp``).
    """
    from .lattice import CHECK_STEPS, chain

    if reach.method != "lattice" or reach.lattice is None:
        raise ParameterError(f"path_to needs a lattice reach (method 'lattice'), not {reach.method!r}")
    n = len(reach.grid_cells)
    if isinstance(k, bool) or not isinstance(k, int | np.integer) or not 0 <= k < n:
        raise ParameterError(f"k = {k!r} is outside the allowed range [0, {n - 1}] (the reached cells)")
    steps = CHECK_STEPS if steps is None else steps
    if isinstance(steps, bool) or not isinstance(steps, int) or not 1 <= steps <= 10_000:
        raise ParameterError(f"steps = {steps!r} is outside the allowed range [1, 10000]")
    lat = reach.lattice
    sys = _System(hand, params, options, reach.kp, INDEPENDENT, engine, rolling=False)
    confirmed = lat.via is not None and lat.via[int(k)] != -2
    idx = chain(lat, int(k), confirmed=confirmed)
    P, R = reach.p[idx], reach.R[idx]
    _, U = _holding_commands(sys, P, R)
    start = reach.start
    at_root = np.abs(start.p - P[0]).max() < 1e-9 and np.abs(start.R - R[0]).max() < 1e-9
    if at_root or confirmed:  # the grasp is the root cell, or the check went from it straight on
        U = U[1:]
    frac = np.linspace(0.0, 1.0, steps + 1)[1:, None]
    rows, last = [start.u[None]], start.u
    for u in U:
        rows.append(last + frac * (u - last))
        last = u
    return _continue(sys, start, np.vstack(rows))


def _held(sys: _System, g, idx: np.ndarray, stab) -> np.ndarray:
    """Which of the grid's under-actuated poses ``idx`` the hand holds at its ``kp`` under its own
    actuation: the stability model's ``held`` for the paper's (a motor of ratio 1 on every joint
    1, its ``B``), else the step checks' held test with the hand's ``B`` (geared motors change
    the servos' stiffness on the joints: ``kp / r^2`` on a joint 1 geared ``r``)."""
    if sys.actuation.is_independent:
        return stab.held(sys.kp)
    P, R = g.positions[idx // g.n_orientations], g.rotations[idx % g.n_orientations]
    return _validate(sys, P, R, np.zeros(sys.actuation.n_inputs))["reason"] == ""


def _rays(sys: _System, grasp: Grasp, n_rays: int, length: float, step: float, seed: int, progress=None,
          generations: int = 1):  # fmt: skip
    """Continuation runs along ``n_rays`` directions of the command space (the ``2 m`` axes
    first, then random unit directions), each ``length`` rad long in steps of ``step``. Each
    further generation starts ``n_rays`` runs in random directions from steps the previous one
    reached (drawn at random), so that the samples spread over the reachable set rather than
    along a star of lines through the start."""
    m = sys.actuation.n_inputs
    rng = np.random.default_rng(seed)
    dirs = [s * e for e in np.eye(m) for s in (1.0, -1.0)]
    while len(dirs) < n_rays:
        v = rng.normal(size=m)
        dirs.append(v / np.linalg.norm(v))
    jobs = [(grasp, d) for d in dirs[:n_rays]]
    n_steps = max(1, int(round(length / step)))
    out: list[Trajectory] = []
    total = n_rays * generations
    for gen in range(generations):
        done = []
        for start, d in jobs:
            U = start.u + np.outer(np.arange(n_steps + 1) * step, d)
            done.append(_continue(sys, start, U))
            if progress is not None:
                progress(len(out) + len(done), total)
        out += done
        pool = [(t, k) for t in done for k in range(1, len(t.p))]
        if gen + 1 == generations or not pool:
            break
        jobs = []
        for _ in range(n_rays):
            t, k = pool[int(rng.integers(len(pool)))]
            v = rng.normal(size=m)
            at = None if t.contacts is None else t.contacts[k]  # rolling pads: where the contacts had rolled
            jobs.append((Grasp(p=t.p[k], R=t.R[k], u=t.u[k], nu=t.reaction[k], contacts=at), v / np.linalg.norm(v)))
    return out


METHODS = ("auto", "grid", "lattice", "cover", "continuation")
COVER_AUTO_INPUTS = 4
"""``method="auto"`` takes the cover for a coupled hand of at most this many inputs (the commercial
presets' four: 12 s and 2 s on the paper grid). Its lattice has ``2k`` neighbours a cell in ``k``
dimensions, and a five-input hand (a maker's file whose spread joints have no ``mimic``: two
motors) ran past 15 minutes at the default spacing; such a hand gets the continuation samples,
and ``method="cover"`` (with a coarser ``spacing`` or fewer ``levels``) when asked."""
"""How :func:`reachable` finds the set."""


def resolve_method(hand, actuation, method: str = "auto") -> str:
    """The method :func:`reachable` runs for ``method`` (``auto`` resolved, before any work):
    ``grid`` for six independent inputs and point contacts, ``cover`` for a coupled hand with
    point contacts and at most :data:`COVER_AUTO_INPUTS` inputs, else ``continuation``."""
    if method != "auto":
        return method
    act = _check_actuation(actuation)
    pads = as_hand(hand).has_pads
    if not pads and act.n_constraints == 0:
        return "grid"
    return "cover" if not pads and act.n_inputs <= COVER_AUTO_INPUTS else "continuation"


def reachable(
    hand: Hand | HandDesign,
    start: Grasp | Sequence[float] | str = "auto",
    *,
    params: ManipulationParams = SYMMETRIC_PARAMS,
    options: ModelOptions = DEFAULT_OPTIONS,
    kp: float = DEFAULT_KP,
    actuation: Actuation | None = None,
    grid=None,
    rays: int | None = None,
    ray_length: float = 1.0,
    ray_step: float = 0.01,
    generations: int | None = None,
    engine: str = "fast",
    seed: int = 0,
    progress: Callable[[int, int | None], None] | None = None,
    method: str = "auto",
    check: int | None = 1000,
    spacing: float = COVER_SPACING,
    levels: int = COVER_LEVELS,
    log: Callable[[str], None] | None = None,
) -> Reach:
    """The reachable workspace from a start grasp (M5-M6).

    Parameters
    ----------
    method : {"auto", "grid", "lattice", "cover", "continuation"}
        ``grid``: the grid's neighbour graph of the held poses (six independent inputs, point
        contacts); ``lattice``: the same without the grid's walls (M11), the grid extended at its
        own spacing for as long as the set touches its sides; ``cover``: a cover of the command
        space by continuation, refined to convergence (M12; any hand: coupled hands, whose
        reachable poses are a lower-dimensional set, and rolling pads, whose state a pose does not
        fix); ``continuation``: samples of continuation runs (a lower bound of the set);
        ``auto``: ``grid`` where it applies, ``cover`` for a coupled hand with point contacts and
        at most :data:`COVER_AUTO_INPUTS` inputs, else ``continuation`` (rolling pads: the cover's
        edges roll one path each, slow; five inputs: the cover's lattice, slow).
    check : int or None
        ``lattice``: the cells checked by a continuation path, the first of the search's order
        (nearest the start; None: all of them).
    spacing, levels : float, int
        ``cover``: the command lattice's first spacing (rad) and the most levels it is halved
        through until a refinement changes the command region by less than 10 % of it (M12,
        :func:`handsynth.manipulate.cover.command_cover`); spacing in [:data:`MIN_SPACING`, 1].
        ``log``: one line a level.
    grid : PoseGrid, optional
        Default the paper grid.
    rays : int, optional
        Continuation runs: the check of the grid method (default 12, the axes of six inputs), the
        samples of the continuation method (default 64).
    ray_length, ray_step : float
        Each ray's command excursion and step (rad).
    generations : int, optional
        Rounds of runs: each round after the first starts ``rays`` runs from random steps the
        last one reached (default 1 for the grid method, whose runs only check the grid; 3 for
        the continuation method, whose runs are the samples). With rolling pads a run starts
        from a step with the contacts where they had rolled to.
    engine : {"fast", "numpy"}
        The static workspace's and the solver's engine.

    Returns
    -------
    Reach
    """
    from scipy.sparse.csgraph import connected_components

    from ..engines import workspace
    from ..grid import PAPER_GRID

    kp = check_servo_stiffness(kp, name="kp")
    act = _check_actuation(actuation)
    pads = as_hand(hand).has_pads
    if method not in METHODS:
        raise ParameterError(f"method = {method!r} is not one of: {', '.join(METHODS)}")
    if method in ("grid", "lattice") and (pads or act.n_constraints):
        why = "rolling pads (a pose does not fix the contacts)" if pads else "a coupled hand (fewer than six inputs)"
        raise ParameterError(f"method = {method!r} needs six independent inputs and point contacts, not {why}: "
                             "use 'continuation' or 'auto'")  # fmt: skip
    if check is not None and (isinstance(check, bool) or not isinstance(check, int) or check < 0):
        raise ParameterError(f"check = {check!r} is outside the allowed range: whole numbers >= 0")
    on_grid = method in ("grid", "lattice") or (method == "auto" and not pads and act.n_constraints == 0)
    method = resolve_method(hand, act, method) if method == "auto" and not on_grid else method
    if isinstance(spacing, bool) or not isinstance(spacing, int | float) or not MIN_SPACING <= spacing <= 1.0:
        raise ParameterError(f"spacing = {spacing!r} is outside the allowed range [{MIN_SPACING:g}, 1] (rad; the "
                             "levels halve it, so the finest is spacing / 2^(levels - 1))")  # fmt: skip
    if isinstance(levels, bool) or not isinstance(levels, int) or not 1 <= levels <= 4:
        raise ParameterError(f"levels = {levels!r} is outside the allowed range [1, 4]")
    for name, v, lo, hi in (("ray_length", ray_length, 0.0, 10.0), ("ray_step", ray_step, 1e-5, 1.0)):
        if isinstance(v, bool) or not isinstance(v, int | float) or not (lo < v <= hi):
            raise ParameterError(f"{name} = {v!r} is outside the allowed range ({lo:g}, {hi:g}] (rad)")
    g = grid or PAPER_GRID
    sys = _System(hand, params, options, kp, act, engine, rolling=pads)
    grasp = _grasp(sys, start, g)
    res = workspace(sys.h, params, g, options, engine=engine, detail=False)
    stab = res.stability()
    ua_idx = res.kinematics.pose_index[res.under]
    n_rays = rays if rays is not None else (0 if method in ("lattice", "cover") else 2 * act.n_inputs if on_grid
                                            else 64)  # fmt: skip
    if isinstance(n_rays, bool) or not isinstance(n_rays, int) or not 0 <= n_rays <= 10_000:
        raise ParameterError(f"rays = {n_rays!r} is outside the allowed range [0, 10000]")
    gens = generations if generations is not None else (1 if on_grid else 3)
    if isinstance(gens, bool) or not isinstance(gens, int) or not 1 <= gens <= 100:
        raise ParameterError(f"generations = {gens!r} is outside the allowed range [1, 100]")
    traj = _rays(sys, grasp, n_rays, ray_length, ray_step, seed, progress, gens)
    common = {"start": grasp, "under_actuated": int(res.under_actuated), "stable": int(stab.stable.sum()), "kp": kp}
    if on_grid:  # the grid's held poses: the grid method's set, the lattice's first round
        valid = np.zeros(g.n_poses, bool)
        valid[ua_idx[_held(sys, g, ua_idx, stab)]] = True
    if method == "lattice":  # valid: the base grid's held poses, as the grid method counts them
        common["valid"] = int(valid.sum())
        return _lattice(sys, grasp, g, params, options, engine, progress, check, traj, common, valid)
    if method == "cover":
        from .cover import command_cover

        cov = command_cover(sys, grasp, spacing=float(spacing), levels=levels, progress=progress, log=log)
        return Reach(method="cover", p=cov.p, R=cov.R, grid_cells=_nearest_cells(g, cov.p, cov.R),
                     valid=int(stab.held(kp).sum()), rays=traj, cover=cov, **common)  # fmt: skip
    if on_grid:
        A = neighbour_graph(g, valid)
        _, labels = connected_components(A, directed=False)
        start_cell = _start_cell(g, valid, grasp, kp)  # between grid poses: the nearest held one
        cells = np.flatnonzero(valid & (labels == labels[start_cell]))
        P, RR = g.positions[cells // g.n_orientations], g.rotations[cells % g.n_orientations]
        agreement, off_grid = None, None
        samples = [t for t in traj if t.steps > 0]
        if samples:
            sp = np.concatenate([t.p[1:] for t in samples])
            sR = np.concatenate([t.R[1:] for t in samples])
            near = _nearest_cells(g, sp, sR)
            on_valid = valid[near]
            off_grid = float(1.0 - on_valid.mean())
            agreement = float(np.isin(near[on_valid], cells).mean()) if on_valid.any() else None
        return Reach(method="grid", p=P, R=RR, grid_cells=cells, valid=int(valid.sum()), rays=traj,
                     agreement=agreement, off_grid=off_grid, grid=g, **common)  # fmt: skip
    P = np.concatenate([t.p for t in traj]) if traj else grasp.p[None]
    RR = np.concatenate([t.R for t in traj]) if traj else grasp.R[None]
    cells = _nearest_cells(g, P, RR)
    return Reach(method="continuation", p=P, R=RR, grid_cells=cells, valid=int(stab.held(kp).sum()), rays=traj,
                 **common)  # fmt: skip
