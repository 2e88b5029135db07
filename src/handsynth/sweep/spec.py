"""Sweep specifications: which designs to evaluate, written in TOML.

A spec has four tables::

    [sweep]            # name, grid, engine and model conventions
    name = "paper-table1-ua"
    grid = "paper"           # a named grid (handsynth.grid.NAMED_GRIDS)
    limits = "paper"         # joint-limit preset: paper | stated
    theta1_mode = "toward"   # toward | front | any
    contact_angle = "2*pi/3"
    engine = "fast"          # fast | numpy
    outputs = ["counts", "centroid", "torque"]   # the default; also "stability" (docs/model.md
                             # "Stability": stable, kp* median and quantiles)
    kp = 100    # with "stability": held at this kp (units of k2) and the margins

    [fixed]            # parameters held at one value
    alpha = "pi/3"

    [axes]             # parameters swept: a list, or {start, stop, step} (stop included)
    pr = { start = 1.0, stop = 2.5, step = 0.25 }
    l = [0.3, 0.4, 0.5]
    grid = ["paper", "fig5-1"]   # the grid may be an axis too
    object = ["ball-65mm", "can-66x101mm", "cube-50mm"]   # and the object (issue 40):
                             # --object's texts; sizes in mm need sweep.finger_length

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
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._version import __version__
from ..design import (
    BOUNDS,
    DEFAULT_OPTIONS,
    JOINT_LIMIT_PRESETS,
    SYMMETRIC_HAND,
    SYMMETRIC_PARAMS,
    THETA1_MODES,
    HandDesign,
    JointLimits,
    ManipulationParams,
    ModelOptions,
    ParameterError,
    refuse_renamed,
)
from ..engines import ENGINES
from ..expr import parse_number
from ..grid import NAMED_GRIDS, PAPER_GRID
from ..io import input_path, read_toml

__all__ = [
    "SpecError",
    "SweepSpec",
    "Unit",
    "load_spec",
    "parse_spec",
    "find_spec",
    "shipped_specs",
    "GEOMETRY_KEYS",
    "MANIPULATION_KEYS",
    "MAX_UNITS",
    "MAX_MANIPULATION",
    "parse_conventions",
    "model_options",
    "workspace_cost",
    "PARAM_DEFAULTS",
]

GEOMETRY_KEYS = ("pr", "l", "or", "alpha", "beta")
MANIPULATION_KEYS = ("kr", "tr", "k2", "mu")
PARAM_KEYS = GEOMETRY_KEYS + MANIPULATION_KEYS
OUTPUTS = ("counts", "centroid", "torque", "stability")
DEFAULT_OUTPUTS = ("counts", "centroid", "torque")
"""What ``sweep.outputs`` holds when not given (``stability`` costs 1.7 evaluations a unit, 4.6
with a servo stiffness: asked for by name)."""
STABILITY_COST = {False: 1.7, True: 4.6}
"""The stability's cost in evaluations, without and with servo margins (benchmarks/bench_stability.py)."""
_SWEEP_KEYS = {"name", "grid", "limits", "theta1_mode", "contact_angle", "engine", "outputs", "description",
               "kp", "finger_length"}  # fmt: skip
OBJECT_KEY = "object"
"""An axis (or a ``[fixed]`` value) of objects the designs hold (issue 40 item 5): ``--object``'s
texts, each unit a geometry on a grid holding one of them; absent, the paper's ball (``or``)."""
_TOP_KEYS = {"sweep", "fixed", "axes"}
_MAX_VALUES = 100_000
MAX_UNITS = 1_000_000
"""Most units (geometries x grids) one sweep may hold."""
MAX_MANIPULATION = 10_000
"""Most manipulation parameter sets per unit (they are evaluated in one call)."""
MAX_CPU_DAYS = 30.0
"""Largest estimated compute a spec may ask for, in CPU-days."""
# Rough costs for the estimate, measured on a 2-core laptop-class machine (benchmarks/):
# seconds per pose of the first pass, and per kinematic pose and distinct Tr of the
# second; about a quarter of the poses are kinematic at most on the paper's designs.
_COST = {"fast": (2.5e-8, 4e-7), "numpy": (1.0e-6, 2e-5)}
_KINEMATIC_SHARE = 0.25
PARAM_DEFAULTS: dict[str, float] = {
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
    key : str
        Content hash of everything that determines the unit's results.
    geometry : dict
        ``pr, l, or, alpha, beta``.
    grid : str
        Grid name.
    manipulation : list of dict
        ``kr, tr, k2, mu`` per parameter set.
    object : str
        The object's ``--object`` text ("" the paper's ball of ``or``).
    """

    key: str
    geometry: dict[str, float]
    grid: str
    manipulation: list[dict[str, float]]
    object: str = ""


@dataclass(frozen=True)
class SweepSpec:
    """A resolved sweep: every axis expanded to its values.

    Attributes
    ----------
    name : str
    engine : str
    outputs : tuple of str
    options : dict
        Model conventions (``limits``, ``theta1_mode``, ``contact_angle``).
    fixed : dict
        Parameter -> value.
    axes : dict
        Parameter (or ``grid``) -> tuple of values.
    grid : str
        The grid when ``grid`` is not an axis.
    kp : float or None
        ``kp`` (units of ``k2``) of the ``stability`` output's ``held`` count and margins.
    """

    name: str
    engine: str
    outputs: tuple[str, ...]
    options: dict[str, Any]
    fixed: dict[str, float]
    axes: dict[str, tuple[Any, ...]]
    grid: str
    kp: float | None = None
    finger_length: float | None = None
    """Metres per finger length (``sweep.finger_length``): what an object's sizes in mm need."""

    # -- what it expands to ------------------------------------------------------------
    def model_options(self) -> ModelOptions:
        return model_options(self.options)

    def _values(self, key: str) -> tuple[Any, ...]:
        if key in self.axes:
            return self.axes[key]
        return (self.fixed.get(key, PARAM_DEFAULTS[key]),)

    def grids(self) -> tuple[str, ...]:
        return tuple(self.axes.get("grid", (self.grid,)))

    def objects(self) -> tuple[str, ...]:
        """The objects' texts ("": the paper's ball)."""
        if OBJECT_KEY in self.axes:
            return tuple(self.axes[OBJECT_KEY])
        return (str(self.fixed.get(OBJECT_KEY, "")),)

    @property
    def has_objects(self) -> bool:
        """The spec names objects (a column ``object`` in its rows)."""
        return OBJECT_KEY in self.axes or OBJECT_KEY in self.fixed

    def shape(self, text: str):
        """The shape of an object text (:func:`~handsynth.hands.objects.shape_from_spec`), or None for ""."""
        if not text:
            return None
        from ..hands.objects import shape_from_spec
        from ..hands.units import length_to_finger_lengths

        return shape_from_spec(text, lambda v, n: length_to_finger_lengths(v, self.finger_length, n))[0]

    def manipulation(self) -> list[dict[str, float]]:
        """Every manipulation parameter set, ``kr`` fastest."""
        combos = itertools.product(*(self._values(k) for k in reversed(MANIPULATION_KEYS)))
        return [dict(zip(reversed(MANIPULATION_KEYS), c, strict=True)) for c in combos]

    def units(self) -> list[Unit]:
        """Every unit of work, in a stable order."""
        manip = self.manipulation()
        out = []
        for grid in self.grids():
            for obj in self.objects():
                for combo in itertools.product(*(self._values(k) for k in GEOMETRY_KEYS)):
                    geometry = dict(zip(GEOMETRY_KEYS, combo, strict=True))
                    # Everything that changes the unit's rows: its values, the conventions, the
                    # engine, the outputs (columns) and the package version.
                    ident = {"geometry": geometry, "grid": grid, "manipulation": manip, "options": self.options,
                             "engine": self.engine, "outputs": list(self.outputs), "version": __version__}  # fmt: skip
                    if self.kp is not None:
                        ident["kp"] = self.kp
                    if obj:  # a ball's units keep the keys they had
                        ident["object"], ident["finger_length"] = obj, self.finger_length
                    key = hashlib.sha1(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:16]
                    out.append(Unit(key, geometry, grid, manip, obj))
        return out

    @property
    def n_units(self) -> int:
        """Units of work (geometries x grids), without enumerating them."""
        return math.prod(len(self._values(k)) for k in GEOMETRY_KEYS) * len(self.grids()) * len(self.objects())

    @property
    def n_manipulation(self) -> int:
        """Manipulation parameter sets per unit, without enumerating them."""
        return math.prod(len(self._values(k)) for k in MANIPULATION_KEYS)

    @property
    def n_workspaces(self) -> int:
        """Under-actuated workspaces the sweep computes (units x manipulation sets)."""
        return self.n_units * self.n_manipulation

    def estimate(self) -> dict[str, float]:
        """Rough cost of the sweep: CPU seconds in all, and peak bytes of one unit.

        From the grid sizes and ``_COST`` (per pose of the first pass, per kinematic pose
        and distinct ``Tr`` of the second), with at most a quarter of the poses kinematic.
        """
        from ..grid import get_grid

        n_tr = len(self._values("tr"))
        n_par = self.n_manipulation
        n_geo = self.n_units // len(self.grids())  # geometries x objects a grid
        seconds, peak = 0.0, 0.0
        for g in self.grids():
            n = get_grid(g).n_poses
            n_k = _KINEMATIC_SHARE * n
            seconds += n_geo * workspace_cost(g, self.engine, n_tr)
            if "stability" in self.outputs:
                seconds += n_geo * n_par * workspace_cost(g, self.engine, 1) * \
                    STABILITY_COST[self.kp is not None]  # fmt: skip
            # mask (1 B a pose), then per kinematic pose: index 8, fully 1, and per set under 1, torque 8
            peak = max(peak, n + n_k * (9 + 9 * n_par))
        return {"cpu_seconds": seconds, "unit_bytes": peak}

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
            kp=d.get("kp"),
            finger_length=d.get("finger_length"),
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
            **({"kp": self.kp} if self.kp is not None else {}),
            **({"finger_length": self.finger_length} if self.finger_length is not None else {}),
        }


def workspace_cost(grid: str, engine: str, n_tr: int = 1) -> float:
    """Rough CPU seconds of one geometry on ``grid`` with ``n_tr`` distinct ``Tr`` values.

    From ``_COST`` (per pose of the first pass, per kinematic pose and distinct ``Tr`` of the
    second), with at most a quarter of the poses kinematic: an upper estimate for refusing
    work that would not finish, not a prediction.
    """
    from ..grid import get_grid

    first, second = _COST[engine]
    n = get_grid(grid).n_poses
    return n * first + _KINEMATIC_SHARE * n * second * n_tr


def _number(where: str, value: Any) -> float:
    try:
        return parse_number(value)
    except ValueError as exc:
        raise SpecError(f"spec: {where} = {exc}") from None


def _axis(key: str, raw: Any) -> tuple[Any, ...]:
    where = f"axes.{key}"
    if key == OBJECT_KEY:
        if not isinstance(raw, list) or not raw or not all(isinstance(o, str) and o.strip() for o in raw):
            raise SpecError(f"spec: {where} must be a non-empty list of objects (--object's texts)")
        values = [o.strip() for o in raw]
        if len(set(values)) != len(values):
            raise SpecError(f"spec: {where} repeats a value")
        return tuple(values)
    if key == "grid":
        if not isinstance(raw, list) or not raw:
            raise SpecError(f"spec: {where} must be a non-empty list of grid names")
        for g in raw:
            if not isinstance(g, str) or g not in NAMED_GRIDS:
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
        span = (stop - start) / step  # inf when it overflows
        if not math.isfinite(span) or span >= _MAX_VALUES:
            raise SpecError(
                f"spec: {where} has more than {_MAX_VALUES:,} values (step {step:g}); at most {_MAX_VALUES:,}"
            )
        n = int(math.floor(span + 1e-9)) + 1
        if n > _MAX_VALUES:
            raise SpecError(f"spec: {where} has {n:,} values; at most {_MAX_VALUES:,}")
        values = [round(start + k * step, 12) for k in range(n)]
    else:
        raise SpecError(f"spec: {where} must be a list of values or {{start, stop, step}}")
    if len(set(values)) != len(values):
        raise SpecError(f"spec: {where} repeats a value")
    return tuple(values)


def parse_conventions(
    table: dict[str, Any], where: str, error: type[ParameterError]
) -> tuple[str, str, dict[str, Any]]:
    """The grid, engine and model conventions of a spec table (``[sweep]``, ``[optimize]``).

    Returns ``(grid, engine, {"limits", "theta1_mode", "contact_angle"})``, the defaults of
    ``handsynth workspace`` where a key is absent; ``error`` names ``where.key`` otherwise.
    """
    for key in ("grid", "limits", "theta1_mode", "engine"):
        if key in table and not isinstance(table[key], str):
            raise error(f"spec: {where}.{key} = {table[key]!r} must be a string (got {type(table[key]).__name__})")
    grid = table.get("grid", PAPER_GRID.name)
    if not isinstance(grid, str) or grid not in NAMED_GRIDS:
        raise error(f"spec: {where}.grid = {grid!r} is not a named grid; allowed: {', '.join(NAMED_GRIDS)}")
    engine = table.get("engine", ENGINES[0])
    if not isinstance(engine, str) or engine not in ENGINES:
        raise error(f"spec: {where}.engine = {engine!r}; allowed: {', '.join(ENGINES)}")
    limits = table.get("limits", DEFAULT_OPTIONS.limits.name)
    if not isinstance(limits, str) or limits not in JOINT_LIMIT_PRESETS:
        raise error(f"spec: {where}.limits = {limits!r}; allowed: {', '.join(sorted(JOINT_LIMIT_PRESETS))}")
    mode = table.get("theta1_mode", DEFAULT_OPTIONS.theta1_mode)
    if not isinstance(mode, str) or mode not in THETA1_MODES:
        raise error(f"spec: {where}.theta1_mode = {mode!r}; allowed: {', '.join(THETA1_MODES)}")
    try:
        contact = parse_number(table.get("contact_angle", DEFAULT_OPTIONS.contact_angle))
    except ValueError as exc:
        raise error(f"spec: {where}.contact_angle = {exc}") from None
    options = {"limits": limits, "theta1_mode": mode, "contact_angle": contact}
    try:
        model_options(options)
    except ParameterError as exc:
        raise error(f"spec: {where}: {exc}") from None
    return grid, engine, options


def model_options(conventions: dict[str, Any]) -> ModelOptions:
    """The :class:`ModelOptions` of a spec's conventions (see :func:`parse_conventions`)."""
    return ModelOptions(
        limits=JointLimits.preset(conventions["limits"]),
        theta1_mode=conventions["theta1_mode"],
        contact_angle=conventions["contact_angle"],
    )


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
    refuse_renamed(sweep, "sweep.", SpecError, lead="spec: ")
    unknown = set(sweep) - _SWEEP_KEYS
    if unknown:
        raise SpecError(f"spec: unknown key sweep.{sorted(unknown)[0]}; allowed: {', '.join(sorted(_SWEEP_KEYS))}")
    for table, keys, allowed in (("fixed", fixed_raw, (*PARAM_KEYS, OBJECT_KEY)),
                                 ("axes", axes_raw, (*PARAM_KEYS, "grid", OBJECT_KEY))):  # fmt: skip
        unknown = set(keys) - set(allowed)
        if unknown:
            raise SpecError(f"spec: unknown key {table}.{sorted(unknown)[0]}; allowed: {', '.join(allowed)}")
    both = set(fixed_raw) & set(axes_raw)
    if both:
        raise SpecError(f"spec: {sorted(both)[0]} is both fixed and an axis")

    for key in ("name", "description"):
        if key in sweep and not isinstance(sweep[key], str):
            raise SpecError(f"spec: sweep.{key} = {sweep[key]!r} must be a string (got {type(sweep[key]).__name__})")
    grid, engine, conventions = parse_conventions(sweep, "sweep", SpecError)
    outputs = sweep.get("outputs", list(DEFAULT_OUTPUTS))
    if (
        not isinstance(outputs, list)
        or not outputs
        or any(not isinstance(o, str) or o not in OUTPUTS for o in outputs)
        or len(set(outputs)) != len(outputs)
    ):
        raise SpecError(
            f"spec: sweep.outputs = {outputs!r}; a non-empty list of distinct names from: {', '.join(OUTPUTS)}"
        )

    servo = None
    if "kp" in sweep:
        if "stability" not in outputs:
            raise SpecError("spec: sweep.kp is for the 'stability' output; add it to sweep.outputs")
        servo = _number("sweep.kp", sweep["kp"])
        if not BOUNDS["kp"].contains(servo):  # inf and 1e308*10 too, before any work
            raise SpecError(f"spec: sweep.kp = {servo:g} is outside the allowed range {BOUNDS['kp'].describe()} "
                        "(units of k2)")  # fmt: skip
    fixed: dict[str, Any] = {k: _number(f"fixed.{k}", v) for k, v in fixed_raw.items() if k != OBJECT_KEY}
    if OBJECT_KEY in fixed_raw:
        if not isinstance(fixed_raw[OBJECT_KEY], str) or not fixed_raw[OBJECT_KEY].strip():
            raise SpecError(f"spec: fixed.object = {fixed_raw[OBJECT_KEY]!r} must be an object (--object's text)")
        fixed[OBJECT_KEY] = fixed_raw[OBJECT_KEY].strip()
    axes = {k: _axis(k, v) for k, v in axes_raw.items()}
    finger_length = None
    if "finger_length" in sweep:
        from ..hands.units import finger_length_in_metres

        try:
            finger_length = finger_length_in_metres(sweep["finger_length"], "sweep.finger_length")
        except ParameterError as exc:
            raise SpecError(f"spec: sweep.finger_length = {sweep['finger_length']!r}: {exc}") from None
    spec = SweepSpec(
        name=str(sweep.get("name", "sweep")),
        engine=engine,
        outputs=tuple(outputs),
        options=conventions,
        fixed=fixed,
        axes=axes,
        grid=grid,
        kp=servo,
        finger_length=finger_length,
    )
    _check_size(spec)
    _check_model_ranges(spec)
    _check_objects(spec)
    return spec


def _check_objects(spec: SweepSpec) -> None:
    """Every object text a shape, before any work (names the key)."""
    where = f"axes.{OBJECT_KEY}" if OBJECT_KEY in spec.axes else f"fixed.{OBJECT_KEY}"
    for k, text in enumerate(spec.objects()):
        try:
            spec.shape(text)
        except ParameterError as exc:
            at = f"{where}[{k}]" if OBJECT_KEY in spec.axes else where
            if spec.finger_length is None and "length in SI" in str(exc):
                raise SpecError(f"spec: {at} = {text!r} has sizes in SI units; they need sweep.finger_length "
                                "(metres, or \"100mm\")") from None  # fmt: skip
            raise SpecError(f"spec: {at}: {exc}") from None


def _check_size(spec: SweepSpec) -> None:
    """Refuse, before anything is written, a sweep that would not fit in memory or time."""
    if spec.n_units > MAX_UNITS:
        raise SpecError(
            f"spec: the axes make {spec.n_units:,} units (geometries x grids); at most {MAX_UNITS:,}: split the sweep"
        )
    if spec.n_manipulation > MAX_MANIPULATION:
        raise SpecError(
            f"spec: the axes make {spec.n_manipulation:,} manipulation sets (kr x tr x k2 x mu) per geometry; "
            f"at most {MAX_MANIPULATION:,}"
        )
    est = spec.estimate()
    days = est["cpu_seconds"] / 86400
    if days > MAX_CPU_DAYS:
        raise SpecError(
            f"spec: the sweep would take about {days:,.0f} CPU-days ({spec.n_workspaces:,} workspaces on the "
            f"{spec.engine} engine); at most {MAX_CPU_DAYS:g}: split it or use a coarser grid"
        )
    memory = _physical_memory()
    if memory and est["unit_bytes"] > memory / 2:
        raise SpecError(
            f"spec: one unit would need about {est['unit_bytes'] / 2**30:,.1f} GiB "
            f"({spec.n_manipulation:,} manipulation sets on grid {max(spec.grids(), key=_n_poses)}), more than half "
            f"of this machine's {memory / 2**30:,.0f} GiB: use fewer kr/tr values per geometry"
        )


def _n_poses(grid: str) -> int:
    from ..grid import get_grid

    return get_grid(grid).n_poses


def _physical_memory() -> float:
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 0.0


def _check_model_ranges(spec: SweepSpec) -> None:
    """Every value within the model's allowed range, before any work (names the key)."""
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


def shipped_specs() -> dict[str, Path]:
    """The specs that ship with the package (the paper's studies), by name."""
    from importlib import resources

    folder = resources.files("handsynth").joinpath("data", "sweeps")
    return {Path(str(f)).stem: Path(str(f)) for f in folder.iterdir() if str(f).endswith(".toml")}


def find_spec(name_or_path: str | Path) -> Path:
    """A spec file: ``name_or_path`` itself if it exists, else a shipped spec of that name.

    ``paper-stiffness`` and ``paper-stiffness.toml`` both find the shipped file, so a user
    who installed the package needs no checkout of ``sweeps/``.
    """
    p = input_path(name_or_path, "spec", SpecError)
    if p.exists():
        return p
    shipped = shipped_specs()
    stem = p.name[: -len(".toml")] if p.name.endswith(".toml") else p.name
    if p.parent == Path(".") or p.parent == Path("sweeps"):
        if stem in shipped:
            return shipped[stem]
    raise SpecError(f"spec: {str(p)!r} is neither a file nor a shipped spec; shipped: {', '.join(sorted(shipped))}")


def load_spec(path: str | Path) -> SweepSpec:
    """Read and resolve a TOML spec file (or a shipped spec by name, see :func:`find_spec`)."""
    p = find_spec(path)
    data = read_toml(p, "spec", SpecError)
    return parse_spec(data)
