"""Sweep specifications: which designs to evaluate, written in TOML.

A spec has four tables::

    [sweep]            # name, grid, engine and model conventions
    name = "paper-table1-ua"
    grid = "paper"           # a named grid (handsynth.grid.NAMED_GRIDS)
    limits = "paper"         # joint-limit preset: paper | stated
    theta1_mode = "toward"   # toward | front | any
    contact_angle = "2*pi/3"
    engine = "fast"          # fast | numpy
    outputs = ["counts", "centroid", "torque"]

    [fixed]            # parameters held at one value
    alpha = "pi/3"

    [axes]             # parameters swept: a list, or {start, stop, step} (stop included)
    pr = { start = 1.0, stop = 2.5, step = 0.25 }
    l = [0.3, 0.4, 0.5]
    grid = ["paper", "fig5-1"]   # the grid may be an axis too

Parameter keys are those of the command line: geometry ``pr, l, or, alpha, beta`` and
manipulation ``kr, tr, k2, mu``. Numbers may be written as ``pi`` expressions. Every
parameter not given takes the default of ``handsynth workspace``. The unit of work is one
geometry (and grid) with all its manipulation parameters, so the kinematics are computed
once per unit.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..design import (
    JOINT_LIMIT_PRESETS,
    SYMMETRIC_HAND,
    SYMMETRIC_PARAMS,
    HandDesign,
    JointLimits,
    ManipulationParams,
    ModelOptions,
    ParameterError,
)
from ..engines import ENGINES
from ..expr import parse_number
from ..grid import NAMED_GRIDS

__all__ = ["SpecError", "SweepSpec", "Unit", "load_spec", "parse_spec", "GEOMETRY_KEYS", "MANIPULATION_KEYS"]

GEOMETRY_KEYS = ("pr", "l", "or", "alpha", "beta")
MANIPULATION_KEYS = ("kr", "tr", "k2", "mu")
PARAM_KEYS = GEOMETRY_KEYS + MANIPULATION_KEYS
OUTPUTS = ("counts", "centroid", "torque")
_SWEEP_KEYS = {"name", "grid", "limits", "theta1_mode", "contact_angle", "engine", "outputs", "description"}
_TOP_KEYS = {"sweep", "fixed", "axes"}
_MAX_VALUES = 100_000
_DEFAULTS = {
    "pr": SYMMETRIC_HAND.Pr,
    "l": SYMMETRIC_HAND.l,
    "or": SYMMETRIC_HAND.Or,
    "alpha": SYMMETRIC_HAND.alpha,
    "beta": SYMMETRIC_HAND.beta,
    "kr": SYMMETRIC_PARAMS.Kr,
    "tr": SYMMETRIC_PARAMS.Tr,
    "k2": SYMMETRIC_PARAMS.k2,
    "mu": SYMMETRIC_PARAMS.mu,
}


class SpecError(ParameterError):
    """A sweep spec is malformed: the message names the key."""


@dataclass(frozen=True)
class Unit:
    """One unit of work: a geometry on a grid, with every manipulation parameter set.

    Attributes
    ----------
    key : str — content hash of everything that determines the unit's results.
    geometry : dict — ``pr, l, or, alpha, beta``.
    grid : str — grid name.
    manipulation : list of dict — ``kr, tr, k2, mu`` per parameter set.
    """

    key: str
    geometry: dict[str, float]
    grid: str
    manipulation: list[dict[str, float]]


@dataclass(frozen=True)
class SweepSpec:
    """A resolved sweep: every axis expanded to its values.

    Attributes
    ----------
    name : str
    engine : str
    outputs : tuple of str
    options : dict — model conventions (``limits``, ``theta1_mode``, ``contact_angle``).
    fixed : dict — parameter -> value.
    axes : dict — parameter (or ``grid``) -> tuple of values.
    grid : str — the grid when ``grid`` is not an axis.
    """

    name: str
    engine: str
    outputs: tuple[str, ...]
    options: dict[str, Any]
    fixed: dict[str, float]
    axes: dict[str, tuple[Any, ...]]
    grid: str

    # -- what it expands to ------------------------------------------------------------
    def model_options(self) -> ModelOptions:
        return ModelOptions(
            limits=JointLimits.preset(self.options["limits"]),
            theta1_mode=self.options["theta1_mode"],
            contact_angle=self.options["contact_angle"],
        )

    def _values(self, key: str) -> tuple[Any, ...]:
        if key in self.axes:
            return self.axes[key]
        return (self.fixed.get(key, _DEFAULTS[key]),)

    def grids(self) -> tuple[str, ...]:
        return tuple(self.axes.get("grid", (self.grid,)))

    def manipulation(self) -> list[dict[str, float]]:
        """Every manipulation parameter set, ``kr`` fastest."""
        combos = itertools.product(*(self._values(k) for k in reversed(MANIPULATION_KEYS)))
        return [dict(zip(reversed(MANIPULATION_KEYS), c, strict=True)) for c in combos]

    def units(self) -> list[Unit]:
        """Every unit of work, in a stable order."""
        manip = self.manipulation()
        out = []
        for grid in self.grids():
            for combo in itertools.product(*(self._values(k) for k in GEOMETRY_KEYS)):
                geometry = dict(zip(GEOMETRY_KEYS, combo, strict=True))
                ident = {"geometry": geometry, "grid": grid, "manipulation": manip, "options": self.options,
                         "engine": self.engine}  # fmt: skip
                key = hashlib.sha1(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:16]
                out.append(Unit(key, geometry, grid, manip))
        return out

    @property
    def n_workspaces(self) -> int:
        """Under-actuated workspaces the sweep computes (units x manipulation sets)."""
        n_geo = math.prod(len(self._values(k)) for k in GEOMETRY_KEYS)
        return n_geo * len(self.grids()) * len(self.manipulation())

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SweepSpec:
        """The inverse of :meth:`to_dict`."""
        return cls(
            name=d["name"],
            engine=d["engine"],
            outputs=tuple(d["outputs"]),
            options=d["options"],
            fixed=d["fixed"],
            axes={k: tuple(v) for k, v in d["axes"].items()},
            grid=d["grid"],
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON), the form stored beside the results."""
        return {
            "name": self.name,
            "engine": self.engine,
            "outputs": list(self.outputs),
            "options": self.options,
            "fixed": self.fixed,
            "axes": {k: list(v) for k, v in self.axes.items()},
            "grid": self.grid,
        }


def _number(where: str, value: Any) -> float:
    try:
        return parse_number(value)
    except ValueError:
        raise SpecError(f"spec: {where} = {value!r} is not a number") from None


def _axis(key: str, raw: Any) -> tuple[Any, ...]:
    where = f"axes.{key}"
    if key == "grid":
        if not isinstance(raw, list) or not raw:
            raise SpecError(f"spec: {where} must be a non-empty list of grid names")
        for g in raw:
            if g not in NAMED_GRIDS:
                raise SpecError(f"spec: {where}: {g!r} is not a named grid; allowed: {', '.join(NAMED_GRIDS)}")
        return tuple(raw)
    if isinstance(raw, list):
        if not raw:
            raise SpecError(f"spec: {where} is empty")
        values = [_number(f"{where}[{i}]", v) for i, v in enumerate(raw)]
    elif isinstance(raw, dict):
        unknown = set(raw) - {"start", "stop", "step"}
        if unknown:
            raise SpecError(f"spec: {where}: unknown key {sorted(unknown)[0]!r}; allowed: start, stop, step")
        missing = {"start", "stop", "step"} - set(raw)
        if missing:
            raise SpecError(f"spec: {where}: missing {sorted(missing)[0]!r}")
        start, stop, step = (_number(f"{where}.{k}", raw[k]) for k in ("start", "stop", "step"))
        if not all(math.isfinite(x) for x in (start, stop, step)):
            raise SpecError(f"spec: {where}: start, stop and step must be finite")
        if step <= 0:
            raise SpecError(f"spec: {where}.step = {step:g} must be > 0")
        if stop < start:
            raise SpecError(f"spec: {where}: stop = {stop:g} is below start = {start:g} (empty axis)")
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        if n > _MAX_VALUES:
            raise SpecError(f"spec: {where} has {n:,} values; at most {_MAX_VALUES:,}")
        values = [round(start + k * step, 12) for k in range(n)]
    else:
        raise SpecError(f"spec: {where} must be a list of values or {{start, stop, step}}")
    if len(set(values)) != len(values):
        raise SpecError(f"spec: {where} repeats a value")
    return tuple(values)


def parse_spec(data: dict[str, Any]) -> SweepSpec:
    """Validate and resolve a parsed TOML spec; raises :class:`SpecError` naming the key."""
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise SpecError(f"spec: unknown table {sorted(unknown)[0]!r}; allowed: sweep, fixed, axes")
    sweep = data.get("sweep", {})
    fixed_raw = data.get("fixed", {})
    axes_raw = data.get("axes", {})
    for name, table in (("sweep", sweep), ("fixed", fixed_raw), ("axes", axes_raw)):
        if not isinstance(table, dict):
            raise SpecError(f"spec: [{name}] must be a table")
    unknown = set(sweep) - _SWEEP_KEYS
    if unknown:
        raise SpecError(f"spec: unknown key sweep.{sorted(unknown)[0]}; allowed: {', '.join(sorted(_SWEEP_KEYS))}")
    for table, keys, allowed in (("fixed", fixed_raw, PARAM_KEYS), ("axes", axes_raw, (*PARAM_KEYS, "grid"))):
        unknown = set(keys) - set(allowed)
        if unknown:
            raise SpecError(f"spec: unknown key {table}.{sorted(unknown)[0]}; allowed: {', '.join(allowed)}")
    both = set(fixed_raw) & set(axes_raw)
    if both:
        raise SpecError(f"spec: {sorted(both)[0]} is both fixed and an axis")

    grid = sweep.get("grid", "paper")
    if grid not in NAMED_GRIDS:
        raise SpecError(f"spec: sweep.grid = {grid!r} is not a named grid; allowed: {', '.join(NAMED_GRIDS)}")
    engine = sweep.get("engine", ENGINES[0])
    if engine not in ENGINES:
        raise SpecError(f"spec: sweep.engine = {engine!r}; allowed: {', '.join(ENGINES)}")
    limits = sweep.get("limits", "paper")
    if limits not in JOINT_LIMIT_PRESETS:
        raise SpecError(f"spec: sweep.limits = {limits!r}; allowed: {', '.join(sorted(JOINT_LIMIT_PRESETS))}")
    mode = sweep.get("theta1_mode", "toward")
    if mode not in ("toward", "front", "any"):
        raise SpecError(f"spec: sweep.theta1_mode = {mode!r}; allowed: toward, front, any")
    contact = _number("sweep.contact_angle", sweep.get("contact_angle", 2 * math.pi / 3))
    outputs = sweep.get("outputs", list(OUTPUTS))
    if not isinstance(outputs, list) or not outputs or any(o not in OUTPUTS for o in outputs):
        raise SpecError(f"spec: sweep.outputs = {outputs!r}; a non-empty list from: {', '.join(OUTPUTS)}")

    fixed = {k: _number(f"fixed.{k}", v) for k, v in fixed_raw.items()}
    axes = {k: _axis(k, v) for k, v in axes_raw.items()}
    spec = SweepSpec(
        name=str(sweep.get("name", "sweep")),
        engine=engine,
        outputs=tuple(outputs),
        options={"limits": limits, "theta1_mode": mode, "contact_angle": contact},
        fixed=fixed,
        axes=axes,
        grid=grid,
    )
    _check_model_ranges(spec)
    return spec


def _check_model_ranges(spec: SweepSpec) -> None:
    """Every value within the model's allowed range, before any work (names the key)."""
    try:
        spec.model_options()
    except ParameterError as exc:
        raise SpecError(f"spec: sweep: {exc}") from None
    names = {"pr": "Pr", "l": "l", "alpha": "alpha", "beta": "beta", "kr": "Kr", "tr": "Tr", "k2": "k2", "mu": "mu"}
    for key, name in names.items():
        where = f"axes.{key}" if key in spec.axes else f"fixed.{key}"
        make = ManipulationParams if key in MANIPULATION_KEYS else HandDesign
        for v in spec._values(key):
            try:
                make(**{name: v})
            except ParameterError as exc:
                raise SpecError(f"spec: {where}: {exc}") from None
    # The object's allowed range depends on the palm: check the combinations.
    for pr in spec._values("pr"):
        for o in spec._values("or"):
            try:
                HandDesign(Pr=pr, Or=o)
            except ParameterError as exc:
                where = "axes.or" if "or" in spec.axes else "fixed.or"
                raise SpecError(f"spec: {where}: {exc} (with pr = {pr:g})") from None


def load_spec(path: str | Path) -> SweepSpec:
    """Read and resolve a TOML spec file."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise SpecError(f"spec: {p} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"spec: {p} is not valid TOML: {exc}") from None
    return parse_spec(data)
