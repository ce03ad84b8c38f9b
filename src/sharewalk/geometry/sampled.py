"""Evaluation and local projection on a path's sample arrays: the control loop's hot path.

A :class:`~sharewalk.geometry.path.Path` keeps its samples as arrays: the abscissae
``s_samples`` (n,) and one row per sample of ``table`` (n, 8): ``theta, c, c', c'/2, c/2,
c'/6, x, y``. Between two samples the heading and curvature are the piece's own
polynomials and the position follows the chord of the local arc
(:meth:`Path.evaluate_clamped`).

Each operation exists as a numpy reference (``*_reference``, a tuple of arrays) and as a
compiled kernel (:mod:`sharewalk.kernels`) that loops over the queries and returns one 2-D
array whose rows unpack as that tuple (one array crosses back to Python: returning eight
costs eight boxings); they agree to rounding (``tests/test_kernels.py``).

* :data:`evaluate`: path quantities at abscissae already in ``[0, L]``;
* :data:`project_near`: closest point near a previous one (Newton refinement from a guess,
  :meth:`Path.project_near`), with the static-frame coordinates at it;
* :func:`point` and :func:`wrap`: the scalar forms that other kernels call.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..kernels import jitable, kernel, prange

FloatArray = NDArray[np.float64]

_TWO_PI = 2.0 * math.pi
_BELOW_TWO_PI = float(np.nextafter(_TWO_PI, 0.0))
#: Newton steps of the local projection, where the denominator ``1 - c l`` is below this
#: the tangent step is taken (it cannot overshoot near the curvature centre).
NEWTON_MIN_DENOMINATOR = 0.2


# ------------------------------------------------------------------ scalar helpers
@jitable
def wrap(a: float) -> float:
    """:func:`~sharewalk.geometry.angles.wrap_angle` of one float (the same arithmetic)."""
    return math.pi - min(np.remainder(math.pi - a, _TWO_PI), _BELOW_TWO_PI)


@jitable
def locate(s_samples: FloatArray, last: int, s: float) -> int:
    """Index of the sample interval holding ``s``: ``min(searchsorted(s_samples, s,
    'right') - 1, last)`` (a NaN goes to the last interval, as numpy sorts it).

    The search starts where ``s`` would be on evenly spaced samples and walks a few
    samples from there (exact for a path of one piece, a sample or two off at piece
    joints), falling back to bisection: the same index, without ten bisection steps."""
    n = len(s_samples)
    if s != s:  # NaN: numpy's searchsorted puts it past the end
        return last
    if s < s_samples[0]:  # searchsorted gives 0, so the index is -1 (the last row), as in numpy
        return -1
    i = int(s * ((n - 1) / s_samples[n - 1])) if s < s_samples[n - 1] else n - 1
    i = min(max(i, 0), n - 1)
    for _ in range(_WALK):
        if s_samples[i] > s:
            i -= 1
        elif i + 1 < n and s_samples[i + 1] <= s:
            i += 1
        else:
            return min(i, last)
    lo, hi = 0, n
    while hi - lo > 1:  # s_samples[lo] <= s < s_samples[hi]
        mid = (lo + hi) // 2
        if s_samples[mid] <= s:
            lo = mid
        else:
            hi = mid
    return min(lo, last)


#: Samples :func:`locate` walks from its first guess before it bisects.
_WALK = 8


@jitable
def point(s_samples: FloatArray, table: FloatArray, last: int, s: float) -> tuple[float, float, float, float, float]:
    """``(x, y, theta, c, c')`` at one abscissa in ``[0, L]``."""
    i = locate(s_samples, last, s)
    h = s - s_samples[i]
    th0 = table[i, 0]
    k0 = table[i, 1]
    dk = table[i, 2]
    dtheta = h * (k0 + table[i, 3] * h)
    mid = th0 + h * (table[i, 4] + table[i, 5] * h)
    chord = h - h * dtheta * dtheta * (1.0 / 24.0)
    return (table[i, 6] + chord * math.cos(mid), table[i, 7] + chord * math.sin(mid), th0 + dtheta,
            k0 + dk * h, dk)


@jitable
def advance(s: float, s_dot: float, dt: float, length: float) -> float:
    """:func:`~sharewalk.geometry.frenet.advance_abscissa` of one abscissa: ``s + s_dot dt``
    clamped to ``[0, L]``, or ``s`` where that is not finite."""
    s_next = min(max(s + s_dot * dt, 0.0), length)
    return s_next if math.isfinite(s_next) else s


# ------------------------------------------------------------------ evaluate
def evaluate_reference(s_samples: FloatArray, table: FloatArray, last: int, s: FloatArray) -> tuple[FloatArray, ...]:
    """``(x, y, theta, c, c')`` at abscissae ``s`` (any shape) in ``[0, L]``: numpy."""
    i = np.minimum(np.searchsorted(s_samples, s, side="right") - 1, last)
    h = s - s_samples[i]
    row = table[i]
    th0, k0, dk = row[..., 0], row[..., 1], row[..., 2]
    dtheta = h * (k0 + row[..., 3] * h)
    mid = th0 + h * (row[..., 4] + row[..., 5] * h)
    chord = h - h * dtheta * dtheta * (1.0 / 24.0)  # chord of the local arc
    return (row[..., 6] + chord * np.cos(mid), row[..., 7] + chord * np.sin(mid), th0 + dtheta, k0 + dk * h, dk)


def _example_path() -> tuple[FloatArray, FloatArray, int]:
    s = np.linspace(0.0, 2.0, 101)
    k = 0.3 + 0.1 * s
    table = np.column_stack([0.3 * s + 0.05 * s**2, k, np.full_like(s, 0.1), np.full_like(s, 0.05), 0.5 * k,
                             np.full_like(s, 0.1 / 6.0), s, 0.1 * s**2])
    return s, table, len(s) - 2


def _evaluate_example() -> tuple[object, ...]:
    s, table, last = _example_path()
    return s, table, last, np.array([0.0, 0.5, 2.0])


@kernel("path.evaluate", evaluate_reference, example=_evaluate_example, parallel=True, batch_arg=3)
def evaluate(s_samples: FloatArray, table: FloatArray, last: int, s: FloatArray) -> tuple[FloatArray, ...]:
    n = len(s)
    out = np.empty((5, n))  # one array (one boxing) whose rows unpack as the reference's tuple
    for j in prange(n):
        out[0, j], out[1, j], out[2, j], out[3, j], out[4, j] = point(s_samples, table, last, s[j])
    return out


# ------------------------------------------------------------------ local projection
def project_near_reference(s_samples: FloatArray, table: FloatArray, last: int, length: float, spacing: float,
                           px: FloatArray, py: FloatArray, s: FloatArray, steps: int) -> tuple[FloatArray, ...]:
    """Newton refinement of the closest-point abscissae from ``s`` (``steps`` steps), then
    ``(s, l_y, l_x, distance, x_d, y_d, theta_d, c)`` there: numpy (1-D inputs)."""
    for _ in range(steps):
        x, y, th, c, _ = evaluate_reference(s_samples, table, last, np.minimum(np.maximum(s, 0.0), length))
        cs, sn = np.cos(th), np.sin(th)
        ex = px - x
        ey = py - y
        along = ex * cs + ey * sn
        lat = -ex * sn + ey * cs
        denom = 1.0 - c * lat
        ok = denom > NEWTON_MIN_DENOMINATOR
        step = np.where(ok, along / np.where(ok, denom, 1.0), along)
        step = np.clip(step, -spacing, spacing)
        s = np.clip(s + step, 0.0, length)
    x, y, th, c, _ = evaluate_reference(s_samples, table, last, np.minimum(np.maximum(s, 0.0), length))
    cs, sn = np.cos(th), np.sin(th)
    ex = px - x
    ey = py - y
    lx = np.where((s > 0.0) & (s < length), 0.0, ex * cs + ey * sn)
    return s, -ex * sn + ey * cs, lx, np.hypot(ex, ey), x, y, th, c


def track_reference(s_samples: FloatArray, table: FloatArray, last: int, length: float, spacing: float,
                    px: FloatArray, py: FloatArray, s: FloatArray, xd: FloatArray, yd: FloatArray, thd: FloatArray,
                    cd: FloatArray, steps: int) -> tuple[FloatArray, ...]:
    """:func:`project_near_reference` from a previous projection at ``s`` whose path point
    ``(xd, yd, thd, cd)`` the compiled form reuses (the reference evaluates it again)."""
    return project_near_reference(s_samples, table, last, length, spacing, px, py, s, steps)


def _track_example() -> tuple[object, ...]:
    args = _project_near_example()
    s, table, last = args[:3]
    xd, yd, thd, cd, _ = evaluate_reference(s, table, last, args[7])
    return (*args[:8], xd, yd, thd, cd, args[8])


@kernel("path.track", track_reference, example=_track_example, parallel=True, batch_arg=5)
def track(s_samples: FloatArray, table: FloatArray, last: int, length: float, spacing: float, px: FloatArray,
          py: FloatArray, s0: FloatArray, xd: FloatArray, yd: FloatArray, thd: FloatArray, cd: FloatArray,
          steps: int) -> FloatArray:
    n = len(px)
    out = np.empty((8, n))  # the rows of project_near
    for j in prange(n):
        (out[0, j], out[1, j], out[2, j], out[3, j], out[4, j], out[5, j], out[6, j],
         out[7, j]) = near_point_from(s_samples, table, last, length, spacing, px[j], py[j], s0[j], xd[j], yd[j],
                                      thd[j], cd[j], steps)
    return out


def _project_near_example() -> tuple[object, ...]:
    s, table, last = _example_path()
    return s, table, last, 2.0, 0.02, np.array([0.5, 1.0]), np.array([0.3, -0.2]), np.array([0.4, 1.1]), 2


@kernel("path.project_near", project_near_reference, example=_project_near_example, parallel=True,
        batch_arg=5)
def project_near(s_samples: FloatArray, table: FloatArray, last: int, length: float, spacing: float,
                 px: FloatArray, py: FloatArray, s0: FloatArray, steps: int) -> tuple[FloatArray, ...]:
    n = len(px)
    out = np.empty((8, n))  # rows: s, l_y, l_x, distance, x_d, y_d, theta_d, c
    for j in prange(n):
        (out[0, j], out[1, j], out[2, j], out[3, j], out[4, j], out[5, j], out[6, j],
         out[7, j]) = near_point(s_samples, table, last, length, spacing, px[j], py[j], s0[j], steps)
    return out


@jitable
def near_point(s_samples: FloatArray, table: FloatArray, last: int, length: float, spacing: float, px: float,
               py: float, s: float, steps: int) -> tuple[float, float, float, float, float, float, float, float]:
    """:func:`project_near_reference` for one point: ``(s, l_y, l_x, distance, x_d, y_d,
    theta_d, c)`` after ``steps`` Newton steps from ``s``."""
    x, y, th, c, _dk = point(s_samples, table, last, min(max(s, 0.0), length))
    return near_point_from(s_samples, table, last, length, spacing, px, py, s, x, y, th, c, steps)


@jitable
def near_point_from(s_samples: FloatArray, table: FloatArray, last: int, length: float, spacing: float, px: float,
                    py: float, s: float, x: float, y: float, th: float, c: float,
                    steps: int) -> tuple[float, float, float, float, float, float, float, float]:
    """:func:`near_point` given the path point ``(x, y, th, c)`` at the clamped ``s`` (a
    previous projection's: the same numbers, one path evaluation fewer)."""
    for step_number in range(steps):
        if step_number > 0:
            x, y, th, c, _dk = point(s_samples, table, last, min(max(s, 0.0), length))
        cs = math.cos(th)
        sn = math.sin(th)
        ex = px - x
        ey = py - y
        along = ex * cs + ey * sn
        lat = -ex * sn + ey * cs
        denom = 1.0 - c * lat
        step = along / denom if denom > NEWTON_MIN_DENOMINATOR else along
        # np.clip of a NaN is NaN; min/max would drop it
        step = step if step != step else min(max(step, -spacing), spacing)
        s = s + step
        s = s if s != s else min(max(s, 0.0), length)
    x, y, th, c, _dk = point(s_samples, table, last, s if s != s else min(max(s, 0.0), length))
    cs = math.cos(th)
    sn = math.sin(th)
    ex = px - x
    ey = py - y
    l_x = 0.0 if (s > 0.0 and s < length) else ex * cs + ey * sn
    return s, -ex * sn + ey * cs, l_x, math.hypot(ex, ey), x, y, th, c


# ------------------------------------------------------------------ global projection
def project_candidates_reference(s_samples: FloatArray, table: FloatArray, last: int, length: float,
                                 spacing: float, xs: FloatArray, ys: FloatArray, seg_dx: FloatArray,
                                 seg_dy: FloatArray, seg_len2: FloatArray, px: FloatArray, py: FloatArray,
                                 idx: NDArray[np.int64], tie_tolerance: float, branch_gap: float,
                                 steps: int) -> tuple[FloatArray, ...]:
    """The global projection of :meth:`Path.project` from its candidate samples ``idx``
    (B, k), the nearest samples of each point: each proposes its two adjacent chords, the
    closest chord point wins (ties within ``tie_tolerance`` go to the smallest ``s``
    more than ``branch_gap`` earlier), then :func:`project_near_reference` refines it.
    Returns the rows of :func:`project_near_reference`."""
    seg = np.concatenate([idx - 1, idx], axis=1)
    np.clip(seg, 0, last, out=seg)
    dx = px[:, None] - xs[seg]
    dy = py[:, None] - ys[seg]
    t = np.clip((dx * seg_dx[seg] + dy * seg_dy[seg]) / seg_len2[seg], 0.0, 1.0)
    ex = dx - t * seg_dx[seg]
    ey = dy - t * seg_dy[seg]
    d2 = ex * ex + ey * ey
    # among (nearly) equally close candidates take the earliest along the path, so that
    # a walker at the start of a closed or self-approaching path is placed at its start
    s_cand = s_samples[seg] + t * (s_samples[seg + 1] - s_samples[seg])
    rows = np.arange(len(px))
    best = np.argmin(d2, axis=1)
    near = d2 <= (np.sqrt(d2[rows, best])[:, None] + tie_tolerance) ** 2
    earlier = near & (s_cand < s_cand[rows, best][:, None] - branch_gap)
    best = np.where(earlier.any(axis=1), np.argmin(np.where(earlier, s_cand, np.inf), axis=1), best)
    bseg = seg[rows, best]
    s = s_samples[bseg] + t[rows, best] * (s_samples[bseg + 1] - s_samples[bseg])
    return project_near_reference(s_samples, table, last, length, spacing, px, py, s, steps)


def _project_candidates_example() -> tuple[object, ...]:
    s, table, last = _example_path()
    xs, ys = table[:, 6], table[:, 7]
    dx, dy = np.diff(xs), np.diff(ys)
    px, py = np.array([0.5, 1.0]), np.array([0.3, -0.2])
    idx = np.argsort((xs[None, :] - px[:, None]) ** 2 + (ys[None, :] - py[:, None]) ** 2, axis=1)[:, :4]
    return (s, table, last, 2.0, 0.02, xs, ys, dx, dy, np.maximum(dx * dx + dy * dy, 1e-300), px, py,
            np.ascontiguousarray(idx.astype(np.int64)), 1e-3, 0.5, 2)


@kernel("path.project_candidates", project_candidates_reference, example=_project_candidates_example,
        parallel=True, batch_arg=10)
def project_candidates(s_samples: FloatArray, table: FloatArray, last: int, length: float, spacing: float,
                       xs: FloatArray, ys: FloatArray, seg_dx: FloatArray, seg_dy: FloatArray, seg_len2: FloatArray,
                       px: FloatArray, py: FloatArray, idx: NDArray[np.int64], tie_tolerance: float,
                       branch_gap: float, steps: int) -> FloatArray:
    n, k = idx.shape
    out = np.empty((8, n))  # the rows of project_near
    for j in prange(n):
        m = 2 * k
        d2 = np.empty(m)
        sc = np.empty(m)
        for c in range(m):
            g = idx[j, c - k] if c >= k else idx[j, c] - 1  # the chords before, then after, each candidate
            g = min(max(g, 0), last)
            dx = px[j] - xs[g]
            dy = py[j] - ys[g]
            t = (dx * seg_dx[g] + dy * seg_dy[g]) / seg_len2[g]
            t = min(max(t, 0.0), 1.0) if t == t else t
            ex = dx - t * seg_dx[g]
            ey = dy - t * seg_dy[g]
            d2[c] = ex * ex + ey * ey
            sc[c] = s_samples[g] + t * (s_samples[g + 1] - s_samples[g])
        best = 0
        for c in range(1, m):  # argmin: the first of equal minima
            if d2[c] < d2[best]:
                best = c
        reach = (math.sqrt(d2[best]) + tie_tolerance) ** 2
        limit = sc[best] - branch_gap
        earliest = -1
        for c in range(m):
            if d2[c] <= reach and sc[c] < limit and (earliest < 0 or sc[c] < sc[earliest]):
                earliest = c
        s0 = sc[earliest] if earliest >= 0 else sc[best]
        (out[0, j], out[1, j], out[2, j], out[3, j], out[4, j], out[5, j], out[6, j],
         out[7, j]) = near_point(s_samples, table, last, length, spacing, px[j], py[j], s0, steps)
    return out
