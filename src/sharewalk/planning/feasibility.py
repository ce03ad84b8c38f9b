"""Feasibility check: the walker's footprint swept along a path keeps the clearance.

The walker follows the path with its rear-axle midpoint; its footprint is the disc of
:class:`sharewalk.models.WalkerGeometry` (radius ``footprint_radius``, centre
``footprint_offset`` ahead along the heading). At every path sample (at most
:attr:`PlannerParams.sample_spacing` apart, and at every piece joint) the disc's
clearance is its distance to the *true*, un-inflated obstacles and walls.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry.base import BaseGeometry

from ..geometry.path import Path, Piece
from ..models.walkers import WalkerGeometry

FloatArray = NDArray[np.float64]


def pose_clearance(blocked: BaseGeometry, x: ArrayLike, y: ArrayLike, theta: ArrayLike,
                   geometry: WalkerGeometry) -> FloatArray:
    """Clearance [m] from ``blocked`` of the footprint discs of walkers at poses
    ``(x, y, theta)`` [m, m, rad] (negative: overlap; a disc centre inside ``blocked``
    gives ``-footprint_radius``); ``+inf`` when nothing is blocked."""
    x = np.asarray(x, dtype=float)
    if blocked.is_empty:
        return np.full(x.shape, math.inf)
    cx = x + geometry.footprint_offset * np.cos(theta)
    cy = np.asarray(y, dtype=float) + geometry.footprint_offset * np.sin(theta)
    d = shapely.distance(blocked, shapely.points(cx, cy))
    return np.asarray(d, dtype=float) - geometry.footprint_radius


def footprint_clearance(blocked: BaseGeometry, path: Path, s: ArrayLike,
                        geometry: WalkerGeometry) -> FloatArray:
    """:func:`pose_clearance` of a walker on ``path`` at abscissae ``s`` [m]."""
    p = path.evaluate(s)
    return pose_clearance(blocked, p.x, p.y, p.theta, geometry)


@dataclass(frozen=True)
class Feasibility:
    """Outcome of :func:`check_path`.

    Attributes
    ----------
    s : (M,) array
        Checked abscissae [m].
    clearance : (M,) array
        Footprint clearance at ``s`` [m].
    required : (M,) array
        Clearance required at ``s`` [m].
    max_curvature : float
        ``max |c|`` over the checked pieces [1/m].
    curvature_ok : bool
        Whether ``max_curvature`` respects the bound.
    """

    s: FloatArray
    clearance: FloatArray
    required: FloatArray
    max_curvature: float
    curvature_ok: bool

    @property
    def clearance_ok(self) -> bool:
        return bool(np.all(self.clearance >= self.required))

    @property
    def ok(self) -> bool:
        return self.clearance_ok and self.curvature_ok

    @property
    def min_clearance(self) -> float:
        """Smallest clearance [m] (``inf`` without obstacles)."""
        return float(np.min(self.clearance)) if len(self.clearance) else math.inf

    def worst_per_piece(self, joints: FloatArray) -> dict[int, float]:
        """For each piece with a violation, the abscissa [m] of its worst sample;
        ``joints`` are the piece start abscissae (and the end)."""
        bad = np.flatnonzero(self.clearance < self.required)
        out: dict[int, tuple[float, float]] = {}
        for i in bad:
            k = int(np.clip(np.searchsorted(joints, self.s[i], side="right") - 1, 0, len(joints) - 2))
            deficit = float(self.required[i] - self.clearance[i])
            if k not in out or deficit > out[k][0]:
                out[k] = (deficit, float(self.s[i]))
        return {k: v[1] for k, v in out.items()}


def piece_joints(pieces: tuple[Piece, ...] | list[Piece]) -> FloatArray:
    """Abscissae [m] of the piece starts and of the path end."""
    return np.concatenate([[0.0], np.cumsum([p.length for p in pieces])])


def check_path(path: Path, blocked: BaseGeometry, geometry: WalkerGeometry, *, required: float,
               max_curvature: float, s_range: tuple[float, float] | None = None,
               relaxed_until: float = 0.0, relaxed_required: float | None = None) -> Feasibility:
    """Check clearance and curvature of ``path`` over ``s_range`` [m] (default: all).

    The footprint must keep ``required`` [m] of clearance from ``blocked``; for
    ``s < relaxed_until`` [m] only ``relaxed_required`` (a walker that starts closer to an
    obstacle than ``required`` must not get closer still). The curvature bound
    ``max_curvature`` [1/m] is checked on the pieces that overlap ``s_range``.
    """
    s_all = path.s_samples
    lo, hi = (0.0, path.length) if s_range is None else s_range
    s = s_all[(s_all >= lo - 1e-12) & (s_all <= hi + 1e-12)]
    clearance = footprint_clearance(blocked, path, s, geometry)
    req = np.full(len(s), float(required))
    if relaxed_required is not None and relaxed_until > 0:
        req[s < relaxed_until] = min(required, relaxed_required)
    joints = piece_joints(path.pieces)
    kmax = 0.0
    for k, p in enumerate(path.pieces):
        if joints[k + 1] > lo + 1e-12 and joints[k] < hi - 1e-12:
            kmax = max(kmax, abs(p.kappa0), abs(p.kappa0 + p.dkappa * p.length))
    return Feasibility(s=s, clearance=clearance, required=req, max_curvature=kmax,
                       curvature_ok=kmax <= max_curvature * (1.0 + 1e-6))
