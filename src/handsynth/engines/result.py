"""The result of a workspace evaluation, shared by every engine."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..design import HandDesign, ManipulationParams, ModelOptions, renamed_keywords
from ..grid import PoseGrid
from ..hands.hand import Hand

__all__ = ["Kinematics", "WorkspaceResult", "make_results", "register_presenter"]

_KINDS = ("kinematic", "fully_actuated", "under_actuated")

_PRESENTERS: dict[str, Callable[..., Any]] = {}
"""How a result is drawn (``plot``, ``figure``): the drawing lives above the engines (in
``report`` and ``viz``), which register it here (:func:`register_presenter`, called when
:mod:`handsynth` is imported), so that the engines never import what draws their results."""


def register_presenter(name: str, draw: Callable[..., Any]) -> None:
    """Make ``draw(result, *args)`` what :meth:`WorkspaceResult.plot` (``name = "plot"``) or
    :meth:`WorkspaceResult.figure` (``"figure"``) calls."""
    _PRESENTERS[name] = draw


def _presenter(name: str) -> Callable[..., Any]:
    try:
        return _PRESENTERS[name]
    except KeyError:  # only where handsynth/__init__ did not run, which Python never allows
        raise RuntimeError(f"no drawing registered for WorkspaceResult.{name}()") from None


@dataclass(frozen=True, eq=False)
class Kinematics:
    """What depends on the geometry only: the kinematic and fully actuated workspaces.

    Attributes
    ----------
    pose_index : (n_k,) int64 array
        Grid index of every kinematic pose, ascending.
    fully : (n_k,) bool array
        Pose in the fully actuated workspace (nonsingular ``J``).
    q : (n_k, 3, 3) array or None
        Joint angles (pose, finger, joint); None unless
        evaluated with ``detail=True``.
    kappa : (n_k,) array or None
        ``kappa(J^T)`` (§5.4), NaN where not fully actuated;
        None unless ``detail=True``. Computed on first access where the engine
        gave ``kappa_source`` as a function (the fast engine: it costs more than the
        evaluation itself), then kept.
    kappa_source : (n_k,) array or callable or None
        ``kappa`` itself, or the function without arguments that computes it.
    """

    pose_index: np.ndarray
    fully: np.ndarray
    q: np.ndarray | None = None
    kappa_source: np.ndarray | Callable[[], np.ndarray] | None = field(default=None, repr=False)
    _memo: dict = field(default_factory=dict, init=False, repr=False, compare=False)
    """What the results of every parameter set would otherwise compute again (counts, centroids)."""

    @property
    def kappa(self) -> np.ndarray | None:
        source = self.kappa_source
        if source is None or isinstance(source, np.ndarray):
            return source
        if "kappa" not in self._memo:
            kappa = np.asarray(source())
            kappa.flags.writeable = False
            self._memo["kappa"] = kappa
        return self._memo["kappa"]


@dataclass(frozen=True, eq=False, repr=False)
class WorkspaceResult:
    """Workspaces of one design and one set of manipulation parameters on one grid.

    Per-pose arrays are over the kinematic poses (``kinematics.pose_index``); use
    :meth:`mask` for a boolean array over the whole grid, :meth:`to_dataframe` for a table
    of the poses. Results compare by identity (they hold arrays): compare
    :meth:`counts` or the masks instead.

    Attributes
    ----------
    design : HandDesign
        The hand and object.
    params : ManipulationParams
        The manipulation parameters.
    grid : PoseGrid
        The pose grid.
    options : ModelOptions
        The conventions.
    engine : str
        Which engine computed it.
    kinematics : Kinematics
        Shared by every ``params`` of the same geometry.
    under : (n_k,) bool array
        Pose in the under-actuated workspace.
    torque : (n_k,) array
        Largest ``|aτ|`` of the six motors, on every fully actuated
        pose with nonsingular ``J_a``; NaN elsewhere.
    tau_a : (n_k, 6) array or None
        Actuation torques ``(aτ_11, aτ_12, ..., aτ_32)``,
        NaN where not solved; None unless ``detail=True``.
    det_Ja : (n_k,) array or None
        ``det J_a``, NaN where not fully actuated; None
        unless ``detail=True``.
    seconds : float
        Wall time of the evaluation (shared by all params of one call).
    """

    design: HandDesign | Hand
    params: ManipulationParams
    grid: PoseGrid
    options: ModelOptions
    engine: str
    kinematics: Kinematics
    under: np.ndarray
    torque: np.ndarray
    tau_a: np.ndarray | None = None
    det_Ja: np.ndarray | None = None
    seconds: float = field(default=0.0, compare=False)
    _memo: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # Counts and centroids are computed once and kept: the arrays must not change after.
        for a in (self.under, self.torque, self.tau_a, self.det_Ja, *vars(self.kinematics).values()):
            if isinstance(a, np.ndarray):
                a.flags.writeable = False

    def _memoized(self, key: str, compute):
        """``compute()`` once: kept on the shared kinematics when ``key`` depends on the
        geometry only (its name starts with ``k:``), else on this result."""
        memo = self.kinematics._memo if key.startswith("k:") else self._memo
        if key not in memo:
            memo[key] = compute()
        return memo[key]

    def __repr__(self) -> str:
        d, m = self.design, self.params
        hand = (
            f"Pr={d.Pr:g}, l={d.l:g}, Or={d.Or:g}, alpha={d.alpha:.4g}, beta={d.beta:.4g}"
            if isinstance(d, HandDesign)
            else f"hand={getattr(d, 'name', '?')!r}"
        )
        return (
            f"WorkspaceResult({hand}, "
            f"Kr={m.Kr:g}, Tr={m.Tr:g}, grid={self.grid.name!r}, engine={self.engine!r}, "
            f"kinematic={self.kinematic}, fully_actuated={self.fully_actuated}, under_actuated={self.under_actuated})"
        )

    # -- counts ------------------------------------------------------------------------
    @property
    def n_poses(self) -> int:
        return self.grid.n_poses

    @property
    def kinematic(self) -> int:
        """Size of the kinematic workspace (poses)."""
        return len(self.kinematics.pose_index)

    @property
    def fully_actuated(self) -> int:
        """Size of the fully actuated workspace (poses)."""
        return self._memoized("k:fully_actuated", lambda: int(self.kinematics.fully.sum()))

    @property
    def under_actuated(self) -> int:
        """Size of the under-actuated workspace (poses)."""
        return self._memoized("under_actuated", lambda: int(self.under.sum()))

    @property
    def under_share(self) -> float:
        """Under-actuated / fully actuated size (Table 3's last column, as a fraction)."""
        fa = self.fully_actuated
        return self.under_actuated / fa if fa else 0.0

    def counts(self) -> dict[str, int]:
        return {k: getattr(self, k) for k in _KINDS}

    # -- selections --------------------------------------------------------------------
    def _select(self, kind: str) -> np.ndarray:
        if kind == "kinematic":
            return np.ones(self.kinematic, dtype=bool)
        if kind == "fully_actuated":
            return self.kinematics.fully
        if kind == "under_actuated":
            return self.under
        raise ValueError(f"kind = {kind!r} is not one of: {', '.join(_KINDS)}")

    def pose_indices(self, kind: str = "under_actuated") -> np.ndarray:
        """Grid indices of the poses in a workspace, ``(n,)`` int64."""
        return self.kinematics.pose_index[self._select(kind)]

    def mask(self, kind: str = "under_actuated") -> np.ndarray:
        """Boolean mask over the whole grid, ``(n_poses,)``."""
        out = np.zeros(self.n_poses, dtype=bool)
        out[self.pose_indices(kind)] = True
        return out

    def centroid(self, kind: str = "under_actuated") -> np.ndarray:
        """Mean object position over the workspace's poses, ``(3,)``; NaN if empty."""
        key = f"centroid:{kind}" if kind == "under_actuated" else f"k:centroid:{kind}:{self.grid.n_orientations}"

        def compute() -> np.ndarray:
            pos = self._memoized(f"k:position:{self.grid.n_orientations}", self._position_of_pose)
            if kind != "kinematic":
                pos = np.compress(self._select(kind), pos)
            if len(pos) == 0:
                out = np.full(3, np.nan)
            else:  # poses a position holds, times the position (a gather of every pose's would cost 6x)
                weights = np.bincount(pos, minlength=len(self.grid.positions)).astype(np.float64)
                out = (weights @ self.grid.positions) / len(pos)
            out.flags.writeable = False
            return out

        return self._memoized(key, compute).copy()

    def _position_of_pose(self) -> np.ndarray:
        """The grid position of every kinematic pose, ``(n_k,)`` int64."""
        return self.kinematics.pose_index // self.grid.n_orientations

    def motor_torque(self) -> np.ndarray:
        """Largest ``|aτ|`` of the six motors at every under-actuated pose, ``(n_ua,)``.

        Its median over the workspace is Figure 9's "median motor torque".
        """
        return np.compress(self.under, self.torque)

    def positions_count(self, kind: str = "under_actuated") -> tuple[np.ndarray, np.ndarray]:
        """Positions reached and how many orientations reach each.

        Returns
        -------
        pos_index : (m,) int64 array
            Grid position indices, ascending.
        n_orient : (m,) int64 array
        """
        pos = self.pose_indices(kind) // self.grid.n_orientations
        return np.unique(pos, return_counts=True)

    @renamed_keywords
    def to_dataframe(self, stability: bool = False, kp: float | None = None):
        """One row per kinematic pose: where the object is, how the fingers hold it, and the
        three workspace flags.

        Needs a result evaluated with ``detail=True`` (the joint angles and torques). With
        ``stability`` (:meth:`stability`, docs/model.md "Stability"), also ``stable``,
        ``kp_star``, ``min_eigenvalue``, ``force_margin`` and ``moment_margin`` (force
        control) and, with ``kp``, ``held``, ``force_margin_servo`` and
        ``moment_margin_servo``: NaN (False) outside the under-actuated workspace.

        Returns
        -------
        pandas.DataFrame
            Columns ``pose`` (grid index), ``x, y, z`` (object centre, finger lengths),
            ``orientation`` (grid index), ``theta, phi, psi`` (tilt, its azimuth and spin,
            rad: ``R = T(theta, phi) Rz(psi)``, see :mod:`handsynth.grid`), the nine joint
            angles ``q{i}{j}`` (finger ``i``, joint ``j``, rad), the six actuation torques
            ``tau_a{i}{j}`` (``j`` = 1 joint-1 motor, 2 tendon; NaN where not solved), and
            the flags ``kinematic`` (all true), ``fully_actuated``, ``under_actuated``.
        """
        import pandas as pd

        from ..design import ParameterError

        kin = self.kinematics
        if kin.q is None or self.tau_a is None:
            raise ParameterError("to_dataframe needs a result evaluated with detail=True")
        g = self.grid
        idx = kin.pose_index
        pos = g.positions[idx // g.n_orientations]
        orient = idx % g.n_orientations
        theta, phi = g.directions
        data: dict[str, object] = {
            "pose": idx,
            "x": pos[:, 0],
            "y": pos[:, 1],
            "z": pos[:, 2],
            "orientation": orient,
            "theta": theta[orient // g.n_spin],
            "phi": phi[orient // g.n_spin],
            "psi": g.spins[orient % g.n_spin],
        }
        for i in range(3):
            for j in range(3):
                data[f"q{i + 1}{j + 1}"] = kin.q[:, i, j]
        for i in range(3):
            for j in range(2):
                data[f"tau_a{i + 1}{j + 1}"] = self.tau_a[:, 2 * i + j]
        data["kinematic"] = np.ones(len(idx), dtype=bool)
        data["fully_actuated"] = kin.fully
        data["under_actuated"] = self.under
        if stability:
            s = self.stability(kp, detail=True)
            ua = np.flatnonzero(self.under)
            cols = {"stable": s.stable, "kp_star": s.kp_star, "min_eigenvalue": s.min_eigenvalue,
                    "force_margin": s.force_margin, "moment_margin": s.moment_margin}  # fmt: skip
            if kp is not None:
                cols.update(held=s.held(kp), force_margin_servo=s.force_margin_servo,
                            moment_margin_servo=s.moment_margin_servo)  # fmt: skip
            for name, values in cols.items():
                full = np.zeros(len(idx), bool) if values.dtype == bool else np.full(len(idx), np.nan)
                full[ua] = values
                data[name] = full
        return pd.DataFrame(data)

    @renamed_keywords
    def stability(self, kp: float | None = None, detail: bool = False):
        """Holding properties of every under-actuated pose (docs/model.md "Stability"), in the
        order of ``kinematics.pose_index[under]``, by this result's engine (the reference
        :func:`handsynth.model.stability.grasp_stability`, or the fast engine's kernels: the same
        decisions, the same numbers to rounding); computed once per ``kp``
        (units of ``k2``; its margins) and kept.

        Parameters
        ----------
        kp : float, optional
            ``kp`` of the position-control margins (``Stability.force_margin_servo``, ...).
        detail : bool
            Also the smallest eigenvalue of ``H_r`` and its mode (the reference engine always
            gives them; the fast engine only when asked, a second eigenproblem per pose).

        Returns
        -------
        handsynth.model.stability.Stability
        """
        from ..model.kinematics import as_hand
        from ..model.stability import check_servo_stiffness, grasp_stability

        if kp is not None:
            kp = check_servo_stiffness(kp)
        idx = self.kinematics.pose_index[self.under]
        if self.engine == "fast":  # with pads, M9-M10 in the rolling kernel
            from .fast_stability import grasp_stability_fast

            key = f"stability:{kp!r}:{bool(detail)}"
            if not detail and f"stability:{kp!r}:True" in self._memo:
                key = f"stability:{kp!r}:True"
            return self._memoized(key, lambda: grasp_stability_fast(
                self.design, self.params, self.options, self.grid, idx, kp, detail))  # fmt: skip

        def compute():
            n_o = self.grid.n_orientations
            p, R = self.grid.positions[idx // n_o], self.grid.rotations[idx % n_o]
            if as_hand(self.design).has_pads:  # the contacts roll: M9-M10 (model.rolling)
                from ..model.rolling import rolling_stability

                return rolling_stability(self.design, self.params, self.options, p, R, kp)
            return grasp_stability(self.design, self.params, self.options, p, R, kp)

        return self._memoized(f"stability:{kp!r}", compute)

    def plot(self, path=None):
        """The position workspace in 3-D, like the paper's Figure 13 (a matplotlib ``Figure``;
        ``handsynth workspace --plot``): fully actuated positions as dots, under-actuated ones
        coloured by their orientations, the palm's circle. Written to ``path`` (.png, .pdf)
        when given. Drawn by :func:`handsynth.report.workspace_plot.plot_result`."""
        return _presenter("plot")(self, path)

    @renamed_keywords
    def figure(self, kp: float | None = None):
        """The browser views' Plotly figure (``--html``, the explorer; the viz extra): the
        cloud in 3-D with the hand at the richest position, the x-z section, and with
        ``kp`` (units of ``k2``) what servos of that stiffness hold. Drawn by
        :func:`handsynth.viz.figures.result_figure`."""
        return _presenter("figure")(self, kp)

    def _repr_html_(self) -> str:
        """A notebook's view: the design, the counts and, for a published design on the paper
        grid with the default conventions, the paper's counts beside them."""
        import html

        from ..hands.published import published_case

        d, m = self.design, self.params
        case, same = published_case(d, m)
        if self.grid.name != "paper" or self.options != ModelOptions():
            case = None
        hand = (f"Pr {d.Pr:g}, l {d.l:g}, Or {d.Or:g}, alpha {d.alpha:.4g}, beta {d.beta:.4g}"
                if isinstance(d, HandDesign) else f"general hand {getattr(d, 'name', '?')}")  # fmt: skip
        paper = {"fully_actuated": case.fa if case else None, "under_actuated": case.ua if case and same else None}
        rows = []
        for key, label in (("kinematic", "kinematic"), ("fully_actuated", "fully actuated"),
                           ("under_actuated", "under-actuated")):  # fmt: skip
            ours, ref = getattr(self, key), paper.get(key)
            extra = f"<td>{ref:,}</td><td>{(ours - ref) / ref:+.1%}</td>" if ref else ("<td></td><td></td>" if case
                                                                                   else "")  # fmt: skip
            rows.append(f"<tr><td>{label}</td><td>{ours:,}</td>{extra}</tr>")
        head = "<tr><th>workspace</th><th>poses</th>" + ("<th>paper</th><th>ours vs paper</th>" if case else "")
        note = f"<p>published design {html.escape(case.label)}</p>" if case else ""
        return (f"<div><p><b>WorkspaceResult</b>: {html.escape(hand)}; Kr {m.Kr:g}, Tr {m.Tr:g}, k2 {m.k2:g}, "
                f"mu {m.mu:g}; grid {html.escape(self.grid.name)} ({self.n_poses:,} poses), engine "
                f"{html.escape(self.engine)}</p><table>{head}</tr>{''.join(rows)}</table>{note}</div>")  # fmt: skip

    def summary(self) -> dict[str, object]:
        """Plain-data summary (counts, centroid, torques), for JSON and tables."""
        mt = self.motor_torque()
        largest = float(mt.max()) if len(mt) else float("nan")
        median = float(np.median(mt, overwrite_input=True)) if len(mt) else float("nan")  # mt is our copy
        return {
            **self.counts(),
            "poses": self.n_poses,
            "under_share": self.under_share,
            "centroid_x": float(self.centroid()[0]),
            "centroid_z": float(self.centroid()[2]),
            "torque_median": median,
            "torque_max": largest,
        }


def make_results(
    engine: str,
    design: HandDesign | Hand,
    params_list: list[ManipulationParams],
    grid: PoseGrid,
    options: ModelOptions,
    kinematics: Kinematics,
    under: list[np.ndarray],
    torque: list[np.ndarray],
    tau_a: list[np.ndarray] | None,
    det_Ja: list[np.ndarray] | None,
    seconds: float,
) -> list[WorkspaceResult]:
    """One :class:`WorkspaceResult` per parameter set, sharing ``kinematics``.

    ``under``, ``torque`` (and ``tau_a``, ``det_Ja`` unless None) hold one array per entry
    of ``params_list``.
    """
    return [
        WorkspaceResult(
            design=design,
            params=prm,
            grid=grid,
            options=options,
            engine=engine,
            kinematics=kinematics,
            under=under[m],
            torque=torque[m],
            tau_a=None if tau_a is None else tau_a[m],
            det_Ja=None if det_Ja is None else det_Ja[m],
            seconds=seconds,
        )
        for m, prm in enumerate(params_list)
    ]
