"""Waypoint selection along a roadmap route: the cheapest chain of feasible clothoids.

The route from the roadmap is resampled into *nodes* every :data:`NODE_SPACING_M`, each
with the route's local direction as its heading (the walker's heading at the start).
A piece from node ``i`` to a later node ``j`` (at most :data:`MAX_PIECE_M` of route
apart) is the G1 clothoid between their poses; it is *feasible* when it respects the
curvature bound and its footprint keeps, at samples every :data:`CHECK_SPACING_M`,

    ``required_ij = max(min_clearance + FIELD_MARGIN_M,
    min(preferred_clearance, bottleneck_ij - BOTTLENECK_TOL_M))``,

where ``bottleneck_ij`` is the smallest footprint clearance of the route nodes it
replaces: where there is room the piece keeps the preferred clearance, in a door or a
narrow passage as much as the medial route itself. The waypoints are the nodes of the
cheapest chain of feasible pieces from the start to the goal (dynamic programming over
the nodes in route order), the cost of a piece being its comfort cost plus
:data:`PIECE_COST`, which breaks ties in favour of fewer waypoints. Such a chain is
comfortable and feasible by construction (to the accuracy of the distance field); the
heading optimization then only polishes it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .fitting import ClearanceFn, comfort_terms, hermite_terms, sample_pieces
from .params import PlannerParams

FloatArray = NDArray[np.float64]

#: Spacing [m] of the route nodes that are candidate waypoints.
NODE_SPACING_M = 0.5
#: Longest stretch of route [m] one clothoid piece may replace.
MAX_PIECE_M = 8.0
#: Half-width [m] of the route stretch whose chord gives a node's heading.
TANGENT_HALF_WINDOW_M = 0.5
#: Spacing [m] of the clearance samples of a candidate piece.
CHECK_SPACING_M = 0.1
#: Clearance [m] added to ``min_clearance`` for the error of the distance field and of
#: sampling, so that the exact check of the chosen path passes.
FIELD_MARGIN_M = 0.03
#: A piece may come this much [m] closer to obstacles than the route's bottleneck.
BOTTLENECK_TOL_M = 0.05
#: Cost [1/m] added per piece: among equally comfortable chains, the one with fewer
#: waypoints.
PIECE_COST = 1e-3
#: Clearance samples evaluated at once when the candidate pieces are checked (about
#: 50 MB of temporaries; the candidates of a long route are checked in chunks).
CHUNK_SAMPLES = 1 << 19


class NoChain(Exception):
    """No chain of feasible pieces joins the start and the goal; ``node`` is the last
    node reached and ``reason`` says what blocked the way on from it."""

    def __init__(self, node: int, point: FloatArray, reason: str) -> None:
        super().__init__(reason)
        self.node = node
        self.point = point
        self.reason = reason


@dataclass(frozen=True)
class Selection:
    """Chosen waypoints: ``indices`` into the nodes, their ``headings`` [rad] and the
    clearance each piece was required to keep, ``required`` [m]."""

    indices: NDArray[np.intp]
    headings: FloatArray
    required: FloatArray


def resample_route(route: FloatArray, spacing: float = NODE_SPACING_M) -> tuple[FloatArray, FloatArray]:
    """Nodes (M x 2) [m] equally spaced (at most ``spacing`` apart) along the polyline
    ``route``, its ends included, and their route abscissae (M,) [m]."""
    seg = np.hypot(*np.diff(route, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(s[-1])
    n = max(2, int(math.ceil(total / spacing)) + 1)
    t = np.linspace(0.0, total, n)
    return np.column_stack([np.interp(t, s, route[:, 0]), np.interp(t, s, route[:, 1])]), t


def route_headings(nodes: FloatArray, s: FloatArray, start_heading: float,
                   end_heading: float | None = None) -> FloatArray:
    """Headings [rad] of the nodes: the direction of the chord of the route stretch
    ``TANGENT_HALF_WINDOW_M`` either side (unwrapped), with the first replaced by
    ``start_heading`` and, if given, the last by ``end_heading``."""
    lo = np.interp(np.maximum(s - TANGENT_HALF_WINDOW_M, 0.0), s, np.arange(len(s)))
    hi = np.interp(np.minimum(s + TANGENT_HALF_WINDOW_M, s[-1]), s, np.arange(len(s)))
    idx = np.arange(len(s))

    def at(frac: FloatArray) -> FloatArray:
        return np.column_stack([np.interp(frac, idx, nodes[:, 0]), np.interp(frac, idx, nodes[:, 1])])

    d = at(hi) - at(lo)
    th = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    th[0] = th[0] + math.remainder(start_heading - th[0], 2 * math.pi)
    if end_heading is not None:
        th[-1] = th[-1] + math.remainder(end_heading - th[-1], 2 * math.pi)
    return th


def select_waypoints(nodes: FloatArray, headings: FloatArray, clearance: ClearanceFn,
                     params: PlannerParams) -> Selection:
    """The cheapest chain of feasible pieces from the first node to the last (module
    docstring). The first piece may keep less clearance if the start itself has less.

    Raises
    ------
    NoChain
        If the last node cannot be reached.
    """
    m = len(nodes)
    node_clear = clearance(nodes[:, 0], nodes[:, 1], headings)
    reach = max(1, int(round(MAX_PIECE_M / NODE_SPACING_M)))
    # every candidate piece (i, j), i < j <= i + reach (O(m reach) memory, not m^2: routes
    # across a large building have thousands of nodes)
    ii = np.repeat(np.arange(m, dtype=np.intp), reach)
    jj = ii + np.tile(np.arange(1, reach + 1, dtype=np.intp), m)
    keep = jj < m
    ii, jj = ii[keep], jj[keep]
    # (sorted by i, then j, which the dynamic programming below relies on)
    k0, dk, length = hermite_terms(nodes[ii, 0], nodes[ii, 1], headings[ii], nodes[jj, 0], nodes[jj, 1], headings[jj])
    curv_ok = (np.maximum(np.abs(k0), np.abs(k0 + dk * length)) <= params.max_curvature) & (length > 0)
    # required clearance: the route's bottleneck between i and j (running minima)
    window = np.full((m, reach + 1), math.inf)
    for d in range(min(reach, m - 1) + 1):
        window[:m - d, d] = node_clear[d:]
    bottleneck = np.minimum.accumulate(window, axis=1)[ii, jj - ii]
    required = np.maximum(params.min_clearance + FIELD_MARGIN_M,
                          np.minimum(params.preferred_clearance, bottleneck - BOTTLENECK_TOL_M))
    required = np.where(ii == 0, np.minimum(required, node_clear[0] - FIELD_MARGIN_M), required)
    feasible = curv_ok.copy()
    sel = np.flatnonzero(curv_ok)
    if len(sel):
        n = max(2, int(math.ceil(float(np.max(length[sel])) / CHECK_SPACING_M)) + 1)
        rows = max(1, CHUNK_SAMPLES // n)  # in chunks of rows: bounded memory, the same values
        for lo in range(0, len(sel), rows):
            part = sel[lo:lo + rows]
            x, y, th = sample_pieces(nodes[ii[part], 0], nodes[ii[part], 1], headings[ii[part]], k0[part], dk[part],
                                     length[part], n)
            feasible[part] = np.min(clearance(x, y, th), axis=1) >= required[part]
    piece_cost = comfort_terms(k0, dk, length, params.jerk_weight) + PIECE_COST
    # dynamic programming in route order (candidates are sorted by i)
    cost = np.full(m, math.inf)
    cost[0] = 0.0
    pred = np.full(m, -1, dtype=np.intp)
    req_in = np.zeros(m)
    reasons: dict[int, str] = {}
    bounds = np.searchsorted(ii, np.arange(m + 1))
    for i in range(m - 1):
        if not math.isfinite(cost[i]):
            continue
        c = np.arange(bounds[i], bounds[i + 1])
        good = c[feasible[c]]
        if not len(good):
            reasons[i] = ("every piece on from there turns more sharply than max_curvature" if not curv_ok[c].any()
                          else "every piece on from there within max_curvature comes closer to an obstacle "
                               "than the required clearance")
            continue
        total = cost[i] + piece_cost[good]
        better = total < cost[jj[good]]  # each later node appears once per i
        js = jj[good[better]]
        cost[js] = total[better]
        pred[js] = i
        req_in[js] = required[good[better]]
    if not math.isfinite(cost[-1]):
        last = int(np.max(np.flatnonzero(np.isfinite(cost))))
        raise NoChain(last, nodes[last], reasons.get(last, "no feasible piece leads on from there"))
    chain = [m - 1]
    while chain[-1] != 0:
        chain.append(int(pred[chain[-1]]))
    idx = np.array(chain[::-1], dtype=np.intp)
    return Selection(indices=idx, headings=headings[idx], required=req_in[idx[1:]])
