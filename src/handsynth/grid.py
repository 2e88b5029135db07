"""Pose grids of the object (paper §4.1, Table 2, Figures 4 and 5).

A grid is the product of a set of object positions and a set of object orientations.
Poses are numbered position-major: pose ``k`` is position ``k // n_orient`` with
orientation ``k % n_orient``.

Positions (Figure 4b): layers ``z = z_lo, z_lo + step, ..., <= z_hi``; in each layer the
centre point and rings of radius ``step * k`` (``k = 1 ... floor(radius / step)``) with
``round(pi k)`` equally spaced points each (an arc spacing of about ``2 step``), the first
at polar angle 0. The paper grid gives 17 layers of 287 points: 4,879 positions.

Orientations (Figure 4a): ``R = T(theta, phi) Rz(psi)``, where ``T(theta, phi)`` tilts the
object's ``k`` axis by ``theta`` toward the azimuth ``phi``. ``theta = 0`` once, or
``theta = r * max_tilt / n_tilt`` for ``r = 1 ... n_tilt`` with ``6 r`` azimuths
``phi = 2 pi j / (6 r)``; spins ``psi`` evenly from ``-max_spin`` to ``max_spin``. The paper
grid has 61 directions x 5 spins = 305 orientations.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np

from .design import ParameterError

__all__ = ["PoseGrid", "PAPER_GRID", "NAMED_GRIDS", "get_grid", "rotation_tilt", "rotation_ryrx"]

Parameterization = Literal["tilt", "ryrx"]
_EPS = 1e-9
MAX_POSES = 250_000_000
"""Largest grid (poses) accepted: the fast engine keeps one byte a pose, the Figure 5
grids reach 29.8 million."""


def rotation_z(psi: np.ndarray) -> np.ndarray:
    """Rotations about ``z``.

    Parameters
    ----------
    psi : (n,) array

    Returns
    -------
    (n, 3, 3) array
    """
    c, s = np.cos(psi), np.sin(psi)
    out = np.zeros((psi.size, 3, 3))
    out[:, 0, 0], out[:, 0, 1] = c, -s
    out[:, 1, 0], out[:, 1, 1] = s, c
    out[:, 2, 2] = 1.0
    return out


def rotation_tilt(theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Rotation by ``theta`` about the horizontal axis ``(-sin phi, cos phi, 0)``.

    It takes ``e_z`` to ``k = (sin theta cos phi, sin theta sin phi, cos theta)``
    (Rodrigues' formula).

    Parameters
    ----------
    theta, phi : (n,) arrays

    Returns
    -------
    (n, 3, 3) array
    """
    u = np.stack([-np.sin(phi), np.cos(phi), np.zeros_like(phi)], axis=-1)
    c, s = np.cos(theta), np.sin(theta)
    ux = np.zeros((theta.size, 3, 3))
    ux[:, 0, 2], ux[:, 1, 2] = u[:, 1], -u[:, 0]
    ux[:, 2, 0], ux[:, 2, 1] = -u[:, 1], u[:, 0]
    outer = u[:, :, None] * u[:, None, :]
    eye = np.eye(3)[None]
    return c[:, None, None] * eye + s[:, None, None] * ux + (1 - c)[:, None, None] * outer


def rotation_ryrx(theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """The alternative reading ``Ry(theta sin phi) Rx(theta cos phi)``.

    Parameters
    ----------
    theta, phi : (n,) arrays

    Returns
    -------
    (n, 3, 3) array
    """
    a, b = theta * np.sin(phi), theta * np.cos(phi)
    ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    ry = np.zeros((theta.size, 3, 3))
    ry[:, 0, 0], ry[:, 0, 2], ry[:, 1, 1], ry[:, 2, 0], ry[:, 2, 2] = ca, sa, 1.0, -sa, ca
    rx = np.zeros((theta.size, 3, 3))
    rx[:, 0, 0], rx[:, 1, 1], rx[:, 1, 2], rx[:, 2, 1], rx[:, 2, 2] = 1.0, cb, -sb, sb, cb
    return ry @ rx


@dataclass(frozen=True)
class PoseGrid:
    """A discretization of the object's pose space (Table 2).

    Parameters
    ----------
    name : str
        A label for reports.
    step : float
        Spacing of the layers in ``z`` and of the rings in ``x, y``, in (0, 1].
    radius : float
        Largest ring radius in ``x, y``; default 0.65.
    z_lo, z_hi : float
        Range of the layers in ``z``; default 0.2 to 1.0.
    n_tilt : int
        Number of tilt rings of the orientation sphere (``r = 1 ... n_tilt``).
    max_tilt : float
        Largest tilt of the object's ``k`` axis, rad; default ``pi/4``.
    n_spin : int
        Number of spins about ``k`` (odd, symmetric about 0).
    max_spin : float
        Largest spin, rad; default ``pi/6``.
    parameterization : {"tilt", "ryrx"}
        How ``(theta, phi)`` becomes a rotation (see module docs and ``docs/model.md``).
    """

    name: str = "paper"
    step: float = 0.05
    radius: float = 0.65
    z_lo: float = 0.2
    z_hi: float = 1.0
    n_tilt: int = 4
    max_tilt: float = math.pi / 4
    n_spin: int = 5
    max_spin: float = math.pi / 6
    parameterization: Parameterization = "tilt"

    def __post_init__(self) -> None:
        def bad(key: str, value: object, allowed: str) -> ParameterError:
            return ParameterError(f"grid {key} = {value!r} is outside the allowed range {allowed}")

        for key in ("step", "radius", "z_lo", "z_hi", "max_tilt", "max_spin"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, numbers.Real):
                raise ParameterError(f"grid {key} = {v!r} is not a number")
            object.__setattr__(self, key, float(v))  # plain floats: the grid describes itself in JSON
        for key in ("n_tilt", "n_spin"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, numbers.Integral):
                raise ParameterError(f"grid {key} = {v!r} is not a whole number")
            object.__setattr__(self, key, int(v))
        if not (math.isfinite(self.step) and 1e-4 <= self.step <= 1):
            raise bad("step", self.step, "[0.0001, 1]")
        if not (math.isfinite(self.radius) and 0 <= self.radius <= 10):
            raise bad("radius", self.radius, "[0, 10]")
        if not (-10 <= self.z_lo <= self.z_hi <= 10):
            raise bad("z range", (self.z_lo, self.z_hi), "-10 <= z_lo <= z_hi <= 10")
        if not (0 <= self.n_tilt <= 64):
            raise bad("n_tilt", self.n_tilt, "integers 0 ... 64")
        if not (1 <= self.n_spin <= 63 and self.n_spin % 2 == 1):
            raise bad("n_spin", self.n_spin, "odd integers 1 ... 63")
        if not (math.isfinite(self.max_tilt) and 0 <= self.max_tilt <= math.pi):
            raise bad("max_tilt", self.max_tilt, "[0, pi]")
        if not (math.isfinite(self.max_spin) and 0 <= self.max_spin <= math.pi):
            raise bad("max_spin", self.max_spin, "[0, pi]")
        if self.parameterization not in ("tilt", "ryrx"):
            raise bad("parameterization", self.parameterization, "tilt, ryrx")
        if not isinstance(self.name, str):
            raise ParameterError(f"grid name = {self.name!r} is not a string")
        # Refuse a grid too large to hold before any array is made: the counts are closed form.
        n = self.n_poses
        if n > MAX_POSES:
            raise ParameterError(
                f"grid step = {self.step:g} gives {n:,} poses ({self.n_positions:,} positions x "
                f"{self.n_orientations:,} orientations, about {n / 2**30:,.1f} GiB for the pose mask alone); "
                f"at most {MAX_POSES:,}"
            )

    # -- positions ---------------------------------------------------------------------
    @cached_property
    def positions(self) -> np.ndarray:
        """Object centre positions, ``(n_pos, 3)``, layer by layer, centre first."""
        n_z = int(math.floor((self.z_hi - self.z_lo) / self.step + _EPS)) + 1
        zs = self.z_lo + self.step * np.arange(n_z)
        n_ring = int(math.floor(self.radius / self.step + _EPS))
        xy = [np.zeros((1, 2))]
        for k in range(1, n_ring + 1):
            n_pts = round(math.pi * k)
            ang = 2.0 * math.pi * np.arange(n_pts) / n_pts
            xy.append(self.step * k * np.stack([np.cos(ang), np.sin(ang)], axis=-1))
        layer = np.concatenate(xy)
        pos = np.empty((n_z * len(layer), 3))
        pos[:, :2] = np.tile(layer, (n_z, 1))
        pos[:, 2] = np.repeat(zs, len(layer))
        return pos

    # -- orientations ------------------------------------------------------------------
    @cached_property
    def directions(self) -> tuple[np.ndarray, np.ndarray]:
        """Tilt angles and azimuths ``(theta, phi)`` of the object's ``k`` axis, each ``(n_dir,)``."""
        thetas, phis = [0.0], [0.0]
        for r in range(1, self.n_tilt + 1):
            n_phi = 6 * r
            thetas += [r * self.max_tilt / self.n_tilt] * n_phi
            phis += list(2.0 * math.pi * np.arange(n_phi) / n_phi)
        return np.asarray(thetas), np.asarray(phis)

    @cached_property
    def spins(self) -> np.ndarray:
        """Spins ``psi`` about the object's ``k`` axis, ``(n_spin,)``."""
        if self.n_spin == 1:
            return np.zeros(1)
        return np.linspace(-self.max_spin, self.max_spin, self.n_spin)

    @cached_property
    def rotations(self) -> np.ndarray:
        """Object orientations ``R = T(theta, phi) Rz(psi)``, ``(n_orient, 3, 3)``, direction-major."""
        theta, phi = self.directions
        tilt = rotation_tilt if self.parameterization == "tilt" else rotation_ryrx
        T = tilt(theta, phi)
        Rz = rotation_z(self.spins)
        return np.einsum("dij,sjk->dsik", T, Rz).reshape(-1, 3, 3)

    # -- sizes (closed form: no array is built) -----------------------------------------
    @property
    def n_positions(self) -> int:
        n_z = int(math.floor((self.z_hi - self.z_lo) / self.step + _EPS)) + 1
        n_ring = int(math.floor(self.radius / self.step + _EPS))
        if n_ring > 100_000:  # far past MAX_POSES: the sum in closed form is close enough to refuse it
            return n_z * (1 + round(math.pi * n_ring * (n_ring + 1) / 2))
        return n_z * (1 + sum(round(math.pi * k) for k in range(1, n_ring + 1)))

    @property
    def n_orientations(self) -> int:
        return (1 + 3 * self.n_tilt * (self.n_tilt + 1)) * self.n_spin

    @property
    def tilt_step(self) -> float:
        """The spacing of the tilt rings (rad; 0 with no ring)."""
        return self.max_tilt / self.n_tilt if self.n_tilt else 0.0

    @property
    def spin_step(self) -> float:
        """The spacing of the spins (rad; 0 with one spin)."""
        return 2 * self.max_spin / (self.n_spin - 1) if self.n_spin > 1 else 0.0

    @property
    def n_poses(self) -> int:
        return self.n_positions * self.n_orientations

    def poses(self, start: int, stop: int) -> tuple[np.ndarray, np.ndarray]:
        """Object poses ``start <= k < stop``.

        Returns
        -------
        p : (n, 3) array
            Object centre, palm frame.
        R : (n, 3, 3) array
            Object orientation, palm frame.
        """
        k = np.arange(start, stop)
        n_o = self.n_orientations
        return self.positions[k // n_o], self.rotations[k % n_o]

    def describe(self) -> dict[str, object]:
        """Plain-data description, for JSON output and result stores."""
        return {
            "name": self.name,
            "step": self.step,
            "radius": self.radius,
            "z_lo": self.z_lo,
            "z_hi": self.z_hi,
            "n_tilt": self.n_tilt,
            "max_tilt": self.max_tilt,
            "n_spin": self.n_spin,
            "max_spin": self.max_spin,
            "parameterization": self.parameterization,
            "positions": self.n_positions,
            "orientations": self.n_orientations,
            "poses": self.n_poses,
        }


PAPER_GRID = PoseGrid()
"""The grid of the paper's results: 4,879 positions x 305 orientations (Table 2)."""

NAMED_GRIDS: dict[str, PoseGrid] = {
    "paper": PAPER_GRID,
    # Figure 5's discretizations: position step 0.07 / 0.05 / 0.03 and 111 / 305 / 1,519
    # orientations (37 directions x 3 spins, 61 x 5, 217 x 7).
    "fig5-1": PoseGrid("fig5-1", step=0.07, n_tilt=3, n_spin=3),
    "fig5-2": PoseGrid("fig5-2", step=0.07),
    "fig5-3": PoseGrid("fig5-3", step=0.05, n_tilt=3, n_spin=3),
    "fig5-4": PoseGrid("fig5-4", step=0.03),
    "fig5-5": PoseGrid("fig5-5", step=0.05, n_tilt=8, n_spin=7),
    "fig5-6": PoseGrid("fig5-6", step=0.03, n_tilt=8, n_spin=7),
    # Coarse grids for tests and quick looks.
    "coarse": PoseGrid("coarse", step=0.1, n_tilt=2, n_spin=3),
    "tiny": PoseGrid("tiny", step=0.2, n_tilt=1, n_spin=3),
    "paper-ryrx": PoseGrid("paper-ryrx", parameterization="ryrx"),
}


def get_grid(name: str) -> PoseGrid:
    """Return a named grid (``paper``, ``fig5-1`` ... ``fig5-6``, ``coarse``, ``tiny``, ``paper-ryrx``)."""
    try:
        return NAMED_GRIDS[name]
    except KeyError:
        allowed = ", ".join(NAMED_GRIDS)
        raise ParameterError(f"grid = {name!r} is not a named grid; allowed: {allowed}") from None
