"""Optimization specs: which parameters to choose, within which bounds, for which objective.

A spec is TOML, with the conventions of sweep specs (:mod:`handsynth.sweep.spec`)::

    [optimize]
    name = "paper-table1-ua-continuous"
    grid = "paper"             # limits, theta1_mode, contact_angle, engine as in sweeps
    actuation = "under"        # under | full (full: only fully actuated metrics exist)
    method = "cma"             # cma (one objective) | nsga2 (two); default by the objectives
    budget = 600               # evaluations (designs asked for by the optimizer)
    seed = 1                   # --seed overrides
    # popsize, restarts (CMA-ES, IPOP), sigma0 and xtol (CMA-ES: first step and the step
    # below which it restarts, in units of each variable's range; 0.3 and 0.001)
    # hand = "ihy-general"     # start from a hand file or preset (general hands)
    # kp = 100                 # servo stiffness (units of k2) of held and the reach metrics
    # dexterous = { tilt = 20, spin = 15 }   # the dexterous metric's orientation set (deg)

    [variables]                # name = [lower, upper]
    pr = [1.0, 2.5]
    l = [0.3, 0.7]
    tr = [0.6, 1.2]

    [fixed]                    # parameters held at one value; the rest take the defaults
    or = 0.3                   # or object = "can-66x101mm" (issue 40: --object's texts; sizes
                               # in mm need optimize.finger_length or the hand file's [units])
    alpha = "pi/3"
    kr = 4

    [objective]                # one objective; [[objectives]] twice for a Pareto front
    maximize = "under_actuated"   # or minimize = "torque_max"; reached, dexterous, tilt_max,
                                  # spin_range: the lattice reach at optimize.kp (M11)
    aggregate = "mean"            # mean | min | max over the cases
    cases = { or = [0.2, 0.3] }   # optional: every combination of these values; a robust
                                  # objective over objects (aggregate = "min"):
                                  # cases = { object = ["ball-65mm", "can-66x101mm", "cube-50mm"] }

    [constraints]
    torque_max = 2.0           # largest actuation torque over the workspace <= (N m); also
                               # torque_p95, torque_median; the worst case counts
    force_margin_median = 5.0  # median disturbance margin >= (k2 / finger length; also
                               # moment_margin_median, k2), servos at optimize.kp
    palm_diameter = 2.0        # Pr <= (in finger lengths; general hands: 2 x the base radius)
    d_over_l = [0.4, 2.3]      # every finger's distal / proximal length in this range
    linear = [{ coefficients = { pr = 1, l = -1 }, lower = 0.5, upper = 1.5 }]

    [[baseline]]               # designs to compare with (evaluated in the same run)
    label = "grid best (Table 3)"
    pr = 1.25
    l = 0.5
    tr = 0.8

Parameter names are those of sweeps (``pr, l, or, alpha, beta, kr, tr, k2, mu``); with a
general hand (``hand`` pointing at a ``[[finger]]`` file) the geometry is the hand's and the
names are ``finger1.l``, ``finger2.gamma`` ... (``gamma, radius, l, d, k2_scale, kr_scale,
tr_scale``; the joint-axis type stays the file's). Every mistake is refused before any
work with :class:`OptimizeError`, naming the key.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from ..hands.handfile import HandFile

from .._version import __version__
from ..design import BOUNDS, HandDesign, ManipulationParams, ParameterError, refuse_renamed
from ..expr import parse_number
from ..hands.hand import Finger, Hand
from ..io import input_path, read_toml
from ..sweep.spec import (
    GEOMETRY_KEYS,
    MANIPULATION_KEYS,
    MAX_CPU_DAYS,
    PARAM_DEFAULTS,
    parse_conventions,
    workspace_cost,
)

__all__ = [
    "OptimizeError",
    "OptimizeSpec",
    "Objective",
    "load_spec",
    "parse_spec",
    "find_spec",
    "shipped_specs",
    "METRICS",
    "MAX_BUDGET",
]

from .model import (  # noqa: F401 - the spec's data model, re-exported where it always was
    _CONSTRAINT_KEYS,
    _DESIGN_NAMES,
    _MANIP_NAMES,
    _OPT_KEYS,
    _TOP_KEYS,
    ACTUATIONS,
    AGGREGATES,
    FINGER_KEYS,
    MARGIN_METRICS,
    MAX_BUDGET,
    METHODS,
    METRICS,
    REACH_METRICS,
    TORQUE_METRICS,
    UNDER_METRICS,
    Objective,
    OptimizeError,
    OptimizeSpec,
    _finger_fields,
)

OBJECT_KEY = "object"
"""The object a design holds (issue 40 item 5): ``[fixed] object = "can-66x101mm"``, or a robust
objective's cases, ``cases = { object = ["ball-65mm", "can-66x101mm", "cube-50mm"] }``; the
texts of ``--object``, sizes in mm through ``optimize.finger_length`` or the base hand's
``[units]``."""


def _number(where: str, value: Any) -> float:
    try:
        x = parse_number(value)
    except ValueError as exc:
        raise OptimizeError(f"spec: {where} = {exc}") from None
    if not math.isfinite(x):
        raise OptimizeError(f"spec: {where} = {x} must be finite")
    return x


def _integer(where: str, value: Any, lowest: int, highest: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not lowest <= value <= highest:
        raise OptimizeError(f"spec: {where} = {value!r} must be a whole number in [{lowest:,}, {highest:,}]")
    return value


def _flatten(table: dict[str, Any], where: str) -> dict[str, Any]:
    """``finger1.l`` (a TOML dotted key, a nested table) as one name."""
    out: dict[str, Any] = {}
    for k, v in table.items():
        if isinstance(v, dict) and k.startswith("finger"):
            for kk, vv in v.items():
                out[f"{k}.{kk}"] = vv
        else:
            out[k] = v
    return out


PAD_KEY = "tip_radius"
"""Every finger's pad radius (finger lengths, docs/model.md "Pads"): a variable or a fixed value
of any spec; ``fingerN.tip_radius`` one finger's, of a general hand's."""


def _allowed_names(hand: Hand | None) -> tuple[str, ...]:
    if hand is None:
        return GEOMETRY_KEYS + (PAD_KEY,) + MANIPULATION_KEYS
    per_finger = tuple(f"finger{i}.{k}" for i in (1, 2, 3) for k in (*FINGER_KEYS, PAD_KEY))
    return per_finger + (PAD_KEY,) + MANIPULATION_KEYS


def _check_known(name: str, where: str, allowed) -> None:
    """``name`` (at spec key ``where``) is one of the ``allowed`` parameters."""
    if not isinstance(name, str) or name not in allowed:
        raise OptimizeError(f"spec: unknown parameter {where}; allowed: {', '.join(allowed)}")


def _check_value(name: str, value: float, where: str) -> None:
    """One parameter's own allowed range (the model's), naming the key."""
    try:
        if name in _DESIGN_NAMES and name != "or":
            HandDesign(**{_DESIGN_NAMES[name]: value})
        elif name == "or":
            HandDesign(Pr=max(value, 1.0), Or=value)
        elif name in _MANIP_NAMES:
            ManipulationParams(**{_MANIP_NAMES[name]: value})
        elif name == PAD_KEY:
            Finger(gamma=0.0, radius=0.5, l=0.5, d=0.5, tip_radius=value)
        else:
            key = name.split(".", 1)[1]
            Finger(**{"gamma": 0.0, "radius": 0.5, "l": 0.5, "d": 0.5, key: value})
    except ParameterError as exc:
        raise OptimizeError(f"spec: {where}: {exc}") from None


def _load_base_hand(raw: Any, folder: Path) -> tuple[Hand | None, dict[str, float], str, HandFile]:
    """The ``hand`` key: a general hand, or a shorthand file's values (with its
    ``[manipulation]``'s, as defaults); its content hash; the file itself (its ``[actuation]``
    and ``[units]`` go into ``best.toml``)."""
    from ..hands.handfile import HandFileError, load_hand, presets

    if not isinstance(raw, str) or not raw.strip():
        raise OptimizeError(f"spec: optimize.hand = {raw!r} must be a hand file or a preset name")
    path = Path(raw) if Path(raw).is_absolute() else folder / raw
    target: str | Path = path if path.exists() else raw
    try:
        hf = load_hand(target)
    except HandFileError as exc:
        raise OptimizeError(f"spec: optimize.hand: {exc}") from None
    text = Path(str(path if path.exists() else presets()[raw])).read_text()
    digest = hashlib.sha1(text.encode()).hexdigest()[:16]
    if hf.limits is not None:
        raise OptimizeError(
            "spec: optimize.hand: a hand file with [limits] is not supported here; give the limits per finger"
        )
    # The file's [manipulation] (its Kr, Tr, k2, mu) stands in for the defaults, as on the command line.
    own = {k.lower(): v for k, v in (hf.manipulation or {}).items()}
    if isinstance(hf.hand, Hand):
        return hf.hand, own, digest, hf
    d = hf.hand
    return None, {"pr": d.Pr, "l": d.l, "or": d.Or, "alpha": d.alpha, "beta": d.beta, **own}, digest, hf


def parse_spec(data: dict[str, Any], folder: str | Path = ".") -> OptimizeSpec:
    """Validate and resolve a parsed TOML spec; :class:`OptimizeError` names the key.

    ``folder`` is where a relative ``optimize.hand`` path is looked up (the spec's own).
    """
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise OptimizeError(f"spec: unknown table {sorted(unknown)[0]!r}; allowed: {', '.join(sorted(_TOP_KEYS))}")
    for key in ("optimize", "variables", "fixed", "constraints", "start", "objective"):
        if key in data and not isinstance(data[key], dict):
            raise OptimizeError(f"spec: [{key}] must be a table")
    opt = data.get("optimize", {})
    refuse_renamed(opt, "optimize.", OptimizeError, lead="spec: ")
    bad = set(opt) - _OPT_KEYS
    if bad:
        raise OptimizeError(f"spec: unknown key optimize.{sorted(bad)[0]}; allowed: {', '.join(sorted(_OPT_KEYS))}")
    for key in ("name", "description", "actuation", "method"):
        if key in opt and not isinstance(opt[key], str):
            raise OptimizeError(f"spec: optimize.{key} = {opt[key]!r} must be a string")
    grid, engine, conventions = parse_conventions(opt, "optimize", OptimizeError)
    actuation = opt.get("actuation", "under")
    if not isinstance(actuation, str) or actuation not in ACTUATIONS:
        raise OptimizeError(f"spec: optimize.actuation = {actuation!r}; allowed: {', '.join(ACTUATIONS)}")

    hand, hand_values, hand_digest, hand_actuation, hand_units = (None, {}, "", None, None)
    if "hand" in opt:
        hand, hand_values, hand_digest, base = _load_base_hand(opt["hand"], Path(folder))
        hand_actuation, hand_units = base.actuation, base.units
    allowed = _allowed_names(hand)
    manip_only = "kr, tr, k2 (they do not change a fully actuated hand)"

    # -- variables ---------------------------------------------------------------------
    raw_vars = _flatten(data.get("variables", {}), "variables")
    if not raw_vars:
        raise OptimizeError("spec: [variables] is empty; give at least one parameter = [lower, upper]")
    variables: dict[str, tuple[float, float]] = {}
    for name, bounds in raw_vars.items():
        where = f"variables.{name}"
        _check_known(name, where, allowed)
        if not isinstance(bounds, list) or len(bounds) != 2:
            raise OptimizeError(f"spec: {where} = {bounds!r:.60} needs bounds [lower, upper]")
        lo, hi = _number(f"{where}[0]", bounds[0]), _number(f"{where}[1]", bounds[1])
        if not lo < hi:
            raise OptimizeError(f"spec: {where} = [{lo:g}, {hi:g}]: lower must be below upper")
        _check_value(name, lo, f"{where}[0]")
        _check_value(name, hi, f"{where}[1]")
        if actuation == "full" and name in ("kr", "tr", "k2"):
            raise OptimizeError(f"spec: {where}: actuation = 'full' has no {manip_only}")
        variables[name] = (lo, hi)

    # -- fixed -------------------------------------------------------------------------
    raw_fixed = _flatten(data.get("fixed", {}), "fixed")
    fixed: dict[str, float] = {k: v for k, v in PARAM_DEFAULTS.items() if k in allowed}
    fixed.update({k: v for k, v in hand_values.items() if k in allowed})
    if hand is not None:
        for i, f in enumerate(hand.fingers):
            fixed.update({f"finger{i + 1}.{k}": float(getattr(f, k)) for k in FINGER_KEYS})
            if f.tip_radius:  # a pad of the file's (kept out of the spec's identity where there is none)
                fixed[f"finger{i + 1}.{PAD_KEY}"] = float(f.tip_radius)
    objects: dict[str, Any] = {}
    finger_length = _finger_length(opt, hand_units)

    def object_value(value: Any, where: str) -> str:
        """An ``object`` value: a preset's name or ``KIND:KEY=VALUE,...`` (``--object``'s), its
        shape kept in ``objects``; sizes with units through the finger length."""
        from ..hands.objects import shape_from_spec
        from ..hands.units import length_to_finger_lengths

        if not isinstance(value, str) or not value.strip():
            raise OptimizeError(f"spec: {where} = {value!r} must be an object: a preset's name or KIND:KEY=VALUE,...")
        text = value.strip()
        try:
            objects[text] = shape_from_spec(text, lambda v, n: length_to_finger_lengths(v, finger_length, n))[0]
        except ParameterError as exc:
            if finger_length is None and "length in SI" in str(exc):
                raise OptimizeError(f"spec: {where} = {text!r} has sizes in SI units; they need the finger length: "
                                    "optimize.finger_length (metres, or \"100mm\") or a base hand file's [units] "
                                    "finger_length") from None  # fmt: skip
            raise OptimizeError(f"spec: {where}: {exc}") from None
        return text

    for name, value in raw_fixed.items():
        where = f"fixed.{name}"
        if name == OBJECT_KEY:
            fixed[name] = object_value(value, where)
            continue
        _check_known(name, where, allowed)
        if name in variables:
            raise OptimizeError(f"spec: {name} is both fixed and a variable")
        fixed[name] = _number(where, value)
        _check_value(name, fixed[name], where)
    for name in variables:
        fixed.pop(name, None)
    pads = {k for k in (*variables, *raw_fixed) if k.endswith(PAD_KEY)}
    if PAD_KEY in pads and len(pads) > 1:
        raise OptimizeError(f"spec: give {PAD_KEY} (every finger's pad) or fingerN.{PAD_KEY}, not both")

    # -- objectives and their cases ----------------------------------------------------
    if ("objective" in data) == ("objectives" in data):
        raise OptimizeError("spec: give [objective] (one) or [[objectives]] (a front of two), not both or neither")
    raw_objs = [data["objective"]] if "objective" in data else data["objectives"]
    if not isinstance(raw_objs, list) or not all(isinstance(o, dict) for o in raw_objs):
        raise OptimizeError("spec: [[objectives]] must be tables")
    where0 = "objective" if "objective" in data else "objectives"
    if where0 == "objectives" and len(raw_objs) != 2:
        raise OptimizeError(f"spec: [[objectives]] holds {len(raw_objs)}; a front needs exactly two")
    cases: list[dict[str, float]] = []
    objectives: list[Objective] = []
    for n, raw in enumerate(raw_objs):
        where = where0 if where0 == "objective" else f"objectives[{n}]"
        objectives.append(_objective(raw, where, cases, variables, raw_fixed, allowed, actuation, object_value))
    if not cases:
        cases.append({})
    names = [o.name for o in objectives]
    if len(set(names)) != len(names):
        raise OptimizeError(f"spec: two objectives are both named {names[0]!r}; give each a name")

    method = opt.get("method", "cma" if len(objectives) == 1 else "nsga2")
    if not isinstance(method, str) or method not in METHODS:
        raise OptimizeError(f"spec: optimize.method = {method!r}; allowed: {', '.join(METHODS)}")
    if (method == "cma") != (len(objectives) == 1):
        need = "one [objective]" if method == "cma" else "two [[objectives]]"
        raise OptimizeError(f"spec: optimize.method = {method!r} needs {need}")

    # -- constraints -------------------------------------------------------------------
    cons = data.get("constraints", {})
    bad = set(cons) - _CONSTRAINT_KEYS
    if bad:
        raise OptimizeError(
            f"spec: unknown key constraints.{sorted(bad)[0]}; allowed: {', '.join(sorted(_CONSTRAINT_KEYS))}"
        )
    torque_bounds = {}
    for key in TORQUE_METRICS:
        if key in cons:
            bound = _number(f"constraints.{key}", cons[key])
            if actuation == "full":
                raise OptimizeError(f"spec: constraints.{key}: a fully actuated spec has no actuation torques")
            if not bound > 0:
                raise OptimizeError(f"spec: constraints.{key} = {bound:g} must be > 0 (N m)")
            torque_bounds[key] = bound
    margin_bounds = {}
    for key in MARGIN_METRICS:
        if key in cons:
            bound = _number(f"constraints.{key}", cons[key])
            if actuation == "full":
                raise OptimizeError(f"spec: constraints.{key}: the margins are of the under-actuated workspace")
            if not bound > 0:
                raise OptimizeError(f"spec: constraints.{key} = {bound:g} must be > 0 (a margin of at least)")
            margin_bounds[key] = bound
    rows = _linear_rows(cons, variables, fixed, hand)

    budget = _integer("optimize.budget", opt.get("budget", 600), 1, MAX_BUDGET)
    seed = _integer("optimize.seed", opt.get("seed", 1), 0, 2**31 - 2)
    popsize = _integer("optimize.popsize", opt["popsize"], 4, 100_000) if "popsize" in opt else None
    restarts = _integer("optimize.restarts", opt.get("restarts", 9), 0, 1000)
    sigma0 = _number("optimize.sigma0", opt.get("sigma0", 0.3))
    if not 0 < sigma0 <= 1:
        raise OptimizeError(f"spec: optimize.sigma0 = {sigma0:g} must be in (0, 1] (a share of each range)")
    xtol = _number("optimize.xtol", opt.get("xtol", 1e-3))
    if not 0 < xtol < sigma0:
        raise OptimizeError(f"spec: optimize.xtol = {xtol:g} must be in (0, sigma0 = {sigma0:g})")
    servo = None
    if "kp" in opt:
        servo = _number("optimize.kp", opt["kp"])
        if not BOUNDS["kp"].contains(servo):  # inf and 1e308*10 too, before any work
            raise OptimizeError(f"spec: optimize.kp = {servo:g} is outside the allowed range {BOUNDS['kp'].describe()} "
                        "(units of k2)")  # fmt: skip
    for o in objectives:
        if o.metric in ("held", *REACH_METRICS) and servo is None:
            raise OptimizeError(f"spec: the objective {o.metric!r} needs optimize.kp = KP (units of k2): the servos "
                                "that hold the poses")  # fmt: skip
    dexterous = _dexterous(opt, objectives)
    if any(o.metric in REACH_METRICS for o in objectives):
        _check_reach_class(hand_actuation, variables, fixed)
    start = None
    if "start" in data:
        if method != "cma":
            raise OptimizeError("spec: [start] is for CMA-ES; NSGA-II draws its first population from the seed")
        start = _point(data["start"], "start", variables)

    baselines = []
    raw_base = data.get("baseline", [])
    if not isinstance(raw_base, list):
        raise OptimizeError("spec: [[baseline]] must be a list of tables")
    for n, raw in enumerate(raw_base):
        if not isinstance(raw, dict):
            raise OptimizeError(f"spec: baseline[{n}] must be a table")
        label = raw.get("label", f"baseline {n + 1}")
        if not isinstance(label, str):
            raise OptimizeError(f"spec: baseline[{n}].label = {label!r} must be a string")
        values = _point({k: v for k, v in raw.items() if k != "label"}, f"baseline[{n}]", variables)
        baselines.append((label, values))

    spec = OptimizeSpec(
        hand_actuation=hand_actuation,
        hand_units=hand_units,
        name=str(opt.get("name", "optimize")),
        description=str(opt.get("description", "")),
        grid=grid,
        engine=engine,
        options=conventions,
        actuation=actuation,
        method=method,
        budget=budget,
        seed=seed,
        popsize=popsize,
        restarts=restarts,
        sigma0=sigma0,
        xtol=xtol,
        hand=hand,
        variables=variables,
        fixed=fixed,
        cases=tuple(cases),
        objectives=tuple(objectives),
        torque_bounds=torque_bounds,
        linear=tuple(rows),
        baselines=tuple(baselines),
        start=start,
        kp=servo,
        margin_bounds=margin_bounds,
        dexterous=dexterous,
        objects=objects,
    )
    _check_cost(spec)
    ident = {"data": _without(data, ("budget", "seed")), "hand": hand_digest, "version": __version__}
    key = hashlib.sha1(json.dumps(ident, sort_keys=True, default=str).encode()).hexdigest()[:16]
    object.__setattr__(spec, "identity", key)
    return spec


def _dexterous(opt: dict[str, Any], objectives: list[Objective]) -> tuple[float, float] | None:
    """``optimize.dexterous = { tilt = T, spin = S }`` (deg): the ``dexterous`` metric's set."""
    uses = any(o.metric == "dexterous" for o in objectives)
    if "dexterous" not in opt:
        if uses:
            raise OptimizeError("spec: the objective 'dexterous' needs optimize.dexterous = { tilt = T, spin = S } "
                                "(deg): the orientations every counted position reaches")  # fmt: skip
        return None
    raw = opt["dexterous"]
    if not uses:
        raise OptimizeError("spec: optimize.dexterous is given but no objective is 'dexterous'")
    if not isinstance(raw, dict) or set(raw) != {"tilt", "spin"}:
        raise OptimizeError(f"spec: optimize.dexterous = {raw!r:.60} must be {{ tilt = T, spin = S }} (deg)")
    tilt, spin = _number("optimize.dexterous.tilt", raw["tilt"]), _number("optimize.dexterous.spin", raw["spin"])
    if not 0 <= tilt <= 180:
        raise OptimizeError(f"spec: optimize.dexterous.tilt = {tilt:g} is outside the allowed range [0, 180] (deg)")
    if not 0 <= spin <= 180:
        raise OptimizeError(f"spec: optimize.dexterous.spin = {spin:g} is outside the allowed range [0, 180] (deg)")
    return tilt, spin


def _check_reach_class(actuation: Any, variables: dict[str, Any], fixed: dict[str, float]) -> None:
    """The reach metrics are the lattice's (docs/model.md M11): six independent inputs and point
    contacts, refused otherwise with the reason."""
    if actuation is not None and not actuation.is_independent:
        raise OptimizeError("spec: the reach metrics (reached, dexterous, tilt_max, spin_range) need six independent "
                            "inputs; optimize.hand has couplings (its reach is sampled: handsynth reach --method "
                            "continuation)")  # fmt: skip
    pad = next((k for k in variables if k.endswith(PAD_KEY)), None) or next(
        (k for k, v in fixed.items() if k.endswith(PAD_KEY) and v), None)  # fmt: skip
    if pad is not None:
        raise OptimizeError(f"spec: the reach metrics need point contacts; {pad} gives the fingers pads, whose "
                            "state a pose does not fix (handsynth reach --method continuation)")  # fmt: skip


def _without(data: dict[str, Any], keys: tuple[str, ...]) -> dict[str, Any]:
    out = dict(data)
    out["optimize"] = {k: v for k, v in data.get("optimize", {}).items() if k not in keys}
    return out


def _point(raw: dict[str, Any], where: str, variables: dict[str, tuple[float, float]]) -> dict[str, float]:
    """Values of every variable, within the bounds (a baseline or a start)."""
    raw = _flatten(raw, where)
    extra = set(raw) - set(variables)
    if extra:
        raise OptimizeError(f"spec: {where}.{sorted(extra)[0]} is not a variable; variables: {', '.join(variables)}")
    missing = [k for k in variables if k not in raw]
    if missing:
        raise OptimizeError(f"spec: {where} gives no {missing[0]}: a point needs every variable")
    out = {}
    for k, (lo, hi) in variables.items():
        v = _number(f"{where}.{k}", raw[k])
        if not lo <= v <= hi:
            raise OptimizeError(f"spec: {where}.{k} = {v:g} lies outside the variable's bounds [{lo:g}, {hi:g}]")
        out[k] = v
    return out


def _slug(v: Any) -> str:
    """A case value in an objective's name: a number as ``:g``, an object's text in letters,
    digits and underscores."""
    if isinstance(v, str):
        return "_" + "".join(c if c.isalnum() else "_" for c in v).strip("_")
    return f"{v:g}"


def _finger_length(opt: dict[str, Any], hand_units: dict[str, Any] | None) -> float | None:
    """``optimize.finger_length`` (metres, or a length with its unit), else the base hand's
    ``[units] finger_length``, else None: the finger length an object's sizes in mm need."""
    from ..hands.units import finger_length_in_metres

    raw = opt.get("finger_length", (hand_units or {}).get("finger_length"))
    if raw is None:
        return None
    try:
        return finger_length_in_metres(raw, "optimize.finger_length")
    except ParameterError as exc:
        raise OptimizeError(f"spec: optimize.finger_length = {raw!r}: {exc}") from None


def _objective(raw, where, cases, variables, raw_fixed, allowed, actuation, object_value) -> Objective:
    bad = set(raw) - {"maximize", "minimize", "aggregate", "cases", "name"}
    if bad:
        raise OptimizeError(
            f"spec: unknown key {where}.{sorted(bad)[0]}; allowed: maximize, minimize, aggregate, cases, name"
        )
    if ("maximize" in raw) == ("minimize" in raw):
        raise OptimizeError(f"spec: {where} needs maximize = METRIC or minimize = METRIC (one of them)")
    sense = "max" if "maximize" in raw else "min"
    metric = raw.get("maximize", raw.get("minimize"))
    if not isinstance(metric, str) or metric not in METRICS:
        raise OptimizeError(f"spec: {where}.{sense}imize = {metric!r}; allowed: {', '.join(METRICS)}")
    if actuation == "full" and metric in UNDER_METRICS:
        raise OptimizeError(
            f"spec: {where}.{sense}imize = {metric!r} is not defined for a fully actuated hand (actuation = 'full'); "
            "allowed: kinematic, fully_actuated"
        )
    aggregate = raw.get("aggregate", "mean")
    if not isinstance(aggregate, str) or aggregate not in AGGREGATES:
        raise OptimizeError(f"spec: {where}.aggregate = {aggregate!r}; allowed: {', '.join(AGGREGATES)}")
    table = raw.get("cases", {})
    if not isinstance(table, dict):
        raise OptimizeError(f"spec: {where}.cases must be a table of lists, e.g. {{ or = [0.2, 0.3] }}")
    table = _flatten(table, f"{where}.cases")
    lists = {}
    for k, v in table.items():
        w = f"{where}.cases.{k}"
        if k == OBJECT_KEY:  # a robust objective over objects (issue 40 item 5)
            if k in raw_fixed:
                raise OptimizeError(f"spec: {k} is both fixed and a case ({w})")
            values = v if isinstance(v, list) else [v]
            if not values:
                raise OptimizeError(f"spec: {w} is empty")
            texts = [object_value(x, f"{w}[{i}]") for i, x in enumerate(values)]
            if len(set(texts)) != len(texts):
                raise OptimizeError(f"spec: {w} repeats a value")
            lists[k] = texts
            continue
        _check_known(k, w, allowed)
        if k in variables:
            raise OptimizeError(f"spec: {k} is both a variable and a case ({w})")
        if k in raw_fixed:
            raise OptimizeError(f"spec: {k} is both fixed and a case ({w})")
        values = v if isinstance(v, list) else [v]
        if not values:
            raise OptimizeError(f"spec: {w} is empty")
        nums = [_number(f"{w}[{i}]", x) for i, x in enumerate(values)]
        for i, x in enumerate(nums):
            _check_value(k, x, f"{w}[{i}]")
        if len(set(nums)) != len(nums):
            raise OptimizeError(f"spec: {w} repeats a value")
        lists[k] = nums
    own = [dict(zip(lists, combo, strict=True)) for combo in itertools.product(*lists.values())] or [{}]
    idx = []
    for case in own:
        if case not in cases:
            cases.append(case)
        idx.append(cases.index(case))
    name = raw.get("name")
    if name is None:
        name = metric if len(own) == 1 and not own[0] else f"{aggregate}_{metric}"
        if len(own) == 1 and own[0]:
            name = metric + "_at_" + "_".join(f"{k}{_slug(v)}" for k, v in own[0].items())
    if not isinstance(name, str) or not name.replace("_", "").isalnum():
        raise OptimizeError(f"spec: {where}.name = {name!r} must be letters, digits and underscores")
    return Objective(metric=metric, sense=sense, aggregate=aggregate, cases=tuple(idx), name=name)


def _linear_rows(cons, variables, fixed, hand) -> list[tuple[str, tuple[float, ...], float]]:
    """Every design-independent constraint as ``a . x <= b``; contradictions refused here."""
    names = list(variables)
    rows: list[tuple[str, tuple[float, ...], float]] = []

    def add(label: str, terms: dict[str, float], upper: float) -> None:
        """``sum terms[k] * value(k) <= upper``, the fixed values folded into the bound."""
        a = np.zeros(len(names))
        b = upper
        for k, c in terms.items():
            if k in variables:
                a[names.index(k)] += c
            else:
                b -= c * fixed[k]
        if not np.any(a):
            if b < -1e-12:
                raise OptimizeError(f"spec: constraints.{label} excludes every design (its parameters are fixed)")
            return
        rows.append((label, tuple(float(x) for x in a), float(b)))

    if "palm_diameter" in cons:
        dmax = _number("constraints.palm_diameter", cons["palm_diameter"])
        if not dmax > 0:
            raise OptimizeError(f"spec: constraints.palm_diameter = {dmax:g} must be > 0 (finger lengths)")
        if hand is None:
            add("palm_diameter", {"pr": 1.0}, dmax)
        else:
            for i in (1, 2, 3):
                add("palm_diameter", {f"finger{i}.radius": 2.0}, dmax)
    if "d_over_l" in cons:
        raw = cons["d_over_l"]
        if not isinstance(raw, list) or len(raw) != 2:
            raise OptimizeError(f"spec: constraints.d_over_l = {raw!r:.60} must be a range [lowest, highest]")
        lo, hi = _number("constraints.d_over_l[0]", raw[0]), _number("constraints.d_over_l[1]", raw[1])
        if not 0 <= lo <= hi:
            raise OptimizeError(f"spec: constraints.d_over_l = [{lo:g}, {hi:g}] must satisfy 0 <= lowest <= highest")
        if hand is None:  # d = 1 - l: lo <= (1 - l) / l <= hi
            add("d_over_l", {"l": 1.0 + lo}, 1.0)
            add("d_over_l", {"l": -(1.0 + hi)}, -1.0)
        else:
            for i in (1, 2, 3):
                add("d_over_l", {f"finger{i}.l": lo, f"finger{i}.d": -1.0}, 0.0)
                add("d_over_l", {f"finger{i}.d": 1.0, f"finger{i}.l": -hi}, 0.0)
    raw_lin = cons.get("linear", [])
    if not isinstance(raw_lin, list):
        raise OptimizeError("spec: constraints.linear must be a list of {coefficients, lower, upper}")
    for n, item in enumerate(raw_lin):
        where = f"linear[{n}]"
        if not isinstance(item, dict) or not isinstance(item.get("coefficients"), dict) or not item["coefficients"]:
            raise OptimizeError(f"spec: constraints.{where} needs coefficients = {{ variable = number, ... }}")
        bad = set(item) - {"coefficients", "lower", "upper"}
        if bad:
            raise OptimizeError(f"spec: unknown key constraints.{where}.{sorted(bad)[0]}; allowed: coefficients, "
                                "lower, upper")  # fmt: skip
        coeffs = _flatten(item["coefficients"], where)
        for k in coeffs:
            if k not in variables:
                raise OptimizeError(
                    f"spec: constraints.{where}.coefficients.{k} is not a variable; variables: {', '.join(names)}"
                )
        terms = {k: _number(f"constraints.{where}.coefficients.{k}", v) for k, v in coeffs.items()}
        if "lower" not in item and "upper" not in item:
            raise OptimizeError(f"spec: constraints.{where} needs lower, upper or both")
        lower = _number(f"constraints.{where}.lower", item["lower"]) if "lower" in item else None
        upper = _number(f"constraints.{where}.upper", item["upper"]) if "upper" in item else None
        if lower is not None and upper is not None and lower > upper:
            raise OptimizeError(f"spec: constraints.{where}: lower = {lower:g} is above upper = {upper:g}")
        if upper is not None:
            add(where, terms, upper)
        if lower is not None:
            add(where, {k: -c for k, c in terms.items()}, -lower)
    if rows:
        _check_feasible(rows, variables)
    return rows


def _check_feasible(rows, variables) -> None:
    """Refuse constraints that no point within the bounds satisfies together (a linear program)."""
    from scipy.optimize import linprog

    a = np.array([r[1] for r in rows])
    b = np.array([r[2] for r in rows])
    res = linprog(np.zeros(len(variables)), A_ub=a, b_ub=b, bounds=list(variables.values()), method="highs")
    if res.status == 2:
        labels = ", ".join(dict.fromkeys(r[0] for r in rows))
        raise OptimizeError(
            f"spec: constraints: no design within the variables' bounds satisfies {labels} together (contradictory)"
        )


def _check_cost(spec: OptimizeSpec) -> None:
    n_geo = len({spec.geometry_key(spec.values({}, c)) for c in spec.cases})
    seconds = spec.budget * n_geo * workspace_cost(spec.grid, spec.engine, len(spec.cases))
    if seconds / 86400 > MAX_CPU_DAYS:
        raise OptimizeError(
            f"spec: optimize.budget = {spec.budget:,} would take about {seconds / 86400:,.0f} CPU-days on the "
            f"{spec.engine} engine and grid {spec.grid}; at most {MAX_CPU_DAYS:g}: lower the budget or use a "
            "coarser grid"
        )


def shipped_specs() -> dict[str, Path]:
    """The optimization specs that ship with the package, by name."""
    from importlib import resources

    folder = resources.files("handsynth").joinpath("data", "optimize")
    return {Path(str(f)).stem: Path(str(f)) for f in folder.iterdir() if str(f).endswith(".toml")}


def find_spec(name_or_path: str | Path) -> Path:
    """A spec file: ``name_or_path`` itself if it exists, else a shipped spec of that name."""
    p = input_path(name_or_path, "spec", OptimizeError)
    if p.exists():
        return p
    shipped = shipped_specs()
    stem = p.name[: -len(".toml")] if p.name.endswith(".toml") else p.name
    if p.parent in (Path("."), Path("optimize")) and stem in shipped:
        return shipped[stem]
    raise OptimizeError(f"spec: {str(p)!r} is neither a file nor a shipped spec; shipped: {', '.join(sorted(shipped))}")


def load_spec(path: str | Path) -> OptimizeSpec:
    """Read and resolve a TOML spec file (or a shipped spec by name)."""
    p = find_spec(path)
    return parse_spec(read_toml(p, "spec", OptimizeError), folder=p.parent)
