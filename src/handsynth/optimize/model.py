"""The optimization spec as data: its metrics, objectives and :class:`OptimizeSpec`.

Read from TOML by :mod:`handsynth.optimize.spec` (``parse_spec``, ``load_spec``), which also
documents the format; used by the runner, the evaluator and the report.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..design import HandDesign, ManipulationParams, ParameterError
from ..hands.hand import Finger, Hand
from ..sweep.spec import GEOMETRY_KEYS, MANIPULATION_KEYS, model_options

__all__ = ["OptimizeError", "OptimizeSpec", "Objective", "METRICS", "UNDER_METRICS", "TORQUE_METRICS",
           "STABILITY_METRICS", "MARGIN_METRICS", "AGGREGATES", "METHODS", "ACTUATIONS", "FINGER_KEYS",
           "REACH_METRICS", "MAX_BUDGET"]  # fmt: skip

METRICS = {
    "kinematic": "poses in the kinematic workspace",
    "fully_actuated": "poses in the fully actuated workspace",
    "under_actuated": "poses in the under-actuated workspace",
    "under_share": "under-actuated / fully actuated poses",
    "torque_max": "largest actuation torque over the under-actuated workspace (N m; NaN when it is empty)",
    "torque_p95": "95th percentile of the actuation torque over the under-actuated workspace (N m)",
    "torque_median": "median actuation torque over the under-actuated workspace (N m; Figure 9)",
    "stable": "under-actuated poses stable under force control (docs/model.md 'Stability'; NaN unless asked for)",
    "held": "under-actuated poses held by servos of stiffness optimize.kp k2 (kp > kp*; NaN unless asked for)",
    "force_margin_median": "median force margin over the under-actuated workspace, servos at "
    "optimize.kp (force control without it; 0 where a pose is not held; units of k2 / finger length)",
    "moment_margin_median": "median moment margin, as force_margin_median (units of k2)",
    "reached": "cells reached from the central grasp by servos of stiffness optimize.kp k2, on the grid extended "
    "at its own spacing while the set touches its bounds (docs/model.md M11, reach --method lattice; 0 where no "
    "upright pose is held)",
    "dexterous": "positions of the dexterous workspace (Merlet) for optimize.dexterous's orientation set: "
    "where every orientation with tilt <= T and |spin| <= S is reached (reach --dexterous)",
    "tilt_max": "largest tilt of the reached poses (deg, of the object's z axis from the palm normal)",
    "spin_range": "spin range of the reached poses (deg, largest minus smallest)",
}
"""What a design evaluation yields per case: objectives and constraints are made of these."""
MARGIN_METRICS = ("force_margin_median", "moment_margin_median")
"""Disturbance margins (docs/model.md S11-S12): objectives, or constraints ``>=`` (the worst case counts)."""
UNDER_METRICS = ("under_actuated", "under_share", "torque_max", "torque_p95", "torque_median", "stable", "held",
                 *MARGIN_METRICS, "reached", "dexterous", "tilt_max", "spin_range")  # fmt: skip
REACH_METRICS = ("reached", "dexterous", "tilt_max", "spin_range")
"""What the hand reaches without the grid's walls (docs/model.md M11), at ``optimize.kp``: the
servo stiffness is the constraint, as for ``held`` (a pose counts only where servos no stiffer
than it hold it). Six independent inputs and point contacts (the lattice's class); each costs a
lattice reach an evaluation (about 1 s on the paper grid), computed only for a spec that uses
one of them."""
STABILITY_METRICS = ("stable", "held", *MARGIN_METRICS)
"""Metrics that need the stability of every under-actuated pose (the design's engine; the
fast engine's kernels cost about 1.7 evaluations, 4.6 with the servo margins): computed
only for a spec whose objectives or constraints use them."""
TORQUE_METRICS = ("torque_max", "torque_p95", "torque_median")
AGGREGATES = ("mean", "min", "max")
METHODS = ("cma", "nsga2")
ACTUATIONS = ("under", "full")
FINGER_KEYS = ("gamma", "radius", "l", "d", "k2_scale", "kr_scale", "tr_scale")
MAX_BUDGET = 1_000_000
"""Most evaluations one run may ask for."""
_OPT_KEYS = {"name", "description", "grid", "limits", "theta1_mode", "contact_angle", "engine", "actuation",
             "method", "budget", "seed", "popsize", "restarts", "sigma0", "xtol", "hand",
             "kp", "dexterous", "finger_length"}  # fmt: skip
_TOP_KEYS = {"optimize", "variables", "fixed", "objective", "objectives", "constraints", "baseline", "start"}
_CONSTRAINT_KEYS = {*TORQUE_METRICS, *MARGIN_METRICS, "palm_diameter", "d_over_l", "linear"}
_DESIGN_NAMES = {"pr": "Pr", "l": "l", "or": "Or", "alpha": "alpha", "beta": "beta"}
_MANIP_NAMES = {"kr": "Kr", "tr": "Tr", "k2": "k2", "mu": "mu"}


class OptimizeError(ParameterError):
    """An optimization spec is malformed: the message names the key."""


@dataclass(frozen=True)
class Objective:
    """One objective: a metric, its sense, and how it is aggregated over its cases.

    Attributes
    ----------
    metric : str
        A key of :data:`METRICS`.
    sense : {"max", "min"}
    aggregate : {"mean", "min", "max"}
    cases : tuple of int
        Indices into :attr:`OptimizeSpec.cases`.
    name : str
        Column of the history (``obj_<name>``).
    """

    metric: str
    sense: str
    aggregate: str
    cases: tuple[int, ...]
    name: str

    def value(self, per_case: list[dict[str, float]]) -> float:
        """The aggregate of the metric over this objective's cases."""
        v = [per_case[k][self.metric] for k in self.cases]
        return float({"mean": np.mean, "min": np.min, "max": np.max}[self.aggregate](v))


@dataclass(frozen=True)
class OptimizeSpec:
    """A resolved optimization problem.

    Attributes
    ----------
    name, description : str
    grid, engine : str
    options : dict
        Model conventions (``limits``, ``theta1_mode``, ``contact_angle``).
    actuation : {"under", "full"}
    method : {"cma", "nsga2"}
    budget, seed : int
    popsize : int or None
        First population (None: the library's default).
    restarts : int
        CMA-ES restarts, each with twice the population (IPOP).
    sigma0 : float
        CMA-ES initial step, in units of each variable's range.
    xtol : float
        CMA-ES stops (and restarts) when its steps are below this share of each range.
    hand : Hand or None
        The general hand the variables modify (None: the paper's shorthand).
    variables : dict
        Name -> ``(lower, upper)``, in the spec's order.
    fixed : dict
        Name -> value (defaults and the hand file's shorthand included).
    cases : tuple of dict
        Parameter overrides of each case (``({},)`` when there are none).
    objectives : tuple of Objective
    torque_bounds : dict
        Metric -> largest allowed value (worst case over the cases).
    margin_bounds : dict
        Margin metric (:data:`MARGIN_METRICS`) -> smallest allowed value (worst case).
    linear : tuple of (str, tuple of float, float)
        ``(name, a, b)``: ``a . x <= b`` over the variables, every design-independent
        constraint (palm diameter, ``d/l``, ``linear``) in this form.
    baselines : tuple of (str, dict)
        Label and variable values.
    start : dict or None
        CMA-ES starting point (None: drawn from the seed).
    kp : float or None
        ``kp`` (units of ``k2``) of the ``held`` and reach metrics (:data:`REACH_METRICS`).
    dexterous : (float, float) or None
        ``(tilt, spin)`` (deg) of the ``dexterous`` metric's orientation set.
    identity : str
        Content hash of everything that decides an evaluation's results (not the seed or
        the budget): the key a resumed run checks.
    hand_actuation : Actuation or None
        The base hand file's ``[actuation]`` (couplings, ``kp``), written into ``best.toml``.
    hand_units : dict or None
        The base hand file's ``[units]``, written into ``best.toml``.
    """

    name: str
    description: str
    grid: str
    engine: str
    options: dict[str, Any]
    actuation: str
    method: str
    budget: int
    seed: int
    popsize: int | None
    restarts: int
    sigma0: float
    xtol: float
    hand: Hand | None
    variables: dict[str, tuple[float, float]]
    fixed: dict[str, float]
    cases: tuple[dict[str, float], ...]
    objectives: tuple[Objective, ...]
    torque_bounds: dict[str, float]
    linear: tuple[tuple[str, tuple[float, ...], float], ...]
    baselines: tuple[tuple[str, dict[str, float]], ...]
    start: dict[str, float] | None
    kp: float | None = None
    margin_bounds: dict[str, float] = field(default_factory=dict)
    dexterous: tuple[float, float] | None = None
    identity: str = field(default="", compare=False)
    hand_actuation: Any = None
    hand_units: dict[str, Any] | None = None
    objects: dict[str, Any] = field(default_factory=dict)
    """``object`` values (``[fixed]``, a case's) -> their shapes (issue 40 item 5)."""

    @property
    def needs_stability(self) -> bool:
        """Whether an objective or a constraint uses a metric of :data:`STABILITY_METRICS`."""
        return bool(self.margin_bounds) or any(o.metric in STABILITY_METRICS for o in self.objectives)

    @property
    def needs_reach(self) -> bool:
        """Whether an objective uses a metric of :data:`REACH_METRICS`."""
        return any(o.metric in REACH_METRICS for o in self.objectives)

    @property
    def needs_margins(self) -> bool:
        """Whether an objective or a constraint is a margin (:data:`MARGIN_METRICS`)."""
        return bool(self.margin_bounds) or any(o.metric in MARGIN_METRICS for o in self.objectives)

    # -- what a point means --------------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.variables)

    @property
    def lower(self) -> np.ndarray:
        return np.array([b[0] for b in self.variables.values()])

    @property
    def upper(self) -> np.ndarray:
        return np.array([b[1] for b in self.variables.values()])

    def point(self, x: np.ndarray) -> dict[str, float]:
        """Variable values of ``x`` in [0, 1]^n (the optimizers' scaled coordinates)."""
        x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
        v = self.lower + x * (self.upper - self.lower)
        return {k: float(round(val, 12)) for k, val in zip(self.names, v, strict=True)}

    def scaled(self, point: dict[str, float]) -> np.ndarray:
        """The inverse of :meth:`point`."""
        v = np.array([point[k] for k in self.names])
        return (v - self.lower) / (self.upper - self.lower)

    def linear_violation(self, point: dict[str, float]) -> dict[str, float]:
        """How far ``point`` lies outside each design-independent constraint (0 inside)."""
        x = np.array([point[k] for k in self.names])
        out: dict[str, float] = {}
        for name, a, b in self.linear:
            a_ = np.array(a)
            gap = float(a_ @ x - b) / max(float(np.linalg.norm(a_)), 1e-300)
            out[name] = max(out.get(name, 0.0), max(gap, 0.0))
        return out

    def values(self, point: dict[str, float], case: dict[str, float]) -> dict[str, float]:
        """Every parameter of one case of one design."""
        return {**self.fixed, **case, **point}

    def build(self, values: dict[str, float]) -> tuple[HandDesign | Hand, ManipulationParams]:
        """The hand and the manipulation parameters of a full set of values.

        Raises :class:`ParameterError` when the combination is impossible (an object that
        does not fit the palm, contacts the fingers cannot reach).
        """
        params = ManipulationParams(**{_MANIP_NAMES[k]: values[k] for k in MANIPULATION_KEYS})
        pad = values.get("tip_radius", 0.0)  # every finger's pad (docs/model.md "Pads")
        shape = self.objects[values["object"]] if values.get("object") else None
        if self.hand is None:
            design = HandDesign(**{_DESIGN_NAMES[k]: values[k] for k in GEOMETRY_KEYS})
            if shape is None and not pad:
                return design, params
            hand = Hand.from_design(design)
            hand = hand.with_object(shape) if shape is not None else hand  # the design's contact angles on it
            return (hand.with_pads(pad) if pad else hand), params
        fingers = []
        for i, f in enumerate(self.hand.fingers):
            keys = (*FINGER_KEYS, "tip_radius")
            changes = {k: values[f"finger{i + 1}.{k}"] for k in keys if f"finger{i + 1}.{k}" in values}
            if "tip_radius" in values:
                changes["tip_radius"] = pad
            fingers.append(Finger(**{**_finger_fields(f), **changes}))
        if shape is not None:  # the file's contacts' polar angles and heights on the object (O2)
            base = Hand(fingers=tuple(replace(f, tip_radius=0.0) for f in fingers), contacts=self.hand.contacts,
                        normals=self.hand.normals, object=self.hand.object, name=self.hand.name)  # fmt: skip
            hand = base.with_object(shape)
            return replace(hand, fingers=tuple(fingers)), params
        hand = Hand(fingers=tuple(fingers), contacts=self.hand.contacts, normals=self.hand.normals,
                    object=self.hand.object, name=self.hand.name)  # fmt: skip
        return hand, params

    def geometry_key(self, values: dict[str, float]) -> tuple[Any, ...]:
        """What decides the kinematics: cases that share it are evaluated in one call."""
        return tuple(sorted((k, v) for k, v in values.items() if k not in MANIPULATION_KEYS))

    def design_key(self, point: dict[str, float]) -> str:
        """A design's identity in the history: its variable values, to 12 digits."""
        text = json.dumps([f"{point[k]:.12g}" for k in self.names])
        return hashlib.sha1(text.encode()).hexdigest()[:16]

    def model_options(self):
        return model_options(self.options)


def _finger_fields(f: Finger) -> dict[str, Any]:
    """Every field a :class:`Finger` is made from (its ``offset`` too: a finger rebuilt from a
    subset lost the Barrett's knuckle and scored 0 kinematic poses)."""
    import dataclasses

    return {fl.name: getattr(f, fl.name) for fl in dataclasses.fields(f) if fl.init}
