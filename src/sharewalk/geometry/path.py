"""Planar paths parameterized by arc length: lines, circular arcs and clothoid splines.

A path (thesis §2.2.1) maps the curvilinear abscissa ``s`` [m] to a desired pose
``(x_d(s), y_d(s), theta_d(s))`` with curvature ``c(s) = d theta_d / ds`` [1/m].

Every path here is a chain of *clothoid pieces*: pieces whose curvature is affine in the
arc length (``theta(u) = theta0 + kappa0 u + dkappa u^2 / 2``). Lines (``kappa0 = dkappa =
0``) and arcs (``dkappa = 0``) are exact special cases; G1 clothoid splines through
waypoints are fitted with the ``Clothoids`` library (E. Bertolazzi's bindings), which is
used only while the path is built. The built path is then sampled into arrays (every
``spacing`` metres, and at every piece joint) and all evaluation and projection is
vectorized numpy over a batch of arc lengths or points, so the 7 ms control loop never
calls the library per walker per step.

Between two samples the heading and curvature are exact (the piece's own polynomials);
the position uses the chord of the local arc, with an error below ``kappa'^2 h^5`` (about
1e-9 m for a 2 cm spacing).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..kernels import as_batch
from . import sampled
from .angles import wrap_angle

FloatArray = NDArray[np.float64]

#: Default distance between path samples [m]. 2 cm keeps chord errors below 1e-6 m on
#: curvatures up to 2 1/m while a 50 m path needs only 2 500 samples.
DEFAULT_SPACING_M = 0.02
#: Most samples a path may have (bounds memory: a 100 km path at 2 cm).
MAX_SAMPLES = 5_000_000
#: Candidates of a projection this far apart along the path are different branches [m].
BRANCH_GAP_M = 0.5
#: Closer waypoints are treated as a mistake (they make tiny loops in a spline) [m].
MIN_WAYPOINT_GAP_M = 1e-3


class PathError(ValueError):
    """A path cannot be built from the given geometry."""


@dataclass(frozen=True)
class Piece:
    """A clothoid piece: start pose, initial curvature, curvature rate and length.

    Attributes
    ----------
    x0, y0 : float
        Start point [m].
    theta0 : float
        Start heading [rad].
    kappa0 : float
        Curvature at the start [1/m].
    dkappa : float
        Curvature derivative along the arc length [1/m^2] (0 for lines and arcs).
    length : float
        Arc length [m], > 0.
    """

    x0: float
    y0: float
    theta0: float
    kappa0: float
    dkappa: float
    length: float

    def theta(self, u: FloatArray) -> FloatArray:
        return self.theta0 + u * (self.kappa0 + 0.5 * self.dkappa * u)

    def end_pose(self) -> tuple[float, float, float]:
        x, y = self.points(np.array([self.length]))
        return float(x[0]), float(y[0]), float(self.theta(np.array([self.length]))[0])

    def points(self, u: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Positions at local arc lengths ``u`` [m] (exact for lines, arcs, clothoids)."""
        if self.dkappa == 0.0:
            # Chord of a circular arc: length u*sinc(kappa u / 2) along the mid heading.
            half = 0.5 * self.kappa0 * u
            chord = u * np.sinc(half / np.pi)
            mid = self.theta0 + half
            return self.x0 + chord * np.cos(mid), self.y0 + chord * np.sin(mid)
        import Clothoids  # only while building: the hot loop uses the sampled arrays

        curve = Clothoids.ClothoidCurve()
        curve.build(self.x0, self.y0, self.theta0, self.kappa0, self.dkappa, self.length)
        xy = np.array([curve.eval(float(ui)) for ui in u], dtype=float).reshape(-1, 2)
        return xy[:, 0], xy[:, 1]


class PathPoint(NamedTuple):
    """Path quantities at arc lengths ``s``: ``x_d``, ``y_d`` [m], ``theta_d`` [rad], the
    ``curvature`` c(s) [1/m] and its derivative ``curvature_rate`` dc/ds [1/m^2].

    ``kappa`` and ``dkappa`` are their former names (``kappa`` is a gain elsewhere)."""

    x: FloatArray
    y: FloatArray
    theta: FloatArray
    curvature: FloatArray
    curvature_rate: FloatArray

    @property
    def kappa(self) -> FloatArray:
        """Former name of :attr:`curvature`."""
        return self.curvature

    @property
    def dkappa(self) -> FloatArray:
        """Former name of :attr:`curvature_rate`."""
        return self.curvature_rate


class Projection(NamedTuple):
    """Closest point of a path to a query point (the static Frenet frame, §2.2.2).

    ``s`` [m] is the arc length of the closest point, ``l_y`` [m] the signed lateral
    coordinate (positive on the left of the path direction), ``l_x`` [m] the longitudinal
    offset (zero except beyond the path ends), ``distance`` [m] the Euclidean distance,
    and ``x_d``, ``y_d``, ``theta_d``, ``curvature`` the path quantities at ``s``: the
    names of the frame coordinates everywhere else (``FrameTerms``, the logs).

    ``l``, ``lx`` and ``kappa`` are their former names.
    """

    s: FloatArray
    l_y: FloatArray
    l_x: FloatArray
    distance: FloatArray
    x_d: FloatArray
    y_d: FloatArray
    theta_d: FloatArray
    curvature: FloatArray

    @property
    def l(self) -> FloatArray:  # noqa: E743
        """Former name of :attr:`l_y`."""
        return self.l_y

    @property
    def lx(self) -> FloatArray:
        """Former name of :attr:`l_x`."""
        return self.l_x

    @property
    def kappa(self) -> FloatArray:
        """Former name of :attr:`curvature`."""
        return self.curvature


class Path:
    """A G1 chain of clothoid pieces, sampled for fast vectorized evaluation.

    Build paths with :meth:`line`, :meth:`arc`, :meth:`from_pieces`,
    :meth:`clothoid_spline` or :meth:`from_waypoints`.
    """

    def __init__(self, pieces: Sequence[Piece], *, spacing: float = DEFAULT_SPACING_M,
                 waypoints: ArrayLike | None = None, g1_tolerance: float = 1e-6) -> None:
        if not pieces:
            raise PathError("a path needs at least one piece")
        if not (spacing > 0 and math.isfinite(spacing)):
            raise PathError(f"sample spacing must be a positive number of metres, got {spacing!r}")
        total = sum(p.length for p in pieces if math.isfinite(p.length))
        if total / spacing > MAX_SAMPLES:
            raise PathError(f"the path is {total:.4g} m long: more than {MAX_SAMPLES} samples at a "
                            f"{spacing:g} m spacing")
        for p in pieces:
            vals = (p.x0, p.y0, p.theta0, p.kappa0, p.dkappa, p.length)
            if not all(math.isfinite(v) for v in vals):
                raise PathError(f"non-finite piece {p}")
            if p.length <= 0:
                raise PathError(f"piece length must be > 0 m, got {p.length}")
        for a, b in zip(pieces[:-1], pieces[1:], strict=False):
            xe, ye, te = a.end_pose()
            if math.hypot(xe - b.x0, ye - b.y0) > 1e-6 or abs(wrap_angle(te - b.theta0)) > g1_tolerance:
                raise PathError("consecutive pieces must join with continuous position and heading (G1)")
        self.pieces: tuple[Piece, ...] = tuple(pieces)
        self.spacing = float(spacing)
        self.waypoints = None if waypoints is None else np.asarray(waypoints, dtype=float)
        #: optional clearance annotation ``(s_grid, clearance)`` [m] (:meth:`set_clearance`)
        self._clearance: tuple[FloatArray, FloatArray] | None = None
        self._sample()

    # ------------------------------------------------------------------ building
    def _sample(self) -> None:
        s_list, x_list, y_list, th_list, k_list, dk_list = [], [], [], [], [], []
        s_start = 0.0
        theta_offset = 0.0
        for idx, p in enumerate(self.pieces):
            n = max(1, int(math.ceil(p.length / self.spacing)))
            last = idx == len(self.pieces) - 1
            u = np.linspace(0.0, p.length, n + 1)
            if not last:
                u = u[:-1]
            x, y = p.points(u)
            th = p.theta(u)
            if idx > 0:
                # keep the sampled heading continuous (unwrapped) across piece joints
                prev = self.pieces[idx - 1]
                prev_end = float(prev.theta(np.array([prev.length]))[0]) + theta_offset
                theta_offset = prev_end - p.theta0 + float(wrap_angle(p.theta0 - prev_end))
                th = th + theta_offset
            s_list.append(s_start + u)
            x_list.append(x)
            y_list.append(y)
            th_list.append(th)
            k_list.append(p.kappa0 + p.dkappa * u)
            dk_list.append(np.full_like(u, p.dkappa))
            s_start += p.length
        self._s = np.concatenate(s_list)
        self._x = np.concatenate(x_list)
        self._y = np.concatenate(y_list)
        self._th = np.concatenate(th_list)
        self._k = np.concatenate(k_list)
        self._dk = np.concatenate(dk_list)
        self.length = float(s_start)
        self._s[-1] = self.length
        self._last = len(self._s) - 2
        self._kdtree = None  # built at the first global projection (scipy.spatial imports slowly)
        # segment chords for projection
        self._seg_dx = np.diff(self._x)
        self._seg_dy = np.diff(self._y)
        self._seg_len2 = np.maximum(self._seg_dx**2 + self._seg_dy**2, 1e-300)
        # one row per sample for evaluation with a single gather:
        # theta, kappa, dkappa, dkappa/2, kappa/2, dkappa/6, x, y
        self._table = np.column_stack([self._th, self._k, self._dk, 0.5 * self._dk, 0.5 * self._k,
                                       self._dk / 6.0, self._x, self._y])

    def _tree(self):  # type: ignore[no-untyped-def]
        """The k-d tree of the samples, for the global search of :meth:`project`."""
        if self._kdtree is None:
            from scipy.spatial import cKDTree

            self._kdtree = cKDTree(np.column_stack([self._x, self._y]))
        return self._kdtree

    @classmethod
    def line(cls, start: ArrayLike, end: ArrayLike, **kw: float) -> Path:
        """Straight segment from ``start`` to ``end`` [m]."""
        p0 = np.asarray(start, dtype=float)
        p1 = np.asarray(end, dtype=float)
        d = p1 - p0
        length = float(np.hypot(*d))
        if not length > 1e-9:
            raise PathError("a line needs two distinct points")
        piece = Piece(float(p0[0]), float(p0[1]), float(np.arctan2(d[1], d[0])), 0.0, 0.0, length)
        return cls([piece], waypoints=np.vstack([p0, p1]), **kw)

    @classmethod
    def arc(cls, center: ArrayLike, radius: float, start_angle: float, sweep: float,
            **kw: float) -> Path:
        """Circular arc of ``radius`` [m] about ``center``, from polar angle
        ``start_angle`` [rad] through ``sweep`` [rad] (positive: counter-clockwise)."""
        if not (radius > 0 and math.isfinite(radius)):
            raise PathError(f"arc radius must be > 0 m, got {radius!r}")
        if not (sweep != 0 and math.isfinite(sweep)):
            raise PathError("arc sweep must be a non-zero finite angle")
        c = np.asarray(center, dtype=float)
        direction = 1.0 if sweep > 0 else -1.0
        x0 = c[0] + radius * math.cos(start_angle)
        y0 = c[1] + radius * math.sin(start_angle)
        theta0 = start_angle + direction * math.pi / 2
        piece = Piece(float(x0), float(y0), float(wrap_angle(theta0)), direction / radius, 0.0,
                      abs(sweep) * radius)
        return cls([piece], **kw)

    @classmethod
    def from_pieces(cls, x0: float, y0: float, theta0: float,
                    pieces: Sequence[tuple[float, float, float]], **kw: float) -> Path:
        """Chain pieces given as ``(length, kappa0, dkappa)`` from the pose ``(x0, y0, theta0)``."""
        out = []
        x, y, th = float(x0), float(y0), float(theta0)
        for length, k0, dk in pieces:
            p = Piece(x, y, th, float(k0), float(dk), float(length))
            out.append(p)
            if not (p.length > 0):
                raise PathError(f"piece length must be > 0 m, got {length}")
            x, y, th = p.end_pose()
        return cls(out, **kw)

    @classmethod
    def clothoid_spline(cls, waypoints: ArrayLike, start_heading: float | None = None,
                        headings: ArrayLike | None = None, **kw: float) -> Path:
        """G1 clothoid spline through ``waypoints`` (N x 2, metres).

        The headings at the waypoints are those of the library's G1 spline
        (``ClothoidList.build_G1``, computed here by :func:`spline_headings`) unless
        ``headings`` [rad] are given; ``start_heading``
        [rad] imposes the heading at the first waypoint (the walker's current heading).
        """
        pts = _check_waypoints(waypoints)
        n = len(pts)
        _check_heading(start_heading)
        if headings is not None:
            th = np.array(headings, dtype=float)
            if th.shape != (n,) or not np.all(np.isfinite(th)):
                raise PathError(f"headings must be {n} finite angles")
        else:
            th = spline_headings(pts)
        if start_heading is not None:
            th[0] = start_heading
        import Clothoids

        pieces = []
        for k in range(n - 1):
            curve = Clothoids.ClothoidCurve()
            curve.build_G1(float(pts[k, 0]), float(pts[k, 1]), float(th[k]),
                           float(pts[k + 1, 0]), float(pts[k + 1, 1]), float(th[k + 1]))
            length = float(curve.length())
            if not (length > 0 and math.isfinite(length)):
                raise PathError(f"no clothoid joins waypoints {k} and {k + 1}")
            pieces.append(Piece(float(pts[k, 0]), float(pts[k, 1]), float(th[k]),
                                float(curve.kappa(0.0)), float(curve.theta_DD(0.0)), length))
        return cls(pieces, waypoints=pts, **kw)

    @classmethod
    def from_waypoints(cls, waypoints: ArrayLike, start_heading: float | None = None,
                       **kw: float) -> Path:
        """Two waypoints make a straight segment exactly (unless ``start_heading`` [rad]
        differs from its direction); more make the G1 clothoid spline."""
        pts = _check_waypoints(waypoints)
        _check_heading(start_heading)
        if len(pts) == 2:
            d = pts[1] - pts[0]
            direction = math.atan2(d[1], d[0])
            if start_heading is None or abs(float(wrap_angle(start_heading - direction))) < 1e-12:
                return cls.line(pts[0], pts[1], **kw)
        return cls.clothoid_spline(pts, start_heading=start_heading, **kw)

    # ---------------------------------------------------------------- evaluation
    @property
    def samples(self) -> PathPoint:
        """The sample arrays (x, y, theta, kappa, dkappa) at :attr:`s_samples`."""
        return PathPoint(self._x, self._y, self._th, self._k, self._dk)

    @property
    def s_samples(self) -> FloatArray:
        return self._s

    def evaluate(self, s: ArrayLike) -> PathPoint:
        """Path quantities at arc lengths ``s`` [m] (any shape; clamped to [0, L])."""
        return self.evaluate_clamped(np.minimum(np.maximum(np.asarray(s, dtype=float), 0.0), self.length))

    def evaluate_clamped(self, s: FloatArray) -> PathPoint:
        """:meth:`evaluate` for abscissae already in [0, L] (the control-loop fast path:
        the kernel :data:`sharewalk.geometry.sampled.evaluate`)."""
        s = np.asarray(s, dtype=float)
        if s.ndim == 1:
            return PathPoint(*sampled.evaluate(self._s, self._table, self._last, *as_batch(s)))
        out = sampled.evaluate(self._s, self._table, self._last, np.ascontiguousarray(s.reshape(-1)))
        return PathPoint(*(a.reshape(s.shape) for a in out))

    @property
    def arrays(self) -> tuple[FloatArray, FloatArray, int, float, float]:
        """``(s_samples, table, last, length, spacing)``: the sample arrays the kernels of
        :mod:`sharewalk.geometry.sampled` take (read-only by convention)."""
        return self._s, self._table, self._last, self.length, self.spacing

    def pose(self, s: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(x_d(s), y_d(s), theta_d(s))`` [m, m, rad]; ``theta_d`` is continuous in s."""
        p = self.evaluate(s)
        return p.x, p.y, p.theta

    def curvature(self, s: ArrayLike) -> FloatArray:
        """``c(s)`` [1/m]."""
        return self.evaluate(s).curvature

    def curvature_rate(self, s: ArrayLike) -> FloatArray:
        """``dc/ds(s)`` [1/m^2]."""
        return self.evaluate(s).curvature_rate

    def polyline(self, spacing: float | None = None) -> FloatArray:
        """Points along the path (M x 2) at most ``spacing`` [m] apart (default: samples)."""
        if spacing is None or spacing >= self.spacing:
            return np.column_stack([self._x, self._y])
        n = int(math.ceil(self.length / spacing)) + 1
        p = self.evaluate(np.linspace(0.0, self.length, n))
        return np.column_stack([p.x, p.y])

    # ------------------------------------------------------- clearance annotation
    def set_clearance(self, s_grid: ArrayLike | None, clearance: ArrayLike | None = None) -> None:
        """Annotate the path with a clearance profile: the free space [m] around the path
        point at arc lengths ``s_grid`` [m] (e.g. the distance to the nearest obstacle,
        :func:`sharewalk.sim.world.clearance_profile`); ``set_clearance(None)`` removes it.

        ``s_grid`` and ``clearance`` are 1-D of the same length (at least one point),
        ``s_grid`` finite, strictly increasing and within ``[0, L]``, ``clearance`` finite
        and ``>= 0``; otherwise :class:`PathError`. The arrays are copied. The annotation
        is read by :meth:`clearance_at` only: evaluation and projection ignore it."""
        if s_grid is None:
            if clearance is not None:
                raise PathError("a clearance profile needs its abscissae s_grid")
            self._clearance = None
            return
        s = np.array(s_grid, dtype=float)
        c = np.array(clearance, dtype=float)
        if s.ndim != 1 or c.ndim != 1:
            raise PathError(f"s_grid and clearance must be 1-D, got shapes {s.shape} and {c.shape}")
        if len(s) != len(c):
            raise PathError(f"s_grid and clearance must have the same length, got {len(s)} and {len(c)}")
        if len(s) == 0:
            raise PathError("a clearance profile needs at least one point")
        if not np.all(np.isfinite(s)):
            raise PathError("s_grid must be finite")
        if np.any(np.diff(s) <= 0.0):
            raise PathError("s_grid must be strictly increasing")
        if s[0] < 0.0 or s[-1] > self.length:
            raise PathError(f"s_grid must lie within [0, {self.length:g}] m, got [{s[0]:g}, {s[-1]:g}]")
        if not np.all(np.isfinite(c)):
            raise PathError("clearance must be finite")
        if np.any(c < 0.0):
            raise PathError("clearance must be >= 0 m")
        s.setflags(write=False)
        c.setflags(write=False)
        self._clearance = (s, c)

    @property
    def clearance(self) -> tuple[FloatArray, FloatArray] | None:
        """The clearance annotation ``(s_grid, clearance)`` [m] (read-only), or None."""
        return self._clearance

    def clearance_at(self, s: ArrayLike) -> FloatArray:
        """Clearance [m] at arc lengths ``s`` (any shape): linear interpolation of the
        profile of :meth:`set_clearance`, held constant beyond its ends; ``+inf``
        everywhere when the path has no profile. A NaN ``s`` gives NaN."""
        s = np.asarray(s, dtype=float)
        if self._clearance is None:
            return np.full(s.shape, np.inf)
        return np.interp(s, *self._clearance)

    # ---------------------------------------------------------------- projection
    def project(self, x: ArrayLike, y: ArrayLike, candidates: int = 16,
                newton_steps: int = 2, tie_tolerance: float = 1e-3) -> Projection:
        """Closest point of the path to the points ``(x, y)`` [m]: the static Frenet frame.

        Global search, then local refinement: the ``candidates`` nearest samples (k-d
        tree) each propose their two adjacent chords; the best chord projection is then
        refined by Newton steps on the exact curve. Near a sharp bend the candidates
        cover both branches, so the true closest branch is found.

        Candidates within ``tie_tolerance`` [m] of the closest distance count as ties,
        resolved towards the smallest ``s`` (the start of a closed path, not its end).

        At the curvature centre of an arc (Fig 2.6, ``1 - c(s) l = 0``) every arc point
        is equally close: the static frame is then ill-defined and this function returns
        one of them, so a small move of the walker can make ``s`` jump along the path.
        That is the singularity of (2.8); controllers use the dynamic frame of (2.10),
        whose ``s`` is integrated and never jumps.
        """
        px = np.asarray(x, dtype=float)
        py = np.asarray(y, dtype=float)
        shape = np.broadcast_shapes(px.shape, py.shape)
        px = np.broadcast_to(px, shape).ravel()
        py = np.broadcast_to(py, shape).ravel()
        if not (np.all(np.isfinite(px)) and np.all(np.isfinite(py))):
            raise ValueError("projection of a non-finite point")
        k = min(candidates, len(self._s))
        # the k-d tree's query is the search's cost: spread it over the cores for big batches
        _, idx = self._tree().query(np.column_stack([px, py]), k=k, workers=-1 if len(px) >= 2048 else 1)
        idx = np.ascontiguousarray(np.asarray(idx, dtype=np.int64).reshape(len(px), k))
        out = sampled.project_candidates(self._s, self._table, self._last, self.length, self.spacing,
                                         self._x, self._y, self._seg_dx, self._seg_dy, self._seg_len2,
                                         *as_batch(px, py), idx, float(tie_tolerance), BRANCH_GAP_M,
                                         int(newton_steps))
        return Projection(*(a.reshape(shape) for a in out))

    def project_near(self, x: ArrayLike, y: ArrayLike, s_guess: ArrayLike,
                     newton_steps: int = 2) -> Projection:
        """Closest point near a previous one: Newton refinement from ``s_guess`` only.

        Much cheaper than :meth:`project` and continuous in time, which suits tracking a
        walker that moves a few centimetres per step; it follows the local minimum of the
        distance, so callers re-run :meth:`project` now and then to catch a jump of the
        global closest point (a bend coming closer, the curvature-centre case).
        """
        shape = np.shape(x)
        if len(shape) == 1 and np.shape(y) == shape and np.shape(s_guess) == shape:
            out = sampled.project_near(self._s, self._table, self._last, self.length, self.spacing,
                                       *as_batch(x, y, s_guess), int(newton_steps))
            return Projection(*out)
        shape = np.broadcast_shapes(shape, np.shape(y), np.shape(s_guess))
        out = sampled.project_near(self._s, self._table, self._last, self.length, self.spacing,
                                   *as_batch(x, y, s_guess), int(newton_steps))
        return Projection(*(a.reshape(shape) for a in out))

    def track(self, x: ArrayLike, y: ArrayLike, previous: Projection, newton_steps: int = 2) -> Projection:
        """:meth:`project_near` from a previous projection (of 1-D points), reusing its
        path point: ``project_near(x, y, previous.s)`` with one path evaluation fewer, the
        same numbers (the simulator's static frame, tracked at every step)."""
        out = sampled.track(self._s, self._table, self._last, self.length, self.spacing,
                            *as_batch(x, y, previous.s, previous.x_d, previous.y_d, previous.theta_d,
                                      previous.curvature), int(newton_steps))
        return Projection(*out)

    def refine(self, x: FloatArray, y: FloatArray, s: FloatArray, steps: int = 2) -> FloatArray:
        """Newton refinement of closest-point arc lengths ``s`` near a first guess (the ``s``
        of :meth:`project_near`)."""
        return self.project_near(x, y, s, steps).s

    def __repr__(self) -> str:
        return f"Path(length={self.length:.3f} m, pieces={len(self.pieces)})"


def _check_waypoints(waypoints: ArrayLike) -> FloatArray:
    try:
        pts = np.asarray(waypoints, dtype=float)
    except (TypeError, ValueError) as exc:
        raise PathError(f"waypoints must be a list of [x, y] pairs: {exc}") from None
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise PathError("waypoints must be a list of [x, y] pairs")
    if len(pts) < 2:
        raise PathError(f"a path needs at least 2 waypoints, got {len(pts)}")
    if not np.all(np.isfinite(pts)):
        raise PathError("waypoints must be finite numbers")
    gaps = np.hypot(*np.diff(pts, axis=0).T)
    if np.any(gaps < MIN_WAYPOINT_GAP_M):
        k = int(np.argmax(gaps < MIN_WAYPOINT_GAP_M))
        raise PathError(f"waypoints {k} and {k + 1} coincide (closer than {MIN_WAYPOINT_GAP_M * 1000:g} mm)")
    return pts


def _check_heading(heading: float | None) -> None:
    if heading is not None and not math.isfinite(heading):
        raise PathError(f"the start heading must be a finite angle, got {heading!r}")


#: Halley iterations and tolerance of the three-point biarc (as in the ``Clothoids``
#: library's ``Biarc::build_3P``, so that the headings are the library's when it succeeds).
_BIARC_ITERATIONS = 10
_BIARC_TOLERANCE = 1e-10


def _biarc_energy(a: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``g(a) = sin a + a cos a`` and its first two derivatives."""
    s, c = np.sin(a), np.cos(a)
    ac = a * c
    return s + ac, 2.0 * c - a * s, -3.0 * s - ac


def three_point_headings(p0: FloatArray, p1: FloatArray, p2: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Headings [rad] at ``p0``, ``p1``, ``p2`` (each (K, 2)) of the minimum-energy biarcs
    through three points (X. Yang and G. Wang, "Planar point set fairing and fitting by
    arc splines", CAD 33, 2001), the guess of the ``Clothoids`` library's G1 spline.

    The two arcs ``p0 -> p1`` and ``p1 -> p2`` turn by ``2 a`` and ``2 b`` with ``a + b``
    the angle between the chords and ``g(a) / |p1 - p0| = g(b) / |p2 - p1|``,
    ``g(a) = sin a + a cos a``. The library solves this by at most ten Halley steps and
    *aborts the process* when they do not converge (about one random waypoint triple in
    six, mostly sharp turns); here the same steps are taken, and the triples where they do
    not converge are solved by bisection on ``[0, a + b]``, where ``g(a)/L_a - g(b)/L_b``
    changes sign, so a spline is always found.
    """
    da = p1 - p0
    db = p2 - p1
    la = np.hypot(da[:, 0], da[:, 1])
    lb = np.hypot(db[:, 0], db[:, 1])
    turn = np.arccos(np.clip((da[:, 0] * db[:, 0] + da[:, 1] * db[:, 1]) / (la * lb), -1.0, 1.0))
    at = la / (la + lb) * turn
    bt = lb / (la + lb) * turn
    delta = np.zeros_like(turn)
    found = np.zeros(turn.shape, dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(_BIARC_ITERATIONS):
            ga, gb = _biarc_energy(at + delta), _biarc_energy(bt - delta)
            f = ga[0] / la - gb[0] / lb
            df = ga[1] / la + gb[1] / lb
            ddf = ga[2] / la - gb[2] / lb
            h = (df * f) / (df * df - 0.5 * f * ddf)
            delta = np.where(found, delta, delta - h)
            found |= (np.abs(h) < _BIARC_TOLERANCE) & (np.abs(f) < _BIARC_TOLERANCE)
    a = at + delta
    if not found.all():
        a = np.where(found, a, _biarc_bisection(la, lb, turn))
    b = turn - a
    # +1 turning left, -1 turning right (a reversal, cross product 0, counts as left, as in the library)
    sign = np.where(da[:, 0] * db[:, 1] - da[:, 1] * db[:, 0] < 0.0, -1.0, 1.0)
    chord_a = np.arctan2(da[:, 1], da[:, 0])
    chord_b = np.arctan2(db[:, 1], db[:, 0])
    start = chord_a - sign * a
    middle = chord_b - sign * b
    end = chord_b + sign * b
    return start, middle, end


def _biarc_bisection(la: FloatArray, lb: FloatArray, turn: FloatArray) -> FloatArray:
    """Root ``a`` in ``[0, turn]`` of ``g(a)/la - g(turn - a)/lb`` by bisection (60 halvings)."""
    lo = np.zeros_like(turn)
    hi = turn.copy()
    f_lo = _biarc_energy(lo)[0] / la - _biarc_energy(turn - lo)[0] / lb
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        f_mid = _biarc_energy(mid)[0] / la - _biarc_energy(turn - mid)[0] / lb
        same = np.sign(f_mid) == np.sign(f_lo)
        lo = np.where(same, mid, lo)
        f_lo = np.where(same, f_mid, f_lo)
        hi = np.where(same, hi, mid)
    return 0.5 * (lo + hi)


def spline_headings(pts: FloatArray) -> FloatArray:
    """Headings [rad] at the waypoints (N x 2, N >= 2) of the G1 clothoid spline: the
    minimum-energy biarc of each consecutive triple gives the heading at its middle point,
    the first and last triples the end headings (the middle heading of the triple around
    the first point when the path is closed), as ``ClothoidList.build_G1`` does, in linear
    time and without a call that can abort the process."""
    n = len(pts)
    if n == 2:  # a straight segment
        return np.full(2, math.atan2(pts[1, 1] - pts[0, 1], pts[1, 0] - pts[0, 0]))
    start, middle, end = three_point_headings(pts[:-2], pts[1:-1], pts[2:])
    th = np.empty(n)
    th[1:-1] = middle
    if math.hypot(*(pts[0] - pts[-1])) < 1e-10:  # closed: the heading across the first point
        _, closing, _ = three_point_headings(pts[-2:-1], pts[:1], pts[1:2])
        th[0] = th[-1] = closing[0]
    else:
        th[0] = start[0]
        th[-1] = end[-1]
    return th
