"""The object as a shape (issue 40): spheres, ellipsoids, cylinders, capsules, boxes and convex
meshes, each able to say, at a point of its surface, where it is, which way it faces and how it
bends (docs/model.md "Objects", O1-O6).

Every shape is convex and given in the **object frame** (origin at its centre, the ``p`` of a
pose; lengths in finger lengths). The rest of the package asks a shape four things:

- :meth:`Shape.closest` (O1): the surface point nearest a point, and the outward unit normal there;
- :meth:`Shape.ray` (O2): where a ray from a point inside meets the surface (a contact "by
  direction": the polar angle of today's contacts, plus a height);
- :meth:`Shape.shape_operator` (O3): the surface's curvature tensor ``S = dn/dx`` at a surface
  point, ``(3, 3)``, symmetric, zero along the normal; its eigenvalues on the tangent plane are
  the principal curvatures (:meth:`Shape.curvatures`). A sphere of radius ``rho`` has
  ``S = (I - n n^T) / rho``; a flat face ``S = 0``; a rounded edge of radius ``e`` one
  curvature ``1/e``;
- :meth:`Shape.sharp` (O4): where the surface has no normal (an unrounded edge or vertex, a
  cylinder's sharp rim), a phrase naming the place, else None.

Rounded shapes are Minkowski sums (O5): the **core** (the shape shrunk by its rounding ``e``) plus
a ball of radius ``e``, so that the rounded shape keeps the sides it is given. The surface point
nearest ``x`` outside the core is ``y + e (x - y) / |x - y|`` with ``y`` the core's point nearest
``x``, its normal ``(x - y) / |x - y|``, and its curvature the core's region's: a face 0, an edge
``1/e`` across it, a vertex ``1/e`` both ways. A capsule is a cylinder rounded by its radius.

The **sphere** (:class:`Sphere`) is the paper's object: a hand whose object is a sphere computes
its normals exactly as before (``c / |c|``), so its numbers are today's to the bit (test).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from ..design import ParameterError

__all__ = ["Shape", "Sphere", "Ellipsoid", "Cylinder", "Capsule", "Box", "ConvexMesh", "SHAPES", "ON_SURFACE",
           "NORMAL_AGREE", "shape_from_table", "shape_from_spec", "OBJECT_PRESETS", "RollingContacts", "BallContacts",
           "ShapeContacts", "rolling_contacts"]  # fmt: skip

ON_SURFACE = 1e-6
"""A contact lies on the surface when it is within this distance of it (finger lengths): a hand
file's contacts written to 6 decimals are on it, and are then moved onto it exactly."""
NORMAL_AGREE = 1e-6
"""Given normals agree with the shape's when within this angle (rad)."""
_EDGE = 1e-9
"""A core point within this of a second face (relative to the shape's size) is on an edge."""
MESH_TWIN_FACES = 48
"""The most faces of a mesh with a compiled twin: its core's nearest point looks at every pair of
faces (``engines.object_kernels``); a larger hull is asked here, through trimesh."""
_NEAR = 1e-9
"""A point within this of the core (relative to the shape's size) is on it: its normal is the
face's, not the direction from the core, which rounding makes arbitrary there (a sharp shape's
contact a hair outside its face, as a rolling step leaves it)."""


def _vec(name: str, value: Any, n: int = 3) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {value!r:.60} is not {n} numbers") from None
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise ParameterError(f"{name} = {value!r:.60} is not {n} finite numbers")
    return v


def _length(name: str, value: Any, lo: float = 0.0, hi: float = 100.0, closed: bool = False) -> float:
    ok = not isinstance(value, bool) and isinstance(value, int | float | np.floating) and math.isfinite(value)
    if not ok or not ((lo <= value if closed else lo < value) and value <= hi):
        rng = f"[{lo:g}, {hi:g}]" if closed else f"({lo:g}, {hi:g}]"
        raise ParameterError(f"{name} = {value!r} is outside the allowed range {rng} (finger lengths)")
    return float(value)


def _tangent_curvature(S: np.ndarray, n: np.ndarray) -> tuple[float, float]:
    """The principal curvatures (largest first) of the symmetric shape operator ``S`` on the plane
    normal to ``n``."""
    a = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    T = np.stack([a, b], axis=1)
    k = np.linalg.eigvalsh(T.T @ S @ T)
    return float(k[1]), float(k[0])


@dataclass(frozen=True)
class Shape:
    """A convex object in its own frame (module docstring). Subclasses give ``closest`` (O1),
    ``shape_operator`` (O3), ``sharp`` (O4) and ``extent``; ``ray`` (O2) is bisection on the
    signed distance unless a shape has it in closed form."""

    kind: ClassVar[str] = "shape"

    # -- what every shape answers ------------------------------------------------------------
    def closest(self, x: Any) -> tuple[np.ndarray, np.ndarray]:
        """(O1) The surface point nearest ``x`` (3,) and the outward unit normal there."""
        raise NotImplementedError

    def shape_operator(self, point: Any) -> np.ndarray:
        """(O3) The curvature tensor ``dn/dx`` at a surface point, ``(3, 3)``."""
        raise NotImplementedError

    def sharp(self, point: Any) -> str | None:
        """(O4) A phrase naming the unrounded edge or vertex at ``point``, or None (a normal exists)."""
        return None

    def shape_operator_at(self, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
        """(O3) at a surface point whose normal is known (the rolling model's hot path): a shape
        may skip finding the point again; by default :meth:`shape_operator`."""
        return self.shape_operator(point)

    def kernel_shape(self) -> tuple[int, np.ndarray] | None:
        """``(kind, par)`` of this shape's compiled twin (:mod:`handsynth.engines.object_kernels`),
        or None where it has none (a mesh: the rolling model then asks the methods here)."""
        return None

    def on_rounding(self, point: Any) -> bool:
        """``point`` lies on a rounded edge, rim or vertex (O5), not on a face or a smooth side:
        where a sharp-edged geom of the same sides (MuJoCo's box, cylinder) differs from this shape."""
        return False

    def mjcf_geom(self, shrink: float, L: float) -> dict[str, str]:
        """MuJoCo geom attributes of this shape shrunk by ``shrink`` (its inner offset surface: the
        point contacts' tip spheres of that radius then touch it at the model's contacts), in
        metres (``L`` per finger length). Rounded edges are not in MuJoCo's box and cylinder: the
        geom is the sharp one of the same sides, right where the contacts are off the rounding
        (:meth:`on_rounding`; :func:`handsynth.interop.to_mjcf` checks)."""
        raise NotImplementedError

    @property
    def extent(self) -> float:
        """The largest distance of the surface from the centre (finger lengths)."""
        raise NotImplementedError

    def describe(self) -> str:
        """One phrase: the shape and its sizes (finger lengths)."""
        raise NotImplementedError

    def to_table(self) -> dict[str, Any]:
        """The hand file's ``[object]`` keys of this shape (:func:`shape_from_table` reads them back)."""
        raise NotImplementedError

    # -- built on those --------------------------------------------------------------------
    def signed_distance(self, x: Any) -> float:
        """Distance of ``x`` from the surface, negative inside."""
        x = np.asarray(x, dtype=float)
        y, n = self.closest(x)
        return float(np.dot(x - y, n))

    def normal(self, point: Any) -> np.ndarray:
        """The outward unit normal at (the surface point nearest) ``point``."""
        return self.closest(point)[1]

    def curvatures(self, point: Any) -> tuple[float, float]:
        """The principal curvatures at a surface point, largest first (1/finger lengths)."""
        p = np.asarray(point, dtype=float)
        return _tangent_curvature(self.shape_operator(p), self.normal(p))

    def surface_mesh(self, n: int = 16) -> tuple[np.ndarray, np.ndarray]:
        """A triangle mesh of the surface for figures: ``(vertices (v, 3), triangles (t, 3))``,
        the points where rays from the centre (O2) along a UV sphere's ``n`` rings and ``2 n``
        meridians meet it (a convex shape is star-shaped about its centre). Cached per shape."""
        key = ("_surface_mesh", n)
        got = self.__dict__.get("_meshes", {}).get(key)
        if got is not None:
            return got
        th = np.linspace(0.0, math.pi, n + 1)
        ph = np.linspace(0.0, 2 * math.pi, 2 * n, endpoint=False)
        T, P = np.meshgrid(th, ph, indexing="ij")
        d = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], axis=-1).reshape(-1, 3)
        verts = np.array([self.ray(x) for x in d])
        tri = []
        m = 2 * n
        for a in range(n):
            for b in range(m):
                i, j = a * m + b, a * m + (b + 1) % m
                tri += [(i, j, i + m), (j, j + m, i + m)]
        out = (verts, np.array(tri, dtype=np.int64))
        meshes = dict(self.__dict__.get("_meshes", {}))
        meshes[key] = out
        object.__setattr__(self, "_meshes", meshes)
        return out

    def ray(self, direction: Any, origin: Any = (0.0, 0.0, 0.0)) -> np.ndarray:
        """(O2) Where the ray ``origin + t direction`` (``t > 0``) from a point inside meets the
        surface. ParameterError if ``origin`` is not inside."""
        o, d = _vec("origin", origin), _vec("direction", direction)
        if not np.linalg.norm(d) > 0:
            raise ParameterError("direction has zero length")
        d = d / np.linalg.norm(d)
        if self.signed_distance(o) >= 0:
            raise ParameterError(f"the point {tuple(np.round(o, 6))} is not inside the {self.kind} (a contact's "
                                 f"height must lie within the object)")  # fmt: skip
        lo, hi = 0.0, 2.0 * self.extent + float(np.linalg.norm(o))
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if self.signed_distance(o + mid * d) < 0:
                lo = mid
            else:
                hi = mid
            if hi - lo < 1e-15 * hi:
                break
        return self.closest(o + 0.5 * (lo + hi) * d)[0]


@dataclass(frozen=True)
class Sphere(Shape):
    """The paper's ball, of ``radius`` (finger lengths)."""

    radius: float = 0.25
    kind: ClassVar[str] = "sphere"

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _length("radius", self.radius))

    def closest(self, x: Any) -> tuple[np.ndarray, np.ndarray]:
        x = np.asarray(x, dtype=float)
        r = float(np.linalg.norm(x))
        n = x / r if r > 0 else np.array([0.0, 0.0, 1.0])
        return self.radius * n, n

    def shape_operator(self, point: Any) -> np.ndarray:
        n = self.normal(point)
        return (np.eye(3) - np.outer(n, n)) / self.radius

    def ray(self, direction: Any, origin: Any = (0.0, 0.0, 0.0)) -> np.ndarray:
        o, d = _vec("origin", origin), _vec("direction", direction)
        if not np.any(o):  # from the centre: the point in closed form
            return self.radius * d / np.linalg.norm(d)
        return super().ray(d, o)

    def mjcf_geom(self, shrink: float, L: float) -> dict[str, str]:
        return {"type": "sphere", "size": f"{(self.radius - shrink) * L:.9g}"}

    @property
    def extent(self) -> float:
        return self.radius

    def describe(self) -> str:
        return f"a sphere of diameter {2 * self.radius:.4g}"

    def to_table(self) -> dict[str, Any]:
        return {"shape": "sphere", "diameter": 2 * self.radius}


@dataclass(frozen=True)
class Ellipsoid(Shape):
    """An ellipsoid of semi-axes ``(a, b, c)`` along the object frame's x, y, z.

    The surface ``f(x) = sum (x_k / a_k)^2 - 1 = 0``; its normal ``grad f / |grad f|`` with
    ``grad f = 2 x / a^2``; its curvature tensor ``P (2 diag(1/a^2)) P / |grad f|`` with
    ``P = I - n n^T`` (O3); the nearest point of ``x`` is ``x_k a_k^2 / (a_k^2 + t)`` with ``t``
    the root of ``sum (x_k a_k / (a_k^2 + t))^2 = 1`` (Newton, from the side of ``x``).
    """

    semi_axes: tuple[float, float, float] = (0.25, 0.25, 0.25)
    kind: ClassVar[str] = "ellipsoid"

    def __post_init__(self) -> None:
        v = _vec("semi_axes", self.semi_axes)
        object.__setattr__(self, "semi_axes", tuple(_length(f"semi_axes[{i}]", float(x)) for i, x in enumerate(v)))

    @property
    def _a2(self) -> np.ndarray:
        return np.asarray(self.semi_axes) ** 2

    def closest(self, x: Any) -> tuple[np.ndarray, np.ndarray]:
        # in floats, not 3-vectors of NumPy: the rolling model asks this some 30 times a step
        x0, x1, x2 = (float(v) for v in np.asarray(x, dtype=float).reshape(3))
        a, b, c = (v * v for v in self.semi_axes)
        if abs(x0 * x0 / a + x1 * x1 / b + x2 * x2 / c - 1.0) < 1e-15:  # already on the surface
            y0, y1, y2 = x0, x1, x2
        else:
            # g(t) = sum (x_k a_k / (a_k^2 + t))^2 - 1, decreasing for t > -min a^2: Newton from a bracket
            lo = -min(a, b, c) * (1 - 1e-15)
            hi = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2) * math.sqrt(max(a, b, c)) + 1.0
            p0, p1, p2 = a * x0 * x0, b * x1 * x1, c * x2 * x2
            t = 0.0
            for _ in range(200):
                ia, ib, ic = 1.0 / (a + t), 1.0 / (b + t), 1.0 / (c + t)
                g = p0 * ia * ia + p1 * ib * ib + p2 * ic * ic - 1.0
                if g > 0:
                    lo = t
                else:
                    hi = t
                dg = -2.0 * (p0 * ia**3 + p1 * ib**3 + p2 * ic**3)
                t_new = t - g / dg if dg != 0 else 0.5 * (lo + hi)
                if not lo < t_new < hi:
                    t_new = 0.5 * (lo + hi)
                if abs(t_new - t) <= 1e-16 * max(1.0, abs(t)):
                    t = t_new
                    break
                t = t_new
            y0, y1, y2 = x0 * a / (a + t), x1 * b / (b + t), x2 * c / (c + t)
            k = 1.0 / math.sqrt(y0 * y0 / a + y1 * y1 / b + y2 * y2 / c)  # onto the surface to rounding
            y0, y1, y2 = y0 * k, y1 * k, y2 * k
        g0, g1, g2 = y0 / a, y1 / b, y2 / c
        m = math.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
        return np.array([y0, y1, y2]), np.array([g0 / m, g1 / m, g2 / m])

    def shape_operator(self, point: Any) -> np.ndarray:
        y, n = self.closest(point)
        return self.shape_operator_at(y, n)

    def shape_operator_at(self, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
        y, n = [float(v) for v in point], [float(v) for v in normal]
        d = [2.0 / (a * a) for a in self.semi_axes]
        dn = [di * ni for di, ni in zip(d, n, strict=True)]
        ndn = n[0] * dn[0] + n[1] * dn[1] + n[2] * dn[2]
        g = math.sqrt(sum((di * yi) ** 2 for di, yi in zip(d, y, strict=True)))
        return np.array([[((d[i] if i == j else 0.0) - n[i] * dn[j] - dn[i] * n[j] + ndn * n[i] * n[j]) / g
                          for j in range(3)] for i in range(3)])  # P D P / |grad f|  # fmt: skip

    def kernel_shape(self) -> tuple[int, np.ndarray] | None:
        return 1, np.array(self.semi_axes, dtype=float)

    def ray(self, direction: Any, origin: Any = (0.0, 0.0, 0.0)) -> np.ndarray:
        o, d = _vec("origin", origin), _vec("direction", direction)
        a2 = self._a2
        A, B, C = float(np.sum(d * d / a2)), float(np.sum(2 * o * d / a2)), float(np.sum(o * o / a2)) - 1.0
        if C >= 0:
            raise ParameterError(f"the point {tuple(np.round(o, 6))} is not inside the ellipsoid")
        t = (-B + math.sqrt(B * B - 4 * A * C)) / (2 * A)
        return self.closest(o + t * d)[0]

    def mjcf_geom(self, shrink: float, L: float) -> dict[str, str]:
        # the inner offset of an ellipsoid is not one: semi-axes less the shrink, off by O(shrink^2 curvature)
        return {"type": "ellipsoid", "size": " ".join(f"{(a - shrink) * L:.9g}" for a in self.semi_axes)}

    @property
    def extent(self) -> float:
        return max(self.semi_axes)

    def describe(self) -> str:
        return "an ellipsoid of semi-axes " + " x ".join(f"{a:.4g}" for a in self.semi_axes)

    def to_table(self) -> dict[str, Any]:
        return {"shape": "ellipsoid", "semi_axes": list(self.semi_axes)}


@dataclass(frozen=True)
class Cylinder(Shape):
    """A cylinder of ``radius`` and ``length`` along the object frame's z, its rims rounded by
    ``rounding`` (``e``, in ``[0, min(radius, length / 2)]``; 0: sharp rims, which no contact may
    sit on). Its core (O5) is the cylinder of radius ``radius - e`` and half-length
    ``length / 2 - e``; on the side the curvature is ``1/radius`` around, on a rim ``1/e``
    across and ``n_r / rho`` around (``rho`` the point's distance from the axis, ``n_r`` the
    normal's radial part), on a cap 0."""

    radius: float = 0.25
    length: float = 0.5
    rounding: float = 0.0
    kind: ClassVar[str] = "cylinder"

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _length("radius", self.radius))
        object.__setattr__(self, "length", _length("length", self.length))
        half = min(self.radius, self.length / 2)
        object.__setattr__(self, "rounding", _length("rounding", self.rounding, 0.0, half, closed=True))

    @property
    def _core(self) -> tuple[float, float]:
        return self.radius - self.rounding, self.length / 2 - self.rounding

    def _core_closest(self, x: np.ndarray) -> tuple[np.ndarray, bool, bool]:
        """The core's point nearest ``x``, and whether the radius and the height were clipped."""
        y, r_clip, z_clip = self._core_floats(float(x[0]), float(x[1]), float(x[2]))
        return np.array(y), r_clip, z_clip

    def _core_floats(self, x0: float, x1: float, x2: float) -> tuple[tuple[float, float, float], bool, bool]:
        rc, hc = self._core
        rho = math.hypot(x0, x1)
        u0, u1 = (x0 / rho, x1 / rho) if rho > 0 else (1.0, 0.0)
        r_clip, z_clip = rho > rc, abs(x2) > hc
        r = min(rho, rc)
        return (r * u0, r * u1, min(max(x2, -hc), hc)), r_clip, z_clip

    def closest(self, x: Any) -> tuple[np.ndarray, np.ndarray]:
        # in floats, not 3-vectors of NumPy: the rolling model asks this some 30 times a step
        x0, x1, x2 = (float(v) for v in np.asarray(x, dtype=float).reshape(3))
        (y0, y1, y2), r_clip, z_clip = self._core_floats(x0, x1, x2)
        e = self.rounding
        d0, d1, d2 = x0 - y0, x1 - y1, x2 - y2
        dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        if dist > _NEAR * self.extent and (r_clip or z_clip):  # off the core: y + e n (O5)
            n0, n1, n2 = d0 / dist, d1 / dist, d2 / dist
            return np.array([y0 + e * n0, y1 + e * n1, y2 + e * n2]), np.array([n0, n1, n2])
        # inside the core (or on it, with e = 0): the nearest of the side and the caps
        rc, hc = self._core
        rho = math.hypot(x0, x1)
        u0, u1 = (x0 / rho, x1 / rho) if rho > 0 else (1.0, 0.0)
        if rc - rho <= hc - abs(x2):
            return np.array([self.radius * u0, self.radius * u1, x2]), np.array([u0, u1, 0.0])
        sz = 1.0 if x2 >= 0 else -1.0
        return np.array([x0, x1, sz * self.length / 2]), np.array([0.0, 0.0, sz])

    def shape_operator(self, point: Any) -> np.ndarray:
        p, n = self.closest(point)
        return self.shape_operator_at(p, n)

    def shape_operator_at(self, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
        p, n = np.asarray(point, dtype=float), np.asarray(normal, dtype=float)
        _, r_clip, z_clip = self._core_floats(*(float(v) for v in p + 1e-12 * n))
        rho = math.hypot(p[0], p[1])
        if z_clip and not r_clip and self._core[0] > 0:
            return np.zeros((3, 3))  # a cap
        if not z_clip:  # the side: 1/radius around
            a0, a1 = (-float(p[1]) / rho, float(p[0]) / rho) if rho > 0 else (0.0, 1.0)
            k = 1.0 / self.radius
            return np.array([[a0 * a0 * k, a0 * a1 * k, 0.0], [a1 * a0 * k, a1 * a1 * k, 0.0], [0.0, 0.0, 0.0]])
        P = np.eye(3) - np.outer(n, n)
        if rho <= 1e-12 * self.radius:  # a capsule's pole: a sphere of radius e
            return P / self.rounding
        around = np.array([-p[1], p[0], 0.0]) / rho
        # a rim (torus): 1/e across, n_r / rho around
        across = np.cross(n, around)
        n_r = float(np.dot(n, [p[0], p[1], 0.0])) / rho if rho > 0 else 1.0
        S = np.outer(across, across) / self.rounding + np.outer(around, around) * n_r / rho
        return P @ S @ P

    def kernel_shape(self) -> tuple[int, np.ndarray] | None:
        return 2, np.array([self.radius, self.length, self.rounding], dtype=float)

    def sharp(self, point: Any) -> str | None:
        if self.rounding > 0:
            return None
        p = np.asarray(point, dtype=float)
        rho = math.hypot(p[0], p[1])
        tol = _EDGE * max(self.radius, self.length)
        if abs(rho - self.radius) <= max(tol, 1e-12) and abs(abs(p[2]) - self.length / 2) <= max(tol, 1e-12):
            return "the cylinder's sharp rim (give it a rounding e > 0)"
        return None

    def on_rounding(self, point: Any) -> bool:
        if self.rounding == 0:
            return False
        p = np.asarray(point, dtype=float)
        _, r_clip, z_clip = self._core_closest(p + 1e-12 * self.normal(p))
        return bool(r_clip and z_clip)

    def mjcf_geom(self, shrink: float, L: float) -> dict[str, str]:
        if self.rounding == self.radius:  # a capsule: MuJoCo's own
            half = self.length / 2 - self.radius
            return {"type": "capsule", "size": f"{(self.radius - shrink) * L:.9g} {half * L:.9g}"}
        return {"type": "cylinder", "size": f"{(self.radius - shrink) * L:.9g} {(self.length / 2 - shrink) * L:.9g}"}

    @property
    def extent(self) -> float:
        return math.hypot(self.radius, self.length / 2)

    def describe(self) -> str:
        rim = f", rims rounded by {self.rounding:.4g}" if self.rounding else ""
        return f"a cylinder of radius {self.radius:.4g} and length {self.length:.4g}{rim}"

    def to_table(self) -> dict[str, Any]:
        return {"shape": "cylinder", "radius": self.radius, "length": self.length, "rounding": self.rounding}


def Capsule(radius: float = 0.25, length: float = 1.0) -> Cylinder:  # noqa: N802 (a shape's name)
    """A capsule of ``radius`` and end-to-end ``length`` (``>= 2 radius``) along z: the cylinder
    rounded by its radius (O5), whose core is a segment."""
    _length("radius", radius)
    if not (isinstance(length, int | float) and math.isfinite(length) and 2 * radius <= length <= 100):
        raise ParameterError(f"length = {length!r} is outside the allowed range [2 radius = {2 * radius:g}, 100] "
                             "(finger lengths: a capsule's end-to-end length)")  # fmt: skip
    return Cylinder(radius=radius, length=length, rounding=radius)


@dataclass(frozen=True)
class Box(Shape):
    """A box of ``sides`` (x, y, z) centred on the origin, its edges rounded by ``rounding``
    (``e``, in ``[0, min(sides) / 2]``; 0: sharp edges and vertices, which no contact may sit on).
    Its core (O5) is the box of half-sides ``sides / 2 - e``."""

    sides: tuple[float, float, float] = (0.5, 0.5, 0.5)
    rounding: float = 0.0
    kind: ClassVar[str] = "box"

    def __post_init__(self) -> None:
        v = _vec("sides", self.sides)
        object.__setattr__(self, "sides", tuple(_length(f"sides[{i}]", float(s)) for i, s in enumerate(v)))
        half = min(self.sides) / 2
        if not (isinstance(self.rounding, int | float) and math.isfinite(self.rounding)
                and 0 <= self.rounding <= half):  # fmt: skip
            raise ParameterError(f"rounding = {self.rounding!r} is outside the allowed range [0, {half:g}] (finger "
                                 "lengths: at most half the box's smallest side)")  # fmt: skip
        object.__setattr__(self, "rounding", float(self.rounding))

    @property
    def _half(self) -> np.ndarray:
        return np.asarray(self.sides) / 2

    def closest(self, x: Any) -> tuple[np.ndarray, np.ndarray]:
        # in floats, not 3-vectors of NumPy: the rolling model asks this some 30 times a step
        xs = [float(v) for v in np.asarray(x, dtype=float).reshape(3)]
        e = self.rounding
        half = [s / 2 for s in self.sides]
        y = [min(max(v, -(h - e)), h - e) for v, h in zip(xs, half, strict=True)]
        d = [v - w for v, w in zip(xs, y, strict=True)]
        dist = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        if dist > _NEAR * self.extent:  # off the core: y + e n (O5)
            n = [v / dist for v in d]
            return np.array([w + e * m for w, m in zip(y, n, strict=True)]), np.array(n)
        # inside the core: the nearest face
        gaps = [h - abs(v) for v, h in zip(xs, half, strict=True)]
        k = gaps.index(min(gaps))
        n = [0.0, 0.0, 0.0]
        n[k] = 1.0 if xs[k] >= 0 else -1.0
        xs[k] = n[k] * half[k]
        return np.array(xs), np.array(n)

    def shape_operator(self, point: Any) -> np.ndarray:
        p, n = self.closest(point)
        return self.shape_operator_at(p, n)

    def shape_operator_at(self, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
        p, n = np.asarray(point, dtype=float), np.asarray(normal, dtype=float)
        if self.rounding == 0:
            return np.zeros((3, 3))
        hc = self._half - self.rounding
        q = p - self.rounding * n  # the core point
        free = np.abs(q) < hc * (1 - _EDGE)  # the axes along which the core point is inside
        if free.sum() == 2:
            return np.zeros((3, 3))  # a face
        P = np.eye(3) - np.outer(n, n)
        D = np.diag((~free).astype(float))  # the clipped axes bend at 1/e
        return P @ D @ P / self.rounding

    def kernel_shape(self) -> tuple[int, np.ndarray] | None:
        return 3, np.array([*self._half, self.rounding], dtype=float)

    def sharp(self, point: Any) -> str | None:
        if self.rounding > 0:
            return None
        p = np.abs(np.asarray(point, dtype=float))
        at = np.abs(p - self._half) <= _EDGE * max(self.sides) + 1e-12
        if at.sum() >= 2:
            return f"an unrounded {'vertex' if at.sum() == 3 else 'edge'} of the box (give it a rounding e > 0)"
        return None

    def on_rounding(self, point: Any) -> bool:
        if self.rounding == 0:
            return False
        p = np.asarray(point, dtype=float)
        q = p - self.rounding * self.normal(p)
        return int(np.sum(np.abs(q) >= (self._half - self.rounding) * (1 - _EDGE))) >= 2

    def mjcf_geom(self, shrink: float, L: float) -> dict[str, str]:
        return {"type": "box", "size": " ".join(f"{(h - shrink) * L:.9g}" for h in self._half)}

    @property
    def extent(self) -> float:
        return float(np.linalg.norm(self._half))

    def describe(self) -> str:
        edges = f", edges rounded by {self.rounding:.4g}" if self.rounding else ""
        return "a box of sides " + " x ".join(f"{s:.4g}" for s in self.sides) + edges

    def to_table(self) -> dict[str, Any]:
        return {"shape": "box", "sides": list(self.sides), "rounding": self.rounding}


@dataclass(frozen=True)
class ConvexMesh(Shape):
    """The convex hull of a mesh's vertices (object frame, finger lengths), its edges rounded by
    ``rounding`` (O5: the hull eroded by ``e`` plus a ball of ``e``, so that the faces stay where
    they are). Read one with :meth:`from_file` (trimesh), which says when the file is not convex.

    The hull's faces are half-spaces ``n_f . x <= b_f`` (SciPy's Qhull); the eroded core is
    ``n_f . x <= b_f - e``, its vertices by SciPy's half-space intersection; the nearest core
    point of ``x`` is trimesh's closest point on the core's triangles.
    """

    vertices: tuple[tuple[float, float, float], ...] = field(default=())
    rounding: float = 0.0
    source: str = ""
    kind: ClassVar[str] = "mesh"

    def __post_init__(self) -> None:
        from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

        v = np.asarray(self.vertices, dtype=float)
        if v.ndim != 2 or v.shape[1] != 3 or len(v) < 4 or not np.all(np.isfinite(v)):
            raise ParameterError(f"mesh {self.source or ''}: {len(v) if v.ndim == 2 else 0} vertices; a solid needs at "
                                 "least 4 finite points (x, y, z) not in one plane")  # fmt: skip
        try:
            hull = ConvexHull(v)
        except QhullError:
            raise ParameterError(f"mesh {self.source or ''}: degenerate, its points lie in a plane or on a line "
                                 "(a hull of zero volume)") from None  # fmt: skip
        if not hull.volume > 1e-12 * max(1.0, float(np.ptp(v, axis=0).max())) ** 3:
            raise ParameterError(f"mesh {self.source or ''}: degenerate, its hull has zero volume")
        pts = v[hull.vertices]
        object.__setattr__(self, "vertices", tuple(map(tuple, pts)))
        centre = pts.mean(axis=0)
        eq = hull.equations  # n . x + c <= 0, n unit
        # merge coplanar triangles into faces: equal planes to 1e-10 (sorted, then each row kept
        # unless it is within 1e-10 of a kept one; a hull of thousands of triangles in one pass)
        keys = np.round(eq / 1e-10).astype(np.int64)
        _, first = np.unique(keys, axis=0, return_index=True)
        kept: list[np.ndarray] = []
        for row in eq[np.sort(first)]:
            if not kept or not np.any(np.all(np.abs(np.array(kept) - row) <= 1e-10, axis=1)):
                kept.append(row)
        A = np.array(kept)
        object.__setattr__(self, "_normals", A[:, :3])
        object.__setattr__(self, "_offsets", -A[:, 3])
        inradius = float(np.min(-(A[:, :3] @ centre + A[:, 3])))
        if not (isinstance(self.rounding, int | float) and math.isfinite(self.rounding)
                and 0 <= self.rounding < inradius):  # fmt: skip
            raise ParameterError(f"rounding = {self.rounding!r} is outside the allowed range [0, {inradius:.4g}) "
                                 "(finger lengths: less than the hull's inner radius about its centre)")  # fmt: skip
        e = float(self.rounding)
        object.__setattr__(self, "rounding", e)
        if e > 0:
            hs = np.hstack([A[:, :3], (A[:, 3] + e)[:, None]])
            core = HalfspaceIntersection(hs, centre).intersections
        else:
            core = pts
        object.__setattr__(self, "_core_vertices", core)
        object.__setattr__(self, "_extent", float(np.linalg.norm(pts, axis=1).max()))

    @classmethod
    def from_file(cls, path: str, rounding: float = 0.0, scale: float = 1.0) -> tuple[ConvexMesh, str]:
        """Read an STL, OBJ or PLY file with trimesh, times ``scale`` (finger lengths per file
        unit); returns the shape and a note (empty, or that the file is not convex and its hull
        is used, with both volumes)."""
        from .._extras import require

        require("a mesh object", "objects", "trimesh")
        import trimesh

        try:
            mesh = trimesh.load(path, force="mesh")
        except Exception as exc:  # trimesh raises many kinds for a bad file
            why = str(exc).splitlines()[0][:160] if str(exc) else type(exc).__name__
            raise ParameterError(f"mesh {path!r} cannot be read: {why}") from None
        if not hasattr(mesh, "vertices") or len(mesh.vertices) == 0:
            raise ParameterError(f"mesh {path!r} has no vertices (an empty or unreadable mesh)")
        shape = cls(vertices=tuple(map(tuple, np.asarray(mesh.vertices, float) * scale)), rounding=rounding,
                    source=str(path))  # fmt: skip
        note = ""
        if not mesh.is_convex:
            vol = abs(float(mesh.volume)) * scale**3 if mesh.is_watertight else float("nan")
            note = (f"the mesh {path!r} is not convex: its convex hull is used (volume {shape.volume:.4g} against the "
                    f"mesh's {vol:.4g})")  # fmt: skip
        return shape, note

    @property
    def volume(self) -> float:
        from scipy.spatial import ConvexHull

        return float(ConvexHull(np.asarray(self.vertices)).volume)

    def _core_closest(self, x: np.ndarray) -> np.ndarray:
        """The core polytope's point nearest ``x``: the projection onto the face plane ``x`` is
        farthest outside of, where that lands inside every other face (a point off a face's
        interior, as a rolling contact is); else trimesh's closest point on the hull's triangles."""
        N, b = self._normals, self._offsets - self.rounding  # type: ignore[attr-defined]
        out = N @ x - b
        k = int(np.argmax(out))
        if out[k] > 0:
            y = x - out[k] * N[k]
            if np.all(N @ y - b <= 1e-12 * max(1.0, self._extent)):  # type: ignore[attr-defined]
                return y
        from .._extras import require

        require("a mesh object", "objects", "trimesh")
        import trimesh

        core = self.__dict__.get("_core_mesh")
        if core is None:
            core = trimesh.Trimesh(vertices=self._core_vertices).convex_hull  # type: ignore[attr-defined]
            object.__setattr__(self, "_core_mesh", core)
        points, _, _ = trimesh.proximity.closest_point(core, np.asarray(x, float)[None])
        return np.asarray(points[0], dtype=float)

    def closest(self, x: Any) -> tuple[np.ndarray, np.ndarray]:
        x = np.asarray(x, dtype=float)
        N, b = self._normals, self._offsets  # type: ignore[attr-defined]
        e = self.rounding
        inside = N @ x - (b - e)
        if np.all(inside <= 0):  # inside the core: the nearest face
            k = int(np.argmax(N @ x - b))
            n = N[k]
            return x - (float(n @ x) - b[k]) * n, n
        y = self._core_closest(x)
        d = x - y
        dist = float(np.linalg.norm(d))
        if dist <= _NEAR * self._extent:  # on the core's boundary (a face's, with e = 0): the face it lies on
            k = int(np.argmax(N @ x - b))
            n = N[k]
            return x - (float(n @ x) - b[k]) * n, n
        n = d / dist
        return y + e * n, n

    def _active(self, p: np.ndarray, n: np.ndarray) -> int:
        """How many of the core's face planes pass through the core point under ``p``."""
        N, b = self._normals, self._offsets  # type: ignore[attr-defined]
        q = p - self.rounding * n
        return int(np.sum(np.abs(N @ q - (b - self.rounding)) <= 1e-9 * max(1.0, self._extent)))  # type: ignore[attr-defined]

    def shape_operator(self, point: Any) -> np.ndarray:
        p, n = self.closest(point)
        if self.rounding == 0:
            return np.zeros((3, 3))
        active = self._active(p, n)
        P = np.eye(3) - np.outer(n, n)
        if active <= 1:
            return np.zeros((3, 3))  # a face
        if active == 2:  # an edge: 1/e across it
            N = self._normals  # type: ignore[attr-defined]
            q = p - self.rounding * n
            b = self._offsets - self.rounding  # type: ignore[attr-defined]
            faces = N[np.abs(N @ q - b) <= 1e-9 * max(1.0, self._extent)]  # type: ignore[attr-defined]
            along = np.cross(faces[0], faces[1])
            along /= np.linalg.norm(along)
            return (P - np.outer(along, along)) / self.rounding
        return P / self.rounding  # a vertex

    def kernel_shape(self) -> tuple[int, np.ndarray] | None:
        N, b = self._normals, self._offsets  # type: ignore[attr-defined]
        if len(N) > MESH_TWIN_FACES:
            return None  # its core's nearest point by every pair of faces would cost more than trimesh's
        V = np.asarray(self._core_vertices, dtype=float)  # type: ignore[attr-defined]
        return 4, np.concatenate([[len(N), self.rounding, self._extent], np.asarray(N, float).reshape(-1),  # type: ignore[attr-defined]
                                  np.asarray(b, float), [len(V)], V.reshape(-1)])  # fmt: skip

    def sharp(self, point: Any) -> str | None:
        if self.rounding > 0:
            return None
        p = np.asarray(point, dtype=float)
        N, b = self._normals, self._offsets  # type: ignore[attr-defined]
        at = int(np.sum(np.abs(N @ p - b) <= 1e-9 * max(1.0, self._extent)))  # type: ignore[attr-defined]
        if at >= 2:
            return f"an unrounded {'vertex' if at >= 3 else 'edge'} of the mesh's hull (give it a rounding e > 0)"
        return None

    def on_rounding(self, point: Any) -> bool:
        if self.rounding == 0:
            return False
        p = np.asarray(point, dtype=float)
        return self._active(p, self.normal(p)) >= 2

    def mjcf_geom(self, shrink: float, L: float) -> dict[str, str]:
        from scipy.spatial import HalfspaceIntersection

        N, b = self._normals, self._offsets  # type: ignore[attr-defined]
        centre = np.asarray(self.vertices).mean(axis=0)
        pts = HalfspaceIntersection(np.hstack([N, (shrink - b)[:, None]]), centre).intersections
        return {"type": "mesh", "vertex": " ".join(f"{x * L:.9g}" for x in pts.reshape(-1))}

    @property
    def extent(self) -> float:
        return self._extent  # type: ignore[attr-defined]

    def describe(self) -> str:
        edges = f", edges rounded by {self.rounding:.4g}" if self.rounding else ""
        src = f" {self.source!r}" if self.source else ""
        return f"the convex hull of the mesh{src} ({len(self.vertices)} vertices{edges})"

    def to_table(self) -> dict[str, Any]:
        return {"shape": "mesh", "vertices": [list(v) for v in self.vertices], "rounding": self.rounding}

    def __hash__(self) -> int:
        return hash((self.vertices, self.rounding))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, ConvexMesh) and (self.vertices, self.rounding) == (other.vertices, other.rounding)


SHAPES = ("sphere", "ellipsoid", "cylinder", "capsule", "box", "mesh")
"""The object shapes a hand file, ``--object`` and :func:`shape_from_table` take."""


def shape_from_table(table: dict[str, Any], where: str = "object", base_dir: str | None = None,
                     length=None) -> tuple[Shape, str]:  # fmt: skip
    """A shape from a hand file's ``[object]`` keys (``shape`` and its sizes); returns it and a
    note (a non-convex mesh's). ``length(value, name)`` turns each size into finger lengths (a
    number as it is, or a unit through the hand's ``[units]``); default: plain numbers only."""
    if length is None:

        def length(value: Any, name: str) -> float:
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ParameterError(f"{name} = {value!r} must be a number (finger lengths)")
            return float(value)

    kind = table.get("shape")
    if kind not in SHAPES:
        raise ParameterError(f"{where}.shape = {kind!r} is not one of: {', '.join(SHAPES)}")
    allowed = {"sphere": {"diameter"}, "ellipsoid": {"semi_axes"}, "cylinder": {"radius", "length", "rounding"},
               "capsule": {"radius", "length"}, "box": {"sides", "rounding"},
               "mesh": {"file", "vertices", "rounding", "scale"}}[kind]  # fmt: skip
    given = {k: v for k, v in table.items() if k in {"diameter", "semi_axes", "radius", "length", "rounding", "sides",
                                                      "file", "vertices", "scale"}}  # fmt: skip
    bad = set(given) - allowed
    if bad:
        takes = ", ".join(sorted(allowed))
        raise ParameterError(f"{where}.{sorted(bad)[0]} does not apply to a {kind}; it takes: {takes}")

    def size(key: str, default: Any = None) -> Any:
        if key not in given:
            if default is None:
                raise ParameterError(f"{where}: a {kind} needs {key}")
            return default
        v = given[key]
        if isinstance(v, list):
            return [length(x, f"{where}.{key}[{i}]") for i, x in enumerate(v)]
        return length(v, f"{where}.{key}")

    note = ""
    if kind == "sphere":
        shape: Shape = Sphere(radius=size("diameter") / 2)
    elif kind == "ellipsoid":
        shape = Ellipsoid(semi_axes=tuple(size("semi_axes")))
    elif kind == "cylinder":
        shape = Cylinder(radius=size("radius"), length=size("length"), rounding=size("rounding", 0.0))
    elif kind == "capsule":
        shape = Capsule(radius=size("radius"), length=size("length"))
    elif kind == "box":
        sides = size("sides")
        shape = Box(sides=tuple(sides) if isinstance(sides, list) else (sides,) * 3, rounding=size("rounding", 0.0))
    else:
        import os

        if "vertices" in given:  # the hull's own points (a dumped hand file), finger lengths
            if "file" in given:
                raise ParameterError(f"{where}: a mesh takes file or vertices, not both")
            raw = given["vertices"]
            if not isinstance(raw, list) or not all(isinstance(v, list) and len(v) == 3 for v in raw):
                raise ParameterError(f"{where}.vertices must be a list of [x, y, z]")
            pts = tuple(tuple(length(x, f"{where}.vertices[{i}][{j}]") for j, x in enumerate(v))
                        for i, v in enumerate(raw))  # fmt: skip
            return ConvexMesh(vertices=pts, rounding=size("rounding", 0.0)), ""
        path = given.get("file")
        if not isinstance(path, str):
            raise ParameterError(f'{where}: a mesh needs file = "PATH" (STL, OBJ or PLY)')
        if base_dir and not os.path.isabs(path):
            path = os.path.join(base_dir, path)
        scale = given.get("scale", 1.0)  # finger lengths per file unit: "1m" (a file in metres) needs the finger length
        scale = length(scale, f"{where}.scale") if isinstance(scale, str) else float(scale)
        shape, note = ConvexMesh.from_file(path, rounding=size("rounding", 0.0), scale=scale)
    return shape, note


OBJECT_PRESETS: dict[str, tuple[str, str]] = {
    "ball-65mm": ("sphere:diameter=65mm", "a 65 mm ball (a tennis ball, YCB's 056 is 64-67 mm)"),
    "can-66x101mm": (
        "cylinder:radius=33mm,length=101mm,rounding=2mm",
        "a 66 x 101 mm can (a 330 ml soft-drink can's body), its rims rounded by 2 mm",
    ),
    "cube-50mm": (
        "box:sides=50mm,rounding=2mm",
        "a 50 mm cube, its edges rounded by 2 mm (YCB's 077 wood block is 50 mm)",
    ),
    "egg-45x60mm": ("ellipsoid:semi_axes=22.5mm/22.5mm/30mm", "an egg-sized ellipsoid, 45 mm wide and 60 mm tall"),
    "hex-prism-40x60mm": (
        "mesh:file={data}/hex-prism-40x60mm.stl,scale=1m,rounding=1mm",
        "a hexagonal prism 40 mm across its corners and 60 mm tall, a mesh made by trimesh "
        "(data/objects/make_meshes.py), its edges rounded by 1 mm",
    ),
}
"""The object presets in physical sizes (issue 40): ``--object NAME`` with the hand's finger length
(``--finger-length`` or ``[units]``). Each is an ``--object`` text and what it is."""


def shape_from_spec(spec: str, length=None) -> tuple[Shape, str]:
    """A shape from ``--object``'s text: a preset's name (:data:`OBJECT_PRESETS`) or
    ``KIND:KEY=VALUE,...`` (``cylinder:radius=0.25,length=0.5``, ``box:sides=0.4/0.3/0.5,rounding=0.02``,
    ``mesh:file=part.stl,scale=0.01``); values are numbers or lengths with units (through ``length``)."""
    from importlib import resources

    from ..expr import parse_number

    if spec in OBJECT_PRESETS:
        data = str(resources.files("handsynth").joinpath("data/objects"))
        spec = OBJECT_PRESETS[spec][0].replace("{data}", data)
    elif ":" not in spec:
        raise ParameterError(f"--object = {spec!r} is neither a preset ({', '.join(OBJECT_PRESETS)}) nor "
                             f"KIND:KEY=VALUE,... with KIND one of {', '.join(SHAPES)}")  # fmt: skip
    kind, _, rest = spec.partition(":")
    table: dict[str, Any] = {"shape": kind.strip()}
    for item in filter(None, (s.strip() for s in rest.split(","))):
        key, sep, value = item.partition("=")
        if not sep:
            raise ParameterError(f"--object {spec!r}: {item!r} is not KEY=VALUE")
        key = key.strip()
        if key == "file":
            table[key] = value.strip()
        elif "/" in value and key in ("semi_axes", "sides"):
            table[key] = [v.strip() for v in value.split("/")]
        else:
            table[key] = value.strip()

    def conv(v: Any, name: str) -> float:
        if length is not None:
            return length(v, name)
        try:
            return parse_number(v)
        except ValueError as exc:
            raise ParameterError(f"{name}: {exc}") from None

    return shape_from_table(table, "--object", length=conv)


# -- rolling on the surface (docs/model.md R1-R4) --------------------------------------------


class RollingContacts:
    """What the rolling model (docs/model.md M7-M10 and R1-R4) asks of the object at the three
    contacts, and the one place it asks it.

    A contact's **state** is a 3-vector in the object frame: on the paper's sphere its unit
    direction ``nu_i`` (M7, :class:`BallContacts`), on any other shape the contact point itself
    (:class:`ShapeContacts`). The rolling code keeps, rolls and checks states through these
    methods and never asks which shape it has.
    """

    def states(self, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """The states ``(3, 3)`` of contacts at ``points`` with ``normals`` (object frame)."""
        raise NotImplementedError

    def surface(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The contact points and outward normals (object frame) of ``states`` ``(..., 3, 3)``."""
        raise NotImplementedError

    def roll(self, states: np.ndarray, turns: list, Rm: np.ndarray, radii: list) -> np.ndarray:
        """(R2) The states ``(3, 3)`` after a step whose relative turns (each distal link's less the
        object's, world frame) are ``turns`` (three 3-tuples, None for a finger without a pad),
        with the object's orientation at the step's midpoint ``Rm`` (3, 3) and the pads' ``radii``."""
        raise NotImplementedError

    def rates(self, states: np.ndarray, W: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """(R1) The states' rates ``(n, 6, 3, 3)`` for the object-frame vectors
        ``W[k, j, i] = R^T ((w_f,i - w_o) x n_i)`` of twist ``j`` at pose ``k``."""
        raise NotImplementedError

    def project(self, states: np.ndarray) -> np.ndarray:
        """States ``(..., 3, 3)`` moved back onto the surface (after a step along a rate)."""
        raise NotImplementedError

    def stuck(self, states: np.ndarray) -> str:
        """(R3) Where a contact has reached a place the model cannot roll over (an unrounded edge
        or vertex, a sharp rim), in words; ``""`` where none has."""
        return ""

    def kernel_terms(self, states: np.ndarray, radii: np.ndarray, R: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """The fast engine's rolling kernel's view (``engines.rolling_kernels``) of contacts at
        ``states`` ``(m, 3, 3)`` with pads of ``radii`` ``(3,)``, at orientations ``R``
        ``(m, 3, 3)`` (None: only the per-contact arrays): ``nu`` and ``nrm`` ``(m, 3, 3)``
        (the contacts are ``scale_i nu_i``, their normals ``nrm_i``), ``scale``, ``rho``,
        ``coef``, ``own`` ``(3,)`` and ``T`` ``(m or 1, 3, 3, 3)`` (R4's world-frame
        ``R (S + I/r)^-1 R^T``)."""
        raise NotImplementedError


class BallContacts(RollingContacts):
    """The paper's sphere (M7): the states are the contacts' unit directions ``nu_i``, the
    contacts ``rho_i nu_i`` with ``rho_i`` each contact's own distance from the centre (as the
    contacts were given), the normals ``nu_i``; a pad's roll is ``r / (rho + r)`` of the
    relative turn, in closed form. Today's rolling arithmetic, to the bit."""

    def __init__(self, rho: np.ndarray) -> None:
        self.rho = np.asarray(rho, dtype=float)

    def states(self, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
        return np.array(normals, dtype=float)

    def surface(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        states = np.asarray(states, dtype=float)
        return self.rho[..., :, None] * states, states

    def roll(self, states: np.ndarray, turns: list, Rm: np.ndarray, radii: list) -> np.ndarray:
        n_all = (states @ Rm.T).tolist()  # the normals at the midpoint, one a row
        M, nus = Rm.tolist(), states.tolist()
        out = states.copy()
        for i, turn in enumerate(turns):
            if turn is None:
                continue
            r = radii[i]
            dx, dy, dz = turn
            nx, ny, nz = n_all[i]
            f = r / (float(self.rho[i]) + r)
            cx, cy, cz = f * (dy * nz - dz * ny), f * (dz * nx - dx * nz), f * (dx * ny - dy * nx)
            vx = nus[i][0] + cx * M[0][0] + cy * M[1][0] + cz * M[2][0]  # + Rm^T c
            vy = nus[i][1] + cx * M[0][1] + cy * M[1][1] + cz * M[2][1]
            vz = nus[i][2] + cx * M[0][2] + cy * M[1][2] + cz * M[2][2]
            t = math.sqrt(vx * vx + vy * vy + vz * vz)
            out[i] = (vx / t, vy / t, vz / t)
        return out

    def rates(self, states: np.ndarray, W: np.ndarray, radii: np.ndarray) -> np.ndarray:
        out = np.zeros_like(W)
        for i, r in enumerate(radii):
            if r > 0:
                out[:, :, i] = (r / (self.rho[i] + r)) * W[:, :, i]
        return out

    def project(self, states: np.ndarray) -> np.ndarray:
        return states / np.linalg.norm(states, axis=-1)[..., None]

    def kernel_terms(self, states: np.ndarray, radii: np.ndarray, R: np.ndarray | None = None) -> dict[str, np.ndarray]:
        radii = np.asarray(radii, dtype=float)
        nu = np.ascontiguousarray(states, dtype=float)
        return {"nu": nu, "nrm": nu, "scale": self.rho, "rho": self.rho,
                "coef": np.ascontiguousarray(np.where(radii > 0, radii / (self.rho + radii), 0.0)),
                "own": np.zeros(3), "T": np.zeros((1, 3, 3, 3))}  # fmt: skip


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``u x v`` of two 3-vectors, without ``np.cross``'s overhead (a tenth of its time)."""
    u0, u1, u2 = float(u[0]), float(u[1]), float(u[2])
    v0, v1, v2 = float(v[0]), float(v[1]), float(v[2])
    return np.array([u1 * v2 - u2 * v1, u2 * v0 - u0 * v2, u0 * v1 - u1 * v0])


class ShapeContacts(RollingContacts):
    """Any other convex shape (R1-R3): the states are the contact points on its surface, the
    normals its own (O1). A pad of radius ``r`` rolling on the surface moves the contact over
    the object by ``(S + I/r)^-1 ((w_f - w_o) x n)`` (Montana 1988 with a spherical pad: ``S``
    the object's curvature tensor there, O3, on the tangent plane), taken at the step's midpoint;
    on a flat face ``r`` times the relative turn, on the sphere ``rho r / (rho + r)`` of it."""

    CACHE = 8192
    """Surface points remembered (:meth:`_closest`): a rolling step asks for the same contacts'
    points, normals and curvatures several times (each round of its fixed point starts from the
    step's contacts, and a rolled contact is asked for again as the next guess)."""

    def __init__(self, shape: Shape, kernels: Any = None) -> None:
        self.shape = shape
        self._points: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
        self._curvature: dict[bytes, np.ndarray] = {}
        twin = shape.kernel_shape() if kernels is not None else None
        self._twin = None if twin is None else (*twin, kernels)
        """``(kind, par, kernels)`` of the shape's compiled twin (``kernels``: the module
        ``engines.object_kernels``, which the fast engine passes in), or None: the methods here,
        in Python, the reference (the NumPy engine's, and the tests' comparison)."""

    def _closest(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`Shape.closest`, remembered; a surface point it returns maps to itself (O1 is
        idempotent), so a contact asked for again is the same point, to the bit."""
        x = np.ascontiguousarray(x, dtype=float)
        key = x.tobytes()
        got = self._points.get(key)
        if got is None:
            if len(self._points) > self.CACHE:
                self._points.clear()
                self._curvature.clear()
            got = self.shape.closest(x)
            self._points[key] = got
            self._points.setdefault(np.ascontiguousarray(got[0]).tobytes(), got)
        return got

    def _shape_operator(self, x: np.ndarray, n: np.ndarray) -> np.ndarray:
        key = np.ascontiguousarray(x, dtype=float).tobytes()
        S = self._curvature.get(key)
        if S is None:
            S = self._curvature[key] = self.shape.shape_operator_at(x, n)
        return S

    def states(self, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
        return np.array(points, dtype=float)

    def _each(self, states: np.ndarray):
        flat = np.ascontiguousarray(states, dtype=float).reshape(-1, 3)
        pts, nrm = np.empty_like(flat), np.empty_like(flat)
        if self._twin is not None:
            kind, par, k = self._twin
            k.closest_batch(kind, par, flat, pts, nrm)
            return pts.reshape(np.shape(states)), nrm.reshape(np.shape(states))
        for k, x in enumerate(flat):
            pts[k], nrm[k] = self._closest(x)
        return pts.reshape(np.shape(states)), nrm.reshape(np.shape(states))

    def surface(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self._each(states)

    def _solve(self, x: np.ndarray, n: np.ndarray, w: np.ndarray, r: float) -> np.ndarray:
        """``(S + I/r)^-1 w`` on the tangent plane at ``x`` (normal ``n``), ``w`` ``(3,)``
        (``(S + I/r + (1 - 1/r) n n^T)^-1``, the identity along ``n``, by Cramer's rule)."""
        S = self._shape_operator(x, n).tolist()
        c, ir = 1.0 - 1.0 / r, 1.0 / r
        n0, n1, n2 = float(n[0]), float(n[1]), float(n[2])
        A = [[S[0][0] + c * n0 * n0 + ir, S[0][1] + c * n0 * n1, S[0][2] + c * n0 * n2],
             [S[1][0] + c * n1 * n0, S[1][1] + c * n1 * n1 + ir, S[1][2] + c * n1 * n2],
             [S[2][0] + c * n2 * n0, S[2][1] + c * n2 * n1, S[2][2] + c * n2 * n2 + ir]]  # fmt: skip
        (a, b, e), (f, g, h), (k, m, o) = A
        w0, w1, w2 = float(w[0]), float(w[1]), float(w[2])
        c0, c1, c2 = g * o - h * m, h * k - f * o, f * m - g * k  # cofactors of the first row
        det = a * c0 + b * c1 + e * c2
        return np.array([(w0 * c0 + b * (h * w2 - w1 * o) + e * (w1 * m - g * w2)) / det,
                         (a * (w1 * o - h * w2) + w0 * c1 + e * (f * w2 - w1 * k)) / det,
                         (a * (g * w2 - w1 * m) + b * (w1 * k - f * w2) + w0 * c2) / det])  # fmt: skip

    def roll(self, states: np.ndarray, turns: list, Rm: np.ndarray, radii: list) -> np.ndarray:
        if self._twin is not None:
            kind, par, k = self._twin
            active = np.array([t is not None for t in turns])
            T = np.array([t if t is not None else (0.0, 0.0, 0.0) for t in turns], dtype=float)
            out = np.empty((3, 3))
            k.roll(kind, par, np.ascontiguousarray(states, dtype=float), T, active, np.ascontiguousarray(Rm),
                   np.asarray(radii, dtype=float), out)  # fmt: skip
            return out
        out = np.array(states, dtype=float)
        Mt = Rm.T
        for i, turn in enumerate(turns):
            if turn is None:
                continue
            d = Mt @ np.array(turn)  # the relative turn in the object frame
            x, n = self._closest(out[i])
            half = self._solve(x, n, _cross(d, n), radii[i])
            xm, nm = self._closest(x + 0.5 * half)  # the midpoint's curvature and normal (second order)
            out[i] = self._closest(x + self._solve(xm, nm, _cross(d, nm), radii[i]))[0]
        return out

    def rates(self, states: np.ndarray, W: np.ndarray, radii: np.ndarray) -> np.ndarray:
        # R1's moves (S + I/r)^-1 in one batch, applied to W (tangent: (rel x n) turned to the object)
        return np.einsum("kixy,kjiy->kjix", self.moves(states, radii), W)

    def project(self, states: np.ndarray) -> np.ndarray:
        return self._each(states)[0]

    def moves(self, states: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """(R1) ``(S_i + I/r_i)^-1`` (object frame) of contacts at ``states`` ``(m, 3, 3)``:
        ``(m, 3, 3, 3)``, the contact point's move over the object per relative turn across its
        normal; zeros for a finger without a pad (its contact stays a point of the object)."""
        states = np.ascontiguousarray(states, dtype=float).reshape(-1, 3, 3)
        radii = np.asarray(radii, dtype=float)
        if self._twin is not None:
            kind, par, k = self._twin
            out = np.empty(states.shape + (3,))
            k.moves_batch(kind, par, states, radii, out)
            return out
        pts, nrm = self._each(states)
        S = np.array([[self._shape_operator(pts[k, i], nrm[k, i]) for i in range(3)] for k in range(len(states))])
        S = S.reshape(len(states), 3, 3, 3)
        pad = radii > 0
        ir = np.where(pad, 1.0 / np.where(pad, radii, 1.0), 1.0)[None, :, None, None]
        nn = nrm[..., :, None] * nrm[..., None, :]
        eye = np.eye(3)
        P = eye - nn
        out = P @ np.linalg.inv(S + ir * eye + (1.0 - ir) * nn) @ P  # one batch: (S + I/r)^-1 on the tangent plane
        out[:, ~pad] = 0.0
        return out

    def kernel_terms(self, states: np.ndarray, radii: np.ndarray, R: np.ndarray | None = None) -> dict[str, np.ndarray]:
        pts, nrm = self._each(states)
        out = {"nu": np.ascontiguousarray(pts), "nrm": np.ascontiguousarray(nrm), "scale": np.ones(3),
               "rho": np.zeros(3), "coef": np.zeros(3), "own": np.ones(3)}  # fmt: skip
        A = self.moves(states, radii)
        if R is not None:
            A = np.einsum("mxa,miab,myb->mixy", R, np.broadcast_to(A, (len(R),) + A.shape[1:]), R)
        out["T"] = np.ascontiguousarray(A)
        return out

    def stuck(self, states: np.ndarray) -> str:
        for i, x in enumerate(np.asarray(states, dtype=float)):
            where = self.shape.sharp(x)
            if where:
                return f"the contact of finger {i + 1} reached {where}"
        return ""


def rolling_contacts(shape: Shape | None, contacts: np.ndarray, normals: np.ndarray,
                     kernels: Any = None) -> RollingContacts:  # fmt: skip
    """The rolling model's view of the object (:class:`RollingContacts`): a hand's ``shape`` (None
    or a :class:`Sphere`: the paper's ball through its contacts, which must then lie on one
    sphere with radial normals) and its ``contacts`` and ``normals`` ``(3, 3)``; ``kernels``: the
    shapes' compiled twin (``engines.object_kernels``; None: the Python reference)."""
    if shape is not None and not isinstance(shape, Sphere):
        return ShapeContacts(shape, kernels)
    ct, nm = np.asarray(contacts, dtype=float), np.asarray(normals, dtype=float)
    rho = np.linalg.norm(ct, axis=1)
    if np.ptp(rho) > 1e-9 * rho.max() or not np.allclose(nm, ct / rho[:, None], atol=1e-9):
        radii = ", ".join(f"{x:.10g}" for x in rho)
        raise ParameterError("rolling pads need the contacts on one sphere about the object's origin, with radial "
                             f"normals, or an object shape ([object] shape): their distances are {radii} (they may "
                             "differ by 1e-09 of the largest); contacts rounded to a few decimals miss that: write "
                             'them as expressions, e.g. "0.15*cos(pi/3)"')  # fmt: skip
    return BallContacts(rho)
