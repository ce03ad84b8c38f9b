"""Figures and animation of group runs (thesis chapter 9, Figs 9.22-9.24).

A group run (:func:`sharewalk.group.sim.simulate_group`) logs, per walker, the pose, the
speed, the working mode of Fig 9.8 (``mode``: 4 user in control, 3 robot in control,
2 braking, 1 robot towards the permanent force), every force at the footprint centre
(``ctrl.F_*_x``, ``ctrl.F_*_y``, acting at ``ctrl.force_x``, ``ctrl.force_y``) and the
centroid (``ctrl.centroid_x``, ``ctrl.centroid_y``). Drawn here:

* :func:`plot_group`: the map, the waypoints (red crosses, as the thesis), each walker's
  trajectory coloured by who holds the authority (user / robot / braking), the
  centroid (cyan squares) and, at chosen instants, the footprint discs with the force
  arrows;
* :func:`plot_group_modes`: per walker, the speed against time over the mode (shaded);
* :func:`plot_group_speeds`: the speeds and the distances to the centroid against time,
  with the cohesion thresholds ``d1``, ``d2`` (Fig 9.24's waiting);
* :func:`animate_group`: an MP4 (``imageio-ffmpeg`` installed) or a GIF (Pillow) of the
  run (the experiments write it through ``ExperimentResult.animations``);
* the people of a run with a crowd (``result.info["people"]``: ``(T, G, P)`` arrays
  ``x``, ``y``, ``vx``, ``vy`` and ``radius_m``): their trails, their discs and velocity
  arrows (in :func:`plot_group` at the instants, in :func:`animate_group` at every
  frame) and, with ``result.info["limit_cycle"]`` (``{"enabled", "b1", "b2", "nu",
  "x_c"}``, :func:`limit_cycle_info`), the limit cycle's curve (dashed) around each
  person near a walker, its heading approximated by (9.20) (the route's direction
  reversed at the waypoint closest to the person);
* :func:`plot_limit_cycle_shapes`: Fig 9.11, one walker's trajectory past a point
  obstacle for each shape of the limit cycle, with the curves;
* :func:`plot_distance_histogram`: distributions of the smallest distance to people;
* :func:`select_group`: one group of a stacked run, as a run of its own (to draw it).

Figures are built without pyplot (:func:`~sharewalk.viz.plots.subplots`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path as FsPath
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch

from ..group.controller import MODE_ROLES
from ..group.limit_cycles import route_directions
from ..sim.result import Result
from .plots import ROBOT_COLOUR, USER_COLOUR, subplots

BRAKING_COLOUR = "tab:orange"
CENTROID_COLOUR = "c"
WAYPOINT_COLOUR = "red"
PER_COLOUR = "tab:green"
TOT_COLOUR = "k"
ROLE_COLOUR = {"user": USER_COLOUR, "robot": ROBOT_COLOUR, "braking": BRAKING_COLOUR}
ROLE_LABEL = {"user": "user in control", "robot": "robot in control", "braking": "braking mode"}
#: Force components :func:`plot_group` can draw (``forces="components"``).
COMPONENTS = {"F_a": "tab:purple", "F_obs": "tab:brown", "F_vortex": "tab:olive", "F_h": "tab:pink",
              "F_c": "tab:cyan"}
#: The default arrows: the permanent and the total force.
RESULTANTS = {"F_per": PER_COLOUR, "F_tot": TOT_COLOUR}
#: Metres of arrow per unit of force (the attraction ``kappa_a = 1`` is 0.8 m long).
ARROW_SCALE = 0.8
#: Longest arrow drawn [m] (a force near a wall can be large).
ARROW_MAX = 2.0
#: Frames at most in an animation, and its size.
MAX_FRAMES = 300
ANIMATION_DPI = 80
#: 640 x 352 pixels at 80 dpi (multiples of 16, as H.264 wants)
ANIMATION_SIZE = (8.0, 4.4)
DEFAULT_RADIUS = 0.4
PERSON_COLOUR = "tab:red"
LC_COLOUR = "tab:purple"
#: Seconds of velocity an arrow of a person shows.
PERSON_ARROW_S = 1.0
#: A limit cycle is drawn around a person within this of a walker (at that instant) [m].
LC_DRAW_RANGE = 6.0
#: Seconds of trail behind a person in an animation.
PERSON_TRAIL_S = 4.0


# ------------------------------------------------------------------ helpers
def _radius(result: Result) -> float:
    r = result.info.get("footprint_radius")
    if r is None:
        from ..models.geometry import WalkerGeometry

        r = WalkerGeometry().footprint_radius
    return float(r)


def _times(result: Result) -> np.ndarray:
    return np.asarray(result.log["t"][:, 0], dtype=float)


def _active(result: Result) -> np.ndarray:
    return np.asarray(result.log["active"]) > 0.5


def _roles(mode: np.ndarray) -> np.ndarray:
    """(T,) or (T, B) mode numbers -> role names ("" where no mode)."""
    m = np.nan_to_num(np.asarray(mode, dtype=float)).astype(int)
    out = np.full(m.shape, "", dtype=object)
    for k, role in MODE_ROLES.items():
        out[m == k] = role
    return out


def _draw_world(ax, result: Result) -> None:
    world = result.world
    for poly in [] if world is None else world.polygons:
        try:
            xy = np.asarray(poly.exterior.coords)
        except AttributeError:
            xy = np.asarray(poly, dtype=float)
        ax.fill(xy[:, 0], xy[:, 1], color="0.8", ec="0.45", lw=0.5, zorder=0)


def _draw_waypoints(ax, result: Result) -> None:
    wp = np.asarray(result.info.get("waypoints", []), dtype=float).reshape(-1, 2)
    if len(wp):
        ax.plot(wp[:, 0], wp[:, 1], "x", color=WAYPOINT_COLOUR, ms=8, mew=2, ls="none", label="waypoints",
                zorder=5)


def _centroid(result: Result) -> tuple[np.ndarray, np.ndarray]:
    """(T,) centroid of the first group: the mean of its active walkers' estimates."""
    n = int(result.info.get("group_size", result.batch))
    act = _active(result)[:, :n]
    cx = np.where(act, result.log["ctrl.centroid_x"][:, :n], np.nan)
    cy = np.where(act, result.log["ctrl.centroid_y"][:, :n], np.nan)
    with np.errstate(invalid="ignore"), _quiet():
        return np.nanmean(cx, axis=1), np.nanmean(cy, axis=1)


class _quiet:
    def __enter__(self):
        import warnings

        self._w = warnings.catch_warnings()
        self._w.__enter__()
        warnings.simplefilter("ignore", RuntimeWarning)

    def __exit__(self, *exc):
        self._w.__exit__(*exc)


def _view(ax, result: Result, margin: float = 1.5) -> None:
    """Limits around the trajectories and the waypoints (a map can be much larger)."""
    act = _active(result)
    xs = [result.log["x"][act], result.log["ctrl.force_x"][act]]
    ys = [result.log["y"][act], result.log["ctrl.force_y"][act]]
    wp = np.asarray(result.info.get("waypoints", []), dtype=float).reshape(-1, 2)
    xs.append(wp[:, 0])
    ys.append(wp[:, 1])
    x = np.concatenate([np.ravel(a) for a in xs])
    y = np.concatenate([np.ravel(a) for a in ys])
    x, y = x[np.isfinite(x)], y[np.isfinite(y)]
    if len(x):
        ax.set_xlim(x.min() - margin, x.max() + margin)
        ax.set_ylim(y.min() - margin, y.max() + margin)


def default_instants(result: Result, count: int = 3) -> list[float]:
    """``count`` evenly spaced instants from the start to the last step a walker is active."""
    t = _times(result)
    act = _active(result).any(axis=1)
    last = t[np.flatnonzero(act)[-1]] if act.any() else t[-1]
    return [float(v) for v in np.linspace(t[0], last, count)]


def _row(result: Result, instant: float) -> int:
    t = _times(result)
    return int(min(np.searchsorted(t, instant), len(t) - 1))


def _arrow(fx: float, fy: float) -> tuple[float, float]:
    """Force -> arrow [m], scaled by :data:`ARROW_SCALE`, at most :data:`ARROW_MAX` long."""
    u, v = ARROW_SCALE * fx, ARROW_SCALE * fy
    n = math.hypot(u, v)
    if n > ARROW_MAX:
        u, v = u * ARROW_MAX / n, v * ARROW_MAX / n
    return u, v


# ------------------------------------------------------------------ people and limit cycles
def limit_cycle_info(params: Any) -> dict[str, Any]:
    """The ``result.info["limit_cycle"]`` entry of a
    :class:`~sharewalk.group.params.LimitCycleParams`: its shape's curve."""
    b1, b2, nu, x_c = params.curve()
    return {"enabled": bool(params.enabled), "shape": params.shape, "b1": b1, "b2": b2, "nu": nu, "x_c": x_c}


def limit_cycle_curve(person_xy: Sequence[float], h_oval: Sequence[float], b1: float, b2: float, nu: float,
                      x_c: float, n: int = 121) -> tuple[np.ndarray, np.ndarray]:
    """``(x, y)`` [m] of the closed curve ``rho = 0`` (``(x1/b1)^2 + (x2/b2)^2 exp(nu x1) =
    1``) around a person at ``person_xy``, the oval's x axis along ``h_oval`` and the person
    at ``[x_c, 0]`` of the oval's frame (as :func:`~sharewalk.group.limit_cycles.limit_cycle_force`):
    ``x2 = +-b2 sqrt((1 - (x1/b1)^2) exp(-nu x1))``."""
    hx, hy = (float(v) for v in h_oval)
    norm = math.hypot(hx, hy) or 1.0
    hx, hy = hx / norm, hy / norm
    u = np.linspace(0.0, math.pi, n)
    x1 = b1 * np.cos(u)
    x2 = b2 * np.sqrt(np.clip(1.0 - (x1 / b1) ** 2, 0.0, None) * np.exp(-nu * x1))
    x1 = np.concatenate([x1, x1[::-1]])
    x2 = np.concatenate([x2, -x2[::-1]])
    a1 = x1 - x_c  # relative to the person along the oval's axis
    return (float(person_xy[0]) + hx * a1 - hy * x2, float(person_xy[1]) + hy * a1 + hx * x2)


def oval_heading(result: Result, person_xy: Sequence[float]) -> tuple[float, float]:
    """(9.20): the route's direction reversed at the waypoint closest to the person (with a
    single waypoint, the direction from the group's start to it)."""
    wp = np.asarray(result.info.get("waypoints", []), dtype=float).reshape(-1, 2)
    if len(wp) == 0:
        return (-1.0, 0.0)
    k = int(np.argmin(np.hypot(wp[:, 0] - person_xy[0], wp[:, 1] - person_xy[1])))
    dirs = route_directions(wp)
    d = dirs[k]
    if not np.all(np.isfinite(d)):
        act = _active(result)[0]
        sx = float(np.nanmean(np.where(act, result.log["ctrl.force_x"][0], np.nan)))
        sy = float(np.nanmean(np.where(act, result.log["ctrl.force_y"][0], np.nan)))
        d = np.array([wp[k, 0] - sx, wp[k, 1] - sy])
        n = float(np.hypot(*d)) or 1.0
        d = d / n
    return (-float(d[0]), -float(d[1]))


def _people(result: Result) -> dict[str, Any] | None:
    people = result.info.get("people")
    if not people or np.asarray(people["x"]).size == 0:
        return None
    return people


def _group_rows(result: Result) -> int:
    return int(result.info.get("group_size", result.batch))


def _draw_people(ax, result: Result, instants: Sequence[float]) -> list[Any]:
    """Trails, and at ``instants`` the discs, velocity arrows and limit cycles of the
    people (every group's); returns legend handles."""
    people = _people(result)
    if people is None:
        return []
    px, py = np.asarray(people["x"]), np.asarray(people["y"])
    pvx, pvy = np.asarray(people["vx"]), np.asarray(people["vy"])
    pr = float(people.get("radius_m", 0.25))
    t_rows = min(len(px), len(_times(result)))
    for g in range(px.shape[1]):
        for j in range(px.shape[2]):
            x, y = px[:t_rows, g, j], py[:t_rows, g, j]
            if np.isfinite(x).any():
                ax.plot(x, y, "-", color=PERSON_COLOUR, lw=0.6, alpha=0.45, zorder=2)
    lc = result.info.get("limit_cycle")
    draw_lc = bool(lc) and bool(lc.get("enabled", True))
    act = _active(result)
    fx, fy = result.log["ctrl.force_x"], result.log["ctrl.force_y"]
    n = _group_rows(result)
    for k, instant in enumerate(instants):
        r = min(_row(result, instant), t_rows - 1)
        shade = 0.35 + 0.65 * (k + 1) / max(len(instants), 1)
        for g in range(px.shape[1]):
            wx = np.where(act[r, g * n:(g + 1) * n], fx[r, g * n:(g + 1) * n], np.nan)
            wy = np.where(act[r, g * n:(g + 1) * n], fy[r, g * n:(g + 1) * n], np.nan)
            for j in range(px.shape[2]):
                x, y = float(px[r, g, j]), float(py[r, g, j])
                if not (math.isfinite(x) and math.isfinite(y)):
                    continue
                ax.add_patch(Circle((x, y), pr, fc=PERSON_COLOUR, ec="k", alpha=0.3 * shade + 0.1, lw=0.6,
                                    zorder=4))
                vx, vy = float(pvx[r, g, j]), float(pvy[r, g, j])
                if math.isfinite(vx) and math.hypot(vx, vy) > 1e-6:
                    ax.annotate("", (x + PERSON_ARROW_S * vx, y + PERSON_ARROW_S * vy), (x, y), zorder=8,
                                arrowprops={"arrowstyle": "-|>", "color": PERSON_COLOUR, "lw": 1.1, "shrinkA": 0,
                                            "shrinkB": 0})
                if draw_lc and np.isfinite(wx).any():
                    near = float(np.nanmin(np.hypot(wx - x, wy - y)))
                    if near < LC_DRAW_RANGE:
                        cx, cy = limit_cycle_curve((x, y), oval_heading(result, (x, y)), lc["b1"], lc["b2"],
                                                   lc["nu"], lc["x_c"])
                        ax.plot(cx, cy, "--", color=LC_COLOUR, lw=0.8, alpha=0.4 + 0.4 * shade, zorder=3)
    handles = [Line2D([], [], color=PERSON_COLOUR, marker="o", alpha=0.6, lw=0.8, label="people (1 s of velocity)")]
    if draw_lc:
        handles.append(Line2D([], [], color=LC_COLOUR, ls="--", lw=0.9, label=f"limit cycle ({lc.get('shape', '')})"))
    return handles


def select_group(result: Result, g: int) -> Result:
    """Group ``g`` of a stacked run as a run of its own (its walkers' columns, its people;
    the metrics stay those of the whole batch, ``info["selected_group"] = g``)."""
    n = _group_rows(result)
    sl = slice(g * n, (g + 1) * n)
    log = {k: v[:, sl] for k, v in result.log.items()}
    info = dict(result.info)
    info["groups"] = 1
    info["selected_group"] = int(g)
    people = result.info.get("people")
    if people:
        info["people"] = {**{k: np.asarray(people[k])[:, g:g + 1] for k in ("x", "y", "vx", "vy")},
                          "radius_m": people.get("radius_m", 0.25)}
    per = list(result.per_walker)[sl] if len(result.per_walker) == result.batch else list(result.per_walker)
    return Result(log=log, metrics=dict(result.metrics), per_walker=per, path=result.path, world=result.world,
                  settings=result.settings, info=info)


def plot_limit_cycle_shapes(results_by_shape: dict[str, Result], *, title: str | None = None,
                            obstacle_xy: Sequence[float] | None = None) -> Figure:
    """Fig 9.11: the trajectory (solid) of one walker past a point obstacle for each shape
    of the limit cycle, with the shape's curve (dashed, heading (9.20)) around the
    obstacle. ``results_by_shape``: shape name -> run (its ``info["limit_cycle"]`` gives
    the curve; a run without one, or disabled, is drawn without a curve)."""
    fig, ax = subplots(figsize=(10, 4.2))
    colours = {"circle": "tab:blue", "ellipse": "tab:orange", "oval": "tab:green"}
    pr = 0.25
    for k, (name, r) in enumerate(results_by_shape.items()):
        colour = colours.get(name, f"C{k + 3}")
        act = _active(r)[:, 0]
        x = np.where(act, r.log["ctrl.force_x"][:, 0], np.nan)
        y = np.where(act, r.log["ctrl.force_y"][:, 0], np.nan)
        ax.plot(x, y, "-", color=colour, lw=1.8, label=f"{name}: trajectory")
        people = _people(r)
        obs = obstacle_xy
        if obs is None and people is not None:
            obs = (float(people["x"][0, 0, 0]), float(people["y"][0, 0, 0]))
            pr = float(people.get("radius_m", pr))
        lc = r.info.get("limit_cycle")
        if obs is not None and lc and lc.get("enabled", True):
            cx, cy = limit_cycle_curve(obs, oval_heading(r, obs), lc["b1"], lc["b2"], lc["nu"], lc["x_c"])
            ax.plot(cx, cy, "--", color=colour, lw=1.2, label=f"{name}: limit cycle")
    if obs is not None:
        ax.add_patch(Circle(obs, pr, fc=PERSON_COLOUR, ec="k", alpha=0.5, zorder=5))
        ax.plot(*obs, "k+", ms=8, zorder=6, label="obstacle")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.25)
    ax.legend(fontsize=7, ncol=2, loc="lower left", framealpha=0.85)
    ax.set_title(title or "walker past a point obstacle with the three limit cycles (Fig 9.11)", fontsize=10)
    fig.tight_layout()
    return fig


def plot_distance_histogram(samples: dict[str, Sequence[float]], *, contact_m: float | None = None,
                            title: str | None = None, xlabel: str = "smallest distance to a person [m]") -> Figure:
    """Overlaid histograms of ``samples`` (label -> values), with the contact distance."""
    fig, ax = subplots(figsize=(7, 3.8))
    vals = [np.asarray([v for v in s if v is not None and np.isfinite(v)], dtype=float) for s in samples.values()]
    allv = np.concatenate(vals) if vals else np.zeros(0)
    bins = np.linspace(0.0, max(float(allv.max()) if len(allv) else 1.0, 1.0), 31)
    for (label, _), v in zip(samples.items(), vals, strict=True):
        ax.hist(np.clip(v, bins[0], bins[-1]), bins=bins, histtype="step", lw=1.6, label=f"{label} (n = {len(v)})")
    if contact_m is not None:
        ax.axvline(contact_m, color="k", ls=":", lw=1.0)
        ax.annotate("contact", (contact_m, 0.95), xycoords=("data", "axes fraction"), fontsize=7, ha="right",
                    rotation=90, va="top")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("count")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------ figures
def plot_group(result: Result, *, instants: Sequence[float] | None = None, title: str | None = None,
               forces: str | Sequence[str] = "resultants", ax: Any = None) -> Figure:
    """The run of a group (Figs 9.22-9.24): obstacles, waypoints, each walker's
    trajectory (of its footprint centre, where the forces act) coloured by user / robot /
    braking, and at ``instants`` [s] (default: 3 evenly spaced, :func:`default_instants`)
    the footprint discs, numbered, with the force arrows (``forces``: ``"resultants"``,
    F_per and F_tot; ``"components"``, F_a, F_obs, F_vortex, F_h, F_c; or a list of
    names) and the centroid (a cyan square)."""
    own = ax is None
    if own:
        fig, ax = subplots(figsize=(11, 6))
    else:
        fig = ax.figure
    instants = default_instants(result) if instants is None else list(instants)
    if forces == "resultants":
        arrows = dict(RESULTANTS)
    elif forces == "components":
        arrows = dict(COMPONENTS)
    else:
        arrows = {name: {**RESULTANTS, **COMPONENTS}.get(name, "k") for name in forces}
    radius = _radius(result)
    _draw_world(ax, result)
    _draw_waypoints(ax, result)
    act = _active(result)
    log = result.log
    roles = _roles(log["mode"])
    for i in range(result.batch):
        x = np.where(act[:, i], log["ctrl.force_x"][:, i], np.nan)
        y = np.where(act[:, i], log["ctrl.force_y"][:, i], np.nan)
        for role, colour in ROLE_COLOUR.items():
            on = roles[:, i] == role
            # extend each stretch by one row so the colours join
            on = on | np.concatenate([[False], on[:-1]])
            ax.plot(np.where(on, x, np.nan), np.where(on, y, np.nan), "-", color=colour, lw=1.6, zorder=3)
        first = np.flatnonzero(np.isfinite(x))
        if len(first):
            ax.annotate(str(i + 1), (x[first[0]], y[first[0]]), xytext=(4, 4), textcoords="offset points",
                        fontsize=9, weight="bold")
    cx, cy = _centroid(result)
    ax.plot(cx, cy, ":", color=CENTROID_COLOUR, lw=1.0, zorder=2)
    for k, instant in enumerate(instants):
        r = _row(result, instant)
        shade = 0.35 + 0.65 * (k + 1) / max(len(instants), 1)
        ax.plot(cx[r], cy[r], "s", color=CENTROID_COLOUR, mec="k", mew=0.5, ms=8, zorder=6)
        for i in range(result.batch):
            if not act[r, i]:
                continue
            px, py = float(log["ctrl.force_x"][r, i]), float(log["ctrl.force_y"][r, i])
            role = MODE_ROLES.get(int(np.nan_to_num(log["mode"][r, i])), "user")
            ax.add_patch(Circle((px, py), radius, fc=ROLE_COLOUR[role], ec="k", alpha=0.25 * shade + 0.1, lw=0.8,
                                zorder=4))
            hx, hy = math.cos(log["theta"][r, i]), math.sin(log["theta"][r, i])
            ax.plot([px, px + radius * hx], [py, py + radius * hy], "-", color="0.2", lw=1.0, zorder=5)
            ax.annotate(str(i + 1), (px, py), ha="center", va="center", fontsize=7, zorder=7)
            for name, colour in arrows.items():
                fx, fy = log.get(f"ctrl.{name}_x"), log.get(f"ctrl.{name}_y")
                if fx is None:
                    continue
                u, v = _arrow(float(fx[r, i]), float(fy[r, i]))
                ax.annotate("", (px + u, py + v), (px, py), zorder=8,
                            arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 1.3, "shrinkA": 0,
                                        "shrinkB": 0})
        ax.annotate(f"t = {_times(result)[r]:.1f} s", (cx[r], cy[r]), xytext=(0, -14), textcoords="offset points",
                    fontsize=7, ha="center", color="teal")
    people_handles = _draw_people(ax, result, instants)
    handles = [Line2D([], [], color=c, lw=2, label=ROLE_LABEL[role]) for role, c in ROLE_COLOUR.items()]
    handles += people_handles
    handles += [Line2D([], [], color=WAYPOINT_COLOUR, marker="x", ls="none", mew=2, label="waypoints"),
                Line2D([], [], color=CENTROID_COLOUR, marker="s", mec="k", ls=":", label="centroid")]
    handles += [Line2D([], [], color=c, lw=1.3, marker=">", label=n) for n, c in arrows.items()]
    ax.legend(handles=handles, fontsize=7, loc="best", ncol=2, framealpha=0.85)
    ax.set_aspect("equal")
    _view(ax, result)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.25)
    if title:
        ax.set_title(title, fontsize=10)
    if own:  # a figure shaped like the view (a corridor is long and thin)
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        w, h = fig.get_size_inches()
        fig.set_size_inches(w, min(max(3.0, 0.92 * w * (y1 - y0) / max(x1 - x0, 1e-9) + 1.2), 9.0))
    fig.tight_layout()
    return fig


def _shade_roles(ax, t: np.ndarray, roles: np.ndarray) -> None:
    for role, colour in ROLE_COLOUR.items():
        on = roles == role
        if on.any():
            ax.fill_between(t, 0, 1, where=on, step="post", color=colour, alpha=0.18, lw=0,
                            transform=ax.get_xaxis_transform())


def plot_group_modes(result: Result, title: str | None = None) -> Figure:
    """Per walker, the speed ``v`` against time over its working mode (shaded: user /
    robot / braking) and the mode number of Fig 9.8 (4 user, 3 robot, 2 braking, 1 robot
    towards ``F_per``), to show who holds what and where a walker waits."""
    n = result.batch
    fig, axes = subplots(n, 1, figsize=(9, 1.9 * n + 0.8), sharex=True, squeeze=False)
    t = _times(result)
    act = _active(result)
    for i, ax in enumerate(axes[:, 0]):
        on = act[:, i]
        roles = np.where(on, _roles(result.log["mode"][:, i]), "")
        _shade_roles(ax, t, roles)
        ax.plot(t[on], result.log["v"][on, i], "k-", lw=1.2, label="v")
        ax.set_ylabel(f"walker {i + 1}\nv [m/s]", fontsize=8)
        ax.set_ylim(bottom=min(0.0, float(np.nanmin(result.log["v"][on, i])) if on.any() else 0.0))
        tw = ax.twinx()
        tw.step(t[on], result.log["mode"][on, i], where="post", color="0.45", lw=0.7)
        tw.set_ylim(0.5, 4.5)
        tw.set_yticks([1, 2, 3, 4], ["I", "II", "III", "IV"], fontsize=7)
        tw.set_ylabel("mode", fontsize=7)
        ax.grid(alpha=0.3)
    handles = [Patch(color=c, alpha=0.35, label=ROLE_LABEL[r]) for r, c in ROLE_COLOUR.items()]
    handles.append(Line2D([], [], color="k", label="speed v"))
    axes[0, 0].legend(handles=handles, fontsize=7, ncol=4, loc="upper right")
    axes[-1, 0].set_xlabel("t [s]")
    if title:
        axes[0, 0].set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


def centroid_distance(result: Result) -> np.ndarray:
    """(T, B) distance of each walker's footprint centre to its centroid estimate [m]."""
    log = result.log
    d = np.hypot(log["ctrl.force_x"] - log["ctrl.centroid_x"], log["ctrl.force_y"] - log["ctrl.centroid_y"])
    return np.where(_active(result), d, np.nan)


def plot_group_speeds(result: Result, d1: float | None = None, d2: float | None = None,
                      title: str | None = None) -> Figure:
    """The speeds (top) and the distances to the centroid (bottom) against time, with the
    cohesion's ``d1`` and ``d2`` (Fig 9.24: a walker beyond ``d2`` waits)."""
    fig, axes = subplots(2, 1, figsize=(9, 5.5), sharex=True)
    t = _times(result)
    act = _active(result)
    d = centroid_distance(result)
    for i in range(result.batch):
        on = act[:, i]
        line, = axes[0].plot(t[on], result.log["v"][on, i], lw=1.3, label=f"walker {i + 1}")
        axes[1].plot(t[on], d[on, i], lw=1.3, color=line.get_color(), label=f"walker {i + 1}")
    for name, value in (("d1", d1), ("d2", d2)):
        if value is not None:
            axes[1].axhline(value, color="0.3", ls="--", lw=0.8)
            axes[1].annotate(name, (t[0], value), fontsize=8, va="bottom")
    axes[0].set_ylabel("v [m/s]")
    axes[1].set_ylabel("distance to centroid [m]")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    if title:
        axes[0].set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------ animation
def _mp4_writer() -> Any:
    """``imageio_ffmpeg.write_frames`` when imageio-ffmpeg is installed, else ``None``."""
    try:
        import imageio_ffmpeg

        imageio_ffmpeg.get_ffmpeg_exe()
    except Exception:  # noqa: BLE001 - any failure to find ffmpeg: the GIF fallback
        return None
    return imageio_ffmpeg.write_frames


def animate_group(result: Result, path: str | FsPath, *, fps: int = 20, speed: float = 4.0,
                  max_frames: int = MAX_FRAMES, dpi: int = ANIMATION_DPI, title: str | None = None,
                  writer: str | None = None) -> FsPath:
    """Write an animation of the run: walkers as footprint discs coloured by mode, their
    trails, F_per (green) and F_tot (black), the centroid and the time; ``speed``
    simulated seconds per second of video, at most ``max_frames`` frames (the step grows
    to fit). MP4 (H.264) when ``imageio_ffmpeg`` imports, otherwise a GIF (Pillow;
    ``writer="gif"`` forces it): the suffix of ``path`` is set accordingly; returns the
    path written. The static layers are drawn once and the moving ones blitted on them,
    so a frame costs milliseconds."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    path = FsPath(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_mp4 = None if writer == "gif" else _mp4_writer()
    out = path.with_suffix(".mp4" if write_mp4 is not None else ".gif")
    t = _times(result)
    act = _active(result)
    any_act = np.flatnonzero(act.any(axis=1))
    t_end = float(t[any_act[-1]]) if len(any_act) else float(t[-1])
    step = max(speed / fps, (t_end - t[0]) / max(max_frames - 1, 1))
    rows = np.unique([_row(result, s) for s in np.arange(t[0], t_end + 1e-9, step)])
    log = result.log
    radius = _radius(result)
    fig = Figure(figsize=ANIMATION_SIZE, dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.subplots()
    _draw_world(ax, result)
    _draw_waypoints(ax, result)
    ax.set_aspect("equal")
    _view(ax, result, margin=1.0)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if title:
        ax.set_title(title, fontsize=9)
    n = result.batch
    fx, fy = log["ctrl.force_x"], log["ctrl.force_y"]
    handles = [Patch(color=c, alpha=0.6, label=ROLE_LABEL[r]) for r, c in ROLE_COLOUR.items()]
    handles += [Line2D([], [], color=PER_COLOUR, label="F_per"), Line2D([], [], color=TOT_COLOUR, label="F_tot"),
                Line2D([], [], color=CENTROID_COLOUR, marker="s", ls="none", mec="k", label="centroid")]
    if _people(result) is not None:
        handles.append(Line2D([], [], color=PERSON_COLOUR, marker="o", ls="none", label="people"))
    ax.legend(handles=handles, fontsize=6, loc="lower right", ncol=3, framealpha=0.8)
    fig.tight_layout()
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    discs = [ax.add_patch(Circle((0.0, 0.0), radius, fc=USER_COLOUR, ec="k", alpha=0.6, zorder=4, animated=True))
             for _ in range(n)]
    labels = [ax.text(0.0, 0.0, str(i + 1), ha="center", va="center", fontsize=7, zorder=7, animated=True)
              for i in range(n)]
    trails = [ax.plot([], [], "-", lw=1.0, color="0.4", zorder=3, animated=True)[0] for _ in range(n)]
    quiver = {"F_per": PER_COLOUR, "F_tot": TOT_COLOUR}
    arrows = {name: ax.quiver(np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), color=colour, angles="xy",
                              scale_units="xy", scale=1.0, width=0.004, zorder=8, animated=True)
              for name, colour in quiver.items()}
    cx, cy = _centroid(result)
    cen, = ax.plot([], [], "s", color=CENTROID_COLOUR, mec="k", ms=7, zorder=6, animated=True)
    clock = ax.text(0.01, 0.98, "", transform=ax.transAxes, va="top", fontsize=9, animated=True)
    moving = [*trails, *discs, *labels, *arrows.values(), cen, clock]
    people = _people(result)
    if people is not None:
        # every group's people, flattened to columns
        px, py = (np.asarray(people[k]).reshape(len(people[k]), -1) for k in ("x", "y"))
        pvx, pvy = (np.asarray(people[k]).reshape(len(people[k]), -1) for k in ("vx", "vy"))
        pr = float(people.get("radius_m", 0.25))
        m = px.shape[1]
        trail_rows = max(1, int(round(PERSON_TRAIL_S / max(float(t[1] - t[0]) if len(t) > 1 else 1.0, 1e-9))))
        p_discs = [ax.add_patch(Circle((0.0, 0.0), pr, fc=PERSON_COLOUR, ec="k", alpha=0.55, zorder=4,
                                       animated=True)) for _ in range(m)]
        p_trails = [ax.plot([], [], "-", lw=0.7, color=PERSON_COLOUR, alpha=0.5, zorder=2, animated=True)[0]
                    for _ in range(m)]
        p_arrows = ax.quiver(np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m), color=PERSON_COLOUR,
                             angles="xy", scale_units="xy", scale=1.0, width=0.003, zorder=8, animated=True)
        lc = result.info.get("limit_cycle")
        draw_lc = bool(lc) and bool(lc.get("enabled", True))
        p_curves = [ax.plot([], [], "--", lw=0.7, color=LC_COLOUR, alpha=0.6, zorder=3, animated=True)[0]
                    for _ in range(m)] if draw_lc else []
        moving = [*p_trails, *p_curves, *p_discs, p_arrows, *moving]

        def people_frame(r: int) -> None:
            rr = min(r, len(px) - 1)
            x, y = px[rr], py[rr]
            here = np.isfinite(x) & np.isfinite(y)
            wx = np.where(act[r], fx[r], np.nan)
            wy = np.where(act[r], fy[r], np.nan)
            for j in range(m):
                p_discs[j].set_visible(bool(here[j]))
                if here[j]:
                    p_discs[j].center = (float(x[j]), float(y[j]))
                lo = max(0, rr - trail_rows)
                p_trails[j].set_data(px[lo:rr + 1, j], py[lo:rr + 1, j])
                if p_curves:
                    show = bool(here[j]) and np.isfinite(wx).any() and \
                        float(np.nanmin(np.hypot(wx - x[j], wy - y[j]))) < LC_DRAW_RANGE
                    p_curves[j].set_visible(show)
                    if show:
                        p_curves[j].set_data(*limit_cycle_curve((x[j], y[j]), oval_heading(result, (x[j], y[j])),
                                                                lc["b1"], lc["b2"], lc["nu"], lc["x_c"], n=41))
            p_arrows.set_offsets(np.column_stack([np.where(here, x, 0.0), np.where(here, y, 0.0)]))
            p_arrows.set_UVC(np.where(here, PERSON_ARROW_S * np.nan_to_num(pvx[rr]), 0.0),
                             np.where(here, PERSON_ARROW_S * np.nan_to_num(pvy[rr]), 0.0))
    else:
        people_frame = None

    def vectors(prefix: str, r: int) -> tuple[np.ndarray, np.ndarray]:
        u = np.zeros(n)
        v = np.zeros(n)
        for i in range(n):
            if act[r, i]:
                u[i], v[i] = _arrow(float(log[f"ctrl.{prefix}_x"][r, i]), float(log[f"ctrl.{prefix}_y"][r, i]))
        return u, v

    def frames():
        for r in rows:
            pos = np.column_stack([np.where(act[r], fx[r], 0.0), np.where(act[r], fy[r], 0.0)])
            for i in range(n):
                on = bool(act[r, i])
                discs[i].set_visible(on)
                labels[i].set_visible(on)
                if on:
                    role = MODE_ROLES.get(int(np.nan_to_num(log["mode"][r, i])), "user")
                    discs[i].center = (float(fx[r, i]), float(fy[r, i]))
                    discs[i].set_facecolor(ROLE_COLOUR[role])
                    labels[i].set_position((float(fx[r, i]), float(fy[r, i])))
                past = act[: r + 1, i]
                trails[i].set_data(fx[: r + 1, i][past], fy[: r + 1, i][past])
            for name, q in arrows.items():
                q.set_offsets(pos)
                q.set_UVC(*vectors(name, r))
            cen.set_data([cx[r]], [cy[r]])
            clock.set_text(f"t = {t[r]:5.1f} s")
            if people_frame is not None:
                people_frame(r)
            canvas.restore_region(background)
            for artist in moving:
                ax.draw_artist(artist)
            yield np.asarray(canvas.buffer_rgba())[:, :, :3].copy()

    return write_frames(out, frames(), canvas.get_width_height(), fps, write_mp4)


def write_frames(out: Any, frames: Any, size: tuple[int, int], fps: float, write_mp4: Any) -> Any:
    """Write RGB ``frames`` (an iterable of ``(H, W, 3)`` arrays of canvas ``size``) to
    ``out``: an MP4 through ``write_mp4`` (imageio-ffmpeg's writer), or a GIF (Pillow)
    when it is None. Returns ``out``."""
    if write_mp4 is not None:
        gen = write_mp4(str(out), size, fps=fps, macro_block_size=1, quality=6)
        gen.send(None)
        for frame in frames:
            gen.send(np.ascontiguousarray(frame))
        gen.close()
    else:
        from PIL import Image

        images = [Image.fromarray(frame).quantize(colors=64, method=Image.Quantize.MEDIANCUT) for frame in frames]
        images[0].save(out, save_all=True, append_images=images[1:], duration=int(round(1000 / fps)), loop=0,
                       optimize=False)
    return out
