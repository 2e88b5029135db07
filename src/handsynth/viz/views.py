"""What the 3-D views show: a workspace reduced to its positions, and the hand at one pose of each.

The browser views (``handsynth workspace --html``, ``handsynth explore``) draw the position
workspace as a point cloud coloured by how many orientations are held at each position,
and the hand holding the object at a pose the user picks. :func:`workspace_views` computes
both from a :class:`~handsynth.engines.WorkspaceResult`: per kinematic position its
orientation counts in each workspace, one representative pose (an under-actuated one where
there is one, else fully actuated, else kinematic) and, at that pose, the fingers (base,
distal joint, tip), the contacts and the contact forces (the model's statics, eqs. 6-12;
under-actuated poses only).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..design import HandDesign, ManipulationParams, ModelOptions, renamed_keywords
from ..hands.hand import Hand

if TYPE_CHECKING:  # WorkspaceResult.figure draws with this module: no import back at run time
    from ..engines.result import WorkspaceResult

__all__ = ["KINDS", "WorkspaceViews", "workspace_views"]

KINDS = ("kinematic", "fully_actuated", "under_actuated")
"""The three workspaces, smallest last."""
LABELS = {"kinematic": "kinematic", "fully_actuated": "fully actuated", "under_actuated": "under-actuated"}


FINGER_COLOURS = ("#d62728", "#1f77b4", "#2ca02c")
"""Fingers 1, 2, 3 in every view (the workspace's hand, the moving view, the path figures):
red, blue, green."""


@dataclass(frozen=True, eq=False)
class WorkspaceViews:
    """A workspace as the views draw it (``m`` kinematic positions).

    Attributes
    ----------
    positions : (m, 3) array
        Object positions with at least one kinematic orientation (finger lengths).
    counts : dict of (m,) int arrays
        Orientations held at each position, per workspace (``KINDS``).
    totals : dict of int
        Poses in each workspace.
    pose : (m,) int array
        The representative pose (grid index) drawn for each position.
    pose_kind : (m,) int array
        Which workspace it lies in: 0 kinematic only, 1 fully actuated, 2 under-actuated.
    bases, joints, tips : (m, 3, 3) arrays
        Per position and finger: the base ``a_i``, distal joint ``b_i`` and tip ``c_i``.
    forces : (m, 3, 3) array
        Contact forces ``f_i`` on the object at the representative pose (N at ``k2``);
        NaN where it is not under-actuated.
    object_radius : float or None
        The sphere's radius (the paper's hands, and a general hand whose contacts lie on one
        sphere about the object's centre: a padded hand's), None otherwise (the contacts'
        triangle is drawn, or the shape).
    object_surface : ((v, 3), (t, 3)) arrays or None
        A hand holding a shape other than a sphere (issue 40): its surface mesh in the object
        frame (:meth:`~handsynth.hands.objects.Shape.surface_mesh`), drawn at each position's
        representative orientation ``rotations``.
    rotations : (m, 3, 3) array or None
        The representative poses' orientations (with ``object_surface``).
    torque : (n_ua,) array
        Largest motor torque at every under-actuated pose (N m), for the distribution.
    step : float
        Grid step in x and z (for the section).
    holding : dict or None
        With a servo stiffness (docs/model.md "Stability"): per position the under-actuated
        orientations ``stable`` under force control, ``held`` by servos of stiffness
        ``kp`` (``kp > kp*``, the stable ones among them) and ``under`` in all
        ((m,) int arrays), the median force ``margin`` (units of ``k2 / L``) of the held ones
        ((m,), NaN where none is held, or where ``margins`` is False: not computed), and
        ``kp``; None without.
    """

    positions: np.ndarray
    counts: dict[str, np.ndarray]
    totals: dict[str, int]
    pose: np.ndarray
    pose_kind: np.ndarray
    bases: np.ndarray
    joints: np.ndarray
    tips: np.ndarray
    forces: np.ndarray
    object_radius: float | None
    torque: np.ndarray
    step: float
    holding: dict | None = None
    object_surface: tuple[np.ndarray, np.ndarray] | None = None
    rotations: np.ndarray | None = None

    @property
    def n(self) -> int:
        return len(self.positions)

    def default_index(self) -> int:
        """The position drawn first: the one holding the most under-actuated orientations."""
        if self.n == 0:
            return -1
        order = np.lexsort((-self.counts["fully_actuated"], -self.counts["under_actuated"]))
        return int(order[0])

    def section(self) -> np.ndarray:
        """Indices of the positions in the x-z plane through the palm centre (|y| < step / 2)."""
        return np.flatnonzero(np.abs(self.positions[:, 1]) < self.step / 2)


@renamed_keywords
def object_sphere_radius(hand: Hand) -> float | None:
    """The object sphere's radius: the design's, or where a general hand's contacts lie on one
    sphere about the object's centre (a padded hand, issue 39 item 34: it was drawn as the
    contacts' triangle), that sphere's; None where they do not (the triangle is drawn)."""
    if hand.design is not None:
        return hand.design.ro
    r = np.linalg.norm(hand.contact_array, axis=1)
    return float(r.mean()) if np.ptp(r) <= 1e-9 * max(float(r.max()), 1.0) else None


def workspace_views(
    result: WorkspaceResult,
    hand: HandDesign | Hand,
    params: ManipulationParams,
    options: ModelOptions,
    kp: float | None = None,
    margins: bool = True,
) -> WorkspaceViews:
    """Reduce ``result`` to what the views draw; the statics only at one pose a position.

    Parameters
    ----------
    result : WorkspaceResult
        Any ``detail`` (the representative poses are recomputed with the reference
        functions, :func:`handsynth.interop.samples.pose_statics`).
    hand, params, options
        What ``result`` was evaluated for.
    kp : float, optional
        ``kp`` (units of ``k2``): also what the hand holds at each position (``holding``).
    margins : bool
        With ``kp``, also each position's median force margin (the servo margins
        cost about 2.7 evaluations more; the explorer leaves them out to stay quick).
    """
    from ..model.kinematics import as_hand
    from ..model.statics import pose_statics

    g = result.grid
    n_o = g.n_orientations
    kin_idx = result.pose_indices("kinematic")
    kind = np.zeros(len(kin_idx), dtype=np.int64)
    kind[result.kinematics.fully] = 1
    kind[result.under] = 2
    pos = kin_idx // n_o
    positions, inverse = np.unique(pos, return_inverse=True)
    m = len(positions)
    counts = {k: np.bincount(inverse, weights=(kind >= j), minlength=m).astype(np.int64) for j, k in enumerate(KINDS)}
    # The representative pose of each position: the first of its highest kind.
    order = np.lexsort((kin_idx, -kind, inverse))  # by position, best kind first, then grid order
    first = order[np.r_[0, np.flatnonzero(np.diff(inverse[order])) + 1]] if m else np.zeros(0, np.int64)
    pose = kin_idx[first]
    h = as_hand(hand)
    p = g.positions[pose // n_o]
    R = g.rotations[pose % n_o]
    st = pose_statics(h, params, options, p, R) if m else None
    bases = np.broadcast_to(h.bases, (m, 3, 3)).copy()
    joints = st["b"] if m else np.zeros((0, 3, 3))
    tips = st["t"] if m else np.zeros((0, 3, 3))  # the distal links' ends (a pad's centre)
    forces = np.where(st["under"][:, None, None], st["f"], np.nan) if m else np.zeros((0, 3, 3))
    radius = float(hand.Or / 2) if isinstance(hand, HandDesign) else object_sphere_radius(h)
    surface = None
    if h.object is not None and h.object.kind != "sphere":  # its shape, not a ball through the contacts
        radius, surface = None, h.object.surface_mesh()
    holding = None
    if kp is not None:
        holding = _holding(result, positions, kp, margins)
    return WorkspaceViews(
        holding=holding,
        positions=g.positions[positions],
        counts=counts,
        totals={k: int(getattr(result, k)) for k in KINDS},
        pose=pose,
        pose_kind=kind[first],
        bases=bases,
        joints=np.asarray(joints),
        tips=np.asarray(tips),
        forces=np.asarray(forces),
        object_radius=radius,
        torque=result.motor_torque(),
        step=float(g.step),
        object_surface=surface,
        rotations=R if surface is not None else None,
    )


def _holding(result: WorkspaceResult, positions: np.ndarray, kp: float, margins: bool = True) -> dict:
    """:attr:`WorkspaceViews.holding` from the result's stability (its engine's)."""
    s = result.stability(kp if margins else None)
    m = len(positions)
    where = np.searchsorted(positions, result.pose_indices("under_actuated") // result.grid.n_orientations)
    held = s.held(kp)
    margin = np.full(m, np.nan)
    if margins and held.any():  # the median of each position's held orientations
        k, fm = where[held], s.force_margin_servo[held]
        order = np.lexsort((fm, k))
        k, fm = k[order], fm[order]
        starts = np.r_[0, np.flatnonzero(np.diff(k)) + 1]
        ends = np.r_[starts[1:], len(k)]
        margin[k[starts]] = [float(np.median(fm[a:b])) for a, b in zip(starts, ends, strict=True)]
    return {
        "stable": np.bincount(where, weights=s.stable, minlength=m).astype(np.int64),
        "held": np.bincount(where, weights=held, minlength=m).astype(np.int64),
        "under": np.bincount(where, minlength=m).astype(np.int64),
        "margin": margin,
        "margins": bool(margins),
        "kp": float(kp),
    }
