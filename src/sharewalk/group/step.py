"""One control step of the social-force strategy for a batch of groups: the numpy
reference (built from :mod:`.forces` and :mod:`.automaton`) and its compiled kernel
``group.social_force_step`` (one loop per group, the groups spread over the cores for
large batches).

The step: each walker's force point (footprint centre), its waypoint (the next one
within ``waypoint_radius``, §9.5.1) and arrival (within ``goal_radius`` of the last);
the centroid of the present walkers of each group (exact, or the estimates passed in);
the forces of §9.4-9.5; the automaton of §9.6 and the commands (9.10), (9.12).

``prm`` packs the scalar parameters in the order of :data:`PARAMS`. The result is one
``(len(ROWS), B)`` array, rows named by :data:`ROWS`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..kernels import kernel, prange
from .automaton import attitude_rate, automaton
from .field import ObstacleField, obstacle_force_at, obstacle_forces_reference
from .limit_cycles import PLAIN, TINY, limit_cycle_force, route_directions

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: The scalar parameters in ``prm``, in order.
PARAMS = ("footprint_offset", "kappa_a", "u0_obs", "r_obs", "obstacle_range", "vortex", "u0_h", "r_h", "d1", "d2",
          "f_max", "cos_theta1", "cos_theta2", "kappa", "alpha", "kappa_b", "force_min", "waypoint_radius",
          "goal_radius", "lc_enabled", "lc_b1", "lc_b2", "lc_nu", "lc_x_c", "lc_f_max", "lc_f_min", "lc_gain", "lc_w1",
          "lc_w2", "lc_w3", "lc_v_bar", "lc_theta", "lc_alpha0", "lc_edge_band")
#: The rows of the step's output, in order.
ROWS = ("q", "lm", "mode", "waypoint", "arrived", "present", "cx", "cy", "omega", "brake", "a_robot", "authority",
        "heading_ref", "e_theta", "F_a_x", "F_a_y", "F_obs_x", "F_obs_y", "F_vortex_x", "F_vortex_y", "F_h_x",
        "F_h_y", "F_c_x", "F_c_y", "F_tot_x", "F_tot_y", "F_per_x", "F_per_y", "obstacle_distance",
        "nearest_walker", "force_x", "force_y", "F_p_x", "F_p_y", "F_lc_x", "F_lc_y", "nearest_person")
_P = {name: i for i, name in enumerate(PARAMS)}
_R = {name: i for i, name in enumerate(ROWS)}

#: The obstacle arrays of an empty map (open space), in :meth:`ObstacleField._arrays` order.
NO_OBSTACLES: tuple[Any, ...] = (np.zeros((0, 4)), np.zeros(1, dtype=np.int64), 0.0, 0.0, 1.0, 0, 0,
                                 np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64))


def field_arrays(field: ObstacleField | None) -> tuple[Any, ...]:
    return NO_OBSTACLES if field is None else field._arrays


def social_force_step_reference(x: FloatArray, y: FloatArray, theta: FloatArray, v: FloatArray, q_prev: FloatArray,
                                waypoint_prev: FloatArray, arrived_prev: FloatArray, cx_in: FloatArray,
                                cy_in: FloatArray, waypoints: FloatArray, edges: FloatArray, obj_start: IntArray,
                                x0: float, y0: float, cell_m: float, nx: int, ny: int, cell_start: IntArray,
                                cell_obj: IntArray, group_size: int, exact: bool, prm: FloatArray,
                                people: FloatArray, route_dirs: FloatArray) -> FloatArray:
    """The step, vectorized with numpy (the module docstring)."""
    from . import consensus
    from .forces import attraction, cohesion, walker_repulsion

    b = len(x)
    n = group_size
    out = np.zeros((len(ROWS), b))
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(theta) & np.isfinite(v)
    x, y = np.where(ok, x, 0.0), np.where(ok, y, 0.0)
    theta, v = np.where(ok, theta, 0.0), np.where(ok, v, 0.0)
    off = prm[_P["footprint_offset"]]
    hx, hy = np.cos(theta), np.sin(theta)
    px, py = x + off * hx, y + off * hy
    # waypoints (§9.5.1) and arrival
    last = len(waypoints) - 1
    arrived_prev = arrived_prev > 0.5
    k = waypoint_prev.astype(np.int64)
    for _ in range(last):
        d = np.hypot(waypoints[k, 0] - px, waypoints[k, 1] - py)
        move = ok & ~arrived_prev & (k < last) & (d < prm[_P["waypoint_radius"]])
        if not move.any():
            break
        k = k + move
    d_goal = np.hypot(waypoints[last, 0] - px, waypoints[last, 1] - py)
    arrived = arrived_prev | (ok & (k == last) & (d_goal < prm[_P["goal_radius"]]))
    present = ok & ~arrived
    if exact:
        ex, ey = consensus.exact_centroid(px, py, present, n)
        cx, cy = np.where(present, ex, px), np.where(present, ey, py)
    else:
        cx, cy = np.where(present, cx_in, px), np.where(present, cy_in, py)
    wx, wy = waypoints[k, 0], waypoints[k, 1]
    # forces of §9.4-9.5 on the present walkers
    zx = np.where(present, px, 0.0)
    zy = np.where(present, py, 0.0)
    fa = attraction(zx, zy, wx, wy, prm[_P["kappa_a"]])
    obs = obstacle_forces_reference(edges, obj_start, x0, y0, cell_m, nx, ny, cell_start, cell_obj, zx, zy, wx, wy,
                                    prm[_P["u0_obs"]], prm[_P["r_obs"]], prm[_P["obstacle_range"]],
                                    bool(prm[_P["vortex"]] > 0.5))
    fh = walker_repulsion(px, py, present, n, prm[_P["u0_h"]], prm[_P["r_h"]])
    from .params import CohesionParams

    coh = CohesionParams(d1=prm[_P["d1"]], d2=prm[_P["d2"]], f_max=prm[_P["f_max"]])
    fc = cohesion(zx, zy, np.where(present, cx, 0.0), np.where(present, cy, 0.0), coh)
    comp = {"F_a": fa, "F_obs": (obs[0], obs[1]), "F_vortex": (obs[2], obs[3]), "F_h": fh[:2], "F_c": fc[:2]}
    for name, (fx, fy) in comp.items():
        out[_R[name + "_x"]] = np.where(present, fx, 0.0)
        out[_R[name + "_y"]] = np.where(present, fy, 0.0)
    per_x = out[_R["F_a_x"]] + out[_R["F_obs_x"]] + out[_R["F_vortex_x"]]
    per_y = out[_R["F_a_y"]] + out[_R["F_obs_y"]] + out[_R["F_vortex_y"]]
    fp, flc, near_p = _people_forces(zx, zy, hx, hy, per_x, per_y, wx, wy, k, present, n, prm, people, waypoints,
                                     route_dirs)
    out[_R["F_p_x"]], out[_R["F_p_y"]] = fp
    out[_R["F_lc_x"]], out[_R["F_lc_y"]] = flc
    out[_R["nearest_person"]] = near_p
    tot_x = per_x + out[_R["F_c_x"]] + out[_R["F_h_x"]] + fp[0] + flc[0]
    tot_y = per_y + out[_R["F_c_y"]] + out[_R["F_h_y"]] + fp[1] + flc[1]
    # the automaton of Fig 9.8 (§9.6)
    q, lm, ux, uy = automaton(q_prev > 0.5, hx, hy, (tot_x, tot_y), (per_x, per_y), prm[_P["cos_theta1"]],
                              prm[_P["cos_theta2"]], prm[_P["force_min"]])
    q &= present
    lm &= present
    c = hx * ux + hy * uy
    omega = np.where(q, attitude_rate(hx, hy, ux, uy, prm[_P["kappa"]], prm[_P["alpha"]]), 0.0)
    brake = q | lm
    out[_R["q"]], out[_R["lm"]] = q, lm
    mode = np.where(lm, np.where(q, 1.0, 2.0), np.where(q, 3.0, 4.0))
    out[_R["mode"]] = np.where(present, mode, 0.0)
    out[_R["waypoint"]], out[_R["arrived"]], out[_R["present"]] = k, arrived, present
    out[_R["cx"]], out[_R["cy"]] = cx, cy
    out[_R["omega"]] = omega
    out[_R["brake"]] = brake
    out[_R["a_robot"]] = np.where(brake & (v > 0.0), -prm[_P["kappa_b"]] * v, 0.0)
    out[_R["authority"]] = np.where(q, 1.0, np.where(lm, 0.5, 0.0))
    out[_R["heading_ref"]] = np.where(present, np.arctan2(uy, ux), theta)
    out[_R["e_theta"]] = np.where(present, -np.arctan2(hx * uy - hy * ux, c), 0.0)
    out[_R["F_tot_x"]], out[_R["F_tot_y"]] = tot_x, tot_y
    out[_R["F_per_x"]], out[_R["F_per_y"]] = per_x, per_y
    out[_R["obstacle_distance"]] = np.where(present, obs[4], np.nan)
    out[_R["nearest_walker"]] = np.where(present, fh[2], np.inf)
    out[_R["force_x"]], out[_R["force_y"]] = px, py
    return out


def _people_forces(px: FloatArray, py: FloatArray, hx: FloatArray, hy: FloatArray, per_x: FloatArray,
                   per_y: FloatArray, wx: FloatArray, wy: FloatArray, k: IntArray, present: NDArray[np.bool_], n: int,
                   prm: FloatArray, people: FloatArray, waypoints: FloatArray, route_dirs: FloatArray
                   ) -> tuple[tuple[FloatArray, FloatArray], tuple[FloatArray, FloatArray], FloatArray]:
    """The people's social-force repulsion ``F_p`` (as another walker's, ``U_0^h exp(-d /
    R_h)``) and their limit-cycle forces ``F_lc`` (:mod:`.limit_cycles`), summed over
    the people of each walker's group (``people``: (G, P, 4), NaN rows absent), and the
    distance to the nearest person (``inf``: nobody)."""
    b = len(px)
    zero = np.zeros(b)
    if people.shape[1] == 0:
        return (zero, zero), (zero.copy(), zero.copy()), np.full(b, np.inf)
    crowd = np.repeat(people, n, axis=0)  # (B, P, 4): each walker's group's people
    ox, oy, ovx, ovy = (crowd[..., c] for c in range(4))
    here = np.isfinite(ox) & np.isfinite(oy) & np.isfinite(ovx) & np.isfinite(ovy) & present[:, None]
    ox, oy = np.where(here, ox, 0.0), np.where(here, oy, 0.0)
    ovx, ovy = np.where(here, ovx, 0.0), np.where(here, ovy, 0.0)
    dx, dy = px[:, None] - ox, py[:, None] - oy
    d = np.hypot(dx, dy)
    with np.errstate(divide="ignore", invalid="ignore"):
        kk = np.where(here & (d > 0.0), prm[_P["u0_h"]] / prm[_P["r_h"]] * np.exp(-d / prm[_P["r_h"]]) / d, 0.0)
    fp = ((kk * dx).sum(axis=1), (kk * dy).sum(axis=1))
    nearest = np.where(here, d, np.inf).min(axis=1)
    if not prm[_P["lc_enabled"]] > 0.5:
        return fp, (zero.copy(), zero.copy()), nearest
    pmag = np.hypot(per_x, per_y)
    with np.errstate(divide="ignore", invalid="ignore"):
        hpx = np.where(pmag > 0.0, per_x / pmag, hx)[:, None]
        hpy = np.where(pmag > 0.0, per_y / pmag, hy)[:, None]
    # the route's direction at the waypoint closest to each person (9.20)
    near_wp = np.argmin(np.hypot(ox[..., None] - waypoints[:, 0], oy[..., None] - waypoints[:, 1]), axis=2)
    if len(waypoints) > 1:
        rx, ry = route_dirs[near_wp, 0], route_dirs[near_wp, 1]
    else:
        gx, gy = (wx - px)[:, None], (wy - py)[:, None]
        g = np.hypot(gx, gy) + TINY
        rx, ry = np.broadcast_to(gx / g, d.shape), np.broadcast_to(gy / g, d.shape)
    lc = PLAIN["limit_cycle_force"]
    fx, fy, _, _ = lc(px[:, None], py[:, None], hx[:, None], hy[:, None], hpx, hpy, ox, oy, ovx, ovy, rx, ry,
                      *(prm[_P[name]] for name in _LC))
    return fp, (np.where(here, fx, 0.0).sum(axis=1), np.where(here, fy, 0.0).sum(axis=1)), nearest


#: The limit cycle's constants in ``prm``, in :func:`~.limit_cycles.limit_cycle_force`'s order.
_LC = ("lc_b1", "lc_b2", "lc_nu", "lc_x_c", "lc_f_max", "lc_f_min", "lc_gain", "lc_w1", "lc_w2", "lc_w3", "lc_v_bar",
       "lc_theta", "lc_alpha0", "lc_edge_band")


def _example() -> tuple[Any, ...]:
    """Two groups of three in the example field of the obstacle kernel: walkers near the
    obstacles and each other, one far from its group, one arrived, one with a NaN
    pose, both automaton states."""
    field = ObstacleField([[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
                           [[3.0, 0.0], [4.0, 0.5], [3.0, 1.5]]], range_m=1.5, cell_m=0.5)
    x = np.array([-0.9, -0.5, 2.1, 1.6, 2.0, np.nan])
    y = np.array([0.4, 1.5, 0.8, 2.0, 2.6, 0.0])
    theta = np.array([0.3, -0.2, 2.0, 1.4, -2.9, 0.0])
    v = np.array([0.8, 0.0, 1.0, 0.5, 0.9, 1.0])
    q = np.array([0.0, 1.0, 0.0, 1.0, 0.0, 0.0])
    wp = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    arrived = np.array([0.0, 0.0, 0.0, 0.0, 1.0, 0.0])
    waypoints = np.array([[1.8, 2.2], [5.0, 3.0]])
    prm = np.array([0.2, 1.0, 3.13, 0.2, 1.5, 1.0, 8.4, 0.3, 0.5, 2.0, 1.5, math.cos(0.09), math.cos(0.17), 1.0,
                    0.25, 2.0, 0.2, 1.0, 0.5,
                    1.0, 2.5, 1.5, 0.5, -0.8, 2.0, 1.0, 1.0, 1.0, 1.0, 3.0, 0.3, 0.52, 0.17, 0.3])
    people = np.array([[[0.5, 1.2, 1.0, 0.2], [2.6, 1.9, 0.0, 0.0], [np.nan, np.nan, np.nan, np.nan]],
                       [[1.0, 2.8, -0.3, -1.2], [3.5, 2.5, 0.1, 0.05], [2.2, 2.9, 0.9, 0.0]]])
    return (x, y, theta, v, q, wp, arrived, np.zeros(6), np.zeros(6), waypoints, *field._arrays, 3, True, prm, people,
            route_directions(waypoints))


@kernel("group.social_force_step", social_force_step_reference, example=_example, parallel=True)
def social_force_step(x: FloatArray, y: FloatArray, theta: FloatArray, v: FloatArray, q_prev: FloatArray,
                      waypoint_prev: FloatArray, arrived_prev: FloatArray, cx_in: FloatArray, cy_in: FloatArray,
                      waypoints: FloatArray, edges: FloatArray, obj_start: IntArray, x0: float, y0: float,
                      cell_m: float, nx: int, ny: int, cell_start: IntArray, cell_obj: IntArray, group_size: int,
                      exact: bool, prm: FloatArray, people: FloatArray, route_dirs: FloatArray) -> FloatArray:
    b = len(x)
    n = group_size
    out = np.zeros((37, b))
    lc_on = prm[19] > 0.5
    npeople = people.shape[1]
    # no limit-cycle force beyond the curve rho = -edge_band: a disc around the person that
    # holds it (the oval's half-length plus |x_c| along, its widest half-width across)
    grow = math.sqrt(1.0 + prm[33])
    lc_reach = math.hypot(prm[20] * grow + abs(prm[23]), prm[21] * grow * math.exp(0.5 * prm[22] * prm[20] * grow))
    off, kappa_a, u0_obs, r_obs, rng = prm[0], prm[1], prm[2], prm[3], prm[4]
    vortex = prm[5] > 0.5
    u0_h, r_h, d1, d2, f_max = prm[6], prm[7], prm[8], prm[9], prm[10]
    cos1, cos2, kappa, alpha, kappa_b, force_min = prm[11], prm[12], prm[13], prm[14], prm[15], prm[16]
    wp_radius, goal_radius = prm[17], prm[18]
    last = len(waypoints) - 1
    for g in prange(b // n):
        lo = g * n
        # navigation, presence, force points
        for i in range(lo, lo + n):
            ok = math.isfinite(x[i]) and math.isfinite(y[i]) and math.isfinite(theta[i]) and math.isfinite(v[i])
            th = theta[i] if ok else 0.0
            xi = x[i] if ok else 0.0
            yi = y[i] if ok else 0.0
            px = xi + off * math.cos(th)
            py = yi + off * math.sin(th)
            arr = arrived_prev[i] > 0.5
            k = int(waypoint_prev[i])
            if ok and not arr:
                for _ in range(last):
                    if k < last and math.hypot(waypoints[k, 0] - px, waypoints[k, 1] - py) < wp_radius:
                        k += 1
                    else:
                        break
            if ok and k == last and math.hypot(waypoints[last, 0] - px, waypoints[last, 1] - py) < goal_radius:
                arr = True
            out[3, i] = k
            out[4, i] = 1.0 if arr else 0.0
            out[5, i] = 1.0 if (ok and not arr) else 0.0
            out[30, i] = px
            out[31, i] = py
        # centroid
        sx = 0.0
        sy = 0.0
        cnt = 0
        for i in range(lo, lo + n):
            if out[5, i] > 0.5:
                sx += out[30, i]
                sy += out[31, i]
                cnt += 1
        for i in range(lo, lo + n):
            if out[5, i] > 0.5:
                if exact:
                    out[6, i] = sx / cnt
                    out[7, i] = sy / cnt
                else:
                    out[6, i] = cx_in[i]
                    out[7, i] = cy_in[i]
            else:
                out[6, i] = out[30, i]
                out[7, i] = out[31, i]
        # forces and the automaton
        for i in range(lo, lo + n):
            ok = math.isfinite(x[i]) and math.isfinite(y[i]) and math.isfinite(theta[i]) and math.isfinite(v[i])
            th = theta[i] if ok else 0.0
            vi = v[i] if ok else 0.0
            hx = math.cos(th)
            hy = math.sin(th)
            present = out[5, i] > 0.5
            px = out[30, i]
            py = out[31, i]
            if not present:
                out[12, i] = th
                out[28, i] = math.nan
                out[29, i] = math.inf
                out[36, i] = math.inf
                continue
            k = int(out[3, i])
            wx = waypoints[k, 0]
            wy = waypoints[k, 1]
            # attraction
            dx = wx - px
            dy = wy - py
            dw = math.hypot(dx, dy)
            fax = kappa_a / dw * dx if dw > 0.0 else 0.0
            fay = kappa_a / dw * dy if dw > 0.0 else 0.0
            # obstacles and vortex (group.obstacle_forces)
            fox, foy, fvx, fvy, dmin = obstacle_force_at(edges, obj_start, x0, y0, cell_m, nx, ny, cell_start,
                                                         cell_obj, px, py, wx, wy, u0_obs, r_obs, rng, vortex)
            # the other walkers of the group
            fhx = 0.0
            fhy = 0.0
            nearest = math.inf
            for j in range(lo, lo + n):
                if j == i or out[5, j] < 0.5:
                    continue
                ex = px - out[30, j]
                ey = py - out[31, j]
                d = math.hypot(ex, ey)
                if d < nearest:
                    nearest = d
                if d > 0.0:
                    kk = u0_h / r_h * math.exp(-d / r_h) / d
                    fhx += kk * ex
                    fhy += kk * ey
            # cohesion
            ex = out[6, i] - px
            ey = out[7, i] - py
            dc = math.hypot(ex, ey)
            fcx = 0.0
            fcy = 0.0
            if dc > d1:
                ratio = (dc - d1) / (d2 - d1)
                mag = f_max * (1.0 if ratio > 1.0 else ratio)
                fcx = mag / dc * ex
                fcy = mag / dc * ey
            perx = fax + fox + fvx
            pery = fay + foy + fvy
            # the people of the group: repulsion, and the limit cycles (9.13)-(9.21)
            fpx = 0.0
            fpy = 0.0
            flx = 0.0
            fly = 0.0
            nearest_p = math.inf
            pm = math.hypot(perx, pery)
            hpx = perx / pm if pm > 0.0 else hx
            hpy = pery / pm if pm > 0.0 else hy
            for pp in range(npeople):
                ox = people[g, pp, 0]
                oy = people[g, pp, 1]
                ovx = people[g, pp, 2]
                ovy = people[g, pp, 3]
                if not (math.isfinite(ox) and math.isfinite(oy) and math.isfinite(ovx) and math.isfinite(ovy)):
                    continue
                ex = px - ox
                ey = py - oy
                d = math.hypot(ex, ey)
                if d < nearest_p:
                    nearest_p = d
                if d > 0.0:
                    kk = u0_h / r_h * math.exp(-d / r_h) / d
                    fpx += kk * ex
                    fpy += kk * ey
                if lc_on and d <= lc_reach:
                    if last > 0:
                        best = 0
                        bd = math.inf
                        for kw in range(last + 1):
                            dw = math.hypot(ox - waypoints[kw, 0], oy - waypoints[kw, 1])
                            if dw < bd:
                                bd = dw
                                best = kw
                        rx = route_dirs[best, 0]
                        ry = route_dirs[best, 1]
                    else:
                        gx = wx - px
                        gy = wy - py
                        gn = math.hypot(gx, gy) + TINY
                        rx = gx / gn
                        ry = gy / gn
                    lx, ly, _, _ = limit_cycle_force(px, py, hx, hy, hpx, hpy, ox, oy, ovx, ovy, rx, ry, prm[20],
                                                     prm[21], prm[22], prm[23], prm[24], prm[25], prm[26], prm[27],
                                                     prm[28], prm[29], prm[30], prm[31], prm[32], prm[33])
                    flx += lx
                    fly += ly
            totx = perx + fcx + fhx + fpx + flx
            toty = pery + fcy + fhy + fpy + fly
            tmag = math.hypot(totx, toty)
            pmag = math.hypot(perx, pery)
            tx = totx / tmag if tmag > 0.0 else 0.0
            ty = toty / tmag if tmag > 0.0 else 0.0
            ppx = perx / pmag if pmag > 0.0 else hx
            ppy = pery / pmag if pmag > 0.0 else hy
            lm = (ppx * tx + ppy * ty < 0.0) or tmag < force_min or pmag == 0.0
            ux = ppx if lm else tx
            uy = ppy if lm else ty
            cc = hx * ux + hy * uy
            q = cc < cos1 if q_prev[i] > 0.5 else cc < cos2
            omega = 0.0
            if q:
                vv = 1.0 - cc
                if vv < 0.0:
                    vv = 0.0
                cr = ux * hy - uy * hx
                sg = 1.0 if cr > 0.0 else (-1.0 if cr < 0.0 else 0.0)
                omega = -kappa * vv**alpha * sg
            brake = q or lm
            out[0, i] = 1.0 if q else 0.0
            out[1, i] = 1.0 if lm else 0.0
            out[2, i] = (1.0 if q else 2.0) if lm else (3.0 if q else 4.0)
            out[8, i] = omega
            out[9, i] = 1.0 if brake else 0.0
            out[10, i] = -kappa_b * vi if (brake and vi > 0.0) else 0.0
            out[11, i] = 1.0 if q else (0.5 if lm else 0.0)
            out[12, i] = math.atan2(uy, ux)
            out[13, i] = -math.atan2(hx * uy - hy * ux, cc)
            out[14, i] = fax
            out[15, i] = fay
            out[16, i] = fox
            out[17, i] = foy
            out[18, i] = fvx
            out[19, i] = fvy
            out[20, i] = fhx
            out[21, i] = fhy
            out[22, i] = fcx
            out[23, i] = fcy
            out[24, i] = totx
            out[25, i] = toty
            out[26, i] = perx
            out[27, i] = pery
            out[28, i] = dmin
            out[29, i] = nearest
            out[32, i] = fpx
            out[33, i] = fpy
            out[34, i] = flx
            out[35, i] = fly
            out[36, i] = nearest_p
    return out
