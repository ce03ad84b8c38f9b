"""Clothoid fitting with comfort: a G1 spline through waypoints with optimized headings.

Between consecutive waypoints ``P_k``, ``P_{k+1}`` with headings ``theta_k``,
``theta_{k+1}`` lies the unique G1 Hermite clothoid of the ``Clothoids`` library
(Bertolazzi and Frego), whose curvature is affine in the arc length:
``c(u) = kappa0 + dkappa u`` on ``[0, L]``. Sharing the headings at the waypoints makes
the chain G1 (continuous position and heading; the curvature may jump at a waypoint).
The first heading is the walker's, the last is free (a goal) or imposed (a detour that
rejoins a path); the interior headings are chosen by optimization.

Comfort cost
------------
``J = sum_k int_0^{L_k} (c(u)^2 + w c'(u)^2) du``, in closed form per piece::

    int c^2  = kappa0^2 L + kappa0 dkappa L^2 + dkappa^2 L^3 / 3
    int c'^2 = dkappa^2 L

The first term is the bending energy; the second penalizes curvature changes. At a
constant speed ``v`` the lateral acceleration is ``a = v^2 c`` and the lateral jerk
``j = v^3 c'``, so ``v^3 J = int (a^2 + (tau)^2 j^2) dt`` with ``w = (tau v)^2``: the
cost is the integrated squared lateral acceleration plus jerk the user feels
(:attr:`PlannerParams.jerk_weight`).

Maximum curvature
-----------------
``|c|`` is affine on each piece, so its maximum is at a piece end; the bound
``|c| <= c_max`` becomes the smooth inequality constraints ``1 - (c_end / c_max)^2 >= 0``
at both ends of every piece, handled by SLSQP (scipy). Gradients exploit the chain
structure (piece ``k`` depends only on ``theta_k``, ``theta_{k+1}``): central finite
differences per piece cost four extra clothoid fits each, about 2 us apiece, all
evaluated in one vectorized batch.

Clearance
---------
Given a footprint clearance function and a required clearance per piece, the objective
adds ``CLEARANCE_PENALTY * int max(0, required - clearance)^2 ds`` over samples every
:data:`PENALTY_SPACING_M` (positions from :func:`sample_pieces`), so that the
optimized headings do not swing the spline into obstacles. The planner starts the
search from headings that already keep the clearance (:mod:`.waypoints`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..geometry.angles import wrap_angle
from ..geometry.path import Piece

FloatArray = NDArray[np.float64]

#: Headings may move at most this far [rad] from their initial (bisector) values.
HEADING_BOUND_RAD = math.pi / 2
_FD_STEP = 1e-6  # [rad]


@dataclass(frozen=True)
class HeadingFit:
    """Result of :func:`optimize_headings`.

    Attributes
    ----------
    headings : (K,) array
        Headings at the waypoints [rad].
    comfort_cost : float
        ``J`` of the module docstring [1/m].
    max_curvature : float
        ``max |c|`` over the spline [1/m].
    feasible : bool
        Whether ``max_curvature`` respects the bound.
    """

    headings: FloatArray
    comfort_cost: float
    max_curvature: float
    feasible: bool


def _curve():  # type: ignore[no-untyped-def]
    import Clothoids  # the library is used only while building

    return Clothoids.ClothoidCurve()


def hermite_terms(x0: FloatArray, y0: FloatArray, theta0: FloatArray, x1: FloatArray, y1: FloatArray,
                  theta1: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(kappa0, dkappa, length)`` [1/m, 1/m^2, m] of the G1 Hermite clothoids from the
    poses ``(x0, y0, theta0)`` to ``(x1, y1, theta1)`` [m, m, rad] (1-D arrays)."""
    n = len(x0)
    k0 = np.empty(n)
    dk = np.empty(n)
    length = np.empty(n)
    curve = _curve()
    build = curve.build_G1
    for k in range(n):
        build(float(x0[k]), float(y0[k]), float(theta0[k]), float(x1[k]), float(y1[k]), float(theta1[k]))
        length[k] = curve.length()
        k0[k] = curve.kappa(0.0)
        dk[k] = curve.theta_DD(0.0)
    return k0, dk, length


def piece_terms(points: FloatArray, headings: FloatArray,
                end_headings: FloatArray | None = None) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(kappa0, dkappa, length)`` [1/m, 1/m^2, m] of the G1 clothoids joining consecutive
    ``points`` (K x 2) [m] with ``headings`` (K,) [rad].

    With ``end_headings`` (K - 1,), piece ``k`` starts with ``headings[k]`` and ends with
    ``end_headings[k]`` (``headings`` then has K - 1 entries), which lets a finite
    difference perturb one end of every piece at once.
    """
    n = len(points) - 1
    end = headings[1:] if end_headings is None else end_headings
    return hermite_terms(points[:-1, 0], points[:-1, 1], headings[:n], points[1:, 0], points[1:, 1], end)


def fit_pieces(points: ArrayLike, headings: ArrayLike) -> list[Piece]:
    """The G1 clothoid pieces through ``points`` (K x 2) [m] with ``headings`` (K,) [rad]."""
    pts = np.asarray(points, dtype=float)
    th = np.asarray(headings, dtype=float)
    k0, dk, length = piece_terms(pts, th)
    if not np.all(np.isfinite(length) & (length > 0)):
        raise ValueError("the clothoid library could not join the waypoints")
    return [Piece(float(pts[k, 0]), float(pts[k, 1]), float(th[k]), float(k0[k]), float(dk[k]),
                  float(length[k])) for k in range(len(pts) - 1)]


def comfort_terms(kappa0: ArrayLike, dkappa: ArrayLike, length: ArrayLike, jerk_weight: float) -> FloatArray:
    """Per-piece comfort cost ``int (c^2 + w c'^2) du`` [1/m] in closed form."""
    k0 = np.asarray(kappa0, dtype=float)
    dk = np.asarray(dkappa, dtype=float)
    L = np.asarray(length, dtype=float)
    return k0 * k0 * L + k0 * dk * L * L + dk * dk * L**3 / 3.0 + jerk_weight * dk * dk * L


def comfort_cost(pieces: list[Piece] | tuple[Piece, ...], jerk_weight: float) -> float:
    """Comfort cost ``J`` [1/m] of a chain of clothoid pieces (module docstring)."""
    k0 = np.array([p.kappa0 for p in pieces])
    dk = np.array([p.dkappa for p in pieces])
    L = np.array([p.length for p in pieces])
    return float(np.sum(comfort_terms(k0, dk, L, jerk_weight)))


def max_abs_curvature(pieces: list[Piece] | tuple[Piece, ...]) -> float:
    """``max |c(s)|`` [1/m] of a chain of clothoid pieces (reached at a piece end)."""
    return max(max(abs(p.kappa0), abs(p.kappa0 + p.dkappa * p.length)) for p in pieces)


def naive_headings(points: ArrayLike, start_heading: float, end_heading: float | None = None) -> FloatArray:
    """Headings [rad] bisecting the chords at interior waypoints; the first is
    ``start_heading``, the last ``end_heading`` or the last chord's direction. The values
    are unwrapped so consecutive headings differ by less than pi from their chords."""
    pts = np.asarray(points, dtype=float)
    d = np.diff(pts, axis=0)
    chord = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    th = np.empty(len(pts))
    th[0] = chord[0] + float(wrap_angle(start_heading - chord[0]))
    th[1:-1] = 0.5 * (chord[:-1] + chord[1:])
    last = chord[-1]
    th[-1] = last if end_heading is None else last + float(wrap_angle(end_heading - last))
    return th


def sample_pieces(x0: FloatArray, y0: FloatArray, theta0: FloatArray, kappa0: FloatArray, dkappa: FloatArray,
                  length: FloatArray, n: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Poses ``(x, y, theta)`` [m, m, rad], each (P, n), at ``n`` equally spaced arc
    lengths along each of P clothoid pieces (vectorized; the position integrates the
    local arc chords, with an error below ``dkappa h^3`` per step ``h``)."""
    t = np.linspace(0.0, 1.0, n)
    u = length[:, None] * t[None, :]
    k0 = kappa0[:, None]
    half_dk = 0.5 * dkappa[:, None]
    th = theta0[:, None] + u * (k0 + half_dk * u)
    um = 0.5 * (u[:, 1:] + u[:, :-1])
    th_mid = theta0[:, None] + um * (k0 + half_dk * um)
    dth = th[:, 1:] - th[:, :-1]
    chord = (length / (n - 1))[:, None] * (1.0 - dth * dth / 24.0)
    zero = np.zeros((len(length), 1))
    x = x0[:, None] + np.concatenate([zero, np.cumsum(chord * np.cos(th_mid), axis=1)], axis=1)
    y = y0[:, None] + np.concatenate([zero, np.cumsum(chord * np.sin(th_mid), axis=1)], axis=1)
    return x, y, th


#: A footprint clearance function: ``(x, y, theta) -> clearance`` [m], vectorized.
ClearanceFn = Callable[[FloatArray, FloatArray, FloatArray], FloatArray]
#: Weight [1/m^4] of the clearance penalty ``int max(0, required - clearance)^2 ds``.
CLEARANCE_PENALTY = 1e4
#: Spacing [m] of the samples of the clearance penalty.
PENALTY_SPACING_M = 0.1


def optimize_headings(points: ArrayLike, start_heading: float, *, end_heading: float | None,
                      max_curvature: float, jerk_weight: float, initial: ArrayLike | None = None,
                      clearance: ClearanceFn | None = None, required: ArrayLike | None = None,
                      max_iterations: int = 100) -> HeadingFit:
    """Interior (and, without ``end_heading``, final) headings [rad] minimizing the
    comfort cost subject to ``|c| <= max_curvature`` [1/m] (SLSQP).

    The search starts from ``initial`` headings (default: :func:`naive_headings`); its
    first heading is replaced by ``start_heading`` and, if given, its last by
    ``end_heading``. With ``clearance`` (the footprint clearance of a pose, [m]) and
    ``required`` (one clearance [m] per piece), the objective adds
    ``CLEARANCE_PENALTY * int max(0, required - clearance)^2 ds`` so the headings keep
    the spline away from obstacles.

    Returns the best point found that respects the curvature bound, or, when none
    does, the one with the smallest curvature excess (``feasible`` is then ``False``).
    """
    pts = np.asarray(points, dtype=float)
    th0 = naive_headings(pts, start_heading, end_heading)
    if initial is not None:
        init = np.asarray(initial, dtype=float)
        th0[1:] = init[1:] if end_heading is None else np.r_[init[1:-1], th0[-1]]
    n_pieces = len(pts) - 1
    free = np.arange(1, len(pts) if end_heading is None else len(pts) - 1)
    cmax2 = max_curvature * max_curvature
    tol = 1e-6
    req = None if (clearance is None or required is None) else np.asarray(required, dtype=float)
    n_var = 5  # the headings, then each end of every piece moved by +h and -h
    starts = np.tile(pts[:-1], (n_var, 1))
    ends = np.tile(pts[1:], (n_var, 1))
    req_all = None if req is None else np.tile(req, n_var)

    def full(v: FloatArray) -> FloatArray:
        th = th0.copy()
        th[free] = v
        return th

    def piece_values(a: FloatArray, b: FloatArray, start: FloatArray, end: FloatArray,
                     r: FloatArray | None) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Per piece from ``a`` to ``b`` with end headings ``start``, ``end``: objective
        term, curvature at its start and at its end."""
        k0, dk, L = hermite_terms(a[:, 0], a[:, 1], start, b[:, 0], b[:, 1], end)
        j = comfort_terms(k0, dk, L, jerk_weight)
        if r is not None and clearance is not None:
            n = max(2, int(math.ceil(float(np.max(L)) / PENALTY_SPACING_M)) + 1)
            x, y, th = sample_pieces(a[:, 0], a[:, 1], start, k0, dk, L, n)
            deficit = np.maximum(0.0, r[:, None] - clearance(x, y, th))
            j = j + CLEARANCE_PENALTY * np.sum(deficit * deficit, axis=1) * L / (n - 1)
        return j, k0, k0 + dk * L

    best: dict[str, object] = {}

    def consider(th: FloatArray, j: FloatArray, ka: FloatArray, kb: FloatArray) -> None:
        excess = max(float(np.max(np.abs(ka))), float(np.max(np.abs(kb)))) - max_curvature
        merit = float(np.sum(j))
        feasible = excess <= tol * max_curvature
        key = (0.0, merit) if feasible else (1.0, excess)
        if "key" not in best or key < best["key"]:  # type: ignore[operator]
            best.update(key=key, th=th.copy(), kmax=excess + max_curvature, feasible=feasible)

    cache: dict[bytes, tuple[FloatArray, ...]] = {}

    def evaluate(v: FloatArray) -> tuple[FloatArray, ...]:
        """Objective terms and end curvatures of every piece and, by central differences,
        their derivatives with respect to the heading at each end of the piece (piece k
        depends only on theta_k and theta_{k+1}), in one vectorized batch."""
        key = np.asarray(v, dtype=float).tobytes()
        if key not in cache:
            th = full(v)
            start = np.tile(th[:-1], n_var)
            end = np.tile(th[1:], n_var)
            for block, (arr, sign) in enumerate(((start, 1.0), (start, -1.0), (end, 1.0), (end, -1.0)), start=1):
                arr[block * n_pieces:(block + 1) * n_pieces] += sign * _FD_STEP
            j, ka, kb = (q.reshape(n_var, n_pieces) for q in piece_values(starts, ends, start, end, req_all))
            consider(th, j[0], ka[0], kb[0])
            h2 = 2.0 * _FD_STEP
            cache.clear()
            cache[key] = (j[0], ka[0], kb[0], (j[1] - j[2]) / h2, (ka[1] - ka[2]) / h2, (kb[1] - kb[2]) / h2,
                          (j[3] - j[4]) / h2, (ka[3] - ka[4]) / h2, (kb[3] - kb[4]) / h2)
        return cache[key]

    def objective(v: FloatArray) -> float:
        return float(np.sum(evaluate(v)[0]))

    def objective_grad(v: FloatArray) -> FloatArray:
        _, _, _, dj0, _, _, dj1, _, _ = evaluate(v)
        g = np.zeros(len(pts))
        g[:-1] += dj0
        g[1:] += dj1
        return g[free]

    def constraints(v: FloatArray) -> FloatArray:
        _, ka, kb, *_ = evaluate(v)
        return 1.0 - np.concatenate([ka, kb]) ** 2 / cmax2

    def constraints_jac(v: FloatArray) -> FloatArray:
        _, ka, kb, _, dka0, dkb0, _, dka1, dkb1 = evaluate(v)
        jac = np.zeros((2 * n_pieces, len(pts)))
        rows = np.arange(n_pieces)
        jac[rows, rows] = -2.0 * ka * dka0 / cmax2
        jac[rows, rows + 1] = -2.0 * ka * dka1 / cmax2
        jac[n_pieces + rows, rows] = -2.0 * kb * dkb0 / cmax2
        jac[n_pieces + rows, rows + 1] = -2.0 * kb * dkb1 / cmax2
        return jac[:, free]

    if len(free):
        from scipy.optimize import minimize  # here only: importing scipy.optimize takes ~0.1-0.4 s

        v0 = th0[free]
        bounds = [(float(a - HEADING_BOUND_RAD), float(a + HEADING_BOUND_RAD)) for a in v0]
        minimize(objective, v0, jac=objective_grad, method="SLSQP", bounds=bounds,
                 constraints=[{"type": "ineq", "fun": constraints, "jac": constraints_jac}],
                 options={"maxiter": max_iterations, "ftol": 1e-7})
    else:
        j, ka, kb = piece_values(pts[:-1], pts[1:], th0[:-1], th0[1:], req)
        consider(th0, j, ka, kb)
    th_best = np.asarray(best["th"])
    k0, dk, L = piece_terms(pts, th_best)
    return HeadingFit(headings=th_best, comfort_cost=float(np.sum(comfort_terms(k0, dk, L, jerk_weight))),
                      max_curvature=float(best["kmax"]), feasible=bool(best["feasible"]))  # type: ignore[arg-type]
