"""Reach without walls (issue 30, item 1; docs/model.md M11): the held poses connected to the grasp
on a lattice of the pose grid's spacing that extends itself past the grid's bounds for as long as
the set touches them (positions, tilt to 180 degrees, spin to +-180 degrees).

The lattice (:class:`LatticeGrid`) is a :class:`~handsynth.grid.PoseGrid` whose first positions
and first orientations are the base grid's own, bit for bit, followed by the new rings, layers,
tilt rings and spins: the engines evaluate it as any grid, and with no extension it is the base
grid. The connected part is found by a breadth-first search over the held cells (the grid
method's neighbour relation, :func:`handsynth.manipulate.reach.neighbour_graph`'s), which also
gives every cell a parent: the continuation check follows that tree, one short command segment an
edge, and counts the cells a continuation path reaches.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..grid import PoseGrid, rotation_tilt, rotation_z
from ..progress import stage

__all__ = [
    "LatticeGrid",
    "LatticeReach",
    "lattice_reach",
    "dexterous",
    "constant_orientation",
    "position_volume",
    "orientation_angles",
    "DIRECTIONS",
    "LIMIT_KINDS",
    "MAX_LATTICE_POSES",
]

MAX_LATTICE_POSES = 60_000_000
"""The lattice's own cap (poses): past it the lattice grows no further, and the output says so."""
MAX_ROUNDS = 60
"""... and at most this many extensions (each evaluates the whole lattice again)."""
GROW = {"rings": 2, "below": 2, "above": 2, "tilt": 2, "spin": 2}
"""How much a side of the lattice grows when the set touches it: rings and layers of positions,
tilt rings, spins on each side."""
DIRECTIONS = ("+x", "-x", "+y", "-y", "+z", "-z", "tilt", "+spin", "-spin")
"""The directions whose end is reported (:attr:`LatticeReach.limits`)."""
CHECK_STEPS = 4
"""Continuation steps of one edge of the check (a neighbour step of the lattice)."""
CHECK_TOL = 1e-6
"""The check's end must be within this of its cell (finger lengths, rad)."""


@dataclass(frozen=True)
class LatticeGrid(PoseGrid):
    """The pose grid ``base`` extended by ``rings`` rings of positions, ``below`` and ``above``
    layers, ``tilt_rings`` rings of tilt and ``spins`` spins on each side, at the base grid's own
    spacing. Its first positions and orientations are the base grid's, in its order."""

    base: PoseGrid | None = None
    rings: int = 0
    below: int = 0
    above: int = 0
    tilt_rings: int = 0
    spins: int = 0

    @classmethod
    def around(cls, base: PoseGrid, rings: int = 0, below: int = 0, above: int = 0, tilt_rings: int = 0,
               spins: int = 0) -> LatticeGrid:  # fmt: skip
        """The lattice of ``base`` with the given extension (counts of the base grid's steps)."""
        d_tilt = base.max_tilt / base.n_tilt
        d_spin = 2 * base.max_spin / (base.n_spin - 1)
        n_tilt, n_spin = base.n_tilt + tilt_rings, base.n_spin + 2 * spins
        return cls(name=f"{base.name}+lattice", step=base.step, radius=base.radius + rings * base.step,
                   z_lo=base.z_lo - below * base.step, z_hi=base.z_hi + above * base.step, n_tilt=n_tilt,
                   max_tilt=min(n_tilt * d_tilt, math.pi), n_spin=n_spin,
                   max_spin=min(0.5 * (n_spin - 1) * d_spin, math.pi), parameterization=base.parameterization,
                   base=base, rings=rings, below=below, above=above, tilt_rings=tilt_rings, spins=spins)  # fmt: skip

    # -- the base grid's spacing ---------------------------------------------------------
    @property
    def tilt_step(self) -> float:
        return self.base.tilt_step

    @property
    def spin_step(self) -> float:
        return self.base.spin_step

    @property
    def _layers(self) -> np.ndarray:
        """The base grid's layers' heights, then the new ones below and above."""
        b = self.base
        n_z = int(math.floor((b.z_hi - b.z_lo) / b.step + 1e-9)) + 1
        zs = b.z_lo + b.step * np.arange(n_z)
        return np.concatenate([zs, zs[0] - b.step * np.arange(1, self.below + 1),
                               zs[-1] + b.step * np.arange(1, self.above + 1)])  # fmt: skip

    @cached_property
    def ring_index(self) -> np.ndarray:
        """The ring (0: the centre) of every position, ``(n_pos,)``."""
        return self._position_parts[1]

    @cached_property
    def layer_index(self) -> np.ndarray:
        """The layer of every position (0 the lowest), ``(n_pos,)``."""
        z = self.positions[:, 2]
        return np.rint((z - z.min()) / self.step).astype(int)

    @cached_property
    def _position_parts(self) -> tuple[np.ndarray, np.ndarray]:
        b = self.base
        n_ring0 = int(math.floor(b.radius / b.step + 1e-9))
        base_pos = b.positions
        ring0 = np.concatenate([[0]] + [[k] * round(math.pi * k) for k in range(1, n_ring0 + 1)]).astype(int)
        n_z0 = len(base_pos) // len(ring0)
        parts, rings = [base_pos], [np.tile(ring0, n_z0)]

        def ring_points(k: int) -> np.ndarray:
            n_pts = round(math.pi * k)
            ang = 2.0 * math.pi * np.arange(n_pts) / n_pts
            return b.step * k * np.stack([np.cos(ang), np.sin(ang)], axis=-1)

        new_rings = [ring_points(k) for k in range(n_ring0 + 1, n_ring0 + self.rings + 1)]
        zs = self._layers
        if new_rings:  # the new rings of the base grid's layers
            xy = np.concatenate(new_rings)
            kk = np.concatenate([[k] * round(math.pi * k) for k in range(n_ring0 + 1, n_ring0 + self.rings + 1)])
            for z in zs[:n_z0]:
                parts.append(np.column_stack([xy, np.full(len(xy), z)]))
                rings.append(kk)
        full = np.concatenate([np.zeros((1, 2))] + [ring_points(k) for k in range(1, n_ring0 + self.rings + 1)])
        kfull = np.concatenate([[0]] + [[k] * round(math.pi * k) for k in range(1, n_ring0 + self.rings + 1)])
        for z in zs[n_z0:]:  # the new layers, whole
            parts.append(np.column_stack([full, np.full(len(full), z)]))
            rings.append(kfull)
        return np.concatenate(parts), np.concatenate(rings).astype(int)

    @cached_property
    def positions(self) -> np.ndarray:  # type: ignore[override]
        if self.base is None:
            return super().positions
        return self._position_parts[0]

    @cached_property
    def _orientation_parts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Rotations, tilts, azimuths and spins of every orientation: the base grid's first."""
        b = self.base
        t0, p0 = b.directions
        s0 = b.spins
        tilt = _tilt_function(self)
        dt, ds = self.tilt_step, self.spin_step
        new_spins = np.concatenate([s0[-1] + ds * np.arange(1, self.spins + 1),
                                    s0[0] - ds * np.arange(1, self.spins + 1)])  # fmt: skip
        new_spins = new_spins[(new_spins <= math.pi + 1e-9) & (new_spins > -math.pi + 1e-9)]  # -pi is +pi
        t_new, p_new = [], []
        for r in range(b.n_tilt + 1, b.n_tilt + self.tilt_rings + 1):
            if r * dt > math.pi + 1e-9:
                break
            n_phi = 6 * r
            t_new += [r * dt] * n_phi
            p_new += list(2.0 * math.pi * np.arange(n_phi) / n_phi)
        t_new, p_new = np.asarray(t_new), np.asarray(p_new)
        all_spins = np.concatenate([s0, new_spins])
        blocks = [(t0, p0, s0), (t0, p0, new_spins), (t_new, p_new, all_spins)]
        R, T, P, S = [b.rotations], [], [], []
        for k, (th, ph, sp) in enumerate(blocks):
            if len(th) and len(sp):
                if k:
                    R.append(np.einsum("dij,sjk->dsik", tilt(th, ph), rotation_z(sp)).reshape(-1, 3, 3))
                T.append(np.repeat(th, len(sp)))
                P.append(np.repeat(ph, len(sp)))
                S.append(np.tile(sp, len(th)))
        return np.concatenate(R), np.concatenate(T), np.concatenate(P), np.concatenate(S)

    @cached_property
    def rotations(self) -> np.ndarray:  # type: ignore[override]
        if self.base is None:
            return super().rotations
        return self._orientation_parts[0]

    @property
    def orientation_angles(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tilt, azimuth and spin of every orientation (rad), ``(n_o,)`` each."""
        _, t, p, s = self._orientation_parts
        return t, p, s

    @property
    def n_positions(self) -> int:  # type: ignore[override]
        if self.base is None:
            return super().n_positions
        return len(self._position_parts[0])

    @property
    def n_orientations(self) -> int:  # type: ignore[override]
        if self.base is None:
            return super().n_orientations
        return len(self._orientation_parts[1])

    @cached_property
    def neighbours(self) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """The CSR neighbour lists of the positions and of the orientations (M5's rule), built
        once a lattice: the search and the continuation check both walk them."""
        return _position_neighbours(self), _orientation_neighbours(self)

    def base_index(self, cells: np.ndarray) -> np.ndarray:
        """The base grid's pose index of lattice ``cells`` that are the base grid's (-1 elsewhere)."""
        b = self.base
        i, o = cells // self.n_orientations, cells % self.n_orientations
        return np.where((i < b.n_positions) & (o < b.n_orientations), i * b.n_orientations + o, -1)

    def describe(self) -> dict[str, object]:
        out = super().describe()
        out.update(base=self.base.name, rings=self.rings, below=self.below, above=self.above,
                   tilt_rings=self.tilt_rings, spins=self.spins, positions=self.n_positions,
                   orientations=self.n_orientations, poses=self.n_poses)  # fmt: skip
        return out


def _tilt_function(g: PoseGrid):
    """The grid's ``(theta, phi)`` to rotation (module grid's parametrizations)."""
    from ..grid import rotation_ryrx

    return rotation_tilt if g.parameterization == "tilt" else rotation_ryrx


# -- the neighbour lists and the search ------------------------------------------------------
def _position_neighbours(g: LatticeGrid) -> tuple[np.ndarray, np.ndarray]:
    """CSR lists of each position's neighbours (within ``2.1 step``: the grid method's rule)."""
    from scipy.spatial import cKDTree

    pairs = cKDTree(g.positions).query_pairs(2.1 * g.step, output_type="ndarray")
    return _csr(len(g.positions), pairs)


def _orientation_neighbours(g: LatticeGrid) -> tuple[np.ndarray, np.ndarray]:
    """CSR lists of each orientation's neighbours: within 1.1 times the base grid's largest
    orientation spacing (the grid method's rule), by chordal distance ``|R_a - R_b| = 2 sqrt(2)
    sin(angle / 2)`` in a k-d tree."""
    from scipy.spatial import cKDTree

    spacing = max(g.tilt_step, g.spin_step)
    r = 2.0 * math.sqrt(2.0) * math.sin(0.5 * (1.1 * spacing + 1e-9))
    pairs = cKDTree(g.rotations.reshape(-1, 9)).query_pairs(r, output_type="ndarray")
    return _csr(g.n_orientations, pairs)


def _csr(n: int, pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    if len(pairs) == 0:
        return np.zeros(n + 1, np.int64), np.zeros(0, np.int64)
    a = np.concatenate([pairs[:, 0], pairs[:, 1]])
    b = np.concatenate([pairs[:, 1], pairs[:, 0]])
    order = np.argsort(a, kind="stable")
    a, b = a[order], b[order]
    indptr = np.zeros(n + 1, np.int64)
    np.add.at(indptr, a + 1, 1)
    return np.cumsum(indptr), b.astype(np.int64)


def _expand(cells: np.ndarray, n_o: int, pos_nb, ori_nb) -> tuple[np.ndarray, np.ndarray]:
    """Every neighbour of ``cells`` (position neighbours at the same orientation, orientation
    neighbours at the same position), with the cell it came from: ``(neighbours, parents)``."""
    i, o = cells // n_o, cells % n_o
    out, par = [], []
    for (ptr, idx), key, by_position in ((pos_nb, i, True), (ori_nb, o, False)):
        counts = ptr[key + 1] - ptr[key]
        rep = np.repeat(np.arange(len(cells)), counts)
        starts = np.repeat(ptr[key], counts)
        offs = np.arange(len(rep)) - np.repeat(np.cumsum(counts) - counts, counts)
        nb = idx[starts + offs]
        out.append(nb * n_o + o[rep] if by_position else i[rep] * n_o + nb)
        par.append(cells[rep])
    return np.concatenate(out), np.concatenate(par)


def search(g: LatticeGrid, valid: np.ndarray, start: int) -> tuple[np.ndarray, np.ndarray]:
    """Breadth-first search over the ``valid`` cells from ``start``: the cells reached, in the
    order found, and each one's parent (``-1`` for the start), ``(k,)`` each."""
    pos_nb, ori_nb = g.neighbours
    n_o = g.n_orientations
    seen = np.zeros(g.n_poses, bool)
    seen[start] = True
    order, parents = [np.array([start])], [np.array([-1])]
    frontier = np.array([start])
    while len(frontier):
        nb, par = _expand(frontier, n_o, pos_nb, ori_nb)
        ok = valid[nb] & ~seen[nb]
        nb, par = nb[ok], par[ok]
        nb, first = np.unique(nb, return_index=True)
        par = par[first]
        seen[nb] = True
        order.append(nb)
        parents.append(par)
        frontier = nb
    return np.concatenate(order), np.concatenate(parents)


# -- the result ---------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class LatticeReach:
    """The lattice's part of :class:`~handsynth.manipulate.reach.Reach` (method ``lattice``).

    Attributes
    ----------
    lattice : LatticeGrid
        The lattice at its last extension.
    cells : (k,) int array
        The reached lattice cells, in the search's order (the start first).
    parents : (k,) int array
        Each cell's parent in the search (``-1`` the start's).
    inside : int
        Reached cells that are the base grid's poses (comparable with the grid method's count).
    capped : list of str
        The sides the lattice could not extend past (its cap, :data:`MAX_LATTICE_POSES`, or 180
        degrees): the set may go on there.
    limits : dict
        For each of :data:`DIRECTIONS`, how the poses one step beyond the set's extreme cells fail
        (the path checks' reasons, counted; ``lattice cap`` where the lattice could not grow).
    checked : int
        Cells a continuation path was run to (the search's tree, one command segment an edge).
    confirmed : int
        Of those, the cells the path reached (to :data:`CHECK_TOL`).
    rounds : int
        Times the lattice was extended and searched.
    """

    lattice: LatticeGrid
    cells: np.ndarray
    parents: np.ndarray
    inside: int
    capped: list = field(default_factory=list)
    limits: dict = field(default_factory=dict)
    checked: int = 0
    confirmed: int = 0
    rounds: int = 1
    via: np.ndarray | None = None
    """``(k,)`` int: the cell (index into ``cells``) each checked cell's confirming path came from
    (``-1`` the start's, ``-2`` a cell not checked or not reached); None without a check."""

    def position_volume(self) -> float:
        """The reached positions' volume (L^3, :func:`position_volume`)."""
        g = self.lattice
        return position_volume(g, np.unique(self.cells // g.n_orientations))

    def orientation_share(self) -> np.ndarray:
        """The share of all orientations reached at each reached position (the cells' measure
        ``dOmega dpsi`` over ``8 pi^2``), ``(n_positions_reached,)``, in ``np.unique`` order."""
        g = self.lattice
        w = _orientation_weights(g)
        pos, inv = np.unique(self.cells // g.n_orientations, return_inverse=True)
        return np.bincount(inv, weights=w[self.cells % g.n_orientations], minlength=len(pos))

    def per_position(self) -> dict[str, np.ndarray]:
        """At each reached position: its centre (n, 3), the largest tilt and the spin range
        (degrees) reached there, and the share of orientations."""
        g = self.lattice
        tilt, _, spin = g.orientation_angles
        pos, inv = np.unique(self.cells // g.n_orientations, return_inverse=True)
        o = self.cells % g.n_orientations
        t, s = np.degrees(tilt[o]), np.degrees(spin[o])
        tmax = np.full(len(pos), -np.inf)
        smin, smax = np.full(len(pos), np.inf), np.full(len(pos), -np.inf)
        np.maximum.at(tmax, inv, t)
        np.minimum.at(smin, inv, s)
        np.maximum.at(smax, inv, s)
        return {"p": g.positions[pos], "tilt_max": tmax, "spin_min": smin, "spin_max": smax,
                "orientation_share": self.orientation_share()}  # fmt: skip

    def summary(self) -> dict[str, object]:
        g = self.lattice
        return {
            "lattice": g.describe(), "rounds": self.rounds, "inside_base_grid": self.inside,
            "position_volume": self.position_volume(),
            "orientation_share_max": float(self.orientation_share().max()) if len(self.cells) else 0.0,
            "capped": list(self.capped), "limits": self.limits, "checked": self.checked,
            "confirmed": self.confirmed,
        }  # fmt: skip


def position_volume(g: PoseGrid, positions: np.ndarray) -> float:
    """The volume (L^3) of the grid's ``positions`` (indices): each position's cell of the ring
    lattice is its ring's annulus ``2 pi k step^2`` shared by the ring's ``round(pi k)`` points
    (``pi (step / 2)^2`` for the centre), ``step`` high; the cells tile each layer's disc."""
    xy = g.positions[positions, :2]
    k = np.rint(np.hypot(xy[:, 0], xy[:, 1]) / g.step)
    n_k = np.where(k > 0, np.round(np.pi * k), 1.0)
    area = np.where(k > 0, 2.0 * np.pi * k * g.step**2, np.pi * (0.5 * g.step) ** 2) / n_k
    return float((area * g.step).sum())


def orientation_angles(g: PoseGrid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tilt, azimuth and spin (rad) of every orientation of a grid or a lattice, ``(n_o,)`` each."""
    if isinstance(g, LatticeGrid) and g.base is not None:
        return g.orientation_angles
    theta, phi = g.directions
    n_s = len(g.spins)
    return np.repeat(theta, n_s), np.repeat(phi, n_s), np.tile(g.spins, len(theta))


def dexterous(g: PoseGrid, cells: np.ndarray, tilt: float, spin: float, complete: bool) -> dict[str, object]:
    """Merlet's dexterous workspace (*Parallel Robots*, 2006, ch. 6) of the reached ``cells`` of a
    grid or lattice: the positions where every orientation of the grid with tilt <= ``tilt`` and
    ``|spin| <= spin`` (degrees) is reached. ``complete``: the cells are the whole set up to
    the grid's orientation bounds (a lattice that did not touch them), so an orientation past
    them is unreached; else such an orientation set is refused.

    Returns
    -------
    dict
        ``tilt``, ``spin``, ``orientations`` (how many the set holds), ``tilt_used`` and
        ``spin_used`` (the largest tilt and |spin| among them, deg: the grid's rings and spins
        within the asked bounds), ``positions`` (count), ``p`` (n, 3), ``volume`` (L^3) and
        ``ranges`` (x, y, z).
    """
    from ..design import ParameterError

    t, _, s = orientation_angles(g)
    tol = 1e-9
    if not complete and (math.radians(tilt) > t.max() + tol or math.radians(spin) > np.abs(s).max() + tol):
        raise ParameterError(f"the orientation set tilt <= {tilt:g}, |spin| <= {spin:g} deg is past the grid "
                             f"{g.name!r}'s {math.degrees(t.max()):g} and {math.degrees(np.abs(s).max()):g} deg: "
                             "use the lattice (reach --method lattice)")  # fmt: skip
    want = np.flatnonzero((t <= math.radians(tilt) + tol) & (np.abs(s) <= math.radians(spin) + tol))
    n_o = g.n_orientations
    pos, o = cells // n_o, cells % n_o
    inside = np.isin(o, want)
    uniq, counts = np.unique(pos[inside], return_counts=True)
    full = uniq[counts == len(want)] if len(want) else np.unique(pos)
    used = {
        "tilt_used": math.degrees(float(t[want].max())) if len(want) else 0.0,
        "spin_used": math.degrees(float(np.abs(s[want]).max())) if len(want) else 0.0,
    }
    return _positions_out(g, full, {"tilt": tilt, "spin": spin, "orientations": int(len(want)), **used})


def constant_orientation(g: PoseGrid, cells: np.ndarray, tilt: float, spin: float, azimuth: float = 0.0
                         ) -> dict[str, object]:  # fmt: skip
    """Merlet's constant-orientation workspace of the reached ``cells``: the positions where the
    grid's orientation nearest ``(tilt, azimuth, spin)`` (degrees) is reached; the one taken is
    in the result (``tilt``, ``azimuth``, ``spin``), with ``positions``, ``p``, ``volume``,
    ``ranges``."""
    t, a, s = orientation_angles(g)
    R = g.rotations
    from ..grid import rotation_z

    target = _tilt_function(g)(np.radians([tilt]), np.radians([azimuth])) @ rotation_z(np.radians([spin]))
    o = int(np.argmax(np.einsum("nij,ij->n", R, target[0])))
    pos = np.unique(cells[cells % g.n_orientations == o] // g.n_orientations)
    return _positions_out(g, pos, {"tilt": float(np.degrees(t[o])), "azimuth": float(np.degrees(a[o])),
                                   "spin": float(np.degrees(s[o]))})  # fmt: skip


def parse_orientation_set(text: str, keys: tuple[str, ...] = ("tilt", "spin")) -> dict[str, float]:
    """``tilt=T,spin=S[,azimuth=A]`` (degrees) as a dict: the keys of ``keys``, tilt and spin
    required, each in [0, 180] (the azimuth in [-360, 360]); a one-line :class:`ParameterError`
    naming the part otherwise (``reach --dexterous``, ``--orientation``, the explorer)."""
    from ..design import ParameterError

    out: dict[str, float] = {}
    for part in str(text).split(","):
        key, sep, val = part.partition("=")
        key = key.strip()
        if not sep or key not in keys:
            raise ParameterError(f"{part.strip()[:40]!r} is not one of {', '.join(k + '=DEG' for k in keys)}")
        try:
            x = float(val)
        except ValueError:
            raise ParameterError(f"{key} = {val.strip()[:40]!r} is not a number (degrees)") from None
        lo, hi = (-360.0, 360.0) if key == "azimuth" else (0.0, 180.0)
        if not lo <= x <= hi:
            raise ParameterError(f"{key} = {x:g} is outside the allowed range [{lo:g}, {hi:g}] (deg)")
        out[key] = x
    missing = [k for k in ("tilt", "spin") if k not in out]
    if missing:
        raise ParameterError(f"{str(text)[:60]!r} lacks {' and '.join(missing)}=DEG")
    return out


def workspace_label(key: str, d: dict[str, object]) -> str:
    """The name of a Merlet workspace (``dexterous`` or ``constant_orientation``, the dict of
    :func:`dexterous` or :func:`constant_orientation`), for tables, legends and traces."""
    if key == "dexterous":

        def bound(name: str) -> str:  # the asked bound, and the grid's last ring or spin within it
            asked, used = float(d[name]), float(d.get(f"{name}_used", d[name]))  # type: ignore[arg-type]
            return f"{asked:g}" + (f" (the grid's to {used:.4g})" if used < asked - 1e-6 else "")

        return (f"dexterous (tilt <= {bound('tilt')}, |spin| <= {bound('spin')} deg, {d['orientations']} "
                "orientations)")  # fmt: skip
    return f"constant orientation (tilt {d['tilt']:.2f}, azimuth {d['azimuth']:.2f}, spin {d['spin']:.2f} deg)"


def _positions_out(g: PoseGrid, pos: np.ndarray, head: dict) -> dict[str, object]:
    P = g.positions[pos]
    ranges = {nm: (float(P[:, k].min()), float(P[:, k].max())) for k, nm in enumerate("xyz")} if len(P) else {}
    return {**head, "positions": int(len(pos)), "p": P, "volume": position_volume(g, pos), "ranges": ranges}


def _orientation_weights(g: LatticeGrid) -> np.ndarray:
    """Each orientation's cell measure over ``8 pi^2`` (its direction's band of the sphere shared
    by the ring's azimuths, times the spin spacing; ``(n_o,)``)."""
    tilt, _, _ = g.orientation_angles
    dt, ds = g.tilt_step, g.spin_step
    r = np.rint(tilt / dt).astype(int)
    lo, hi = np.clip((r - 0.5) * dt, 0, np.pi), np.clip((r + 0.5) * dt, 0, np.pi)
    band = 2.0 * np.pi * (np.cos(lo) - np.cos(hi))
    n_dir = np.where(r > 0, 6 * r, 1)
    return band / n_dir * ds / (8.0 * np.pi**2)


def _touching(g: LatticeGrid, cells: np.ndarray) -> dict[str, bool]:
    """Which sides of the lattice the ``cells`` reach: its outer ring, lowest and highest layer,
    outer tilt ring and extreme spins."""
    pos, o = cells // g.n_orientations, cells % g.n_orientations
    tilt, _, spin = g.orientation_angles
    n_ring = int(g.ring_index.max())
    lay = g.layer_index[pos]
    return {
        "rings": bool((g.ring_index[pos] == n_ring).any()),
        "below": bool((lay == 0).any()),
        "above": bool((lay == g.layer_index.max()).any()),
        # the orientations grow only while a step more stays within 180 degrees
        "tilt": bool((tilt[o] >= tilt.max() - 1e-9).any()) and tilt.max() + g.tilt_step <= math.pi + 1e-9,
        "spin": bool((np.abs(spin[o]) >= np.abs(spin).max() - 1e-9).any())
        and np.abs(spin).max() + g.spin_step <= math.pi + 1e-9,
    }


def lattice_reach(sys, grasp, base: PoseGrid, held_of, start_cell_of, progress=None,
                  check: int | None = None) -> LatticeReach:  # fmt: skip
    """Grow the lattice of ``base`` until the held set connected to the grasp stops touching its
    sides (or a side reaches its cap), then check it by continuation.

    ``held_of(grid)`` gives the held mask ``(n_poses,)`` of a grid; ``start_cell_of(grid, held)``
    the start's cell. ``check``: the cells checked by continuation, the first of the search's
    order (default all; :func:`_check`).
    """
    from ..design import ParameterError

    if base.n_tilt < 1 or base.n_spin < 3:
        raise ParameterError(f"grid {base.name!r} has n_tilt = {base.n_tilt} and n_spin = {base.n_spin}: the "
                             "lattice grows at the grid's own orientation spacing, which needs n_tilt >= 1 and "
                             "n_spin >= 3")  # fmt: skip
    stage(progress, "reach lattice", "rounds")
    ext = {"rings": 0, "below": 0, "above": 0, "tilt": 0, "spin": 0}
    capped: set[str] = set()
    rounds = 0
    while True:
        rounds += 1
        g = LatticeGrid.around(base, ext["rings"], ext["below"], ext["above"], ext["tilt"], ext["spin"])
        valid = held_of(g)
        start = start_cell_of(g, valid)
        cells, parents = search(g, valid, start)
        if progress is not None:
            progress(rounds, rounds + 1)
        grow = [k for k, v in _touching(g, cells).items() if v]
        if not grow:
            break
        nxt = {k: ext[k] + (GROW[k] if k in grow else 0) for k in ext}
        try:  # a grid's own bounds (radius, z within 10 finger lengths) are a cap too
            trial = LatticeGrid.around(base, nxt["rings"], nxt["below"], nxt["above"], nxt["tilt"], nxt["spin"])
        except ParameterError:
            trial = None
        if trial is None or trial.n_poses > MAX_LATTICE_POSES or rounds >= MAX_ROUNDS:  # the lattice's own cap
            capped.update(grow)
            break
        ext = nxt
    inside = int((g.base_index(cells) >= 0).sum())
    limits = _limits(sys, g, cells, capped)
    stage(progress, "reach check", "cells")
    checked, confirmed, via = _check(sys, grasp, g, cells, parents, check, progress)
    return LatticeReach(lattice=g, cells=cells, parents=parents, inside=inside, capped=sorted(capped),
                        limits=limits, checked=checked, confirmed=confirmed, rounds=rounds,
                        via=via if checked else None)  # fmt: skip


def extreme_cells(lat: LatticeReach, direction: str, n: int = 10) -> np.ndarray:
    """The ``n`` reached cells farthest in one of :data:`DIRECTIONS` (``+x``: the largest x;
    ``tilt``: the largest tilt; ``+spin``/``-spin``: the largest/smallest spin): the set's boundary
    there, nearest the start first among equals. Indices into ``lat.cells``, ``(<= n,)``."""
    from ..design import ParameterError

    if direction not in DIRECTIONS:
        raise ParameterError(f"direction = {direction!r} is not one of: {', '.join(DIRECTIONS)}")
    g = lat.lattice
    pos, o = lat.cells // g.n_orientations, lat.cells % g.n_orientations
    tilt, _, spin = g.orientation_angles
    if direction == "tilt":
        key = tilt[o]
    elif direction.endswith("spin"):
        key = spin[o] * (1.0 if direction[0] == "+" else -1.0)
    else:
        key = g.positions[pos, "xyz".index(direction[1])] * (1.0 if direction[0] == "+" else -1.0)
    return np.argsort(-np.round(key, 12), kind="stable")[:n]


def chain(lat: LatticeReach, k: int, confirmed: bool = False) -> np.ndarray:
    """The path from the start to ``lat.cells[k]`` through the lattice: indices into
    ``lat.cells``, the start first, ``(depth + 1,)``. The search tree's, or with ``confirmed``
    the continuation check's (each cell from the one its confirming path came from,
    :attr:`LatticeReach.via`; the cell must have been checked and reached)."""
    from ..design import ParameterError

    out = [k]
    if confirmed:
        if lat.via is None or lat.via[k] == -2:
            raise ParameterError(f"cell {k} was not reached by the continuation check (check more cells)")
        while lat.via[out[-1]] >= 0:
            out.append(int(lat.via[out[-1]]))
        return np.array(out[::-1])
    where = {int(c): j for j, c in enumerate(lat.cells)}
    while lat.parents[out[-1]] >= 0:
        out.append(where[int(lat.parents[out[-1]])])
    return np.array(out[::-1])


# -- which limit ended the set --------------------------------------------------------------------
PROBES = 40
"""Poses probed one step beyond the set's extreme cells, per direction (at most)."""


def _limits(sys, g: LatticeGrid, cells: np.ndarray, capped: set[str]) -> dict[str, dict[str, int]]:
    """For each of :data:`DIRECTIONS`: the path checks' reasons at the poses one lattice step
    beyond the set's extreme cells in that direction (up to :data:`PROBES` of them)."""
    from .checks import _validate

    n_o = g.n_orientations
    P, o = g.positions[cells // n_o], cells % n_o
    tilt, azim, spin = g.orientation_angles
    out: dict[str, dict[str, int]] = {}
    side = {"+x": "rings", "-x": "rings", "+y": "rings", "-y": "rings", "+z": "above", "-z": "below",
            "tilt": "tilt", "+spin": "spin", "-spin": "spin"}  # fmt: skip
    for d in DIRECTIONS:
        if d in ("+x", "-x", "+y", "-y", "+z", "-z"):
            ax, sg = "xyz".index(d[1]), 1.0 if d[0] == "+" else -1.0
            val = sg * P[:, ax]
            ext = val >= val.max() - 0.5 * g.step
            pp = P[ext].copy()
            pp[:, ax] += sg * g.step
            RR = g.rotations[o[ext]]
        elif d == "tilt":
            t = tilt[o]
            ext = t >= t.max() - 1e-9
            pp = P[ext]
            RR = _rotations(g, t[ext] + g.tilt_step, azim[o[ext]], spin[o[ext]])
        else:
            sg = 1.0 if d[0] == "+" else -1.0
            s = sg * spin[o]
            ext = s >= s.max() - 1e-9
            pp = P[ext]
            RR = _rotations(g, tilt[o[ext]], azim[o[ext]], spin[o[ext]] + sg * g.spin_step)
        k = np.linspace(0, len(pp) - 1, min(PROBES, len(pp))).astype(int)
        counts: dict[str, int] = {}
        if side[d] in capped:
            counts["lattice cap"] = len(k)
        else:
            v = _validate(sys, pp[k], RR[k], np.zeros(sys.actuation.n_inputs))
            for r, why in zip(v["reason"], v["detail"], strict=True):
                key = _reason_class(str(r), str(why))
                counts[key] = counts.get(key, 0) + 1
        out[d] = dict(sorted(counts.items(), key=lambda kv: -kv[1]))
    return out


def _rotations(g: LatticeGrid, tilt, azim, spin) -> np.ndarray:
    return _tilt_function(g)(np.asarray(tilt, float), np.asarray(azim, float)) @ rotation_z(np.asarray(spin, float))


LIMIT_KINDS = ("slip", "tendon slack", "joint limit", "contact angle", "reach", "instability", "singular",
               "held (not connected on the lattice)", "lattice cap")  # fmt: skip
"""The kinds of :attr:`LatticeReach.limits`."""


def _reason_class(reason: str, detail: str = "") -> str:
    """The path checks' reason (and a limit's ``detail``) as one of :data:`LIMIT_KINDS`."""
    if not reason:
        return "held (not connected on the lattice)"  # the pose one step on is held, not joined
    if reason.startswith("slip"):
        return "slip"
    if reason.startswith("tendon"):
        return "tendon slack"
    if reason.startswith("limit"):
        return "contact angle" if "contact-angle" in detail else "reach" if "cannot reach" in detail else "joint limit"
    if reason == "unstable":
        return "instability"
    return "singular"


# -- the held cells the set leaves out --------------------------------------------------------------
def islands(sys, grasp, lat: LatticeReach, valid: np.ndarray, n: int = 20) -> list[dict[str, object]]:
    """Why no path reaches held cells the set leaves out (issue 30 item 6): the ``n`` held lattice
    cells outside the reached set nearest the start's position, each with

    - ``island``: the held cells joined to it on the lattice (its connected part of ``valid``
      without the reached set, :func:`search`), and ``cells`` of them;
    - ``wall``: how the lattice neighbours of that island that are not held fail the path checks
      (:data:`LIMIT_KINDS`, counted; none is a reached cell, or the island would be reached):
      every path from the set to the island crosses poses of these kinds;
    - ``direct``: a continuation path (one straight command segment, 20 steps) from the nearest
      reached cell to it, and how it ended (``stop``, ``steps``, and whether it arrived).

    ``valid``: the lattice's held mask ``(n_poses,)``, the one the search ran on.
    """
    from ..design import ParameterError
    from .checks import _holding_commands, _validate
    from .paths import Grasp, _continue

    g = lat.lattice
    n_o = g.n_orientations
    reached = np.zeros(g.n_poses, bool)
    reached[lat.cells] = True
    rest = valid & ~reached
    out_cells = np.flatnonzero(rest)
    if len(out_cells) == 0:
        return []
    d = np.linalg.norm(g.positions[out_cells // n_o] - grasp.p, axis=1)
    chosen = out_cells[np.argsort(d, kind="stable")][:n]
    pos_nb, ori_nb = g.neighbours
    tilt, _, spin = g.orientation_angles
    P_r = g.positions[lat.cells // n_o]
    t_r, s_r = tilt[lat.cells % n_o], spin[lat.cells % n_o]
    out = []
    seen: dict[int, tuple[set[int], dict[str, int], int]] = {}
    for c in chosen.tolist():
        hit = next((k for k, (cells, _, _) in seen.items() if c in cells), None)
        if hit is None:
            island, _ = search(g, rest, c)
            nb, _ = _expand(island, n_o, pos_nb, ori_nb)
            wall = np.unique(nb[~rest[nb]])  # no reached cell: the search would have joined the island to the set
            probe = wall[np.linspace(0, len(wall) - 1, min(PROBES, len(wall))).astype(int)] if len(wall) else wall
            v = _validate(sys, g.positions[probe // n_o], g.rotations[probe % n_o], np.zeros(sys.actuation.n_inputs))
            kinds: dict[str, int] = {}
            for r, why in zip(v["reason"], v["detail"], strict=True):
                key = _reason_class(str(r), str(why))
                kinds[key] = kinds.get(key, 0) + 1
            seen[c] = (set(island.tolist()), dict(sorted(kinds.items(), key=lambda kv: -kv[1])), len(wall))
            hit = c
        island_cells, kinds, n_wall = seen[hit]
        p, o = g.positions[c // n_o], c % n_o
        # the nearest reached cell, in position (finger lengths) and orientation (a lattice step ~ g.step)
        gap = np.linalg.norm(P_r - p, axis=1) / g.step + np.abs(t_r - tilt[o]) / g.tilt_step + \
            np.abs(s_r - spin[o]) / g.spin_step  # fmt: skip
        j = int(np.argmin(gap))
        pp, RR = np.array([P_r[j], p]), g.rotations[np.array([lat.cells[j] % n_o, o])]
        _, U = _holding_commands(sys, pp, RR)
        start = Grasp(p=pp[0], R=RR[0], u=U[0], nu=np.zeros(0))
        try:
            traj = _continue(sys, start, U[0] + np.linspace(0.0, 1.0, 21)[:, None] * (U[1] - U[0]))
            arrived = traj.steps == 20 and np.abs(traj.p[-1] - p).max() < CHECK_TOL
            direct = {"stop": traj.stop, "steps": traj.steps, "arrived": bool(arrived)}
        except ParameterError as exc:  # its start is a held cell: a failure is a finding, not an error
            direct = {"stop": f"no start ({exc})", "steps": 0, "arrived": False}
        out.append({"cell": int(c), "p": p.tolist(), "tilt": float(np.degrees(tilt[o])),
                    "spin": float(np.degrees(spin[o])), "island": int(hit), "cells": len(island_cells),
                    "wall": kinds, "wall_cells": n_wall, "from_cell": int(lat.cells[j]),
                    "from_gap": float(gap[j]), "direct": direct})  # fmt: skip
    return out


# -- the continuation check ---------------------------------------------------------------------
RETRIES = 3
"""Confirmed neighbours a cell's check starts from, one after the other, before it counts as not
reached."""


def _check(sys, grasp, g: LatticeGrid, cells: np.ndarray, parents: np.ndarray,
           check: int | None, progress=None) -> tuple[int, int, np.ndarray]:  # fmt: skip
    """Continuation paths to the cells, outward from the start in the search's order: each cell
    from a neighbour a path already reached (its parent first, then up to :data:`RETRIES` others),
    by one straight command segment of :data:`CHECK_STEPS` steps between the two cells' commands
    (``u = B q + a / kp``, eq. 12); then once more for the cells whose neighbours were reached
    later. ``check``: the first cells of the search's order to check (default all). Returns
    ``(checked, confirmed, via)``: ``via`` the cell each confirmed cell was reached from
    (:attr:`LatticeReach.via`). ``progress(done, total)``: the cells tried so far of the ``n``
    to check, both sweeps (the second counts again from the first's end)."""
    from .checks import _holding_commands
    from .paths import Grasp, _continue

    n = len(cells) if check is None else min(check, len(cells))
    via = np.full(len(cells), -2, dtype=np.int64)
    if n == 0:
        return 0, 0, via
    sub = cells[:n]
    n_o = g.n_orientations
    P, R = g.positions[sub // n_o], g.rotations[sub % n_o]
    _, U = _holding_commands(sys, P, R)
    row = {int(c): k for k, c in enumerate(sub)}
    nb, par = _expand(sub, n_o, *g.neighbours)
    keep = np.isin(nb, sub)
    neighbours: dict[int, list[int]] = {}
    for a, b in zip(par[keep].tolist(), nb[keep].tolist(), strict=True):
        neighbours.setdefault(row[a], []).append(row[b])
    state: dict[int, Grasp] = {0: grasp}  # the root: the grasp (at its cell, or the nearest held one)
    at_cell = bool(np.abs(grasp.p - P[0]).max() < CHECK_TOL and np.abs(grasp.R - R[0]).max() < CHECK_TOL)
    tried: dict[int, set[int]] = {}
    steps = np.linspace(0.0, 1.0, CHECK_STEPS + 1)[:, None]
    where = {int(c): k for k, c in enumerate(cells)}
    total = done = n - 1  # the second sweep adds the cells the first left unreached
    for sweep in range(2):
        if sweep == 1:
            done, total = n - 1, n - 1 + sum(k not in state for k in range(1, n))
        for k in range(1, n):
            if k in state:
                continue
            done = k if sweep == 0 else done + 1
            if progress is not None:
                progress(done, total)
            first = where.get(int(parents[k]), -1) if sweep == 0 else -1
            others = [j for j in neighbours.get(k, []) if j in state and j != first]
            order = ([first] if first in state else []) + others
            for j in order[: RETRIES + 1]:
                if j in tried.setdefault(k, set()):
                    continue
                tried[k].add(j)
                start = state[j]
                traj = _continue(sys, start, start.u + steps * (U[k] - start.u))
                if traj.steps == CHECK_STEPS and np.abs(traj.p[-1] - P[k]).max() < CHECK_TOL and \
                        np.abs(traj.R[-1] - R[k]).max() < CHECK_TOL:  # fmt: skip
                    state[k] = Grasp(p=traj.p[-1], R=traj.R[-1], u=traj.u[-1], nu=traj.reaction[-1])
                    via[k] = j
                    break
    if progress is not None:
        progress(total, total)
    via[0] = -1
    return n, len(state) - (0 if at_cell else 1), via
